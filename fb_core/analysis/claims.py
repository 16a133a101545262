"""Verdicts on the continuous claims (4 to 13 of shared/reference/figures.md), computed from
a per-run results table, never typed by hand. ``continuous_claims(store, profile)`` reads the
table from the run store; ``judge_results(rows)`` judges any table of the same columns (e.g.
runs of another FB implementation, ``python cli.py claims --results FILE.csv``).

Each claim returns ``{claim, verdict, reason, evidence, parts, budget}``: the verdict from the
vocabulary of fb_core.analysis.verdicts, the reason of an "inconclusive", the evidence as
text, every part's decision with its statistic, and the budget as data. The rule of each claim
is the docstring of its function, written before the numbers were looked at: which groups are
compared (pre-specified: never the best of several), by which test, and with what margin.

Statistics (fb_core.analysis.stats, where the choice of Welch's t for 2-5 seeds is argued):
every part compares two groups of seeds by Welch's t at level ALPHA (one-sided), on the raw
metric or on its logarithm (Bellman errors, stable ranks: positive and varying over orders of
magnitude, so "raises" means a ratio). Margins, each with its reason:

- RETURN_MARGIN = 0.10 for returns (= success rates here: reward 1 at the goal, the episode
  ends there). With the trainer's eval_episodes = 50 evaluation episodes, one run's
  success rate has a binomial standard error up to sqrt(0.25 / 50) = 0.07; a gain below 0.1
  is within about 1.4 of them, too small for a claim about "improves" or "poor". A directional
  claim (a > b) is decided against when the upper bound of the gain is below the margin.
- COVERAGE_MARGIN = 0.10 for coverage (the share of free cells visited): "not much affected"
  means two k differ by less than a tenth of the maze, about the share of one of Large-Maze's
  corridors; a difference a reader sees in fig:coverage's scatter.
- BELLMAN_LOG_MARGIN = log(1.25) for "does not raise the Bellman error": a rise of less than
  25 %; the paper's Bellman figures show effects of several-fold, so a rise under a quarter is
  "no rise" at the scale it draws.
- HORIZON_TOLERANCE = 0.10: two (gamma, k) points "share an effective horizon" when
  1 / (1 - gamma^(1/k)) agrees within 10 %; the paper plots return against the horizon on a
  log scale, where 10 % is a small step.

Budget: each verdict carries ``budget`` = {updates, paper_updates, base_env_steps (mean per k
of the runs used), seeds (per group), statistic, alpha}. Claims the paper ties to long
training (LONG_TRAINING: 6, 8, 10, 13) are "inconclusive (budget below what the effect needs)"
unless the data decide for them, when the runs have fewer updates than the paper's (a decision
against, or overlapping intervals; "too few seeds" and "too few settings" are kept, being the
more basic obstacle).

Definitions: "return" is the summary's ``episodic_return`` on the trainer's evaluation
episodes; the default slice is the profile's ``figure_defaults`` (Four-Rooms, state inputs,
nominal gamma 0.95, the profile's d); "seeds" are the runs of one group.
"""

from __future__ import annotations

import math
from typing import Callable

from fb_core.analysis.stats import ALPHA, OVERLAP, mean_ci, success_ci
from fb_core.analysis.tables import effective_horizon, missing_runs, runs_table
from fb_core.analysis.verdicts import (BUDGET, FAILS, HOLDS, INCONCLUSIVE, NOT_TESTABLE, NOT_YET, TOO_FEW_SETTINGS,
                                       Part, combine, failed_parts)
from fb_core.experiments.backend import DEFAULT_BACKEND, Backend
from fb_core.experiments.profiles import FULL, Profile, get_profile
from fb_core.experiments.store import RunStore

