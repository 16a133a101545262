"""Diagnostics of a population, computed at each evaluation on a batch of `diag_batch` replay
transitions (s_i, a_i, s'_i) drawn per member from a generator seeded by (seed, step), so
they do not perturb training. Definitions (also in the book):

Bellman errors, for the evaluation goals. Row i gets the goal g_e of evaluation episode
e = i mod E and z_i = proj(B(g_e)). Q(s, a) = min_k F_k(s, a, z_i) . z_i (the aggregation
the actor maximises). FB's implicit reward for z (the reward whose z_R = E_rho[B r] is z) is
r_z(s') = B(s')^T Sigma^+ z with Sigma = mean_j B(s'_j) B(s'_j)^T over the batch (the
Moore-Penrose inverse). The one-step Bellman residual of Q for that reward is

    delta_i = Q(s_i, a_i) - r_{z_i}(s'_i) - gamma * Q(s'_i, mu(s'_i, z_i))

(gamma the nominal discount of the k-repeat MDP, mu the deterministic actor).
- absolute Bellman error   = mean_i |delta_i|
- normalised Bellman error = mean_i |delta_i| / mean_i |Q(s_i, a_i)|
- mean_abs_q               = mean_i |Q(s_i, a_i)|

Effective rank of F B^T (paper, appendix "Spectral Metrics", continuous setting): the same
replay transitions (collected by the training exploration protocol), ONE z ~ proj(N(0, I))
shared by all rows, Mhat[i, j] = mean_k F_k(s_i, a_i, z) . B(s'_j) (N x N), each row
softmax-normalised and scaled to sum to 1 / (1 - gamma), then its singular values sigma:
- stable_rank      = sum_i sigma_i^2 / sigma_1^2
- spectral_entropy = -sum_i p_i log p_i / log(beta), p_i = sigma_i^2 / sum_j sigma_j^2,
  beta = the number of singular values (N).
Also logged: fb_row_mean, the mean of the raw Mhat (expected about 1 / (1 - gamma) when the
columns follow the data distribution; logged, not a pass/fail, see docs/fb-algorithm.md).
"""

from __future__ import annotations

import torch

from fb_core.fb.layers import bmm, one_thread, project
from fb_core.fb.losses import measure
from fb_core.fb.networks import actor_mean, backward_net, forward_net, q_value


def spectral_metrics(M: torch.Tensor, gamma: torch.Tensor) -> dict[str, torch.Tensor]:
    """M (G, N, N) raw F B^T, gamma (G,) -> stable rank and normalised entropy (G,) of the
    row-softmax-normalised matrix (rows summing to 1 / (1 - gamma))."""
    Mn = torch.softmax(M.double(), dim=-1) / (1.0 - gamma.double())[:, None, None]
    with one_thread():  # LAPACK's roundings depend on the thread count
        sigma = torch.linalg.svdvals(Mn)  # (G, N) descending
    s2 = sigma.square()
    stable = s2.sum(-1) / s2[:, 0]
    p = s2 / s2.sum(-1, keepdim=True)
    ent = -(p * torch.log(p.clamp_min(1e-300))).sum(-1) / torch.log(torch.tensor(float(sigma.shape[-1]), dtype=p.dtype))
    return {"stable_rank": stable.float(), "spectral_entropy": ent.float()}


@torch.no_grad()
def compute_diagnostics(
    model,
    gamma: torch.Tensor,
    obs_f: torch.Tensor,
    action: torch.Tensor,
    next_f: torch.Tensor,
    goal_f: torch.Tensor,
    z_spec_normal: torch.Tensor,
) -> dict[str, torch.Tensor]:
    """model: FBModel; gamma (G,); obs_f/next_f (G, N, o) features; action (G, N, 2);
    goal_f (G, E, o) features of the evaluation goals; z_spec_normal (G, d) standard normals.
    Returns name -> (G,) tensors (inference: fp32 products)."""
    p = model.params
    G, N, _ = obs_f.shape
    E = goal_f.shape[1]
    z_goal = project(backward_net(p["B"], goal_f))  # (G, E, d)
    z = z_goal[:, torch.arange(N) % E]  # (G, N, d)
    q_sa = q_value(forward_net(p["F"], obs_f, action, z), z, "min")  # (G, N)
    a_next = actor_mean(p["actor"], next_f, z)  # (G, N, 2)
    q_next = q_value(forward_net(p["F"], next_f, a_next, z), z, "min")  # (G, N)
    Bn = backward_net(p["B"], next_f).double()  # (G, N, d)
    sigma = bmm(Bn.transpose(1, 2), Bn) / N  # (G, d, d)
    with one_thread():  # LAPACK's roundings depend on the thread count
        w = bmm(torch.linalg.pinv(sigma, hermitian=True), z.double().transpose(1, 2))  # (G, d, N)
    r = (Bn * w.transpose(1, 2)).sum(-1).float()  # (G, N) r_{z_i}(s'_i)
    delta = q_sa - r - gamma[:, None] * q_next
    abs_q = q_sa.abs().mean(-1)
    bellman = delta.abs().mean(-1)
    zs = project(z_spec_normal)[:, None, :].expand(G, N, -1)  # (G, N, d), one z per member
    M = measure(forward_net(p["F"], obs_f, action, zs), backward_net(p["B"], next_f)).mean(1)  # (G, N, N)
    out = {
        "bellman_error": bellman,
        "normalized_bellman_error": bellman / abs_q.clamp_min(1e-12),
        "mean_abs_q": abs_q,
        "fb_row_mean": M.mean(dim=(1, 2)),
        "fb_diag_mean": M.diagonal(dim1=1, dim2=2).mean(-1),
    }
    out.update(spectral_metrics(M, gamma))
    return out
