"""The scorecard: the book's findings at a glance. One row per claim of the paper, one column
per complete rung of the budget ladder and per committed slice of a rung still in training;
each cell the verdict with the effect that decided it and its 95 % interval, and one computed
line per claim saying why (the deciding comparison on the strongest column that judges it, and
whether every budget trained agrees).

Everything is read from the verdict objects (fb_core.analysis.schema.Verdict) of
fb_core.analysis.claims and claims_discrete (nothing is typed here). ``deciding_part`` picks the part a cell shows: for "does not hold"
the first part decided against, for "holds" the part whose interval lies closest to its
threshold (the weakest link of the intersection-union test), for "inconclusive" the first
undecided part with an interval.
"""

from __future__ import annotations

import math

from fb_core.analysis.decide import AGAINST, UNDECIDED
from fb_core.analysis.schema import PartResult, Verdict
from fb_core.analysis.verdicts import FAILS, HOLDS, INCONCLUSIVE, NOT_TESTABLE, NOT_YET


def deciding_part(v: Verdict) -> PartResult | None:
    """The part a scorecard cell shows (module doc), or None (no part with an interval)."""
    parts = [p for p in v.parts if p.statistic.has_interval]
    if not parts:
        return None
    if v.verdict == FAILS:
        return next((p for p in parts if p.outcome == AGAINST), parts[0])
    if v.verdict == HOLDS:
        def room(p):  # distance of the interval from the threshold on the claim's side, in thresholds
            s, m = p.statistic, p.margin
            if p.test == "greater":
                return (s.lower - m) / m
            if p.test == "no_gain":
                return (m - s.upper) / m
            return min(s.lower + m, m - s.upper) / m
        return min(parts, key=room)
    return next((p for p in parts if p.outcome == UNDECIDED), parts[0])


def effect_text(p: PartResult) -> str:
    """The effect and its interval on the metric's own scale: a difference, or a ratio for the
    metrics compared as ratios ("x1.23 [1.08, 1.41]")."""
    s = p.statistic
    if p.log_scale:
        return f"x{math.exp(s.diff):.2g} [{math.exp(s.lower):.2g}, {math.exp(s.upper):.2g}]"
    return f"{s.diff:+.2f} [{s.lower:+.2f}, {s.upper:+.2f}]"


def _updates(v: Verdict) -> str:
    ups = v.budget.updates if v.budget is not None else ()
    return " / ".join(f"{int(u):,}" for u in ups)


def cell(v: Verdict) -> dict:
    """One scorecard cell: verdict, reason, the deciding part's label and effect text."""
    p = deciding_part(v)
    out = {"verdict": v.verdict, "reason": v.reason, "part": None, "effect": None, "comparison": None}
    if p is not None:
        out.update(part=p.part, effect=effect_text(p), comparison=f"{p.a} vs {p.b}", metric=p.metric)
    return out


def columns(by_profile: dict, readings: dict | None = None, ladder=None) -> list[tuple[str, list]]:
    """[(column name, verdicts)]: the complete rungs in ladder order, then each committed slice
    of a rung in training (its own runs, ``claims_report.slice_readings``)."""
    from fb_core.experiments.profiles import LADDER

    order = [n for n in (ladder or LADDER) if n in by_profile] + [n for n in by_profile if n not in (ladder or LADDER)]
    out = [(n, by_profile[n]) for n in order]
    for name, vs in (readings or {}).items():
        out.append((name, vs))
    return out


def why(n: int, cols: list[tuple[str, list]]) -> str:
    """One computed line of why for claim n: the deciding comparison on the strongest column
    that judges the claim, and whether every column that judges it agrees ("at every budget
    trained"; where they disagree, the row's cells show how)."""
    judged = []
    for name, vs in cols:
        v = next((x for x in vs if x.claim == n), None)
        if v is not None and v.verdict not in (NOT_TESTABLE, NOT_YET):
            judged.append((name, v))
    if not judged:
        v = next((x for _, vs in cols for x in vs if x.claim == n), None)
        return v.evidence[:200] if v else ""
    name, v = judged[-1]  # the strongest column that judges the claim (the most updates and seeds)
    p = deciding_part(v)
    verdicts = {x.verdict for _, x in judged}
    every = ""  # where the columns disagree, the cells say how
    if len(judged) > 1 and len(verdicts) == 1:
        every = f"{v.verdict} at every budget trained ({', '.join(nm for nm, _ in judged)})"
    if p is None:  # an exact (discrete) claim: the first clause of its evidence (of its deciding series: claim 1)
        series = v.evidence.split(" | ")
        first = next((x for x in series if "deciding" in x), series[0]).split(";")[0].strip()
        return "; ".join(b for b in (first[:180], every) if b)
    s = p.statistic
    line = (f"{p.what}: {p.a} vs {p.b} {effect_text(p)} at {_updates(v)} updates, "
            f"n = {s.n_a}/{s.n_b} seeds ({name})")
    if v.verdict == INCONCLUSIVE and v.reason:
        line += f", {v.reason}"
    return "; ".join(b for b in (line, every) if b)


def scorecard(by_profile: dict, readings: dict | None = None) -> dict:
    """{columns: [names], updates: {column: updates per run, as text}, rows: [{claim, statement, cells:
    {column: cell}, why}]} for claims 1-13 (rows in claim order)."""
    from fb_core.analysis.claims_discrete import CLAIMS

    from collections import Counter

    cols = columns(by_profile, readings)
    updates = {}
    for name, vs in cols:  # a column's main budget: the updates per run most of its verdicts use
        c = Counter(u for v in vs for u in (v.budget.updates if v.budget is not None else ()))
        top = c.most_common()
        if not top:
            updates[name] = None
        elif len(top) > 1 and top[0][1] == top[1][1]:  # no main budget (one design that varies it by group)
            updates[name] = f"{min(c):,}-{max(c):,}"
        else:
            updates[name] = f"{top[0][0]:,}"
    rows = []
    for n in sorted(CLAIMS):
        cells = {}
        for name, vs in cols:
            v = next((x for x in vs if x.claim == n), None)
            if v is not None:
                cells[name] = cell(v)
        rows.append({"claim": n, "statement": CLAIMS[n], "cells": cells, "why": why(n, cols)})
    return {"columns": [c for c, _ in cols], "updates": updates, "rows": rows}


def scorecard_text(card: dict) -> str:
    """The scorecard as plain text (the CLI and the closing notes): one line per claim and
    column, then its why."""
    lines = []
    for r in card["rows"]:
        lines.append(f"claim {r['claim']}: {r['statement']}")
        for c in card["columns"]:
            x = r["cells"].get(c)
            if x is None:
                continue
            bits = x["verdict"] + (f" ({x['reason']})" if x["reason"] else "")
            if x["effect"]:
                bits += f"; {x['part']} {x['effect']}"
            lines.append(f"  {c}: {bits}")
        lines.append(f"  why: {r['why']}")
    return "\n".join(lines)