RETURN_MARGIN = 0.10
COVERAGE_MARGIN = 0.10
BELLMAN_LOG_MARGIN = math.log(1.25)
HORIZON_TOLERANCE = 0.10
REGION = (5, 10)  # claim 10: "around 5 to 10" is the closed interval [5, 10] of k
MIN_SLICES = 2  # claim 10: "across moderate gamma and d" needs at least two (gamma, d) slices
LONG_TRAINING = (6, 8, 10, 13)  # the claims whose effect the paper ties to long training
STATISTIC = (f"Welch t, one-sided at level {ALPHA:g} per part ({100 * (1 - 2 * ALPHA):.0f} % two-sided interval of "
             "each difference); a part against the claim at level alpha / (number of parts)")


def paper_updates() -> int:
    """Gradient updates per run of the paper (the full profile's resolved configuration)."""
    from fb_core.train.config import make_config

    return int(make_config(FULL.train_profile).steps)


def _sel(rows, **eq):
    out = []
    for r in rows:
        if all((r.get(k) is not None and math.isclose(float(r[k]), float(v), rel_tol=1e-9)) if isinstance(v, float)
               else r.get(k) == v for k, v in eq.items()):
            out.append(r)
    return out


def _ks(rows) -> list:
    return sorted({r["k"] for r in rows})


class Ctx:
    """The rows of a results table and the defaults they are judged at."""

    def __init__(self, rows: list, defaults: dict, name: str = "results"):
        self.rows, self.fd, self.name = rows, dict(defaults), name
        self.state = [r for r in rows if r["env"] == self.fd["env"] and r["obs"] == "state"]
        self.default = _sel(self.state, gamma=float(self.fd["gamma"]), d=self.fd["d"])
        self.paper_updates = paper_updates()

    def slices(self) -> dict:
        """(gamma, d) -> rows on the default env with state inputs."""
        out = {}
        for r in self.state:
            out.setdefault((r["gamma"], r["d"]), []).append(r)
        return out

    def below_budget(self, rows) -> bool:
        return bool(rows) and max(r["steps"] for r in rows) < self.paper_updates

    def budget(self, parts: list) -> dict:
        used = {}
        for p in parts:
            for r in [*p.rows_a, *p.rows_b]:
                used[id(r)] = r
        used = list(used.values())
        steps = {}
        for r in used:
            if r.get("env_steps") is not None:
                steps.setdefault(r["k"], []).append(r["env_steps"])
        seeds = {}
        for p in parts:
            seeds[p.a_label] = len(p.values(p.rows_a))
            seeds[p.b_label] = len(p.values(p.rows_b))
        return {"updates": sorted({r["steps"] for r in used}), "paper_updates": self.paper_updates,
                "base_env_steps": {str(k): float(sum(v) / len(v)) for k, v in sorted(steps.items())},
                "seeds": seeds, "statistic": STATISTIC, "alpha": ALPHA}


def _lab(**kv) -> str:
    return ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in kv.items())


def _result(n, c: Ctx, parts: list, extra: str = "", verdict=None, reason=None) -> dict:
    """Combine the parts into the claim's verdict, apply the budget rule, write the evidence."""
    if verdict is None:
        verdict, reason, decided = combine(parts)
    else:
        decided = [p.decide(ALPHA, ALPHA / max(len(parts), 1)) for p in parts]
    budget = c.budget(parts)
    used = [r for p in parts for r in (*p.rows_a, *p.rows_b)]
    if n in LONG_TRAINING and (verdict == FAILS or reason == OVERLAP) and c.below_budget(used):
        if verdict == FAILS:
            extra = (extra + "; " if extra else "") + "the data go against the claim, but at fewer updates than the paper's"
        verdict, reason = INCONCLUSIVE, BUDGET
    which = failed_parts(decided) if verdict != HOLDS else ""
    upd = "/".join(f"{u:g}" for u in budget["updates"])
    head = f"{upd} updates per run (paper {budget['paper_updates']:.0e})"
    ev = "; ".join([*(d["text"] for d in decided), *( [extra] if extra else [])])
    if which:
        ev += f" [{which}]"
    return {"claim": n, "verdict": verdict, "reason": reason, "evidence": f"{head}: {ev}", "parts": decided,
            "budget": budget}


