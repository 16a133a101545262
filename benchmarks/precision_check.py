#!/usr/bin/env python
"""Does precision='bf16' learn like fp32? A learning check, its subset and rule stated here
before any bf16 run was trained (issue 18).

Subset: the extended profile's Four-Rooms k study at k in {1, 10}, nominal gamma 0.95, d 50,
seeds {0, 1, 2}, the first 5000 of its 15,000 updates (a run's first N updates do not depend on
its length; evaluations at steps 2500 and 5000) - 6 runs per precision, one population per
precision, one worker process of one thread per precision, both at once.

Rule: for each k and each metric of the final evaluation (success_rate, stable_rank,
bellman_error), the bf16 mean over the 3 seeds lies within the fp32 mean +- 2 x the fp32
sample standard deviation over its 3 seeds ("within the seed spread of fp32"). The check holds
when all 6 (k, metric) pairs are within.

On a machine without bf16 matrix units (fb_core.fb.layers.has_bf16_units) the bf16 products are
emulated: bf16-rounded operands multiplied in fp32, the result rounded to bf16 - the numbers of
the matrix units up to the order of the fp32 accumulation, at about fp32 speed.

    nice -n 5 python benchmarks/precision_check.py [--runs-dir DIR] [--steps 5000]

Writes fb_core/experiments/data/precision_check.json (per-run final metrics, per-(precision, k)
means and standard deviations, the verdicts). About 12 minutes on a free 2-core CPU.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

KS, SEEDS, PRECISIONS = (1, 10), (0, 1, 2), ("fp32", "bf16")
METRICS = ("success_rate", "stable_rank", "bellman_error")
OUT = ROOT / "fb_core" / "experiments" / "data" / "precision_check.json"


def configs(precision: str, steps: int) -> list:
    from fb_core.train.config import make_config

    return [
        make_config("extended", env="four-rooms", k=k, gamma=0.95, d=50, seed=s, steps=steps, precision=precision)
        for k in KS
        for s in SEEDS
    ]


def verdicts(rows: list[dict]) -> list[dict]:
    """rows: one per run (precision, k, seed, metrics) -> one verdict per (k, metric)."""
    out = []
    for k in KS:
        for m in METRICS:
            v = {
                p: [r[m] for r in rows if r["precision"] == p and r["k"] == k and r[m] is not None] for p in PRECISIONS
            }
            mean32, sd32 = statistics.mean(v["fp32"]), statistics.stdev(v["fp32"])
            mean16 = statistics.mean(v["bf16"])
            out.append(
                {
                    "k": k,
                    "metric": m,
                    "fp32_mean": mean32,
                    "fp32_sd": sd32,
                    "bf16_mean": mean16,
                    "bf16_sd": statistics.stdev(v["bf16"]),
                    "lo": mean32 - 2 * sd32,
                    "hi": mean32 + 2 * sd32,
                    "within": mean32 - 2 * sd32 <= mean16 <= mean32 + 2 * sd32,
                }
            )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs-dir", default=None, help="run store (default: a temporary folder)")
    ap.add_argument("--steps", type=int, default=5000, help="updates per run (default 5000; smaller: a smoke test)")
    ap.add_argument("--out", default=str(OUT), help=f"result JSON (default {OUT.relative_to(ROOT)})")
    args = ap.parse_args(argv)

    import torch

    from fb_core.experiments import LocalExecutor, RunStore
    from fb_core.experiments.backend import DEFAULT_BACKEND as backend
    from fb_core.fb.layers import has_bf16_units

    root = Path(args.runs_dir) if args.runs_dir else Path(tempfile.mkdtemp(prefix="fb-precision-"))
    store = RunStore(root)
    pops = [[backend.to_dict(c) for c in configs(p, args.steps)] for p in PRECISIONS]
    t0 = time.perf_counter()
    done = []
    LocalExecutor(workers=2, threads=1).run(
        root, pops, backend, on_done=lambda pop, o: done.append(o), log=lambda m: print(m, flush=True)
    )
    rows = []
    for p, pop in zip(PRECISIONS, pops):
        for cfg in pop:
            rid = backend_run_id(cfg)
            s = store.summary(rid)
            rows.append(
                {
                    "precision": p,
                    "k": cfg["k"],
                    "seed": cfg["seed"],
                    "run_id": rid,
                    **{m: s.get(m) for m in METRICS},
                    "random_success_rate": s.get("random_success_rate"),
                    "wall_s": s.get("wall_s"),
                    "torch_threads": s.get("torch_threads"),
                }
            )
    ver = verdicts(rows)
    result = {
        "subset": f"extended Four-Rooms k study, k {list(KS)}, gamma 0.95, d 50, seeds {list(SEEDS)}, "
        f"the first {args.steps} updates",
        "rule": "bf16 3-seed mean within fp32 mean +- 2 fp32 sample sd, for every (k, metric)",
        "bf16_units": has_bf16_units("cpu"),
        "torch": torch.__version__,
        "seconds": time.perf_counter() - t0,
        "load_average_end": list(os.getloadavg()),
        "runs": rows,
        "verdicts": ver,
        "holds": all(v["within"] for v in ver),
        "command": "nice -n 5 python benchmarks/precision_check.py",
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    from fb_core.io import atomic_write_json

    atomic_write_json(out, result)
    for v in ver:
        print(
            f"k={v['k']:2d} {v['metric']:14s} fp32 {v['fp32_mean']:9.4g} +- {2 * v['fp32_sd']:8.3g} (2 sd), bf16 "
            f"{v['bf16_mean']:9.4g}: {'within' if v['within'] else 'OUTSIDE'}"
        )
    print(f"learning check {'holds' if result['holds'] else 'does not hold'} ({result['seconds']:.0f} s); wrote {out}")
    return 0


def backend_run_id(cfg: dict) -> str:
    from fb_core.experiments.backend import run_id

    return run_id(cfg)


if __name__ == "__main__":
    sys.exit(main())
