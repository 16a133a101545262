"""Verdicts in plain words (issue 39): what the data show, in the claim's own units, computed from
the verdict objects (fb_core.analysis.schema.Verdict) and never typed.

- ``comparison_name``: a part named by what it compares ("return: k 10 vs k 50, Four-Rooms,
  gamma 0.95, d 50"), the same at every rung whatever letter the rung's rule gave the part; the
  budget (updates) is not in the name, so that one comparison can be followed up the ladder.
- ``part_sentence``: one decided part as a sentence: what the interval rules in or out against
  the threshold, and, where the threshold question is settled but the sign is not, that too
  ("k = 50 is not worse than k = 10 by 0.1 or more (-0.07 [-0.18, +0.03]); whether it is better
  is not decided").
- ``verdict_sentence``: a claim's verdict in one or two sentences from its deciding parts.
- ``trend_sentence``: the deciding comparison's effect at every rung that has the same comparison
  (by ``comparison_name``), in ladder order, and whether its gap shrinks or grows with the budget.

Effects are differences on the metric's scale (return, coverage, entropy) or ratios for the
metrics compared as ratios (Bellman errors, stable rank: "x1.34"); intervals are the parts' own
95 % intervals before Holm's correction, the outcome the rule's after it.
"""

from __future__ import annotations

import math

from fb_core.analysis.decide import AGAINST, AT_BOUND, FOR, UNDECIDED, is_coverage
from fb_core.analysis.schema import PartResult, Verdict, updates_text
from fb_core.analysis.verdicts import (
    FAILS,
    FLOOR_SENSITIVE,
    HOLDS,
    HOLM_WITHHELD,
    INCONCLUSIVE,
    NOT_TESTABLE,
    NOT_YET,
    OVERLAP,
    TOO_FEW_SEEDS,
    TOO_FEW_SETTINGS,
    VACUOUS,
)

METRIC_WORDS = {  # the metric as a reader names it
    "episodic_return": "return",
    "success_rate": "success rate",
    "bellman_error": "Bellman error",
    "normalized_bellman_error": "normalised Bellman error",
    "stable_rank": "stable rank",
    "spectral_entropy": "spectral entropy",
    "coverage": "coverage",
}
MAP_WORDS = {"four-rooms": "Four-Rooms", "maze": "Maze", "large-maze": "Large-Maze"}
#: the settings a comparison is named by, in this order (the budget is not one: see the module doc)
NAME_KEYS = ("k", "gamma", "d")


def metric_words(metric: str) -> str:
    """'return', 'Bellman error', 'coverage at 6,000 base steps' ... for a metric's column name."""
    if metric in METRIC_WORDS:
        return METRIC_WORDS[metric]
    if is_coverage(metric):
        head, _, steps = metric.rpartition("_at_")
        unit = "agent steps" if head.startswith("coverage_agent") else "base steps"
        what = "path coverage" if head.startswith("path_") else "coverage"
        return f"{what} at {int(steps):,} {unit}" if steps.isdigit() else what
    return metric.replace("_", " ")


def _value(key: str, v) -> str:
    if key == "gamma":
        return f"{float(v):g}"
    return f"{int(v)}" if isinstance(v, (int, float)) and float(v).is_integer() else str(v)


def _side(group: dict, keys) -> str:
    return " ".join(f"{key} {_value(key, group[key])}" for key in keys) or "default"


def comparison_name(p: PartResult, shared: bool = True) -> str:
    """The part named by what it compares: its metric, the settings that differ between its two
    groups (a's, then b's), then the map and (`shared`) the settings they share. Parts without
    their groups' training points (a table of other code, claim 16's interaction) keep their
    rule's labels ("k=1/k=10 at gamma=0.999 vs ...")."""
    ga, gb = p.group_a, p.group_b
    head = metric_words(p.metric)
    if not ga or not gb or p.interaction is not None:
        return f"{head}: {p.a} vs {p.b}"
    differ = [key for key in NAME_KEYS if key in ga and key in gb and ga[key] != gb[key]]
    shared_keys = [key for key in NAME_KEYS if key not in differ and key in ga]
    where = []
    if ga.get("env") == gb.get("env") and ga.get("env"):
        where.append(MAP_WORDS.get(ga["env"], ga["env"]))
    else:
        differ = ["env", *differ]
    if ga.get("obs") not in (None, "state") and ga.get("obs") == gb.get("obs"):
        where.append(f"{ga['obs']} inputs")
    where += [f"{key} {_value(key, ga[key])}" for key in shared_keys] if shared else []
    side = lambda g: _side({**g, "env": MAP_WORDS.get(g.get("env"), g.get("env"))}, differ)  # noqa: E731
    return f"{head}: {side(ga)} vs {side(gb)}" + (f", {', '.join(where)}" if where else "")


