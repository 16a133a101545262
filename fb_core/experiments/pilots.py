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
    from fb_core.experiments.design import random_floors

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
                rows.append({k: r[k] for k in ("step", "success_rate", "episodic_return") if k in r})
    return rows


def pilots() -> list[dict]:
    """Every recorded pilot, in the order they ran (empty before the first)."""
    if not PILOTS_FILE.exists():
        return []
    return json.loads(PILOTS_FILE.read_text(encoding="utf-8"))["pilots"]
