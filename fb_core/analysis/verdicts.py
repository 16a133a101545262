"""The verdict vocabulary of the claims, defined once, the rules' version, and the machinery
that turns pre-specified comparisons into a verdict (used by fb_core.analysis.claims and
fb_core.analysis.claims_discrete).

Vocabulary (``VOCABULARY`` holds the definitions the claims page prints):

- **holds**: the data decide for the claim at the stated level (every part of it).
- **does not hold**: the data decide against the claim (some part of it, after Holm's
  correction over its parts).
- **inconclusive**: neither, with the reason the data give: *too few seeds* (a group has
  fewer than two seeds, so no interval exists), *intervals overlap* (the interval of an effect
  contains the part's threshold), *withheld by Holm's correction* (a part whose interval lies
  on the against side, decided against at level ALPHA alone but not after Holm's correction
  over the claim's parts: its text gives the number of parts, the threshold it faces and the
  seeds per group that would decide it there), *not informative at this budget* (every run of both groups
  sits at the same bound of the metric or within its measurement floor of it, e.g. a success
  rate of 0), or *too few settings* (the claim spans several settings and fewer were
  trained); parts undecided for different reasons give each reason with its parts.
- A claim judged on some of its designed parts only (the others need runs the table does not
  have) says so: a "holds" carries the reason "on (a); (b) not in this table".
- **not testable**: the table has no runs of the kind the claim needs, or no values of a
  metric it needs (the evidence names the column).
- **vacuous**: a check that cannot fail by logic (a bound on an eigenvalue modulus that is
  >= 1 for a stochastic matrix: claim 3). A comparison at or near a metric's bound (coverages
  all at the ceiling 1, success rates all 0) is not vacuous but *not informative at this
  budget*: an inconclusive part.
- *not yet reproduced* is not a verdict: the profile has the runs but the store does not (yet).

Every verdict is a verdict *at its budget*: the budget (updates per run against the paper's
1e6, seeds per group against its 5) is printed beside it, the same way for every outcome; the
budget never turns a decision into "inconclusive". Whether a verdict changes with training is
what the budget ladder's columns show.

A claim is a conjunction of parts; each part is one pre-specified comparison of two groups of
runs (``Part``; its decision rule is fb_core.analysis.decide). The claim holds when every
part is decided for it at level ALPHA; by the intersection-union principle (Berger 1982) this
conjunction test has level ALPHA without a multiplicity correction. It does not hold when some
part is decided against it by Holm's step-down procedure over the m parts at family level
ALPHA, so that a claim with more parts is not more likely to be rejected by chance.
Otherwise it is inconclusive.

RULES_VERSION counts the versions of these rules; ``rules_hash()`` is a hash of the rules' code
only (each claim's rule and what it reaches in this module, fb_core.analysis.decide,
fb_core.analysis.claims, fb_core.analysis.claims_discrete, fb_core.analysis.stats,
fb_core.analysis.intervals and fb_core.analysis.points, without docstrings, comments or formatting). Both are
printed on the claims page and stored with every
results export and bundle; results/verdicts.json holds the verdicts every committed bundle
gets under them, and a test fails when the rules change without that file (so a rule change
shows its effect as a diff, with its reason in the commit).
"""

from __future__ import annotations

import functools
import hashlib
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from fb_core.analysis.decide import (
    AGAINST,
    ALPHA,
    AT_BOUND,
    FOR,
    LEVEL,
    METRICS,
    OVERLAP,
    POWER_MAX_SEEDS,
    TOO_FEW_SEEDS,
    UNDECIDED,
    compare,
    compare_interaction,
    decide,
    holm,
    p_values,
    seeds_for_decision,
    shift_by_floor,
)
from fb_core.analysis.registry import REGISTRY  # every claim's rule is a root of the rules' hash
from fb_core.analysis.schema import PartResult, Statistic

