"""Claim 12's image pilots (issue 41): the go / no-go rule of a pilot, written before it runs,
and the record of each pilot that ran (fb_core/experiments/data/pixel_pilots.json).

A pilot is one short image run at one design (image side, batch, learning rate, budget), with a
state run at the same budget and batch beside it, so that a reader sees what pixels cost in
learning. Its rule (``pilot_decision``), fixed before the run:

- the statistic is the mean success rate of the run's last ``LAST_EVALS`` evaluations (100
  episodes at the default 50 each), not its best one: the best of several noisy evaluations is
  biased upwards by about one standard error (0.05 at 50 episodes and a rate near 0.15);
- the baseline is the random floor of the pilot's map and k (uniform random actions held k base
  steps, 2,000 episodes, 95 % Wilson interval; fb_core/experiments/data/design_checks.json),
  through the upper end of its interval;
- GO when the statistic exceeds that upper end by at least ``PILOT_MARGIN`` (0.10, the
  success-rate threshold the claims' rules use, fb_core.analysis.decide.METRICS): an image
  run that clears it learns something random actions do not, so k = 1 has an effect to trail
  and an image study at this design can decide claim 12; NO-GO otherwise.

A curve with fewer than ``LAST_EVALS`` evaluations, or values outside [0, 1], is malformed
(UsageError naming it)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Mapping, Sequence

from fb_core.errors import UsageError

#: The evaluations the statistic averages (the last ones of the run).
LAST_EVALS = 2
#: How far above the upper end of the random floor's interval the statistic must be for GO.
PILOT_MARGIN = 0.10
#: The pilots planned, in order, each with its design and the reason for it, written before it
#: runs (issue 41). The first: k = 10 (the paper's default k) on Four-Rooms at 32 x 32 (the
#: encoder's output 32 x 9 x 9 against 32 x 25 x 25 at 64 x 64: about 6 times fewer FLOPs, so
#: a budget where state runs learn fits a slice) and the paper's image batch 128, the long
#: rung's learning rate 3e-4, d 50, hidden 64, augmentation pad 4 (the default), 6,000 updates
#: (state runs at k = 10 reach about 0.35 by 5,000 updates at batch 256), an evaluation every
#: 1,000. If it is NO-GO, the next pilot changes one thing (batch, pad scaled to the image,
#: learning rate, budget), each with its own reason here before it runs.
PLANNED = {
    "k10-32px-b128-6000": (
        "python cli.py train --profile extended --obs pixels --k 10 --gamma 0.95 --d 50 --steps 6000 --seed 0 "
        "--set batch_size=128 --set pixel_size=32 --set eval_interval=1000 --set checkpoint_interval=1000 "
        "--threads 1 --out PILOTS --no-progress"
    ),
    # the second, after the first was NO-GO (0.02 over its last 2 evaluations, below random actions' 0.06, while
    # the state run of the same budget and batch reached 0.27): one change, the augmentation pad scaled to the
    # image. The random shift of 4 pixels was set for 64 x 64 (DrQ-v2's 4 at 84); at 32 x 32 a Four-Rooms cell is
    # about 3.5 pixels wide, so a shift of up to 4 moves the agent's picture by more than a cell and blurs the
    # position the representation must learn; 2 pixels keeps 64 x 64's share of the image (4 / 64 = 2 / 32)
    "k10-32px-b128-6000-pad2": (
        "python cli.py train --profile extended --obs pixels --k 10 --gamma 0.95 --d 50 --steps 6000 --seed 0 "
        "--set batch_size=128 --set pixel_size=32 --set aug_pad=2 --set eval_interval=1000 "
        "--set checkpoint_interval=1000 --threads 1 --out PILOTS --no-progress"
    ),
    # the third, if the second is NO-GO as well: one change, the budget, 6,000 -> 15,000 updates (the pad stays
    # scaled). The state run of 6,000 updates reached the bar only at its last evaluation, rising about 0.04 per
    # 1,000 updates, and image encoders learn position more slowly than RBF features are given it; 15,000 is the
    # extended rung's budget and the largest a pilot fits in about 30 minutes at 115 ms an update
    "k10-32px-b128-15000-pad2": (
        "python cli.py train --profile extended --obs pixels --k 10 --gamma 0.95 --d 50 --steps 15000 --seed 0 "
        "--set batch_size=128 --set pixel_size=32 --set aug_pad=2 --set eval_interval=1000 "
        "--set checkpoint_interval=1000 --threads 1 --out PILOTS --no-progress"
    ),
    # the fourth, after the third was NO-GO (0.060 over its last 2 evaluations against 0.270) but its F B^T left
    # stable rank 1 only after 10,000 updates and its success rose to 0.10 at 13,000: one change, the budget,
    # 15,000 -> 30,000 updates. Why the start is lost (measured, inference.representation_spread): at init the pixel
    # encoder's features move by 2 to 5 % of their norm across Four-Rooms' free positions (32 x 32 and 64 x 64
    # alike: the static background dominates them, the ball covers a few pixels), so B gives every state nearly
    # the same embedding (mean cosine 0.999); the RBF features of the state runs move by 300 %. This pilot tests
    # whether learning follows once the representation has left that collapse; about 55 minutes at 109 ms an update
    "k10-32px-b128-30000-pad2": (
        "python cli.py train --profile extended --obs pixels --k 10 --gamma 0.95 --d 50 --steps 30000 --seed 0 "
        "--set batch_size=128 --set pixel_size=32 --set aug_pad=2 --set eval_interval=1000 "
        "--set checkpoint_interval=1000 --threads 1 --out PILOTS --no-progress"
    ),
}
#: The state run beside each pilot: the same command with --obs state (same k, gamma, d, batch, budget).
STATE_BESIDE = "the pilot's command with --obs state"
#: The record of every pilot that ran (its design, why, its command, rule, curve and outcome).
PILOTS_FILE = Path(__file__).resolve().parent / "data" / "pixel_pilots.json"


def pilot_decision(evaluations: Sequence[Mapping], floor_high: float, margin: float = PILOT_MARGIN) -> dict:
    """The pilot rule (module doc) on one run's evaluations ({'step', 'success_rate'} each, in
    training order) against `floor_high`, the upper end of its map and k's random floor:
    {'go', 'statistic', 'needed', 'last', 'reading'}."""
    if not isinstance(floor_high, (int, float)) or not 0.0 <= float(floor_high) <= 1.0:
        raise UsageError(f"invalid random floor {floor_high!r}: a success rate in [0, 1]")
    rates = []
    for i, e in enumerate(evaluations):
        v = e.get("success_rate") if isinstance(e, Mapping) else None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not 0.0 <= v <= 1.0:
            raise UsageError(f"invalid evaluation {i} {e!r}: needs a success_rate in [0, 1]")
        rates.append(float(v))
    if len(rates) < LAST_EVALS:
        raise UsageError(
            f"invalid pilot curve: {len(rates)} evaluation(s); the rule reads the last {LAST_EVALS} "
            "(train the pilot for more evaluation intervals)"
        )
    last = rates[-LAST_EVALS:]
    stat = sum(last) / len(last)
    needed = float(floor_high) + margin
    go = stat >= needed
    reading = (
        f"{'GO' if go else 'NO-GO'}: mean success of the last {LAST_EVALS} evaluations {stat:.3f} "
        f"{'>=' if go else '<'} {needed:.3f} (the random floor's upper end {float(floor_high):.3f} + {margin:.2f})"
    )
    return {"go": go, "statistic": stat, "needed": needed, "last": last, "reading": reading}


def floor_high(env: str, k: int) -> float:
    """The upper end of the committed random floor of (env, k) (fb_core.experiments.design)."""
    from fb_core.experiments.floors import random_floors

    floors = random_floors()
    if (env, int(k)) not in floors:
        raise UsageError(
            f"invalid pilot point ({env}, k = {k}): no committed random floor there; the floors are "
            + ", ".join(f"{e} k={kk}" for e, kk in sorted(floors))
        )
    return float(floors[(env, int(k))]["ci"][1])


def run_curve(run_dir: Path) -> list[dict]:
    """A run folder's evaluations (metrics.jsonl rows that carry a success rate), in order."""
    rows = []
    for line in (Path(run_dir) / "metrics.jsonl").read_text(encoding="utf-8").splitlines():
        if line.strip():
            r = json.loads(line)
            if r.get("success_rate") is not None:
                keys = ("step", "success_rate", "episodic_return", "stable_rank", "spectral_entropy", "orth_error")
                rows.append({k: r[k] for k in keys if k in r})
    return rows


