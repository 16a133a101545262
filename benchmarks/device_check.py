"""The device check for the day a GPU is at hand (at most 8 minutes on one GPU; JSON written
after each section): `python benchmarks/device_check.py --out device_check.json [--device cuda]
[--budget-s 480] [--tiny]`. What it measures and the tolerances: fb_core/measure/device_check.py."""

import argparse
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from fb_core.measure.device_check import run_check  # noqa: E402

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", default="device_check.json", help="JSON output, rewritten after each section")
    ap.add_argument("--device", default=None, help="cuda (default when available) or cpu")
    ap.add_argument("--budget-s", type=float, default=480.0, help="time budget; the projection stops measuring at 95%%")
    ap.add_argument("--tiny", action="store_true", help="tiny sizes (a smoke test on CPU)")
    args = ap.parse_args()
    import torch

    tiny = args.tiny
    if args.device is None and not torch.cuda.is_available() and not tiny:
        print("no CUDA device here: running the tiny CPU smoke check (--device cpu for the paper's sizes on CPU)")
        tiny = True
    run_check(args.out, device=args.device, tiny=tiny, budget_s=args.budget_s)
