"""Verdicts on the continuous claims (4 to 13 of shared/reference/figures.md), computed from
the run store, never typed by hand. ``continuous_claims(store, profile)`` returns one
``{claim, verdict, evidence}`` per claim; the rule that decides each verdict is the
docstring of its function, and the evidence gives the numbers (mean and 95 % Student-t
interval over seeds, the number of seeds, Welch's one-sided p where two groups are compared).

Verdicts: "holds", "does not hold", "not testable at this budget" (the profile has no runs
that could test it; the evidence says which are lacking), and "not yet reproduced" (the
profile has the runs but the store does not: run the sweep).

Definitions used here: "return" is the summary's ``episodic_return`` on the trainer's
evaluation episodes; the default slice is the profile's ``figure_defaults`` (Four-Rooms,
state inputs, nominal gamma 0.95, d 100 in full and 50 in reduced); "mean" is over seeds.
"""

from __future__ import annotations

import math
from typing import Callable

from scipy import stats as sps

from fb_core.analysis.stats import mean_ci, welch_t
from fb_core.analysis.tables import effective_horizon, missing_runs, runs_table
from fb_core.experiments.backend import DEFAULT_BACKEND, Backend
from fb_core.experiments.profiles import get_profile
from fb_core.experiments.store import RunStore

HOLDS, FAILS, UNTESTABLE, NOT_YET = "holds", "does not hold", "not testable at this budget", "not yet reproduced"
HORIZON_TOLERANCE = 0.10  # two (gamma, k) points have "the same" effective horizon within 10 %
COVERAGE_SPREAD = 0.20  # claim 13: "not much affected" = spread of mean coverage over k <= 20 % of the max


def _vals(rows, metric):
    return [r[metric] for r in rows if isinstance(r.get(metric), (int, float)) and not isinstance(r.get(metric), bool)
            and math.isfinite(r[metric])]


def _sel(rows, **eq):
    out = []
    for r in rows:
        if all((math.isclose(r[k], v, rel_tol=1e-9) if isinstance(v, float) else r[k] == v) for k, v in eq.items()):
            out.append(r)
    return out


def _fmt(s: dict) -> str:
    if s["n"] == 0:
        return "no runs"
    if s["n"] == 1 or not math.isfinite(s["half_width"]):
        return f"{s['mean']:.3g} (n=1)"
    half = s["half_width"] if s["half_width"] > 1e-9 * abs(s["mean"]) else 0.0
    return f"{s['mean']:.3g} +- {half:.2g} (n={s['n']})"


def _by_k(rows, metric) -> dict:
    return {k: mean_ci(_vals(_sel(rows, k=k), metric)) for k in sorted({r["k"] for r in rows})}


def _spearman(xs, ys) -> float:
    if len(xs) < 3 or len(set(ys)) < 2:
        return math.nan
    return float(sps.spearmanr(xs, ys).statistic)


class _Ctx:
    def __init__(self, rows, profile):
        fd = profile.figure_defaults
        self.profile, self.fd = profile, fd
        self.state = [r for r in rows if r["env"] == fd["env"] and r["obs"] == "state"]
        self.default = _sel(self.state, gamma=float(fd["gamma"]), d=fd["d"])
        self.rows = rows

    def slices(self):
        """(gamma, d) -> rows on the default env with state inputs."""
        out = {}
        for r in self.state:
            out.setdefault((r["gamma"], r["d"]), []).append(r)
        return out


def _verdict(n, ok, evidence):
    return {"claim": n, "verdict": HOLDS if ok else FAILS, "evidence": evidence}


def _untestable(n, why):
    return {"claim": n, "verdict": UNTESTABLE, "evidence": why}


