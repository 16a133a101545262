"""Discrete gridworld MDPs built from the shared maze maps (fb_core.maps).

Each maze cell becomes ``resolution x resolution`` grid cells; a free maze cell gives free grid
cells, a wall cell wall grid cells. Four cardinal actions. A move into a wall (or off the grid)
keeps the agent in place. With probability ``slip`` the intended action is replaced by a
uniformly random one of the four (so the intended move happens with probability
1 - slip + slip / 4).

Defaults, and why (also on the book's spectra page):
- ``resolution = 2``: Four-Rooms rooms are 3 maze cells wide, i.e. 6 grid cells, 160 states,
  640 state-action pairs; every spectrum of the k x gamma grid is computed in seconds.
- ``slip = 0.2``: with a deterministic move, repeating an action for more steps than a room is
  wide always ends at the same wall, so every large k gives the same SR (saturated rooms:
  docs/claims.md, "Choices the paper leaves open"). The slip adds perpendicular diffusion that keeps growing
  with k (about sqrt(k slip / 2)
  cells) and lets repeated moves pass doors, so the k sweep up to 50 keeps changing the SR.
  A test checks that the spectra still change between k = 20 and k = 50 on the default layout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fb_core import validate
from fb_core.maps import MAP_NAMES, maze_map

#: Default grid cells per maze cell (see the module docstring).
DEFAULT_RESOLUTION = 2
#: Default slip probability (see the module docstring).
DEFAULT_SLIP = 0.2

#: The four cardinal actions as (d_row, d_col); row index grows with y (fb_core.maps).
ACTIONS: tuple[tuple[int, int], ...] = ((1, 0), (-1, 0), (0, 1), (0, -1))
ACTION_NAMES: tuple[str, ...] = ("up", "down", "right", "left")


@dataclass(frozen=True)
class GridMDP:
    """A reward-free finite MDP on a grid.

    P[a, s, s'] is the probability of moving from state s to s' under action a; states are the
    free grid cells in row-major order, ``cells[s] = (row, col)`` on the fine grid.
    """

    env: str  # map name (fb_core.maps)
    resolution: int  # grid cells per maze cell
    slip: float  # probability that a uniformly random action replaces the intended one
    P: np.ndarray  # (A, S, S) float64, rows sum to 1
    cells: np.ndarray  # (S, 2) int64 grid coordinates (row, col) of each state
    grid_shape: tuple[int, int]  # (rows, cols) of the fine grid, walls included

    @property
    def num_states(self) -> int:
        return self.P.shape[1]

    @property
    def num_actions(self) -> int:
        return self.P.shape[0]

    def state_index(self) -> np.ndarray:
        """(rows, cols) int array: the state index of each grid cell, -1 for walls."""
        index = -np.ones(self.grid_shape, dtype=np.int64)
        index[self.cells[:, 0], self.cells[:, 1]] = np.arange(self.num_states)
        return index

    def to_grid(self, values: np.ndarray) -> np.ndarray:
        """(S,) per-state values -> (rows, cols) float grid, NaN on walls (for plotting)."""
        grid = np.full(self.grid_shape, np.nan)
        grid[self.cells[:, 0], self.cells[:, 1]] = values
        return grid

    def state_of_cell(self, row: int, col: int) -> int:
        s = int(self.state_index()[row, col])
        if s < 0:
            raise ValueError(f"grid cell ({row}, {col}) is a wall")
        return s

    def state_of_maze_cell(self, i: int, j: int) -> int:
        """The state at the centre (lower-left of centre for even resolution) of maze cell (i, j)."""
        r = self.resolution
        return self.state_of_cell(i * r + (r - 1) // 2, j * r + (r - 1) // 2)


def make_grid_mdp(env: str = "four-rooms", resolution: int = DEFAULT_RESOLUTION, slip: float = DEFAULT_SLIP) -> GridMDP:
    """Build the gridworld of a maze map. Raises UsageError for a bad env, resolution or slip."""
    validate.choice("env", env, MAP_NAMES)
    resolution = validate.positive_int("resolution", resolution)
    slip = validate.probability(slip, "slip")
    walls = np.kron(maze_map(env), np.ones((resolution, resolution), dtype=np.int64))  # (rows, cols)
    rows, cols = walls.shape
    cells = np.argwhere(walls == 0)  # (S, 2), row-major
    index = -np.ones((rows, cols), dtype=np.int64)
    index[cells[:, 0], cells[:, 1]] = np.arange(len(cells))
    S, A = len(cells), len(ACTIONS)

    # Deterministic successor of every state under every action: D[a, s].
    D = np.empty((A, S), dtype=np.int64)
    for a, (dr, dc) in enumerate(ACTIONS):
        nr, nc = cells[:, 0] + dr, cells[:, 1] + dc
        inside = (nr >= 0) & (nr < rows) & (nc >= 0) & (nc < cols)
        nr_c, nc_c = np.clip(nr, 0, rows - 1), np.clip(nc, 0, cols - 1)
        target = np.where(inside, index[nr_c, nc_c], -1)
        D[a] = np.where(target >= 0, target, np.arange(S))  # blocked: stay
    det = np.zeros((A, S, S))
    det[np.arange(A)[:, None], np.arange(S)[None, :], D] = 1.0
    # Slip: the intended action with prob 1 - slip, a uniformly random action with prob slip.
    P = (1.0 - slip) * det + slip * det.mean(axis=0, keepdims=True)  # (A, S, S)
    return GridMDP(env=env, resolution=resolution, slip=slip, P=P, cells=cells, grid_shape=(rows, cols))


def uniform_policy(mdp: GridMDP) -> np.ndarray:
    """The uniform random policy pi(a | s) = 1 / |A|, shape (S, A)."""
    return np.full((mdp.num_states, mdp.num_actions), 1.0 / mdp.num_actions)
