"""Statistics over seeds: mean and Student-t confidence interval (scipy), grouped aggregates,
Welch's t and the Wilson interval of a proportion. The claims' decision rule is
fb_core.analysis.decide."""

from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np
from scipy import stats

from fb_core.analysis.points import same_value


def mean_ci(values: Iterable[float], confidence: float = 0.95) -> dict:
    """Mean and the two-sided Student-t interval of the mean: mean +- t_{(1+c)/2, n-1} s / sqrt(n),
    s the sample standard deviation (ddof = 1). Non-finite values are dropped; with one value
    the interval is undefined (NaN half width)."""
    x = np.asarray([float(v) for v in values if v is not None and math.isfinite(float(v))], dtype=float)
    n = int(x.size)
    if n == 0:
        return {
            "n": 0,
            "mean": math.nan,
            "std": math.nan,
            "sem": math.nan,
            "half_width": math.nan,
            "ci_low": math.nan,
            "ci_high": math.nan,
        }
    mean = float(x.mean())
    if n == 1:
        return {
            "n": 1,
            "mean": mean,
            "std": math.nan,
            "sem": math.nan,
            "half_width": math.nan,
            "ci_low": math.nan,
            "ci_high": math.nan,
        }
    std = float(x.std(ddof=1))
    sem = std / math.sqrt(n)
    half = float(stats.t.ppf(0.5 + confidence / 2.0, df=n - 1)) * sem
    return {
        "n": n,
        "mean": mean,
        "std": std,
        "sem": sem,
        "half_width": half,
        "ci_low": mean - half,
        "ci_high": mean + half,
    }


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
        out.append(
            {**dict(zip(by, key)), "metric": value, **mean_ci(vals, confidence), "values": [float(v) for v in vals]}
        )
    return out


def select(rows: Sequence[dict], **equals) -> list[dict]:
    """Rows whose columns equal the given values, as one training point does
    (fb_core.analysis.points.same_value: floats within its one tolerance)."""
    return [r for r in rows if all(same_value(k, r.get(k), v) for k, v in equals.items())]


def welch_t(a: Sequence[float], b: Sequence[float]) -> dict:
    """Welch's t-test of mean(a) > mean(b) (one-sided p); NaN where either has < 2 values.
    Computed by `welch` (groups without spread handled exactly, no scipy precision warning)."""
    w = welch(a, b)
    return {"diff": w["diff"], "t": w["t"], "p_greater": w["p_greater"]}


def table_text(aggs: Sequence[dict], by: Sequence[str], digits: int = 3) -> str:
    """A plain-text table of `aggregate` rows: the by-columns, n, mean and the 95 % interval."""
    head = [*by, "n", "mean", "95% CI"]
    body = []
    for a in aggs:
        ci = f"[{a['ci_low']:.{digits}g}, {a['ci_high']:.{digits}g}]" if math.isfinite(a["half_width"]) else "-"
        body.append(
            [
                *(f"{a[b]:g}" if isinstance(a[b], float) else str(a[b]) for b in by),
                str(a["n"]),
                f"{a['mean']:.{digits}g}",
                ci,
            ]
        )
    widths = [max(len(str(x)) for x in col) for col in zip(head, *body)]
    fmt = "  ".join(f"{{:>{w}}}" for w in widths)
    return "\n".join(fmt.format(*row) for row in [head, *body])


# Welch's t (descriptive; the claims' decisions are fb_core.analysis.decide, whose one-sided
# level ALPHA, 2.5 %, welch()'s bounds share: together the two-sided 95 % interval)
from fb_core.analysis.decide import ALPHA  # noqa: E402


def _finite(values) -> np.ndarray:
    return np.asarray([float(v) for v in values if v is not None and math.isfinite(float(v))], dtype=float)