def _untestable(n, why, c: Ctx | None = None) -> dict:
    return {"claim": n, "verdict": NOT_TESTABLE, "reason": None, "evidence": why, "parts": [],
            "budget": {"updates": [], "paper_updates": c.paper_updates if c else paper_updates(),
                       "base_env_steps": {}, "seeds": {}, "statistic": STATISTIC, "alpha": ALPHA}}


def _return_part(name, what, la, ra, lb, rb, kind="greater", margin=RETURN_MARGIN) -> Part:
    return Part(name, what, "episodic_return", kind, la, lb, ra, rb, margin)


def claim4(c: Ctx) -> dict:
    """Holds when, on the default slice, (a) the stable rank and (b) the normalised spectral
    entropy of F B^T are lower at the paper's default k (10) than at k = 1, and (c) at k = 1
    and the default d the stable rank is lower at the high gamma (0.999) than at the default
    gamma; (c) is dropped where no high-gamma run at k = 1 exists. Stable ranks are compared
    as ratios (log scale); no margin: "lowers" is decided against by a significant rise."""
    k0, g_hi = c.fd["k"], float(c.fd["high_gamma"])
    k1, kd = _sel(c.default, k=1), _sel(c.default, k=k0)
    if not k1 or not kd:
        return _untestable(4, f"the default slice lacks k = 1 or k = {k0}", c)
    parts = [Part("(a)", "stable rank falls with k", "stable_rank", "greater", "k=1", f"k={k0}", k1, kd, 0.0, True),
             Part("(b)", "spectral entropy falls with k", "spectral_entropy", "greater", "k=1", f"k={k0}", k1, kd)]
    hi = _sel(c.state, k=1, d=c.fd["d"], gamma=g_hi)
    if hi:
        parts.append(Part("(c)", "stable rank falls with gamma at k=1", "stable_rank", "greater",
                          f"gamma={c.fd['gamma']:g}", f"gamma={g_hi:g}", k1, hi, 0.0, True))
    return _result(4, c, parts)


def claim5(c: Ctx) -> dict:
    """Pre-specified: (a) on the default slice, return at the paper's default k (10) is greater
    than at k = 1; (b) "k = 1 is poor regardless of d and gamma": for every other (gamma, d)
    with k = 1 runs, return at k = 1 there is below return at k = 10 on the default slice.
    Directional parts are decided against when the gain's upper bound is below RETURN_MARGIN."""
    k0 = c.fd["k"]
    base, k1 = _sel(c.default, k=k0), _sel(c.default, k=1)
    if not base or not k1:
        return _untestable(5, f"the default slice lacks k = 1 or k = {k0}", c)
    parts = [_return_part("(a)", "k > 1 improves return", f"k={k0}", base, "k=1", k1)]
    letter = ord("b")
    for (g, d), rows in sorted(c.slices().items()):
        if math.isclose(g, float(c.fd["gamma"])) and d == c.fd["d"]:
            continue
        r1 = _sel(rows, k=1)
        if r1:
            parts.append(_return_part(f"({chr(letter)})", f"k=1 poor at gamma {g:g}, d {d}", f"k={k0} default", base,
                                      f"k=1 gamma={g:g} d={d}", r1))
            letter += 1
    extra = ""
    if any(r.get("random_success_rate") is not None for r in c.default):
        eps = c.default[0].get("eval_episodes")
        bits = []
        for k in _ks(c.default):
            rows = _sel(c.default, k=k)
            s = [r.get("success_rate") for r in rows]
            rnd = [r.get("random_success_rate") for r in rows]
            if eps:
                a, b = success_ci(s, int(eps)), success_ci(rnd, int(eps))
                bits.append(f"k={k}: {a['mean']:.2f} [{a['ci_low']:.2f}, {a['ci_high']:.2f}] vs random "
                            f"{b['mean']:.2f} [{b['ci_low']:.2f}, {b['ci_high']:.2f}]")
        if bits:
            extra = ("default slice success rate (Wilson 95 % over the pooled evaluation episodes) against random "
                     "actions held k steps: " + ", ".join(bits))
    return _result(5, c, parts, extra)


