#!/usr/bin/env python
"""Benchmark of the experiments layer (issue "Every continuous figure ...", section Speed).

1. End to end (default): the sweep of a profile (reduced) into a fresh run store through the
   local executor: wall time, runs, agent-updates, agent-updates per second.
       python benchmarks/sweep_bench.py [--profile reduced] [--only FIGURE ...] [--workers 1]
           [--threads T] [--max-population M]   (the plan; default: cores / workers, the profile's)
2. Projection (--project): the throughput of ONE population of the full profile's shape
   (paper sizes: hidden 256, batch 512, d 100, 441 RBF features, ensemble 2, the whole
   trainer: collection, updates, diagnostics), measured as the difference of two short runs
   (S and 2S gradient steps) so that start-up and the final evaluation cancel, then the full
   profile's agent-updates divided by it, in GPU-hours, against the paper's ~12 h per run on
   an RTX 2080 Ti.
       python benchmarks/sweep_bench.py --project --device cuda [--population 64] [--steps 200]
   The projection leaves out the 50 periodic evaluations of each full run and counts image
   runs at the state rate: it is a lower bound on the time.

Prints a JSON object. Heavy: do not run it on a shared 2-core machine during other work.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fb_core import validate  # noqa: E402
from fb_core.experiments import InlineExecutor, LocalExecutor, RunStore, get_profile, profile_runs, sweep  # noqa: E402

PAPER_SECONDS_PER_RUN = 12 * 3600.0  # the paper: about 12 hours per 1e6-step run on an RTX 2080 Ti


def end_to_end(
    profile: str, only, workers: int, runs_dir, threads: int | None = None, max_population: int | None = None
) -> dict:
    prof = get_profile(profile)
    runs = profile_runs(prof, only)
    updates = sum(r.config["steps"] for r in runs)
    root = Path(runs_dir) if runs_dir else Path(tempfile.mkdtemp(prefix="sweep-bench-"))
    ex = InlineExecutor() if workers == 0 else LocalExecutor(workers=workers, threads=threads)
    t0 = time.perf_counter()
    rep = sweep(
        prof,
        only,
        RunStore(root),
        ex,
        max_population=max_population,
        log=lambda m: print(m, file=sys.stderr, flush=True),
    )
    wall = time.perf_counter() - t0
    return {
        "mode": "end-to-end",
        "profile": prof.name,
        "only": only,
        "workers": workers,
        "threads": threads,
        "max_population": max_population or prof.max_population,
        "runs": len(runs),
        "trained": rep.missing,
        "agent_updates": updates,
        "wall_s": wall,
        "agent_updates_per_s": updates / wall if rep.missing else None,
        "outcomes": rep.counts(),
        "runs_dir": str(root),
        "load_avg": os.getloadavg(),
    }


def project(device: str, population: int, steps: int) -> dict:
    from fb_core.train.api import train_runs
    from fb_core.train.config import make_config

    def timed(n_steps: int) -> float:
        cfgs = [
            make_config(
                "full",
                steps=n_steps,
                seed=i,
                k=(1, 3, 5, 10, 20, 50)[i % 6],
                warmup_steps=100,
                eval_interval=n_steps,
                checkpoint_interval=10 * n_steps,
                replay_size=10 * n_steps + 1000,
            )
            for i in range(population)
        ]
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            train_runs(
                cfgs, [Path(d) / str(i) for i in range(population)], device=device, progress=False, log=lambda m: None
            )
            return time.perf_counter() - t0

    t1, t2 = timed(steps), timed(2 * steps)
    full = profile_runs("full")
    updates = sum(r.config["steps"] for r in full)
    if t2 - t1 < 0.05 * t2:  # the fixed costs (start-up, final evaluation) swamp the steps
        per_s = hours = None
    else:
        per_s = population * steps / (t2 - t1)
        hours = updates / per_s / 3600.0
    return {
        "mode": "projection",
        "device": device,
        "population": population,
        "steps": [steps, 2 * steps],
        "wall_s": [t1, t2],
        "agent_updates_per_s": per_s,
        "full_profile_runs": len(full),
        "full_profile_agent_updates": updates,
        "projected_gpu_hours": hours,
        "paper_gpu_hours_same_runs": len(full) * PAPER_SECONDS_PER_RUN / 3600.0,
        "target_gpu_hours": 24.0,
        "meets_target": None if hours is None else hours <= 24.0,
        "note": None if hours is not None else "2S steps took no longer than S: raise --steps",
        "load_avg": os.getloadavg(),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="reduced")
    ap.add_argument("--only", nargs="+")
    ap.add_argument("--workers", default="1")
    ap.add_argument("--runs-dir")
    ap.add_argument("--threads", default=None)
    ap.add_argument("--max-population", default=None)
    ap.add_argument("--project", action="store_true")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--population", default="64")
    ap.add_argument("--steps", default="200")
    a = ap.parse_args(argv)
    if a.project:
        out = project(
            validate.choice("device", a.device, ("cpu", "cuda")),
            validate.positive_int("population", a.population),
            validate.positive_int("steps", a.steps),
        )
    else:
        out = end_to_end(
            a.profile,
            a.only,
            validate.positive_int("workers", a.workers, 0),
            a.runs_dir,
            validate.positive_int("threads", a.threads) if a.threads else None,
            validate.positive_int("max-population", a.max_population) if a.max_population else None,
        )
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
