"""Numerical checks of the paper's two spectral bounds on a discrete MDP.

Convention (the paper's theory section): a base discount gamma; the k-repeat MDP has discount
gamma^k and SR M~ = (I - gamma^k P~^pi)^-1.

1. Lemma "Eigenvalue Contraction":
       |lambda_{d+1}(P~^pi)| <= C_rep |lambda_{d+1}(P_A)|^k,
       C_rep = (2 |S||A| - 1) kappa(S) kappa(U) sqrt(|A|),
   with P_A = diag(P_a1, ..., P_a|A|) the block-diagonal one-step action matrices, S the
   eigenvector matrix of P~^pi and U = diag(U_a) that of P_A. Eigenvalues are ordered by
   non-increasing modulus, lambda_{d+1} is the (d+1)-th (1-based).
2. Step 1 of the proof of the optimality-gap lemma:
       sigma_{d+1}(M~) <= kappa(S) / (1 - gamma^k |lambda_{d+1}(P~^pi)|).

kappa is the 2-norm condition number of the eigenvector matrix returned by LAPACK (unit-norm
columns); it is basis dependent, and another scaling of the eigenvectors can only change the
constants, not the measured left-hand sides. The assumptions can fail:
- a defective (non-diagonalisable) matrix has no invertible eigenvector matrix; we flag it when
  kappa exceeds ``DEFECTIVE_KAPPA`` (the bound is then vacuous in floating point);
- d < |A|: P_A has at least |A| unit eigenvalues (each block is row-stochastic), so
  |lambda_{d+1}(P_A)| = 1 and the contraction bound cannot decay with k.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import scipy.linalg

from fb_core.discrete.gridworld import GridMDP, uniform_policy
from fb_core.discrete.spectra import singular_values
from fb_core.discrete.sr import policy_transition, repeat_transitions, successor_representation

#: Eigenvector condition numbers above this mark the matrix as numerically defective.
DEFECTIVE_KAPPA = 1e12


@dataclass(frozen=True)
class Eigen:
    """Eigenvalues sorted by non-increasing modulus and the eigenvector condition number."""

    values: np.ndarray  # (n,) complex
    kappa: float  # cond_2 of the eigenvector matrix (inf if singular)

    @property
    def moduli(self) -> np.ndarray:
        return np.abs(self.values)

    @property
    def defective(self) -> bool:
        return not np.isfinite(self.kappa) or self.kappa > DEFECTIVE_KAPPA


def eigen(A: np.ndarray) -> Eigen:
    w, V = scipy.linalg.eig(A, check_finite=False)
    order = np.argsort(-np.abs(w), kind="stable")
    with np.errstate(all="ignore"):
        kappa = float(np.linalg.cond(V))
    return Eigen(values=w[order], kappa=kappa if np.isfinite(kappa) else float("inf"))


def block_eigen(P: np.ndarray) -> Eigen:
    """Eigen-decomposition of P_A = diag(P_a): the union of the blocks' eigenvalues, and
    kappa(U) of the block-diagonal U = diag(U_a), whose singular values are the union of the
    blocks' (so kappa(U) = max over all blocks' singular values / min over them)."""
    values, singulars = [], []
    for Pa in P:
        w, V = scipy.linalg.eig(Pa, check_finite=False)
        values.append(w)
        singulars.append(scipy.linalg.svdvals(V))
    w = np.concatenate(values)
    s = np.concatenate(singulars)  # the singular values of the block-diagonal U are the union
    order = np.argsort(-np.abs(w), kind="stable")
    with np.errstate(all="ignore"):
        kappa = float(s.max() / s.min()) if s.min() > 0 else float("inf")
    return Eigen(values=w[order], kappa=kappa)


@dataclass(frozen=True)
class BoundCheck:
    """Both bounds for one (k, d, gamma)."""

    k: int
    d: int
    gamma: float  # base discount; the k-repeat MDP uses gamma^k
    lambda_pt: float  # |lambda_{d+1}(P~^pi)|, measured
    lambda_pa: float  # |lambda_{d+1}(P_A)|, one-step
    kappa_S: float
    kappa_U: float
    c_rep: float
    contraction_rhs: float  # C_rep |lambda_{d+1}(P_A)|^k
    contraction_holds: bool
    contraction_slack: float  # rhs / lhs (how loose; inf when lhs = 0)
    sigma_m: float  # sigma_{d+1}(M~), measured
    sigma_rhs: float  # kappa(S) / (1 - gamma^k |lambda_{d+1}(P~^pi)|)
    sigma_holds: bool
    sigma_slack: float  # rhs / lhs
    defective_S: bool
    defective_U: bool
    d_below_actions: bool  # d < |A|: the contraction bound is vacuous

    def as_dict(self) -> dict:
        return asdict(self)


def _ratio(rhs: float, lhs: float) -> float:
    return float(rhs / lhs) if lhs > 0 else float("inf")


def check_bounds(mdp: GridMDP, ks, ds, gamma: float, pi: np.ndarray | None = None) -> list[BoundCheck]:
    """Evaluate both bounds for every k in ks and d in ds (base discount gamma)."""
    pi = uniform_policy(mdp) if pi is None else pi
    S, A = mdp.num_states, mdp.num_actions
    N = S * A
    pa = block_eigen(mdp.P)
    rows = []
    tol = 1e-9  # floating-point slack when comparing the two sides
    for k in ks:
        Pt = policy_transition(repeat_transitions(mdp.P, k), pi)
        ept = eigen(Pt)
        sig = singular_values(successor_representation(Pt, gamma**k))
        for d in ds:
            lam_pt = float(ept.moduli[d])
            lam_pa = float(pa.moduli[d])
            c_rep = (2 * N - 1) * ept.kappa * pa.kappa * np.sqrt(A)
            c_rhs = c_rep * lam_pa**k
            s_lhs = float(sig[d])
            s_rhs = ept.kappa / (1.0 - gamma**k * lam_pt)
            rows.append(
                BoundCheck(
                    k=int(k),
                    d=int(d),
                    gamma=float(gamma),
                    lambda_pt=lam_pt,
                    lambda_pa=lam_pa,
                    kappa_S=ept.kappa,
                    kappa_U=pa.kappa,
                    c_rep=float(c_rep),
                    contraction_rhs=float(c_rhs),
                    contraction_holds=bool(lam_pt <= c_rhs * (1 + tol) + tol),
                    contraction_slack=_ratio(c_rhs, lam_pt),
                    sigma_m=s_lhs,
                    sigma_rhs=float(s_rhs),
                    sigma_holds=bool(s_lhs <= s_rhs * (1 + tol) + tol),
                    sigma_slack=_ratio(s_rhs, s_lhs),
                    defective_S=ept.defective,
                    defective_U=pa.defective,
                    d_below_actions=bool(d < A),
                )
            )
    return rows