def _group_words(p: PartResult) -> tuple[str, str]:
    """The two groups in the sentence: the settings that tell them apart ("k = 50", "k = 10")."""
    ga, gb = p.group_a, p.group_b
    if ga and gb and p.interaction is None:
        differ = [key for key in ("env", *NAME_KEYS) if key in ga and key in gb and ga[key] != gb[key]]
        if differ:

            def words(g):
                return ", ".join(
                    f"{MAP_WORDS.get(g[key], g[key])}" if key == "env" else f"{key} = {_value(key, g[key])}"
                    for key in differ
                )

            return words(ga), words(gb)
    return p.a, p.b


def effect_words(p: PartResult) -> str:
    """The effect and its 95 % interval on the claim's scale: "-0.07 [-0.18, +0.03]" or "x1.34 [x1.0, x1.8]"."""
    s = p.statistic
    if p.log_scale:
        return f"x{math.exp(s.diff):.2f} [x{math.exp(s.lower):.2f}, x{math.exp(s.upper):.2f}]"
    return f"{s.diff:+.2f} [{s.lower:+.2f}, {s.upper:+.2f}]"


def threshold_words(p: PartResult) -> str:
    return f"x{math.exp(p.margin):.2f}" if p.log_scale else f"{p.margin:.2g}"


def _sign_words(p: PartResult, a: str, b: str) -> str:
    """Whether the interval settles the sign of a - b: "a is higher", "b is higher" or not decided."""
    s = p.statistic
    if s.lower > 0:
        return f"{a} is higher"
    if s.upper < 0:
        return f"{b} is higher"
    return "whether they differ at all is not decided"


def _context(p: PartResult) -> str:
    """The settings a part's two groups share, in words (" at gamma 0.95, d 25"), where a claim's
    sentences would otherwise read the same."""
    ga, gb = p.group_a or {}, p.group_b or {}
    shared = [f"{key} {_value(key, ga[key])}" for key in NAME_KEYS if key in ga and ga.get(key) == gb.get(key)]
    return f" at {', '.join(shared)}" if shared else ""


def part_sentence(p: PartResult, context: bool = False) -> str:
    """One part in plain words (module doc), its outcome being the rule's after Holm's correction;
    `context`: with the settings its groups share (``_context``)."""
    s = p.statistic
    a, b = _group_words(p)
    thr = threshold_words(p)
    m = metric_words(p.metric)
    env = (p.group_a or {}).get("env")
    if env and env == (p.group_b or {}).get("env") and p.interaction is None:
        m += f" on {MAP_WORDS.get(env, env)}"
    if context:
        m += _context(p)
    by = f"by a factor of {math.exp(p.margin):.2f} or more" if p.log_scale else f"by {thr} or more"
    within = f"a factor of {math.exp(p.margin):.2f}" if p.log_scale else thr
    if not s.has_interval:
        return f"{m}, {a} vs {b}: no interval ({p.reason or 'no runs'})"
    eff = effect_words(p)
    diff = "ratio" if p.log_scale else "difference"
    if p.outcome == UNDECIDED and p.reason == AT_BOUND:
        return f"{m}, {a} vs {b}: both groups sit at a bound of the metric, so the data cannot rank them ({eff})"
    if p.outcome == UNDECIDED and p.reason == TOO_FEW_SEEDS:
        return f"{m}, {a} vs {b}: too few seeds for an interval"
    if p.test == "greater":
        if p.outcome == FOR:
            return f"{m}: {a} exceeds {b} {by} ({eff})"
        if p.outcome == AGAINST:
            sign = _sign_words(p, a, b)
            tail = f"; {sign}" if "not decided" not in sign else "; whether it is higher at all is not decided"
            return f"{m}: {a} does not exceed {b} {by} ({eff}){tail}"
        q = f"whether {a} exceeds {b} {by} is not decided"
    elif p.test == "no_gain":
        if p.outcome == FOR:
            sign = _sign_words(p, a, b)
            tail = f"; {sign}" if "not decided" not in sign else f"; whether {a} is lower is not decided"
            return f"{m}: {a} is not above {b} {by} ({eff}){tail}"
        if p.outcome == AGAINST:
            return f"{m}: {a} is above {b} {by} ({eff})"
        q = f"whether {a} stays within {within} above {b} is not decided"
    else:  # an equivalence
        if p.outcome == FOR:
            return f"{m}: {a} and {b} agree within {within} either way ({eff})"
        if p.outcome == AGAINST:
            return f"{m}: {a} and {b} differ {by} ({eff}; {_sign_words(p, a, b)})"
        q = f"whether {a} and {b} agree within {within} is not decided"
    why = (
        "decided alone, withheld by Holm's correction over the claim's parts"
        if p.reason == HOLM_WITHHELD
        else f"the {diff}'s interval reaches both sides of the threshold"
    )
    return f"{m}: {q} ({eff}: {why})"


