"""OGBench's point maze, batched in torch.

N environments are stepped at once as tensors (CPU or CUDA), with no Python loop over
environments. The geometry and dynamics are OGBench 1.2.2's ``pointmaze`` (files
``ogbench/locomaze/maze.py``, ``point.py``, ``assets/point.xml``; the model is described in
``docs/pointmaze.md``):

- maze cell (i, j) is a square of side 4 centred at x = 4 j - 4, y = 4 i - 4; a wall cell is
  a box of half-size 2; the ball has radius 0.7;
- one step: the position moves by 0.2 * clip(a, -1, 1) (OGBench sets qpos += 0.2 a and
  qvel = 0, then runs 5 MuJoCo steps; the motors are never used), then MuJoCo's soft contact
  pushes the ball partly out of the walls it penetrates: a penetration p = 0.7 - dist (dist
  from the ball centre to the closest point of a wall box) becomes c * p, c =
  ``CONTACT_RESIDUAL``, along the contact normal. With several contacts (corners, seams
  between boxes) the push is the smallest one that gives each contact at least its
  single-contact push along its normal (``PointMaze.physics``): the per-axis max of the
  pushes in a concave corner, the face push alone at a seam. (A per-axis max over all
  boxes, the first rule tried (docs/pointmaze.md), snags the ball on the corner of
  the next box when it slides along a flat wall made of two boxes: 2.0 off MuJoCo's
  trajectory within 60 steps; the minimal push stays within 0.16 over 1000 steps, and halves
  the mean one-step error at multiple contacts, 0.005 against 0.011.) One step moves the ball at
  most 0.2 * sqrt(2) and the radius is below half a cell, so only the 3 x 3 cells around the
  ball's cell can touch it;
- success when ||xy - goal|| <= 1.0 after the step; reward 1 at success, else 0; the episode
  ends at success (terminated) or after ``max_steps`` base steps (truncated);
- reset: two distinct free cells drawn uniformly (start, goal), each plus uniform noise in
  [-1, 1] per axis (OGBench's ``add_noise``: +-maze_unit / 4), drawn from the environment's
  own ``torch.Generator``. (OGBench's own ``reset()`` picks one of 5 fixed task pairs; the
  paper uses random start and goal, which OGBench supports through ``task_info``.)

``tests/test_envs.py`` measures c in MuJoCo and checks this model against OGBench.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from fb_core.errors import UsageError
from fb_core.maps import MAP_NAMES, free_cells, maze_map

#: Side of a maze cell (OGBench ``maze_unit``).
MAZE_UNIT = 4.0
#: Cell (i, j) is centred at (MAZE_UNIT * j - OFFSET, MAZE_UNIT * i - OFFSET) (OGBench ``_offset_x/_y``).
OFFSET = 4.0
#: Radius of the point's sphere (``assets/point.xml``, geom ``pointbody``).
BALL_RADIUS = 0.7
#: Position increment per unit action (``point.py``: ``qpos += 0.2 * action``).
ACTION_SCALE = 0.2
#: Success radius around the goal (OGBench ``_goal_tol`` for the point agent).
GOAL_TOL = 1.0
#: Half-width of the uniform reset noise per axis (OGBench ``_noise * maze_unit / 4``).
RESET_NOISE = 1.0
#: Fraction of a wall penetration left after one step of MuJoCo's soft contact (mujoco 4.0.1,
#: default solref/solimp, timestep 0.02 x 5, RK4), measured by ``measure_contact_residual``: 0.1772152,
#: the same for penetrations 0.01 to 0.28 (to 1e-13); re-measured in ``tests/test_envs.py``.
CONTACT_RESIDUAL = 0.1772152
#: OGBench's time limit (gymnasium registration of ``pointmaze-*-v0``), in base steps.
MAX_STEPS = 1000


class StepResult(NamedTuple):
    """What ``step`` returns; every field has the batch as first dimension."""

    obs: torch.Tensor  # (N, 2) positions after the step, or the new episode's first one after auto-reset
    final_obs: torch.Tensor  # (N, 2) true position reached by the step, before any auto-reset (replay next_state)
    reward: torch.Tensor  # (N,) float: 1.0 at success, else 0.0
    terminated: torch.Tensor  # (N,) bool: the episode ended at the goal (= success)
    truncated: torch.Tensor  # (N,) bool: time limit reached without success
    success: torch.Tensor  # (N,) bool: ||final_obs - goal|| <= 1.0
    goal: torch.Tensor  # (N, 2) goal of the episode that produced this step
    #: (kmax, N, 2) the position after every base step of the repeat, and (kmax, N) bool whether
    #: environment m took base step j (False once its episode ended or past its own k); only from
    #: ``step_masked(..., path=True)``, else None. The last True row of m is final_obs[m].
    path_obs: torch.Tensor | None = None
    path_active: torch.Tensor | None = None


def check_map_name(map_name: str) -> str:
    if map_name not in MAP_NAMES:
        raise UsageError(f"invalid env {map_name!r}: choose from {', '.join(map(repr, MAP_NAMES))}")
    return map_name


def cell_centres(cells: torch.Tensor) -> torch.Tensor:
    """Maze cells (..., 2) long (i, j) -> their centres (..., 2) float (x, y)."""
    ij = cells.to(torch.get_default_dtype() if not cells.is_floating_point() else cells.dtype)
    return torch.stack([MAZE_UNIT * ij[..., 1] - OFFSET, MAZE_UNIT * ij[..., 0] - OFFSET], dim=-1)


def map_extent(map_name: str) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) of the whole map, outer walls included."""
    rows, cols = maze_map(map_name).shape
    h = MAZE_UNIT / 2
    return (-OFFSET - h, MAZE_UNIT * (cols - 1) - OFFSET + h, -OFFSET - h, MAZE_UNIT * (rows - 1) - OFFSET + h)


