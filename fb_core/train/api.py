"""The one entry point the experiments layer uses: `train_runs`."""

from __future__ import annotations

import pathlib

from fb_core.train.config import TrainConfig, shape_key


def train_runs(configs: list[TrainConfig], run_dirs: list[pathlib.Path], *, device: str = "cpu",
               progress: bool = True, log=print) -> list[dict]:
    """Train these runs as one population (all share `shape_key`; ValueError otherwise).

    Each run_dirs[i] receives (atomically): config.json, metrics.jsonl (diagnostics at each
    eval interval), summary.json (final numbers), checkpoint.pt (periodically; resumed from
    when present), and at the end model.pt (final weights), replay_xy.pt (a subsample of
    visited positions). Returns the summaries (dicts, one per run, in order)."""
    configs = list(configs)
    run_dirs = [pathlib.Path(p) for p in run_dirs]
    if len(configs) != len(run_dirs) or not configs:
        raise ValueError(f"need one run_dir per config, got {len(configs)} configs and {len(run_dirs)} dirs")
    keys = {shape_key(c) for c in configs}
    if len(keys) != 1:
        raise ValueError("configs of one population must share shape_key (they differ in "
                         "fields other than seed, k, gamma, learning rates, divergence_bound)")
    from fb_core.train.trainer import PopulationTrainer

    trainer = PopulationTrainer(configs, run_dirs, device=device, log=log)
    return trainer.run(progress=progress)