def claim6(c: Ctx) -> dict:
    """Pre-specified: on the default slice, return at the paper's default k (10) is greater
    than at the largest k trained, which must be at least 50 (the paper's "k = 50"); decided
    against when the gain's upper bound is below RETURN_MARGIN. Tied to long training."""
    k0 = c.fd["k"]
    ks = _ks(c.default)
    if not ks or max(ks) < 50 or k0 not in ks:
        return _untestable(6, f"the default slice lacks k = {k0} or a k >= 50", c)
    kmax = max(ks)
    return _result(6, c, [_return_part("(a)", f"return degrades past the optimum at k={kmax}", f"k={k0}",
                                       _sel(c.default, k=k0), f"k={kmax}", _sel(c.default, k=kmax))])


def claim7(c: Ctx) -> dict:
    """At k = 1 and the default gamma, smallest d trained against the largest: (a) "no gain":
    return at the largest d is no better than at the smallest (upper bound of the gain below
    RETURN_MARGIN; decided against by a significant gain), and (b) the absolute Bellman error
    is higher at the largest d (a ratio: log scale, no margin)."""
    rows = _sel(c.state, k=1, gamma=float(c.fd["gamma"]))
    ds = sorted({r["d"] for r in rows})
    if len(ds) < 2:
        return _untestable(7, "fewer than two d at k = 1", c)
    lo, hi = _sel(rows, d=ds[0]), _sel(rows, d=ds[-1])
    parts = [_return_part("(a)", "larger d brings no gain", f"d={ds[-1]}", hi, f"d={ds[0]}", lo, "no_gain"),
             Part("(b)", "larger d raises the Bellman error", "bellman_error", "greater", f"d={ds[-1]}", f"d={ds[0]}",
                  hi, lo, 0.0, True)]
    note = "" if ds[-1] >= 400 else f"d up to {ds[-1]} only (the paper goes to 400)"
    return _result(7, c, parts, note)


def claim8(c: Ctx) -> dict:
    """At the default d: (a) return at the paper's default k (10) is lower at gamma = 0.999
    than at the default gamma (pre-specified at k = 10, where the default gamma learns; at
    k = 1 both are poor by claim 5); at k = 1, (b) the absolute Bellman error is higher at
    0.999 and (c) the normalised one lower (ratios, log scale). Tied to long training."""
    hg, g0, d, k0 = float(c.fd["high_gamma"]), float(c.fd["gamma"]), c.fd["d"], c.fd["k"]
    a_hi, a_lo = _sel(c.state, k=k0, gamma=hg, d=d), _sel(c.state, k=k0, gamma=g0, d=d)
    b_hi, b_lo = _sel(c.state, k=1, gamma=hg, d=d), _sel(c.state, k=1, gamma=g0, d=d)
    if not (a_hi and a_lo and b_hi and b_lo):
        return _untestable(8, f"no gamma {hg:g} runs at k = {k0} and k = 1 beside default-gamma runs", c)
    parts = [_return_part("(a)", f"gamma {hg:g} gives poor return", f"k={k0} gamma={g0:g}", a_lo,
                          f"k={k0} gamma={hg:g}", a_hi),
             Part("(b)", "Bellman error grows with gamma", "bellman_error", "greater", f"k=1 gamma={hg:g}",
                  f"k=1 gamma={g0:g}", b_hi, b_lo, 0.0, True),
             Part("(c)", "normalised Bellman error falls with gamma", "normalized_bellman_error", "greater",
                  f"k=1 gamma={g0:g}", f"k=1 gamma={hg:g}", b_lo, b_hi, 0.0, True)]
    return _result(8, c, parts)


