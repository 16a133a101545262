"""FB losses (docs/fb-algorithm.md, "Losses"), per population member.

Notation: G members, K forward-ensemble copies, N batch rows; row i is a transition
(s_i, a_i, s'_i) with its z_i; gamma_i the member's nominal discount (terminations are not
cut: see fb_core/fb/agent.py).

- M_k[i, j] = F_k(s_i, a_i, z_i) . B(s'_j); T[i, j] = agg_k Fbar_k(s'_i, a'_i, z_i) . Bbar(s'_j)
  with a'_i ~ pi(s'_i, z_i) (target networks, no gradient); agg = mean (Meta Motivo's
  configuration) or min (controllable_agent), `AgentHParams.fb_target_agg`.
- FB loss = sum_k [ 1/2 mean_{i != j} (M_k[i, j] - gamma_i T[i, j])^2 - mean_i M_k[i, i] ].
  Its minimiser satisfies F(x)^T B(y) rho(y) = P(y | x) + gamma E[Fbar(x')^T Bbar(y)] rho(y),
  i.e. M^ = F B^T diag(rho) is the successor measure of the next state under the data
  distribution rho of the columns. (Meta Motivo's diagonal term is -mean_i (M_ii - gamma_i
  T_ii): the same gradient, its value is higher by gamma mean_i T_ii per member.)
- Orthonormality of B: C = B B^T (N x N). form 'controllable_agent': L_orth = mean_{i != j}
  C_ij^2 - 2 mean_i C_ii, an unbiased estimate of ||E[B B^T] - I||_F^2 - d; form 'metamotivo'
  (the paper's code base): half of it, 1/2 mean_{i != j} C_ij^2 - mean_i C_ii. We log
  `orth_error`, the estimate of ||E[B B^T] - I||_F^2 (0 when B is orthonormal under the data
  distribution), whatever the form.
- Actor loss (TD3-style): -mean_i min_k F_k(s_i, a_i, z_i) . z_i, a_i ~ pi(s_i, z_i)
  reparameterised, F's parameters detached.

Two forms of the FB and orthonormality losses, the same functions in exact arithmetic:
'dense' (`fb_loss`, `orth_loss`: the N x N matrices M, T and C) and 'gram' (`fb_loss_gram`,
`orth_loss_gram`: d x d Gram products, for a target that is a product, the ensemble mean).
`fb_losses` is the one entry point of the update; `LOSS_FORMS` its choices. A new term goes into
the dense form first; tests/test_fb_loss_forms.py then says whether the Gram form still equals it.
"""

from __future__ import annotations

from typing import NamedTuple

import torch

from fb_core.fb.layers import bmm


def fb_loss(
    M: torch.Tensor,
    T: torch.Tensor,
    discount: torch.Tensor,
    M_diag: torch.Tensor | None = None,
    T_diag: torch.Tensor | None = None,
):
    """M (G, K, N, N) with grad, T (G, N, N) target, discount (G, N) per row; optionally the
    diagonals M_diag (G, K, N) (computed as F_i . B_i, cheaper to differentiate than
    M.diagonal()) and T_diag (G, N).
    Returns (loss (G,), offdiag (G,), diag (G,)): offdiag and diag are the means over K of
    1/2 mean_{i!=j}(M - gamma T)^2 and mean_i M_ii; loss = K * (offdiag - diag).
    The off-diagonal sum is computed as the full sum minus the diagonal's (no N x N mask)."""
    G, K, N, _ = M.shape
    if M_diag is None:
        M_diag = M.diagonal(dim1=-2, dim2=-1)
    if T_diag is None:
        T_diag = T.diagonal(dim1=-2, dim2=-1)
    gT = discount[:, :, None] * T  # (G, N, N)
    diff = M - gT[:, None]  # (G, K, N, N)
    ddiff = M_diag - (discount * T_diag)[:, None]  # (G, K, N)
    off_sum = diff.square().sum(dim=(-2, -1)) - ddiff.square().sum(dim=-1)  # (G, K)
    offdiag = 0.5 * off_sum / (N * (N - 1))  # (G, K)
    diag = M_diag.mean(dim=-1)  # (G, K)
    loss = (offdiag - diag).sum(dim=1)  # (G,)
    return loss, offdiag.mean(dim=1), diag.mean(dim=1)


ORTH_FORMS = ("metamotivo", "controllable_agent")


def orth_loss(B: torch.Tensor, form: str = "metamotivo", precision: str = "fp32"):
    """B (G, N, d) -> (loss (G,), orth_error (G,)) as in the module docstring."""
    G, N, d = B.shape
    C = bmm(B, B.transpose(1, 2), precision=precision)  # (G, N, N)
    c_diag = B.square().sum(-1)  # (G, N) = C_ii
    return _orth_from(C.square().sum(dim=(-2, -1)), c_diag, N, d, form)


