"""The reference backend: OGBench's MuJoCo point maze (packages ``ogbench`` and ``mujoco``),
behind the same API as ``PointMaze``, for checking the batched torch model against it.

- ``maze`` and ``large-maze`` are OGBench's ``medium`` and ``large`` maps; ``four-rooms``
  (not in OGBench) is a subclass of OGBench's maze class that replaces ``maze_map`` in
  ``update_tree``, before the MuJoCo XML is written (constructed as ``arena`` so that
  OGBench's own map/task tables accept it). OGBench's camera formula (lookat 2 * (shape - 3),
  distance 5 * (ncols - 2)) is then computed from the 9 x 9 map: centred and square.
- The reset protocol is ``PointMaze``'s (distinct random start/goal cells plus U(-1, 1) noise,
  from a torch generator seeded with ``seed``), so both backends with one seed play the same
  episodes. The position is then set exactly (``set_xy``/``set_goal``) after OGBench's
  ``reset``, which draws its own noise from the global ``np.random``: that is seeded too.
- Steps go through the unwrapped MuJoCo env (no gymnasium wrappers, so no time limit or
  action checks there): actions are clipped to [-1, 1] here (OGBench does not clip), the
  time limit (1000 base steps) is counted here.
- Pixels need headless OpenGL: ``MUJOCO_GL=egl`` (set here if unset) with Mesa's EGL
  (Debian: libegl1, libegl-mesa0, libgl1-mesa-dri, libgbm1), or ``MUJOCO_GL=osmesa``.
"""

from __future__ import annotations

import os
from functools import lru_cache

import numpy as np
import torch

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported (fb_core.envs does it too)

from fb_core.envs.pointmaze import (  # noqa: E402
    MAX_STEPS,
    StepResult,
    arena_bounds,
    check_map_name,
    map_extent,
    sample_tasks,
)
from fb_core.errors import UsageError  # noqa: E402
from fb_core.maps import OGBENCH_MAZE_TYPE, free_cells, maze_map  # noqa: E402


@lru_cache(maxsize=None)
def _maze_env_class():
    """OGBench's point ``MazeEnv`` class (defined inside ``make_maze_env``)."""
    from ogbench.locomaze.maze import make_maze_env

    return type(make_maze_env("point", "maze", maze_type="arena"))


@lru_cache(maxsize=None)
def _four_rooms_class():
    base = _maze_env_class()

    class FourRoomsPointMaze(base):
        """OGBench's point maze on fb_core.maps' four-rooms layout."""

        def update_tree(self, tree):
            self.maze_map = maze_map("four-rooms")
            super().update_tree(tree)

    return FourRoomsPointMaze


def make_raw_env(map_name: str, pixels: bool = False, size: int = 64):
    """The unwrapped OGBench MuJoCo env for a map; ``pixels`` gives a ``size`` x ``size``
    top-down camera (``ob_type='pixels'``)."""
    check_map_name(map_name)
    kwargs = dict(ob_type="pixels", width=size, height=size) if pixels else {}
    maze_type = OGBENCH_MAZE_TYPE[map_name]
    if maze_type is None:
        return _four_rooms_class()(maze_type="arena", **kwargs)
    from ogbench.locomaze.maze import make_maze_env

    return make_maze_env("point", "maze", maze_type=maze_type, **kwargs)


