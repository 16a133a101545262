"""The verdicts of the discrete claims of the paper (docs/claims.md; every claim is defined in
fb_core.analysis.registry)
1 to 3, computed from the exact spectra and the theory checks, never typed by hand.

A verdict is one of fb_core.analysis.verdicts.VERDICTS; the evidence says which numbers decided
it. The discrete quantities are exact (no seeds), so no statistical test is needed: a rule's
failure is a fact, and the rules only need to be able to fail."""

from __future__ import annotations

import numpy as np
import scipy.stats

from fb_core.analysis.registry import REGISTRY
from fb_core.analysis.schema import Verdict
from fb_core.analysis.verdicts import FAILS, HOLDS, INCONCLUSIVE, NOT_TESTABLE, NOT_YET, VACUOUS, VERDICTS  # noqa: F401

#: Claim 2 (b): "near rank-one collapse" is a stable rank below this. The stable rank is
#: ||M||_F^2 / ||M||_2^2 = 1 + sum_{i>1} sigma_i^2 / sigma_1^2, so below 1.1 every direction but
#: the first carries together less than a tenth of the first one's energy.
NEAR_RANK_ONE = 1.1

#: Each claim's statement (defined once, in fb_core.analysis.registry).
CLAIMS: dict[int, str] = {n: c.statement for n, c in REGISTRY.items()}


def _by(rows, key, value):
    return sorted((r for r in rows if np.isclose(getattr(r, key), value)), key=lambda r: (r.k, r.gamma))


def _falls(ks, v) -> tuple:
    """(falls, rho, monotone): "falls" = lower at the largest k than at the smallest AND a
    negative Spearman rank correlation (the trend, not every step). The SR is exact, so no
    interval is needed: a rise is a fact, not noise."""
    v = np.asarray(v, dtype=float)
    rho = float(scipy.stats.spearmanr(ks, v).statistic) if len(set(v.round(12))) > 1 else 0.0
    return bool(v[-1] < v[0] and rho < 0), rho, bool(np.all(np.diff(v) <= 1e-12))


def claim1(rows, gamma_default: float = 0.95) -> Verdict:
    """Judged at the paper's gamma (0.95): holds when both the stable rank and
    the normalised spectral entropy fall with k (lower at the largest k than at k = 1, and a
    negative Spearman rho over k; monotonicity is reported, not required); does not hold when
    either does not. The other gammas (the book's additions) are reported per series in
    `series`, with their own outcome, but do not decide."""
    series, parts = [], []
    verdict = None
    for g in sorted({r.gamma for r in rows}):
        sel = sorted(_by(rows, "gamma", g), key=lambda r: r.k)
        ks = [r.k for r in sel]
        ok_g, bits = True, []
        for attr, name in (("stable_rank", "stable rank"), ("nse", "entropy")):
            v = [getattr(r, attr) for r in sel]
            falls, rho, mono = _falls(ks, v)
            ok_g &= falls
            bits.append(
                f"{name} {v[0]:.3g} (k={ks[0]}) -> {v[-1]:.3g} (k={ks[-1]}), Spearman rho {rho:.2f}, "
                f"{'monotone' if mono else 'not monotone'}"
            )
        paper = bool(np.isclose(g, gamma_default))
        series.append({"gamma": float(g), "paper_gamma": paper, "outcome": HOLDS if ok_g else FAILS})
        parts.append(
            f"gamma={g:g}{' (the paper' + chr(39) + 's, deciding)' if paper else ''}: "
            f"{'; '.join(bits)}: {HOLDS if ok_g else FAILS}"
        )
        if paper:
            verdict = HOLDS if ok_g else FAILS
    if verdict is None:
        return Verdict(
            claim=1,
            verdict=NOT_TESTABLE,
            reason=None,
            checks={"series": series},
            evidence=f"no series at the paper's gamma {gamma_default:g}",
        )
    return Verdict(claim=1, verdict=verdict, reason=None, checks={"series": series}, evidence=" | ".join(parts))