def claim9(c: Ctx) -> dict:
    """Pre-specified: on the default slice, k = 10 (the default) against k = 1: (a) the
    absolute Bellman error does not rise (a ratio: the upper bound of log(BE_10 / BE_1) below
    BELLMAN_LOG_MARGIN; decided against by a significant rise) and (b) the normalised one
    falls (log scale, no margin). A flat trend cannot pass (b)."""
    k0 = c.fd["k"]
    k1, kd = _sel(c.default, k=1), _sel(c.default, k=k0)
    if not k1 or not kd:
        return _untestable(9, f"the default slice lacks k = 1 or k = {k0}", c)
    parts = [Part("(a)", "k does not raise the Bellman error", "bellman_error", "no_gain", f"k={k0}", "k=1", kd, k1,
                  BELLMAN_LOG_MARGIN, True),
             Part("(b)", "k lowers the normalised Bellman error", "normalized_bellman_error", "greater", "k=1",
                  f"k={k0}", k1, kd, 0.0, True)]
    return _result(9, c, parts)


def claim10(c: Ctx) -> dict:
    """"Around 5 to 10" is the interval REGION = [5, 10] of k. A (gamma, d) slice qualifies when
    it has a k in the region and trained k below and above it; its in-region k is pre-specified
    (the paper's default 10 if trained, else the largest in-region k). Per qualifying slice:
    (a) the in-region k beats the smallest k and (b) the largest k (return, RETURN_MARGIN); and
    no k outside the region significantly beats the in-region k (decided against). The claim
    is "across moderate gamma and d": holds when every part holds on at least MIN_SLICES
    slices; with fewer, the best it can be is "inconclusive (too few settings)". Tied to long
    training. (Claim 6 is one of its parts on the default slice; the claim adds the location
    of the optimum below and above, and the generality across slices.)"""
    parts, against, slices = [], [], []
    for (g, d), rows in sorted(c.slices().items()):
        ks = _ks(rows)
        inside = [k for k in ks if REGION[0] <= k <= REGION[1]]
        if not inside or min(ks) >= REGION[0] or max(ks) <= REGION[1]:
            continue
        kin = c.fd["k"] if c.fd["k"] in inside else max(inside)
        rin = _sel(rows, k=kin)
        slices.append((g, d))
        for side, kout in (("below", min(ks)), ("above", max(ks))):
            parts.append(_return_part(f"({len(parts) + 1})", f"gamma {g:g}, d {d}: k={kin} beats k={kout} ({side})",
                                      f"k={kin}", rin, f"k={kout}", _sel(rows, k=kout)))
        for kout in ks:
            if not REGION[0] <= kout <= REGION[1]:
                against.append(Part("(x)", f"gamma {g:g}, d {d}: k={kout} outside [5, 10] beats k={kin}",
                                    "episodic_return", "greater", f"k={kout}", f"k={kin}", _sel(rows, k=kout), rin))
    if not slices:
        return _untestable(10, "no (gamma, d) slice has a k in [5, 10] and trained k below and above it", c)
    verdict, reason, decided = combine(parts)
    m = max(len(against), 1)
    beaten = [p for p in against if p.decide(ALPHA, ALPHA / m)["outcome"] == "for"]
    if beaten:
        verdict, reason = FAILS, None
    elif verdict == FAILS:  # a part decided against = the in-region gain is below the margin
        pass
    extra = f"{len(slices)} qualifying slice(s): " + ", ".join(f"gamma {g:g}, d {d}" for g, d in slices)
    if beaten:
        extra += "; beaten by k outside [5, 10]: " + ", ".join(p.what for p in beaten)
    if verdict == HOLDS and len(slices) < MIN_SLICES:
        verdict, reason = INCONCLUSIVE, TOO_FEW_SETTINGS
        extra += f" (holds on it, but the claim spans several gamma and d; at least {MIN_SLICES} needed)"
    return _result(10, c, parts, extra, verdict, reason)