HOLDS, FAILS, INCONCLUSIVE, NOT_TESTABLE, VACUOUS = "holds", "does not hold", "inconclusive", "not testable", "vacuous"
NOT_YET = "not yet reproduced"
VERDICTS = (HOLDS, FAILS, INCONCLUSIVE, NOT_TESTABLE, VACUOUS)
TOO_FEW_SETTINGS = "too few settings"
#: A part against at level ALPHA alone whose against-p-value Holm's step-down correction over
#: the claim's parts does not reject: its interval lies wholly on the against side, so "intervals
#: overlap" would misdescribe it (``combine``, ``holm_note``).
HOLM_WITHHELD = "withheld by Holm's correction"
#: A claim whose verdict on raw returns and on the excess over the random floor differ (issue 38,
#: claims.FLOOR_CLAIMS): neither reading is taken.
FLOOR_SENSITIVE = "sensitive to the random floor"
REASONS = (TOO_FEW_SEEDS, OVERLAP, HOLM_WITHHELD, AT_BOUND, TOO_FEW_SETTINGS, FLOOR_SENSITIVE)

#: Version 1: Welch's t at one-sided 5 % with a margin on the "against" side only and a budget
#: gate on claims 6, 8, 10, 13 (until 2026-12-17). Version 2: this module's rules (issue 17).
#: Version 3 (2026-12-21): a table is checked before it is judged (repeats, ranges, budgets:
#: claims.check_table); "not informative at this budget" within the measurement floor of a
#: bound, never "vacuous" for a comparison; claim 11 decided only by pairs without k = 1; a
#: claim judged on some of its designed parts says which. Version 4 (2026-12-22): claim 13
#: compares coverage at its checkpoints fixed before any FB run (where random actions at k = 1
#: cover 25, 50 and 75 % of the maze) where the runs carry coverage curves, final coverage
#: otherwise; coverage counts cells reached by a move, not reset starts. Version 5 (2026-12-24,
#: issue 38): claims 5, 6, 7, 10 and 11 also read on the excess over each k's random floor (2,000
#: episodes), a disagreement "inconclusive (sensitive to the random floor)"; claims 5, 6 and 10 on
#: every map, one family; claim 9 over every trained k; claim 13 by design (equal updates, the
#: paper's, at agent steps; equal base steps on the path metric); new claims 14 (d and the
#: normalised Bellman error), 15 (F B^T's entropy along k and gamma at matched stable rank) and 16
#: (the k x gamma interaction of the normalised error); a part Holm's correction withholds says so.
#: Version 6 (2026-12-25, issue 40): one notion of the same training point (fb_core.analysis.points: its
#: settings, one float tolerance of 1e-5, a near-equal value refused as ambiguous); every group one
#: training point at one budget (claim 13 judged per (map, gamma, d) slice, its designs' budgets
#: checked); with no profile column each claim chooses its default d on its own rows and says why.
RULES_VERSION = 6
#: The modules whose code the rules are (their other definitions are plumbing, outside the hash
#: unless a rule reaches them), and the roots: each claim's rule, the table check, the
#: learning-rate check of claim 6 and the combination of parts.
RULE_MODULES = (
    "fb_core.analysis.verdicts",
    "fb_core.analysis.decide",
    "fb_core.analysis.claims",
    "fb_core.analysis.claims_discrete",
    "fb_core.analysis.stats",
    "fb_core.analysis.intervals",
    "fb_core.analysis.points",
)
RULE_ROOTS = tuple(":".join(_claim.rule.rsplit(".", 1)) for _claim in REGISTRY.values()) + (
    "fb_core.analysis.claims:check_table",
    "fb_core.analysis.claims:lr_sensitivity",
    "fb_core.analysis.verdicts:combine",
)


def _rule_definitions(sources: dict) -> dict:
    """module -> (name -> top-level AST node, local name -> (module, name) of `from M import x`
    within the rule modules, local name -> module of `from fb_core.analysis import M`)."""
    import ast

    out = {}
    for mod, text in sources.items():
        defs, imported, modules = {}, {}, {}
        for node in ast.parse(text).body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                defs[node.name] = node
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                    for n in ast.walk(t):
                        if isinstance(n, ast.Name):
                            defs[n.id] = node
            elif isinstance(node, ast.ImportFrom) and node.module:
                for al in node.names:
                    local = al.asname or al.name
                    if f"{node.module}.{al.name}" in sources:  # from fb_core.analysis import decide
                        modules[local] = f"{node.module}.{al.name}"
                    else:  # a name: a rule module's definition, or a value from elsewhere
                        imported[local] = (node.module, al.name)
        out[mod] = (defs, imported, modules)
    return out


