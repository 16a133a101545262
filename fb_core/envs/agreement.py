"""Agreement of the batched torch model with OGBench's MuJoCo point maze, as numbers (for the
book page; ``tests/test_envs.py`` asserts the same quantities)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from fb_core.envs.pointmaze import CONTACT_RESIDUAL, PointMaze


@dataclass(frozen=True)
class AgreementSettings:
    """The environments page's sample sizes per profile (data, not code paths)."""

    n_states: int  # one-step checks against MuJoCo per map
    n_pairs: int  # start / goal pairs drawn per map for the figure


#: reduced and extended: a few seconds; full: ten times more states
AGREEMENT_SETTINGS = {
    "reduced": AgreementSettings(600, 12),
    "extended": AgreementSettings(600, 12),
    "full": AgreementSettings(6000, 30),
}


def agreement_settings(profile: str) -> AgreementSettings:
    from fb_core import validate

    return AGREEMENT_SETTINGS[validate.choice("profile", profile, tuple(AGREEMENT_SETTINGS))]


F64 = torch.float64


def valid_states(env: PointMaze, n: int, seed: int, near_fraction: float = 0.5):
    """n reachable positions (free cell, at most the resting overlap with a wall), a fraction
    of them within 0.2 of a wall, and uniform actions in [-1, 1]: ((n, 2), (n, 2)) float64."""
    g = torch.Generator().manual_seed(seed)
    b = env.bounds
    low = torch.tensor([b[0], b[2]], dtype=F64)
    span = torch.tensor([b[1] - b[0], b[3] - b[2]], dtype=F64)
    xy = torch.rand(40 * n, 2, generator=g, dtype=F64) * span + low
    rest = 0.2 * CONTACT_RESIDUAL / (1 - CONTACT_RESIDUAL)
    dist = env.wall_distance(xy)
    ok = ~env.in_wall(xy) & (dist >= 0.7 - rest)
    near = dist < 0.9
    n_near = int(round(near_fraction * n))
    xy = torch.cat([xy[ok & near][:n_near], xy[ok & ~near][: n - n_near]])
    a = torch.rand(len(xy), 2, generator=g, dtype=F64) * 2 - 1
    return xy, a


def one_step_agreement(map_name: str, n: int = 1000, seed: int = 0) -> dict:
    """One step from the same states with the same actions in both backends; the max-norm
    error grouped by the number of wall boxes touched: {contacts: (count, mean, max)}."""
    from fb_core.envs.ogbench_backend import make_raw_env, step_from

    env = PointMaze(map_name, num_envs=1, dtype=F64)
    raw = make_raw_env(map_name)
    raw.reset(seed=seed)
    xy, a = valid_states(env, n, seed)
    ours = env.physics(xy, a).numpy()
    mj = np.stack([step_from(raw, x, u) for x, u in zip(xy.numpy(), a.numpy())])
    err = np.abs(ours - mj).max(axis=1)
    contacts = np.minimum(env.contacts(xy, a).numpy(), 2)
    out = {}
    for c, label in ((0, "0"), (1, "1"), (2, "2+")):
        sel = contacts == c
        out[label] = (
            int(sel.sum()),
            float(err[sel].mean()) if sel.any() else float("nan"),
            float(err[sel].max()) if sel.any() else float("nan"),
        )
    return out


def open_loop(map_name: str, start, actions: torch.Tensor) -> dict:
    """The same action sequence (T, 2) from the same start through both backends, no goal:
    both trajectories (T, 2) and the largest distance between them."""
    from fb_core.envs.ogbench_backend import OGBenchPointMaze

    kw = dict(num_envs=1, dtype=F64, max_steps=10**12, auto_reset=False)
    far = torch.tensor([[1e6, 1e6]], dtype=F64)
    start = torch.tensor([start], dtype=F64)
    ours, ref = PointMaze(map_name, **kw), OGBenchPointMaze(map_name, **kw)
    ours.reset_to(start, far)
    ref.reset_to(start, far)
    t_ours = torch.stack([ours.step(a[None]).final_obs[0] for a in actions]).numpy()
    t_ref = torch.stack([ref.step(a[None]).final_obs[0] for a in actions]).numpy()
    return {"torch": t_ours, "ogbench": t_ref, "max_distance": float(np.linalg.norm(t_ours - t_ref, axis=1).max())}


def held_random_actions(steps: int, hold: int, seed: int) -> torch.Tensor:
    """(steps, 2) uniform actions, each held for ``hold`` base steps."""
    g = torch.Generator().manual_seed(seed)
    a = torch.rand(-(-steps // hold), 2, generator=g, dtype=F64) * 2 - 1
    return a.repeat_interleave(hold, dim=0)[:steps]