def claim4(c: _Ctx) -> dict:
    """Holds when, on the default slice, the per-k means of the stable rank and of the spectral
    entropy of F B^T both fall with k (Spearman rho < 0 over at least three k, and the largest
    k below k = 1); and, at k = 1 and the default d, the stable rank falls with gamma (largest
    gamma below smallest) where at least two gamma were trained."""
    parts, ok = [], True
    for metric in ("stable_rank", "spectral_entropy"):
        bk = {k: s for k, s in _by_k(c.default, metric).items() if s["n"]}
        if len(bk) < 3:
            return _untestable(4, f"fewer than three k with {metric} on the default slice")
        ks = list(bk)
        rho = _spearman(ks, [bk[k]["mean"] for k in ks])
        good = rho < 0 and bk[ks[-1]]["mean"] < bk[ks[0]]["mean"]
        ok &= good
        parts.append(f"{metric} vs k: " + ", ".join(f"k={k}: {_fmt(bk[k])}" for k in ks) + f" (rho {rho:.2f})")
    k1 = _sel(c.state, k=1, d=c.fd["d"])
    gs = sorted({r["gamma"] for r in k1})
    if len(gs) >= 2:
        sr = {g: mean_ci(_vals(_sel(k1, gamma=g), "stable_rank")) for g in gs}
        good = sr[gs[-1]]["mean"] < sr[gs[0]]["mean"]
        ok &= good
        parts.append("stable rank vs gamma at k=1: " + ", ".join(f"{g:g}: {_fmt(sr[g])}" for g in gs))
    return _verdict(4, ok, "; ".join(parts))


def claim5(c: _Ctx) -> dict:
    """Holds when, in every (gamma, d) slice with k = 1 and some k > 1, the best k > 1 has a
    higher mean return than k = 1; and the best k = 1 mean over all slices stays below the
    best k > 1 mean of the default slice."""
    parts, ok, tested = [], True, 0
    for (g, d), rows in sorted(c.slices().items()):
        bk = {k: s for k, s in _by_k(rows, "episodic_return").items() if s["n"]}
        if 1 not in bk or len(bk) < 2:
            continue
        tested += 1
        best = max((k for k in bk if k > 1), key=lambda k: bk[k]["mean"])
        w = welch_t(_vals(_sel(rows, k=best), "episodic_return"), _vals(_sel(rows, k=1), "episodic_return"))
        good = bk[best]["mean"] > bk[1]["mean"]
        ok &= good
        parts.append(f"gamma {g:g}, d {d}: k=1 {_fmt(bk[1])} vs k={best} {_fmt(bk[best])} (Welch p {w['p_greater']:.2g})")
    if not tested:
        return _untestable(5, "no slice has k = 1 beside a k > 1")
    k1_best = max(mean_ci(_vals(_sel(rows, k=1), "episodic_return"))["mean"] for rows in c.slices().values()
                  if _sel(rows, k=1))
    dflt = {k: s for k, s in _by_k(c.default, "episodic_return").items() if s["n"] and k > 1}
    if dflt:
        best_default = max(s["mean"] for s in dflt.values())
        ok &= k1_best < best_default
        parts.append(f"best k=1 mean over all d and gamma {k1_best:.3g} vs best k>1 on the default slice {best_default:.3g}")
    succ, rand = _by_k(c.default, "success_rate"), _by_k(c.default, "random_success_rate")
    if any(s["n"] for s in rand.values()):  # how much of the effect random actions held k steps give
        parts.append("default slice success vs random actions held k steps: " + ", ".join(
            f"k={k}: {succ[k]['mean']:.2f} vs {rand[k]['mean']:.2f}" for k in succ if succ[k]["n"] and rand[k]["n"]))
    return _verdict(5, ok, "; ".join(parts))


def claim6(c: _Ctx) -> dict:
    """Holds when, on the default slice, the mean return at the largest k (50 in both
    profiles) is below the best mean return of a smaller k."""
    bk = {k: s for k, s in _by_k(c.default, "episodic_return").items() if s["n"]}
    if len(bk) < 3 or max(bk) < 20:
        return _untestable(6, "the default slice lacks k >= 20 beside two smaller k")
    kmax = max(bk)
    best = max((k for k in bk if k < kmax), key=lambda k: bk[k]["mean"])
    w = welch_t(_vals(_sel(c.default, k=best), "episodic_return"), _vals(_sel(c.default, k=kmax), "episodic_return"))
    return _verdict(6, bk[kmax]["mean"] < bk[best]["mean"],
                    f"default slice: k={kmax} {_fmt(bk[kmax])} vs best smaller k={best} {_fmt(bk[best])} "
                    f"(Welch p {w['p_greater']:.2g})")


