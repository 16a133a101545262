#!/usr/bin/env python
"""Cost of the FB conventions of issue 9: updates/s of the new defaults (Meta Motivo's
conventions) against version 1's (`LEGACY_CONVENTIONS`), measured side by side in one process
(the two agents alternate, `--reps` rounds of `--updates` updates each), so that the load of a
shared machine falls on both alike. Prints one JSON object: per size (reduced: hidden 64,
batch 256, d 50, 121 features; paper: hidden 256, batch 512, d 100, 441 features) and
population G, the median over rounds of (new time / legacy time) per update.

    nice -n 5 python benchmarks/fb_conventions_speed.py [--sizes reduced,paper] [--G 8]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import torch  # noqa: E402

from fb_core.fb.agent import FBAgent  # noqa: E402
from fb_core.fb.networks import NetShape  # noqa: E402
from fb_core.measure.bench import SIZES  # noqa: E402
from fb_core.train.config import LEGACY_CONVENTIONS, agent_hparams, make_config  # noqa: E402


def side_by_side(size: str, G: int, reps: int, updates: int) -> dict:
    s = SIZES[size]
    shape = NetShape(obs_dim=s["rbf"] ** 2, d=s["d"], hidden=s["hidden"], ensemble=2)
    hps = {"legacy": agent_hparams(make_config("reduced", **LEGACY_CONVENTIONS)), "new": agent_hparams(make_config("reduced"))}
    agents = {k: FBAgent(shape, hp, [torch.Generator().manual_seed(i) for i in range(G)], gamma=0.95, lr_f=1e-4,
                         lr_b=1e-4, lr_actor=1e-4, divergence_bound=1e9) for k, hp in hps.items()}
    gen, N = torch.Generator().manual_seed(0), s["batch"]
    obs, nxt = torch.rand(G, N, shape.obs_dim, generator=gen), torch.rand(G, N, shape.obs_dim, generator=gen)
    act = torch.rand(G, N, 2, generator=gen) * 2 - 1
    nn_, nu = agents["new"].noise_sizes(N)
    noise = agents["new"].split_noise(torch.randn(G, nn_, generator=gen), torch.rand(G, nu, generator=gen), N)
    active = torch.ones(G, dtype=torch.bool)
    times = {k: [] for k in agents}
    for rep in range(reps + 1):  # the first round warms up
        for k, a in agents.items():
            t0 = time.perf_counter()
            for _ in range(updates):
                a.update(obs, act, nxt, noise, active)
            if rep:
                times[k].append(time.perf_counter() - t0)
    ratios = [n / o for n, o in zip(times["new"], times["legacy"])]
    return {"size": size, "G": G, "rounds": reps, "updates_per_round": updates,
            "legacy_agent_updates_per_s": G * updates / statistics.median(times["legacy"]),
            "new_agent_updates_per_s": G * updates / statistics.median(times["new"]),
            "median_time_ratio_new_over_legacy": statistics.median(ratios),
            "ratio_quartiles": statistics.quantiles(ratios, n=4) if len(ratios) > 1 else None}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="reduced,paper")
    ap.add_argument("--G", type=int, default=8)
    ap.add_argument("--reps", type=int, default=9)
    ap.add_argument("--updates", type=int, default=5)
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    torch.set_flush_denormal(True)
    out = {"load_average_start": list(os.getloadavg()),
           "results": [side_by_side(size, args.G, args.reps, args.updates) for size in args.sizes.split(",")]}
    out["load_average_end"] = list(os.getloadavg())
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