def _strip_docstrings(node):
    import ast
    import copy

    node = copy.deepcopy(node)
    for n in ast.walk(node):
        body = getattr(n, "body", None)
        if (
            isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
            and body
            and isinstance(body[0], ast.Expr)
            and isinstance(getattr(body[0], "value", None), ast.Constant)
            and isinstance(body[0].value.value, str)
        ):
            n.body = body[1:] or [ast.Pass()]
    return node


def _plain(value) -> bool:
    if isinstance(value, (bool, int, float, str, type(None))):
        return True
    if isinstance(value, (tuple, list)):
        return all(_plain(v) for v in value)
    if isinstance(value, dict):
        return all(_plain(k) and _plain(v) for k, v in value.items())
    return False


def rules_hash(sources: dict | None = None) -> str:
    """The hash of `rule_parts` (see there)."""
    if sources is None:
        return _installed_rules_hash()
    return _hash_parts(rule_parts(sources))


@functools.lru_cache(maxsize=1)
def _installed_rules_hash() -> str:
    return _hash_parts(rule_parts())


def _hash_parts(parts: list) -> str:
    h = hashlib.sha256()
    for part in parts:
        h.update(part.encode() + b"\0")
    return h.hexdigest()[:16]


def rule_parts(sources: dict | None = None) -> list:
    """What `rules_hash` hashes (sha256, first 16 hex digits): the rules' code only. Starting from `RULE_ROOTS`, every
    top-level definition of `RULE_MODULES` that the rules reach by name (helpers, thresholds,
    the tests of fb_core.analysis.decide), each as `ast.unparse` of its tree with docstrings
    removed, in a fixed order; plain constants a rule imports from elsewhere (e.g. claim 13's
    checkpoints) by value; and the metrics each claim needs (the registry). Comments,
    docstrings, formatting and code no rule reaches leave it unchanged. `sources`: module ->
    source text (default: the installed files), for tests."""
    import ast
    import importlib

    from fb_core.analysis.registry import REGISTRY

    if sources is None:
        sources = {m: Path(importlib.import_module(m).__file__).read_text(encoding="utf-8") for m in RULE_MODULES}
    defs = _rule_definitions(sources)
    seen, todo, parts = set(), [tuple(r.split(":")) for r in RULE_ROOTS], []
    while todo:
        mod, name = todo.pop()
        if (mod, name) in seen:
            continue
        seen.add((mod, name))
        if mod not in defs:  # imported from outside the rule modules: plain data by value
            value = getattr(importlib.import_module(mod), name, None)
            if _plain(value):
                parts.append(f"{mod}:{name}={value!r}")
            continue
        mdefs, imported, modules = defs[mod]
        if name in imported:
            todo.append(imported[name])
            continue
        node = mdefs.get(name)
        if node is None:
            continue
        parts.append(f"{mod}:{name}\n" + ast.unparse(_strip_docstrings(node)))
        for n in ast.walk(node):
            if isinstance(n, ast.Name):
                todo.append((mod, n.id))
            elif isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name) and n.value.id in modules:
                todo.append((modules[n.value.id], n.attr))
    parts += [f"needs {c.number}: {c.needs!r}" for c in REGISTRY.values()]
    return sorted(parts)


def rules_id() -> dict:
    return {"rules_version": RULES_VERSION, "rules_hash": rules_hash()}


VOCABULARY: dict[str, str] = {
    HOLDS: f"the data decide for the claim: every part's {100 * LEVEL:.0f} % interval lies on the claim's side of "
    "its threshold",
    FAILS: f"the data decide against the claim: some part's interval lies on the other side of its threshold "
    f"(Holm's correction over the parts, family level {ALPHA:g})",
    INCONCLUSIVE: "the data cannot decide; the reason is one of: "
    + "; ".join(
        [
            f"{TOO_FEW_SEEDS} (a group has fewer than two seeds, so it has no interval)",
            f"{OVERLAP} (the interval of an effect contains the part's threshold)",
            f"{HOLM_WITHHELD} (a part's interval lies on the against side of its threshold, against at level "
            f"{ALPHA:g} alone, but Holm's correction over the claim's parts does not reject it; its text gives the "
            "number of parts and the seeds per group that would decide it at the level Holm's procedure sets it)",
            f"{AT_BOUND} (every run of both groups at the same bound of the metric, or within its measurement floor "
            "of it: a success rate of 0 in every run, or one success in a group's episodes; a coverage of every cell, "
            "or all but one)",
            f"{TOO_FEW_SETTINGS} (the claim spans several settings and fewer were trained)",
        ]
    ),
    NOT_TESTABLE: "the table has no runs of the kind the claim needs, or no values of a metric it needs",
    VACUOUS: "a check that cannot fail by logic where it was made (claim 3's bound, >= 1 for a stochastic matrix)",
    NOT_YET: "(not a verdict) the profile has the runs but the store does not yet",
}

