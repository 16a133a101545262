"""Adam over a population: flat parameters (G, P) with per-member learning rates, per-member
step counts and a mask of active members (diverged members are frozen: neither their
parameters nor their moments change). Elementwise only, so a member's update does not
depend on the other members. No weight decay (both references)."""

from __future__ import annotations

import torch


class AdamState:
    """The moments and step counts of one parameter group of G members: lr (G,), t (G,)
    steps taken, m and v (G, P) like the group's flat parameters."""

    def __init__(self, flat: torch.Tensor, lr: torch.Tensor, betas=(0.9, 0.999), eps: float = 1e-8):
        self.lr = lr  # (G,)
        self.b1, self.b2 = betas
        self.eps = eps
        self.t = torch.zeros(lr.shape[0], device=lr.device)  # (G,)
        self.m = torch.zeros_like(flat, memory_format=torch.contiguous_format).detach()  # (G, P)
        self.v = torch.zeros_like(self.m)  # (G, P)


@torch.no_grad()
def adam_step(
    states: list[AdamState], params: list[torch.Tensor], grads: list[torch.Tensor], active: torch.Tensor
) -> None:
    """One Adam step of several groups at once, in place (PyTorch's foreach-Adam form):

        m <- lerp(m, g, 1 - b1);  v <- v * b2 + (1 - b2) g^2
        p <- p - (lr sqrt(bc2) / bc1) * m / (sqrt(v) + eps sqrt(bc2))

    params[i], grads[i] (consumed: overwritten) (G, P) tensors of the group of states[i];
    active (G,) bool. About 10 passes over the parameters; no host sync. A frozen member
    (active False): gradient zeroed, lerp weight 0 and v factor 1 (moments unchanged), step 0
    (the divisor becomes inf, so the update is exactly 0)."""
    o0 = states[0]
    b1, b2, eps = o0.b1, o0.b2, o0.eps
    steps = [o.t for o in states]
    torch._foreach_add_(steps, [active.to(o0.t.dtype)] * len(steps))
    bc1 = torch._foreach_pow(b1, steps)
    bc2 = torch._foreach_pow(b2, steps)
    torch._foreach_neg_(bc1)
    torch._foreach_neg_(bc2)
    torch._foreach_add_(bc1, 1.0)
    torch._foreach_add_(bc2, 1.0)
    torch._foreach_clamp_min_(bc1, 1e-30)
    torch._foreach_clamp_min_(bc2, 1e-30)
    sq2 = torch._foreach_sqrt(bc2)  # (G,) each
    lr = [torch.where(active, o.lr, torch.zeros_like(o.lr)) for o in states]
    step = torch._foreach_div(torch._foreach_mul(lr, sq2), bc1)  # lr sqrt(bc2) / bc1, 0 if frozen
    eps_eff = torch._foreach_mul(sq2, eps)
    zero, one = torch.zeros((), device=active.device), torch.ones((), device=active.device)
    c1 = torch.where(active, torch.full_like(zero, 1.0 - b1), zero)[:, None]  # (G, 1)
    d2 = torch.where(active, torch.full_like(one, b2), one)[:, None]  # (G, 1)
    frozen = ~active[:, None]  # (G, 1)
    for g in grads:
        g.masked_fill_(frozen, 0.0)
    m, v, n = [o.m for o in states], [o.v for o in states], len(states)
    torch._foreach_lerp_(m, grads, [c1] * n)
    torch._foreach_mul_(v, [d2] * n)
    torch._foreach_addcmul_(v, grads, grads, 1.0 - b2)
    den = torch._foreach_sqrt(v)
    torch._foreach_add_(den, [x[:, None] for x in eps_eff])
    torch._foreach_div_(den, [x[:, None] for x in step])
    torch._foreach_addcdiv_(params, m, den, -1.0)
