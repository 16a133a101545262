"""FB losses (shared/reference/fb-algorithm.md, "Losses"), per population member.

Notation: G members, K forward-ensemble copies, N batch rows; row i is a transition
(s_i, a_i, s'_i) with its z_i; gamma_i the member's nominal discount (terminations are not
cut: see fb_core/fb/agent.py).

- M_k[i, j] = F_k(s_i, a_i, z_i) . B(s'_j); T[i, j] = min_k Fbar_k(s'_i, a'_i, z_i) . Bbar(s'_j)
  with a'_i ~ pi(s'_i, z_i) (target networks, no gradient).
- FB loss = sum_k [ 1/2 mean_{i != j} (M_k[i, j] - gamma_i T[i, j])^2 - mean_i M_k[i, i] ].
  Its minimiser satisfies F(x)^T B(y) rho(y) = P(y | x) + gamma E[Fbar(x')^T Bbar(y)] rho(y),
  i.e. M^ = F B^T diag(rho) is the successor measure of the next state under the data
  distribution rho of the columns.
- Orthonormality of B: C = B B^T (N x N), L_orth = mean_{i != j} C_ij^2 - 2 mean_i C_ii, an
  unbiased estimate of ||E[B B^T] - I||_F^2 - d; we log `orth_error` = L_orth + d, the
  estimate of ||E[B B^T] - I||_F^2 (0 when B is orthonormal under the data distribution).
- Actor loss (TD3-style): -mean_i min_k F_k(s_i, a_i, z_i) . z_i, a_i ~ pi(s_i, z_i)
  reparameterised, F's parameters detached.
"""

from __future__ import annotations

import torch


def _offdiag_mask(N: int, device) -> torch.Tensor:
    return ~torch.eye(N, dtype=torch.bool, device=device)  # (N, N)


def fb_loss(M: torch.Tensor, T: torch.Tensor, discount: torch.Tensor):
    """M (G, K, N, N) with grad, T (G, N, N) target, discount (G, N) per row.
    Returns (loss (G,), offdiag (G,), diag (G,)): offdiag and diag are the means over K of
    1/2 mean_{i!=j}(M - gamma T)^2 and mean_i M_ii; loss = K * (offdiag - diag)."""
    G, K, N, _ = M.shape
    off = _offdiag_mask(N, M.device)
    diff = M - discount[:, None, :, None] * T[:, None]  # (G, K, N, N)
    offdiag = 0.5 * (diff.square() * off).sum(dim=(-2, -1)) / (N * (N - 1))  # (G, K)
    diag = M.diagonal(dim1=-2, dim2=-1).mean(dim=-1)  # (G, K)
    loss = (offdiag - diag).sum(dim=1)  # (G,)
    return loss, offdiag.mean(dim=1), diag.mean(dim=1)


def orth_loss(B: torch.Tensor):
    """B (G, N, d) -> (loss (G,), orth_error (G,)) as in the module docstring."""
    G, N, d = B.shape
    C = B @ B.transpose(1, 2)  # (G, N, N)
    off = _offdiag_mask(N, B.device)
    offdiag = (C.square() * off).sum(dim=(-2, -1)) / (N * (N - 1))  # (G,)
    diag = C.diagonal(dim1=-2, dim2=-1).mean(dim=-1)  # (G,)
    loss = offdiag - 2.0 * diag
    return loss, loss + d


def measure(F: torch.Tensor, B: torch.Tensor) -> torch.Tensor:
    """F (G, K, N, d), B (G, M, d) -> (G, K, N, M), entries F_k(row i) . B(col j)."""
    return torch.einsum("gknd,gmd->gknm", F, B)