def deciding_part(v: Verdict) -> PartResult | None:
    """The part a scorecard cell shows (fb_core.analysis.scorecard's module doc), or None (no part with an interval)."""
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


def deciding_parts(v: Verdict) -> list[PartResult]:
    """The parts that decide the verdict: every part against (does not hold), the part closest to
    its threshold (holds: the weakest link), the undecided parts (inconclusive)."""
    parts = [p for p in v.parts if p.statistic.has_interval]
    if v.verdict == FAILS:
        return [p for p in parts if p.outcome == AGAINST] or parts[:1]
    if v.verdict == HOLDS:
        p = deciding_part(v)
        return [p] if p is not None else []
    return [p for p in parts if p.outcome == UNDECIDED] or parts[:1]


def _list(sentences: list[str], most: int = 2) -> str:
    shown = sentences[:most]
    more = len(sentences) - len(shown)
    return "; ".join(shown) + (f"; and {more} more part{'s' if more > 1 else ''}" if more > 0 else "")


def verdict_sentence(v: Verdict) -> str:
    """The claim's verdict in plain words, from its deciding parts (module doc)."""
    parts = [p for p in v.parts if p.statistic.has_interval]
    if not parts:  # an exact claim (1-3: its deciding series' first clause) or one without runs
        series = v.evidence.split(" | ")
        first = next((x for x in series if "deciding" in x), series[0]).split(";")[0].strip()
        text = v.reason if v.verdict == NOT_TESTABLE and v.reason else first
        return f"{v.verdict.capitalize()}: {text[:240]}."
    deciding = deciding_parts(v)
    sentences = [part_sentence(p) for p in deciding]
    said_as = [(p.metric, (p.group_a or {}).get("env"), *_group_words(p)) for p in deciding]
    if len(set(said_as)) < len(said_as):  # two parts name the same groups: say the settings each shares
        sentences = [part_sentence(p, context=True) for p in deciding]
    said = _list(sentences)
    if v.verdict == HOLDS:
        n = len(parts)
        head = (
            "Holds: the one part is decided for the claim"
            if n == 1
            else f"Holds: all {n} parts are decided for the claim; the closest to its threshold"
        )
        return f"{head}: {said}."
    if v.verdict == FAILS:
        n = len(deciding)
        return f"Does not hold: {'the part' if n == 1 else f'{n} parts'} decided against the claim: {said}."
    head = "Inconclusive"
    if v.reason == FLOOR_SENSITIVE:
        excess = (v.readings.get("excess over random") or {}).get("verdict")
        head += (
            f" (sensitive to the random floor: the raw returns and their excess over random actions disagree"
            f"{f', the excess reading {excess}' if excess else ''})"
        )
    elif v.reason == TOO_FEW_SETTINGS or v.cap:
        head += f" ({v.cap or v.reason})"
    elif v.reason and v.reason != OVERLAP:
        head += f" ({v.reason})"
    return f"{head}: {said}."


