#!/usr/bin/env python
"""Benchmark: base steps per second of the batched torch point maze at N = 1, 256 and 4096
(and 65536 on a GPU) against one OGBench MuJoCo environment, measured side by side in the
same run. Target: at least 100x at N = 4096 on a 2-core CPU.

    PYTHONPATH=. .venv/bin/python benchmarks/env_bench.py [--env maze] [--seconds 2] [--device cpu] [--json]

Torch runs with one intra-op thread by default (--threads): for these small element-wise
kernels that is faster, and on a shared, loaded machine much more stable. Other processes on
the machine slow both sides; the ratio is the number to read.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fb_core.envs.bench import bench, format_table  # noqa: E402
from fb_core.maps import MAP_NAMES  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    p.add_argument("--env", default="maze", choices=MAP_NAMES)
    p.add_argument("--seconds", type=float, default=2.0, help="timing per measurement (default 2)")
    p.add_argument("--device", default="cpu")
    p.add_argument("--threads", type=int, default=1, help="torch intra-op threads (default 1)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    result = bench(args.env, device=args.device, min_seconds=args.seconds, threads=args.threads)
    print(json.dumps(result) if args.json else format_table(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
