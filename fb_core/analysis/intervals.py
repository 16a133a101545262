"""Intervals over seeds that stay inside what a metric can take, at one confidence level.

The unit is the seed: each run gives one value of a metric, and a group of runs (a point of
a figure) is summarised by the mean of its seeds and an interval, chosen by the number of
seeds n:

- n >= 3: a Student-t interval at LEVEL (95 %) computed on a scale where the metric is
  unbounded, then mapped back: the logit of (x - lo) / (hi - lo) for a metric bounded on
  both sides (success rates, returns, coverage, normalised entropy: [0, 1]), the logarithm
  of x - lo for a metric bounded below only (Bellman errors, |Q|: x > 0; the stable rank:
  x >= 1). The bounds then lie inside the metric's range by construction. Values on the
  range's edge (a success rate of 0) are moved inside by EDGE of the range before the
  transform; where the mean of the seeds lies outside the back-transformed interval (a
  skewed group), the interval is widened to contain it, so that a bar's interval always
  contains the bar.
- n = 2: no t-interval (its quantile at one degree of freedom, 12.7, says little): the two
  seeds and their range, min to max.
- n = 1: the value alone, no interval.
- every seed equal: the interval is that value (no spread to estimate).

A metric not in METRIC_RANGES gets a plain Student-t interval on its own scale.
"""

from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np
from scipy import stats

#: The one confidence level of every interval drawn or tabulated in the book.
LEVEL = 0.95

#: What each metric can take: (lowest, highest), None for unbounded. Returns are success rates
#: here (reward 1 at the goal, the episode ends there); the stable rank sum_i s_i^2 / s_1^2 is at
#: least 1; the normalised spectral entropy lies in [0, 1].
METRIC_RANGES: dict[str, tuple] = {
    "episodic_return": (0.0, 1.0),
    "success_rate": (0.0, 1.0),
    "random_episodic_return": (0.0, 1.0),
    "random_success_rate": (0.0, 1.0),
    "coverage": (0.0, 1.0),
    "spectral_entropy": (0.0, 1.0),
    "nse": (0.0, 1.0),
    "stable_rank": (1.0, None),
    "bellman_error": (0.0, None),
    "normalized_bellman_error": (0.0, None),
    "mean_abs_q": (0.0, None),
}

#: How far inside the range a value on its edge is moved before the transform, as a share of
#: the range (bounded metrics) or of the largest value (metrics bounded below): for a success
#: rate, half an episode of the trainer's 50 evaluation episodes (a continuity correction; a
#: smaller one would put a run with no success further from the others on the logit scale
#: than its episodes can tell apart).
EDGE = 0.01

T_RULE = "t"  # n >= 3: Student-t on the metric's unbounded scale
RANGE_RULE = "range"  # n = 2: the two seeds' range
ONE_RULE = "one seed"  # n = 1: no interval
EQUAL_RULE = "no spread"  # every seed equal


def metric_range(metric: str) -> tuple:
    """(lowest, highest) of a metric (None: unbounded); (None, None) for an unknown metric.
    Coverage at a checkpoint (``coverage_at_B``) has coverage's range."""
    if metric.startswith(("coverage_at_", "path_coverage_at_", "coverage_agent_at_")):
        metric = "coverage"
    return METRIC_RANGES.get(metric, (None, None))


def _finite(values) -> np.ndarray:
    return np.asarray([float(v) for v in values if v is not None and math.isfinite(float(v))], dtype=float)


def _transform(x: np.ndarray, lo, hi):
    """(y, inverse): the metric's values on an unbounded scale and the map back."""
    if lo is not None and hi is not None:
        span = hi - lo
        u = np.clip((x - lo) / span, EDGE, 1 - EDGE)
        return np.log(u / (1 - u)), lambda y: lo + span / (1 + math.exp(-y))
    if lo is not None:
        top = float(np.max(x - lo)) if x.size else 1.0
        u = np.maximum(x - lo, EDGE * max(top, 1e-12))
        return np.log(u), lambda y: lo + math.exp(y)
    return x, lambda y: y


