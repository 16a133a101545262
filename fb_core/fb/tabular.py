"""FB on a finite MDP with a fixed policy, against the exact successor representation.

Setting (issue "Correct against the exact SR"): state-action pairs x = (s, a) of a chain
P~^pi (SA x SA, from fb_core.discrete.policy_transition), one-hot inputs, so F and B are
tables F, B in R^{SA x d} (a linear layer on a one-hot is a row lookup). No actor and no z:
the policy is fixed. Transitions are sampled: x_i ~ rho (the data distribution over pairs,
uniform by default), x'_i ~ P~^pi(x_i, .).

Loss: the same `fb_loss` and `orth_loss` as the agent (fb_core/fb/losses.py; the orthonormality
loss in controllable_agent's form, the unbiased estimate of ||E[B B^T] - I||_F^2 - d, as before
issue 9: B is a free table here, not on the sphere, so the form's scale matters), with the
columns being the sampled pairs themselves: M[i, j] = F(x_i) . B(x_j), target
T[i, j] = Fbar(x'_i) . Bbar(x_j), positive pair the diagonal (x_i itself). Its fixed point is
F B^T diag(rho) = I + gamma P~^pi F B^T diag(rho), i.e. the SR M = (I - gamma P~^pi)^-1 of the
paper's Background (the agent's variant, with B on the successor s'_j, learns P~^pi M).

The data-distribution normalisation: the learned density is m(x, y) = F(x)^T B(y) with
respect to rho, so the model's SR matrix is

    M^ = F B^T diag(rho)      (SA x SA)

and the realisation error (paper, Definition "FB Realization Error") is

    eps_real = ||M^ - M||_2 - sigma_{d+1}(M)     (spectral norms, sigma_{d+1} = 0 if d >= SA).

The loss weights errors by rho(x) rho(y) (a weighted Frobenius norm); with rho uniform, the
best rank-d approximation in that norm is the truncated SVD, whose spectral error is exactly
sigma_{d+1}(M) (Eckart-Young-Mirsky), so eps_real -> 0 at the optimum of a direct regression;
the bootstrapped FB loss only approaches it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from fb_core.fb.losses import fb_loss, orth_loss


@dataclass(frozen=True)
class TabularFBResult:
    F: np.ndarray  # (SA, d)
    B: np.ndarray  # (SA, d)
    rho: np.ndarray  # (SA,) data distribution of the sampled pairs
    M_hat: np.ndarray  # (SA, SA) = F B^T diag(rho)
    losses: list  # FB loss every 100 steps


def train_tabular_fb(
    Pt: np.ndarray,
    gamma: float,
    d: int,
    *,
    steps: int = 3000,
    batch: int = 512,
    lr: float = 1e-2,
    tau: float = 0.05,
    orth_coef: float = 1.0,
    seed: int = 0,
    rho: np.ndarray | None = None,
    threads: int | None = 1,
) -> TabularFBResult:
    """Train tabular F, B on transitions sampled from the chain Pt (SA x SA, rows sum to 1).
    `threads`: torch CPU threads during training (restored after); the matrices are tiny, and
    one thread is the fastest (on a loaded 2-core machine, two were 10x slower)."""
    old_threads = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(int(threads))
    try:
        return _train_tabular_fb(Pt, gamma, d, steps, batch, lr, tau, orth_coef, seed, rho)
    finally:
        torch.set_num_threads(old_threads)


def _train_tabular_fb(Pt, gamma, d, steps, batch, lr, tau, orth_coef, seed, rho) -> TabularFBResult:
    n = Pt.shape[0]
    gen = torch.Generator().manual_seed(int(seed))
    rho_t = torch.full((n,), 1.0 / n, dtype=torch.float64) if rho is None else torch.as_tensor(rho, dtype=torch.float64)
    cdf = torch.as_tensor(np.cumsum(Pt, axis=1), dtype=torch.float64)  # (n, n) row CDFs
    cdf[:, -1] = 1.0 + 1e-9
    rho_cdf = torch.cumsum(rho_t, 0)
    rho_cdf[-1] = 1.0 + 1e-9
    F = torch.empty(n, d)
    B = torch.empty(n, d)
    torch.nn.init.normal_(F, std=1.0 / d**0.5, generator=gen)
    torch.nn.init.normal_(B, std=1.0, generator=gen)
    F.requires_grad_(True)
    B.requires_grad_(True)
    Fbar, Bbar = F.detach().clone(), B.detach().clone()
    opt = torch.optim.Adam([F, B], lr=lr)
    disc = torch.full((1, batch), float(gamma))  # (1, N)
    losses = []
    for step in range(int(steps)):
        u = torch.rand(2, batch, generator=gen, dtype=torch.float64)  # inverse-CDF sampling
        x = torch.searchsorted(rho_cdf, u[0], right=True).clamp_max(n - 1)  # (N,) pairs ~ rho
        xn = torch.searchsorted(cdf[x], u[1, :, None], right=True).squeeze(1).clamp_max(n - 1)  # (N,) successors
        with torch.no_grad():
            T = (Fbar[xn] @ Bbar[x].T)[None]  # (1, N, N)
        Bx = B[x]  # (N, d)
        M = (F[x] @ Bx.T)[None, None]  # (1, 1, N, N)
        l_fb, _, _ = fb_loss(M, T, disc)
        l_orth, _ = orth_loss(Bx[None], "controllable_agent")
        loss = (l_fb + orth_coef * l_orth).sum()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        with torch.no_grad():
            Fbar.lerp_(F, tau)
            Bbar.lerp_(B, tau)
        if step % 100 == 0:
            losses.append(float(l_fb.detach()))
    Fn = F.detach().double().numpy()
    Bn = B.detach().double().numpy()
    rho_np = rho_t.numpy()
    return TabularFBResult(F=Fn, B=Bn, rho=rho_np, M_hat=(Fn @ Bn.T) * rho_np[None, :], losses=losses)


def realisation_error(M_hat: np.ndarray, M: np.ndarray, d: int) -> dict:
    """eps_real = ||M^ - M||_2 - sigma_{d+1}(M), with ||M||_2 and sigma_{d+1} for scale."""
    sigma = np.linalg.svd(M, compute_uv=False)
    s_next = float(sigma[d]) if d < len(sigma) else 0.0
    err = float(np.linalg.norm(M_hat - M, 2))
    return {
        "error_2": err,
        "sigma_d1": s_next,
        "realisation_error": err - s_next,
        "norm_M": float(sigma[0]),
        "relative": (err - s_next) / float(sigma[0]),
    }


def realisation_sweep(
    env: str = "four-rooms",
    ds=(4, 8, 16, 32),
    ks=(1,),
    gamma: float = 0.9,
    resolution: int = 1,
    slip: float = 0.1,
    steps: int = 1000,
    batch: int = 512,
    lr: float = 2e-2,
    seed: int = 0,
) -> list[dict]:
    """Tabular FB against the exact SR for every (k, d): one row per pair with
    error_2 = ||M^ - M||_2, sigma_d1 = sigma_{d+1}(M), realisation_error, norm_M, relative."""
    from fb_core.discrete import (
        make_grid_mdp,
        policy_transition,
        repeat_transitions,
        successor_representation,
        uniform_policy,
    )

    mdp = make_grid_mdp(env, resolution=resolution, slip=slip)
    rows = []
    for k in ks:
        Pt = policy_transition(repeat_transitions(mdp.P, k), uniform_policy(mdp))
        M = successor_representation(Pt, gamma)
        for d in ds:
            res = train_tabular_fb(Pt, gamma, d, steps=steps, batch=batch, lr=lr, seed=seed)
            rows.append(
                {
                    "env": env,
                    "k": int(k),
                    "d": int(d),
                    "gamma": float(gamma),
                    "pairs": int(Pt.shape[0]),
                    **realisation_error(res.M_hat, M, d),
                }
            )
    return rows
