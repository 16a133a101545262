"""Coverage of a maze by uniform random actions, measured as the trainer measures an agent's:
the share of free cells reached by a move (reset starts not counted), at the trainer's
coverage checkpoints (coverage_checkpoints), with the trainer's episode
protocol (uniform start and goal cells, an episode ends at the goal or after max_steps base
steps). It calibrates claim 13's rule before any FB run is seen: the checkpoints at which
random actions at k = 1 cover a quarter, a half and three quarters of the maze are where the
rule compares the coverage of the k values (fb_core.experiments.profiles.COVERAGE_CHECKPOINTS)."""

from __future__ import annotations

import numpy as np
import torch

from fb_core.envs.pointmaze import MAX_STEPS, PointMaze


def coverage_checkpoints(total_base_steps: int) -> list[int]:
    """The base environment steps (of one member, all its environments together) at which the
    trainer records its coverage curve: every 1,000 up to 100,000, every 10,000 up to 1,000,000,
    then every 100,000 (about 700 points for the paper's 1e6 updates at k = 50). The same grid
    for every k, so curves of different k compare at equal base steps."""
    out, b = [], 0
    while True:
        b += 1_000 if b < 100_000 else 10_000 if b < 1_000_000 else 100_000
        if b > total_base_steps:
            return out
        out.append(b)


#: The shares of the maze at which claim 13 compares coverage (a quarter, half, three quarters).
COVERAGE_SHARES = (0.25, 0.50, 0.75)


def random_coverage_curve(
    map_name: str,
    base_steps: int,
    k: int = 1,
    seeds: int = 5,
    seed: int = 0,
    max_steps: int = MAX_STEPS,
    stop_at: float | None = None,
) -> tuple[list[int], np.ndarray]:
    """Uniform random actions in [-1, 1]^2, each held for k base steps, in `seeds` independent
    environments (one row each) for `base_steps` base steps (or until the mean coverage over
    the rows reaches `stop_at`). Returns (the checkpoints of coverage_checkpoints(base_steps)
    reached, coverage (seeds, C) at each)."""
    env = PointMaze(map_name, num_envs=seeds, seed=seed, max_steps=max_steps)
    gen = torch.Generator().manual_seed(seed + 1)
    rows, cols = env.shape
    free = np.zeros(rows * cols, dtype=bool)
    fc = env.free_cells.numpy()
    free[fc[:, 0] * cols + fc[:, 1]] = True
    visited = np.zeros((seeds, rows * cols), dtype=bool)
    at = coverage_checkpoints(base_steps)
    out = np.zeros((seeds, len(at)))
    done_steps, i = 0, 0
    while i < len(at):
        action = torch.rand(seeds, 2, generator=gen, dtype=env.dtype) * 2.0 - 1.0
        res = env.step_repeat(action, k)
        ij = env.cell_of(res.final_obs).numpy()
        flat = ij[:, 0].clip(0, rows - 1) * cols + ij[:, 1].clip(0, cols - 1)
        visited[np.arange(seeds), flat] = True
        done_steps += k
        while i < len(at) and at[i] <= done_steps:
            out[:, i] = (visited & free).sum(1) / free.sum()
            i += 1
            if stop_at is not None and out[:, i - 1].mean() >= stop_at:
                return at[:i], out[:, :i]
    return at, out


def checkpoints_at_shares(
    map_name: str, base_steps: int, shares=COVERAGE_SHARES, seeds: int = 5, seed: int = 0
) -> dict[float, int | None]:
    """For each share, the first checkpoint at which random actions at k = 1 cover at least
    that share of the maze's free cells (mean over `seeds` environments), or None if they do
    not within `base_steps`."""
    at, cov = random_coverage_curve(map_name, base_steps, k=1, seeds=seeds, seed=seed, stop_at=max(shares))
    mean = cov.mean(0)
    return {s: next((b for b, m in zip(at, mean) if m >= s), None) for s in shares}
