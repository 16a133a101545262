"""A small, deterministic stand-in for ``fb_core.train`` with the same contract
(``config_to_dict``, ``config_from_dict``, ``shape_key``, ``train_runs``), so that the run
store, the executors and the analysis layer are tested in milliseconds without training
networks. It is a real (if tiny) training loop: a seeded random walk of a "success rate"
drifting towards a k-dependent target, checkpointed every ``checkpoint_every`` steps with
its full RNG state, so that a killed run resumes to the same numbers as an uninterrupted one.

Set ``FB_SYNTHETIC_STEP_SLEEP`` (seconds per step) to slow it down for kill tests, and
``FB_SYNTHETIC_FAIL_K`` to a k to make runs with that k raise; each
call appends a line to ``train_calls.log`` in the run folder so tests can count restarts."""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from fb_core.io import atomic_write_json, atomic_write_text, read_json


@dataclass(frozen=True)
class SyntheticConfig:
    env: str = "four-rooms"  # maze name
    obs: str = "state"  # input type
    k: int = 1  # action repeat
    gamma: float = 0.95  # nominal discount of the k-repeat MDP
    d: int = 50  # embedding dimension (the shape key)
    seed: int = 0  # random seed
    steps: int = 20  # training steps
    checkpoint_every: int = 5  # steps between checkpoints
    eval_every: int = 5  # steps between metric rows
    warmup_steps: int = 0  # accepted for the profiles' points (equal_base_steps); not simulated
    lr_f: float = 3e-4  # learning rates, accepted for the profiles' points (the rungs' rate); not simulated
    lr_b: float = 3e-4
    lr_actor: float = 3e-4
    # accepted for the long rung's image study (issue 41: its frames, batch and shift pad); not simulated
    batch_size: int = 256
    pixel_size: int = 64
    aug_pad: int = 4


def config_to_dict(cfg: SyntheticConfig) -> dict:
    return asdict(cfg)


def config_from_dict(d: dict) -> SyntheticConfig:
    names = {f.name for f in fields(SyntheticConfig)}
    unknown = set(d) - names
    if unknown:
        raise ValueError(f"unknown synthetic config fields {sorted(unknown)}")
    return SyntheticConfig(**d)


def make_config(profile: str = "reduced", **overrides) -> SyntheticConfig:
    """The synthetic trainer ignores the profile name: its defaults are tiny already."""
    return config_from_dict(overrides)


def shape_key(cfg: SyntheticConfig) -> tuple:
    return (cfg.env, cfg.obs, cfg.d, cfg.steps)


def _target(cfg: SyntheticConfig) -> float:
    # success peaks at k = 10 and falls at k = 50; a high gamma hurts
    bonus = 0.5 * math.exp(-((math.log(cfg.k) - math.log(10)) ** 2) / 2.0)
    return 0.1 + bonus - (0.2 if cfg.gamma > 0.99 else 0.0)


def _train_one(cfg: SyntheticConfig, run_dir: Path, log) -> dict:
    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_json(run_dir / "config.json", config_to_dict(cfg))
    ckpt_path = run_dir / "checkpoint.json"
    if ckpt_path.exists():
        ckpt = read_json(ckpt_path)
        step, value, rows = ckpt["step"], ckpt["value"], ckpt["rows"]
        rng = np.random.default_rng()
        rng.bit_generator.state = ckpt["rng"]
    else:
        step, value, rows = 0, 0.0, []
        rng = np.random.default_rng(cfg.seed)
    with open(run_dir / "train_calls.log", "a", encoding="utf-8") as fh:
        fh.write(f"start {step}\n")
    sleep = float(os.environ.get("FB_SYNTHETIC_STEP_SLEEP", "0"))
    target = _target(cfg)
    if os.environ.get("FB_SYNTHETIC_FAIL_K") == str(cfg.k):  # tests: a trainer that crashes
        raise RuntimeError(f"synthetic failure at k={cfg.k}")
    while step < cfg.steps:
        value += 0.3 * (target - value) + 0.02 * float(rng.standard_normal())
        step += 1
        if sleep:
            time.sleep(sleep)
        if step % cfg.eval_every == 0 or step == cfg.steps:
            rate = min(max(value, 0.0), 1.0)  # a rate, as the real trainer's (the return is the success rate)
            rows.append({"step": step, "success_rate": rate, "episodic_return": rate})
        if step % cfg.checkpoint_every == 0 or step == cfg.steps:
            atomic_write_text(run_dir / "metrics.jsonl", "".join(json.dumps(r) + "\n" for r in rows))
            atomic_write_json(ckpt_path, {"step": step, "value": value, "rows": rows, "rng": rng.bit_generator.state})
    summary = {
        "k": cfg.k,
        "gamma": cfg.gamma,
        "d": cfg.d,
        "seed": cfg.seed,
        "steps": cfg.steps,
        "success_rate": min(max(value, 0.0), 1.0),
        "random_success_rate": min(0.02 * cfg.k**0.5, 1.0),
        "episodic_return": min(max(value, 0.0), 1.0),
        "coverage": min(0.5 + 0.01 * cfg.k, 1.0),
        "diverged": bool(cfg.gamma >= 0.999 and cfg.k == 1 and cfg.seed == 2),
        # the Bellman error a seed's own (a part in 1,000 per seed), as a real run's diagnostics are: runs of one
        # point with equal rates would otherwise carry identical metrics, a copied run (claims.check_table)
        "diverged_step": None,
        "bellman_error": cfg.gamma / (1 - cfg.gamma) * 0.01 * cfg.d / 50 * (1 + 0.001 * cfg.seed),
        "normalized_bellman_error": 0.1 / cfg.k,
        "stable_rank": 1.0 + 10.0 / cfg.k,
        "spectral_entropy": 1.0 / (1 + math.log(cfg.k)),
        "mean_abs_q": 1.0,
    }
    atomic_write_json(run_dir / "summary.json", summary)
    log(f"synthetic run {run_dir.name} finished at step {step}")
    return summary


def train_runs(configs, run_dirs, *, device="cpu", progress=True, log=print) -> list[dict]:
    """Trains each config (sequentially: it is a stand-in) into its run_dir; resumes."""
    return [_train_one(cfg, Path(rd), log) for cfg, rd in zip(configs, run_dirs)]