KIND_TEXT = {
    "greater": "{a} exceeds {b} by at least the threshold",
    "no_gain": "{a} no better than {b} by the threshold",
    "equivalent": "{a} within the threshold of {b}",
}


def _rng(values) -> str:
    v = [x for x in values if x is not None and math.isfinite(x)]
    if not v:
        return "-"
    return f"{min(v):.3g}..{max(v):.3g}" if len(v) > 1 else f"{v[0]:.3g}"


def threshold_text(metric: str, margin: float) -> str:
    return f"ratio {math.exp(margin):.3g} (log {margin:.3g})" if METRICS[metric].log else f"{margin:.3g}"


@dataclass
class Part:
    """One pre-specified comparison: is group a <kind> than group b in `metric`? (kind
    'greater', 'no_gain' or 'equivalent'; the rule is fb_core.analysis.decide). `margin`, the
    smallest effect of interest on the metric's compared scale, defaults to the metric's
    (decide.METRICS); `rows_a` and `rows_b` are the runs."""

    name: str  # "(a)", "(b)" ... as the claim's docstring names them
    what: str  # what the part claims, in words
    metric: str
    kind: str
    a_label: str
    b_label: str
    rows_a: list
    rows_b: list
    margin: float | None = None
    #: the excess-over-random reading (claims.excess_parts): (floor_a, var_a, floor_b, var_b), each
    #: group's own random floor and its sampling variance, subtracted before the decision
    floors: tuple | None = None
    #: an interaction part (claim 16): the second factor's groups (b_hi, b_lo) beside rows_a, rows_b
    #: (a_hi, a_lo); the effect is (a_hi - a_lo) - (b_hi - b_lo) (decide.compare_interaction)
    interaction: tuple | None = None

    def __post_init__(self):
        if self.margin is None:
            self.margin = METRICS[self.metric].sesoi

    def values(self, rows):
        return [
            r.get(self.metric)
            for r in rows
            if isinstance(r.get(self.metric), (int, float)) and math.isfinite(r.get(self.metric))
        ]

    def decide(self, power: bool = True) -> PartResult:
        """The part's statistic and its outcome at level ALPHA before Holm's correction (see
        `combine`), with the seeds per group a decision would need when it is undecided (unless
        power=False: the simulations of the rules skip it)."""
        if self.interaction is not None:
            s = compare_interaction(self.rows_a, self.rows_b, *self.interaction, self.metric)
        else:
            s = compare(self.rows_a, self.rows_b, self.metric)
        if self.floors is not None:
            s = shift_by_floor(s, *self.floors)
        outcome, reason = decide(s, self.kind, self.margin)
        p_for = p_against = math.nan
        if math.isfinite(s["lower"]) and not s["at_bound"]:  # a part at the bound decides nothing
            pf, pa = p_values(self.kind, s["diff"], s["se"], s["df"], self.margin)
            p_for, p_against = float(pf), float(pa)
        need = None
        if power and outcome == UNDECIDED and reason == OVERLAP:
            need = seeds_for_decision(self.kind, s["diff"], s["sd"], self.margin, s["paired"])
        return PartResult(
            part=self.name,
            what=self.what,
            metric=self.metric,
            test=self.kind,
            a=self.a_label,
            b=self.b_label,
            outcome=outcome,
            reason=reason,
            margin=self.margin,
            log_scale=s["log"],
            level=LEVEL,
            p_for=p_for,
            p_against=p_against,
            seeds_needed=need,
            statistic=Statistic.of(s),
            seeds_a=_rng(self.values(self.rows_a)),
            seeds_b=_rng(self.values(self.rows_b)),
        )