def pilots_cost() -> dict | None:
    """The recorded cost table (write_cost), or None before it is measured."""
    return _read(PILOTS_FILE).get("cost")


def pilots() -> list[dict]:
    """Every recorded pilot, in the order they ran (empty before the first)."""
    return _read(PILOTS_FILE)["pilots"]


def _run(run_dir: Path) -> tuple[dict, dict, list]:
    """(config, summary, curve) of a finished run folder; UsageError naming what is missing."""
    d = Path(run_dir)
    for f in ("config.json", "summary.json", "metrics.jsonl"):
        if not (d / f).is_file():
            raise UsageError(f"invalid pilot run {str(d)!r}: no {f} (a finished run folder of `cli.py train`)")
    cfg = json.loads((d / "config.json").read_text(encoding="utf-8"))
    return cfg, json.loads((d / "summary.json").read_text(encoding="utf-8")), run_curve(d)


def _design(cfg: Mapping) -> dict:
    keys = ("env", "obs", "k", "gamma", "d", "hidden", "batch_size", "pixel_size", "cnn_channels", "aug_pad")
    return {k: cfg.get(k) for k in keys + ("lr_f", "lr_b", "lr_actor", "steps", "warmup_steps", "eval_episodes")}


def pilot_record(run_dir: Path, state_dir: Path | None = None, name: str = "", why: str = "") -> dict:
    """One pilot's record: its design, why it was run, its curve and the rule's decision, with
    the state run of the same budget and batch beside it (its curve and the same statistic,
    read, not decided), the cost per update and the CPU (fb_core.machine)."""
    from fb_core.machine import cpu_info, cpu_text

    cfg, summary, curve = _run(run_dir)
    if cfg.get("obs") != "pixels":
        raise UsageError(f"invalid pilot run {str(run_dir)!r}: obs {cfg.get('obs')!r}; a pilot is an image run")
    high = floor_high(cfg["env"], cfg["k"])
    decision = pilot_decision(curve, high)
    timing = summary.get("timing_s") or {}
    updates = max(1, int(cfg["steps"]))
    rec = {
        "name": name or f"k{cfg['k']}-{cfg.get('pixel_size')}px-b{cfg.get('batch_size')}-{cfg['steps']}",
        "why": why,
        "design": _design(cfg),
        "run_id": Path(run_dir).name,
        "curve": curve,
        "rule": {
            "statistic": f"mean success rate of the last {LAST_EVALS} evaluations",
            "margin": PILOT_MARGIN,
            "floor_high": high,
        },
        "decision": decision,
        "wall_s": summary.get("wall_s"),
        "ms_per_update": 1000.0 * float(timing.get("update", math.nan)) / updates,
        "torch_threads": summary.get("torch_threads"),
        "cpu": cpu_text(cpu_info()),
        "spread": _spread(run_dir),
    }
    if state_dir is not None:
        scfg, ssum, scurve = _run(state_dir)
        same = {
            k: (cfg.get(k), scfg.get(k))
            for k in ("env", "k", "gamma", "d", "batch_size", "steps")
            if cfg.get(k) != scfg.get(k)
        }
        if scfg.get("obs") != "state" or same:
            raise UsageError(
                f"invalid state run {str(state_dir)!r}: it must be a state run of the pilot's env, k, "
                f"gamma, d, batch and budget (differs: {same or {'obs': scfg.get('obs')}})"
            )
        last = [e["success_rate"] for e in scurve[-LAST_EVALS:]]
        rec["state"] = {
            "run_id": Path(state_dir).name,
            "curve": scurve,
            "statistic": sum(last) / len(last) if last else None,
            "wall_s": ssum.get("wall_s"),
            "spread": _spread(state_dir),
        }
    return rec


