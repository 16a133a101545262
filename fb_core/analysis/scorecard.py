"""The scorecard: the book's findings at a glance. One row per claim of the paper, one column
per complete rung of the budget ladder and per committed slice of a rung still in training;
each cell the verdict with the effect that decided it and its 95 % interval, and one computed
line per claim saying why (the deciding comparison on the strongest column that judges it, and
whether every budget trained agrees).

Everything is read from the verdict objects (fb_core.analysis.schema.Verdict) of
fb_core.analysis.claims and claims_discrete (nothing is typed here). ``deciding_part`` (fb_core.analysis.plainwords)
picks the part a cell shows: for "does not hold"
the first part decided against, for "holds" the part whose interval lies closest to its
threshold (the weakest link of the intersection-union test), for "inconclusive" the first
undecided part with an interval.
"""

from __future__ import annotations

import math

from fb_core.analysis.plainwords import (
    comparison_name,
    deciding_part,
    findings_sentence,
    trend_sentence,
    verdict_sentence,
)
from fb_core.analysis.schema import PartResult, Verdict, updates_text
from fb_core.analysis.verdicts import NOT_TESTABLE, NOT_YET


def effect_text(p: PartResult) -> str:
    """The effect and its interval on the metric's own scale: a difference, or a ratio for the
    metrics compared as ratios ("x1.23 [1.08, 1.41]")."""
    s = p.statistic
    if p.log_scale:
        return f"x{math.exp(s.diff):.2g} [{math.exp(s.lower):.2g}, {math.exp(s.upper):.2g}]"
    return f"{s.diff:+.2f} [{s.lower:+.2f}, {s.upper:+.2f}]"


def _updates(v: Verdict) -> str:
    ups = v.budget.updates if v.budget is not None else ()
    return " / ".join(updates_text(u) for u in ups)


def cell(v: Verdict) -> dict:
    """One scorecard cell: verdict, reason, the deciding part's name by what it compares
    (plainwords.comparison_name without the settings its groups share: "return: k 10 vs k 50,
    Four-Rooms"; the rule's letter beside it, which means another comparison on another rung),
    its effect text and its whole comparison name (``scorecard`` compares the columns on it)."""
    p = deciding_part(v)
    out = {
        "verdict": v.verdict,
        "reason": v.reason,
        "part": None,
        "letter": None,
        "effect": None,
        "comparison": None,
        "same_comparison": True,
    }
    if p is not None:
        out.update(
            part=comparison_name(p, shared=False),
            letter=p.part,
            effect=effect_text(p),
            comparison=comparison_name(p),
            metric=p.metric,
        )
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


def why(n: int, cols: list[tuple[str, list]], trend: bool = False) -> str:
    """One computed line of why for claim n: the verdict of the strongest column that judges the
    claim in plain words (plainwords.verdict_sentence), the deciding comparison's effect on every
    column that has the same comparison (plainwords.trend_sentence; with `trend`), and whether every column
    that judges it agrees ("at every budget trained"; where they disagree, the row's cells show
    how)."""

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
    said = verdict_sentence(v)
    if p is None:  # an exact (discrete) claim: the first clause of its evidence (of its deciding series: claim 1)
        return " ".join(b for b in (said, every and f"{every[0].upper()}{every[1:]}.") if b)
    s = p.statistic
    line = f"On {name} ({_updates(v)} updates, {s.n_a}/{s.n_b} seeds), {said[0].lower()}{said[1:]}"
    trend = trend_sentence(cols, n) if trend else None
    if trend:  # the deciding comparison on every rung that makes it (the claims page says it under the claim too)
        line += f" Across the rungs, {trend}"
    return "; ".join(b.rstrip(".") for b in (line, every) if b) + "."


def scorecard(by_profile: dict, readings: dict | None = None) -> dict:
    """{columns: [names], updates: {column: updates per run, as text}, rows: [{claim, statement, cells:
    {column: cell}, why}], findings: the findings in one sentence (plainwords.findings_sentence)} for
    every claim (rows in claim order)."""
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
        ref = next((c["comparison"] for c in reversed(list(cells.values())) if c.get("comparison")), None)
        for c in cells.values():  # a cell deciding on another comparison than the strongest column's says so
            c["same_comparison"] = c.get("comparison") in (None, ref)
        rows.append({"claim": n, "statement": CLAIMS[n], "cells": cells, "why": why(n, cols)})
    return {
        "columns": [c for c, _ in cols],
        "updates": updates,
        "rows": rows,
        "findings": findings_sentence(cols) if cols else "",
    }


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
