"""The operating characteristic of each claim's own rule: the chance that claim n "holds" or
"does not hold" against how true it is, found by running claim n's rule on simulated tables of
claim n's own layout.

A claim's **layout** (``claim_layout``) is read from a real decision table by running the
claim's rule on it once: the groups (training points) its parts compare, which parts share a
group (claim 5's k = 10 group is in every part; claim 10 compares one in-region k with several
outside it), each part's metric, kind and threshold, the seeds each group has and the cap a
"holds" meets (claim 10's too few settings). Nothing about a claim is restated here: a change to
a rule changes its layout. Since issue 38 the layout also carries what the rule's decided parts
record of the new rules: the parts of every map a claim of claims.MAPPED_CLAIMS is judged on (one
family, "large-maze (a)" beside "(a)"); an interaction part's four groups (claim 16: a_hi, a_lo,
b_hi, b_lo, ``PartResult.group_a``, ``group_b`` and ``interaction``); and, for a claim of
claims.FLOOR_CLAIMS whose verdict read the excess over random, each return part's floors as the
rule subtracted them (floor_a, var_a, floor_b, var_b: the excess reading's ``PartResult.floors``,
from fb_core.experiments.design.random_floors).

**How true the claim is** is one number s, the distance of every part's true effect from its
threshold, toward the claim, in thresholds Delta (the effect on the part's compared scale):

==============  ======================  =========================================
kind            true effect theta       s = -1 / 0 / +1
==============  ======================  =========================================
greater         Delta (1 + s)           no effect / at the threshold / twice it
no_gain         Delta (1 - s)           twice the threshold / at it / no effect
equivalent      Delta max(1 - s, 0)     twice the threshold / at it / no effect
==============  ======================  =========================================

so s = 0 puts every part on its threshold at once (the least favourable null of the
intersection-union test: "holds" must stay at or under 2.5 % there), s < 0 makes the claim false
and s > 0 true, by the same margin in every part. For a claim of "greater" parts only, s = -1 is
"no effect" and s = +1 "twice the threshold".

- An **interaction part** (claim 16) has the effect (a_hi - a_lo) - (b_hi - b_lo) on the compared
  scale, and theta is that effect (the table above, its kind's row); the simulation splits it
  evenly, a_hi - a_lo = theta / 2 and b_hi - b_lo = -theta / 2, each pair centred as any group
  (no main effect: on a ratio's log scale, where the rule's floor is a constant, the decision
  reads the interaction only).
- A part the rule also reads on the **excess over random** has two effects: the raw one, and the
  raw one less delta = floor_a - floor_b on the excess. Its verdict is taken only where both
  readings give the same (claims._judge: "holds" needs both to hold, "does not hold" both to
  fail), so theta is the effect of the reading less favourable to the claim (``raw_effects``):
  for 'greater' the raw effect is theta + max(delta, 0) (the smaller of the two is theta), for
  'no_gain' theta + min(delta, 0) (the larger is theta); no rule reads an equivalence on the
  excess, and the simulation refuses one. So s = 0 is again the least favourable null of
  "holds"; at s < 0 the other reading lies |delta| nearer the claim, and "does not hold", which
  needs both readings against, comes more rarely than without the floors (the rule's own
  caution). The floors are the committed numbers, not redrawn: their variances widen each
  interval as they do in the rule.

**The simulated tables** (``simulate``): every seed of every group draws its values on the
metric's compared scale (log for ratios) as N(mean, sd^2), each value then made what a run
reports: a rate rounded to whole episodes, coverage to whole cells, everything clipped to the
metric's range; a group's metrics that are not drawn keep the group's mean over its real runs at
any number of seeds (``with_seeds``: claim 15's rule matches its groups on the mean stable rank).
The model (``Layout.model``, MODELS; issue 40) says where mean and sd come from:

- **"own"** (the page's): each group's own spread, the standard deviation of its real seeds on the
  compared scale (a group with fewer than two values takes the metric's spread pooled over the
  claim's groups), and the rung's means: the group means that give every part its true effect
  (solved over the groups the parts link, breadth first; a constraint that closes a cycle is
  checked) and lie nearest, in least squares, to the groups' own means over their real runs (each
  connected set of groups shifted so that its average is its real groups' average). Groups near a
  bound of their metric stay near it, so that the bounds, the rounding and each group's own spread
  act as they do on the rung's runs.
- **"pooled"** (the page's model until issue 40): one spread per metric pooled over the claim's
  groups (degrees-of-freedom weighted), and each connected set of groups centred on the middle of
  the metric's range (for a ratio, on the rung's own level, its runs' mean log).

**The worst case over part positions** (``worst_case``): "holds" needs every part for, so its
chance is largest when all parts but one are certainly true; for each part j, the tables with part
j at its threshold (s = 0) and every other part clearly true (S_TRUE = +2) give the chance that
part j is decided for on every reading the rule takes, what P(holds) approaches as the other parts
become certain (an upper bound on P(holds) at any position of the others); the largest over the
parts, with its part named (a capped claim never holds: 0).
The decision is the claim's own: each part's interval and the rule's error floor
and bounds (fb_core.analysis.decide: ``compare``, for an interaction part
``compare_interaction``, four independent groups with Welch-Satterthwaite degrees of freedom),
Holm over the claim's parts, intersection-union for "holds", the claim's cap, and for a claim
read on the excess over random the same again on the parts shifted by their floors
(``shift_by_floor``: the effect less delta, the floors' variances added, the runs' degrees of
freedom kept), the two readings combined as claims._judge combines them. ``simulate`` decides the tables
vectorised; ``simulate_tables``
writes the same draws as results tables and judges each with ``claims.judge_results``, and a
test checks that both give the same verdict on every table (the vectorised path is the rule's
path, not a model of it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from fb_core.analysis import claims as C
from fb_core.analysis.decide import (
    ALPHA,
    FOR,
    METRICS,
    _t,
    compare_arrays,
    episodes_of,
    holm,
    is_coverage,
    p_values,
    region,
)
from fb_core.analysis.intervals import metric_range
from fb_core.analysis.points import same_point
from fb_core.analysis.verdicts import FAILS, HOLDS, INCONCLUSIVE, NOT_TESTABLE

S_GRID = np.round(np.linspace(-1.5, 1.5, 19), 6)  # s in steps of 1/6 threshold: -1, 0, +1 are on it
REPS = 2000


@dataclass(frozen=True)
class LayoutPart:
    """One part of a claim's layout: group `a` against group `b` (indices into the groups); an
    interaction part (claim 16) also has `c` and `d`, its effect (a - b) - (c - d); a part the
    rule also reads on the excess over random carries that reading's `floors` (floor_a, var_a,
    floor_b, var_b: verdicts.Part.floors, as the rule read them)."""

    name: str
    metric: str
    kind: str
    margin: float
    a: int
    b: int
    c: int | None = None
    d: int | None = None
    floors: tuple | None = None

    @property
    def interaction(self) -> bool:
        return self.c is not None


@dataclass(frozen=True)
class Layout:
    """What a claim's rule reads of a table: its groups (training points, each with its rows in
    the real table), its parts, and the real table's rows of the claim."""

    claim: int
    groups: tuple  # point dicts (claims.POINT_KEY)
    rows: tuple  # per group: the real rows of that point (seeds)
    parts: tuple  # LayoutPart
    cap: str | None
    table: tuple  # every real row of the claim (the rest of the table the rule sees)
    profile: object
    source: str  # where the layout came from, in words
    sd: tuple = ()  # (metric, spread of one run on the compared scale), pooled over the groups (``_spread``)
    centre: tuple = ()  # (metric, centre of the simulated group means, compared scale) (``_centre``)
    #: per group: ((metric, its own spread of one run on the compared scale, or None with fewer than
    #: two values), ...) and ((metric, its mean over its real runs on the compared scale), ...)
    group_sd: tuple = ()
    group_mean: tuple = ()
    model: str = "own"  # MODELS: each group's own spread and the rung's means, or the pooled model

    def seeds(self) -> list[int]:
        return [len(r) for r in self.rows]

    @property
    def excess(self) -> bool:
        """The rule also reads the parts on the excess over random (claims.FLOOR_CLAIMS, where
        the table has every return group's floor): its parts with ``floors``."""
        return any(p.floors is not None for p in self.parts)


