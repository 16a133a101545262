"""The decision rule of every continuous claim's part, its power and its operating
characteristic: one place, vectorised over repetitions, so that the verdicts on the page and
the simulations that check them run the same code.

The rule (written down before any number of the new rules was seen; RULES_VERSION in
fb_core.analysis.verdicts):

- **Unit.** The seed. A group is the runs of one training point, one value per seed. The
  evaluation task set is fixed (the trainer's ``eval_episodes`` = 50 (start, goal) pairs drawn
  from ``eval_seed`` 12345, the same for every run), so the only independent replication is
  the seed.
- **Unpaired, and why.** Runs of the same seed share their random streams (network
  initialisation, exploration noise, replay sampling are all derived from the seed alone), so
  a pairing by seed is possible. It helps only if the seed's effect carries over from one
  training point to another: a different k or gamma changes every trajectory from the first
  step on, so only the initial weights stay shared. The committed runs show no such carry-over:
  the within-seed correlation between two training points, pooled over every pair of points
  that share their seeds (``seed_pairing_correlation``, computed on the claims page), is near
  zero. A paired test would then halve the degrees of freedom (1 instead of about 2 with two
  seeds, 2 instead of about 4 with three) for no gain in precision, so every comparison is
  unpaired: Welch's t on the two groups' seeds (``PAIRED = False``; the paired path is kept,
  and tested against scipy, for a rules version that decides otherwise).
- **A floor on the standard error.** A run's value is itself measured with error: a success
  rate over E evaluation episodes has a binomial error, coverage counts whole cells, the
  diagnostics are computed on a 512-transition sample. Identical seeds therefore do not mean
  certainty: every per-run variance is at least the metric's measurement variance
  (``Metric.floor_var``), so the standard error of a difference is at least that of the
  evaluation itself. k = 10 at 0.22 x 3 seeds against k = 50 at 0.20 x 3 is then a 0.02 gap
  with a standard error of about 0.05, undecided.
- **One smallest effect of interest, used on both sides.** Each part has a threshold Delta on
  its scale (``Metric.sesoi``: 0.10 of success rate, 0.10 of coverage, 0.05 of normalised
  entropy, a factor 1.25 for Bellman errors and stable ranks). With the 95 % interval
  [lower, upper] of the effect theta (two-sided; each bound is a one-sided 2.5 % test):

  ==============  =======================  =========================  ====================
  kind            the part says            for (holds)                against
  ==============  =======================  =========================  ====================
  greater         theta >= Delta           lower > Delta              upper < Delta
  no_gain         theta < Delta            upper < Delta              lower > Delta
  equivalent      abs(theta) < Delta       -Delta < lower, upper <    lower > Delta or
                                           Delta                      upper < -Delta
  ==============  =======================  =========================  ====================

  Otherwise the part is undecided. The for and against regions of theta touch only at the
  threshold, so as seeds grow every true effect converges to one decision and none flips
  between the two; a flat trend (theta = 0) is "against" a part that says "greater", and a
  gain smaller than Delta is against it too (an effect too small to be the one the claim is
  about).
- **At a bound.** When every run of both groups sits at the same bound of the metric or
  within its measurement floor of it (a success rate of 0 everywhere, or one success in a
  group's 150 episodes; coverage 1 everywhere, or one cell short in a run), the part is *not
  informative at this budget*: the metric cannot show a difference there, whatever the claim
  (a ceiling or floor effect, not a logical emptiness: "vacuous" is kept for checks that
  cannot fail by logic, claim 3). The floor of a run is the one its standard error is
  floored by (``Metric.floor_sd_at``): for a rate, the binomial standard deviation at the
  bound over the run's episodes (about 1.3 episodes of 50); for coverage, one free cell; for
  the other metrics, ``floor_sd`` on the compared scale.
- **Combination** (fb_core.analysis.verdicts.combine): a claim holds when every part is for
  (intersection-union test, level 2.5 % without correction); it does not hold when some part
  is against after Holm's step-down correction over its parts (level 2.5 % for the family);
  otherwise it is inconclusive, with the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

LEVEL = 0.95  # every interval on the claims page and the figure pages: two-sided 95 %
ALPHA = (1.0 - LEVEL) / 2.0  # each one-sided decision: 2.5 %
FOR, AGAINST, UNDECIDED = "for", "against", "undecided"
TOO_FEW_SEEDS, OVERLAP = "too few seeds", "intervals overlap"
AT_BOUND = "not informative at this budget"  # both groups at a bound of the metric or within its floor of it
KINDS = ("greater", "no_gain", "equivalent")
PAIRED = False  # compare two groups paired by seed (module doc: unpaired, and why)
POWER_TARGET = 0.8  # "seeds for an 80 % chance of a decision"
POWER_MAX_SEEDS = 200


@dataclass(frozen=True)
class Metric:
    """How one summary metric is compared: its scale, bounds, threshold and measurement floor."""

    name: str
    log: bool  # compared as ratios: the effect is log(a) - log(b)
    sesoi: float  # the smallest effect of interest, on the compared scale (log scale when log)
    floor_sd: float  # per-run measurement standard deviation on the compared scale (non-binomial metrics)
    binomial: bool = False  # a rate over the run's evaluation episodes: binomial floor instead of floor_sd
    why: str = ""

    @property
    def bounds(self) -> tuple:
        """(lowest, highest) the metric can take (fb_core.analysis.intervals.METRIC_RANGES)."""
        from fb_core.analysis.intervals import metric_range

        return metric_range(self.name)

    def floor_var(self, value: float, row: dict | None = None) -> float:
        """The per-run measurement variance of one run's value, on the compared scale."""
        if self.binomial:
            episodes = episodes_of(row)
            x = round(float(value) * episodes)
            p = (x + 2.0) / (episodes + 4.0)  # Agresti-Coull: never 0 at a rate of 0 or 1
            return p * (1.0 - p) / (episodes + 4.0)
        if is_coverage(self.name) and row and row.get("env"):
            return (1.0 / _free_cells(row["env"])) ** 2  # one free cell
        return self.floor_sd**2

    def floor_sd_at(self, bound: float, row: dict | None = None) -> float:
        """How close to `bound` (raw scale) a run's value must be to count as at the bound: the
        run's measurement floor there (module doc, "At a bound"); on the raw scale."""
        if self.log:  # the floor is on the log scale: the raw band is bound * (exp(floor) - 1)
            return abs(bound) * math.expm1(self.floor_sd) if bound > 0 else 0.0
        return math.sqrt(self.floor_var(bound, row))

    def near_bound(self, values, rows) -> float | None:
        """The bound of the metric that every value lies at or within its floor of, or None."""
        for b in self.bounds:
            if b is None or (self.log and b <= 0):
                continue
            if values and all(abs(v - b) <= self.floor_sd_at(b, r) + 1e-9 for v, r in zip(values, rows)):
                return b
        return None