def claim11(c: Ctx) -> dict:
    """Every pair of trained (gamma, k) groups at the same d whose effective horizons agree
    within HORIZON_TOLERANCE, one with larger k and lower gamma than the other: the one with
    the larger k has the greater return (RETURN_MARGIN). Every matched pair is a part (none is
    chosen after the fact); pairs whose high-gamma side has k = 1 are listed but, where a pair
    without k = 1 exists, only those decide, since against k = 1 the comparison restates claim
    5's "k = 1 is poor"."""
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
    if not pairs:
        return _untestable(11, "no two trained (gamma, k) points share an effective horizon within 10 %", c)
    deciding = [p for p in pairs if p[2][1] > 1] or pairs
    parts = [_return_part(f"({i + 1})", f"d {d}, horizon {h1:.0f} vs {h2:.0f}", f"k={k1} gamma={g1:g}", a,
                          f"k={k2} gamma={g2:g}", b)
             for i, ((d, g1, k1, h1), a, (g2, k2, h2), b) in enumerate(deciding)]
    rest = [p for p in pairs if p not in deciding]
    extra = ""
    if rest:
        bits = []
        for (d, g1, k1, h1), a, (g2, k2, h2), b in rest:
            ma, mb = mean_ci([r["episodic_return"] for r in a]), mean_ci([r["episodic_return"] for r in b])
            bits.append(f"k={k1} gamma={g1:g} {ma['mean']:.3g} (n={ma['n']}) vs k={k2} gamma={g2:g} {mb['mean']:.3g} "
                        f"(n={mb['n']})")
        extra = "pairs against k = 1 (not deciding; claim 5's effect): " + "; ".join(bits)
    return _result(11, c, parts, extra)


def claim12(c: Ctx) -> dict:
    """Holds when, with image inputs at the default gamma and d, return at the paper's default
    k (10) is greater than at k = 1 (RETURN_MARGIN), as claim 5 (a) with state inputs."""
    k0 = c.fd["k"]
    img = _sel([r for r in c.rows if r["obs"] == "pixels" and r["env"] == c.fd["env"]], gamma=float(c.fd["gamma"]),
               d=c.fd["d"])
    if not _sel(img, k=1) or not _sel(img, k=k0):
        return _untestable(12, f"no image runs at k = 1 beside k = {k0} ({c.name})", c)
    return _result(12, c, [_return_part("(a)", "k improves return with images", f"images k={k0}", _sel(img, k=k0),
                                        "images k=1", _sel(img, k=1))])


def claim13(c: Ctx) -> dict:
    """On each maze other than the default env (the coverage study's Large-Maze), coverage
    (share of free cells visited during training) at every trained k is equivalent to that
    at the paper's default k (10): TOST with COVERAGE_MARGIN, every k a part. Compared at equal
    gradient updates, the paper's protocol ("one interaction in the k-repeat environment per
    training step, hence each agent visits one million states"), not at equal base steps: k
    multiplies the base steps per update, so k = 1 has seen a k-th of the base steps of k.
    Equal base steps would need coverage logged at a larger k after at most k = 1's total base
    steps, i.e. an evaluation within the first (k = 1's updates) / k updates; the reduced
    runs' first evaluation comes later, and a results table holds final values only. The
    budget lists the base steps per k. The extended profile's coverage study uses the other
    protocol, EQUAL BASE STEPS (about 20k per run, so k = 1 has the most updates), judged by
    the same test; its budget's base steps per k show it. Only the coverage study's runs
    (fig:coverage) are judged, not the Maze runs of study k. Tied to long training (coverage
    saturates with enough data at every k)."""
    k0 = c.fd["k"]
    parts = []
    for env in sorted({r["env"] for r in c.rows if r["env"] != c.fd["env"] and r.get("coverage") is not None}):
        rows = [r for r in c.rows if r["env"] == env and r["obs"] == "state"]
        if k0 not in _ks(rows):
            continue
        ref = _sel(rows, k=k0)
        for k in _ks(rows):
            if k != k0:
                parts.append(Part(f"({len(parts) + 1})", f"{env}: coverage not much affected", "coverage",
                                  "equivalent", f"k={k}", f"k={k0}", _sel(rows, k=k), ref, COVERAGE_MARGIN))
    if not parts:
        return _untestable(13, f"no coverage runs at k = {k0} beside another k on a maze other than the default", c)
    return _result(13, c, parts)


CLAIM_FUNCTIONS: dict[int, Callable] = {4: claim4, 5: claim5, 6: claim6, 7: claim7, 8: claim8, 9: claim9,
                                        10: claim10, 11: claim11, 12: claim12, 13: claim13}