def _same_point(r: dict, p: dict) -> bool:
    """The one notion of a training point (fb_core.analysis.points.same_point)."""
    return same_point(r, p)


def claim_layout(rows: list, claim: int, profile=None, source: str = "") -> Layout | None:
    """The layout of claim `claim` on a decision table (rows with a ``claim`` column, or a
    table of one claim), read by running the claim's rule on it; None where the claim is not
    testable on that table."""
    sub = [r for r in rows if r.get("claim") == claim] if any(r.get("claim") is not None for r in rows) else rows
    if not sub:
        return None
    v = C.judge_results(sub, profile, [claim], power=False)[0]
    if v.verdict == NOT_TESTABLE or not v.parts:
        return None
    # the excess-over-random reading (claims._judge): the same parts in the same order, the
    # return parts with the floors the rule subtracted
    excess = (v.readings.get("excess over random") or {}).get("parts") or ()
    if excess and [x.part for x in excess] != [p.part for p in v.parts]:
        raise ValueError(f"claim {claim}: the excess-over-random reading's parts are not the verdict's")
    groups, index, parts = [], {}, []
    for i, p in enumerate(v.parts):
        ids = []
        for g in (p.group_a, p.group_b, *(p.interaction or ())):
            if g is None:
                raise ValueError(f"claim {claim} part {p.part}: a group of several training points")
            key = tuple(sorted(g.items()))
            if key not in index:
                index[key] = len(groups)
                groups.append(g)
            ids.append(index[key])
        floors = tuple(float(x) for x in excess[i].floors) if excess and excess[i].floors is not None else None
        parts.append(
            LayoutPart(
                p.part,
                p.metric,
                p.test,
                float(p.margin),
                *ids[:2],
                *(ids[2:] if p.interaction else (None, None)),
                floors=floors,
            )
        )
    grows = tuple(tuple(r for r in sub if _same_point(r, g)) for g in groups)
    metrics = sorted({p.metric for p in parts})
    sd = tuple((m, _spread(grows, m)) for m in metrics)
    centre = tuple((m, _centre(grows, m)) for m in metrics)
    used = [sorted({p.metric for p in parts if g in (p.a, p.b, p.c, p.d)}) for g in range(len(groups))]
    group_sd = tuple(tuple((m, _own_spread(r, m)) for m in ms) for r, ms in zip(grows, used))
    group_mean = tuple(tuple((m, _own_mean(r, m)) for m in ms) for r, ms in zip(grows, used))
    return Layout(
        claim, tuple(groups), grows, tuple(parts), v.cap, tuple(sub), profile, source, sd, centre, group_sd, group_mean
    )