class OGBenchPointMaze:
    """N OGBench MuJoCo point mazes (a Python loop: this is the slow reference) with
    ``PointMaze``'s API: reset, reset_to, step, sample_tasks, cell_of, bounds, free_cells.
    Positions are returned as torch tensors of ``dtype`` (float64 keeps MuJoCo's numbers)."""

    def __init__(
        self,
        map_name: str,
        num_envs: int = 1,
        device="cpu",
        seed: int = 0,
        max_steps: int = MAX_STEPS,
        auto_reset: bool = True,
        dtype: torch.dtype = torch.float32,
    ):
        self.map_name = check_map_name(map_name)
        if int(num_envs) < 1:
            raise UsageError(f"invalid num_envs {num_envs!r}: must be an integer >= 1")
        self.num_envs = int(num_envs)
        self.device = torch.device(device)
        self.max_steps = int(max_steps)
        self.auto_reset = bool(auto_reset)
        self.dtype = dtype
        self.seed = int(seed)
        self.generator = torch.Generator().manual_seed(self.seed)
        np.random.seed(self.seed)  # OGBench draws its reset noise from the global np.random
        self.envs = [make_raw_env(map_name) for _ in range(self.num_envs)]
        for n, env in enumerate(self.envs):
            env.reset(seed=self.seed + n)
        self.free_cells = torch.as_tensor(free_cells(map_name), dtype=torch.long, device=self.device)
        self.bounds = arena_bounds(map_name)
        self.extent = map_extent(map_name)
        self._walls = maze_map(map_name)
        self._pixel_env = None
        self._pos = np.zeros((self.num_envs, 2))
        self._goal = np.zeros((self.num_envs, 2))
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self.reset()

    @property
    def pos(self) -> torch.Tensor:
        """Current positions (N, 2)."""
        return self._t(self._pos.copy())

    @property
    def goal(self) -> torch.Tensor:
        """Current goals (N, 2)."""
        return self._t(self._goal.copy())

    @property
    def steps(self) -> torch.Tensor:
        """Base steps taken in the current episodes (N,)."""
        return torch.as_tensor(self._steps.copy(), device=self.device)

    def _t(self, x) -> torch.Tensor:
        return torch.tensor(np.array(x), dtype=self.dtype, device=self.device)  # a copy

    def cell_of(self, xy) -> torch.Tensor:
        xy = torch.as_tensor(xy)
        return torch.floor((xy.flip(-1) + 6.0) / 4.0).long()

    def sample_tasks(self, n: int, generator: torch.Generator | None = None):
        g = self.generator if generator is None else generator
        start, goal = sample_tasks(self.free_cells.cpu(), n, g, torch.float64)
        return start.to(self.device, self.dtype), goal.to(self.device, self.dtype)

    def _set_episode(self, n: int, start, goal) -> None:
        env = self.envs[n]
        start = np.asarray(start, dtype=np.float64)
        goal = np.asarray(goal, dtype=np.float64)
        i, j = env.xy_to_ij(start)
        gi, gj = env.xy_to_ij(goal)
        env.reset(options={"task_info": {"init_ij": (i, j), "goal_ij": (gi, gj)}})
        env.set_xy(start)
        env.set_goal(goal_xy=goal)
        self._pos[n] = start
        self._goal[n] = goal
        self._steps[n] = 0

    def reset(self) -> torch.Tensor:
        start, goal = sample_tasks(self.free_cells.cpu(), self.num_envs, self.generator, torch.float64)
        for n in range(self.num_envs):
            self._set_episode(n, start[n].numpy(), goal[n].numpy())
        return self._t(self._pos)

    def reset_to(self, start_xy, goal_xy) -> torch.Tensor:
        start = np.broadcast_to(np.asarray(torch.as_tensor(start_xy, dtype=torch.float64).cpu()), (self.num_envs, 2))
        goal = np.broadcast_to(np.asarray(torch.as_tensor(goal_xy, dtype=torch.float64).cpu()), (self.num_envs, 2))
        for xy in start:
            ij = self.cell_of(torch.tensor(np.array(xy))).tolist()
            inside = 0 <= ij[0] < self._walls.shape[0] and 0 <= ij[1] < self._walls.shape[1]
            if not np.isfinite(xy).all() or not inside or self._walls[ij[0], ij[1]]:
                raise UsageError(f"invalid start {tuple(float(v) for v in xy)}: inside a wall of {self.map_name!r}")
        for n in range(self.num_envs):
            self._set_episode(n, start[n], goal[n])
        return self._t(self._pos)

    def step(self, action) -> StepResult:
        a = np.clip(np.asarray(torch.as_tensor(action, dtype=torch.float64).cpu()), -1.0, 1.0)
        if a.shape != (self.num_envs, 2):
            raise UsageError(f"invalid action shape {a.shape}: expected ({self.num_envs}, 2)")
        final = np.zeros((self.num_envs, 2))
        success = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        goal = self._goal.copy()
        for n, env in enumerate(self.envs):
            ob, reward, term, _, info = env.step(a[n])
            final[n] = ob
            self._pos[n] = ob
            self._steps[n] += 1
            success[n] = bool(info["success"])
            truncated[n] = not success[n] and self._steps[n] >= self.max_steps
        done = success | truncated
        if self.auto_reset and done.any():
            idx = np.nonzero(done)[0]
            start, new_goal = sample_tasks(self.free_cells.cpu(), len(idx), self.generator, torch.float64)
            for m, n in enumerate(idx):
                self._set_episode(n, start[m].numpy(), new_goal[m].numpy())
        return StepResult(
            obs=self._t(self._pos.copy()),
            final_obs=self._t(final),
            reward=self._t(success.astype(np.float64)),
            terminated=torch.as_tensor(success, device=self.device),
            truncated=torch.as_tensor(truncated, device=self.device),
            success=torch.as_tensor(success, device=self.device),
            goal=self._t(goal),
        )

    def render(self, xy=None, size: int = 64) -> torch.Tensor:
        """OGBench's 64 x 64 top-down pixel observation at positions xy (M, 2) (default: the
        current ones): (M, size, size, 3) uint8. Slow (MuJoCo on the CPU)."""
        xy = self._pos if xy is None else np.asarray(torch.as_tensor(xy, dtype=torch.float64).cpu())
        return torch.as_tensor(render_ogbench(self.map_name, xy, size=size))

    def __repr__(self) -> str:
        return f"OGBenchPointMaze({self.map_name!r}, num_envs={self.num_envs})"