def claim7(c: _Ctx) -> dict:
    """Holds when, at k = 1 and the default gamma, the largest d trained is not significantly
    better in return than the smallest (Welch one-sided p >= 0.05, or a lower mean) and has
    a higher mean absolute Bellman error."""
    rows = _sel(c.state, k=1, gamma=float(c.fd["gamma"]))
    ds = sorted({r["d"] for r in rows})
    if len(ds) < 2:
        return _untestable(7, "fewer than two d at k = 1")
    lo, hi = _sel(rows, d=ds[0]), _sel(rows, d=ds[-1])
    w = welch_t(_vals(hi, "episodic_return"), _vals(lo, "episodic_return"))
    no_gain = not (w["diff"] > 0 and w["p_greater"] < 0.05)
    be_lo, be_hi = mean_ci(_vals(lo, "bellman_error")), mean_ci(_vals(hi, "bellman_error"))
    ret = {d: mean_ci(_vals(_sel(rows, d=d), "episodic_return")) for d in ds}
    note = "" if ds[-1] >= 400 else f" (d up to {ds[-1]} only; the paper goes to 400)"
    return _verdict(7, no_gain and be_hi["mean"] > be_lo["mean"],
                    "return at k=1: " + ", ".join(f"d={d}: {_fmt(ret[d])}" for d in ds)
                    + f" (Welch p of d={ds[-1]} > d={ds[0]}: {w['p_greater']:.2g}); Bellman error d={ds[0]} "
                    f"{_fmt(be_lo)} vs d={ds[-1]} {_fmt(be_hi)}{note}")


def claim8(c: _Ctx) -> dict:
    """Holds when (a) for every k trained at both, the mean return at gamma = 0.999 is below
    that at the default gamma (same d), and (b) at k = 1 and the default d, the absolute
    Bellman error is higher at the largest gamma than at the smallest and the normalised one
    lower."""
    hg, g0, d = float(c.fd["high_gamma"]), float(c.fd["gamma"]), c.fd["d"]
    parts, ok, tested = [], True, False
    for k in sorted({r["k"] for r in _sel(c.state, gamma=hg, d=d)}):
        a, b = _sel(c.state, k=k, gamma=hg, d=d), _sel(c.state, k=k, gamma=g0, d=d)
        if not b:
            continue
        tested = True
        sa, sb = mean_ci(_vals(a, "episodic_return")), mean_ci(_vals(b, "episodic_return"))
        ok &= sa["mean"] < sb["mean"]
        parts.append(f"k={k}: return at gamma {hg:g} {_fmt(sa)} vs {g0:g} {_fmt(sb)}")
    k1 = _sel(c.state, k=1, d=d)
    gs = sorted({r["gamma"] for r in k1})
    if not tested or len(gs) < 2:
        return _untestable(8, "no gamma 0.999 run beside a default-gamma run, or fewer than two gamma at k = 1")
    be = {g: mean_ci(_vals(_sel(k1, gamma=g), "bellman_error")) for g in gs}
    nbe = {g: mean_ci(_vals(_sel(k1, gamma=g), "normalized_bellman_error")) for g in gs}
    ok &= be[gs[-1]]["mean"] > be[gs[0]]["mean"] and nbe[gs[-1]]["mean"] < nbe[gs[0]]["mean"]
    parts.append("k=1 Bellman error: " + ", ".join(f"{g:g}: {_fmt(be[g])}" for g in gs))
    parts.append("normalised: " + ", ".join(f"{g:g}: {_fmt(nbe[g])}" for g in gs))
    return _verdict(8, ok, "; ".join(parts))


