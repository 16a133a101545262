"""The verdict objects: one schema for every claim's result, and one JSON form of it.

Every rule of claims 1-13 (fb_core.analysis.claims_discrete, fb_core.analysis.claims) returns a
``Verdict``; a statistical claim's parts are ``PartResult`` objects, each with the ``Statistic``
of its comparison (fb_core.analysis.decide.compare) and, on the continuous claims, the
``Budget`` the verdict was reached at. The CLI (``claims --json``), the claims page, the Paper /
Here lines, the scorecard and the golden file (results/verdicts.json) all read these objects;
``to_json`` is the one JSON form (strict JSON: NaN and infinities as null) and ``from_json``
reads it back, so that ``Verdict.from_json(v.to_json()) == v`` for a verdict without NaN.

The golden file keeps ``Verdict.record()``: the same keys, a subset of them (the verdict, its
reason, the budget in words and each part's outcome with its deciding numbers at 6 significant
digits), so that a change of the rules shows as a short diff in review.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

#: The version of this schema (stored with ``claims --json`` and the golden file).
SCHEMA_VERSION = 1


def _json(x):
    """A JSON-ready copy: NaN and infinities as None, tuples as lists, numpy scalars as floats."""
    if isinstance(x, dict):
        return {str(k): _json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json(v) for v in x]
    if isinstance(x, bool) or x is None or isinstance(x, (str, int)):
        return x
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    return v if math.isfinite(v) else None


def _num(x) -> float:
    """A JSON number read back: null -> NaN."""
    return math.nan if x is None else float(x)


def _round(x, digits: int = 6):
    if isinstance(x, float):
        return None if not math.isfinite(x) else float(f"{x:.{digits}g}")
    return x


@dataclass(frozen=True)
class Statistic:
    """The comparison of two groups of runs in one metric (decide.compare): group sizes and
    means on the raw scale; the difference, its standard error, degrees of freedom, t and the
    interval on the compared scale (log for the metrics compared as ratios)."""

    n_a: int  # seeds with a finite value in group a
    n_b: int
    mean_a: float  # raw scale
    mean_b: float
    diff: float  # mean_a - mean_b on the compared scale (NaN: a group is empty)
    se: float
    df: float  # Welch-Satterthwaite (or n - 1 paired by seed)
    t: float
    lower: float  # the two-sided interval at decide.LEVEL (NaN: fewer than two seeds in a group)
    upper: float
    paired: bool  # paired by seed (both groups have the same seeds)
    floored: bool  # the metric's error floor set the standard error
    at_bound: bool  # every run of both groups at a bound of the metric (within its floor)
    sd: float  # per-seed spread of the effect (the power calculation's input)

    @classmethod
    def of(cls, s: dict) -> "Statistic":
        """From decide.compare's dict (its other keys are intermediate)."""
        return cls(**{f.name: s[f.name] for f in fields(cls)})

    @property
    def has_interval(self) -> bool:
        return self.lower is not None and math.isfinite(self.lower)

    def to_json(self) -> dict:
        return _json({f.name: getattr(self, f.name) for f in fields(self)})

    @classmethod
    def from_json(cls, d: dict) -> "Statistic":
        ints, bools = ("n_a", "n_b"), ("paired", "floored", "at_bound")
        return cls(
            **{
                k: (int(d[k]) if k in ints else bool(d[k]) if k in bools else _num(d[k]))
                for k in (f.name for f in fields(cls))
            }
        )