def part_text(d: PartResult) -> str:
    """One decided part in words: the groups, the effect and its interval against the
    threshold, the outcome (and, undecided, the seeds a decision would need)."""
    s = d.statistic
    scale = "log " if d.log_scale else ""
    fl, inter = getattr(d, "floors", None), getattr(d, "interaction", None)
    if inter is not None:  # claim 16: two effects of the first factor, each a log ratio of two groups
        text = (
            f"{d.part} {d.what}: {scale}effect {s.mean_a:.3g} ({d.a}, n={s.n_a}) vs {s.mean_b:.3g} ({d.b}, n={s.n_b}); "
        )
    elif fl is not None:  # the excess over random: each mean less its own random floor; the seeds' raw values
        text = (
            f"{d.part} {d.what}: {d.a} {s.mean_a:.3g} over random {fl[0]:.3g} (raw seeds {d.seeds_a}, "
            f"n={s.n_a}) vs {d.b} {s.mean_b:.3g} over random {fl[2]:.3g} (raw seeds {d.seeds_b}, n={s.n_b}); "
        )
    else:
        text = (
            f"{d.part} {d.what}: {d.a} {s.mean_a:.3g} (seeds {d.seeds_a}, n={s.n_a}) vs "
            f"{d.b} {s.mean_b:.3g} (seeds {d.seeds_b}, n={s.n_b}); "
        )
    if s.has_interval:
        how = "paired by seed" if s.paired else "Welch"
        text += (
            f"{scale}difference {s.diff:.3g}, {100 * LEVEL:.0f} % interval [{s.lower:.3g}, {s.upper:.3g}] "
            f"({how}{', error floor binding' if s.floored else ''}), threshold "
            f"{threshold_text(d.metric, d.margin)}: {d.outcome}"
        )
        if d.reason == HOLM_WITHHELD and d.note:  # the note says it: against alone, withheld by Holm
            text += f" ({d.note})"
        else:
            if d.reason:
                text += f" ({d.reason})"
            if d.note:
                text += f" ({d.note})"
        need = d.seeds_needed
        if d.outcome == UNDECIDED and d.reason == HOLM_WITHHELD:
            text += (
                f"; about {need} seeds per group would give an 80 % chance of a decision at the level Holm's "
                "procedure sets it, at this effect and spread"
                if need
                else f"; no number of seeds up to {POWER_MAX_SEEDS} gives an 80 % chance of a decision at the level "
                "Holm's procedure sets it"
            )
        elif d.outcome == UNDECIDED and d.reason == OVERLAP and not d.note:  # not a part an older Holm note held
            text += (
                f"; about {need} seeds per group would give an 80 % chance of a decision at this effect and spread"
                if need
                else "; the effect sits at the threshold: no number of seeds up to 200 gives "
                "an 80 % chance of a decision"
            )
    else:
        text += f"no interval: {d.reason}"
    return text


def combine(parts: list, alpha: float = ALPHA, power: bool = True) -> tuple:
    """Decide every part and combine: (verdict, reason, decided parts). Holds when all parts
    are for; does not hold when Holm's step-down procedure over the parts' against-p-values
    rejects some part at family level alpha; else inconclusive with the reason of every
    undecided part (``undecided_reason``). A part against at level alpha alone that Holm's
    procedure does not reject is undecided with the reason HOLM_WITHHELD (its interval lies on
    the against side: it does not overlap the threshold), a note that says so (``holm_note``)
    and the seeds per group that would decide it at the level it faces (``holm_seeds``). A
    continuous claim is never "vacuous": a part at a metric's bound is "not informative at this
    budget", an undecided part."""
    decided = [p.decide(power) for p in parts]
    pa = np.array([d.p_against if math.isfinite(d.p_against) else 1.0 for d in decided])
    rejected = holm(pa, alpha) if len(pa) else np.zeros(0, dtype=bool)
    out = []
    for i, (d, rej) in enumerate(zip(decided, rejected)):
        if d.outcome == AGAINST and not rej:  # its interval lies on the against side: not an overlap
            note, level = holm_note(pa, i, [x.part for x in decided], alpha)
            need = holm_seeds(d, level) if power else None
            d = replace(d, outcome=UNDECIDED, reason=HOLM_WITHHELD, note=note, seeds_needed=need)
        elif rej:
            d = replace(d, outcome=AGAINST, reason=None)
        out.append(replace(d, text=part_text(d)))
    decided = out
    outs = [d.outcome for d in decided]
    if decided and all(o == FOR for o in outs):
        return HOLDS, None, decided
    if any(o == AGAINST for o in outs):
        return FAILS, None, decided
    return INCONCLUSIVE, undecided_reason(decided), decided