def with_seeds(layout: Layout, n: int | None) -> Layout:
    """The layout with every group at n seeds (the first row of each group repeated with seeds
    0 .. n-1, its other metrics at the group's mean: ``_group_means``, each simulated seed's
    continuous diagnostics apart from the others': ``_apart``); n None: the layout's own seeds."""
    if n is None:
        return layout
    rows = tuple(
        tuple(_apart({**g[0], **_group_means(g), "seed": j, "run_id": f"sim-{i}-{j}"}, j) for j in range(n))
        for i, g in enumerate(layout.rows)
    )
    return replace(layout, rows=rows)


def _apart(row: dict, j: int) -> dict:
    """Simulated seed j's row with each continuous diagnostic (claims.CONTINUOUS_METRICS) that lies
    strictly inside its range moved by j parts in 10^12 towards the inside: n seeds at one group
    mean would otherwise carry identical metric vectors wherever their drawn rates coincide, which
    claims.check_table refuses as one run copied; a shift a billion times below any threshold
    changes no decision."""
    out = dict(row)
    for m in C.CONTINUOUS_METRICS:
        v = out.get(m)
        if isinstance(v, float) and math.isfinite(v):
            lo, hi = metric_range(m)
            if (lo is None or v > lo) and (hi is None or v < hi):
                out[m] = v * (1.0 - 1e-12 * j) if hi is not None else v * (1.0 + 1e-12 * j)
    return out


def _group_means(rows) -> dict:
    """{metric: the group's mean over its real runs} of every metric column (decide.METRICS) the
    rows carry, on the compared scale (a ratio's geometric mean): the metrics the simulation does
    not draw keep their group's mean at any number of seeds, so that a rule reading one as a
    covariate (claim 15 matches its groups on the mean stable rank) reads the real table's."""
    out = {}
    for m, spec in METRICS.items():
        v = [r.get(m) for r in rows]
        if not v or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v):
            continue
        if spec.log:
            if min(v) > 0:
                out[m] = float(np.exp(np.mean(np.log(v))))
        else:
            out[m] = float(np.mean(v))
    return out


# ----------------------------------------------------------------------------- the draws
def _tx(metric, x):
    return np.log(x) if METRICS[metric].log else np.asarray(x, dtype=float)


def _spread(group_rows, m: str) -> float:
    """The spread of one run of metric m on the compared scale, pooled over the groups with two
    seeds or more (degrees-of-freedom weighted); 0 where no group has two seeds (the rule's
    floor then sets the standard error)."""
    ss = df = 0.0
    for rows in group_rows:
        v = [r.get(m) for r in rows if isinstance(r.get(m), (int, float)) and math.isfinite(r.get(m))]
        if len(v) >= 2 and (not METRICS[m].log or min(v) > 0):
            x = _tx(m, np.asarray(v, dtype=float))
            ss += float(((x - x.mean()) ** 2).sum())
            df += len(v) - 1
    return math.sqrt(ss / df) if df else 0.0


def _values(rows, m: str) -> np.ndarray:
    """A group's finite values of metric m on the compared scale (a ratio's positive ones, in log)."""
    v = [
        r.get(m)
        for r in rows
        if isinstance(r.get(m), (int, float))
        and not isinstance(r.get(m), bool)
        and math.isfinite(r.get(m))
        and (not METRICS[m].log or r.get(m) > 0)
    ]
    return _tx(m, np.asarray(v, dtype=float)) if v else np.zeros(0)


def _own_spread(rows, m: str) -> float | None:
    """One group's own spread of one run of metric m on the compared scale (its seeds' standard
    deviation, ddof 1); None with fewer than two values."""
    x = _values(rows, m)
    return float(x.std(ddof=1)) if x.size >= 2 else None


def _own_mean(rows, m: str) -> float | None:
    """One group's mean of metric m over its real runs on the compared scale; None without values."""
    x = _values(rows, m)
    return float(x.mean()) if x.size else None


#: The models of the simulated runs (module doc): "own", each group with its own spread and the
#: rung's group means (what the page shows); "pooled", one spread per metric pooled over the claim's
#: groups and the means centred on the middle of the metric's range (the page's model until issue 40).
MODELS = ("own", "pooled")


#: Each model in words (the rules page says which one its numbers come from).
MODEL_TEXT = {
    "own": (
        "each group drawn with its own spread (the standard deviation of its seeds on the rung, on the "
        "compared scale; the claim's pooled spread for a group with fewer than two seeds) around the rung's "
        "means (the group means nearest, in least squares, to the groups' own means on the rung that give "
        "every part its true effect), each value rounded to whole episodes or cells and kept inside its "
        "metric's range as a run reports it"
    ),
    "pooled": (
        "every group drawn with one spread per metric pooled over the claim's groups, its means centred "
        "on the middle of the metric's range (a ratio on the rung's own level)"
    ),
}