def arena_bounds(map_name: str) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) of the arena: the rectangle enclosed by the outer wall ring
    (free cells and inner walls). Every position the ball's centre can reach lies inside."""
    rows, cols = maze_map(map_name).shape
    h = MAZE_UNIT / 2
    return (
        -OFFSET + MAZE_UNIT - h,
        MAZE_UNIT * (cols - 2) - OFFSET + h,
        -OFFSET + MAZE_UNIT - h,
        MAZE_UNIT * (rows - 2) - OFFSET + h,
    )


def tasks_from_draws(free: torch.Tensor, cell_a: torch.Tensor, cell_b: torch.Tensor, noise: torch.Tensor):
    """The reset protocol from given draws: cell_a (...,) uniform in [0, F), cell_b (...,)
    uniform in [0, F - 1), noise (..., 4) uniform in [0, 1) -> (start (..., 2), goal (..., 2)),
    two distinct free cells of ``free`` (F, 2) plus U(-1, 1) noise per axis."""
    b = cell_b + (cell_b >= cell_a).long()
    nz = noise * (2 * RESET_NOISE) - RESET_NOISE
    return cell_centres(free[cell_a]).to(noise.dtype) + nz[..., :2], cell_centres(free[b]).to(noise.dtype) + nz[..., 2:]


def sample_tasks(free: torch.Tensor, n: int, generator: torch.Generator, dtype=torch.float32):
    """The reset protocol: n (start, goal) pairs of two distinct free cells drawn uniformly
    from ``free`` (F, 2), each plus U(-1, 1) noise per axis. All draws come from
    ``generator``, on its device: ((n, 2), (n, 2))."""
    gdev = generator.device
    nf = free.shape[0]
    a = torch.randint(nf, (n,), generator=generator, device=gdev)  # (n,) start cell
    b = torch.randint(nf - 1, (n,), generator=generator, device=gdev)
    b = b + (b >= a).long()  # (n,) goal cell: uniform over the other cells
    noise = torch.rand(n, 4, generator=generator, device=gdev, dtype=dtype) * (2 * RESET_NOISE) - RESET_NOISE
    cells = free.to(gdev)
    start = cell_centres(cells[a]).to(dtype) + noise[:, :2]
    goal = cell_centres(cells[b]).to(dtype) + noise[:, 2:]
    return start, goal