def welch(a: Sequence[float], b: Sequence[float], log: bool = False, alpha: float = ALPHA) -> dict:
    """Welch's unequal-variance t statistics of diff = mean(a) - mean(b) (of the logarithms with
    log=True: a ratio test, for positive metrics that vary over orders of magnitude).

    Returns n_a, n_b, mean_a, mean_b (of the raw values), diff, se, df (Welch-Satterthwaite),
    t, p_greater (H1: diff > 0), p_less (H1: diff < 0), and lower / upper: the one-sided
    (1 - alpha) confidence bounds of diff (together the two-sided 1 - 2 alpha interval). With
    fewer than two values in a group everything but the means is NaN. Both groups without
    spread is handled exactly (no division by zero, no warning): the bounds equal diff and the
    p-values are 0 or 1 (0.5 each for no difference)."""
    ra, rb = _finite(a), _finite(b)
    if log:
        ra, rb = ra[ra > 0], rb[rb > 0]
    xa, xb = (np.log(ra), np.log(rb)) if log else (ra, rb)
    out = {
        "n_a": int(xa.size),
        "n_b": int(xb.size),
        "mean_a": float(ra.mean()) if ra.size else math.nan,
        "mean_b": float(rb.mean()) if rb.size else math.nan,
        "diff": math.nan,
        "se": math.nan,
        "df": math.nan,
        "t": math.nan,
        "p_greater": math.nan,
        "p_less": math.nan,
        "lower": math.nan,
        "upper": math.nan,
        "log": log,
        "alpha": alpha,
    }
    if xa.size and xb.size:
        out["diff"] = float(xa.mean() - xb.mean())
    if xa.size < 2 or xb.size < 2:
        return out
    va, vb = float(xa.var(ddof=1)) / xa.size, float(xb.var(ddof=1)) / xb.size
    se = math.sqrt(va + vb)
    diff = out["diff"]
    if se <= 1e-12 * max(1.0, abs(diff)):
        df = float(xa.size + xb.size - 2)
        t = 0.0 if diff == 0 else math.copysign(math.inf, diff)
        pg = 0.5 if diff == 0 else (0.0 if diff > 0 else 1.0)
        out.update(se=0.0, df=df, t=t, p_greater=pg, p_less=1.0 - pg if diff != 0 else 0.5, lower=diff, upper=diff)
        return out
    # the interval is the rules' own (fb_core.analysis.decide.compare_arrays, without floors): one
    # Welch path for the verdicts, the pages and this descriptive summary (issue 43)
    from fb_core.analysis.decide import compare_arrays

    zero = np.zeros(1)
    w = compare_arrays(
        xa[None], xb[None], zero[:, None] * xa[None], zero[:, None] * xb[None], paired=False, alpha=alpha
    )
    se, df = float(w["se"][0]), float(w["df"][0])
    t = diff / se
    out.update(
        se=se,
        df=df,
        t=float(t),
        p_greater=float(stats.t.sf(t, df)),
        p_less=float(stats.t.cdf(t, df)),
        lower=float(w["lower"][0]),
        upper=float(w["upper"][0]),
    )
    return out


def proportion_ci(successes: int, trials: int, confidence: float = 0.95) -> tuple:
    """Wilson score interval of a proportion (scipy.stats.binomtest): inside [0, 1] by
    construction and with close to nominal coverage at small n and at p near 0 or 1, where the
    normal interval leaves [0, 1] or collapses. (NaN, NaN) without trials."""
    if trials <= 0:
        return math.nan, math.nan
    ci = stats.binomtest(int(successes), int(trials)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def success_ci(rates: Iterable[float], episodes: int, confidence: float = 0.95) -> dict:
    """Mean success rate over seeds and its Wilson interval over the pooled evaluation
    episodes (each run's rate times `episodes`, rounded to whole episodes). The interval stays
    in [0, 1]; it treats episodes as independent, so it is narrower than a between-seed
    interval when seeds differ: it describes the evaluation, and the claims decide on the
    per-seed Welch tests instead."""
    x = _finite(rates)
    if not x.size:
        return {"n": 0, "mean": math.nan, "ci_low": math.nan, "ci_high": math.nan, "episodes": 0}
    succ = int(round(float(np.sum(x)) * episodes))
    lo, hi = proportion_ci(succ, episodes * int(x.size), confidence)
    return {"n": int(x.size), "mean": float(x.mean()), "ci_low": lo, "ci_high": hi, "episodes": episodes * int(x.size)}