DEFAULT_EPISODES = 50  # the paper's evaluation episodes, assumed where a table does not say


def episodes_of(row: dict | None) -> int:
    """A run's evaluation episodes: its ``eval_episodes``, DEFAULT_EPISODES where the table has
    none (a table's value is checked before it is judged: claims.check_table)."""
    e = (row or {}).get("eval_episodes")
    return DEFAULT_EPISODES if e is None else int(e)


def _free_cells(env: str) -> int:
    from fb_core.maps import free_cells

    return int(len(free_cells(env)))


_RATE = (
    "a success rate over the run's evaluation episodes (reward 1 at the goal, the episode ends "
    "there, so the return is the success rate): 0.10 is 5 of 50 episodes, about 1.4 binomial standard "
    "errors of one run's rate at 0.5, so a smaller difference cannot be resolved run by run; the paper's "
    "return bars differ by tenths"
)
METRICS: dict[str, Metric] = {
    m.name: m
    for m in (
        Metric("episodic_return", False, 0.10, 0.0, True, _RATE),
        Metric("success_rate", False, 0.10, 0.0, True, _RATE),
        Metric(
            "coverage",
            False,
            0.10,
            0.0,
            False,
            "the share of a maze's free cells visited: 'not much affected' is a difference below a tenth of "
            "the maze, about one of Large-Maze's corridors; the per-run floor is one cell",
        ),
        Metric(
            "bellman_error",
            True,
            math.log(1.25),
            0.01,
            False,
            "a ratio: the paper's Bellman figures show several-fold effects, so a change below a quarter is "
            "'no change' at the scale it draws; computed on 512 replay transitions, floor 1 % per run",
        ),
        Metric("normalized_bellman_error", True, math.log(1.25), 0.01, False, "as the Bellman error"),
        Metric(
            "stable_rank",
            True,
            math.log(1.25),
            0.01,
            False,
            "a ratio (stable rank >= 1, rank one at the bound): a change below a quarter is not the "
            "collapse or spread the spectral figures show; floor 1 % per run",
        ),
        Metric(
            "spectral_entropy",
            False,
            0.05,
            0.01,
            False,
            "normalised entropy in [0, 1]: 0.05 is a twentieth of its range; floor 0.01 per run",
        ),
    )
}