class PointMaze:
    """N point-maze environments stepped at once.

    Args:
        map_name: 'four-rooms', 'maze' (OGBench medium) or 'large-maze' (OGBench large).
        num_envs: N, the number of environments (1 to 1e5 and more).
        device: torch device of every tensor.
        seed: seed of the environment's own ``torch.Generator`` (resets, auto-resets).
        max_steps: time limit in base steps (OGBench: 1000).
        auto_reset: reset finished environments inside ``step`` (their ``obs`` is then the new
            episode's first position; ``final_obs`` keeps the true last one). With False,
            finished environments stay as they are until ``reset``/``reset_to``.
        dtype: float dtype of positions (float32; float64 for agreement checks at 1e-6).
        contact_residual: the contact factor c (see module docstring).

    Attributes: ``num_envs``, ``device``, ``map_name``, ``dtype``, ``max_steps``, ``shape``
    (rows, cols), ``walls`` (R, C) bool, ``free_cells`` (F, 2) long, ``bounds`` (xmin, xmax,
    ymin, ymax) of the arena enclosed by the outer wall ring (every reachable position lies
    inside; the RBF grid spans it), ``extent`` the whole map with its outer walls, ``pos``
    (N, 2), ``goal`` (N, 2), ``steps`` (N,) base steps of the current episodes, ``generator``.
    ``truncated`` is set when the time limit is reached without success (success wins).
    """

    #: On CPU, run the base-step loop through NumPy views (5-10x faster for small N); the torch
    #: loop (used on GPU) gives the same numbers up to float rounding.
    numpy_on_cpu = True
    #: On CPU, `step_masked` skips the corner program of a base step where no environment
    #: touches a corner (one host read per base step, free on CPU; the same bits); False runs
    #: the GPU's branch-free path (the no-host-sync test counts that path's syncs on CPU).
    cpu_corner_shortcut = True

    def __init__(
        self,
        map_name: str,
        num_envs: int = 1,
        device="cpu",
        seed: int = 0,
        max_steps: int = MAX_STEPS,
        auto_reset: bool = True,
        dtype: torch.dtype = torch.float32,
        contact_residual: float = CONTACT_RESIDUAL,
    ):
        self.map_name = check_map_name(map_name)
        if int(num_envs) < 1:
            raise UsageError(f"invalid num_envs {num_envs!r}: must be an integer >= 1")
        if int(max_steps) < 1:
            raise UsageError(f"invalid max_steps {max_steps!r}: must be an integer >= 1")
        self.num_envs = int(num_envs)
        self.device = torch.device(device)
        self.max_steps = int(max_steps)
        self.auto_reset = bool(auto_reset)
        self.dtype = dtype
        self.contact_residual = float(contact_residual)
        self.seed = int(seed)
        self.generator = torch.Generator(device=self.device).manual_seed(self.seed)

        grid = maze_map(map_name)
        self.shape = grid.shape  # (rows, cols)
        self.walls = torch.as_tensor(grid == 1, device=self.device)  # (R, C) bool
        self.free_cells = torch.as_tensor(free_cells(map_name), dtype=torch.long, device=self.device)  # (F, 2)
        self.bounds = arena_bounds(map_name)
        self.extent = map_extent(map_name)
        # The 3 x 3 neighbourhood offsets (di, dj).
        d = torch.arange(-1, 2, device=self.device)
        self._nbr = torch.stack(torch.meshgrid(d, d, indexing="ij"), dim=-1).reshape(9, 2)  # (9, 2)
        # For every cell, which of its 8 neighbours are walls (L, R, D, U, LD, RD, LU, RU) as
        # float (0/1), indexed by i * cols + j; cells off the map count as walls.
        pad = np.pad(grid, 1, constant_values=1)
        rows, cols = grid.shape
        order = [(0, -1), (0, 1), (-1, 0), (1, 0), (-1, -1), (-1, 1), (1, -1), (1, 1)]  # (di, dj)
        table = np.stack([pad[1 + di : 1 + di + rows, 1 + dj : 1 + dj + cols] for di, dj in order], axis=-1)
        self._nbr_walls = torch.as_tensor(table.reshape(rows * cols, 8), dtype=dtype, device=self.device)  # (R*C, 8)
        h = MAZE_UNIT / 2
        self._corners = torch.tensor([[-h, -h], [h, -h], [-h, h], [h, h]], dtype=dtype, device=self.device)  # (4, 2)
        self._nbr_walls_np = self._nbr_walls.cpu().numpy()
        self._corners_np = self._corners.cpu().numpy()

        n = self.num_envs
        self.pos = torch.zeros(n, 2, dtype=dtype, device=self.device)  # (N, 2)
        self.goal = torch.zeros(n, 2, dtype=dtype, device=self.device)  # (N, 2)
        self.steps = torch.zeros(n, dtype=torch.long, device=self.device)  # (N,) base steps in the episode
        self.reset()

    # ----------------------------------------------------------------------------- geometry
    def cell_of(self, xy: torch.Tensor) -> torch.Tensor:
        """Positions (..., 2) -> maze cells (..., 2) long (i, j), as OGBench's ``xy_to_ij``."""
        j = torch.floor((xy[..., 0] + OFFSET + MAZE_UNIT / 2) / MAZE_UNIT)
        i = torch.floor((xy[..., 1] + OFFSET + MAZE_UNIT / 2) / MAZE_UNIT)
        return torch.stack([i, j], dim=-1).long()

    def in_wall(self, xy: torch.Tensor) -> torch.Tensor:
        """(..., 2) -> (...,) bool: the point lies in a wall cell or outside the map."""
        ij = self.cell_of(xy)
        rows, cols = self.shape
        inside = (ij[..., 0] >= 0) & (ij[..., 0] < rows) & (ij[..., 1] >= 0) & (ij[..., 1] < cols)
        i = ij[..., 0].clamp(0, rows - 1)
        j = ij[..., 1].clamp(0, cols - 1)
        return ~inside | self.walls[i, j]

    def physics(self, pos: torch.Tensor, action: torch.Tensor, shortcut: bool = True) -> torch.Tensor:
        """One base step of the dynamics, no bookkeeping: (M, 2), (M, 2) -> (M, 2).

        Each wall box k the ball penetrates (by p_k, normal n_k pointing to the ball) asks for
        a push d with n_k . d >= (1 - c) p_k: alone, the push is exactly (1 - c) p_k n_k, the
        measured single-contact rule. With several contacts the push is the smallest d meeting
        all of them (a tiny 2-D quadratic program). Inside its cell the ball touches the 4
        side neighbours only on a face (an x or a y constraint: at most one of each) and the 4
        diagonal ones only at their corner (at most one corner within reach), so the program
        has at most 3 constraints and 4 candidate solutions, all computed in closed form. For
        a concave corner (two faces) this is the per-axis max of the two pushes; at the seam
        of two boxes forming a flat wall it is the face push alone, so the ball slides along
        the wall as in MuJoCo, where a per-axis max with the seam corner would snag it.
        shortcut=False: never skip the corner program on CPU (no data-dependent branch); a row's
        push is the same either way and whatever the other rows (CONFIG_VERSION 4)."""
        a = action.to(device=pos.device, dtype=pos.dtype).clamp(-1.0, 1.0)
        p = pos + ACTION_SCALE * a  # (M, 2)
        ij = self.cell_of(p)  # (M, 2)
        rows, cols = self.shape
        flat = ij[:, 0].clamp(0, rows - 1) * cols + ij[:, 1].clamp(0, cols - 1)  # (M,)
        nb = self._nbr_walls.index_select(0, flat)  # (M, 8): L, R, D, U, LD, RD, LU, RU
        centre = torch.stack([MAZE_UNIT * ij[:, 1] - OFFSET, MAZE_UNIT * ij[:, 0] - OFFSET], dim=-1).to(p.dtype)
        loc = p - centre  # (M, 2) in [-2, 2)
        h = MAZE_UNIT / 2
        keep = 1.0 - self.contact_residual
        # Faces: push f (M, 2) out of the left/right (x) and down/up (y) neighbours.
        lo = (BALL_RADIUS - (loc + h)).clamp_min(0) * nb[:, [0, 2]]  # (M, 2) into the left / down box
        hi = (BALL_RADIUS - (h - loc)).clamp_min(0) * nb[:, [1, 3]]  # (M, 2) into the right / up box
        f = keep * (lo - hi)  # (M, 2)
        # The corner of the diagonal neighbour within reach, if any.
        d = loc[:, None, :] - self._corners.to(p.dtype)  # (M, 4, 2)
        dist = torch.linalg.vector_norm(d, dim=-1)  # (M, 4)
        pen = (BALL_RADIUS - dist).clamp_min(0) * nb[:, 4:]  # (M, 4)
        pen, k = pen.max(dim=1)  # (M,)
        n = d.gather(1, k[:, None, None].expand(-1, 1, 2))[:, 0] / dist.gather(1, k[:, None]).clamp_min(1e-12)  # (M, 2)
        b = keep * pen  # (M,) corner constraint n . push >= b
        if shortcut and p.device.type == "cpu" and not bool((b > 0).any()):  # no corner: skip (no sync on GPU)
            return p + f
        ax, ay, ac = f[:, 0] != 0, f[:, 1] != 0, b > 0  # (M,) which constraints exist
        tiny = torch.full_like(b, 1e-12)
        ny = torch.where(n[:, 1].abs() > 1e-12, n[:, 1], tiny)
        nx = torch.where(n[:, 0].abs() > 1e-12, n[:, 0], tiny)
        cands = torch.stack(
            [
                f,  # the faces alone
                b[:, None] * n,  # the corner alone
                torch.stack([f[:, 0], (b - n[:, 0] * f[:, 0]) / ny], dim=-1),  # x face + corner
                torch.stack([(b - n[:, 1] * f[:, 1]) / nx, f[:, 1]], dim=-1),  # y face + corner
            ],
            dim=1,
        )  # (M, 4, 2)
        eps = 100 * torch.finfo(p.dtype).eps  # rounding slack of the feasibility checks
        ok = ~ax[:, None] | (cands[..., 0] * f[:, None, 0].sign() >= f[:, None, 0].abs() - eps)
        ok &= ~ay[:, None] | (cands[..., 1] * f[:, None, 1].sign() >= f[:, None, 1].abs() - eps)
        ok &= ~ac[:, None] | ((cands * n[:, None, :]).sum(-1) >= b[:, None] - eps)
        # The corner candidates exist only where there is a corner: without one the push is f,
        # the shortcut's and physics_numpy's answer, whatever the batch's other rows (a face
        # penetration below the slack eps would otherwise let the zero 'corner alone' win).
        ok &= torch.stack([torch.ones_like(ax), ac, ax & ac, ay & ac], dim=1)
        size = torch.where(
            ok, torch.linalg.vector_norm(cands, dim=-1), torch.full_like(ok, float("inf"), dtype=p.dtype)
        )
        best = size.argmin(dim=1)  # (M,)
        return p + cands.gather(1, best[:, None, None].expand(-1, 1, 2))[:, 0]

    def physics_generic(self, pos: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """The same step as ``physics``, written generically: every wall box among the 3 x 3
        neighbouring cells gives a constraint n_k . d >= (1 - c) p_k (closest point of the
        box), and the push d is the smallest one meeting all of them, found among the
        candidates with at most two binding constraints. Slower; kept as a check of ``physics``."""
        a = action.to(device=pos.device, dtype=pos.dtype).clamp(-1.0, 1.0)
        p = pos + ACTION_SCALE * a  # (M, 2)
        rows, cols = self.shape
        cells = self.cell_of(p)[:, None, :] + self._nbr[None]  # (M, 9, 2)
        inside = (cells[..., 0] >= 0) & (cells[..., 0] < rows) & (cells[..., 1] >= 0) & (cells[..., 1] < cols)
        wall = self.walls[cells[..., 0].clamp(0, rows - 1), cells[..., 1].clamp(0, cols - 1)] | ~inside  # (M, 9)
        centre = torch.stack([MAZE_UNIT * cells[..., 1] - OFFSET, MAZE_UNIT * cells[..., 0] - OFFSET], dim=-1).to(
            p.dtype
        )
        h = MAZE_UNIT / 2
        closest = torch.maximum(torch.minimum(p[:, None, :], centre + h), centre - h)  # (M, 9, 2)
        diff = p[:, None, :] - closest  # (M, 9, 2)
        dist = torch.linalg.vector_norm(diff, dim=-1)  # (M, 9)
        active = wall & (dist < BALL_RADIUS) & (dist > 0)  # (M, 9)
        n = diff / dist.clamp_min(1e-12)[..., None]  # (M, 9, 2)
        b = torch.where(active, (1.0 - self.contact_residual) * (BALL_RADIUS - dist), torch.zeros_like(dist))  # (M, 9)
        # candidates: no push, one binding constraint (9), two binding constraints (36)
        cands = [torch.zeros_like(p)[:, None, :], b[..., None] * n]
        for k in range(9):
            for l in range(k + 1, 9):
                nk, nl = n[:, k], n[:, l]  # (M, 2)
                det = nk[:, 0] * nl[:, 1] - nk[:, 1] * nl[:, 0]
                det = torch.where(det.abs() > 1e-12, det, torch.full_like(det, 1e-12))
                x = (b[:, k] * nl[:, 1] - b[:, l] * nk[:, 1]) / det
                y = (nk[:, 0] * b[:, l] - nl[:, 0] * b[:, k]) / det
                pair_ok = active[:, k] & active[:, l]
                cands.append(torch.where(pair_ok[:, None], torch.stack([x, y], -1), torch.zeros_like(p))[:, None, :])
        cands = torch.cat(cands, dim=1)  # (M, 46, 2)
        meets = (
            (cands[:, :, None, :] * n[:, None, :, :]).sum(-1) >= b[:, None, :] - 100 * torch.finfo(p.dtype).eps
        ) | ~active[:, None, :]
        ok = meets.all(dim=-1)  # (M, 46)
        size = torch.where(
            ok, torch.linalg.vector_norm(cands, dim=-1), torch.full_like(ok, float("inf"), dtype=p.dtype)
        )
        best = size.argmin(dim=1)
        return p + cands.gather(1, best[:, None, None].expand(-1, 1, 2))[:, 0]

    def wall_distance(self, xy: torch.Tensor) -> torch.Tensor:
        """(M, 2) -> (M,): distance from the point to the nearest wall box among the 3 x 3
        cells around it (0 inside a wall)."""
        rows, cols = self.shape
        cells = self.cell_of(xy)[:, None, :] + self._nbr[None]  # (M, 9, 2)
        inside = (cells[..., 0] >= 0) & (cells[..., 0] < rows) & (cells[..., 1] >= 0) & (cells[..., 1] < cols)
        wall = self.walls[cells[..., 0].clamp(0, rows - 1), cells[..., 1].clamp(0, cols - 1)] | ~inside
        centre = torch.stack([MAZE_UNIT * cells[..., 1] - OFFSET, MAZE_UNIT * cells[..., 0] - OFFSET], dim=-1).to(
            xy.dtype
        )
        h = MAZE_UNIT / 2
        closest = torch.maximum(torch.minimum(xy[:, None, :], centre + h), centre - h)
        dist = torch.linalg.vector_norm(xy[:, None, :] - closest, dim=-1)  # (M, 9)
        return torch.where(wall, dist, torch.full_like(dist, float("inf"))).amin(dim=1)

    def contacts(self, pos: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """(M, 2), (M, 2) -> (M,) long: number of wall boxes the ball penetrates after the
        increment of this step (0: a free move). Used by the agreement tests."""
        a = action.to(device=pos.device, dtype=pos.dtype).clamp(-1.0, 1.0)
        p = pos + ACTION_SCALE * a
        rows, cols = self.shape
        cells = self.cell_of(p)[:, None, :] + self._nbr[None]
        ci = cells[..., 0].clamp(0, rows - 1)
        cj = cells[..., 1].clamp(0, cols - 1)
        centre = torch.stack([MAZE_UNIT * cj - OFFSET, MAZE_UNIT * ci - OFFSET], dim=-1).to(p.dtype)
        h = MAZE_UNIT / 2
        closest = torch.maximum(torch.minimum(p[:, None, :], centre + h), centre - h)
        dist = torch.linalg.vector_norm(p[:, None, :] - closest, dim=-1)
        return (self.walls[ci, cj] & (dist < BALL_RADIUS)).sum(dim=1)

    # ------------------------------------------------------------------------------- tasks
    def sample_tasks(self, n: int, generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """n (start, goal) pairs by the reset protocol (``sample_tasks``), drawn from
        ``generator`` (default: the env's own); ((n, 2), (n, 2)) on the env's device."""
        g = self.generator if generator is None else generator
        start, goal = sample_tasks(self.free_cells, n, g, self.dtype)
        return start.to(self.device), goal.to(self.device)

    def reset(self) -> torch.Tensor:
        """New random episodes for every environment; returns the positions (N, 2)."""
        start, goal = self.sample_tasks(self.num_envs)
        self.pos, self.goal = start, goal
        self.steps = torch.zeros(self.num_envs, dtype=torch.long, device=self.device)
        return self.pos.clone()

    def reset_to(self, start_xy, goal_xy) -> torch.Tensor:
        """Set every environment's episode: start (N, 2) (or (2,), broadcast), goal likewise.
        The start must lie in a free cell. Returns the positions (N, 2)."""
        start = torch.as_tensor(start_xy, dtype=self.dtype, device=self.device).expand(self.num_envs, 2).clone()
        goal = torch.as_tensor(goal_xy, dtype=self.dtype, device=self.device).expand(self.num_envs, 2).clone()
        if not torch.isfinite(start).all() or not torch.isfinite(goal).all():
            raise UsageError("invalid start or goal: positions must be finite numbers")
        bad = self.in_wall(start)
        if bad.any():
            xy = start[bad.nonzero()[0, 0]].tolist()
            raise UsageError(f"invalid start {tuple(round(v, 4) for v in xy)}: inside a wall of {self.map_name!r}")
        self.pos, self.goal = start, goal
        self.steps = torch.zeros(self.num_envs, dtype=torch.long, device=self.device)
        return self.pos.clone()

    # -------------------------------------------------------------------------------- step
    def step(self, action) -> StepResult:
        """One base step of every environment; action (N, 2), clipped to [-1, 1]."""
        return self.step_repeat(action, 1)

    def step_repeat(self, action, k: int) -> StepResult:
        """Apply ``action`` for up to k base steps (action repetition). An environment stops
        early when its episode ends (success or time limit, counted in base steps); the
        result describes the last state reached. k = 1 is ``step``."""
        a = torch.as_tensor(action, device=self.device).detach().to(self.dtype)
        if a.shape != (self.num_envs, 2):
            raise UsageError(f"invalid action shape {tuple(a.shape)}: expected ({self.num_envs}, 2)")
        a = a.clamp(-1.0, 1.0)
        pos, goal, steps = self.pos, self.goal, self.steps
        if self.device.type == "cpu" and self.numpy_on_cpu:  # the same loop in NumPy: less overhead per operation
            pos, steps, success, truncated = self._repeat_numpy(pos, goal, steps, a, int(k))
        else:
            active = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)  # (N,)
            success = torch.zeros_like(active)
            truncated = torch.zeros_like(active)
            for _ in range(int(k)):
                pos = torch.where(active[:, None], self.physics(pos, a), pos)  # (N, 2)
                steps = steps + active.long()
                hit = active & (torch.linalg.vector_norm(pos - goal, dim=-1) <= GOAL_TOL)
                out = active & ~hit & (steps >= self.max_steps)
                success |= hit
                truncated |= out
                active = active & ~hit & ~out
        final = pos
        done = success | truncated
        obs = final
        if self.auto_reset:
            if self.device.type == "cpu":  # draw only for the finished environments
                idx = done.nonzero().squeeze(1)
                if idx.numel():
                    new_start, new_goal = self.sample_tasks(idx.numel())
                    obs = final.index_put((idx,), new_start)
                    self.goal = goal.index_put((idx,), new_goal)
                    steps = steps.index_put((idx,), torch.zeros_like(idx))
            else:  # draw for every environment each step: no host-device sync
                new_start, new_goal = self.sample_tasks(self.num_envs)
                obs = torch.where(done[:, None], new_start, final)
                self.goal = torch.where(done[:, None], new_goal, goal)
                steps = torch.where(done, torch.zeros_like(steps), steps)
        self.pos, self.steps = obs, steps
        return StepResult(
            obs=obs.clone(),
            final_obs=final,
            reward=success.to(self.dtype),
            terminated=success,
            truncated=truncated,
            success=success,
            goal=goal,
        )

    def step_masked(
        self,
        action: torch.Tensor,
        k: torch.Tensor,
        kmax: int,
        max_steps: torch.Tensor,
        new_start: torch.Tensor | None = None,
        new_goal: torch.Tensor | None = None,
        path: bool = False,
    ) -> StepResult:
        """A per-environment action repeat with no host sync: environment m applies its action
        for up to k[m] base steps (k (N,) long, kmax = max(k) a Python int), stops early at
        success or at its time limit max_steps (N,) long, as ``step_repeat``; every
        environment runs the same kmax masked base steps (the torch loop on every device).
        Finished environments restart at new_start/new_goal (N, 2) (drawn by the caller for
        every environment; None: no reset). path=True also returns every base step's position
        (``StepResult.path_obs``, ``path_active``), for coverage along the path; it reads the
        positions only, so every other field is the same bits. Used by the device-resident
        trainer."""
        a = action.detach().to(self.dtype).clamp(-1.0, 1.0)  # (N, 2)
        pos, goal, steps = self.pos, self.goal, self.steps
        active = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        success = torch.zeros_like(active)
        truncated = torch.zeros_like(active)
        # On CPU (a data-dependent branch costs no device sync) skip the corner program of a base
        # step where no environment touches a corner: the same bits (tests/test_envs.py), about
        # half the operations of most base steps; never while torch.compile traces.
        shortcut = self.cpu_corner_shortcut and self.device.type == "cpu" and not torch.compiler.is_compiling()
        trace_pos, trace_act = [], []
        for j in range(int(kmax)):
            active = active & (k > j)
            pos = torch.where(active[:, None], self.physics(pos, a, shortcut=shortcut), pos)
            if path:
                trace_pos.append(pos)
                trace_act.append(active)
            steps = steps + active.long()
            hit = active & (torch.linalg.vector_norm(pos - goal, dim=-1) <= GOAL_TOL)
            out = active & ~hit & (steps >= max_steps)
            success = success | hit
            truncated = truncated | out
            active = active & ~hit & ~out
        final = pos
        done = success | truncated
        obs = final
        if new_start is not None:
            obs = torch.where(done[:, None], new_start.to(self.dtype), final)
            self.goal = torch.where(done[:, None], new_goal.to(self.dtype), goal)
            steps = torch.where(done, torch.zeros_like(steps), steps)
        self.pos, self.steps = obs, steps
        return StepResult(
            obs=obs,
            final_obs=final,
            reward=success.to(self.dtype),
            terminated=success,
            truncated=truncated,
            success=success,
            goal=goal,
            path_obs=torch.stack(trace_pos) if path else None,
            path_active=torch.stack(trace_act) if path else None,
        )

    def _repeat_numpy(self, pos, goal, steps, a, k: int):
        """``step_repeat``'s loop on CPU tensors through NumPy views (same numbers as the torch
        loop up to float rounding; ``tests/test_envs.py`` checks it)."""
        p, g, act = pos.numpy().copy(), goal.numpy(), a.numpy()
        st = steps.numpy().copy()
        n = p.shape[0]
        active = np.ones(n, dtype=bool)
        success = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        for _ in range(k):
            idx = np.flatnonzero(active) if not active.all() else None
            if idx is None:
                p = self.physics_numpy(p, act)
                st += 1
                live_p, live_st = p, st
            else:
                if idx.size == 0:
                    break
                p[idx] = self.physics_numpy(p[idx], act[idx])
                st[idx] += 1
                live_p, live_st = p[idx], st[idx]
            d = live_p - (g if idx is None else g[idx])
            hit = (d * d).sum(axis=1) <= GOAL_TOL**2
            out = ~hit & (live_st >= self.max_steps)
            where = np.arange(n) if idx is None else idx
            success[where[hit]] = True
            truncated[where[out]] = True
            active[where[hit | out]] = False
        return torch.from_numpy(p), torch.from_numpy(st), torch.from_numpy(success), torch.from_numpy(truncated)

    def physics_numpy(self, pos: np.ndarray, action: np.ndarray) -> np.ndarray:
        """``physics`` in NumPy (CPU): (M, 2), (M, 2) already clipped -> (M, 2)."""
        dt = pos.dtype
        p = pos + dt.type(ACTION_SCALE) * action
        h = MAZE_UNIT / 2
        j = np.floor((p[:, 0] + (OFFSET + h)) / MAZE_UNIT).astype(np.int64)
        i = np.floor((p[:, 1] + (OFFSET + h)) / MAZE_UNIT).astype(np.int64)
        rows, cols = self.shape
        np.clip(i, 0, rows - 1, out=i)
        np.clip(j, 0, cols - 1, out=j)
        nb = self._nbr_walls_np[i * cols + j]  # (M, 8)
        loc = p - np.stack([MAZE_UNIT * j - OFFSET, MAZE_UNIT * i - OFFSET], axis=1).astype(dt)  # (M, 2)
        keep = dt.type(1.0 - self.contact_residual)
        lo = np.maximum(BALL_RADIUS - (loc + h), 0) * nb[:, [0, 2]]
        hi = np.maximum(BALL_RADIUS - (h - loc), 0) * nb[:, [1, 3]]
        f = (keep * (lo - hi)).astype(dt)  # (M, 2) face pushes
        d = loc[:, None, :] - self._corners_np  # (M, 4, 2)
        dist = np.sqrt((d * d).sum(axis=-1))  # (M, 4)
        pen = np.maximum(BALL_RADIUS - dist, 0) * nb[:, 4:]  # (M, 4)
        rows_c = np.flatnonzero((pen > 0).any(axis=1))
        out = p + f
        if rows_c.size == 0:
            return out.astype(dt)
        # the few balls near a wall corner: the 2-D program of ``physics``
        out[rows_c] = self.physics(torch.from_numpy(pos[rows_c]), torch.from_numpy(action[rows_c])).numpy()
        return out.astype(dt)

    def __repr__(self) -> str:
        return f"PointMaze({self.map_name!r}, num_envs={self.num_envs}, device={str(self.device)!r})"


class ActionRepeat:
    """Action repetition: one agent step applies the action for k base steps of ``base_env``,
    stops early at success (the reward is then 1) or at the time limit (counted in base
    steps: 1000 for every k), and shows the agent only the state after the k-th (or last)
    base step. Same API as ``PointMaze``."""

    def __init__(self, base_env: PointMaze, k: int):
        if int(k) < 1:
            raise UsageError(f"invalid k {k!r}: must be an integer >= 1")
        self.base_env = base_env
        self.k = int(k)

    def step(self, action) -> StepResult:
        return self.base_env.step_repeat(action, self.k)

    def __getattr__(self, name):
        if name in ("base_env", "k"):
            raise AttributeError(name)
        return getattr(self.base_env, name)

    def __repr__(self) -> str:
        return f"ActionRepeat({self.base_env!r}, k={self.k})"