def claim9(c: _Ctx) -> dict:
    """Holds when, on the default slice over at least three k, the per-k mean absolute
    Bellman error does not rise with k (Spearman rho <= 0) and the normalised one falls
    (rho < 0)."""
    be, nbe = _by_k(c.default, "bellman_error"), _by_k(c.default, "normalized_bellman_error")
    ks = [k for k in be if be[k]["n"] and nbe[k]["n"]]
    if len(ks) < 3:
        return _untestable(9, "fewer than three k with Bellman errors on the default slice")
    r1 = _spearman(ks, [be[k]["mean"] for k in ks])
    r2 = _spearman(ks, [nbe[k]["mean"] for k in ks])
    return _verdict(9, r1 <= 0 and r2 < 0,
                    "Bellman error: " + ", ".join(f"k={k}: {_fmt(be[k])}" for k in ks) + f" (rho {r1:.2f}); "
                    "normalised: " + ", ".join(f"k={k}: {_fmt(nbe[k])}" for k in ks) + f" (rho {r2:.2f})")


def claim10(c: _Ctx) -> dict:
    """Holds when, in every (gamma, d) slice with at least three k including k = 1 and a
    k > 10, the k of the best mean return lies in [5, 10]."""
    parts, ok, tested = [], True, 0
    for (g, d), rows in sorted(c.slices().items()):
        bk = {k: s for k, s in _by_k(rows, "episodic_return").items() if s["n"]}
        if len(bk) < 3 or 1 not in bk or max(bk) <= 10:
            continue
        tested += 1
        best = max(bk, key=lambda k: bk[k]["mean"])
        ok &= 5 <= best <= 10
        parts.append(f"gamma {g:g}, d {d}: best k={best} ({_fmt(bk[best])}) among k={','.join(map(str, bk))}")
    if not tested:
        return _untestable(10, "no slice with three k spanning k = 1 to k > 10")
    more = "" if tested > 1 else " (one slice only; the paper's claim spans several gamma and d)"
    return _verdict(10, ok, "; ".join(parts) + more)


def claim11(c: _Ctx) -> dict:
    """Holds when, for every pair of trained (gamma, k) points at the same d whose effective
    horizons 1 / (1 - gamma^(1/k)) agree within 10 %, the point with the larger k and lower
    gamma has the higher mean return."""
    groups = {}
    for r in c.state:
        groups.setdefault((r["d"], r["gamma"], r["k"]), []).append(r)
    parts, ok, tested = [], True, 0
    for (d, g1, k1), a in groups.items():
        for (d2, g2, k2), b in groups.items():
            if d2 != d or not (k1 > k2 and g1 < g2):
                continue
            h1, h2 = effective_horizon(g1, k1), effective_horizon(g2, k2)
            if abs(h1 - h2) > HORIZON_TOLERANCE * max(h1, h2):
                continue
            tested += 1
            sa, sb = mean_ci(_vals(a, "episodic_return")), mean_ci(_vals(b, "episodic_return"))
            ok &= sa["mean"] > sb["mean"]
            parts.append(f"d {d}: k={k1}, gamma {g1:g} (horizon {h1:.0f}) {_fmt(sa)} vs k={k2}, gamma {g2:g} "
                         f"(horizon {h2:.0f}) {_fmt(sb)}")
    if not tested:
        return _untestable(11, "no two trained (gamma, k) points share an effective horizon within 10 %")
    return _verdict(11, ok, "; ".join(parts))


def claim12(c: _Ctx) -> dict:
    """Holds when image runs exist at k = 1 and some k > 1 (default gamma and d) and the best
    k > 1 has the higher mean return, as with state inputs."""
    fd = c.fd
    img = [r for r in c.rows if r["obs"] == "pixels" and r["env"] == fd["env"]]
    img = _sel(img, gamma=float(fd["gamma"]))
    bk = {k: s for k, s in _by_k(img, "episodic_return").items() if s["n"]}
    if 1 not in bk or len(bk) < 2:
        return _untestable(12, f"the {c.profile.name} profile has no image runs at k = 1 beside k > 1"
                           + (f" ({c.profile.study('pixels').why})" if not c.profile.study("pixels").points else ""))
    best = max((k for k in bk if k > 1), key=lambda k: bk[k]["mean"])
    st = _by_k(c.default, "episodic_return")
    return _verdict(12, bk[best]["mean"] > bk[1]["mean"],
                    f"images: k=1 {_fmt(bk[1])} vs k={best} {_fmt(bk[best])}; state: "
                    + ", ".join(f"k={k}: {_fmt(s)}" for k, s in st.items() if k in bk))


