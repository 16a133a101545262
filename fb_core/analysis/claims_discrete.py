"""The paper's 13 claims (shared/reference/figures.md) and the verdicts of the discrete ones
(1 to 3), computed from the exact spectra and the theory checks, never typed by hand.

A verdict is one of VERDICTS; the evidence says which numbers decided it."""

from __future__ import annotations

import numpy as np
import scipy.stats

HOLDS, FAILS, UNTESTABLE = "holds", "does not hold", "not testable at this budget"
NOT_YET = "not yet reproduced"
VERDICTS = (HOLDS, FAILS, UNTESTABLE, NOT_YET)

CLAIMS: dict[int, str] = {
    1: "Discrete: increasing k lowers the stable rank and the spectral entropy of the SR.",
    2: "Discrete: increasing gamma lowers the effective rank too, abruptly (near rank-one collapse as gamma -> 1), "
       "while k gives a controlled decay with higher entropy.",
    3: "Theory: |lambda_{d+1}(P~^pi)| <= C_rep |lambda_{d+1}(P_A)|^k (Lemma 'Eigenvalue Contraction') and "
       "sigma_{d+1}(M~) <= kappa(S) / (1 - gamma^k |lambda_{d+1}(P~^pi)|); the worst-case constants are loose.",
    4: "Continuous: the same spectral trends hold for F B^T.",
    5: "k > 1 improves return; k = 1 is poor regardless of d and gamma.",
    6: "Past an optimal k (k = 50) return degrades.",
    7: "Raising d from 25 to 400 at k = 1 brings no gain, and raises the Bellman error.",
    8: "gamma = 0.999 gives poor return; the absolute Bellman error grows with gamma while the normalised one falls.",
    9: "Increasing k does not raise the Bellman error and lowers the normalised one.",
    10: "The best k lies around 5 to 10 across moderate gamma and d.",
    11: "At a fixed effective horizon, lower gamma with larger k beats high gamma.",
    12: "The k effect holds with image observations (CNN encoder).",
    13: "Exploration coverage is not much affected by k.",
}


def _by(rows, key, value):
    return sorted((r for r in rows if np.isclose(getattr(r, key), value)), key=lambda r: (r.k, r.gamma))


def claim1(rows) -> dict:
    """Holds when, at every nominal gamma, both metrics are lower at the largest k than at k = 1
    and fall with k in rank order (Spearman rho < 0). Monotonicity is reported, not required."""
    gammas = sorted({r.gamma for r in rows})
    ok, parts = True, []
    for g in gammas:
        sel = sorted(_by(rows, "gamma", g), key=lambda r: r.k)
        ks = [r.k for r in sel]
        for attr, name in (("stable_rank", "stable rank"), ("nse", "entropy")):
            v = np.array([getattr(r, attr) for r in sel])
            rho = scipy.stats.spearmanr(ks, v).statistic
            mono = bool(np.all(np.diff(v) <= 1e-12))
            good = v[-1] < v[0] and rho < 0
            ok &= good
            parts.append(f"gamma={g}: {name} {v[0]:.3g} (k={ks[0]}) -> {v[-1]:.3g} (k={ks[-1]}), "
                         f"Spearman rho={rho:.2f}, {'monotone' if mono else 'not monotone'}")
    return {"claim": 1, "verdict": HOLDS if ok else FAILS, "evidence": "; ".join(parts)}


def claim2(rows) -> dict:
    """Holds when (a) at k = 1 both metrics fall monotonically with gamma, (b) the stable rank at
    the largest gamma is below 1.1 (near rank-one collapse), and (c) "controlled decay with
    higher entropy": along the k sweep at the default gamma (0.95) the entropy never drops to
    the value the gamma sweep at k = 1 reaches at its largest gamma."""
    k1 = sorted(_by(rows, "k", 1), key=lambda r: r.gamma)
    g_hi = k1[-1]
    falls = all(np.diff([r.stable_rank for r in k1]) < 0) and all(np.diff([r.nse for r in k1]) < 0)
    collapse = g_hi.stable_rank < 1.1
    g_def = 0.95 if any(np.isclose(r.gamma, 0.95) for r in rows) else sorted({r.gamma for r in rows})[len({r.gamma for r in rows}) // 2]
    ksweep = sorted(_by(rows, "gamma", g_def), key=lambda r: r.k)
    k_hi = ksweep[-1]
    controlled = min(r.nse for r in ksweep) > g_hi.nse
    ok = falls and collapse and controlled
    ev = (f"k=1: stable rank {k1[0].stable_rank:.3g} (gamma={k1[0].gamma}) -> {g_hi.stable_rank:.3g} (gamma={g_hi.gamma}), "
          f"entropy {k1[0].nse:.3g} -> {g_hi.nse:.3g} ({'both fall monotonically' if falls else 'not monotone'}; "
          f"{'near rank one' if collapse else 'no rank-one collapse'}); k-sweep at gamma={g_def}: stable rank "
          f"{ksweep[0].stable_rank:.3g} -> {k_hi.stable_rank:.3g} (k={k_hi.k}), entropy stays >= {min(r.nse for r in ksweep):.3g} "
          f"({'above' if controlled else 'not above'} the {g_hi.nse:.3g} of gamma={g_hi.gamma})")
    return {"claim": 2, "verdict": HOLDS if ok else FAILS, "evidence": ev}


def claim3(checks) -> dict:
    """Holds when both inequalities hold at every (k, d) checked; the evidence gives how loose they
    are (median bound / measured) and where an assumption fails."""
    lemma = all(c.contraction_holds for c in checks)
    step1 = all(c.sigma_holds for c in checks)
    informative = [c for c in checks if not c.d_below_actions]
    lem_slack = np.median([c.contraction_slack for c in informative]) if informative else float("nan")
    st_slack = np.median([c.sigma_slack for c in checks])
    vacuous = sum(c.contraction_rhs >= 1 for c in checks)
    defective = sorted({c.k for c in checks if c.defective_S})
    below = sorted({c.d for c in checks if c.d_below_actions})
    ev = (f"lemma holds at {sum(c.contraction_holds for c in checks)}/{len(checks)} (k, d) points, median slack "
          f"{lem_slack:.2g}x, and its right-hand side is >= 1 (vacuous for a stochastic matrix) at {vacuous}/{len(checks)}; "
          f"step-1 bound holds at {sum(c.sigma_holds for c in checks)}/{len(checks)}, median slack {st_slack:.2g}x; "
          f"kappa(S) from {min(c.kappa_S for c in checks):.2g} to {max(c.kappa_S for c in checks):.2g}; "
          f"defective P~^pi at k in {defective or 'none'}; d < |A| (lemma vacuous) at d in {below or 'none'}")
    return {"claim": 3, "verdict": HOLDS if (lemma and step1) else FAILS, "evidence": ev}


def discrete_claims(settings) -> list[dict]:
    """Claims 1 to 3 for a DiscreteSettings (fb_core.discrete.settings)."""
    from fb_core.discrete import check_bounds, make_grid_mdp, spectra_table

    rows = spectra_table(settings.env, settings.ks, settings.gammas, settings.resolution, settings.slip)
    mdp = make_grid_mdp(settings.env, settings.theory_resolution, settings.slip)
    checks = check_bounds(mdp, settings.theory_ks, settings.theory_ds, settings.theory_gamma)
    return [claim1(rows), claim2(rows), claim3(checks)]