def seed_interval(values: Iterable[float], metric: str | None = None, level: float = LEVEL) -> dict:
    """{n, mean, ci_low, ci_high, rule, values} of one group of seeds (module docstring).
    ci_low and ci_high are NaN with one seed or none; with two they are the seeds' range."""
    x = _finite(values)
    n = int(x.size)
    out = {
        "n": n,
        "mean": float(x.mean()) if n else math.nan,
        "ci_low": math.nan,
        "ci_high": math.nan,
        "rule": ONE_RULE,
        "values": [float(v) for v in x],
    }
    if n < 2:
        return out
    if np.ptp(x) == 0:
        return {**out, "ci_low": float(x[0]), "ci_high": float(x[0]), "rule": EQUAL_RULE}
    if n == 2:
        return {**out, "ci_low": float(x.min()), "ci_high": float(x.max()), "rule": RANGE_RULE}
    lo, hi = metric_range(metric or "")
    y, back = _transform(x, lo, hi)
    half = float(stats.t.ppf(0.5 + level / 2, df=n - 1)) * float(y.std(ddof=1)) / math.sqrt(n)
    a, b = back(float(y.mean()) - half), back(float(y.mean()) + half)
    mean = out["mean"]
    return {**out, "ci_low": min(a, b, mean), "ci_high": max(a, b, mean), "rule": T_RULE}


def summarise(rows: Sequence[dict], by: Sequence[str], metric: str, level: float = LEVEL) -> list[dict]:
    """Group tidy rows (one per run) by the columns `by` and give each group's seed interval of
    `metric`: one row per group with the `by` columns, metric, n, mean, ci_low, ci_high, rule and
    the seeds' values, in the sorted order of the groups' keys."""
    groups: dict[tuple, list] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(b) for b in by), []).append(r.get(metric))
    out = []
    for key in sorted(groups, key=lambda k: tuple((v is None, v) for v in k)):
        out.append({**dict(zip(by, key)), "metric": metric, **seed_interval(groups[key], metric, level)})
    return out


def error_bar(agg: dict) -> tuple[float, float]:
    """(below, above) the mean for matplotlib's yerr; (0, 0) without an interval."""
    if not math.isfinite(agg.get("ci_low", math.nan)):
        return 0.0, 0.0
    return max(agg["mean"] - agg["ci_low"], 0.0), max(agg["ci_high"] - agg["mean"], 0.0)


def describe_rule(ns: Iterable[int], level: float = LEVEL) -> str:
    """How the intervals of groups with these numbers of seeds were made, in words, for a caption."""
    ns = sorted({int(n) for n in ns if n})
    pct = f"{100 * level:.0f} %"
    bits = []
    if any(n >= 3 for n in ns):
        bits.append(
            f"with 3 or more seeds the {pct} Student-t interval of the mean on the metric's unbounded scale "
            "(logit for rates and shares in [0, 1], log for positive metrics), mapped back"
        )
    if 2 in ns:
        bits.append("with 2 seeds the range of the two (no t-interval)")
    if 1 in ns:
        bits.append("with 1 seed no interval")
    return "; ".join(bits) if bits else "no interval"


def out_of_range(rows: Iterable[dict]) -> list[dict]:
    """The rows (with metric, ci_low, ci_high) whose interval leaves its metric's range."""
    bad = []
    for r in rows:
        lo, hi = metric_range(str(r.get("metric", "")))
        for key in ("ci_low", "ci_high"):
            try:
                v = float(r.get(key))
            except (TypeError, ValueError):
                continue
            if not math.isfinite(v):
                continue
            if (lo is not None and v < lo - 1e-12) or (hi is not None and v > hi + 1e-12):
                bad.append(r)
                break
    return bad


def best_k_text(rows: Sequence[dict], paper_k: int = 10, metric: str = "episodic_return") -> str:
    """One computed sentence on the best k of one slice of runs (rows at a fixed gamma, d, maze):
    the k with the highest mean `metric` over seeds, its interval, and how it stands against
    the paper's optimum `paper_k` (claims 6 and 10 are written with k = 10 as the optimum):
    whether the two intervals overlap."""
    agg = [a for a in summarise(rows, ["k"], metric) if a["n"]]
    if not agg:
        return "No runs on this slice: no best k."
    best = max(agg, key=lambda a: a["mean"])
    ref = next((a for a in agg if a["k"] == paper_k), None)

    def at(a):
        ci = f" [{a['ci_low']:.2f}, {a['ci_high']:.2f}]" if math.isfinite(a.get("ci_low", math.nan)) else ""
        return f"{a['mean']:.2f}{ci} (n = {a['n']})"

    text = f"The best k here is {best['k']}: {at(best)}"
    if ref is None:
        return text + f"; k = {paper_k}, the paper's optimum, was not trained on this slice."
    if best["k"] == paper_k:
        return text + ", the paper's optimum."
    overlap = (
        math.isfinite(best.get("ci_low", math.nan))
        and math.isfinite(ref.get("ci_high", math.nan))
        and best["ci_low"] <= ref["ci_high"]
    )
    return text + (
        f", against {at(ref)} at k = {paper_k}, the paper's optimum (claims 6 and 10 are written with "
        f"k = {paper_k} as the optimum); the two intervals "
        + ("overlap, so the order of the two is not decided by these seeds." if overlap else "do not overlap.")
    )