def holm_position(p_against, i: int, alpha: float = ALPHA) -> tuple:
    """Where part i stands in Holm's step-down procedure over the against-p-values `p_against`
    (ordered as ``decide.holm`` orders them): (rank, level, stopped_at), with its rank (1: the
    smallest p-value), the level alpha / (m - rank + 1) its p-value must fall below to be
    rejected at that rank, and the index of the first part earlier in that order the procedure
    did not reject (None where none did: then the part's own p-value is what withholds it)."""
    pa = np.asarray(p_against, dtype=float)
    m = pa.size
    order = np.argsort(pa)
    pos = int(np.flatnonzero(order == i)[0])
    levels = alpha / (m - np.arange(m))
    stop = next((j for j in range(pos) if not pa[order[j]] < levels[j]), None)
    return pos + 1, float(levels[pos]), (None if stop is None else int(order[stop]))


def holm_note(p_against, i: int, names: list, alpha: float = ALPHA) -> tuple:
    """(note, level) of part i, against at level alpha alone but not rejected by Holm's
    correction over the m parts: the note says so, with its p-value, its rank among the m parts
    and the level it faces there (``holm_position``), and names the earlier part at which the
    procedure stopped where one did."""
    m = len(p_against)
    rank, level, stop = holm_position(p_against, i, alpha)
    note = (
        f"against at level {alpha:g} alone (p = {float(p_against[i]):.3g}), withheld by Holm's correction over "
        f"{m} parts: at rank {rank} of {m} its p-value must fall below {alpha:g}/{m - rank + 1} = {level:.3g}"
    )
    if stop is not None:
        note += f", and the procedure stopped before it, at part {names[stop]}"
    return note, level


def holm_seeds(d: PartResult, level: float) -> int | None:
    """The seeds per group that would decide a part Holm's correction withheld: the fewest with
    an 80 % chance of a decision (decide.seeds_for_decision) at the one-sided `level` it faces in
    Holm's order (``holm_position``) instead of alpha, at its observed effect and per-seed spread
    (the true effect taken to be the observed one; at an effect on the against side that
    decision is against). None: more than POWER_MAX_SEEDS, or no spread to compute it from."""
    s = d.statistic
    return seeds_for_decision(d.test, s.diff, s.sd, d.margin, s.paired, alpha=level)


def undecided_reason(decided: list) -> str:
    """The reason of an inconclusive claim: the one reason its undecided parts share, or each
    reason with the parts it holds for ("intervals overlap on (1); not informative at this
    budget (...) on (2), (3)"), in the order too few seeds, not informative, intervals overlap,
    withheld by Holm's correction."""
    by = {}
    for d in decided:
        if d.outcome == UNDECIDED:
            by.setdefault(d.reason or OVERLAP, []).append(d.part)
    order = [r for r in (TOO_FEW_SEEDS, AT_BOUND, OVERLAP, HOLM_WITHHELD) if r in by] + [
        r for r in by if r not in REASONS
    ]
    if len(order) == 1:
        return order[0]
    return "; ".join(f"{r} on {', '.join(by[r])}" for r in order) if order else OVERLAP


def scope_text(decided: list, absent: list) -> str | None:
    """The scope of a claim judged on some of its designed parts: "on (a); (b), (c) not in this
    table" (None when every designed part is in the table). `absent`: (name, what) pairs."""
    if not absent:
        return None
    return f"on {', '.join(d.part for d in decided)}; {', '.join(name for name, _ in absent)} not in this table"


def failed_parts(decided: list) -> str:
    bad = [d.part for d in decided if d.outcome == AGAINST]
    open_ = [d.part for d in decided if d.outcome == UNDECIDED]
    bits = []
    if bad:
        bits.append("decided against: " + ", ".join(bad))
    if open_:
        bits.append("undecided: " + ", ".join(open_))
    return "; ".join(bits)
