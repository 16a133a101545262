"""The verdict vocabulary of the claims, defined once, and the machinery that turns
pre-specified comparisons into a verdict (used by fb_core.analysis.claims and
fb_core.analysis.claims_discrete).

Vocabulary (``VOCABULARY`` holds the definitions the claims page prints):

- **holds**: the data decide for the claim at the stated level (every part of it).
- **does not hold**: the data decide against the claim (some part of it) at the stated level.
- **inconclusive**: neither, with the reason: *too few seeds* (a group has fewer than two
  seeds, so no interval exists), *intervals overlap* (the interval of a difference contains
  both the claim's effect and its absence), *budget below what the effect needs* (the
  claim is one the paper ties to long training and the runs have fewer updates than the
  paper's: only a decision for the claim is reported as such, a decision against or no
  decision is "inconclusive at this budget"), or *too few settings* (the claim is about
  several settings and fewer were trained).
- **not testable**: the profile has no runs of the kind the claim needs (the evidence says which).
- **vacuous**: a bound that holds but cannot fail where it was checked (e.g. a bound on an
  eigenvalue modulus that is >= 1 for a stochastic matrix).
- *not yet reproduced* is not a verdict: the profile has the runs but the store does not (yet).

A claim is a conjunction of parts; each part is one pre-specified comparison of two groups of
runs (``Part``). The claim holds when every part is decided for it at level ALPHA; by the
intersection-union principle (Berger 1982) this conjunction test has level ALPHA without a
multiplicity correction. It does not hold when some part is decided against it at level
ALPHA / m (Bonferroni over the m parts, so that a claim with more parts is not more likely
to be rejected by chance). Otherwise it is inconclusive.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from fb_core.analysis.stats import (AGAINST, ALPHA, FOR, OVERLAP, TOO_FEW_SEEDS, UNDECIDED, equivalence, no_gain,
                                    superiority, welch)

HOLDS, FAILS, INCONCLUSIVE, NOT_TESTABLE, VACUOUS = "holds", "does not hold", "inconclusive", "not testable", "vacuous"
NOT_YET = "not yet reproduced"
VERDICTS = (HOLDS, FAILS, INCONCLUSIVE, NOT_TESTABLE, VACUOUS)
BUDGET, TOO_FEW_SETTINGS = "budget below what the effect needs", "too few settings"
REASONS = (TOO_FEW_SEEDS, OVERLAP, BUDGET, TOO_FEW_SETTINGS)

VOCABULARY: dict[str, str] = {
    HOLDS: f"the data decide for the claim: every part of it passes a one-sided test at level {ALPHA:g}",
    FAILS: f"the data decide against the claim: some part of it is rejected at level {ALPHA:g} / (number of parts)",
    INCONCLUSIVE: "the data cannot decide; the reason is one of: " + "; ".join([
        f"{TOO_FEW_SEEDS} (a group has fewer than two seeds, so it has no interval)",
        f"{OVERLAP} (the interval of a difference contains both the effect and its absence)",
        f"{BUDGET} (the paper ties the effect to long training and the runs are shorter than its: "
        "only a decision for the claim counts)",
        f"{TOO_FEW_SETTINGS} (the claim spans several settings and fewer were trained)"]),
    NOT_TESTABLE: "the profile has no runs of the kind the claim needs",
    VACUOUS: "a bound that holds but cannot fail where it was checked",
    NOT_YET: "(not a verdict) the profile has the runs but the store does not yet",
}

#: The tests the parts use (stats.superiority, stats.no_gain, stats.equivalence).
KINDS = {"greater": superiority, "no_gain": no_gain, "equivalent": equivalence}
KIND_TEXT = {"greater": "{a} > {b}", "no_gain": "{a} no better than {b}", "equivalent": "{a} equivalent to {b}"}


def _rng(values) -> str:
    v = [x for x in values if x is not None and math.isfinite(x)]
    if not v:
        return "-"
    return f"{min(v):.3g}..{max(v):.3g}" if len(v) > 1 else f"{v[0]:.3g}"


@dataclass
class Part:
    """One pre-specified comparison: is group a <kind> than group b in `metric`? (kind
    'greater', 'no_gain' or 'equivalent'; see fb_core.analysis.stats). `margin` is on the
    metric's scale (of its logarithm with log=True); `rows_a` and `rows_b` are the runs."""

    name: str  # "(a)", "(b)" ... as the claim's docstring names them
    what: str  # what the part claims, in words
    metric: str
    kind: str
    a_label: str
    b_label: str
    rows_a: list
    rows_b: list
    margin: float = 0.0
    log: bool = False
    episodes: dict = field(default_factory=dict)  # label -> Wilson interval (success-like metrics)

    def values(self, rows):
        return [r.get(self.metric) for r in rows if isinstance(r.get(self.metric), (int, float))
                and math.isfinite(r.get(self.metric))]

    def decide(self, alpha_for: float, alpha_against: float) -> dict:
        a, b = self.values(self.rows_a), self.values(self.rows_b)
        w = welch(a, b, self.log, alpha_for)
        outcome, reason = KINDS[self.kind](w, self.margin)
        if outcome == FOR or alpha_against == alpha_for:
            wa = w
            out2 = outcome
        else:
            wa = welch(a, b, self.log, alpha_against)
            out2, _ = KINDS[self.kind](wa, self.margin)
        note = ""
        if outcome != FOR:
            if outcome == AGAINST and out2 != AGAINST:
                note = f"; against at level {alpha_for:g} but not at {alpha_against:.2g} (Bonferroni over the parts)"
            outcome, reason = (AGAINST, None) if out2 == AGAINST else (UNDECIDED, reason or (
                TOO_FEW_SEEDS if min(w["n_a"], w["n_b"]) < 2 else OVERLAP))
        scale = "log " if self.log else ""
        text = (f"{self.name} {self.what}: {self.a_label} {w['mean_a']:.3g} (seeds {_rng(a)}, n={w['n_a']}) vs "
                f"{self.b_label} {w['mean_b']:.3g} (seeds {_rng(b)}, n={w['n_b']}); ")
        if math.isfinite(w["lower"]):
            text += (f"{scale}difference {w['diff']:.3g}, {100 * (1 - 2 * alpha_for):.0f} % interval "
                     f"[{w['lower']:.3g}, {w['upper']:.3g}]"
                     + (f" (margin {self.margin:.3g})" if self.kind != "greater" or self.margin else "")
                     + f", Welch t {w['t']:.3g}, df {w['df']:.2g}: {outcome}" + (f" ({reason}{note})" if reason else ""))
        else:
            text += f"no interval: {reason}"
        return {"part": self.name, "what": self.what, "metric": self.metric, "test": self.kind,
                "a": self.a_label, "b": self.b_label, "outcome": outcome, "reason": reason,
                "margin": self.margin, "log_scale": self.log,
                "statistic": {k: w[k] for k in ("n_a", "n_b", "mean_a", "mean_b", "diff", "se", "df", "t",
                                                "p_greater", "p_less", "lower", "upper")},
                "alpha_for": alpha_for, "alpha_against": alpha_against, "text": text}


def combine(parts: list, alpha: float = ALPHA) -> tuple:
    """Decide every part (for at alpha, against at alpha / m) and combine: (verdict, reason,
    decided parts). Holds when all parts are FOR; does not hold when some part is AGAINST;
    else inconclusive with the reason of the first undecided part (too few seeds first)."""
    m = max(len(parts), 1)
    decided = [p.decide(alpha, alpha / m) for p in parts]
    outs = [d["outcome"] for d in decided]
    if all(o == FOR for o in outs):
        return HOLDS, None, decided
    if any(o == AGAINST for o in outs):
        return FAILS, None, decided
    reasons = [d["reason"] for d in decided if d["outcome"] == UNDECIDED]
    return INCONCLUSIVE, (TOO_FEW_SEEDS if TOO_FEW_SEEDS in reasons else OVERLAP), decided


def failed_parts(decided: list) -> str:
    bad = [d["part"] for d in decided if d["outcome"] == AGAINST]
    open_ = [d["part"] for d in decided if d["outcome"] == UNDECIDED]
    bits = []
    if bad:
        bits.append("decided against: " + ", ".join(bad))
    if open_:
        bits.append("undecided: " + ", ".join(open_))
    return "; ".join(bits)