def _spread(run_dir: Path) -> dict:
    """How well the run's representation tells Four-Rooms' states apart at its initialisation and
    after its last update (fb_core.train.inference.representation_spread): the diagnosis of an
    image run whose F B^T starts at rank 1."""
    from fb_core.train.inference import init_run, load_run, representation_spread

    run = load_run(run_dir)
    return {"init": representation_spread(init_run(run)), "final": representation_spread(run)}


def write_pilot(rec: Mapping, path: Path | None = None) -> list[dict]:
    """Add `rec` to the pilots' record (replacing one of the same name), in the order they ran."""
    from fb_core.io import atomic_write_json

    path = Path(path) if path is not None else PILOTS_FILE
    doc = _read(path)
    names = [p["name"] for p in doc["pilots"]]  # a pilot recorded again keeps its place in the order they ran
    if rec["name"] in names:
        doc["pilots"][names.index(rec["name"])] = dict(rec)
    else:
        doc["pilots"].append(dict(rec))
    atomic_write_json(path, doc)
    return doc["pilots"]


def _read(path: Path) -> dict:
    doc = json.loads(Path(path).read_text(encoding="utf-8")) if Path(path).exists() else {}
    doc.setdefault(
        "what",
        "claim 12's image pilots (issue 41): the image update's cost table measured before designing, then each "
        "pilot's design, why, curve, rule and decision (fb_core/experiments/pilots.py)",
    )
    doc.setdefault("pilots", [])
    return doc


