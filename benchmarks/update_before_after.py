"""The update's speed before and after a change, measured side by side in one run.

    git worktree add /tmp/before <commit>          # the code before, checked out beside this one
    python benchmarks/update_before_after.py --before /tmp/before [--json out.json]
    python benchmarks/update_before_after.py            # this tree's paths alone (`make bench`)

For every `train bench` setting (size, population G, torch threads: fb_core.measure.bench's
CEILING_SETTINGS) one worker process per (tree, path) builds its agent on the synthetic batch of
`fb_core.measure.bench._setup_update` with its own tree's code, warms up, then waits. The parent
asks the workers for one timed update each, in turn, round after round (one process computes at a
time, so none competes with another for the cores), and reports each worker's median seconds per
update: a load that changes during the run affects every path alike. Paths: whatever each tree's
bench module lists in PATHS (before: e.g. 'v2', 'lean', 'bf16'; after: 'fp32', 'bf16').
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]

WORKER = r"""
import sys, time, torch
size, G, threads, path = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
torch.set_num_threads(threads)
torch.set_flush_denormal(True)
from fb_core.measure import bench
agent, args = bench._setup_update(size, G, "cpu", path)
for _ in range(2):
    agent.update(*args)
print("ready", flush=True)
for line in sys.stdin:
    if line.strip() != "t":
        break
    t0 = time.perf_counter()
    agent.update(*args)
    print(time.perf_counter() - t0, flush=True)
"""


def _paths(tree: pathlib.Path, python: str) -> list[str]:
    code = "from fb_core.measure import bench; print(' '.join(bench.CEILING_PATHS))"
    out = subprocess.run(
        [python, "-c", code],
        cwd=tree,
        env={**os.environ, "PYTHONPATH": str(tree)},
        capture_output=True,
        text=True,
        check=True,
    )
    return out.stdout.split()


def _settings(tree: pathlib.Path, python: str) -> list[tuple]:
    code = "import json; from fb_core.measure import bench; print(json.dumps(bench.CEILING_SETTINGS))"
    out = subprocess.run(
        [python, "-c", code],
        cwd=tree,
        env={**os.environ, "PYTHONPATH": str(tree)},
        capture_output=True,
        text=True,
        check=True,
    )
    return [tuple(s) for s in json.loads(out.stdout)]


def measure(setting: tuple, trees: dict, python: str, rounds: int, log=print) -> list[dict]:
    size, G, threads = setting
    workers = {}
    for label, tree in trees.items():
        for path in _paths(tree, python):
            p = subprocess.Popen(
                [python, "-c", WORKER, size, str(G), str(threads), path],
                cwd=tree,
                text=True,
                env={**os.environ, "PYTHONPATH": str(tree)},
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
            )
            workers[(label, path)] = p
    for key, p in workers.items():  # built one after another: each waits in its loop
        assert p.stdout.readline().strip() == "ready", key
    times = {key: [] for key in workers}
    for _ in range(rounds):
        for key, p in workers.items():
            p.stdin.write("t\n")
            p.stdin.flush()
            times[key].append(float(p.stdout.readline()))
    for p in workers.values():
        p.stdin.write("q\n")
        p.stdin.close()
        p.wait()
    rows = []
    for (label, path), t in times.items():
        med = statistics.median(t)
        rows.append(
            {
                "size": size,
                "G": G,
                "threads": threads,
                "code": label,
                "path": path,
                "rounds": rounds,
                "median_ms_per_update": 1e3 * med,
                "agent_updates_per_s": G / med,
                "seconds": t,
            }
        )
        log(
            f"{size:8s} G={G:2d} threads={threads}  {label:6s} {path:5s} {1e3 * med:9.1f} ms/update "
            f"{G / med:8.1f} agent-updates/s"
        )
    if "before" in trees:
        c = compare(rows)
        rows.append(c)
        log(
            f"{size:8s} G={G:2d} threads={threads}  after {c['after_path']} / fastest before ({c['before_path']}): "
            f"speed ratio {c['ratio']:.3f} [{c['low']:.3f}, {c['high']:.3f}] (95 %, paired rounds): {c['reading']}"
        )
    return rows


def compare(rows: list[dict], after_path: str = "fp32", confidence: float = 0.95) -> dict:
    """The default path after against the fastest path before (by median), from the rounds they
    shared: the speed ratio t_before / t_after of each round (both timed in the same round, one
    right after the other, so a load that drifts affects both), its median and a 95 % bootstrap
    interval of that median (scipy.stats.bootstrap, percentile). The reading is 'faster' or
    'slower' when the interval excludes 1, else 'no measurable difference'."""
    import numpy as np
    from scipy.stats import bootstrap

    before = min((r for r in rows if r.get("code") == "before"), key=lambda r: r["median_ms_per_update"])
    after = next(r for r in rows if r.get("code") == "after" and r["path"] == after_path)
    ratio = np.asarray(before["seconds"]) / np.asarray(after["seconds"])  # > 1: after is faster
    ci = bootstrap(
        (ratio,),
        np.median,
        confidence_level=confidence,
        method="percentile",
        n_resamples=4000,
        random_state=np.random.default_rng(0),
    ).confidence_interval
    low, high = float(ci.low), float(ci.high)
    reading = "faster" if low > 1 else "slower" if high < 1 else "no measurable difference"
    return {
        "size": after["size"],
        "G": after["G"],
        "threads": after["threads"],
        "code": "compare",
        "after_path": after_path,
        "before_path": before["path"],
        "ratio": float(np.median(ratio)),
        "low": low,
        "high": high,
        "rounds": int(ratio.size),
        "reading": reading,
    }


def _cpu() -> str:
    model = platform.processor() or ""
    flags = ""
    try:
        info = pathlib.Path("/proc/cpuinfo").read_text()
        model = next(line.split(":", 1)[1].strip() for line in info.splitlines() if line.startswith("model name"))
        flag_line = next(line for line in info.splitlines() if line.startswith("flags")).split()
        flags = " ".join(f for f in ("avx2", "avx512f", "avx512_bf16", "amx_tile", "amx_bf16") if f in flag_line)
    except (OSError, StopIteration):
        pass
    return f"{model} ({os.cpu_count()} cores; {flags or 'no AVX2/AVX-512/AMX flags'})"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--before",
        default=None,
        help="a checkout of the code before (git worktree add DIR COMMIT); without it, this tree's paths alone",
    )
    ap.add_argument("--rounds", type=int, default=15, help="timed updates per worker (medians; default 15)")
    ap.add_argument("--settings", default=None, help="SIZE:G:THREADS,... (default: the bench's CEILING_SETTINGS)")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    args = ap.parse_args(argv)
    trees = {"before": pathlib.Path(args.before).resolve(), "after": ROOT} if args.before else {"after": ROOT}
    python = sys.executable
    settings = (
        [(s.split(":")[0], int(s.split(":")[1]), int(s.split(":")[2])) for s in args.settings.split(",")]
        if args.settings
        else _settings(ROOT, python)
    )
    print(f"CPU: {_cpu()}; load average at start {os.getloadavg()[0]:.2f}")
    t0, rows = time.time(), []
    for setting in settings:
        rows += measure(setting, trees, python, args.rounds)
    out = {"cpu": _cpu(), "load_average_end": os.getloadavg()[0], "wall_s": time.time() - t0, "rows": rows}
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
