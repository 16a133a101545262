"""Action repetition, the policy-induced state-action chain and its successor representation.

Index convention: state-action pairs are state-major, (s, a) -> s * |A| + a.

Discounts: ``successor_representation(Pt, discount)`` takes the discount of the chain it is
given. In the paper's experiments (and on the spectra pages) gamma is the *nominal* discount,
the discount of the k-repeat MDP, so M = (I - gamma P~^pi)^-1 with the effective per-base-step
discount gamma_eff = gamma^(1/k). The paper's theory section instead starts from a base
discount gamma and gives the k-repeat MDP the discount gamma^k (Definition "Action-Repeat MDP");
fb_core.discrete.theory follows that convention.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from fb_core import validate


def repeat_transitions(P: np.ndarray, k: int) -> np.ndarray:
    """P_a^k for every action: (A, S, S) -> (A, S, S). k = 1 returns P itself (a copy)."""
    k = validate.positive_int("k", k)
    return np.stack([np.linalg.matrix_power(Pa, k) for Pa in P])


def policy_transition(Pk: np.ndarray, pi: np.ndarray) -> np.ndarray:
    """P~^pi[(s, a), (s', a')] = P_a^k(s, s') pi(a' | s'): (A, S, S), (S, A) -> (S A, S A)."""
    A, S, _ = Pk.shape
    sa_to_s = Pk.transpose(1, 0, 2).reshape(S * A, S)  # (S A, S): row (s, a) is P_a^k(s, .)
    return (sa_to_s[:, :, None] * pi[None, :, :]).reshape(S * A, S * A)


def successor_representation(Pt: np.ndarray, discount: float) -> np.ndarray:
    """M = (I - discount * Pt)^-1 by a linear solve, shape (n, n)."""
    discount = validate.discount(discount)
    n = Pt.shape[0]
    return scipy.linalg.solve(np.eye(n) - discount * Pt, np.eye(n), check_finite=False)


def effective_discount(gamma: float, k: int) -> float:
    """The per-base-step discount of a nominal (k-repeat) discount: gamma_eff = gamma^(1/k)."""
    return float(gamma) ** (1.0 / int(k))


def effective_horizon(gamma: float, k: int) -> float:
    """The effective horizon in base steps, 1 / (1 - gamma^(1/k))."""
    return 1.0 / (1.0 - effective_discount(gamma, k))


def state_occupancy(M: np.ndarray, num_actions: int) -> np.ndarray:
    """Sum M over the successor's action: (S A, S A) -> (S A, S), rows (s, a), columns s'."""
    n = M.shape[0]
    return M.reshape(n, n // num_actions, num_actions).sum(axis=2)


def sr_row_grid(M: np.ndarray, mdp, start_state: int) -> np.ndarray:
    """The SR row of a start state as a grid: occupancy of each s', mean over the start action."""
    A = mdp.num_actions
    occ = state_occupancy(M, A)  # (S A, S)
    row = occ[start_state * A : (start_state + 1) * A].mean(axis=0)  # (S,)
    return mdp.to_grid(row)


def q_grid(M: np.ndarray, mdp, goal_state: int) -> np.ndarray:
    """Q = M r for the reward r(s, a) = 1 at the goal state (any action), mean over actions, as a grid."""
    A = mdp.num_actions
    r = np.zeros(M.shape[0])
    r[goal_state * A : (goal_state + 1) * A] = 1.0
    q = (M @ r).reshape(-1, A).mean(axis=1)  # (S,)
    return mdp.to_grid(q)