#: Claim 13's coverage at each of its checkpoints (fb_core.experiments.profiles.COVERAGE_CHECKPOINTS,
#: the table's ``coverage_at_B`` columns): coverage's scale, threshold and floor, one column each.
def _checkpoint_metrics() -> dict:
    from fb_core.experiments.profiles import COVERAGE_CHECKPOINTS

    base = METRICS["coverage"]
    words = {
        "endpoint": "coverage after {b:,} base steps; as coverage",
        "path": "coverage along the path (every base step's cell) after {b:,} base steps; as coverage",
        "agent": "coverage (the replay's positions) after {b:,} agent steps; as coverage",
    }
    return {
        coverage_column(b, kind): Metric(
            coverage_column(b, kind), base.log, base.sesoi, base.floor_sd, base.binomial, words[kind].format(b=b)
        )
        for at in COVERAGE_CHECKPOINTS.values()
        for b in sorted(at.values())
        for kind in COVERAGE_KINDS
    }


#: The coverage readings at a checkpoint (issue 38): the endpoint metric (the positions the replay
#: holds) at base steps, the path metric (every base step's cell) at base steps, and the endpoint
#: metric at agent steps (the paper's "one interaction per training step").
COVERAGE_KINDS = ("endpoint", "path", "agent")
_COVERAGE_PREFIX = {"endpoint": "coverage_at_", "path": "path_coverage_at_", "agent": "coverage_agent_at_"}


def coverage_column(steps: int, kind: str = "endpoint") -> str:
    """The table column (and metric) of coverage at a checkpoint: `kind` 'endpoint' (after `steps`
    base environment steps), 'path' (the path metric at base steps) or 'agent' (the endpoint
    metric after `steps` agent steps)."""
    return f"{_COVERAGE_PREFIX[kind]}{int(steps)}"


def is_coverage(name: str) -> bool:
    """Coverage, final or at a checkpoint (its floor is one free cell of the row's maze)."""
    return name == "coverage" or any(name.startswith(p) for p in _COVERAGE_PREFIX.values())


METRICS.update(_checkpoint_metrics())


def metric(name: str) -> Metric:
    return METRICS[name]


# ----------------------------------------------------------------------------- statistics
def _t(q, df):
    return stats.t.ppf(q, df)


