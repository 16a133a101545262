"""Statistics over seeds: mean and Student-t confidence interval (scipy), grouped aggregates."""

from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np
from scipy import stats


def mean_ci(values: Iterable[float], confidence: float = 0.95) -> dict:
    """Mean and the two-sided Student-t interval of the mean: mean +- t_{(1+c)/2, n-1} s / sqrt(n),
    s the sample standard deviation (ddof = 1). Non-finite values are dropped; with one value
    the interval is undefined (NaN half width)."""
    x = np.asarray([float(v) for v in values if v is not None and math.isfinite(float(v))], dtype=float)
    n = int(x.size)
    if n == 0:
        return {"n": 0, "mean": math.nan, "std": math.nan, "sem": math.nan, "half_width": math.nan,
                "ci_low": math.nan, "ci_high": math.nan}
    mean = float(x.mean())
    if n == 1:
        return {"n": 1, "mean": mean, "std": math.nan, "sem": math.nan, "half_width": math.nan,
                "ci_low": math.nan, "ci_high": math.nan}
    std = float(x.std(ddof=1))
    sem = std / math.sqrt(n)
    half = float(stats.t.ppf(0.5 + confidence / 2.0, df=n - 1)) * sem
    return {"n": n, "mean": mean, "std": std, "sem": sem, "half_width": half,
            "ci_low": mean - half, "ci_high": mean + half}


def _key(row: dict, by: Sequence[str]) -> tuple:
    return tuple(row.get(b) for b in by)


def aggregate(rows: Sequence[dict], by: Sequence[str], value: str, confidence: float = 0.95) -> list[dict]:
    """Group tidy rows by the columns `by` and summarise column `value` over each group (the
    seeds): one row per group with the `by` columns, n, mean, std, sem, half_width, ci_low,
    ci_high and the raw values. Groups keep the sorted order of their keys."""
    groups: dict[tuple, list] = {}
    for r in rows:
        groups.setdefault(_key(r, by), []).append(r.get(value))
    out = []
    for key in sorted(groups, key=lambda k: tuple((v is None, v) for v in k)):
        vals = [v for v in groups[key] if v is not None]
        out.append({**dict(zip(by, key)), "metric": value, **mean_ci(vals, confidence),
                    "values": [float(v) for v in vals]})
    return out


def select(rows: Sequence[dict], **equals) -> list[dict]:
    """Rows whose columns equal the given values (floats compared with a relative 1e-9)."""
    def match(r):
        for k, v in equals.items():
            got = r.get(k)
            if isinstance(v, float) or isinstance(got, float):
                if got is None or v is None or not math.isclose(float(got), float(v), rel_tol=1e-9):
                    return False
            elif got != v:
                return False
        return True
    return [r for r in rows if match(r)]


def welch_t(a: Sequence[float], b: Sequence[float]) -> dict:
    """Welch's t-test of mean(a) > mean(b) (one-sided p); NaN where either has < 2 values."""
    a = [float(v) for v in a if v is not None and math.isfinite(float(v))]
    b = [float(v) for v in b if v is not None and math.isfinite(float(v))]
    diff = (np.mean(a) - np.mean(b)) if a and b else math.nan
    if len(a) < 2 or len(b) < 2:
        return {"diff": float(diff), "t": math.nan, "p_greater": math.nan}
    res = stats.ttest_ind(a, b, equal_var=False, alternative="greater")
    return {"diff": float(diff), "t": float(res.statistic), "p_greater": float(res.pvalue)}


def table_text(aggs: Sequence[dict], by: Sequence[str], digits: int = 3) -> str:
    """A plain-text table of `aggregate` rows: the by-columns, n, mean and the 95 % interval."""
    head = [*by, "n", "mean", "95% CI"]
    body = []
    for a in aggs:
        ci = (f"[{a['ci_low']:.{digits}g}, {a['ci_high']:.{digits}g}]" if math.isfinite(a["half_width"]) else "-")
        body.append([*(f"{a[b]:g}" if isinstance(a[b], float) else str(a[b]) for b in by), str(a["n"]),
                     f"{a['mean']:.{digits}g}", ci])
    widths = [max(len(str(x)) for x in col) for col in zip(head, *body)]
    fmt = "  ".join(f"{{:>{w}}}" for w in widths)
    return "\n".join(fmt.format(*row) for row in [head, *body])