def with_model(layout: Layout, model: str) -> Layout:
    """The layout simulated under another model of MODELS."""
    if model not in MODELS:
        raise ValueError(f"unknown model {model!r}: choose from {', '.join(MODELS)}")
    return replace(layout, model=model)


def spreads(layout: Layout) -> dict:
    """{(group, metric): spread of one run on the compared scale} the simulation draws with: the
    group's own (``_own_spread``) under the "own" model, the pooled one (``_spread``) under
    "pooled". A group with fewer than two values, or whose seeds all sit at one value (a success
    rate of 0 in every seed, coverage at its ceiling: a bound or the rounding hides its spread),
    takes the metric's pooled spread: none seen is not none there, once the simulation moves it."""
    pooled = dict(layout.sd)
    own = [dict(g) for g in layout.group_sd] if layout.model == "own" else [{} for _ in layout.groups]
    out = {}
    for p in layout.parts:
        for g in (p.a, p.b, p.c, p.d):
            if g is not None:
                sd = own[g].get(p.metric) if g < len(own) else None
                out[(g, p.metric)] = pooled[p.metric] if not sd else sd  # none seen: the pooled spread
    return out


def effects(layout: Layout, s) -> np.ndarray:
    """(S, parts) true effect theta of every part at each s (module doc's table): of a part the
    rule also reads on the excess over random, the effect of its reading less favourable to
    the claim (``raw_effects``)."""
    s = _per_part(layout, s)
    cols = []
    for j, p in enumerate(layout.parts):
        if p.kind == "greater":
            cols.append(p.margin * (1.0 + s[:, j]))
        elif p.kind == "no_gain":
            cols.append(p.margin * (1.0 - s[:, j]))
        else:
            cols.append(p.margin * np.maximum(1.0 - s[:, j], 0.0))
    return np.stack(cols, axis=-1)


def _per_part(layout: Layout, s) -> np.ndarray:
    """s as (S, parts): one s for every part (a number or (S,)), or one per part ((S, parts):
    ``worst_case`` puts one part at its threshold and the others clearly true)."""
    s = np.asarray(s, dtype=float)
    if s.ndim == 2:
        if s.shape[1] != len(layout.parts):
            raise ValueError(f"claim {layout.claim}: s has {s.shape[1]} columns for {len(layout.parts)} parts")
        return s
    s = np.atleast_1d(s)
    return np.repeat(s[:, None], len(layout.parts), axis=1)


def raw_effects(layout: Layout, s) -> np.ndarray:
    """(S, parts) true effect of every part on the runs' own values (the raw reading): theta
    (``effects``), and for a part the rule also reads on the excess over random, whose effect
    there is the raw one less delta = floor_a - floor_b, the raw effect that puts the less
    favourable of the two readings at theta: theta + max(delta, 0) for 'greater' (the smaller
    of the two is theta), theta + min(delta, 0) for 'no_gain' (the larger is theta)."""
    th = effects(layout, s).copy()
    for j, p in enumerate(layout.parts):
        if p.floors is None:
            continue
        delta = p.floors[0] - p.floors[2]
        if p.kind == "greater":
            th[:, j] += max(delta, 0.0)
        elif p.kind == "no_gain":
            th[:, j] += min(delta, 0.0)
        else:  # no rule reads an equivalence on the excess over random: its s is not defined here
            raise ValueError(f"claim {layout.claim} part {p.name}: an equivalence read on the excess over random")
    return th


def _centre(group_rows, metric: str) -> float:
    """Where the simulated group means are centred, on the compared scale: the middle of a
    bounded metric's range; for a ratio (no middle) the rung's own level, its groups' mean log."""
    lo, hi = metric_range(metric)
    if METRICS[metric].log:
        v = [
            r.get(metric)
            for rows in group_rows
            for r in rows
            if isinstance(r.get(metric), (int, float)) and math.isfinite(r.get(metric)) and r.get(metric) > 0
        ]
        return float(np.mean(np.log(v))) if v else 0.0
    return (lo + hi) / 2.0 if lo is not None and hi is not None else 0.0