#: The image sizes of the cost table, fb_core.measure.bench.SIZES's names: (image side, batch) each
#: (the bench is a layer above; tests/test_pilots.py checks that the two agree).
COST_SIZES = {"pixels": (64, 128), "pixels-32": (32, 128), "pixels-b32": (64, 32), "pixels-32-b32": (32, 32)}


def write_cost(bench: Mapping, command: str, path: Path | None = None) -> dict:
    """Record the image update's cost table (issue 41, step 1): the `train bench --ceiling-only`
    JSON `bench` of the COST_SIZES, measured side by side in one run, as rows of size, image
    side, batch, path, ms per update, GFLOP per update, achieved GFLOP/s and the fraction of the
    fp32 ceiling, with the command, the CPU and the load it ran under."""
    from fb_core.io import atomic_write_json
    from fb_core.machine import cpu_info, cpu_text

    rows = []
    for c in bench.get("ceiling", []):
        for r in c["rows"]:
            if r["size"] not in COST_SIZES:
                continue
            image, batch = COST_SIZES[r["size"]]
            rows.append(
                {
                    "size": r["size"],
                    "image": image,
                    "batch": batch,
                    "path": r["path"],
                    "threads": r["threads"],
                    "ms_per_update": r["ms_per_update"],
                    "gflop_per_update": r["matmul_gflop_per_update"],
                    "achieved_gflops": r["achieved_gflops"],
                    "fraction_of_fp32_ceiling": r["fraction_of_fp32_ceiling"],
                }
            )
    if {r["size"] for r in rows} != set(COST_SIZES):
        raise UsageError(
            f"invalid cost table: it measures {sorted({r['size'] for r in rows})}; it needs {', '.join(COST_SIZES)}"
        )
    path = Path(path) if path is not None else PILOTS_FILE
    doc = _read(path)
    doc["cost"] = {"command": command, "cpu": cpu_text(cpu_info()), "load_average": bench.get("load_average_start"),
                   "rows": rows}  # fmt: skip
    atomic_write_json(path, doc)
    return doc["cost"]


def pilot_lines(rec: Mapping) -> list[str]:
    """A pilot in a few lines of text (the `pilot` command's output)."""
    d = rec["design"]
    out = [
        f"pilot {rec['name']}: {d['env']}, k {d['k']}, {d['pixel_size']} x {d['pixel_size']} images, batch "
        f"{d['batch_size']}, {d['steps']:,} updates, lr {d['lr_f']:g} ({rec['ms_per_update']:.0f} ms an update, "
        f"{rec['torch_threads']} thread(s), {rec['cpu']})"
    ]
    if rec.get("why"):
        out.append(f"  why: {rec['why']}")
    out.append("  curve: " + ", ".join(f"{e['step']:,}: {e['success_rate']:.2f}" for e in rec["curve"]))
    ranks = [e["stable_rank"] for e in rec["curve"] if e.get("stable_rank") is not None]
    if ranks:
        out.append("  stable rank of F B^T at each evaluation: " + ", ".join(f"{r:.2f}" for r in ranks))
    if rec.get("spread"):
        out.append("  " + _spread_line(rec["spread"], (rec.get("state") or {}).get("spread")))
    out.append("  " + rec["decision"]["reading"])
    if rec.get("state"):
        s = rec["state"]
        out.append(
            f"  beside it, the state run of the same budget and batch: last {LAST_EVALS} evaluations "
            f"{s['statistic']:.3f} (curve " + ", ".join(f"{e['success_rate']:.2f}" for e in s["curve"]) + ")"
        )
    return out


def _spread_line(sp: Mapping, state: Mapping | None = None) -> str:
    """The representation's spread at init and at the end, in one line (the state run's beside)."""

    def one(x: Mapping) -> str:
        return (
            f"features {100 * x['feature_spread']:.1f} % apart, B's mean cosine {x['b_mean_cosine']:.4f}, "
            f"stable rank {x['b_stable_rank']:.2f}"
        )

    text = f"over {sp['init']['points']} free positions: at init {one(sp['init'])}; at the end {one(sp['final'])}"
    if state:
        text += f" (the state run: at init {one(state['init'])}; at the end {one(state['final'])})"
    return text
