"""The one entry point the experiments layer uses: `train_runs`."""

from __future__ import annotations

import pathlib

import torch

from fb_core.io import read_json
from fb_core.train.config import TrainConfig, shape_key


def _checkpoint_state(run_dir: pathlib.Path) -> tuple[int, bool]:
    """(step, finished) of a run dir's checkpoint; (0, False) when there is none."""
    path = run_dir / "checkpoint.pt"
    if not path.exists():
        return 0, False
    ck = torch.load(path, weights_only=True)
    return int(ck["step"]), bool(ck["finished"])


def train_runs(
    configs: list[TrainConfig],
    run_dirs: list[pathlib.Path],
    *,
    device: str = "cpu",
    progress: bool = True,
    log=print,
    options=None,
) -> list[dict]:
    """Train these runs as one population (all share `shape_key`; ValueError otherwise).

    Each run_dirs[i] receives (atomically, fb_core.io): config.json; metrics.jsonl (one JSON
    object per evaluation: step, success_rate, episodic_return, random_success_rate,
    coverage, the training-loss means, the Bellman errors, stable_rank, spectral_entropy,
    ...; the training curve); checkpoint.pt (every checkpoint_interval steps and at the end;
    `torch.load(weights_only=True)`); at the end summary.json (final numbers), model.pt (final
    weights, see fb_core/train/inference.py) and replay.pt (up to 20k replay transitions:
    obs, action, next_obs positions, and the visited-cell map).

    Divergence (a non-finite loss or a batch mean |Q| above divergence_bound) is a result: that
    member's parameters are frozen from that step, its metrics rows stop there, and its
    summary has diverged = True, diverged_step, and numbers from a final evaluation of the
    frozen (last finite) parameters.

    Summary keys: env, obs, k, gamma, gamma_eff, effective_horizon, d, seed, steps,
    success_rate, random_success_rate, episodic_return, random_episodic_return, coverage,
    diverged, diverged_step, bellman_error, normalized_bellman_error, stable_rank,
    spectral_entropy, mean_abs_q, fb_row_mean, fb_diag_mean, orth_error, loss_fb,
    mean_episode_length, population_size, device, torch_threads (the CPU threads it trained
    with), wall_s, agent_updates_per_s, timing_s (definitions: fb_core/train/diagnostics.py,
    fb_core/train/evaluation.py).

    CPU threads: on a busy 2-core machine, torch's 2 threads made the updates 10-20x slower
    than 1 thread (oversubscription); call torch.set_num_threads(1) in each worker there.

    A run dir that already holds a checkpoint resumes from it (on CPU the run then ends with
    the same numbers as an uninterrupted one); a finished one (final checkpoint and
    summary.json) is not retrained, its summary is returned. Runs whose checkpoints are at
    different steps are trained as separate populations (members are independent, so the
    numbers do not change). `options`: fb_core.train.options.TrainerOptions (execution only;
    default TrainerOptions()). Returns the summaries, in order."""
    configs = list(configs)
    run_dirs = [pathlib.Path(p) for p in run_dirs]
    if len(configs) != len(run_dirs) or not configs:
        raise ValueError(f"need one run_dir per config, got {len(configs)} configs and {len(run_dirs)} dirs")
    if not all(isinstance(c, TrainConfig) for c in configs):
        raise ValueError("configs must be fb_core.train.config.TrainConfig instances")
    keys = {shape_key(c) for c in configs}
    if len(keys) != 1:
        raise ValueError(
            "configs of one population must share shape_key (they differ in "
            "fields other than seed, k, gamma, learning rates, divergence_bound)"
        )
    from fb_core.train.trainer import SUMMARY, PopulationTrainer

    summaries: list[dict | None] = [None] * len(configs)
    groups: dict[int, list[int]] = {}
    for i, d in enumerate(run_dirs):
        step, finished = _checkpoint_state(d)
        if finished and (d / SUMMARY).exists():
            summaries[i] = read_json(d / SUMMARY)
        else:
            groups.setdefault(step, []).append(i)
    for step, idx in sorted(groups.items()):
        trainer = PopulationTrainer(
            [configs[i] for i in idx], [run_dirs[i] for i in idx], device=device, log=log, options=options
        )
        for i, s in zip(idx, trainer.run(progress=progress)):
            summaries[i] = s
    return summaries  # type: ignore[return-value]