def _orth_from(c2: torch.Tensor, c_diag: torch.Tensor, N: int, d: int, form: str):
    """The orthonormality loss and error from sum_ij C_ij^2 (G,) and C's diagonal (G, N)."""
    offdiag = (c2 - c_diag.square().sum(-1)) / (N * (N - 1))  # (G,)
    diag = c_diag.mean(dim=-1)  # (G,)
    full = offdiag - 2.0 * diag  # controllable_agent's form
    if form == "controllable_agent":
        loss = full
    elif form == "metamotivo":
        loss = 0.5 * offdiag - diag
    else:
        raise ValueError(f"invalid orth form {form!r}: choose from {ORTH_FORMS}")
    return loss, full.detach() + d


def measure(F: torch.Tensor, B: torch.Tensor, precision: str = "fp32") -> torch.Tensor:
    """F (G, K, N, d), B (G, M, d) -> (G, K, N, M), entries F_k(row i) . B(col j)."""
    G, K, N, d = F.shape
    return bmm(F.reshape(G, K * N, d), B.transpose(1, 2), precision=precision).view(G, K, N, B.shape[1])


def measure_diag(F: torch.Tensor, B: torch.Tensor) -> torch.Tensor:
    """The diagonal of `measure` for M = N: F (G, K, N, d), B (G, N, d) -> (G, K, N)."""
    return (F * B.unsqueeze(1)).sum(-1)


def fb_loss_gram(F: torch.Tensor, B: torch.Tensor, Ft: torch.Tensor, Bt: torch.Tensor, discount: torch.Tensor):
    """`fb_loss` for the ensemble-mean target T = Ft Bt^T (fb_target_agg 'mean') without an
    N x N matrix. With M_k = F_k B^T and D = diag(discount),

        sum_ij (M_k - D T)_ij^2 = <F_k^T F_k, B^T B> - 2 <F_k^T D Ft, B^T Bt> + <Ft^T D^2 Ft, Bt^T Bt>

    (<X, Y> = sum_ab X_ab Y_ab over d x d Gram matrices): O(N d^2) work instead of O(N^2 d),
    and no elementwise pass over N x N entries (at the reduced sizes, G = 7, the loss and its
    backward took 26 ms in the N x N form and 8 ms in this one). The same loss and gradient in
    exact arithmetic; other fp32 roundings (about 1e-7 relative, tests/test_fb.py). The Gram
    matrices are fp32 products whatever the update's precision: the three terms nearly cancel.

    F (G, K, N, d) and B (G, N, d) with grad; Ft (G, N, d) the ensemble mean of the target F,
    Bt (G, N, d) the target B (no grad); discount (G, N). Returns (loss (G,), offdiag (G,),
    diag (G,), the mean of M over k, i, j (G,)) as `fb_loss` (+ the logged `fb_mean`)."""
    G, K, N, d = F.shape
    Ft_d = discount[:, :, None] * Ft  # (G, N, d) rows of D Ft
    Bt_T = Bt.transpose(1, 2)  # (G, d, N)
    F2 = F.reshape(G * K, N, d)
    gF = bmm(F2.transpose(1, 2), F2).view(G, K, d, d)  # F_k^T F_k
    gFD = bmm(F.transpose(2, 3).reshape(G, K * d, N), Ft_d).view(G, K, d, d)  # F_k^T D Ft
    gB = bmm(B.transpose(1, 2), B)  # (G, d, d) B^T B
    gBBt = bmm(B.transpose(1, 2), Bt)  # (G, d, d) B^T Bt
    gT = bmm(Ft_d.transpose(1, 2), Ft_d) * bmm(Bt_T, Bt)  # (G, d, d), sums to ||D T||^2
    full = (
        (gF * gB[:, None]).sum(dim=(-2, -1))
        - 2.0 * (gFD * gBBt[:, None]).sum(dim=(-2, -1))
        + gT.sum(dim=(-2, -1))[:, None]
    )  # (G, K) sum_ij (M_k - D T)_ij^2
    M_diag = (F * B.unsqueeze(1)).sum(-1)  # (G, K, N)
    ddiff = M_diag - (discount * (Ft * Bt).sum(-1))[:, None]  # (G, K, N)
    off_sum = full - ddiff.square().sum(dim=-1)  # (G, K)
    offdiag = 0.5 * off_sum / (N * (N - 1))  # (G, K)
    diag = M_diag.mean(dim=-1)  # (G, K)
    loss = (offdiag - diag).sum(dim=1)  # (G,)
    with torch.no_grad():
        m_mean = (F.sum(2) * B.sum(1).unsqueeze(1)).sum(-1).mean(1) / (N * N)  # (G,) mean of M
    return loss, offdiag.mean(dim=1), diag.mean(dim=1), m_mean