def trend_sentence(columns: list[tuple[str, list]], claim: int) -> str | None:
    """The deciding comparison's effect on every column that has the same comparison, in the
    columns' order (the ladder's), or None when fewer than two columns share it. The deciding
    comparison is the strongest (last) column's first deciding part."""
    judged = [(name, next((v for v in vs if v.claim == claim), None)) for name, vs in columns]
    judged = [(name, v) for name, v in judged if v is not None and any(p.statistic.has_interval for p in v.parts)]
    if len(judged) < 2:
        return None
    top = deciding_parts(judged[-1][1])
    if not top:
        return None
    name = comparison_name(top[0])
    seen = []
    for col, v in judged:
        p = next((q for q in v.parts if q.statistic.has_interval and comparison_name(q) == name), None)
        if p is not None:
            seen.append((col, p))
    if len(seen) < 2:
        return None
    steps = " -> ".join(f"{effect_words(p).split(' [')[0]} ({col})" for col, p in seen)
    gaps = [abs(p.statistic.diff) for _, p in seen]  # a ratio's size: its log's distance from 0
    if all(x > y for x, y in zip(gaps, gaps[1:])):
        how = "its size shrinks as the budget grows"
    elif all(x < y for x, y in zip(gaps, gaps[1:])):
        how = "its size grows with the budget"
    else:
        how = "its size does not move one way with the budget"
    missing = [col for col, _ in judged if col not in {c for c, _ in seen}]
    also = f"; not compared on {', '.join(missing)} (another comparison decides there)" if missing else ""
    return f"{name}: {steps}; {how}{also}."


__all__ = [
    "comparison_name",
    "part_sentence",
    "verdict_sentence",
    "trend_sentence",
    "effect_words",
    "metric_words",
    "deciding_parts",
    "INCONCLUSIVE",
]


def findings_sentence(columns: list[tuple[str, list]]) -> str:
    """The book's findings in one sentence: each claim's verdict on the strongest column that has
    it (the last: the ladder's longest rung, or the rung in training so far; the exact claims 1-3
    from the rung that computed them), which hold, which do not, which stay inconclusive or cannot
    be tested, and the strongest column's share of the paper's updates and seeds."""
    if not columns:
        return "No rung has been judged yet."
    name, vs = columns[-1]
    verdict = {}
    exact = set()
    for col, cvs in columns:  # later (stronger) columns overwrite
        for v in cvs:
            verdict[v.claim] = v.verdict
            if v.checks or (v.budget is None and v.verdict not in (NOT_TESTABLE, NOT_YET)):  # claims 1-3
                exact.add(v.claim)
    by: dict[str, list[int]] = {}
    for n in sorted(verdict):
        by.setdefault(verdict[n], []).append(n)
    budgets = [v.budget for v in vs if v.budget is not None and v.budget.updates]
    share = ""
    if budgets:
        from collections import Counter

        ups = Counter(u for b in budgets for u in b.updates).most_common(1)[0][0]
        paper = budgets[0].paper_updates
        seeds = Counter(s for b in budgets for s in b.seeds.values()).most_common(1)
        share = (
            f"{updates_text(ups)} updates per run, {100 * ups / paper:.2g} % of the paper's {updates_text(paper)}"
            if paper
            else ""
        )
        if seeds:
            share += f"; {seeds[0][0]} seeds per group, the paper {budgets[0].paper_seeds}"

    def listed(v):
        ns = by.get(v, [])
        return f"{len(ns)} ({', '.join(map(str, ns))})"

    bits = [
        f"{listed(HOLDS)} hold" if by.get(HOLDS) else "none holds",
        f"{listed(FAILS)} do not hold" if by.get(FAILS) else "none fails",
        f"{listed(INCONCLUSIVE)} {'is' if len(by.get(INCONCLUSIVE, [])) == 1 else 'are'} inconclusive"
        if by.get(INCONCLUSIVE)
        else "none is inconclusive",
    ]
    bits += [f"{listed(x)} {'is' if len(by[x]) == 1 else 'are'} {x}" for x in (NOT_TESTABLE, VACUOUS) if by.get(x)]
    ex = sorted(exact)
    tail = (
        ""
        if not ex
        else f"; claim {ex[0]} is an exact computation on the gridworld"
        if len(ex) == 1
        else f"; claims {', '.join(map(str, ex))} are exact computations on the gridworld"
    )
    base, _, inner = name.partition(" (")  # "long (10 of 12 slices)": a rung in training so far
    inner = inner.rstrip(")")
    where = f"On the {base} rung" + (f" ({'; '.join(x for x in (inner, share) if x)})" if inner or share else "")
    return f"{where}, of the paper's {len(verdict)} claims {', '.join(bits[:-1])} and {bits[-1]}{tail}."