def compare_arrays(
    xa: np.ndarray, xb: np.ndarray, fa: np.ndarray, fb: np.ndarray, paired: bool, alpha: float = ALPHA
) -> dict:
    """Vectorised over leading axes: xa (..., n_a), xb (..., n_b) values on the compared scale,
    fa, fb their per-run floor variances (same shapes). Paired: n_a == n_b, seed-aligned.
    Returns arrays: diff, se, df, lower, upper (the 1 - 2 alpha interval), var_a, var_b (the
    per-run variances used: observed, floored), floored (the floor was binding)."""
    xa, xb, fa, fb = (np.asarray(v, dtype=float) for v in (xa, xb, fa, fb))
    na, nb = xa.shape[-1], xb.shape[-1]
    diff = xa.mean(-1) - xb.mean(-1)
    if paired:
        d = xa - xb  # (..., n)
        obs = d.var(-1, ddof=1)
        flo = (fa + fb).mean(-1)
        var = np.maximum(obs, flo)
        se = np.sqrt(var / na)
        df = np.full(diff.shape, na - 1.0)
        va = vb = var / 2.0
        floored = flo > obs
    else:
        oa, ob = xa.var(-1, ddof=1), xb.var(-1, ddof=1)
        va, vb = np.maximum(oa, fa.mean(-1)), np.maximum(ob, fb.mean(-1))
        floored = (fa.mean(-1) > oa) | (fb.mean(-1) > ob)
        se = np.sqrt(va / na + vb / nb)
        df = (va / na + vb / nb) ** 2 / ((va / na) ** 2 / (na - 1) + (vb / nb) ** 2 / (nb - 1))
    q = _t(1.0 - alpha, df)
    return {
        "diff": diff,
        "se": se,
        "df": df,
        "lower": diff - q * se,
        "upper": diff + q * se,
        "var_a": va,
        "var_b": vb,
        "floored": floored,
    }


def region(kind: str, lower, upper, margin: float):
    """Outcome arrays ('for' / 'against' / 'undecided') of the decision regions (module doc)."""
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if kind == "greater":
        f, a = lower > margin, upper < margin
    elif kind == "no_gain":
        f, a = upper < margin, lower > margin
    elif kind == "equivalent":
        f, a = (lower > -margin) & (upper < margin), (lower > margin) | (upper < -margin)
    else:
        raise ValueError(f"unknown kind {kind!r}: choose from {', '.join(KINDS)}")
    return np.where(f, FOR, np.where(a, AGAINST, UNDECIDED))


def p_values(kind: str, diff, se, df, margin: float) -> tuple:
    """(p_for, p_against): the one-sided p-values whose rejection at alpha is the interval
    rule of `region` (p_for < alpha <=> for; p_against < alpha <=> against), for Holm."""
    diff, se, df = (np.asarray(v, dtype=float) for v in (diff, se, df))
    with np.errstate(divide="ignore", invalid="ignore"):
        up = (diff - margin) / se  # > 0: above the threshold
        lo = (diff + margin) / se
    if kind == "greater":
        return stats.t.sf(up, df), stats.t.cdf(up, df)
    if kind == "no_gain":
        return stats.t.cdf(up, df), stats.t.sf(up, df)
    return np.maximum(stats.t.cdf(up, df), stats.t.sf(lo, df)), np.minimum(stats.t.sf(up, df), stats.t.cdf(lo, df))


def holm(p: np.ndarray, alpha: float = ALPHA) -> np.ndarray:
    """Holm's step-down rejections along the last axis: p (..., m) -> bool (..., m)."""
    p = np.asarray(p, dtype=float)
    m = p.shape[-1]
    order = np.argsort(p, axis=-1)
    ps = np.take_along_axis(p, order, -1)
    ok = ps < alpha / (m - np.arange(m))  # (..., m)
    keep = np.cumprod(ok, axis=-1).astype(bool)  # stop at the first non-rejection
    out = np.zeros_like(keep)
    np.put_along_axis(out, order, keep, -1)
    return out


# --------------------------------------------------------------------------- one comparison
def _finite_pairs(rows, name, log):
    """The finite values of `name` (a table's values are checked before they are judged:
    claims.check_table refuses a value outside the metric's range, e.g. a Bellman error <= 0)."""
    vals, seeds, floors, kept = [], [], [], []
    m = METRICS.get(name)
    for r in rows:
        v = r.get(name)
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
            continue
        if log and v <= 0:
            raise ValueError(f"{name} = {v} is not positive: it is compared as a ratio")
        vals.append(float(v))
        seeds.append(r.get("seed"))
        floors.append(m.floor_var(v, r) if m else 0.0)
        kept.append(r)
    return vals, seeds, floors, kept


