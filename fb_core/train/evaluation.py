"""Evaluation of a population on shared episodes, and the random-action baseline.

Protocol (paper, appendix "Hyperparameters": 50 episodes with random start and goal): the
episodes are `eval_episodes` (start, goal) pairs drawn once from `eval_seed` by the maze's
reset protocol (two distinct free cells plus noise), the SAME for every agent and every k.
Each agent acts with its deterministic actor mu(s, z), z = proj(B(goal)) (goal inference),
in the k-repeat environment, until success or the time limit (`max_steps` base steps, the
same for every k). Return = the sum of the sparse rewards (1 at the goal, the episode then
ends), so it equals the success indicator per episode; both are reported.

Random baseline: uniform random actions in [-1, 1]^2, one per agent step, so each is held for
k base steps, on the same episodes (seeded by eval_seed and k).
"""

from __future__ import annotations

import math

import numpy as np
import torch

from fb_core.envs import ActionRepeat, PointMaze


def derive_seed(*parts: int) -> int:
    """A 63-bit seed from integers (numpy SeedSequence): independent streams per purpose."""
    return int(np.random.SeedSequence([int(p) for p in parts]).generate_state(2, dtype=np.uint64)[0] >> np.uint64(1))


def eval_tasks(env_name: str, n: int, seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    """The shared evaluation episodes: (start (n, 2), goal (n, 2)) on CPU."""
    env = PointMaze(env_name, num_envs=1, seed=0)
    return env.sample_tasks(n, torch.Generator().manual_seed(derive_seed(seed, 777)))


def run_episodes(
    env_name: str, ks: list[int], max_steps: int, starts: torch.Tensor, goals: torch.Tensor, policy
) -> dict[str, torch.Tensor]:
    """Run G agents (one k each) on the same E episodes. policy(t, obs (G, E, 2), active (G,))
    -> actions (G, E, 2). Returns success (G, E) bool, ret (G, E) float, length (G, E) agent
    steps."""
    G, E = len(ks), starts.shape[0]
    envs = [ActionRepeat(PointMaze(env_name, num_envs=E, seed=0, max_steps=max_steps, auto_reset=False), k) for k in ks]
    obs = torch.stack([e.reset_to(starts, goals) for e in envs])  # (G, E, 2)
    done = torch.zeros(G, E, dtype=torch.bool)
    success = torch.zeros(G, E, dtype=torch.bool)
    ret = torch.zeros(G, E)
    length = torch.zeros(G, E, dtype=torch.long)
    horizon = [math.ceil(max_steps / k) for k in ks]
    for t in range(max(horizon)):
        running = torch.tensor([t < h for h in horizon]) & ~done.all(dim=1)  # (G,)
        if not running.any():
            break
        act = policy(t, obs, running)  # (G, E, 2)
        for g in range(G):
            if not running[g]:
                continue
            res = envs[g].step(act[g])
            live = ~done[g]
            ret[g] += torch.where(live, res.reward, torch.zeros_like(res.reward))
            success[g] |= live & res.success
            length[g] += live.long()
            done[g] |= live & (res.terminated | res.truncated)
            obs[g] = res.final_obs
    return {"success": success, "ret": ret, "length": length}


def run_episodes_device(
    env_name: str,
    ks: list[int],
    max_steps: int,
    starts: torch.Tensor,
    goals: torch.Tensor,
    policy,
    device="cpu",
    check_every: int = 16,
) -> dict[str, torch.Tensor]:
    """`run_episodes` with every member's E episodes in one PointMaze of G * E environments on
    `device`, stepped with a per-environment k by masking (`PointMaze.step_masked`): one
    batched step for the population per agent step (no Python loop over members). The host
    reads a value only every `check_every` agent steps (all episodes done: stop early).
    policy(t, obs (G, E, 2), None) -> actions (G, E, 2) on the device. Returns success (G, E)
    bool, ret (G, E) float, length (G, E) agent steps, on the device."""
    device = torch.device(device)
    G, E = len(ks), starts.shape[0]
    env = PointMaze(env_name, num_envs=G * E, seed=0, max_steps=max_steps, auto_reset=False, device=device)
    env.reset_to(starts.to(device).repeat(G, 1), goals.to(device).repeat(G, 1))
    k_env = torch.tensor(ks, device=device).repeat_interleave(E)  # (G*E,)
    horizon = torch.tensor([math.ceil(max_steps / k) for k in ks], device=device).repeat_interleave(E)  # (G*E,)
    max_env = torch.full((G * E,), max_steps, dtype=torch.long, device=device)
    done = torch.zeros(G * E, dtype=torch.bool, device=device)
    success = torch.zeros_like(done)
    ret = torch.zeros(G * E, device=device)
    length = torch.zeros(G * E, dtype=torch.long, device=device)
    obs = env.pos.reshape(G, E, 2)
    hs = [math.ceil(max_steps / k) for k in ks]
    for t in range(max(hs)):
        live = ~done & (t < horizon)  # (G*E,)
        act = policy(t, obs, None).reshape(G * E, 2)
        kmax = max(k for k, h in zip(ks, hs) if t < h)  # members past their horizon need no base step
        res = env.step_masked(act, torch.where(live, k_env, torch.zeros_like(k_env)), kmax, max_env)
        ret += torch.where(live, res.reward, torch.zeros_like(res.reward))
        success |= live & res.success
        length += live.long()
        done |= live & (res.terminated | res.truncated)
        obs = res.final_obs.reshape(G, E, 2)
        if (t + 1) % check_every == 0 and bool((done | (t + 1 >= horizon)).all()):
            break
    return {"success": success.reshape(G, E), "ret": ret.reshape(G, E), "length": length.reshape(G, E)}


_RANDOM_CACHE: dict = {}


def random_baseline(
    env_name: str, k: int, max_steps: int, starts: torch.Tensor, goals: torch.Tensor, seed: int
) -> dict[str, float]:
    """Success rate and mean return of uniform random actions held for k steps (cached)."""
    key = (env_name, k, max_steps, seed, starts.numpy().tobytes(), goals.numpy().tobytes())
    if key not in _RANDOM_CACHE:
        gen = torch.Generator().manual_seed(derive_seed(seed, 999, k))
        E = starts.shape[0]

        def policy(t, obs, running):
            return torch.rand(1, E, 2, generator=gen) * 2.0 - 1.0

        out = run_episodes(env_name, [k], max_steps, starts, goals, policy)
        _RANDOM_CACHE[key] = {
            "random_success_rate": float(out["success"].float().mean()),
            "random_episodic_return": float(out["ret"].mean()),
        }
    return dict(_RANDOM_CACHE[key])
