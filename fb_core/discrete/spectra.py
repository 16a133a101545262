"""Spectral metrics of a matrix, exactly as in the paper's appendix "Spectral Metrics".

- stable rank: SRank(M) = ||M||_F^2 / ||M||_2^2 = sum_i sigma_i^2 / sigma_1^2
- normalised spectral entropy: NSE(M) = -sum_i p_i log p_i / log(beta), p_i = sigma_i^2 / sum_j sigma_j^2,
  beta the number of singular values (terms with p_i = 0 contribute 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg


def singular_values(M: np.ndarray) -> np.ndarray:
    """All singular values, descending."""
    return scipy.linalg.svdvals(M, check_finite=False)


def stable_rank(sigma: np.ndarray) -> float:
    sigma = np.asarray(sigma, dtype=np.float64)
    return float(np.sum(sigma**2) / sigma[0] ** 2)


def spectral_entropy(sigma: np.ndarray) -> float:
    """Normalised spectral entropy in [0, 1]; 0 for a single singular value."""
    sigma = np.asarray(sigma, dtype=np.float64)
    beta = sigma.size
    if beta < 2:
        return 0.0
    p = sigma**2 / np.sum(sigma**2)
    p = p[p > 0]
    return float(-np.sum(p * np.log(p)) / np.log(beta))


def truncated_svd(M: np.ndarray, rank: int) -> np.ndarray:
    """The best rank-r approximation of M (Eckart-Young-Mirsky), by truncated SVD."""
    U, s, Vt = scipy.linalg.svd(M, full_matrices=False, check_finite=False)
    return (U[:, :rank] * s[:rank]) @ Vt[:rank]


@dataclass(frozen=True)
class Spectrum:
    """The spectrum of one SR and its two effective-rank metrics."""

    singular_values: np.ndarray  # all singular values, descending
    stable_rank: float
    nse: float  # normalised spectral entropy


def spectrum(M: np.ndarray) -> Spectrum:
    s = singular_values(M)
    return Spectrum(singular_values=s, stable_rank=stable_rank(s), nse=spectral_entropy(s))