def orth_loss_gram(B: torch.Tensor, form: str = "metamotivo"):
    """`orth_loss` without the N x N matrix C = B B^T: sum_ij C_ij^2 = ||B^T B||_F^2 (fp32
    products, as in `fb_loss_gram`)."""
    G, N, d = B.shape
    c_diag = B.square().sum(-1)  # (G, N) = C_ii
    c2 = bmm(B.transpose(1, 2), B).square().sum(dim=(-2, -1))  # (G,) sum_ij C_ij^2
    return _orth_from(c2, c_diag, N, d, form)


#: The loss forms of the update: 'auto' (the Gram form under the mean target, the dense form
#: under the min target, which is no product: what every run so far trained), 'dense' (N x N
#: matrices under every target aggregate) and 'gram' (d x d products; the mean target only).
LOSS_FORMS = ("auto", "dense", "gram")
FB_TARGET_AGGS = ("mean", "min")


class FBLosses(NamedTuple):
    """The FB and orthonormality losses of one chunk of members, each (g,): `fb` and `orth` with
    their gradients, the rest detached (the logged metrics)."""

    fb: torch.Tensor  # FB loss = K (offdiag - diag)
    offdiag: torch.Tensor  # mean over K of 1/2 mean_{i != j} (M - gamma T)^2
    diag: torch.Tensor  # mean over K of mean_i M_ii
    fb_mean: torch.Tensor  # mean of M over k, i, j
    orth: torch.Tensor  # the orthonormality loss of `orth_form`
    orth_error: torch.Tensor  # the estimate of ||E[B B^T] - I||_F^2


def loss_form_of(agg: str, form: str) -> str:
    """The form ('dense' | 'gram') that `fb_losses` computes for a target aggregate and a form."""
    if agg not in FB_TARGET_AGGS:
        raise ValueError(f"invalid fb_target_agg {agg!r}: choose from {FB_TARGET_AGGS}")
    if form not in LOSS_FORMS:
        raise ValueError(f"invalid loss_form {form!r}: choose from {LOSS_FORMS}")
    if form == "auto":
        return "gram" if agg == "mean" else "dense"
    if form == "gram" and agg != "mean":
        raise ValueError(f"loss_form 'gram' needs the mean target (a product of F and B), not {agg!r}: use 'dense'")
    return form


def fb_losses(
    F: torch.Tensor,
    B: torch.Tensor,
    Ft: torch.Tensor,
    Bt: torch.Tensor,
    discount: torch.Tensor,
    *,
    agg: str = "mean",
    form: str = "auto",
    orth_form: str = "metamotivo",
    precision: str = "fp32",
) -> FBLosses:
    """The FB and orthonormality losses of the update (docs/fb-algorithm.md, "Losses").
    F (g, K, N, d) and B (g, N, d) online, with grad; Ft (g, K, N, d) and Bt (g, N, d) the
    targets' (no grad); discount (g, N); agg the target's aggregate over K ('mean' | 'min');
    form one of `LOSS_FORMS`. The dense products run in `precision`, the Gram ones in fp32."""
    if loss_form_of(agg, form) == "gram":  # T = (mean_k Fbar_k) . Bbar: d x d Gram matrices, no N x N matrix
        l_fb, offdiag, diag, fb_mean = fb_loss_gram(F, B, Ft.mean(dim=1), Bt, discount)
        return FBLosses(l_fb, offdiag, diag, fb_mean, *orth_loss_gram(B, orth_form))
    with torch.no_grad():  # T = agg_k Fbar_k . Bbar (g, N, N) and its diagonal (g, N)
        T, T_diag = measure(Ft, Bt, precision), measure_diag(Ft, Bt)  # (g, K, N, N), (g, K, N)
        T, T_diag = (T.mean(dim=1), T_diag.mean(dim=1)) if agg == "mean" else (T.amin(dim=1), T_diag.amin(dim=1))
    M = measure(F, B, precision)  # (g, K, N, N)
    l_fb, offdiag, diag = fb_loss(M, T, discount, measure_diag(F, B), T_diag)
    return FBLosses(l_fb, offdiag, diag, M.detach().mean(dim=(1, 2, 3)), *orth_loss(B, orth_form, precision))
