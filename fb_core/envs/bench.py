"""Base steps per second of the batched torch point maze against one OGBench MuJoCo
environment, measured in the same run (``cli.py env bench``, ``benchmarks/env_bench.py``)."""

from __future__ import annotations

import time

import numpy as np
import torch

from fb_core.envs.pointmaze import PointMaze


def _rate(step, n_envs: int, min_seconds: float, min_steps: int = 20) -> float:
    """Environment steps per second of ``step()`` (n_envs per call), run for min_seconds."""
    for _ in range(3):
        step()  # warm-up
    steps, start = 0, time.perf_counter()
    while True:
        step()
        steps += 1
        elapsed = time.perf_counter() - start
        if steps >= min_steps and elapsed >= min_seconds:
            return steps * n_envs / elapsed


def torch_rate(map_name: str, n: int, device="cpu", min_seconds: float = 1.0, seed: int = 0) -> float:
    env = PointMaze(map_name, num_envs=n, device=device, seed=seed)
    g = torch.Generator(device=env.device).manual_seed(seed)
    actions = torch.rand(64, n, 2, generator=g, device=env.device) * 2 - 1  # (64, N, 2)
    t = [0]

    def step():
        env.step(actions[t[0] % 64])
        t[0] += 1
        if env.device.type == "cuda":
            torch.cuda.synchronize()

    return _rate(step, n, min_seconds)


def ogbench_rate(map_name: str, min_seconds: float = 1.0, seed: int = 0) -> float:
    """One unwrapped OGBench env (no gymnasium wrappers: its fastest), random actions, reset
    at the 1000-step time limit."""
    from fb_core.envs.ogbench_backend import make_raw_env

    env = make_raw_env(map_name)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(1000, 2))
    t = [0]

    def step():
        env.step(actions[t[0] % 1000])
        t[0] += 1
        if t[0] % 1000 == 0:
            env.reset()

    return _rate(step, 1, min_seconds, min_steps=200)


def bench(
    map_name: str = "maze", ns=(1, 256, 4096), device="cpu", min_seconds: float = 1.0, threads: int | None = 1
) -> dict:
    """Steps per second of the batched backend at each N and of one OGBench env, same run.
    ``threads``: torch intra-op threads during the measurement (None: leave as is)."""
    before = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(int(threads))
    try:
        device = torch.device(device)
        ns = list(ns)
        if device.type == "cuda" and 65536 not in ns:
            ns.append(65536)
        rates = {str(n): torch_rate(map_name, n, device, min_seconds) for n in ns}
        og = ogbench_rate(map_name, min_seconds)
    finally:
        torch.set_num_threads(before)
    ref_n = "4096" if "4096" in rates else str(max(ns))
    return {
        "map": map_name,
        "device": str(device),
        "torch_threads": threads if threads is not None else before,
        "torch_steps_per_s": rates,
        "ogbench_steps_per_s": og,
        "speedup_vs_ogbench": rates[ref_n] / og,
        "speedup_at_n": int(ref_n),
        "unit": "base environment steps per second",
    }


def format_table(result: dict) -> str:
    og = result["ogbench_steps_per_s"]
    lines = [
        (
            f"map {result['map']}, device {result['device']}, torch threads {result['torch_threads']}; "
            "base steps per second"
        ),
        f"{'backend':<28}{'steps/s':>14}{'x one OGBench env':>20}",
        f"{'OGBench (MuJoCo), 1 env':<28}{og:>14,.0f}{1.0:>20.1f}",
    ]
    for n, r in result["torch_steps_per_s"].items():
        lines.append(f"{'torch batched, N = ' + n:<28}{r:>14,.0f}{r / og:>20.1f}")
    lines.append(f"speedup_vs_ogbench (N = {result['speedup_at_n']}): {result['speedup_vs_ogbench']:.1f}x")
    return "\n".join(lines)