def claim_figures(n: int) -> list[str]:
    """The figures whose runs claim n is judged on (those that list the claim)."""
    from fb_core.experiments.figures import FIGURES

    return [label for label, f in FIGURES.items() if n in f.claims]


def table_defaults(rows: list, profile: Profile | None = None) -> dict:
    """The defaults a table is judged at: the profile's figure_defaults, or (no profile) the
    paper's (full profile) with d the one that has the most k on Four-Rooms, state inputs,
    gamma 0.95 (the paper's d on a tie), so that another implementation's table is judged at
    its own default slice."""
    fd = dict((profile or FULL).figure_defaults)
    if profile is None:
        sl = [r for r in rows if r["env"] == fd["env"] and r["obs"] == "state"
              and math.isclose(r["gamma"], float(fd["gamma"]))]
        by_d = {}
        for r in sl:
            by_d.setdefault(r["d"], set()).add(r["k"])
        if by_d:  # the d with the most k (the paper's d on a tie)
            fd["d"] = max(sorted(by_d), key=lambda d: (len(by_d[d]), d == fd["d"]))
    return fd


def judge_results(rows: list, profile: Profile | str | None = None, claims=None, name: str = "results") -> list[dict]:
    """Claims 4-13 (or those in `claims`) from a per-run results table alone (runs_table or
    tables.read_results rows): no store, no training. Diverged runs count with the metrics
    they have (divergence is a result)."""
    prof = get_profile(profile) if profile is not None else None
    c = Ctx(rows, table_defaults(rows, prof), name)
    out = []
    for n, fn in CLAIM_FUNCTIONS.items():
        if claims is not None and n not in claims:
            continue
        try:
            out.append(fn(c))
        except KeyError as exc:  # a column the table does not have
            out.append(_untestable(n, f"the table has no column {exc}", c))
    return out


def results_rows(store, profile, backend: Backend = DEFAULT_BACKEND) -> list[dict]:
    """The per-run table that claims 4-13 are judged on: every complete run of the figures
    that carry them (the table `claims --export-results` writes)."""
    prof = get_profile(profile)
    store = store if isinstance(store, RunStore) else RunStore(store)
    figures = sorted({f for n in CLAIM_FUNCTIONS for f in claim_figures(n)})
    return runs_table(store, prof, figures, backend=backend)


def continuous_claims(store, profile, claims=None, backend: Backend = DEFAULT_BACKEND) -> list[dict]:
    """Claims 4-13 (or those in `claims`) from the complete runs of the profile in the store
    (None: the default store). Each claim is judged on the runs of the figures that support
    it; while some of those are not in the store it gets "not yet reproduced" with the number
    missing (a verdict on a partial sweep would change as runs arrive)."""
    prof = get_profile(profile)
    store = store if isinstance(store, RunStore) else RunStore(store)
    out = []
    for n in CLAIM_FUNCTIONS:
        if claims is not None and n not in claims:
            continue
        figures = claim_figures(n)
        missing = missing_runs(store, prof, figures, backend=backend)
        if missing:
            out.append({"claim": n, "verdict": NOT_YET, "reason": None, "parts": [],
                        "evidence": f"[{prof.name}] {len(missing)} runs of {', '.join(figures)} are not in the store "
                                    f"{store.root}; run `python cli.py sweep --profile {prof.name}`",
                        "budget": _untestable(n, "")["budget"]})
            continue
        res = judge_results(runs_table(store, prof, figures, backend=backend), prof, [n], prof.name)[0]
        res["evidence"] = f"[{prof.name}] " + res["evidence"]
        out.append(res)
    return out


def all_claims(store, profile, backend: Backend = DEFAULT_BACKEND) -> list[dict]:
    """Claims 1-13: the discrete ones (fb_core.analysis.claims_discrete) and the continuous ones."""
    from fb_core.analysis.claims_discrete import discrete_claims
    from fb_core.discrete.settings import discrete_settings

    prof = get_profile(profile)
    return list(discrete_claims(discrete_settings(prof.name))) + continuous_claims(store, prof, backend=backend)