def _inside(m: str, vals: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """The shift (S,) of a set of group means `vals` (groups, S) on the compared scale moved the
    least that puts every mean inside metric m's range (on the compared scale: a ratio's in log);
    where the set is wider than the range, its middle at the range's middle."""
    lo, hi = metric_range(m)
    if METRICS[m].log:
        lo = math.log(lo) if lo is not None and lo > 0 else None
        hi = math.log(hi) if hi is not None and hi > 0 else None
    top, bottom = vals.max(axis=0) + shift, vals.min(axis=0) + shift
    out = shift.copy()
    if hi is not None:
        out = np.where(top > hi, out - (top - hi), out)
    if lo is not None:
        out = np.where(bottom + (out - shift) < lo, out + (lo - bottom - (out - shift)), out)
    if lo is not None and hi is not None:
        wide = vals.max(axis=0) - vals.min(axis=0) > hi - lo
        out = np.where(wide, (lo + hi) / 2 - (vals.max(axis=0) + vals.min(axis=0)) / 2, out)
    return out


def _mean_of(layout: Layout, g: int, m: str) -> float | None:
    return dict(layout.group_mean[g]).get(m) if g < len(layout.group_mean) else None


def means(layout: Layout, s) -> dict:
    """{(group, metric): (S,) mean on the compared scale}: every part's constraint mean_a -
    mean_b = its raw effect (``raw_effects``; an interaction part's two, mean_a - mean_b = theta /
    2 and mean_c - mean_d = -theta / 2) solved over the groups it links (breadth first from the
    first group of each connected set; a constraint that closes a cycle is checked), each set
    placed by the layout's model (module doc): under "own" nearest its groups' own means in least
    squares, under "pooled" centred (``_centre``)."""
    th = raw_effects(layout, s)  # (S, P)
    out = {}
    for m in sorted({p.metric for p in layout.parts}):
        # (a, b, effect) constraints mean_a - mean_b = effect; an interaction part (a - b) - (c - d)
        # = theta is two: a - b = theta / 2 and c - d = -theta / 2 (module doc)
        edges = []
        for j, p in enumerate(layout.parts):
            if p.metric != m:
                continue
            if p.interaction:
                edges += [(p.a, p.b, th[:, j] / 2.0), (p.c, p.d, -th[:, j] / 2.0)]
            else:
                edges.append((p.a, p.b, th[:, j]))
        nodes = sorted({i for a, b, _ in edges for i in (a, b)})
        seen: dict[int, np.ndarray] = {}
        for start in nodes:
            if start in seen:
                continue
            comp = {start: np.zeros(th.shape[0])}
            todo = [start]
            while todo:
                g = todo.pop(0)
                for a, b, eff in edges:
                    for x, y, sign in ((a, b, -1.0), (b, a, 1.0)):
                        if x == g:
                            val = comp[g] + sign * eff
                            if y not in comp:
                                comp[y] = val
                                todo.append(y)
                            elif not np.allclose(comp[y], val):
                                raise ValueError(
                                    f"claim {layout.claim}: parts close an inconsistent cycle (groups {a}, {b})"
                                )
            if layout.model == "own" and all(_mean_of(layout, g, m) is not None for g in comp):
                # the rung's means: the shift that brings the set's solved means nearest (least squares)
                # to its groups' own means over their real runs, every part's effect kept, then moved
                # the least that keeps every mean inside the metric's range (a true mean lies inside it)
                shift = np.mean([_mean_of(layout, g, m) - val for g, val in comp.items()], axis=0)
                shift = _inside(m, np.stack(list(comp.values())), shift)
            else:
                shift = dict(layout.centre)[m] - np.mean(list(comp.values()), axis=0)
            for g, val in comp.items():
                seen[g] = val + shift
        for g, val in seen.items():
            out[(g, m)] = val
    return out


def _finish(metric: str, raw: np.ndarray, row: dict) -> np.ndarray:
    """What a run reports: whole episodes for a rate, whole cells for coverage, the range."""
    lo, hi = metric_range(metric)
    if METRICS[metric].binomial:
        e = episodes_of(row)
        raw = np.round(raw * e) / e
    elif is_coverage(metric) and row.get("env"):
        cells = _cells(row["env"])
        raw = np.round(raw * cells) / cells
    if lo is not None:
        raw = np.maximum(raw, lo)
    if hi is not None:
        raw = np.minimum(raw, hi)
    return raw


def _cells(env: str) -> int:
    from fb_core.analysis.decide import _free_cells

    return _free_cells(env)


def draw(layout: Layout, s, reps: int, seed: int = 0) -> dict:
    """{(group, metric): (S, reps, n) raw values}: the simulated runs (module doc)."""
    rng = np.random.default_rng(seed)
    sd = spreads(layout)
    mu = means(layout, s)
    out = {}
    for (g, m), mean in sorted(mu.items()):
        n = len(layout.rows[g])
        z = rng.standard_normal((mean.shape[0], reps, n))
        x = mean[:, None, None] + sd[(g, m)] * z
        raw = np.exp(x) if METRICS[m].log else x
        out[(g, m)] = _finish(m, raw, layout.rows[g][0])
    return out


# ----------------------------------------------------------------------------- the decision
def _floors(metric: str, x: np.ndarray, rows) -> np.ndarray:
    """Per-run floor variances of raw values x (..., n), as Metric.floor_var."""
    m = METRICS[metric]
    if m.binomial:
        e = np.array([episodes_of(r) for r in rows], dtype=float)
        p = (np.round(x * e) + 2.0) / (e + 4.0)
        return p * (1.0 - p) / (e + 4.0)
    return np.broadcast_to(np.array([m.floor_var(0.5, r) for r in rows], dtype=float), x.shape)


def _near_bound(metric: str, x, rows) -> np.ndarray:
    """Whether every raw value of x (..., n) lies at one bound of the metric or within its floor
    of it (Metric.near_bound, vectorised)."""
    m = METRICS[metric]
    out = np.zeros(x.shape[:-1], dtype=bool)
    for b in m.bounds:
        if b is None or (m.log and b <= 0):
            continue
        tol = np.array([m.floor_sd_at(b, r) + 1e-9 for r in rows])
        out |= (np.abs(x - b) <= tol).all(-1)
    return out


def _at_bound(metric: str, xa, xb, ra, rb) -> np.ndarray:
    """decide.compare's at_bound: both groups' runs together at one bound."""
    return _near_bound(metric, np.concatenate([xa, xb], axis=-1), [*ra, *rb])


def _interaction_arrays(xs, fs, alpha: float = ALPHA) -> dict:
    """decide.compare_interaction vectorised: xs, four (..., n_i) arrays on the compared scale
    (a_hi, a_lo, b_hi, b_lo), fs their per-run floor variances; diff (a_hi - a_lo) - (b_hi -
    b_lo), se from each group's variance floored by its mean floor variance, Welch-Satterthwaite
    df over the four groups (infinite at se 0), the 1 - 2 alpha interval."""
    ns = [x.shape[-1] for x in xs]
    mu = [x.mean(-1) for x in xs]
    diff = (mu[0] - mu[1]) - (mu[2] - mu[3])
    v = [np.maximum(x.var(-1, ddof=1), f.mean(-1)) / n for x, f, n in zip(xs, fs, ns)]
    tot = sum(v)
    se = np.sqrt(tot)
    with np.errstate(divide="ignore", invalid="ignore"):
        df = np.where(se > 0, tot**2 / sum(x**2 / (n - 1) for x, n in zip(v, ns)), np.inf)
    q = _t(1.0 - alpha, df)
    return {"diff": diff, "se": se, "df": df, "lower": diff - q * se, "upper": diff + q * se}


def _part_stat(layout: Layout, p: LayoutPart, values: dict) -> dict | None:
    """One part's statistic on the drawn tables (diff, se, df: arrays (S, reps)) and `bound`
    (every run at a bound: the part decides nothing), as the rule's decide.compare or, for an
    interaction part, decide.compare_interaction computes it; None where a group has fewer
    than two seeds (no interval: too few seeds)."""
    ids = (p.a, p.b, p.c, p.d) if p.interaction else (p.a, p.b)
    xs = [values[(g, p.metric)] for g in ids]
    rs = [layout.rows[g] for g in ids]
    if p.interaction:
        bound = np.logical_and.reduce([_near_bound(p.metric, x, r) for x, r in zip(xs, rs)])
    else:
        bound = _at_bound(p.metric, *xs, *rs)
    if min(x.shape[-1] for x in xs) < 2:
        return None
    tx = [_tx(p.metric, x) for x in xs]
    fl = [_floors(p.metric, x, r) for x, r in zip(xs, rs)]
    r = _interaction_arrays(tx, fl) if p.interaction else compare_arrays(*tx, *fl, False)
    return {"diff": r["diff"], "se": r["se"], "df": r["df"], "bound": bound}


def _shift(st: dict, floors: tuple) -> dict:
    """decide.shift_by_floor on the arrays: the effect less floor_a - floor_b, the floors'
    variances added to the effect's, the runs' degrees of freedom kept."""
    fa, va, fb, vb = floors
    return {**st, "diff": st["diff"] - (fa - fb), "se": np.sqrt(st["se"] ** 2 + va + vb)}


def _family(layout: Layout, stats: list, shape) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(holds, fails, for) of one reading: every part for (intersection-union), or Holm over the
    parts' against p-values rejecting one; the claim's cap turns a holds to inconclusive; `for`
    (S, reps, parts), each part decided for."""
    outs, pas = [], []
    for p, st in zip(layout.parts, stats):
        if st is None:  # too few seeds: undecided, decides nothing
            outs.append(np.zeros(shape, dtype=bool))
            pas.append(np.ones(shape))
            continue
        q = _t(1.0 - ALPHA, st["df"])
        o = region(p.kind, st["diff"] - q * st["se"], st["diff"] + q * st["se"], p.margin)
        outs.append((o == FOR) & ~st["bound"])
        _, pa = p_values(p.kind, st["diff"], st["se"], st["df"], p.margin)
        pas.append(np.where(st["bound"] | ~np.isfinite(pa), 1.0, pa))
    ok = np.stack(outs, -1)  # (S, reps, P)
    pa = np.stack(pas, -1)
    holds = ok.all(-1)
    fails = holm(pa, ALPHA).any(-1) & ~holds
    if layout.cap:
        holds = np.zeros_like(holds)
    return holds, fails, ok


def _decide(layout: Layout, values: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``decide_draws`` with, third, each part decided for on every reading the rule takes
    (S, reps, parts)."""
    shape = next(iter(values.values())).shape[:-1]
    raw = [_part_stat(layout, p, values) for p in layout.parts]
    holds, fails, ok = _family(layout, raw, shape)
    if layout.excess:
        shifted = [st if st is None or p.floors is None else _shift(st, p.floors) for p, st in zip(layout.parts, raw)]
        hx, fx, okx = _family(layout, shifted, shape)
        holds, fails, ok = holds & hx, fails & fx, ok & okx
    return holds, fails, ok


def decide_draws(layout: Layout, values: dict) -> tuple[np.ndarray, np.ndarray]:
    """(holds, fails) boolean arrays (S, reps) of claim n's rule on the drawn tables. Where the
    rule also reads the parts on the excess over random (``Layout.excess``: claims._judge), the
    same parts are decided again with the floors subtracted (``_shift``), and the verdict is the
    two readings' where they agree, else inconclusive: holds = holds on both, does not hold =
    does not hold on both."""
    holds, fails, _ = _decide(layout, values)
    return holds, fails


#: "Clearly true" in the worst case over part positions: every other part two thresholds beyond its
#: threshold toward the claim (a 'greater' part at three times it, a 'no gain' part at minus the
#: threshold, an equivalence at no difference).
S_TRUE = 2.0


def worst_case(layout: Layout, reps: int = REPS, seed: int = 0, others: float = S_TRUE) -> dict:
    """The least favourable position of the parts for "holds" (issue 40): for each part j, the
    tables with part j's true effect at its threshold (s = 0) and every other part clearly true
    (s = `others`); the chance that part j is decided for on every reading the rule takes, which
    is the chance the claim holds as the other parts become certain (holds needs every part for:
    intersection-union), the claim's cap aside. Returns {"holds": the largest over the parts,
    "part": its name, "by_part": {name: chance}}; a capped claim (claim 10's too few settings)
    never holds: 0. A claim of one part: its chance at s = 0."""
    P = len(layout.parts)
    s = np.full((P, P), float(others))
    np.fill_diagonal(s, 0.0)
    _, _, ok = _decide(layout, draw(layout, s, reps, seed))
    by = {p.name: (0.0 if layout.cap else float(ok[j, :, j].mean())) for j, p in enumerate(layout.parts)}
    part = max(by, key=lambda n: by[n])
    return {"holds": by[part], "part": part, "by_part": by}


def simulate(layout: Layout, s=S_GRID, reps: int = REPS, seed: int = 0) -> list[dict]:
    """One row per s: P(holds), P(does not hold), P(inconclusive) of the claim's rule on `reps`
    simulated tables of the layout (with its seeds per group)."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    holds, fails = decide_draws(layout, draw(layout, s, reps, seed))
    seeds = sorted(set(layout.seeds()))
    return [
        {
            "claim": layout.claim,
            "s": float(x),
            "seeds": "/".join(map(str, seeds)),
            "holds": float(h.mean()),
            "fails": float(f.mean()),
            "inconclusive": float(1.0 - h.mean() - f.mean()),
            "reps": reps,
        }
        for x, h, f in zip(s, holds, fails)
    ]


def simulate_tables(layout: Layout, s, reps: int, seed: int = 0):
    """The same draws as ``simulate`` (same seed) at one s (a number, or one s per part as
    ``worst_case`` places them), written as results tables and judged by the claim's rule
    (claims.judge_results): yields (verdict, holds, fails) per table, where holds and fails are
    the vectorised decision of the same table."""
    values = draw(layout, np.atleast_2d(np.asarray(s, dtype=float)) if np.ndim(s) else [s], reps, seed)
    holds, fails = decide_draws(layout, values)
    part_groups = set(range(len(layout.groups)))
    rest = [r for r in layout.table if not any(_same_point(r, layout.groups[g]) for g in part_groups)]
    for i in range(reps):
        rows = list(rest)
        for g, grows in enumerate(layout.rows):
            for j, r in enumerate(grows):
                new = {**r, "run_id": f"sim-{g}-{j}"}
                for (gg, m), v in values.items():
                    if gg == g:
                        new[m] = float(v[0, i, j])
                        if m == "episodic_return" and "success_rate" in new:
                            new["success_rate"] = new[m]
                rows.append(new)
        v = C.judge_results(rows, layout.profile, [layout.claim], power=False)[0].verdict
        yield v, bool(holds[0, i]), bool(fails[0, i])


def verdict_of(holds: bool, fails: bool) -> str:
    return HOLDS if holds else FAILS if fails else INCONCLUSIVE


# ----------------------------------------------------------------------------- the page's layouts
def image_layout(rows: list, profile=None, source: str = "") -> Layout | None:
    """Claim 12 where no image run exists: its rule on claim 5 (a)'s two groups relabelled as
    image runs (the state runs' seeds and spread stand in for the images')."""
    base = claim_layout(rows, 5, profile)
    if base is None:
        return None
    a, b = base.parts[0].a, base.parts[0].b
    img = [
        {**r, "obs": "pixels", "claim": 12, "run_id": f"img-{g}-{j}"}
        for g in (a, b)
        for j, r in enumerate(base.rows[g])
    ]
    return claim_layout(img, 12, profile, source or "claim 5 (a)'s state groups as image runs (no image run exists)")


def layouts_by_rung(tables: dict) -> dict:
    """{rung: {claim: Layout}} from {rung: decision table}: every claim 4-16 testable on the
    rung, and claim 12, where the rung has no image runs, on claim 5 (a)'s groups
    (``image_layout``)."""
    out = {}
    for rung, rows in tables.items():
        lays = {}
        for n in C.CLAIM_FUNCTIONS:
            lay = claim_layout(rows, n, None, f"{rung}")
            if lay is not None:
                lays[n] = lay
        if 12 not in lays:
            lay = image_layout(rows, None, f"{rung}, 5 (a) as images")
            if lay is not None:
                lays[12] = lay
        out[rung] = dict(sorted(lays.items()))
    return out


def strongest_layouts(by_rung: dict) -> dict:
    """{claim: Layout} on the last rung (ladder order) where the claim is testable."""
    out = {}
    for lays in by_rung.values():
        out.update(lays)
    return dict(sorted(out.items()))


def curves(layouts: dict, seeds=(None, 5, 8), reps: int = REPS, s=S_GRID) -> list[dict]:
    """Every layout's operating characteristic at its own seeds (None) and at each n of `seeds`."""
    out = []
    for n, lay in layouts.items():
        for k in seeds:
            for row in simulate(with_seeds(lay, k), s, reps, seed=1000 * n + (k or 0)):
                out.append(
                    {
                        **row,
                        "seeds_key": "own" if k is None else str(k),
                        "source": lay.source,
                        "parts": len(lay.parts),
                        "kinds": "/".join(sorted({p.kind for p in lay.parts})),
                    }
                )
    return out


#: The oc_table's column of the worst case over part positions (``worst_case``).
WORST = "worst case: holds"


def oc_table(by_rung: dict, reps: int = REPS, extra_seeds=(5, 8), model: str = "own") -> list[dict]:
    """The page's table: for every claim, one row per rung it is testable on (at that rung's
    seeds) and one per n of `extra_seeds` (on the strongest rung's layout), with P(holds) and
    P(does not hold) at s = -1, 0, +1 (module doc) and the worst case over part positions for
    "holds" (``worst_case``: its chance and the part at its threshold), under `model` (MODELS)."""
    strong = strongest_layouts(by_rung)
    out = []
    for n in sorted(strong):
        specs = [(rung, lays[n], None) for rung, lays in by_rung.items() if n in lays]
        specs += [(strong[n].source, strong[n], k) for k in extra_seeds]
        for rung, lay, k in specs:
            lay = with_model(with_seeds(lay, k), model)
            rows = simulate(lay, [-1.0, 0.0, 1.0], reps, seed=1000 * n + (k or 0))
            row = {"claim": n, "layout": rung, "seeds": rows[0]["seeds"]}
            for r, name in zip(rows, ("s = -1", "s = 0", "s = +1")):
                row[f"{name}: holds / not"] = f"{r['holds']:.3f} / {r['fails']:.3f}"
            w = worst_case(lay, reps, seed=1000 * n + 500 + (k or 0))
            row[WORST] = f"{w['holds']:.3f}" + (f" {w['part']}" if len(lay.parts) > 1 else "")
            out.append(row)
    return out


def summary(curves_: list[dict], at=(-1.0, 0.0, 1.0)) -> list[dict]:
    """P(holds) and P(does not hold) of every claim at s = -1, 0, +1 (module doc)."""
    out = []
    for c in curves_:
        if any(math.isclose(c["s"], a) for a in at):
            out.append(
                {
                    "claim": c["claim"],
                    "seeds per group": c["seeds"],
                    "s": c["s"],
                    "P(holds)": c["holds"],
                    "P(does not hold)": c["fails"],
                    "P(inconclusive)": c["inconclusive"],
                }
            )
    return out


def _floor_sd(metric: str, centre: float, row: dict) -> float:
    """The rule's per-run error floor at the simulation's centre, on the compared scale."""
    raw = math.exp(centre) if METRICS[metric].log else centre
    return math.sqrt(METRICS[metric].floor_var(raw, row))


#: The most seeds per group this project can train at a rung's budget: the long rung trains the
#: paper's 5; 8 would cost 1.6x its slices (about 14 h on 2 cores), the most a rung here plans for.
TRAINABLE_SEEDS = 8


def power_table(layouts: dict, most: int = 40, trainable: int = TRAINABLE_SEEDS) -> list[dict]:
    """Per claim: the fewest seeds per group for an 80 % chance of "holds" at s = +1, whether
    the project can train that many (`trainable`), the spread of one run and the rule's per-run
    error floor, each in thresholds (the reason a claim cannot reach it: a spread or floor near
    a threshold or above needs many seeds; for a rate the floor is the binomial error of the
    run's evaluation episodes, which seeds do not shrink per run)."""
    out = []
    for n, lay in layouts.items():
        need = seeds_for_power(lay, most=most)
        if lay.cap:
            why = f"capped: {lay.cap}"
        elif need is None:
            why = f"> {most} seeds"
        elif need > trainable:
            why = f"more than {trainable} seeds"
        else:
            why = ""
        sd, centre = dict(lay.sd), dict(lay.centre)
        margin = {m: min(p.margin for p in lay.parts if p.metric == m) for m in sd}
        row0 = lay.rows[0][0]
        spread = "; ".join(
            f"{m}: {sd[m] / margin[m]:.2g} / {_floor_sd(m, centre[m], row0) / margin[m]:.2g}" for m in sorted(sd)
        )
        out.append(
            {
                "claim": n,
                "layout": lay.source,
                "parts": len(lay.parts),
                "spread / floor": spread,
                "seeds for 80 %": need if need is not None else f"> {most}",
                "reachable": bool(need is not None and need <= trainable),
                "why not": why,
            }
        )
    return out


def seeds_for_power(
    layout: Layout, target: float = 0.8, s: float = 1.0, most: int = 40, reps: int = 1000
) -> int | None:
    """The fewest seeds per group (2 .. most) at which the claim holds with chance >= target
    at s (default: every part one threshold beyond its threshold, toward the claim); None if
    more than `most` (or never: a capped claim)."""
    if layout.cap:
        return None

    def power(n):
        return simulate(with_seeds(layout, n), [s], reps, seed=7 + n)[0]["holds"]

    if power(most) < target:
        return None
    lo, hi = 1, most
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if power(mid) >= target else (mid, hi)
    return hi
