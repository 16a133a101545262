"""Benchmark of the FB trainer: `python benchmarks/train_bench.py [--json] [--device cuda]`
(the same as `python cli.py train bench`). See fb_core/measure/bench.py for what is measured."""

import sys

from cli import main

if __name__ == "__main__":
    sys.exit(main(["train", "bench", *sys.argv[1:]]))