def compare(rows_a, rows_b, name: str, alpha: float = ALPHA, paired: bool | None = None) -> dict:
    """One comparison of two groups of runs in metric `name` (its scale and floor from
    METRICS): Welch's t, or (paired=True, default PAIRED) paired by seed when both groups have
    the same distinct seeds.
    Returns n_a, n_b, mean_a, mean_b (raw scale), diff, se, df, lower, upper (compared scale),
    paired, floored, at_bound, var_a, var_b, sd (per-seed spread of the effect: the paired
    differences' standard deviation, or the pooled one)."""
    m = METRICS[name]
    va, sa, fa, ra = _finite_pairs(rows_a, name, m.log)
    vb, sb, fb, rb = _finite_pairs(rows_b, name, m.log)
    out = {
        "n_a": len(va),
        "n_b": len(vb),
        "mean_a": float(np.mean(va)) if va else math.nan,
        "mean_b": float(np.mean(vb)) if vb else math.nan,
        "diff": math.nan,
        "se": math.nan,
        "df": math.nan,
        "t": math.nan,
        "lower": math.nan,
        "upper": math.nan,
        "paired": False,
        "floored": False,
        "at_bound": False,
        "sd": math.nan,
        "log": m.log,
    }
    out["at_bound"] = bool(va and vb and m.near_bound(va + vb, ra + rb) is not None)
    tx = np.log if m.log else (lambda x: np.asarray(x, dtype=float))
    if va and vb:
        out["diff"] = float(np.mean(tx(va)) - np.mean(tx(vb)))
    if len(va) < 2 or len(vb) < 2:
        return out
    paired = (PAIRED if paired is None else paired) and (
        None not in sa and sorted(sa) == sorted(sb) and len(set(sa)) == len(sa)
    )
    if paired:
        ia, ib = np.argsort(sa), np.argsort(sb)
        xa, xb = tx(np.asarray(va)[ia]), tx(np.asarray(vb)[ib])
        ffa, ffb = np.asarray(fa)[ia], np.asarray(fb)[ib]
    else:
        xa, xb, ffa, ffb = tx(np.asarray(va)), tx(np.asarray(vb)), np.asarray(fa), np.asarray(fb)
    r = compare_arrays(xa, xb, ffa, ffb, paired, alpha)
    n = len(va)
    sd = math.sqrt(2.0 * float(r["var_a"])) if paired else math.sqrt((float(r["var_a"]) + float(r["var_b"])) / 2.0)
    out.update(
        diff=float(r["diff"]),
        se=float(r["se"]),
        df=float(r["df"]),
        t=float(r["diff"] / r["se"]) if r["se"] > 0 else math.nan,
        lower=float(r["lower"]),
        upper=float(r["upper"]),
        paired=bool(paired),
        floored=bool(r["floored"]),
        sd=sd,
        var_a=float(r["var_a"]),
        var_b=float(r["var_b"]),
        n=n,
    )
    return out