def _entropy_at_rank(sweep, rank: float) -> float:
    """The gamma sweep's entropy at a given stable rank: linear interpolation in log stable rank
    between neighbouring gammas (NaN outside the sweep's range of stable ranks)."""
    pts = sorted((float(np.log(r.stable_rank)), float(r.nse)) for r in sweep)
    x = np.array([p[0] for p in pts])
    y = np.array([p[1] for p in pts])
    lr = float(np.log(rank))
    if lr < x[0] - 1e-12 or lr > x[-1] + 1e-12:
        return float("nan")
    return float(np.interp(lr, x, y))


def claim2(rows, gamma_default: float = 0.95) -> Verdict:
    """Three parts, each reported: (a) at k = 1 both metrics fall monotonically with gamma;
    (b) near rank-one collapse: the stable rank at the largest gamma is below 1.1 (every
    direction but the first together carries less than a tenth of the first one's energy);
    (c) "controlled decay with higher entropy", judged at matched effective rank: at every k of
    the k sweep (at the paper's gamma, 0.95) whose stable rank lies within the range the gamma sweep at
    k = 1 spans, the k sweep's entropy is higher than the gamma sweep's at the same stable rank
    (interpolated in log stable rank). Comparing against the collapsed end of the gamma sweep
    would be unfair (it cannot fail); matching the rank compares the two decays where they
    reach the same rank. Holds when all three hold; does not hold when one fails (the evidence
    names it); inconclusive when (c) has no k-sweep point inside the gamma sweep's range."""
    k1 = sorted(_by(rows, "k", 1), key=lambda r: r.gamma)
    g_hi = k1[-1]
    falls = all(np.diff([r.stable_rank for r in k1]) < 0) and all(np.diff([r.nse for r in k1]) < 0)
    collapse = g_hi.stable_rank < NEAR_RANK_ONE
    gs = sorted({r.gamma for r in rows})
    g_def = gamma_default if any(np.isclose(g, gamma_default) for g in gs) else gs[len(gs) // 2]
    ksweep = [r for r in sorted(_by(rows, "gamma", g_def), key=lambda r: r.k) if r.k > 1]
    matched = []
    for r in ksweep:
        ref = _entropy_at_rank(k1, r.stable_rank)
        if np.isfinite(ref):
            matched.append((r, ref))
    controlled = bool(matched) and all(r.nse > ref for r, ref in matched)
    parts = {"(a)": falls, "(b)": collapse, "(c)": controlled if matched else None}
    ev = (
        f"(a) k=1: stable rank {k1[0].stable_rank:.3g} (gamma={k1[0].gamma:g}) -> {g_hi.stable_rank:.3g} "
        f"(gamma={g_hi.gamma:g}), entropy {k1[0].nse:.3g} -> {g_hi.nse:.3g}: "
        f"{'both fall monotonically' if falls else 'not both monotone'}; "
        f"(b) stable rank at gamma={g_hi.gamma:g} {g_hi.stable_rank:.3g} "
        f"{'<' if collapse else '>='} {NEAR_RANK_ONE:g}: {'near rank one' if collapse else 'no rank-one collapse'}; "
        f"(c) k sweep at gamma={g_def:g} against the gamma sweep at matched stable rank: "
        + (
            ", ".join(
                f"k={r.k} (stable rank {r.stable_rank:.3g}): entropy {r.nse:.3g} vs {ref:.3g}" for r, ref in matched
            )
            if matched
            else "no k-sweep point within the gamma sweep's stable ranks"
        )
    )
    failed = [p for p, v in parts.items() if v is False]
    if failed:
        verdict, reason = FAILS, None
        ev += f" [failed: {', '.join(failed)}]"
    elif parts["(c)"] is None:
        verdict, reason = INCONCLUSIVE, "no matched stable ranks"
    else:
        verdict, reason = HOLDS, None
    return Verdict(
        claim=2,
        verdict=verdict,
        reason=reason,
        evidence=ev,
        checks={"parts": {p: (None if v is None else bool(v)) for p, v in parts.items()}},
    )


def _decay_rates(checks) -> dict:
    """Per d (>= |A|): the measured per-k decay rate of |lambda_{d+1}(P~^pi)|, exp of the
    least-squares slope of log|lambda| against k, beside the bound's rate |lambda_{d+1}(P_A)|."""
    out = {}
    for d in sorted({c.d for c in checks if not c.d_below_actions}):
        cs = sorted((c for c in checks if c.d == d and c.lambda_pt > 0), key=lambda c: c.k)
        if len(cs) < 2:
            continue
        slope = np.polyfit([c.k for c in cs], np.log([c.lambda_pt for c in cs]), 1)[0]
        out[d] = {"measured_rate": float(np.exp(slope)), "bound_rate": float(cs[0].lambda_pa)}
    return out


def claim3(checks) -> Verdict:
    """The two inequalities are exact statements, checked at every (k, d): a single violation
    is a counterexample ("does not hold"). The lemma is *informative* at a point only when its
    right-hand side is below 1 (|lambda| <= 1 for a stochastic matrix anyway) and d >= |A|.
    Verdict: does not hold when either inequality fails somewhere; vacuous when the lemma is
    informative nowhere (the step-1 bound holding is reported beside it); holds otherwise. The
    evidence gives how loose both are (median bound / measured) and the measured decay rate of
    |lambda_{d+1}(P~^pi)| per k against the bound's rate |lambda_{d+1}(P_A)|."""
    lemma = all(c.contraction_holds for c in checks)
    step1 = all(c.sigma_holds for c in checks)
    informative = [c for c in checks if not c.d_below_actions and c.contraction_rhs < 1]
    nonvac = [c for c in checks if not c.d_below_actions]
    lem_slack = np.median([c.contraction_slack for c in nonvac]) if nonvac else float("nan")
    st_slack = np.median([c.sigma_slack for c in checks])
    vacuous = sum(c.contraction_rhs >= 1 for c in checks)
    defective = sorted({c.k for c in checks if c.defective_S})
    below = sorted({c.d for c in checks if c.d_below_actions})
    rates = _decay_rates(checks)
    ev = (
        f"lemma holds at {sum(c.contraction_holds for c in checks)}/{len(checks)} (k, d) points, median slack "
        f"{lem_slack:.2g}x, and its right-hand side is >= 1 (vacuous for a stochastic matrix) "
        f"at {vacuous}/{len(checks)}; "
        f"step-1 bound holds at {sum(c.sigma_holds for c in checks)}/{len(checks)}, median slack {st_slack:.2g}x; "
        f"kappa(S) from {min(c.kappa_S for c in checks):.2g} to {max(c.kappa_S for c in checks):.2g}; "
        f"defective P~^pi at k in {defective or 'none'}; d < |A| (lemma vacuous) at d in {below or 'none'}; "
        "decay of |lambda_d+1(P~)| per unit k, measured vs the bound's rate: "
        + (", ".join(f"d={d}: {r['measured_rate']:.3g} vs {r['bound_rate']:.4g}" for d, r in rates.items()) or "none")
    )
    if not (lemma and step1):
        verdict = FAILS
    elif not informative:
        verdict = VACUOUS
    else:
        verdict = HOLDS
    return Verdict(
        claim=3,
        verdict=verdict,
        reason=None,
        evidence=ev,
        checks={"decay_rates": rates, "informative_points": len(informative), "points": len(checks)},
    )


def discrete_claims(settings) -> list[Verdict]:
    """Claims 1 to 3 for a DiscreteSettings (fb_core.discrete.settings)."""
    from fb_core.discrete import check_bounds, make_grid_mdp, spectra_table

    rows = spectra_table(settings.env, settings.ks, settings.gammas, settings.resolution, settings.slip)
    mdp = make_grid_mdp(settings.env, settings.theory_resolution, settings.slip)
    checks = check_bounds(mdp, settings.theory_ks, settings.theory_ds, settings.theory_gamma)
    return [claim1(rows, settings.gamma_default), claim2(rows, settings.gamma_default), claim3(checks)]
