"""Verdicts on the continuous claims (4 to 16 of docs/claims.md), computed from
a per-run results table, never typed by hand. ``results_rows(store, profile)`` is the
decision table: for every claim, one row per run it is judged on, with a ``claim`` column;
``continuous_claims(store, profile)`` judges it, and ``judge_results(rows)`` judges any table
of the same columns (``python cli.py claims --results FILE.csv``; e.g. runs of another FB
implementation, whose table may carry only some metrics: a claim whose metric has no values
is "not testable", naming the column).

Each claim returns a ``Verdict`` (fb_core.analysis.schema): the verdict from the vocabulary
of fb_core.analysis.verdicts, the reason of an "inconclusive", the evidence as text, every
part's decision with its statistic (``PartResult``), and the budget (``Budget``, and in words).
The rule of each claim is the docstring of its function: which groups are
compared (pre-specified: never the best of several), by which kind of comparison. The
comparison itself (unit, pairing, error floor, the smallest effect of interest of each
metric, the decision regions) is fb_core.analysis.decide; the combination of parts (Holm) is
fb_core.analysis.verdicts. Claim-level constants:

- HORIZON_TOLERANCE = 0.10: two (gamma, k) points "share an effective horizon" when
  1 / (1 - gamma^(1/k)) agrees within 10 %; the paper plots return against the horizon on a
  log scale, where 10 % is a small step.
- REGION = [5, 10] and MIN_SLICES = 2 for claim 10.

Definitions: "return" is the summary's ``episodic_return`` on the trainer's evaluation
episodes (a success rate here); the default slice is the profile's ``figure_defaults``
(Four-Rooms, state inputs, nominal gamma 0.95, the profile's d); "seeds" are the runs of one
group, the unit of analysis.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field, replace
from typing import Callable

from fb_core.analysis.decide import LEVEL, METRICS, PAIRED, is_coverage
from fb_core.analysis.intervals import metric_range

#: What identifies a run's training point in a table (with its seed): the one notion of
#: fb_core.analysis.points (POINT_KEY and the settings a table carries, floats within its one
#: tolerance); two rows of one claim with the same point and seed are the same run counted twice.
from fb_core.analysis.points import POINT_KEY, check_points, point_of, point_text, same_value
from fb_core.analysis.registry import REGISTRY, claim_figures  # noqa: F401 (claim_figures: re-exported)
from fb_core.analysis.schema import Budget, Verdict, updates_text
from fb_core.analysis.stats import mean_ci, select, success_ci
from fb_core.analysis.decide import coverage_column
from fb_core.analysis.tables import (
    DESIGNS,
    MAX_K,
    RESULT_METRICS,
    effective_discount,
    effective_horizon,
    missing_runs,
    runs_table,
)
from fb_core.analysis.verdicts import (
    FLOOR_SENSITIVE,
    HOLDS,
    INCONCLUSIVE,
    NOT_TESTABLE,
    NOT_YET,
    TOO_FEW_SETTINGS,
    Part,
    combine,
    failed_parts,
    rules_id,
    scope_text,
)
from fb_core.errors import UsageError
from fb_core.experiments.profiles import COVERAGE_CHECKPOINTS, FULL, PAPER_SEEDS, PROFILES, Profile, get_profile
from fb_core.experiments.store import RunStore

HORIZON_TOLERANCE = 0.10
REGION = (5, 10)  # claim 10: "around 5 to 10" is the closed interval [5, 10] of k
MIN_SLICES = 2  # claim 10: "across moderate gamma and d" needs at least two (gamma, d) slices
#: Claims whose return parts are also read on the excess over each group's own random floor (the
#: success rate of uniform random actions held k base steps on the same map, 2,000 episodes:
#: fb_core.experiments.design.random_floors), issue 38. The rule, written before any excess was
#: computed: where the raw and the excess readings give the same verdict it stands; where they
#: differ the verdict is "inconclusive" for the reason FLOOR_SENSITIVE, the evidence naming both.
FLOOR_CLAIMS = frozenset({5, 6, 7, 10, 11})
#: Claims judged on every map of the table with state inputs (issue 38: "the optimal k is
#: environment-dependent"): each map's parts by the claim's rule at that map's default slice
#: (the default gamma and d), every map's parts then one family. The rule, written before the
#: Maze and Large-Maze runs: the claim holds when every part on every map is for, does not hold
#: when Holm's correction over all of them rejects a part, else inconclusive; each map's own
#: verdict is a reading beside it (``Verdict.readings["map ENV"]``).
MAPPED_CLAIMS = frozenset({5, 6, 10})
#: Claim 15 pairs a k > 1 point with the k = 1 gamma point whose stable rank is nearest (in
#: log); a pair counts only where the two mean stable ranks agree within this ratio (the
#: stable rank's own threshold, 1.25: closer than the smallest difference of interest).
RANK_MATCH = 1.25
STATISTIC = (
    f"per part: the effect's {100 * LEVEL:.0f} % interval over seeds ("
    + (
        "paired by seed where the groups share their seeds, else Welch"
        if PAIRED
        else "Welch's t on the two groups' seeds, unpaired"
    )
    + "), its standard error floored by the metric's measurement error, against one "
    "threshold per part (the smallest effect of interest) on both sides; parts combined by "
    "intersection-union (holds) and Holm (does not hold)"
)
#: Claims whose design compares groups trained for different numbers of updates (claim 13's
#: coverage study at equal base environment steps: steps vary with k); every other part
#: compares groups of one budget, and its budget states each group's updates.
STEPS_BY_GROUP = frozenset({13})
#: Columns a rule may read under another name: the return here is the success rate (reward 1
#: at the goal, the episode ends there), so a table with only ``success_rate`` is judged on it.
ALIASES: dict[str, tuple] = {"episodic_return": ("success_rate",)}
#: The fewest evaluation episodes a run's rate may come from: the success-rate threshold (0.10)
#: must be at least one episode.
MIN_EVAL_EPISODES = math.ceil(1.0 / METRICS["success_rate"].sesoi - 1e-9)
#: The most evaluation episodes a run's rate may come from. The trainer evaluates 50 per run (the
#: paper's count) and the committed random floors use 2,000; 100,000 episodes of up to 1,000 base
#: steps (the time limit) are 10^8 base steps for one evaluation, a hundred times the paper's whole
#: training (1,000,000 updates), so no run's table plausibly says more. A larger count would only
#: shrink the success rate's measurement floor (its binomial error over the episodes) towards
#: nothing, so that identical seeds read as certainty.
MAX_EVAL_EPISODES = 100_000
#: The continuous diagnostics: real-valued statistics of a run's networks (a Bellman error on a
#: sample of 512 replay transitions, a spectrum), never a count. Two runs of one training point do
#: not agree on one of them to every digit unless they are one run (at a bound they can: a stable
#: rank of exactly 1 after a collapse). The rates cannot tell: a success rate over 50 episodes and a
#: coverage in whole cells coincide between honest seeds (two seeds at success 0.0 with the same
#: coverage, or both at 1.0). So a metric vector is distinctive (check_table's repeated runs by
#: content) when it holds one of these strictly inside its range.
CONTINUOUS_METRICS = ("bellman_error", "normalized_bellman_error", "stable_rank", "spectral_entropy")
#: Columns that label a row of the decision table rather than its run (the claim it is judged for,
#: claim 13's design, the claim's figures and studies it is in): the only ones one run may carry
#: differently in different rows.
ROW_LABELS = ("claim", "design", "figures", "studies")
_COVERAGE_AT = ("coverage_at_", "path_coverage_at_", "coverage_agent_at_")

#: The metrics each claim needs: a table without values of one of them makes the claim "not
#: testable" (defined once, in fb_core.analysis.registry).
NEEDS: dict[int, tuple] = {n: c.needs for n, c in REGISTRY.items() if c.needs}


def paper_updates() -> int:
    """Gradient updates per run of the paper (the full profile's resolved configuration)."""
    from fb_core.train.config import make_config

    return int(make_config(FULL.train_profile).steps)


_sel = select  # the rows matching a point (one row selector: fb_core.analysis.stats.select)


def _ks(rows) -> list:
    return sorted({r["k"] for r in rows})


class Ctx:
    """The rows of a results table and the defaults they are judged at. `choose`: the table
    names no profile, so claim `claim`'s d is chosen on the rows it reads (``choose_d``; its
    reason is ``slice_note``), on each map it is judged on."""

    def __init__(
        self,
        rows: list,
        defaults: dict,
        name: str = "results",
        power: bool = True,
        claim: int | None = None,
        choose: bool = False,
    ):
        self.rows, self.fd, self.name, self.power = rows, dict(defaults), name, power
        self.claim, self.choose, self.slice_note = claim, choose, ""
        if choose and claim in SLICE_NEEDS:
            self.fd["d"], self.slice_note = choose_d(claim, rows, self.fd)
        self.state = [r for r in rows if r["env"] == self.fd["env"] and r["obs"] == "state"]
        self.default = _sel(self.state, gamma=float(self.fd["gamma"]), d=self.fd["d"])
        self.paper_updates = paper_updates()

    def with_rows(self, rows: list) -> "Ctx":
        """The same claim and defaults on other rows (its d chosen again on them where chosen)."""
        return Ctx(rows, self.fd, self.name, self.power, self.claim, self.choose)

    def for_env(self, env: str) -> "Ctx":
        """The same table judged at the same defaults on another map (its d chosen again there
        where the table names no profile)."""
        return Ctx(self.rows, {**self.fd, "env": env}, self.name, self.power, self.claim, self.choose)

    def slices(self) -> dict:
        """(gamma, d) -> rows on the default env with state inputs."""
        out = {}
        for r in self.state:
            out.setdefault((r["gamma"], r["d"]), []).append(r)
        return out

    def budget(self, parts: list) -> Budget:
        used = {}
        for p in parts:
            for r in [*p.rows_a, *p.rows_b]:
                used[id(r)] = r
        used = list(used.values())
        steps = {}
        for r in used:
            if r.get("env_steps") is not None:
                steps.setdefault(r["k"], []).append(r["env_steps"])
        seeds, group_steps = {}, {}
        for p in parts:
            seeds[p.a_label] = len(p.values(p.rows_a))
            seeds[p.b_label] = len(p.values(p.rows_b))
            for label, rows in ((p.a_label, p.rows_a), (p.b_label, p.rows_b)):
                group_steps[label] = sorted({r["steps"] for r in rows})
        return Budget(
            updates=tuple(sorted({int(r["steps"]) for r in used})),
            paper_updates=self.paper_updates,
            updates_by_group=group_steps,
            paper_seeds=len(PAPER_SEEDS),
            base_env_steps={str(k): float(sum(v) / len(v)) for k, v in sorted(steps.items())},
            seeds=seeds,
            statistic=STATISTIC,
            level=LEVEL,
        )


def budget_text(budget: Budget) -> str:
    """The budget of a verdict in words, the same for every outcome: "at 15,000 updates per run
    (1.5 % of the paper's 1,000,000) and 3 seeds per group (the paper: 5)"."""
    ups = budget.updates
    if not ups:
        return ""
    paper = budget.paper_updates
    by_group = budget.updates_by_group
    if len(ups) > 1 and by_group:  # a design that varies the updates by group (claim 13) states them per group
        groups = sorted(by_group.items(), key=lambda x: -x[1][0])
        upd = " / ".join(f"{updates_text(v[0])} ({label})" for label, v in groups)
        share = " / ".join(f"{100 * v[0] / paper:.2g} %" for _, v in groups)
    else:
        upd = " / ".join(updates_text(u) for u in ups)
        share = " / ".join(f"{100 * u / paper:.2g} %" for u in ups)
    seeds = sorted(set(budget.seeds.values()))
    st = "/".join(map(str, seeds)) if seeds else "?"
    return (
        f"at {upd} updates per run ({share} of the paper's {updates_text(paper)}) and {st} seeds per group "
        f"(the paper: {budget.paper_seeds or len(PAPER_SEEDS)})"
    )


def _point(rows) -> dict | None:
    """The training point a group of rows shares (POINT_KEY columns: in a checked table they
    identify the point, fb_core.analysis.points), or None if they differ."""
    keys = {point_of(r) for r in rows}
    return dict(zip(POINT_KEY, keys.pop())) if len(keys) == 1 else None


def _check_budgets(n: int, parts: list) -> None:
    """Every group of a part is one training point at one budget (issue 40: runs of several
    points are never pooled as more seeds of one; fb_core.analysis.points), and a part compares
    two groups of one budget (updates per run), unless its claim's design varies the updates by
    group (STEPS_BY_GROUP: claim 13 checks its design's budgets itself, ``_coverage_budget``)."""
    for p in parts:
        for label, rows in (
            (p.a_label, p.rows_a),
            (p.b_label, p.rows_b),
            *((f"{p.b_label} ({i})", r) for i, r in enumerate(p.interaction or (), start=1)),
        ):
            if rows and _point(rows) is None:
                pts = sorted({point_text(dict(zip(POINT_KEY, point_of(r)))) for r in rows})
                raise UsageError(
                    f"invalid results: claim {n} part {p.name}: group {label} holds runs of {len(pts)} "
                    f"training points ({'; '.join(pts)}): a group is one training point at one budget, "
                    "its runs differing in the seed alone"
                )
    if n in STEPS_BY_GROUP:
        return
    for p in parts:
        sa, sb = {r["steps"] for r in p.rows_a}, {r["steps"] for r in p.rows_b}
        if sa != sb:
            raise UsageError(
                f"invalid results: claim {n} part {p.name} compares {p.a_label} at "
                f"{'/'.join(f'{s:,}' for s in sorted(sa))} updates with {p.b_label} at "
                f"{'/'.join(f'{s:,}' for s in sorted(sb))}: the groups of a comparison share their "
                "budget; judge each budget's table on its own"
            )


def _result(n, c: Ctx, parts: list, extra: str = "", verdict=None, reason=None, absent=(), cap=None) -> Verdict:
    """Combine the parts into the claim's verdict and write the evidence (budget first).
    `absent`: the designed parts (name, what) the table has no runs for; a "holds" then says
    on which parts it holds. `cap`: the reason a "holds" of every part is only "inconclusive"
    (claim 10's too few settings)."""
    _check_budgets(n, parts)
    v, r, decided = combine(parts, power=c.power)
    # which training points each group is, an interaction part's second pair too, and the floors of
    # the excess-over-random reading (the simulations of the rules read them: fb_core.analysis.operating)
    decided = [
        replace(
            d,
            group_a=_point(p.rows_a),
            group_b=_point(p.rows_b),
            floors=p.floors,
            interaction=None if p.interaction is None else tuple(_point(r) for r in p.interaction),
        )
        for p, d in zip(parts, decided)
    ]
    if verdict is None:
        verdict, reason = v, r
        if cap and verdict == HOLDS:
            verdict, reason = INCONCLUSIVE, cap
    absent = list(absent)
    if verdict == HOLDS and absent:
        reason = scope_text(decided, absent)
    budget = c.budget(parts)
    which = failed_parts(decided) if verdict != HOLDS else ""
    bits = [*(d.text for d in decided), *([extra] if extra else [])]
    if absent:
        bits.append("not in this table: " + ", ".join(f"{name} {what}" for name, what in absent))
    ev = "; ".join(bits)
    if which:
        ev += f" [{which}]"
    bt = budget_text(budget)
    return Verdict(
        claim=n,
        verdict=verdict,
        reason=reason,
        evidence=f"{bt}: {ev}",
        parts=tuple(decided),
        budget=budget,
        budget_text=bt,
        absent_parts=tuple(name for name, _ in absent),
        cap=cap,
    )


def _no_budget(c: Ctx | None = None) -> Budget:
    """The budget of a verdict that judged no runs."""
    return Budget(
        paper_updates=c.paper_updates if c else paper_updates(),
        paper_seeds=len(PAPER_SEEDS),
        statistic=STATISTIC,
        level=LEVEL,
    )


def _untestable(n, why, c: Ctx | None = None) -> Verdict:
    return Verdict(claim=n, verdict=NOT_TESTABLE, reason=None, evidence=why, budget=_no_budget(c))


def _return_part(name, what, la, ra, lb, rb, kind="greater") -> Part:
    return Part(name, what, "episodic_return", kind, la, lb, ra, rb)


# ----------------------------------------------------------------------------- issue 38: floors and maps
@dataclass
class Build:
    """What a claim's rule designs on one map, before it is judged: its parts, the evidence's
    extra text, the designed parts the table lacks (name, what) and claim 10's (gamma, d) slices."""

    parts: list
    extra: str = ""
    absent: list = field(default_factory=list)
    slices: tuple = ()


def _floor_of(rows, floors: dict):
    """The random floor (success rate, its sampling variance, its record) of a group's map and k,
    or None where the group spans several (map, k) or none is committed."""
    keys = {(r.get("env"), r.get("k")) for r in rows}
    if len(keys) != 1:
        return None
    fl = floors.get(keys.pop())
    if fl is None:
        return None
    p = float(fl["success_rate"])
    return p, p * (1.0 - p) / float(fl["episodes"]), fl


def excess_parts(parts: list, floors: dict | None = None) -> tuple[list, list]:
    """The parts read on the excess over random (issue 38): every return part with each group's
    own random floor subtracted (``Part.floors``: decide.shift_by_floor), the other parts as
    they are; and the groups that have no committed floor (label, (env, k)); a part of such a
    group is left out of the excess reading's parts."""
    from fb_core.experiments.design import random_floors

    floors = random_floors() if floors is None else floors
    out, missing = [], []
    for p in parts:
        if p.metric != "episodic_return":
            out.append(p)
            continue
        fa, fb = _floor_of(p.rows_a, floors), _floor_of(p.rows_b, floors)
        if fa is None or fb is None:
            missing += [lab for lab, f in ((p.a_label, fa), (p.b_label, fb)) if f is None]
            continue
        out.append(replace(p, floors=(fa[0], fa[1], fb[0], fb[1])))
    return out, sorted(set(missing))


def within_floor(parts: list, floors: dict | None = None) -> tuple:
    """The return groups of the parts whose 95 % t-interval over seeds reaches their random
    floor's upper 95 % Wilson bound (issue 38: "where a group sits within the random floor, the
    verdict says so"), each in words."""
    from fb_core.experiments.design import random_floors

    floors = random_floors() if floors is None else floors
    out, seen = [], set()
    for p in parts:
        if p.metric != "episodic_return":
            continue
        for label, rows in ((p.a_label, p.rows_a), (p.b_label, p.rows_b)):
            if label in seen:
                continue
            seen.add(label)
            f = _floor_of(rows, floors)
            if f is None:
                continue
            m = mean_ci([r.get("episodic_return") for r in rows])
            low = m["ci_low"] if math.isfinite(m["ci_low"]) else m["mean"]
            if m["n"] and low <= f[2]["ci"][1]:
                out.append(
                    f"{label} {m['mean']:.3f} [{low:.3f}, {m['ci_high']:.3f}] (n={m['n']}) reaches random "
                    f"{f[0]:.3f} [{f[2]['ci'][0]:.3f}, {f[2]['ci'][1]:.3f}]"
                )
    return tuple(out)


def _judge(n, c: Ctx, b: Build, cap=None, floors: dict | None = None) -> Verdict:
    """A claim's verdict from its parts: `_result`, and for FLOOR_CLAIMS the reading on the
    excess over random beside it with the rule of FLOOR_CLAIMS (the same verdict stands; two
    verdicts give "inconclusive", FLOOR_SENSITIVE) and the groups within their floor."""
    raw = _result(n, c, b.parts, b.extra, absent=b.absent, cap=cap)
    if n not in FLOOR_CLAIMS:
        return raw
    xparts, missing = excess_parts(b.parts, floors)
    within = within_floor(b.parts, floors)
    ev = raw.evidence
    if within:
        ev += "; within the random floor: " + "; ".join(within)
    if missing or not any(p.floors is not None for p in xparts):
        why = ("no committed random floor for " + ", ".join(missing)) if missing else "no return part"
        return replace(raw, evidence=ev + f"; the excess over random is not read ({why})", within_floor=within)
    xv = _result(n, c, xparts, absent=b.absent, cap=cap)
    readings = {**raw.readings, "excess over random": {"verdict": xv.verdict, "reason": xv.reason, "parts": xv.parts}}
    xtext = "; ".join(d.text for d in xv.parts if d.metric == "episodic_return")
    ev += f"; on the excess over random ({xv.verdict}): {xtext}"
    if xv.verdict == raw.verdict:
        return replace(raw, evidence=ev, readings=readings, within_floor=within)
    ev += f"; {FLOOR_SENSITIVE}: {raw.verdict} on raw returns, {xv.verdict} on the excess over random"
    return replace(
        raw, verdict=INCONCLUSIVE, reason=FLOOR_SENSITIVE, evidence=ev, readings=readings, within_floor=within
    )


def _return_rows(rows: list) -> list:
    """The rows of a return study: a run whose ``design`` column says it trained at equal base
    steps (claim 13's coverage design: updates that vary with k) is left out, row by row (a map
    may hold both designs). A table without the column keeps every row (updates that vary with k
    there are refused as a comparison across budgets, never guessed to be a design)."""
    return [r for r in rows if r.get("design") != EQUAL_BASE_STEPS]


def _state_envs(c: Ctx) -> list:
    """The maps of the table with state inputs, the default first."""
    return [c.fd["env"]] + sorted({r["env"] for r in c.rows if r["obs"] == "state"} - {c.fd["env"]})


def _on_map(env: str, p: Part) -> Part:
    """A part of another map than the default, its name and groups prefixed with the map."""
    return replace(
        p, name=f"{env} {p.name}", what=f"{env}: {p.what}", a_label=f"{env} {p.a_label}", b_label=f"{env} {p.b_label}"
    )


def _prefixed(env: str, b: Build) -> Build:
    """A map's Build with its parts and absent parts named by the map (``_on_map``)."""
    return Build([_on_map(env, p) for p in b.parts], b.extra, [(f"{env} {a}", w) for a, w in b.absent], b.slices)


def _mapped(n, c: Ctx, build: Callable, cap_of: Callable | None = None) -> Verdict:
    """Claim n (MAPPED_CLAIMS) on every map of the table: `build(ctx)` designs the claim's parts
    on one map (a Build, or the reason it is not testable there); `cap_of(builds)` the cap of a
    "holds" over the maps judged (claim 10's too few settings). One map: its verdict. Several:
    each map's own verdict as a reading, and the verdict of every map's parts as one family
    (MAPPED_CLAIMS' rule); the excess-over-random rule applies to both."""
    c = c.with_rows(_return_rows(c.rows))
    envs = _state_envs(c)
    builds = {env: build(c if env == c.fd["env"] else c.for_env(env)) for env in envs}
    ok = {e: b for e, b in builds.items() if isinstance(b, Build)}
    skipped = "; ".join(
        f"{e} not judged: {why}" for e, why in builds.items() if not isinstance(why, Build) and e != c.fd["env"]
    )
    if not ok:
        return _untestable(n, builds[c.fd["env"]], c)
    if len(ok) == 1:
        env, b = next(iter(ok.items()))
        ce = c if env == c.fd["env"] else c.for_env(env)
        if env != c.fd["env"]:
            b = _prefixed(env, b)
        v = _judge(n, ce, b, cap_of({env: b}) if cap_of else None)
        if env != c.fd["env"]:
            v = replace(v, evidence=v.evidence + f"; {c.fd['env']} not judged: {builds[c.fd['env']]}")
        return replace(v, evidence=v.evidence + (f"; {skipped}" if skipped else ""))
    readings = {}
    for env, b in ok.items():
        ce = c if env == c.fd["env"] else c.for_env(env)
        mv = _judge(n, ce, b, cap_of({env: b}) if cap_of else None)
        readings[f"map {env}"] = {"verdict": mv.verdict, "reason": mv.reason, "parts": mv.parts}
    parts, absent, extras = [], [], []
    for env, b in ok.items():
        d = env == c.fd["env"]
        named = b if d else _prefixed(env, b)
        parts += named.parts
        absent += named.absent
        if b.extra:
            extras.append(b.extra if d else f"{env}: {b.extra}")
    extras.append(
        "per map: "
        + ", ".join(f"{k[4:]} {r['verdict']}" for k, r in readings.items())
        + " (one family over the maps: holds when every part on every map is for)"
    )
    if skipped:
        extras.append(skipped)
    v = _judge(n, c, Build(parts, "; ".join(extras), absent), cap_of(ok) if cap_of else None)
    return replace(v, readings={**readings, **v.readings})


def claim4(c: Ctx) -> Verdict:
    """Holds when, on the default slice, (a) the stable rank and (b) the normalised spectral
    entropy of F B^T are lower at the paper's default k (10) than at k = 1, and (c) at k = 1
    and the default d the stable rank is lower at the high gamma (0.999) than at the default
    gamma; where no high-gamma run at k = 1 exists, (c) is not in the table and a "holds" says
    it holds on (a), (b) only. Each part: k = 1 (or the
    default gamma) exceeds the other by at least the metric's threshold (stable ranks as
    ratios); a flat trend is against it."""
    k0, g_hi = c.fd["k"], float(c.fd["high_gamma"])
    k1, kd = _sel(c.default, k=1), _sel(c.default, k=k0)
    if not k1 or not kd:
        return _untestable(4, f"the default slice lacks k = 1 or k = {k0}", c)
    parts = [
        Part("(a)", "stable rank falls with k", "stable_rank", "greater", "k=1", f"k={k0}", k1, kd),
        Part("(b)", "spectral entropy falls with k", "spectral_entropy", "greater", "k=1", f"k={k0}", k1, kd),
    ]
    hi = _sel(c.state, k=1, d=c.fd["d"], gamma=g_hi)
    what_c = "stable rank falls with gamma at k=1"
    absent = []
    if hi:
        parts.append(
            Part("(c)", what_c, "stable_rank", "greater", f"gamma={c.fd['gamma']:g}", f"gamma={g_hi:g}", k1, hi)
        )
    else:
        absent.append(("(c)", f"{what_c} (needs k = 1 at gamma {g_hi:g})"))
    return _result(4, c, parts, absent=absent)


def claim5(c: Ctx) -> Verdict:
    """Pre-specified: (a) on the default slice, return at the paper's default k (10) exceeds
    return at k = 1 by at least the threshold; (b) "k = 1 is poor regardless of d and gamma":
    for every other (gamma, d) with k = 1 runs, return at k = 10 on the default slice exceeds
    return at k = 1 there by at least the threshold. Where no other (gamma, d) has k = 1 runs,
    (b) is not in the table and a "holds" says it holds on (a) only. On every map of the table
    (MAPPED_CLAIMS), and on the excess over random too (FLOOR_CLAIMS)."""
    return _mapped(5, c, _build5)


def _build5(c: Ctx):
    k0 = c.fd["k"]
    base, k1 = _sel(c.default, k=k0), _sel(c.default, k=1)
    if not base or not k1:
        return f"the default slice lacks k = 1 or k = {k0}"
    parts = [_return_part("(a)", "k > 1 improves return", f"k={k0}", base, "k=1", k1)]
    letter = ord("b")
    for (g, d), rows in sorted(c.slices().items()):
        if same_value("gamma", g, float(c.fd["gamma"])) and d == c.fd["d"]:
            continue
        r1 = _sel(rows, k=1)
        if r1:
            parts.append(
                _return_part(
                    f"({chr(letter)})",
                    f"k=1 poor at gamma {g:g}, d {d}",
                    f"k={k0} default",
                    base,
                    f"k=1 gamma={g:g} d={d}",
                    r1,
                )
            )
            letter += 1
    absent = (
        []
        if len(parts) > 1
        else [("(b)", "k=1 poor regardless of d and gamma (needs k = 1 runs at another gamma or d)")]
    )
    extra = ""
    if any(r.get("random_success_rate") is not None for r in c.default):
        eps = c.default[0].get("eval_episodes")
        bits = []
        for k in _ks(c.default):
            rows = _sel(c.default, k=k)
            s = [r.get("success_rate") for r in rows]
            rnd = [r.get("random_success_rate") for r in rows]
            if eps and all(v is not None for v in s + rnd):
                a, b = success_ci(s, int(eps)), success_ci(rnd, int(eps))
                bits.append(
                    f"k={k}: {a['mean']:.2f} [{a['ci_low']:.2f}, {a['ci_high']:.2f}] vs random "
                    f"{b['mean']:.2f} [{b['ci_low']:.2f}, {b['ci_high']:.2f}]"
                )
        if bits:
            extra = (
                "descriptive, not deciding: default slice success rate against random actions held k steps, "
                "with Wilson 95 % intervals over the pooled evaluation episodes (they treat the episodes as "
                "independent trials, so they describe the evaluation, not the seeds): " + ", ".join(bits)
            )
    return Build(parts, extra, absent)


def claim6(c: Ctx) -> Verdict:
    """Pre-specified: on the default slice, return at the paper's default k (10) exceeds
    return at the largest k trained, which must be at least 50 (the paper's "k = 50"), by at
    least the threshold. On every map of the table (MAPPED_CLAIMS), and on the excess over
    random too (FLOOR_CLAIMS)."""
    return _mapped(6, c, _build6)


def _build6(c: Ctx):
    k0 = c.fd["k"]
    ks = _ks(c.default)
    if not ks or max(ks) < 50 or k0 not in ks:
        return f"the default slice lacks k = {k0} or a k >= 50"
    kmax = max(ks)
    return Build(
        [
            _return_part(
                "(a)",
                f"return degrades past the optimum at k={kmax}",
                f"k={k0}",
                _sel(c.default, k=k0),
                f"k={kmax}",
                _sel(c.default, k=kmax),
            )
        ]
    )


def claim7(c: Ctx) -> Verdict:
    """At k = 1 and the default gamma, smallest d trained against the largest: (a) "no gain":
    return at the largest d exceeds return at the smallest by less than the threshold, and (b) the absolute
    Bellman error is higher at the largest d by at least the
    threshold (a ratio)."""
    rows = _sel(c.state, k=1, gamma=float(c.fd["gamma"]))
    ds = sorted({r["d"] for r in rows})
    if len(ds) < 2:
        return _untestable(7, "fewer than two d at k = 1", c)
    lo, hi = _sel(rows, d=ds[0]), _sel(rows, d=ds[-1])
    parts = [
        _return_part("(a)", "larger d brings no gain", f"d={ds[-1]}", hi, f"d={ds[0]}", lo, "no_gain"),
        Part(
            "(b)", "larger d raises the Bellman error", "bellman_error", "greater", f"d={ds[-1]}", f"d={ds[0]}", hi, lo
        ),
    ]
    note = (
        f"d from {ds[0]} to {ds[-1]} (the paper: 25 to 400 at width 256); F B^T's rank is at most min(d, the "
        "networks' width), so a d above the width adds no rank"
    )
    return _judge(7, c, Build(parts, note))


def claim8(c: Ctx) -> Verdict:
    """At the default d: (a) return at the paper's default k (10) is lower at gamma = 0.999
    than at the default gamma by at least the threshold (pre-specified at k = 10, where the
    default gamma learns; at k = 1 both are poor by claim 5); at k = 1, (b) the absolute
    Bellman error is higher at 0.999 and (c) the normalised one lower, each by at least the
    threshold (ratios)."""
    hg, g0, d, k0 = float(c.fd["high_gamma"]), float(c.fd["gamma"]), c.fd["d"], c.fd["k"]
    a_hi, a_lo = _sel(c.state, k=k0, gamma=hg, d=d), _sel(c.state, k=k0, gamma=g0, d=d)
    b_hi, b_lo = _sel(c.state, k=1, gamma=hg, d=d), _sel(c.state, k=1, gamma=g0, d=d)
    if not (a_hi and a_lo and b_hi and b_lo):
        return _untestable(8, f"no gamma {hg:g} runs at k = {k0} and k = 1 beside default-gamma runs", c)
    parts = [
        _return_part(
            "(a)", f"gamma {hg:g} gives poor return", f"k={k0} gamma={g0:g}", a_lo, f"k={k0} gamma={hg:g}", a_hi
        ),
        Part(
            "(b)",
            "Bellman error grows with gamma",
            "bellman_error",
            "greater",
            f"k=1 gamma={hg:g}",
            f"k=1 gamma={g0:g}",
            b_hi,
            b_lo,
        ),
        Part(
            "(c)",
            "normalised Bellman error falls with gamma",
            "normalized_bellman_error",
            "greater",
            f"k=1 gamma={g0:g}",
            f"k=1 gamma={hg:g}",
            b_lo,
            b_hi,
        ),
    ]
    return _result(8, c, parts)


def claim9(c: Ctx) -> Verdict:
    """Pre-specified: on the default slice, every trained k > 1 against k = 1, the paper's
    default k (10) first: (a) the absolute Bellman error does not rise by the threshold or more
    (the ratio of the error at k to the error at k = 1 stays below the threshold ratio) and (b)
    the normalised one falls by at least the threshold (a ratio); then the same two parts for
    each other k > 1 in increasing order, named by their k ((k3 a), (k3 b), ...). "Increasing k" is every k the slice
    trains (issue 38), one family: Holm's correction over all parts decides "does not hold"."""
    k0 = c.fd["k"]
    k1, kd = _sel(c.default, k=1), _sel(c.default, k=k0)
    if not k1 or not kd:
        return _untestable(9, f"the default slice lacks k = 1 or k = {k0}", c)
    parts = []
    for k in [k0] + [k for k in _ks(c.default) if k > 1 and k != k0]:
        rk = _sel(c.default, k=k)
        # named by their k beyond the default's (a), (b): the same comparison has one name on every rung
        la, lb = ("a", "b") if k == k0 else (f"k{k} a", f"k{k} b")
        parts += [
            Part(
                f"({la})",
                f"k={k} does not raise the Bellman error",
                "bellman_error",
                "no_gain",
                f"k={k}",
                "k=1",
                rk,
                k1,
            ),
            Part(
                f"({lb})",
                f"k={k} lowers the normalised Bellman error",
                "normalized_bellman_error",
                "greater",
                "k=1",
                f"k={k}",
                k1,
                rk,
            ),
        ]
    return _result(9, c, parts)


def claim10(c: Ctx) -> Verdict:
    """ "Around 5 to 10" is the closed interval [5, 10] of k. A (gamma, d) slice qualifies when
    it has a k in the region and trained k below and above it; its in-region k is pre-specified
    (the paper's default 10 if trained, else the largest in-region k). Per qualifying slice:
    the in-region k's return exceeds (1) the smallest k's and (2) the largest k's by at least
    the threshold, and (3...) every other k outside the region is no better than the in-region
    k by the threshold. All parts of all slices are one family: Holm's correction
    over them decides "does not hold". The claim is "across moderate gamma and d": it holds
    when every part is for on at least two slices; with fewer the best it can be is
    "inconclusive (too few settings)", while one slice against it is enough to refute it. On
    every map of the table (MAPPED_CLAIMS: the slices counted are the distinct (gamma, d) over
    the maps judged), and on the excess over random too (FLOOR_CLAIMS)."""
    return _mapped(10, c, _build10, _cap10)


def _cap10(builds: dict):
    slices = {s for b in builds.values() for s in b.slices}
    return TOO_FEW_SETTINGS if len(slices) < MIN_SLICES else None


def _build10(c: Ctx):
    parts, slices = [], []
    for (g, d), rows in sorted(c.slices().items()):
        ks = _ks(rows)
        inside = [k for k in ks if REGION[0] <= k <= REGION[1]]
        if not inside or min(ks) >= REGION[0] or max(ks) <= REGION[1]:
            continue
        kin = c.fd["k"] if c.fd["k"] in inside else max(inside)
        rin = _sel(rows, k=kin)
        slices.append((g, d))
        for side, kout in (("below", min(ks)), ("above", max(ks))):
            parts.append(
                _return_part(
                    f"({len(parts) + 1})",
                    f"gamma {g:g}, d {d}: k={kin} beats k={kout} ({side})",
                    f"k={kin}",
                    rin,
                    f"k={kout}",
                    _sel(rows, k=kout),
                )
            )
        for kout in ks:
            if not REGION[0] <= kout <= REGION[1] and kout not in (min(ks), max(ks)):
                parts.append(
                    _return_part(
                        f"({len(parts) + 1})",
                        f"gamma {g:g}, d {d}: k={kout} outside [5, 10] no better than k={kin}",
                        f"k={kout}",
                        _sel(rows, k=kout),
                        f"k={kin}",
                        rin,
                        "no_gain",
                    )
                )
    if not slices:
        return "no (gamma, d) slice has a k in [5, 10] and trained k below and above it"
    extra = f"{len(slices)} qualifying slice(s): " + ", ".join(f"gamma {g:g}, d {d}" for g, d in slices)
    if len(slices) < MIN_SLICES:
        extra += (
            f" (the claim spans several gamma and d: at least {MIN_SLICES} slices are needed for it to hold, "
            "one slice against it is enough to refute it)"
        )
    return Build(parts, extra, slices=tuple(slices))


def claim11(c: Ctx) -> Verdict:
    """Every pair of trained (gamma, k) groups at the same d whose effective horizons agree
    within 10 % (the paper plots return against the horizon on a log scale, where 10 % is a small
    step), one with larger k and lower gamma than the other, neither at k = 1: the one with
    the larger k has the greater return, by at least the threshold. Every such pair is a part
    (none is chosen after the fact). A pair against k = 1 never decides: it restates claim 5's
    "k = 1 is poor" (the evidence lists such pairs, descriptively); a table with no pair
    without k = 1 makes the claim "not testable", naming the pair it needs."""
    groups = {}
    for r in c.state:
        groups.setdefault((r["d"], r["gamma"], r["k"]), []).append(r)
    pairs = []
    for (d, g1, k1), a in sorted(groups.items()):
        for (d2, g2, k2), b in sorted(groups.items()):
            if d2 != d or not (k1 > k2 and g1 < g2):
                continue
            h1, h2 = effective_horizon(g1, k1), effective_horizon(g2, k2)
            if abs(h1 - h2) > HORIZON_TOLERANCE * max(h1, h2):
                continue
            pairs.append(((d, g1, k1, h1), a, (g2, k2, h2), b))
    deciding = [p for p in pairs if p[2][1] > 1]
    rest = [p for p in pairs if p not in deciding]
    extra = ""
    if rest:
        bits = []
        for (d, g1, k1, h1), a, (g2, k2, h2), b in rest:
            ma, mb = mean_ci([r["episodic_return"] for r in a]), mean_ci([r["episodic_return"] for r in b])
            bits.append(
                f"k={k1} gamma={g1:g} {ma['mean']:.3g} (n={ma['n']}) vs k={k2} gamma={g2:g} {mb['mean']:.3g} "
                f"(n={mb['n']})"
            )
        extra = "pairs against k = 1 (not deciding; claim 5's effect): " + "; ".join(bits)
    if not deciding:
        need = (
            f"no two trained (gamma, k) points without k = 1 share an effective horizon within 10 %; the claim "
            f"needs such a pair, e.g. k = 50 at gamma 0.95 (horizon {effective_horizon(0.95, 50):.0f} base steps) "
            f"against k = 10 at gamma 0.99 (horizon {effective_horizon(0.99, 10):.0f})"
        )
        return _untestable(11, need + (f"; {extra}" if extra else ""), c)
    parts = [
        _return_part(
            f"({i + 1})", f"d {d}, horizon {h1:.0f} vs {h2:.0f}", f"k={k1} gamma={g1:g}", a, f"k={k2} gamma={g2:g}", b
        )
        for i, ((d, g1, k1, h1), a, (g2, k2, h2), b) in enumerate(deciding)
    ]
    return _judge(11, c, Build(parts, extra))


def claim12(c: Ctx) -> Verdict:
    """Holds when, with image inputs at the default gamma and d, return at the paper's default
    k (10) exceeds return at k = 1 by at least the threshold, as claim 5 (a) with state inputs."""
    k0 = c.fd["k"]
    img = _sel(
        [r for r in c.rows if r["obs"] == "pixels" and r["env"] == c.fd["env"]], gamma=float(c.fd["gamma"]), d=c.fd["d"]
    )
    if not _sel(img, k=1) or not _sel(img, k=k0):
        return _untestable(12, f"no image runs at k = 1 beside k = {k0} ({c.name})", c)
    return _result(
        12,
        c,
        [
            _return_part(
                "(a)", "k improves return with images", f"images k={k0}", _sel(img, k=k0), "images k=1", _sel(img, k=1)
            )
        ],
    )


#: Claim 13's two designs (issue 38): the runs of one table row's ``design`` column, or, where a
#: table has none, each map's runs read as one design (steps that vary with k: equal base steps).
EQUAL_UPDATES, EQUAL_BASE_STEPS = DESIGNS
#: Claim 13's readings, in the order the verdict takes them: the paper's ("one interaction in
#: the k-repeat environment per training step", so every k trains the same updates: the
#: endpoint metric, the positions the replay holds, at the checkpoints read as agent steps),
#: and, stated before the runs, the same k at equal base steps on the path metric (every base
#: step's cell), with the endpoint metric at base steps (the rung's earlier reading) beside it.
COVERAGE_READINGS = (
    (EQUAL_UPDATES, "agent", "equal updates, agent steps (the paper's)"),
    (EQUAL_BASE_STEPS, "path", "equal base steps, path metric"),
    (EQUAL_BASE_STEPS, "endpoint", "equal base steps, endpoint metric"),
)
_COVERAGE_WORDS = {
    "agent": "coverage (the replay's positions) not much affected after {b:,} agent steps",
    "path": "coverage along the path not much affected at {b:,} base steps",
    "endpoint": "coverage not much affected at {b:,} base steps",
}


def coverage_design(rows: list) -> str:
    """A map's coverage runs' design where the table does not say: equal base steps when their
    updates vary with k, else equal updates."""
    by_k = {}
    for r in rows:
        by_k.setdefault(r["k"], set()).add(r["steps"])
    return EQUAL_BASE_STEPS if len({s for v in by_k.values() for s in v}) > 1 else EQUAL_UPDATES


#: Claim 13 at equal base steps: two groups' base steps of updates (k x updates) agree within this
#: share of the larger. This project's equal_base_steps (fb_core.experiments.profiles) gives each k
#: base_steps // k agent steps less a warm-up of ceil(1,000 / k), so k x updates falls short of
#: base_steps - 1,000 by less than 2 k: 0.02 % at k = 3 (18,996 against 19,000); 1 % leaves room for
#: another implementation's rounding and none for a different budget.
BASE_STEPS_TOLERANCE = 0.01


def _coverage_slices(rows_all: list, default_env: str) -> dict:
    """Claim 13's training slices: (env, gamma, d) -> the rows of a map other than the default
    with state inputs at that gamma and d (a map with coverage values only). Each slice is
    judged on its own: a k's group is one training point, never runs of several d or gamma."""
    envs = {r["env"] for r in rows_all if r["env"] != default_env and r.get("coverage") is not None}
    out = {}
    for r in rows_all:
        if r["env"] in envs and r["obs"] == "state":
            out.setdefault((r["env"], r["gamma"], r["d"]), []).append(r)
    return dict(sorted(out.items(), key=lambda x: (x[0][0], x[0][1], x[0][2])))


def _coverage_budget(design: str, p: Part) -> None:
    """Claim 13's groups differ in k and, by its design, in nothing but the updates that k sets:
    at equal updates both groups train the same updates; at equal base steps their updates
    times k agree within BASE_STEPS_TOLERANCE. Else UsageError, one line."""
    (ka, sa), (kb, sb) = ({(r["k"], r["steps"]) for r in rows}.pop() for rows in (p.rows_a, p.rows_b))
    if design == EQUAL_UPDATES:
        ok, want = sa == sb, "the same updates"
    else:
        ba, bb = ka * sa, kb * sb
        ok, want = (
            abs(ba - bb) <= BASE_STEPS_TOLERANCE * max(ba, bb),
            (f"k x updates within {100 * BASE_STEPS_TOLERANCE:g} % ({ba:,} and {bb:,} here)"),
        )
    if not ok:
        raise UsageError(
            f"invalid results: claim 13 ({design}) part {p.name} compares {p.a_label} at {updates_text(sa)} updates "
            f"with {p.b_label} at {updates_text(sb)}: that design needs {want}; a comparison at another budget is "
            "not this design (judge each budget's table on its own)"
        )


def _coverage_parts(c: Ctx, slices: dict, kind: str, design: str) -> list:
    """Claim 13's parts of one design's slices ((env, gamma, d) -> rows): every k against k0 on
    each slice that trains k0, each group one training point; a map with several slices names
    the slice in its parts and groups."""
    k0 = c.fd["k"]
    parts = []
    per_env = {}
    for env, _, _ in slices:
        per_env[env] = per_env.get(env, 0) + 1
    measured = {env for (env, _, _), rows in slices.items() if any(r.get("coverage") is not None for r in rows)}
    for (env, g, d), rows in slices.items():
        if env not in measured or k0 not in _ks(rows):
            continue
        named = per_env[env] > 1
        where = f"{env} gamma {g:g} d {d}" if named else env
        tag = f" gamma={g:g} d={d}" if named else ""
        checkpoints = [
            (share, b)
            for share, b in sorted(COVERAGE_CHECKPOINTS.get(env, {}).items())
            if all(isinstance(r.get(coverage_column(b, kind)), (int, float)) for r in rows)
        ]
        for k in _ks(rows):
            if k == k0:
                continue
            new = []
            if not checkpoints:
                new.append(
                    Part(
                        f"({len(parts) + 1})",
                        f"{where}: coverage not much affected",
                        "coverage",
                        "equivalent",
                        f"k={k}{tag}",
                        f"k={k0}{tag}",
                        _sel(rows, k=k),
                        _sel(rows, k=k0),
                    )
                )
            for share, b in checkpoints:  # coverage at checkpoint b: its own column and metric
                new.append(
                    Part(
                        f"({len(parts) + len(new) + 1})",
                        f"{where}: "
                        + _COVERAGE_WORDS[kind].format(b=b)
                        + f" (random k = 1 covers {100 * share:.0f} % by {b:,} base steps)",
                        coverage_column(b, kind),
                        "equivalent",
                        f"k={k}{tag}",
                        f"k={k0}{tag}",
                        _sel(rows, k=k),
                        _sel(rows, k=k0),
                    )
                )
            for p in new:
                _coverage_budget(design, p)
            parts += new
    return parts


def claim13(c: Ctx) -> Verdict:
    """On each maze of the table other than the default env, coverage (share of free cells
    reached by a move, reset starts not counted) at every trained k is within the threshold of
    coverage at the paper's default k (10): an equivalence, every k a part.

    The runs of each design are judged apart (issue 38; COVERAGE_READINGS): at equal updates
    (the paper's protocol, "one interaction in the k-repeat environment per training step":
    the long rung's Large-Maze and Maze return runs, the reduced rung's coverage study), the
    endpoint metric (the positions the replay holds) at the checkpoints read as agent steps;
    at equal base steps (the extended and long rungs' coverage studies, whose groups differ in
    updates: STEPS_BY_GROUP), the path metric (every base step's cell) at the checkpoints as
    base steps, and the endpoint metric beside it. The checkpoints (COVERAGE_CHECKPOINTS, fixed
    before any FB run was seen: where random actions at k = 1 cover a quarter, a half and three
    quarters of the maze) are compared where every run of both groups reached them (a run
    without the reading's curve, or that stops before the first checkpoint, is compared on its
    final coverage). Where every run of both groups visits every cell or all but one, the part
    is "not informative at this budget" (a ceiling). The verdict is the first reading of
    COVERAGE_READINGS that the table can judge (the paper's where its runs exist); the others
    are readings beside it (``Verdict.readings``). A path-metric reading falls back to the
    endpoint metric on runs trained before the path metric existed (named in the evidence)."""
    groups = {}  # design -> (env, gamma, d) -> rows
    for key, rows in _coverage_slices(c.rows, c.fd["env"]).items():
        inferred = coverage_design([r for r in rows if not r.get("design")])  # a table without a design column
        for r in rows:
            groups.setdefault(r.get("design") or inferred, {}).setdefault(key, []).append(r)
    judged = {}
    for design, kind, name in COVERAGE_READINGS:
        slices = groups.get(design, {})
        if not slices:
            continue
        if kind == "path" and not any(
            k.startswith("path_coverage_at_") for rs in slices.values() for r in rs for k in r
        ):
            continue  # runs trained before the path metric: their endpoint reading is the one they give
        parts = _coverage_parts(c, slices, kind, design)
        if parts:
            judged[name] = _result(13, c, parts)
    if not judged:
        return _untestable(
            13, f"no coverage runs at k = {c.fd['k']} beside another k on a maze other than the default", c
        )
    first = next(iter(judged))
    v = judged[first]
    readings = {
        name: {"verdict": x.verdict, "reason": x.reason, "parts": x.parts}
        for name, x in judged.items()
        if name != first
    }
    ev = v.evidence + f" [reading: {first}]"
    for name, x in judged.items():
        if name != first:
            ev += f"; reading {name}: {x.verdict}" + (f" ({x.reason})" if x.reason else "") + f": {x.evidence}"
    if "equal base steps, path metric" not in judged and EQUAL_BASE_STEPS in groups:
        ev += "; the path metric is not in these runs (trained before it existed): endpoint metric only"
    return replace(v, evidence=ev, readings=readings)


def claim14(c: Ctx) -> Verdict:
    """The paper's appendix on d: "d has a negligible effect on the relative (normalised)
    Bellman error". For every k on the default map with state inputs at the default gamma that
    has two or more d trained, the normalised Bellman error at the largest d is equivalent to
    the one at the smallest d (within the metric's threshold ratio, 1.25, on both sides): one
    part per such k, in increasing k; Holm over the parts."""
    g0 = float(c.fd["gamma"])
    parts = []
    for k in _ks(c.state):
        rows = _sel(c.state, k=k, gamma=g0)
        ds = sorted({r["d"] for r in rows})
        if len(ds) < 2:
            continue
        parts.append(
            Part(
                f"({chr(ord('a') + len(parts))})",
                f"k={k}: d {ds[0]} to {ds[-1]} leaves the normalised Bellman error unchanged",
                "normalized_bellman_error",
                "equivalent",
                f"k={k} d={ds[-1]}",
                f"k={k} d={ds[0]}",
                _sel(rows, d=ds[-1]),
                _sel(rows, d=ds[0]),
            )
        )
    if not parts:
        return _untestable(14, "no k with two or more d at the default gamma", c)
    return _result(14, c, parts)


def _mean_rank(rows) -> float:
    v = [
        math.log(r["stable_rank"])
        for r in rows
        if isinstance(r.get("stable_rank"), (int, float)) and r["stable_rank"] > 0
    ]
    return math.exp(sum(v) / len(v)) if v else math.nan


def claim15(c: Ctx) -> Verdict:
    """The paper's Fig. 2 for F B^T: "temporal abstraction [...] maintaining higher spectral
    entropy" than the discount at a comparable compression. Each k > 1 at the default gamma
    and d is paired with the k = 1 point of another gamma (same d) whose mean stable rank
    (geometric mean over seeds) is nearest to its own in log, when the two agree within
    RANK_MATCH (1.25); a part per pair: the normalised spectral entropy along k exceeds the one
    along gamma by at least the metric's threshold (0.05). The matching reads the stable rank
    only (a covariate), never the entropy it compares. Holm over the parts."""
    g0, d0 = float(c.fd["gamma"]), c.fd["d"]
    gam = {
        g: rows
        for g in sorted({r["gamma"] for r in c.state})
        if not same_value("gamma", g, g0)
        for rows in [_sel(c.state, k=1, gamma=g, d=d0)]
        if rows
    }
    if not gam:
        return _untestable(15, f"no k = 1 runs at a gamma other than {g0:g} (d {d0})", c)
    ranks = {g: _mean_rank(rows) for g, rows in gam.items()}  # each gamma point's stable rank, once
    parts, unmatched = [], []
    for k in [k for k in _ks(c.default) if k > 1]:
        rk = _sel(c.default, k=k)
        sr = _mean_rank(rk)
        if not math.isfinite(sr):
            continue
        g = min(ranks, key=lambda x: abs(math.log(ranks[x] / sr)) if math.isfinite(ranks[x]) else math.inf)
        rows, ratio = gam[g], ranks[g] / sr
        if not (math.isfinite(ratio) and 1 / RANK_MATCH <= ratio <= RANK_MATCH):
            unmatched.append(f"k={k} (stable rank {sr:.3g}; nearest k=1 gamma={g:g} {ranks[g]:.3g})")
            continue
        parts.append(
            Part(
                f"({chr(ord('a') + len(parts))})",
                f"k={k} keeps more entropy than gamma={g:g} at a stable "
                f"rank within {RANK_MATCH:g}x ({sr:.3g} vs {ranks[g]:.3g})",
                "spectral_entropy",
                "greater",
                f"k={k} gamma={g0:g}",
                f"k=1 gamma={g:g}",
                rk,
                rows,
            )
        )
    extra = ("no comparable stable rank along gamma for " + ", ".join(unmatched)) if unmatched else ""
    if not parts:
        return _untestable(
            15,
            "no k > 1 point has a k = 1 gamma point within a stable-rank ratio of "
            f"{RANK_MATCH:g}: " + ", ".join(unmatched),
            c,
        )
    return _result(15, c, parts, extra)


def claim16(c: Ctx) -> Verdict:
    """The paper's Fig. 11: the effect of k on the normalised Bellman error "is more pronounced"
    at a larger gamma. At the default d on the default map: the log ratio of the normalised
    Bellman error at k = 1 to the one at the paper's default k (10) is larger at the high gamma
    (0.999) than at the default gamma (0.95) by at least the metric's threshold (log 1.25): an
    interaction of four independent groups (decide.compare_interaction)."""
    hg, g0, d, k0 = float(c.fd["high_gamma"]), float(c.fd["gamma"]), c.fd["d"], c.fd["k"]
    a1, ak = _sel(c.state, k=1, gamma=hg, d=d), _sel(c.state, k=k0, gamma=hg, d=d)
    b1, bk = _sel(c.state, k=1, gamma=g0, d=d), _sel(c.state, k=k0, gamma=g0, d=d)
    if not (a1 and ak and b1 and bk):
        return _untestable(16, f"needs k = 1 and k = {k0} at both gamma {g0:g} and {hg:g} (d {d})", c)
    return _result(
        16,
        c,
        [
            Part(
                "(a)",
                f"k's effect on the normalised Bellman error grows from gamma {g0:g} to {hg:g}",
                "normalized_bellman_error",
                "greater",
                f"k=1/k={k0} at gamma={hg:g}",
                f"k=1/k={k0} at gamma={g0:g}",
                a1,
                ak,
                interaction=(b1, bk),
            )
        ],
    )


#: Claim 6's learning-rate sensitivity (the long rung's lr_ratio study): its two k and its
#: readings. Written before any of its runs was seen.
LR_RATIO_K = (10, 50)
LR_DEPENDS, LR_SAME, LR_UNDECIDED, LR_NOT_TRAINED = (
    "the sign depends on the learning rates",
    "the sign does not depend on the learning rates",
    "inconclusive",
    "not trained",
)


def lr_sensitivity(rows: list, ratio_rows: list, defaults: dict) -> dict:
    """Does the sign of claim 6's k = 10 - k = 50 (return) depend on the learning rates? `rows`:
    runs at the rung's learning rates (all three networks at one rate), whose default slice
    (env, state inputs, gamma, d of `defaults`) holds claim 6's k = 10 and k = 50 groups;
    `ratio_rows`: the same points with B and the actor at a tenth of F's rate (the paper's
    ratio; the lr_ratio study). Each difference is claim 6's comparison (decide.compare:
    Welch over seeds, each run's variance floored by its binomial evaluation error); the change
    between them is their difference, standard error sqrt(se1^2 + se2^2), Welch-Satterthwaite
    degrees of freedom, 95 % interval (reported beside the reading):

    - "the sign depends on the learning rates": the two differences' 95 % intervals lie on
      opposite sides of zero;
    - "the sign does not depend on the learning rates": they lie on the same side of zero;
    - otherwise "inconclusive" (a difference whose interval holds zero has no decided sign);
      "not trained" where a group is missing or has fewer than two seeds.

    Both readings are reachable at five seeds a group (an equivalence of the change within the
    return's threshold 0.10 is not: the binomial floor of 50 evaluation episodes alone gives the
    change a standard error near 0.06 there, an interval wider than +-0.10).

    A reading under claim 6, not a verdict of it (claim 6's verdict is judged at the rung's
    learning rates)."""
    from scipy import stats as st

    from fb_core.analysis.decide import compare

    margin = METRICS["episodic_return"].sesoi

    def groups(rs):
        state = _sel(
            [r for r in rs if r["env"] == defaults["env"] and r["obs"] == "state"],
            gamma=float(defaults["gamma"]),
            d=defaults["d"],
        )
        return [_sel(state, k=k) for k in LR_RATIO_K]

    (a1, b1), (a2, b2) = groups(rows), groups(ratio_rows)
    if min(len(a1), len(b1), len(a2), len(b2)) < 2:
        return {
            "reading": LR_NOT_TRAINED,
            "text": f"claim 6's learning-rate sensitivity: {LR_NOT_TRAINED} "
            f"(k = {LR_RATIO_K[0]} and k = {LR_RATIO_K[1]} at both learning-rate ratios, two seeds or more each)",
        }
    s1 = compare(a1, b1, "episodic_return", paired=False)
    s2 = compare(a2, b2, "episodic_return", paired=False)
    diff = s2["diff"] - s1["diff"]
    se = math.sqrt(s1["se"] ** 2 + s2["se"] ** 2)
    df = se**4 / (s1["se"] ** 4 / s1["df"] + s2["se"] ** 4 / s2["df"]) if se > 0 else math.inf
    q = float(st.t.ppf(1.0 - (1.0 - LEVEL) / 2.0, df))
    lower, upper = diff - q * se, diff + q * se
    if (s1["lower"] > 0 and s2["upper"] < 0) or (s1["upper"] < 0 and s2["lower"] > 0):
        reading = LR_DEPENDS
    elif (s1["lower"] > 0 and s2["lower"] > 0) or (s1["upper"] < 0 and s2["upper"] < 0):
        reading = LR_SAME
    else:
        reading = LR_UNDECIDED
    k10, k50 = LR_RATIO_K

    def part(s, what):
        return (
            f"{what}: k = {k10} {s['mean_a']:.2f} vs k = {k50} {s['mean_b']:.2f} (n = {s['n_a']}/{s['n_b']}), "
            f"difference {s['diff']:+.2f} [{s['lower']:+.2f}, {s['upper']:+.2f}]"
        )

    text = (
        f"claim 6's learning-rate sensitivity: {reading}. "
        + part(s1, "all networks at one rate")
        + "; "
        + part(s2, "B and the actor at a tenth of F's")
        + f"; change {diff:+.2f} [{lower:+.2f}, {upper:+.2f}]"
    )
    return {
        "reading": reading,
        "text": text,
        "at_rung_rates": s1,
        "at_paper_ratio": s2,
        "change": {"diff": diff, "se": se, "df": df, "lower": lower, "upper": upper},
        "margin": margin,
    }


def lr_sensitivity_reading(store=None, profile="long") -> dict:
    """``lr_sensitivity`` on a rung's complete runs in the store: claim 6's k = 10 and k = 50 of
    the return figure against the same points of its lr_ratio study (the long rung's slice
    long-9); "not trained" until both are in the store."""
    store = RunStore.of(store)
    prof = get_profile(profile)
    rows = runs_table(store, prof, ["fig:abtations_k_vs_z_vs_gamma"])
    ratio = runs_table(store, prof, ["fig:lr_ratio"])
    return {**lr_sensitivity(rows, ratio, prof.figure_defaults), "profile": prof.name}


#: Each continuous claim's rule, read from the registry (a claim is its registry entry and its rule, claimN here).
CLAIM_FUNCTIONS: dict[int, Callable] = {n: globals()[f"claim{n}"] for n in sorted(REGISTRY) if n > 3}


def table_defaults(rows: list, profile: Profile | None = None) -> dict:
    """The defaults a table is judged at: the profile's figure_defaults, or (no profile) the
    paper's (the full profile's: Four-Rooms, state inputs, k 10, gamma 0.95, high gamma 0.999),
    whose d each claim then chooses on the rows it reads (``choose_d``), never on rows it does
    not read (issue 40: the d with the most k let an unrelated slice move claims 8 and 9)."""
    return dict((profile or FULL).figure_defaults)


#: What each claim that reads the default slice needs there (issue 40): with no profile column, its
#: d is chosen among the d whose slice holds these groups, on the claim's map (``choose_d``). The
#: other claims read no default d: claim 7 and 14 every d at the default gamma, 10 every slice, 11
#: every pair at one d, 13 every slice of the other maps (``SLICE_READS``).
SLICE_NEEDS = {
    4: "k = 1 and k = {k0} at gamma {g0:g}",
    5: "k = 1 and k = {k0} at gamma {g0:g}",
    6: "k = {k0} and a k of 50 or more at gamma {g0:g}",
    8: "k = 1 and k = {k0} at gamma {g0:g} and at gamma {hg:g}",
    9: "k = 1 and k = {k0} at gamma {g0:g}",
    12: "k = 1 and k = {k0} at gamma {g0:g}",
    15: "a k above 1 at gamma {g0:g} and k = 1 at another gamma",
    16: "k = 1 and k = {k0} at gamma {g0:g} and at gamma {hg:g}",
}
SLICE_READS = {
    7: "k = 1 at gamma {g0:g} on {env} with state inputs, every d",
    10: "every (gamma, d) slice of every map with state inputs",
    11: "every (gamma, k) group on {env} with state inputs, pairs at one d",
    13: "every (gamma, d) slice of each map other than {env}, state inputs",
    14: "every k at gamma {g0:g} on {env} with state inputs, each with two or more d",
}


def _holds_needs(n: int, rows: list, fd: dict, d) -> bool:
    """Whether the slice of d on fd's map holds what claim n reads there (SLICE_NEEDS)."""
    g0, hg, k0 = float(fd["gamma"]), float(fd["high_gamma"]), fd["k"]
    obs = "pixels" if n == 12 else "state"
    mine = _sel([r for r in rows if r["env"] == fd["env"] and r["obs"] == obs], d=d)

    def ks(g):
        return {r["k"] for r in _sel(mine, gamma=g)}

    if n in (4, 5, 9, 12):
        return {1, k0} <= ks(g0)
    if n == 6:
        return k0 in ks(g0) and max(ks(g0)) >= 50
    if n in (8, 16):
        return {1, k0} <= ks(g0) and {1, k0} <= ks(hg)
    if n == 15:
        return any(k > 1 for k in ks(g0)) and any(r["k"] == 1 and not same_value("gamma", r["gamma"], g0) for r in mine)
    raise KeyError(n)


def choose_d(n: int, rows: list, fd: dict) -> tuple:
    """(d, why) of claim n's default slice on fd's map in a table that names no profile: among
    the d whose slice holds what the claim reads there (SLICE_NEEDS), the paper's d (the full
    profile's) if it is one, else the one nearest it in log (ties to the larger). Rows the claim
    does not read there (another d without its groups, another gamma or map) cannot move it."""
    paper = FULL.figure_defaults["d"]
    need = SLICE_NEEDS[n].format(k0=fd["k"], g0=float(fd["gamma"]), hg=float(fd["high_gamma"]))
    obs = "image" if n == 12 else "state"
    ds = sorted({r["d"] for r in rows if r["env"] == fd["env"]})
    cands = [d for d in ds if _holds_needs(n, rows, fd, d)]
    if not cands:
        return paper, (
            f"no d on {fd['env']} has {need} with {obs} inputs, so the paper's d {paper} (the table names no profile)"
        )
    d = max(cands, key=lambda x: (-abs(math.log(x / paper)), x))
    return d, (
        f"the table names no profile: of the d with {need} on {fd['env']} with {obs} inputs "
        f"({', '.join(map(str, cands))}), the one nearest the paper's d {paper} (in log, ties to the larger)"
    )


def claim_slice(n: int, c: "Ctx", profile: Profile | None) -> str:
    """The slice claim n reads, in words, and why (issue 40): its default slice (map, inputs,
    gamma, d) on each map it is judged on, or what it reads where it has no default d; the
    profile's defaults, or with no profile the reason of each chosen d (``choose_d``)."""
    fd = c.fd
    if n in SLICE_READS:
        what = SLICE_READS[n].format(env=fd["env"], g0=float(fd["gamma"]))
        return what + (f" (profile {profile.name})" if profile else " (its rule reads no default d, so none is chosen)")
    cr = c.with_rows(_return_rows(c.rows)) if n in MAPPED_CLAIMS else c  # the rows its rule reads (_mapped)
    bits = []
    for env in _state_envs(cr) if n in MAPPED_CLAIMS else [fd["env"]]:
        ce = cr if env == fd["env"] else cr.for_env(env)
        obs = "image" if n == 12 else "state"
        why = f"profile {profile.name}'s defaults" if profile else ce.slice_note
        bits.append(f"{env}, {obs} inputs, gamma {float(fd['gamma']):g}, d {ce.fd['d']} ({why})")
    return "; ".join(bits)


def _has_values(rows, metric) -> bool:
    return any(
        isinstance(r.get(metric), (int, float)) and not isinstance(r.get(metric), bool) and math.isfinite(r.get(metric))
        for r in rows
    )


def _table_profile(rows) -> Profile | None:
    names = {r.get("profile") for r in rows if r.get("profile")}
    return PROFILES[names.pop()] if len(names) == 1 and next(iter(names)) in PROFILES else None


def _cell(v):
    """A cell as the table check compares it: None for a missing or non-finite number."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return None
    return v


def _metric_vector(r: dict) -> tuple:
    """A row's metric vector: (column, value) of every metric of RESULT_METRICS and every coverage
    column at a checkpoint (coverage_at_, path_coverage_at_, coverage_agent_at_) that has a value in
    the row, sorted by column; () when every metric is missing."""
    cols = set(RESULT_METRICS) | {c for c in r if isinstance(c, str) and c.startswith(_COVERAGE_AT)}
    return tuple(sorted((c, _cell(r.get(c))) for c in cols if _cell(r.get(c)) is not None))


def _distinctive(vector: tuple) -> str | None:
    """The first continuous diagnostic (CONTINUOUS_METRICS) of a metric vector whose value lies
    strictly inside its range, or None (rates and bounds alone can coincide between seeds)."""
    have = dict(vector)
    for c in CONTINUOUS_METRICS:
        v = have.get(c)
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            lo, hi = metric_range(c)
            if (lo is None or v > lo) and (hi is None or v < hi):
                return c
    return None


def _run_values(r: dict) -> dict:
    """What one run carries in a row: every scalar cell but the row's labels (ROW_LABELS),
    a missing or non-finite number as None."""
    return {
        c: _cell(v) for c, v in r.items() if c not in ROW_LABELS and (v is None or isinstance(v, (str, int, float)))
    }


def check_table(rows: list, name: str = "results") -> None:
    """Refuse a table the rules cannot judge honestly (UsageError, one line naming the first
    offending row (1 = the first data row), column and the valid values or the other row;
    nothing is judged):

    - a run counted twice: a repeated ``run_id``, or a repeated training point (POINT_KEY)
      and seed, within a claim (in the whole table when it has no ``claim`` column; the
      decision table lists a run once per claim it serves), claim 13's designs apart;
    - a run copied under another seed or run id: two rows of one training point, in the same
      scope, whose metric vectors are identical (every metric of RESULT_METRICS and every
      coverage-at-checkpoint column they carry, compared exactly), unless every metric is
      missing. A vector counts only where it holds a continuous diagnostic (CONTINUOUS_METRICS:
      Bellman error, normalised Bellman error, stable rank, spectral entropy) strictly inside its
      range: success rates over a few episodes and coverage in whole cells coincide between
      honest seeds (both 0.0, both at the ceiling), a real-valued diagnostic does not. A table of
      rates alone is therefore not checked by content (its run ids and seeds are);
    - one run id with different values in different rows (across claims: a run's metrics do not
      depend on the claim it is judged for; only ROW_LABELS may differ);
    - a value outside what its metric can take (``intervals.METRIC_RANGES``; a metric compared
      as a ratio must be positive);
    - ``eval_episodes`` that is not a whole number of at least MIN_EVAL_EPISODES, or above
      MAX_EVAL_EPISODES (no plausible evaluation: the bound's reason is there);
    - a k above tables.MAX_K (the episode length), or a gamma whose gamma ** (1 / k) is 1 in
      floating point (no finite horizon);
    - one training point at several budgets (``steps``) within a claim: a group is one budget
      (judge each budget's table on its own);
    - and, once every row's own values are read, training points the rules cannot tell apart
      (fb_core.analysis.points check_points): two values of a point column within the one
      tolerance of each other (gamma 0.95 and 0.95 + 1e-10: refused as ambiguous, never merged), a
      setting of the run that differs between rows of one (env, obs, k, gamma, d, steps).
    """
    by_claim = any(r.get("claim") is not None for r in rows)
    seen = _Seen()
    for i, r in enumerate(rows, start=1):
        scope = (r.get("claim") if by_claim else None, r.get("design"))  # claim 13's designs are judged apart
        point = point_of(r)
        row = _Row(
            i,
            r,
            name,
            scope,
            (f" within claim {scope[0]}" if by_claim else "") + (f" ({scope[1]})" if scope[1] else ""),
            point,
            point_text(dict(zip(POINT_KEY, point))),
        )
        for check in _ROW_CHECKS:  # in this order: the first offending check names the row
            check(row, seen)
    check_points(rows, name)


@dataclass
class _Seen:
    """What check_table has read in the rows before the current one."""

    ids: dict = field(default_factory=dict)  # (scope, run_id) -> row
    points: dict = field(default_factory=dict)  # (scope, point, seed) -> row
    budgets: dict = field(default_factory=dict)  # (scope, point without steps) -> (steps, row)
    runs: dict = field(default_factory=dict)  # run_id -> (row, its values)
    contents: dict = field(default_factory=dict)  # (scope, point, metric vector) -> (row, seed)


@dataclass(frozen=True)
class _Row:
    """One row of a table under check_table: its number (1 = the first data row), values, the
    table's name, its scope (claim, design), the words for that scope, its point and the point in
    words."""

    i: int
    r: dict
    name: str
    scope: tuple
    within: str
    point: tuple
    where: str

    def bad(self, col: str, why: str) -> UsageError:
        return UsageError(f"invalid results {self.name!r}: row {self.i}, column {col!r}: {why}")


def _check_run_once(row: _Row, seen: _Seen) -> None:
    """A run counts once within its scope (its run_id)."""
    rid = row.r.get("run_id")
    if not rid:
        return
    if (row.scope, rid) in seen.ids:
        raise row.bad(
            "run_id",
            f"run {rid!r} repeats row {seen.ids[(row.scope, rid)]}{row.within}: a run counts once "
            "(a table without a 'claim' column lists each run once)",
        )
    seen.ids[(row.scope, rid)] = row.i


def _check_seed_once(row: _Row, seen: _Seen) -> None:
    """One run per training point and seed within its scope."""
    key = (row.scope, row.point, row.r.get("seed"))
    if key in seen.points:
        raise row.bad(
            "seed",
            f"seed {row.r.get('seed')} at ({row.where}) repeats row {seen.points[key]}{row.within}: one run per "
            "training point and seed (a repeated run would count as an extra seed)",
        )
    seen.points[key] = row.i


def _check_run_values(row: _Row, seen: _Seen) -> None:
    """One run, one set of values, in whichever claim's rows it appears."""
    rid = row.r.get("run_id")
    if not rid:
        return
    mine = _run_values(row.r)
    if rid not in seen.runs:
        seen.runs[rid] = (row.i, mine)
        return
    j, theirs = seen.runs[rid]
    col = next((c for c in [*mine, *(c for c in theirs if c not in mine)] if mine.get(c) != theirs.get(c)), None)
    if col is not None:
        raise row.bad(
            col,
            f"run {rid!r} has {mine.get(col)!r} here and {theirs.get(col)!r} in row {j}: "
            "one run carries the same values in every row it appears in (its metrics do "
            "not depend on the claim it is judged for)",
        )


def _check_not_copied(row: _Row, seen: _Seen) -> None:
    """A copied run: identical metrics, a continuous diagnostic among them, under another seed
    or run id of the same point."""
    vector = _metric_vector(row.r)
    col = _distinctive(vector)
    if col is None:
        return
    same = (row.scope, row.point, vector)
    if same in seen.contents:
        j, seed = seen.contents[same]
        raise row.bad(
            col,
            f"the metrics of seed {row.r.get('seed')} at ({row.where}) equal those of row {j} (seed "
            f"{seed}) to every digit{row.within}, {len(vector)} values with {col} "
            f"{dict(vector)[col]!r} among them: one run copied under another seed or run id, "
            "not another seed (seeds may share rates and coverage, never a continuous "
            "diagnostic such as the Bellman error or the stable rank as well)",
        )
    seen.contents[same] = (row.i, row.r.get("seed"))


def _check_one_budget(row: _Row, seen: _Seen) -> None:
    """A group (a point without its steps, in its scope) is one budget."""
    group = (row.scope, *row.point[:-1])
    steps = row.r.get("steps")
    if group in seen.budgets and seen.budgets[group][0] != steps:
        raise row.bad(
            "steps",
            f"{steps} updates, where row {seen.budgets[group][1]} has the same point at "
            f"{seen.budgets[group][0]}{row.within}: a group is one budget; judge each budget's table "
            "on its own",
        )
    seen.budgets.setdefault(group, (steps, row.i))


def _check_eval_episodes(row: _Row, seen: _Seen) -> None:
    """eval_episodes a whole number in [MIN_EVAL_EPISODES, MAX_EVAL_EPISODES]."""
    e = row.r.get("eval_episodes")
    if e is None:
        return
    if isinstance(e, bool) or not isinstance(e, (int, float)) or e != int(e) or e < MIN_EVAL_EPISODES:
        raise row.bad(
            "eval_episodes",
            f"{e!r} is not a whole number of at least {MIN_EVAL_EPISODES} (the "
            "success-rate threshold 0.10 must be at least one episode)",
        )
    if e > MAX_EVAL_EPISODES:
        raise row.bad(
            "eval_episodes",
            f"{e!r} is more than {MAX_EVAL_EPISODES:,} evaluation episodes (10^8 "
            "base steps at the 1,000-step time limit, a hundred times the paper's "
            "training; no run evaluates that many, and the success rate's "
            "measurement floor would vanish)",
        )


def _check_k_and_gamma(row: _Row, seen: _Seen) -> None:
    """k at most the episode length; gamma ** (1 / k) below 1 in floating point."""
    k, gamma = row.r.get("k"), row.r.get("gamma")
    if isinstance(k, (int, float)) and not isinstance(k, bool) and k > MAX_K:
        raise row.bad(
            "k",
            f"{k!r} is above {MAX_K:,}, the episode length in base steps (a longer action repeat "
            "holds one action for more than a whole episode)",
        )
    if (
        isinstance(k, (int, float))
        and isinstance(gamma, float)
        and k >= 1
        and 0.0 < gamma < 1.0
        and effective_discount(gamma, k) >= 1.0
    ):
        raise row.bad(
            "gamma",
            f"{gamma!r} at k = {k} has gamma ** (1 / k) equal to 1 in floating point: no finite effective horizon",
        )


def _check_ranges(row: _Row, seen: _Seen) -> None:
    """Every value within what its metric can take (a ratio-compared metric positive)."""
    for col, v in row.r.items():
        lo, hi = metric_range(col)
        if (lo is None and hi is None) or v is None or isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        strict = col in METRICS and METRICS[col].log and lo == 0.0
        if (lo is not None and (v < lo or (strict and v <= lo))) or (hi is not None and v > hi):
            rng = (f"({lo:g}, inf)" if strict else f"[{lo:g}, inf)") if hi is None else f"[{lo:g}, {hi:g}]"
            raise row.bad(col, f"{v!r} is outside its range {rng}")


#: check_table's checks of one row, in the order they are made.
_ROW_CHECKS = (
    _check_run_once,
    _check_seed_once,
    _check_run_values,
    _check_not_copied,
    _check_one_budget,
    _check_eval_episodes,
    _check_k_and_gamma,
    _check_ranges,
)


def rules_warning(rows: list, name: str = "results") -> str | None:
    """The one-line warning for a table exported under other rules than today's
    (fb_core.analysis.verdicts.rules_id): the rules_version and rules_hash its rows carry, where
    present and different from today's, and today's; None when they match or it carries
    neither. judge_results prints it on stderr and judges the table under today's rules."""
    today = rules_id()
    theirs = {
        (r.get("rules_version"), r.get("rules_hash"))
        for r in rows
        if r.get("rules_version") is not None or r.get("rules_hash") is not None
    }
    other = sorted(
        (
            (v, h)
            for v, h in theirs
            if (v is not None and v != today["rules_version"]) or (h is not None and h != today["rules_hash"])
        ),
        key=str,
    )
    if not other:
        return None
    made = " and ".join(f"rules version {'?' if v is None else v} (hash {h or '?'})" for v, h in other)
    return (
        f"warning: results {name!r} were exported under {made}; judged under today's rules version "
        f"{today['rules_version']} (hash {today['rules_hash']}), its verdicts may differ from those it was "
        "exported with"
    )


def _aliased(sub: list, n: int) -> tuple[list, list]:
    """The claim's rows with each needed column that has no values read from its alias
    (ALIASES) where the alias has values; and the (column, alias) pairs used."""
    used = []
    for m in NEEDS[n]:
        if _has_values(sub, m):
            continue
        alt = next((a for a in ALIASES.get(m, ()) if _has_values(sub, a)), None)
        if alt:
            sub = [{**r, m: r.get(alt)} for r in sub]
            used.append((m, alt))
    return sub, used


def judge_results(
    rows: list, profile: Profile | str | None = None, claims=None, name: str = "results", power: bool = True
) -> list[Verdict]:
    """Claims 4-13 (or those in `claims`) from a per-run results table alone (``results_rows``
    or tables.read_results rows): no store, no training. The table is checked first
    (``check_table``: a repeated run, a value out of range, a bad eval_episodes or one point at
    several budgets is refused with a UsageError); a table whose rules_version or rules_hash
    differs from today's is judged with a one-line warning on stderr naming both
    (``rules_warning``); a table without rows gives "not testable" for every claim. A table with
    a ``claim`` column (the
    decision table) judges claim n on its rows of claim n only; a table with a ``profile``
    column naming one profile is judged at that profile's defaults when `profile` is None. A
    column a claim reads may come from its alias (ALIASES: ``success_rate`` for
    ``episodic_return``), said in the evidence. Diverged runs count with the metrics they have
    (divergence is a result). power=False skips the seeds-for-a-decision search of undecided
    parts (for simulations)."""
    check_table(rows, name)
    warning = rules_warning(rows, name)
    if warning:
        print(warning, file=sys.stderr)
    prof = get_profile(profile) if profile is not None else _table_profile(rows)
    by_claim = any(r.get("claim") is not None for r in rows)
    out = []
    for n, fn in CLAIM_FUNCTIONS.items():
        if claims is not None and n not in claims:
            continue
        sub = [r for r in rows if r.get("claim") == n] if by_claim else rows
        if not sub:
            out.append(
                _untestable(
                    n, f"the table has no rows of claim {n}" if rows else "the table has no data rows (a header only)"
                )
            )
            continue
        sub, aliased = _aliased(sub, n)
        missing = [m for m in NEEDS[n] if not _has_values(sub, m)]
        if missing:
            alias = ALIASES.get(missing[0], ())
            also = f" (nor of its alias {', '.join(map(repr, alias))})" if alias else ""
            out.append(
                _untestable(
                    n,
                    f"the table has no values of column {missing[0]!r}{also}: claim {n} reads "
                    f"{', '.join(map(repr, NEEDS[n]))}"
                    + (f"; {missing[0]!r} may also be given as {' or '.join(map(repr, alias))}" if alias else ""),
                )
            )
            continue
        c = Ctx(sub, table_defaults(sub, prof), name, power, claim=n, choose=prof is None)
        res = replace(fn(c), slice=claim_slice(n, c, prof))
        if prof is None:  # the slice it chose, and why, in its evidence (issue 40)
            res = res.with_evidence(res.evidence + f"; slice: {res.slice}")
        if aliased:
            res = res.with_evidence(
                res.evidence
                + "; "
                + "; ".join(
                    f"column {m!r} read from its alias {a!r} (the return is the success "
                    "rate here: reward 1 at the goal, the episode ends there)"
                    for m, a in aliased
                )
            )
        out.append(res)
    return out


def results_rows(store, profile) -> list[dict]:
    """The decision table: for every claim 4-13, one row per complete run of the figures that
    carry it (the runs it is judged on), with the columns ``claim``, ``profile`` and the rules'
    version and hash; a run appears once per claim it serves. What ``claims --export-results``
    writes, and what ``continuous_claims`` judges."""
    store = RunStore.of(store)
    prof = get_profile(profile)
    rid = rules_id()
    by_steps = {s.name for s in prof.studies if len({p.get("steps") for p in s.points}) > 1}
    # a study whose runs serve its own claims only, and whose claims read its runs only (Study.own_claims_only: the
    # image study's state runs at the image runs' budget, drawn by claim 11's figure too, are not claim 11's runs,
    # and claim 12 reads the image study alone, not the figure's state runs at the rung's own budget)
    own = {s.name: set(s.claims) for s in prof.studies if s.own_claims_only}
    out = []
    for n in CLAIM_FUNCTIONS:
        owners = {s for s, carried in own.items() if n in carried}
        for r in runs_table(store, prof, claim_figures(n)):
            studies = set(r.get("studies") or ())
            if studies and studies <= set(own) and not owners & studies:
                continue
            if owners and not owners & studies:
                continue
            row = {**r, "claim": n, "profile": prof.name, **rid}
            if n == 13:  # its two designs (claim13): a study whose points vary the updates trains equal base steps
                row["design"] = EQUAL_BASE_STEPS if set(r.get("studies") or ()) & by_steps else EQUAL_UPDATES
            out.append(row)
    return out


def slice_claims(store, profile, slice_name: str) -> list[Verdict]:
    """Claims 4-13 judged on one slice of a sliced rung alone: the decision table
    (``results_rows``) cut to the slice's runs, judged as a table (``judge_results``), so a
    part whose two groups the slice holds is decided and the others are "not testable". A
    partial reading of the rung (its verdicts wait for every slice: ``continuous_claims``
    gives "not yet reproduced" until then), at the slice's budget and seeds."""
    store = RunStore.of(store)
    prof = get_profile(profile)
    return judge_results(slice_rows(store, prof, slice_name), prof, name=f"slice {slice_name}")


def slice_rows(store, profile, slice_name) -> list[dict]:
    """The decision table (``results_rows``) cut to one slice's runs (or, given a list of
    names, to the runs of those slices together)."""
    store = RunStore.of(store)
    backend = store.backend
    from fb_core.experiments.slices import slice_runs

    prof = get_profile(profile)
    names = [slice_name] if isinstance(slice_name, str) else list(slice_name)
    ids = {r.run_id for n in names for r in slice_runs(prof, n, backend)}
    return [r for r in results_rows(store, prof) if r.get("run_id") in ids]


def slices_claims(store, profile, names) -> list[Verdict]:
    """Claims 4-13 judged on several slices of a sliced rung together (the committed slices
    so far): as ``slice_claims`` on the union of their runs, so that a comparison whose groups
    lie in two slices (claim 11: k = 50 at gamma 0.95 in long-1, k = 10 at gamma 0.99 in
    long-6) is decided. A partial reading of the rung at its budget."""
    store = RunStore.of(store)
    prof = get_profile(profile)
    return judge_results(slice_rows(store, prof, list(names)), prof, name=f"slices {', '.join(names)}")


def continuous_claims(store, profile, claims=None) -> list[Verdict]:
    """Claims 4-13 (or those in `claims`) from the complete runs of the profile in the store
    (None: the default store), judged on the decision table (``results_rows``). While some of
    a claim's runs are not in the store it gets "not yet reproduced" with the number missing
    (a verdict on a partial sweep would change as runs arrive)."""
    store = RunStore.of(store)
    prof = get_profile(profile)
    table = results_rows(store, prof)
    out = []
    for n in CLAIM_FUNCTIONS:
        if claims is not None and n not in claims:
            continue
        figures = claim_figures(n)
        missing = missing_runs(store, prof, figures)
        if missing:
            out.append(
                Verdict(
                    claim=n,
                    verdict=NOT_YET,
                    reason=None,
                    budget=_no_budget(),
                    evidence=f"[{prof.name}] {len(missing)} runs of {', '.join(figures)} are not in the "
                    f"store; run `python cli.py sweep --profile {prof.name}`",
                )
            )
            continue
        res = judge_results(table, prof, [n], prof.name)[0]
        res = res.with_evidence(f"[{prof.name}] " + res.evidence)
        out.append(res)
    return out


def all_claims(store, profile) -> list[Verdict]:
    """Claims 1-13: the discrete ones (fb_core.analysis.claims_discrete) and the continuous ones."""
    store = RunStore.of(store)
    from fb_core.analysis.claims_discrete import discrete_claims
    from fb_core.discrete.settings import discrete_settings

    prof = get_profile(profile)
    return list(discrete_claims(discrete_settings(prof.name))) + continuous_claims(store, prof)


def metric_thresholds() -> list[dict]:
    """The smallest effect of interest of every metric, with its reason (the rules page)."""
    return [
        {
            "metric": m.name,
            "scale": "log (ratio)" if m.log else "absolute",
            "threshold": (f"x{math.exp(m.sesoi):.3g}" if m.log else f"{m.sesoi:g}"),
            "why": m.why,
        }
        for m in METRICS.values()
        if not is_coverage(m.name) or m.name == "coverage"
    ]  # checkpoints: as coverage