def shift_by_floor(
    stat: dict, floor_a: float, var_a: float, floor_b: float, var_b: float, alpha: float = ALPHA
) -> dict:
    """`compare`'s statistic read on the excess over each group's own random floor (issue 38):
    group a's mean less `floor_a`, b's less `floor_b`, so the effect moves by floor_a - floor_b,
    and the floors' own sampling variances (`var_a`, `var_b`, from their episodes) add to the
    effect's variance (the floors are independent of the runs). The degrees of freedom stay the
    runs' (Welch's), which only widens the interval where the floors' variance matters. Only an
    absolute metric (a rate) can be shifted; a ratio metric is refused."""
    if stat["log"]:
        raise ValueError("a floor is subtracted from an absolute metric (a rate), not a ratio")
    out = dict(stat)
    shift = float(floor_a) - float(floor_b)
    out["mean_a"], out["mean_b"] = stat["mean_a"] - floor_a, stat["mean_b"] - floor_b
    out["diff"] = stat["diff"] - shift
    if math.isfinite(stat["se"]):
        se = math.sqrt(stat["se"] ** 2 + var_a + var_b)
        q = float(_t(1.0 - alpha, stat["df"]))
        out.update(
            se=se, lower=out["diff"] - q * se, upper=out["diff"] + q * se, t=out["diff"] / se if se > 0 else math.nan
        )
    return out


def compare_interaction(a_hi, a_lo, b_hi, b_lo, name: str, alpha: float = ALPHA) -> dict:
    """The interaction of two factors in metric `name` (issue 38, claim 16): the effect
    mean(a_hi) - mean(a_lo) (on the compared scale: log for ratio metrics) at one level of the
    second factor, less the same effect mean(b_hi) - mean(b_lo) at the other. Four independent
    groups (unpaired, as every comparison here): each group's variance is its seeds' variance,
    floored by the metric's measurement variance; se = sqrt(sum var_i / n_i) and Welch-
    Satterthwaite degrees of freedom over the four groups. `mean_a` and `mean_b` are the two
    effects; `sd` is the per-seed spread that gives this se with two groups of the mean size
    (what seeds_for_decision reads)."""
    m = METRICS[name]
    tx = np.log if m.log else (lambda x: np.asarray(x, dtype=float))
    groups = [_finite_pairs(rows, name, m.log) for rows in (a_hi, a_lo, b_hi, b_lo)]
    ns = [len(g[0]) for g in groups]
    out = {
        "n_a": min(ns[0], ns[1]),
        "n_b": min(ns[2], ns[3]),
        "mean_a": math.nan,
        "mean_b": math.nan,
        "diff": math.nan,
        "se": math.nan,
        "df": math.nan,
        "t": math.nan,
        "lower": math.nan,
        "upper": math.nan,
        "paired": False,
        "floored": False,
        "at_bound": False,
        "sd": math.nan,
        "log": m.log,
    }
    if min(ns) == 0:
        return out
    means = [float(np.mean(tx(g[0]))) for g in groups]
    out["mean_a"], out["mean_b"] = means[0] - means[1], means[2] - means[3]
    out["diff"] = out["mean_a"] - out["mean_b"]
    out["at_bound"] = all(m.near_bound(g[0], g[3]) is not None for g in groups)
    if min(ns) < 2:
        return out
    v, floored = [], False
    for g, n in zip(groups, ns):
        obs = float(np.var(tx(g[0]), ddof=1))
        fl = float(np.mean(g[2]))
        floored |= fl > obs
        v.append(max(obs, fl) / n)
    se = math.sqrt(sum(v))
    df = sum(v) ** 2 / sum(x**2 / (n - 1) for x, n in zip(v, ns)) if se > 0 else math.inf
    q = float(_t(1.0 - alpha, df))
    nbar = sum(ns) / 4.0
    out.update(
        se=se,
        df=df,
        t=out["diff"] / se if se > 0 else math.nan,
        lower=out["diff"] - q * se,
        upper=out["diff"] + q * se,
        floored=floored,
        sd=se * math.sqrt(nbar / 2.0),
    )
    return out


def decide(stat: dict, kind: str, margin: float) -> tuple:
    """(outcome, reason) of one comparison at level ALPHA (before Holm's correction)."""
    if stat["at_bound"]:
        return UNDECIDED, AT_BOUND
    if not math.isfinite(stat["lower"]):
        return UNDECIDED, TOO_FEW_SEEDS
    out = str(region(kind, stat["lower"], stat["upper"], margin))
    return out, (OVERLAP if out == UNDECIDED else None)


