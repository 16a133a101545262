"""Does training slow down as it goes on? Reads the per-interval timings the trainer writes
into every summary and prints, per population of a profile's finished runs, the ms per
agent-update of each evaluation interval and the ratio last / first:
`python benchmarks/slowdown.py [--profile extended] [--runs-dir runs]`. Nothing to print
for a store without such runs (runs trained before the trainer wrote interval timings)."""

import argparse
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from fb_core.experiments.store import default_runs_dir  # noqa: E402
from fb_core.experiments.timing import format_timings, store_timings  # noqa: E402

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--profile", default="reduced", help="reduced, extended or full")
    ap.add_argument("--runs-dir", default=None, help="the run store (default: $FB_RUNS_DIR, else runs/)")
    args = ap.parse_args()
    store = args.runs_dir or default_runs_dir()
    rows = store_timings(args.profile, store)
    if not rows:
        print(f"no finished run of profile {args.profile} with interval timings in {store}")
    format_timings(rows)