@dataclass(frozen=True)
class PartResult:
    """One decided part of a claim: is group a <test> than group b in `metric`?"""

    part: str  # "(a)", "(1)" ... as the claim's rule names it
    what: str  # what the part claims, in words
    metric: str  # a column of the decision table (decide.METRICS)
    test: str  # 'greater', 'no_gain' or 'equivalent'
    a: str  # the groups' labels ("k=10")
    b: str
    outcome: str  # decide.FOR, AGAINST or UNDECIDED (after Holm's correction over the claim's parts)
    reason: str | None  # why it is undecided (verdicts.REASONS), else None
    margin: float  # the smallest effect of interest on the compared scale
    log_scale: bool  # compared as a ratio (log difference)
    level: float  # the interval's coverage
    p_for: float  # one-sided p-values of the two decisions (NaN: no interval)
    p_against: float
    seeds_needed: int | None  # seeds per group a decision would need (undecided: intervals overlap, or
    # withheld by Holm's correction, at the level Holm's procedure sets the part: verdicts.holm_seeds)
    statistic: Statistic
    seeds_a: str  # the group's range of values in words ("0.41..0.62")
    seeds_b: str
    note: str | None = None  # e.g. against at level alpha alone, withheld by Holm's correction (verdicts.holm_note)
    text: str = ""  # the part in words (verdicts.part_text)
    group_a: dict | None = None  # the training point a group shares (env, obs, k, gamma, d, steps), if one
    group_b: dict | None = None
    #: an interaction part (claim 16: verdicts.Part.interaction): the training points of the second
    #: factor's two groups (b_hi, b_lo), each as group_a (None where a group spans several); group_a and
    #: group_b are then a_hi and a_lo. None: a comparison of two groups
    interaction: tuple | None = None
    #: the excess-over-random reading's floors (verdicts.Part.floors: floor_a, var_a, floor_b, var_b,
    #: each group's random floor and its sampling variance, subtracted before the decision); None on
    #: the raw reading and on a part no floor applies to
    floors: tuple | None = None

    def to_json(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["statistic"] = self.statistic.to_json()
        return _json(out)

    @classmethod
    def from_json(cls, d: dict) -> "PartResult":
        kw = {f.name: d.get(f.name, f.default) for f in fields(cls)}
        kw["statistic"] = Statistic.from_json(d["statistic"])
        for k in ("margin", "level", "p_for", "p_against"):
            kw[k] = _num(kw[k])
        # JSON written before these fields existed lacks them (None); lists read back as tuples
        kw["interaction"] = tuple(kw["interaction"]) if kw.get("interaction") is not None else None
        kw["floors"] = tuple(_num(x) for x in kw["floors"]) if kw.get("floors") is not None else None
        return cls(**kw)


def updates_text(n, short: bool = False) -> str:
    """An updates count as every page and verdict writes it (the one formatter, issue 43):
    "45,000"; short=True writes counts of 1e5 and more as a power of ten ("1e6"), for tables."""
    n = int(n)
    return f"{n:.0e}".replace("e+0", "e") if short and n >= 1e5 else f"{n:,}"


@dataclass(frozen=True)
class Budget:
    """What a continuous verdict was reached at: the updates per run of its runs against the
    paper's, the seeds of each group against the paper's, and the base environment steps by k."""

    updates: tuple = ()  # the updates per run of the runs judged (sorted)
    paper_updates: int = 0
    paper_seeds: int = 0
    updates_by_group: dict = field(default_factory=dict)  # group label -> its updates per run
    base_env_steps: dict = field(default_factory=dict)  # str(k) -> mean base environment steps of a run
    seeds: dict = field(default_factory=dict)  # group label -> seeds with a value
    statistic: str = ""  # the test, in words
    level: float = math.nan

    def to_json(self) -> dict:
        return _json({f.name: getattr(self, f.name) for f in fields(self)})

    @classmethod
    def from_json(cls, d: dict | None) -> "Budget | None":
        if d is None:
            return None
        kw = {f.name: d[f.name] for f in fields(cls) if f.name in d}
        kw["updates"] = tuple(int(u) for u in kw.get("updates", ()))
        kw["updates_by_group"] = {k: [int(u) for u in v] for k, v in kw.get("updates_by_group", {}).items()}
        kw["level"] = _num(kw.get("level"))
        return cls(**kw)


@dataclass(frozen=True)
class Verdict:
    """A claim's verdict: verdicts.VERDICTS or NOT_YET, with its reason, the evidence in words,
    its statistical parts (the continuous claims), the budget it was reached at and, for the
    discrete claims' exact computations, their checks by name."""

    claim: int  # 1-13
    verdict: str  # holds, does not hold, inconclusive, not testable, vacuous, not yet reproduced
    reason: str | None  # an inconclusive verdict's reason; a holds judged on some parts: on which
    evidence: str  # every part in words, budget first
    parts: tuple = ()  # PartResult, in the rule's order (continuous claims)
    budget: Budget | None = None  # None: an exact computation (claims 1-3)
    budget_text: str = ""  # the budget in words (claims.budget_text)
    absent_parts: tuple = ()  # designed parts the table has no runs for
    cap: str | None = None  # why a holds of every part is only inconclusive (claim 10)
    checks: dict = field(default_factory=dict)  # claims 1-3: their exact checks (series, parts, decay rates ...)
    #: the claim's other readings (issue 38), name -> {"verdict", "reason", "parts": [part records]}: each map's
    #: own verdict ("map four-rooms"), the excess over the random floor ("excess over random"), claim 13's
    #: second design ("equal base steps, path metric"); the verdict above is the rule's combination of them
    readings: dict = field(default_factory=dict)
    within_floor: tuple = ()  # return groups whose interval over seeds reaches their k's random floor
    #: the slice the claim read, in words, and why (issue 40: a profile's defaults, or with no profile
    #: column the d it chose on its own rows: claims.claim_slice)
    slice: str = ""

    def with_evidence(self, evidence: str) -> "Verdict":
        return replace(self, evidence=evidence)

    def to_json(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["parts"] = [p.to_json() for p in self.parts]
        out["budget"] = self.budget.to_json() if self.budget is not None else None
        out["readings"] = {
            name: {**{k: v for k, v in r.items() if k != "parts"}, "parts": [p.to_json() for p in r.get("parts", ())]}
            for name, r in self.readings.items()
        }
        return {"schema": SCHEMA_VERSION, **_json(out)}

    @classmethod
    def from_json(cls, d: dict) -> "Verdict":
        if d.get("schema", SCHEMA_VERSION) != SCHEMA_VERSION:
            raise ValueError(f"unknown verdict schema {d.get('schema')!r}: this code reads version {SCHEMA_VERSION}")
        kw = {f.name: d.get(f.name, f.default) for f in fields(cls) if f.name in d}
        kw["parts"] = tuple(PartResult.from_json(p) for p in d.get("parts") or [])
        kw["readings"] = {
            name: {**r, "parts": tuple(PartResult.from_json(p) for p in r.get("parts") or [])}
            for name, r in (d.get("readings") or {}).items()
        }
        kw["budget"] = Budget.from_json(d.get("budget"))
        kw["absent_parts"] = tuple(d.get("absent_parts") or ())
        kw["within_floor"] = tuple(d.get("within_floor") or ())
        return cls(**kw)

    def record(self) -> dict:
        """The golden file's subset of ``to_json``: the verdict, its reason, the budget in words
        and every part's outcome with its deciding numbers (6 significant digits)."""
        out = {
            "claim": self.claim,
            "verdict": self.verdict,
            "reason": self.reason,
            "budget": self.budget_text,
            "parts": [part_record(p) for p in self.parts],
        }
        if self.readings:
            out["readings"] = {
                name: {
                    "verdict": r["verdict"],
                    "reason": r["reason"],
                    "parts": [part_record(p) for p in r.get("parts", ())],
                }
                for name, r in sorted(self.readings.items())
            }
        if self.within_floor:
            out["within_floor"] = list(self.within_floor)
        return out


def part_record(p: "PartResult") -> dict:
    """A part in the golden file: its outcome and deciding numbers (6 significant digits)."""
    return {
        "part": p.part,
        "what": p.what,
        "outcome": p.outcome,
        "reason": p.reason,
        **{k: _round(getattr(p.statistic, k)) for k in ("n_a", "n_b", "diff", "lower", "upper")},
    }


def verdicts_json(verdicts) -> list[dict]:
    """The JSON form of a list of verdicts (``claims --json``)."""
    return [v.to_json() for v in verdicts]