# --------------------------------------------------------------------------------- power
def decision_probability(
    kind: str,
    effect: float,
    sd: float,
    margin: float,
    n: int,
    paired: bool | None = None,
    alpha: float = ALPHA,
    nodes: int = 400,
) -> float:
    """P(the part is decided, for or against) with n seeds per group, a true effect `effect`
    and a per-seed spread `sd` of the effect (the paired differences' sd; for unpaired groups
    the per-group sd), under the normal model the t interval assumes: the estimate is
    N(effect, se^2) and, independently, the estimated se is se * sqrt(chi2_df / df); the
    probability is averaged over `nodes` quantiles of that chi-square (exact up to the
    quadrature; checked against simulation of the rule in the tests)."""
    if n < 2 or not math.isfinite(sd) or sd <= 0:
        return math.nan
    paired = PAIRED if paired is None else paired
    if paired:  # the paired differences' variance: sd^2 chi2_{n-1} / (n - 1)
        se = sd / math.sqrt(n)
        df = n - 1.0
        u = np.sqrt(stats.chi2.ppf((np.arange(nodes) + 0.5) / nodes, df) / df)  # estimated se / true se
        h = float(_t(1.0 - alpha, df)) * u  # half width of the interval in units of the true se
    else:  # Welch: two independent sample variances, each sd^2 chi2_{n-1} / (n - 1), and its own df
        se = sd * math.sqrt(2.0 / n)
        k = int(math.sqrt(nodes * 10))
        v = stats.chi2.ppf((np.arange(k) + 0.5) / k, n - 1.0) / (n - 1.0)  # s^2 / sd^2 of one group
        va, vb = np.meshgrid(v, v)
        u = np.sqrt((va + vb) / 2.0).ravel()
        dfw = ((va + vb) ** 2 / ((va**2 + vb**2) / (n - 1.0))).ravel()
        h = _t(1.0 - alpha, dfw) * u
    a, m = effect / se, margin / se
    cdf = stats.norm.cdf
    if kind in ("greater", "no_gain"):  # decided when the interval excludes the threshold
        p = cdf(a - m - h) + cdf(m - a - h)
    else:  # for: inside (-m, m); against: wholly above m or below -m
        p_for = np.clip(cdf(m - h - a) - cdf(-m + h - a), 0.0, None)
        p = p_for + cdf(a - m - h) + cdf(-m - a - h)
    return float(np.clip(p, 0.0, 1.0).mean())


def seeds_for_decision(
    kind: str,
    effect: float,
    sd: float,
    margin: float,
    paired: bool | None = None,
    target: float = POWER_TARGET,
    alpha: float = ALPHA,
) -> int | None:
    """The fewest seeds per group giving a `target` chance of a decision at this effect and
    spread; None if more than POWER_MAX_SEEDS (the effect sits at the threshold)."""
    if not (math.isfinite(effect) and math.isfinite(sd)):
        return None

    def ok(n):
        p = decision_probability(kind, effect, sd, margin, n, paired, alpha)
        return math.isfinite(p) and p >= target

    if not ok(POWER_MAX_SEEDS):
        return None
    lo, hi = 1, POWER_MAX_SEEDS  # the chance of a decision grows with n: bisect for the first n that reaches it
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