def claim13(c: _Ctx) -> dict:
    """Holds when, on the coverage study's maze, the spread (max - min) of the per-k mean
    coverage (share of free cells visited) is at most 20 % of the largest."""
    cov_rows = [r for r in c.rows if "coverage" in r["studies"]]
    parts, ok, tested = [], True, 0
    for env in sorted({r["env"] for r in cov_rows}):
        bk = {k: s for k, s in _by_k([r for r in cov_rows if r["env"] == env], "coverage").items() if s["n"]}
        if len(bk) < 2:
            continue
        tested += 1
        means = [s["mean"] for s in bk.values()]
        spread = (max(means) - min(means)) / max(max(means), 1e-12)
        ok &= spread <= COVERAGE_SPREAD
        parts.append(f"{env}: " + ", ".join(f"k={k}: {_fmt(s)}" for k, s in bk.items())
                     + f" (spread {100 * spread:.0f} % of the max)")
    if not tested:
        return _untestable(13, "no coverage runs at two k")
    steps = sorted({r["steps"] for r in cov_rows})
    return _verdict(13, ok, "; ".join(parts) + f"; after {','.join(map(str, steps))} updates")


CLAIM_FUNCTIONS: dict[int, Callable] = {4: claim4, 5: claim5, 6: claim6, 7: claim7, 8: claim8, 9: claim9,
                                        10: claim10, 11: claim11, 12: claim12, 13: claim13}


def claim_figures(n: int) -> list[str]:
    """The figures whose runs claim n is judged on (those that list the claim)."""
    from fb_core.experiments.figures import FIGURES

    return [label for label, f in FIGURES.items() if n in f.claims]


def continuous_claims(store, profile, claims=None, backend: Backend = DEFAULT_BACKEND) -> list[dict]:
    """[{claim, verdict, evidence}] for claims 4-13 (or those in `claims`) from the complete
    runs of the profile in the store (None: the default store). Each claim is judged on the
    runs of the figures that support it; while some of those are not in the store it gets
    "not yet reproduced" with the number missing (a verdict on a partial sweep would change
    as runs arrive)."""
    prof = get_profile(profile)
    store = store if isinstance(store, RunStore) else RunStore(store)
    out = []
    for n, fn in CLAIM_FUNCTIONS.items():
        if claims is not None and n not in claims:
            continue
        figures = claim_figures(n)
        missing = missing_runs(store, prof, figures, backend=backend)
        if missing:
            out.append({"claim": n, "verdict": NOT_YET,
                        "evidence": f"[{prof.name}] {len(missing)} runs of {', '.join(figures)} are not in the store "
                                    f"{store.root}; run `python cli.py sweep --profile {prof.name}`"})
            continue
        ctx = _Ctx(runs_table(store, prof, figures, backend=backend), prof)
        try:
            res = fn(ctx)
        except KeyError as exc:  # a metric the trainer's summary does not have
            res = _untestable(n, f"the run summaries have no {exc}")
        res["evidence"] = f"[{prof.name}] " + res["evidence"]
        out.append(res)
    return out


def all_claims(store, profile, backend: Backend = DEFAULT_BACKEND) -> list[dict]:
    """Claims 1-13: the discrete ones (fb_core.analysis.claims_discrete) and the continuous ones."""
    from fb_core.analysis.claims_discrete import discrete_claims
    from fb_core.discrete.settings import discrete_settings

    prof = get_profile(profile)
    return list(discrete_claims(discrete_settings(prof.name))) + continuous_claims(store, prof, backend=backend)
