"""The random-action floor of the success rate (issue 38): uniform random actions in [-1, 1]^2, one
per agent step, each held for k base steps, on `episodes` evaluation episodes of the trainer's
protocol (start and goal cells drawn as the evaluation draws them, the same time limit in base
steps, a goal crossed during a repeat counts). The trainer's own baseline (``random_success_rate``
in every run's metrics) uses the run's 50 evaluation episodes, whose standard error (about 0.04)
is as large as the differences across k; this one uses at least 1,000 episodes and gives a 95 %
Wilson interval, so the floor can carry a verdict (claims.excess_reading).

No network: the cost is the maze's physics, about a second per (map, k) at 2,000 episodes."""

from __future__ import annotations

import torch

from fb_core.envs.pointmaze import MAX_STEPS

#: Episodes of each floor in the committed table: at p = 0.2 the 95 % interval is about +-0.018.
FLOOR_EPISODES = 2_000
FLOOR_SEED = 2026  # the floor's own episodes and actions (not the runs' evaluation seed)


def random_floor(
    env: str, k: int, episodes: int = FLOOR_EPISODES, max_steps: int = MAX_STEPS, seed: int = FLOOR_SEED
) -> dict:
    """Random actions held k base steps on `episodes` fresh evaluation episodes of map `env`:
    {"env", "k", "episodes", "successes", "success_rate", "ci" [lo, hi] (95 %, Wilson),
    "episodic_return" (= success_rate: one reward at the goal, then the episode ends)}."""
    from scipy import stats

    from fb_core.train.evaluation import derive_seed, eval_tasks, run_episodes_device

    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    starts, goals = eval_tasks(env, episodes, derive_seed(seed, k))
    gen = torch.Generator().manual_seed(derive_seed(seed, 999, k))

    def policy(t, obs, running):
        return torch.rand(1, episodes, 2, generator=gen) * 2.0 - 1.0

    with torch.no_grad():
        out = run_episodes_device(env, [int(k)], max_steps, starts, goals, policy, check_every=1 << 30)
    s = int(out["success"].sum())
    ci = stats.binomtest(s, episodes).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = ci.low, ci.high
    return {
        "env": env,
        "k": int(k),
        "episodes": int(episodes),
        "successes": s,
        "success_rate": s / episodes,
        "ci": [round(float(lo), 6), round(float(hi), 6)],
        "episodic_return": float(out["ret"].mean()),
    }