def make_ogbench_env(map_name: str, num_envs: int = 1, **kwargs) -> OGBenchPointMaze:
    """The reference backend with ``PointMaze``'s API (see ``OGBenchPointMaze``)."""
    return OGBenchPointMaze(map_name, num_envs=num_envs, **kwargs)


@lru_cache(maxsize=4)
def _pixel_env(map_name: str, size: int):
    env = make_raw_env(map_name, pixels=True, size=size)
    env.reset(seed=0)
    return env


def render_ogbench(map_name: str, xy, size: int = 64) -> np.ndarray:
    """OGBench's pixel observation (goal hidden, as with ``ob_type='pixels'``) with the ball
    at each position of xy (M, 2): (M, size, size, 3) uint8."""
    env = _pixel_env(check_map_name(map_name), int(size))
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    frames = np.zeros((len(xy), size, size, 3), dtype=np.uint8)
    for n, p in enumerate(xy):
        env.set_xy(p)
        frames[n] = env.render()
    return frames


def step_from(env, xy, action) -> np.ndarray:
    """One OGBench step of the raw env from position xy (2,) with action (2,) (not clipped):
    the next position (2,)."""
    env.set_xy(np.asarray(xy, dtype=np.float64))
    ob, *_ = env.step(np.asarray(action, dtype=np.float64))
    return np.asarray(ob, dtype=np.float64)


def measure_contact_residual(penetrations=(0.01, 0.05, 0.1, 0.15, 0.2, 0.25, 0.28)) -> dict:
    """MuJoCo's residual contact factor c: the ball is placed so that one step of action
    (-1, 0) pushes it a penetration p into a single flat wall (maze cell (1, 1) of OGBench's
    medium map, wall to its left, nothing else within reach); after the step the remaining
    penetration is c * p. Returns {'c': mean, 'c_min', 'c_max', 'per_p': {p: c}}."""
    env = make_raw_env("maze")
    env.reset(seed=0)
    wall_face = -2.0  # the left wall box (1, 0) spans x in [-6, -2]
    radius = 0.7
    per_p = {}
    for p in penetrations:
        x0 = wall_face + radius - p + 0.2  # after the increment -0.2 the ball is p inside
        x1 = step_from(env, (x0, 0.0), (-1.0, 0.0))
        per_p[float(p)] = float((radius - (x1[0] - wall_face)) / p)
    cs = np.array(list(per_p.values()))
    return {"c": float(cs.mean()), "c_min": float(cs.min()), "c_max": float(cs.max()), "per_p": per_p}
