"""Benchmark: every discrete spectrum of the k x gamma grid on the default Four-Rooms.

Target (issue 2): all spectra for k in {1, 3, 5, 10, 20, 50} and gamma in {0.9, 0.95, 0.99,
0.999} in under 30 s on a 2-core machine. Prints the wall time, the time per spectrum and the
ratio to the target, measured side by side in one run for the default and the full-profile grid.

    python benchmarks/discrete_spectra.py [--repeats N]
"""

from __future__ import annotations

import argparse
import json
import time

from fb_core.discrete import spectra_table
from fb_core.discrete.settings import PROFILES

TARGET_S = 30.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    results = {}
    for profile, s in PROFILES.items():
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            rows = spectra_table(s.env, s.ks, s.gammas, s.resolution, s.slip)
            times.append(time.perf_counter() - t0)
        best = min(times)
        results[profile] = {
            "resolution": s.resolution,
            "state_actions": rows[0].num_states * rows[0].num_actions,
            "spectra": len(rows),
            "best_s": best,
            "per_spectrum_s": best / len(rows),
            "target_ratio": TARGET_S / best,
        }
    if args.json:
        print(json.dumps(results))
        return
    print(f"{'profile':>8} {'|S||A|':>7} {'spectra':>7} {'best s':>8} {'s/spectrum':>10} {'target/actual':>13}")
    for p, r in results.items():
        print(
            f"{p:>8} {r['state_actions']:>7} {r['spectra']:>7} {r['best_s']:>8.2f} "
            f"{r['per_spectrum_s']:>10.3f} {r['target_ratio']:>12.1f}x"
        )
    print(f"target: all {results['reduced']['spectra']} spectra of the default Four-Rooms in < {TARGET_S:.0f} s")


if __name__ == "__main__":
    main()