# ------------------------------------------------------------------ operating characteristic
def operating_characteristic(
    kind: str,
    margin: float,
    sd: float,
    effects,
    seeds=(3, 5, 10),
    parts: int = 1,
    floor_var: float = 0.0,
    reps: int = 4000,
    seed: int = 0,
) -> list[dict]:
    """P(holds), P(does not hold), P(inconclusive) of a claim of `parts` parts of one kind,
    each with the same true effect, against the true effect, by simulation of the rule itself
    (compare_arrays, region, p_values, holm): per seed the two groups' values ~ N(effect, sd^2)
    and N(0, sd^2), compared as the rule compares them (PAIRED), with a per-run floor variance
    `floor_var`. One row per (seeds, effect)."""
    rng = np.random.default_rng(seed)
    effects = np.asarray(list(effects), dtype=float)
    out = []
    for n in seeds:
        shape = (effects.size, reps, parts, n)
        if PAIRED:  # (E, reps, parts, n) per-seed differences; b = 0
            a, b = effects[:, None, None, None] + sd * rng.standard_normal(shape), np.zeros(shape)
        else:  # two independent groups of n seeds
            a = effects[:, None, None, None] + sd * rng.standard_normal(shape)
            b = sd * rng.standard_normal(shape)
        fl = np.full(shape, floor_var)
        r = compare_arrays(a, b, fl, fl, PAIRED)
        outc = region(kind, r["lower"], r["upper"], margin)  # (E, reps, parts)
        holds = (outc == FOR).all(-1)
        pf, pa = p_values(kind, r["diff"], r["se"], r["df"], margin)
        fails = holm(pa).any(-1) & ~holds
        for i, e in enumerate(effects):
            ph, pfl = float(holds[i].mean()), float(fails[i].mean())
            out.append({"seeds": int(n), "effect": float(e), "holds": ph, "fails": pfl, "inconclusive": 1.0 - ph - pfl})
    return out


WHY_T = (
    "Why Student's t over seeds and not a permutation test, a bootstrap or rliable's probability of improvement: "
    "with n seeds per group a permutation test has at most C(2n, n) arrangements (2^n sign flips paired), so its "
    "smallest one-sided p is 1/20 at n = 3 unpaired and 1/8 paired, never below 2.5 %: it can never decide anything "
    "at these sizes. A bootstrap over 2 to 5 seeds resamples from 2 to 5 values: its intervals are too narrow (they "
    "ignore the sampling variance of the spread) and undercover. rliable's stratified bootstrap was designed for "
    "many tasks x a few seeds; on one task it inherits the bootstrap's problem. The t interval is exact for normal "
    "seeds and its quantiles are wide at few degrees of freedom "
    f"({stats.t.ppf(1 - ALPHA, 2):.1f} at two, {stats.t.ppf(1 - ALPHA, 4):.1f} at four): the honest price of few "
    "seeds, large effects decided and small ones left undecided."
)


def seed_pairing_correlation(rows: list, metrics=None) -> list[dict]:
    """The within-seed correlation between two training points that share their seeds, pooled
    over every such pair of points (same env and obs) of a runs table: per metric, the values of
    each point centred on its mean (log scale for the ratio metrics), then
    sum(a_s b_s) / sqrt(sum a_s^2 sum b_s^2) over all pairs and seeds. Near zero, pairing by seed
    would gain nothing (module doc)."""
    import itertools

    groups = {}
    for r in rows:
        key = (r["env"], r["obs"], r["k"], r["gamma"], r["d"], r["steps"])
        groups.setdefault(key, {})[r["seed"]] = r
    out = []
    for name in metrics or [m for m in METRICS if m != "success_rate"]:
        m = METRICS[name]
        num = da = db = 0.0
        pairs = 0
        for (ka, a), (kb, b) in itertools.combinations(sorted(groups.items(), key=lambda x: str(x[0])), 2):
            if ka[:2] != kb[:2]:
                continue
            common = sorted(set(a) & set(b))
            xa = np.array([a[s].get(name) for s in common], dtype=float)
            xb = np.array([b[s].get(name) for s in common], dtype=float)
            ok = np.isfinite(xa) & np.isfinite(xb) & ((xa > 0) & (xb > 0) if m.log else True)
            xa, xb = xa[ok], xb[ok]
            if xa.size < 2:
                continue
            if m.log:
                xa, xb = np.log(xa), np.log(xb)
            xa, xb = xa - xa.mean(), xb - xb.mean()
            num, da, db, pairs = num + float(xa @ xb), da + float(xa @ xa), db + float(xb @ xb), pairs + 1
        if pairs and da > 0 and db > 0:
            out.append({"metric": name, "pairs of points": pairs, "correlation": num / math.sqrt(da * db)})
    return out
