#!/usr/bin/env python
"""What the FB conventions of issue 9 change, measured once (reduced profile).

Trains, at the reduced profile's settings, Four-Rooms k in {1, 10} x nominal gamma in
{0.95, 0.999} x seeds {0, 1, 2} twice: with our version-1 conventions
(`fb_core.train.config.LEGACY_CONVENTIONS`, every legacy option on) and with the new defaults
(Meta Motivo's conventions) - 24 runs, one population per arm, one worker process per arm.
Both arms run on the version-1 trainer (sim='host', adam='v1': CPU environments and generators,
version 1's Adam arithmetic), so the measured difference is the conventions' alone; the
default trainer since issue 12 (sim='device', adam='onepass') draws other random streams.
Writes the per-run summaries and the per-(arm, k, gamma) means to
fb_core/experiments/data/fb_conventions.json (read by the hyperparameter page).

Decision rules, written before the numbers were seen:
- reduced profile's conventions: keep Meta Motivo's (the full profile's) unless the legacy arm
  is better on the done-when metric (mean success at k = 10, gamma 0.95) with a Welch 95 %
  interval of (legacy - new) entirely above 0; otherwise keep them ("not worse" is not
  claimed: with 3 seeds the interval is wide).
- issue 9's done-when on the new arm at gamma 0.95 (means of 3 seeds): success(k = 10) -
  success(k = 1) >= 0.2 and success(k = 10) - random success(k = 10) >= 0.15.

    nice -n 5 python benchmarks/fb_conventions.py [--out /tmp/fb_conventions_runs] [--workers 2]
Heavy (about 15-25 minutes on a free 2-core CPU): run it once, on nothing else.

--before-store PATH: take the legacy runs from a run store of version 1 (the code before
issue 9; `LEGACY_CONVENTIONS` reproduce its numbers bit for bit, checked in the tests' history
and on the stored training curves), found by their version-1 run id (the resolved config
without the convention fields), waiting up to --wait seconds for unfinished ones; legacy
runs the store does not hold are trained here.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

KS, GAMMAS, SEEDS = (1, 10), (0.95, 0.999), (0, 1, 2)
ARMS = ("legacy", "new")
COMMAND = "nice -n 5 python benchmarks/fb_conventions.py"
TRAINER_V1 = {"sim": "host", "adam": "v1"}  # the trainer of version 1 (issue 12's options off)


def arm_configs(arm: str, steps: int | None = None):
    from fb_core.train.config import LEGACY_CONVENTIONS, make_config

    over = dict(LEGACY_CONVENTIONS) if arm == "legacy" else {}
    over.update(TRAINER_V1)
    if steps is not None:  # smoke test only
        over.update(steps=steps, eval_interval=steps, checkpoint_interval=steps, warmup_steps=50, eval_episodes=4)
    return [make_config("reduced", env="four-rooms", k=k, gamma=g, seed=s, **over)
            for k in KS for g in GAMMAS for s in SEEDS]


KEYS = ("k", "gamma", "seed", "success_rate", "random_success_rate", "coverage", "stable_rank",
        "spectral_entropy", "diverged", "orth_error", "mean_abs_q", "wall_s", "agent_updates_per_s")


def _row(arm: str, summary: dict, source: str) -> dict:
    return {"arm": arm, **{k: summary.get(k) for k in KEYS}, "source": source}


def _train(arm: str, cfgs: list, out: str) -> list[dict]:
    import torch

    torch.set_num_threads(1)
    from fb_core.train.api import train_runs

    dirs = [Path(out) / arm / f"k{c.k}-g{c.gamma:g}-s{c.seed}" for c in cfgs]
    t0 = time.perf_counter()
    summaries = train_runs(cfgs, dirs, progress=False, log=lambda m: print(f"[{arm}] {m}", flush=True))
    print(f"[{arm}] {len(cfgs)} runs done in {time.perf_counter() - t0:.0f} s", flush=True)
    return [_row(arm, s, "trained here") for s in summaries]


def version1_run_dir(store: Path, cfg) -> Path:
    """The folder of cfg's run in a version-1 store: the run id of the resolved config without
    the convention and trainer fields (version 1 had none)."""
    from fb_core.experiments.backend import run_id
    from fb_core.train.config import LEGACY_CONVENTIONS, config_to_dict

    return store / run_id({k: v for k, v in config_to_dict(cfg).items()
                           if k not in LEGACY_CONVENTIONS and k not in TRAINER_V1 and k != "trainer_version"})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="/tmp/fb_conventions_runs", help="run folders (resumable)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (at most 2 arms)")
    ap.add_argument("--steps", type=int, default=None, help="smoke test only: fewer updates")
    ap.add_argument("--before-store", default=None, help="a version-1 run store to take the legacy runs from")
    ap.add_argument("--wait", type=float, default=3600.0, help="seconds to wait for unfinished store runs")
    ap.add_argument("--collect-only", action="store_true", help="train nothing: collect the finished runs under --out")
    ap.add_argument("--data", default=str(ROOT / "fb_core/experiments/data/fb_conventions.json"))
    args = ap.parse_args(argv)
    from fb_core.analysis.hyperparameters import summarise_conventions
    from fb_core.io import atomic_write_json

    t0 = time.perf_counter()
    tasks, stored = [], []
    for arm in ("new", "legacy"):
        cfgs = arm_configs(arm, args.steps)
        if arm == "legacy" and args.before_store:
            stored = [(c, version1_run_dir(Path(args.before_store), c)) for c in cfgs]
            stored = [(c, d) for c, d in stored if (d / "config.json").exists()]
            cfgs = [c for c in cfgs if all(c is not x for x, _ in stored)]
        for g in GAMMAS:  # one task per (arm, gamma): balanced over the workers
            part = [c for c in cfgs if c.gamma == g]
            if part:
                tasks.append((arm, part, args.out))
    if args.collect_only:  # no training: the finished runs under --out
        parts = [[_row(arm, json.loads((d / "summary.json").read_text()), "trained here")
                  for c in cfgs for d in [Path(out) / arm / f"k{c.k}-g{c.gamma:g}-s{c.seed}"]
                  if (d / "summary.json").exists()] for arm, cfgs, out in tasks]
    else:
        ctx = mp.get_context("spawn")
        with ctx.Pool(max(1, min(args.workers, len(tasks)))) as pool:
            parts = pool.starmap(_train, tasks, chunksize=1)
    runs = [r for part in parts for r in part]
    for c, d in stored:
        deadline = time.time() + args.wait
        while not (d / "summary.json").exists() and time.time() < deadline:
            time.sleep(10)
        if (d / "summary.json").exists():
            runs.append(_row("legacy", json.loads((d / "summary.json").read_text()), f"version-1 store run {d.name}"))
        else:
            print(f"legacy run {d.name} (k {c.k}, gamma {c.gamma:g}, seed {c.seed}) unfinished in the store: left out")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    # the store's folder is the measuring machine's: the committed command names its role, not its path
    command = COMMAND + (" --before-store VERSION1_STORE" if args.before_store else "")
    data = {"command": command, "commit": commit, "profile": "reduced", "env": "four-rooms",
            "ks": list(KS), "gammas": list(GAMMAS), "seeds": list(SEEDS),
            "wall_s": time.perf_counter() - t0, "load_average": list(os.getloadavg()), "runs": runs}
    data["summary"] = summarise_conventions(data)
    Path(args.data).parent.mkdir(parents=True, exist_ok=True)
    atomic_write_json(Path(args.data), data)
    print(json.dumps(data["summary"], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
