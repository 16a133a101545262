"""Adam over a population: parameters (G, K, ...) with per-member learning rates, per-member
step counts and a mask of active members (diverged members are frozen: neither their
parameters nor their moments change). Elementwise only, so a member's update does not
depend on the other members. No weight decay (reference)."""

from __future__ import annotations

import torch


class BatchedAdam:
    def __init__(self, params: dict[str, torch.Tensor], lr: torch.Tensor, betas=(0.9, 0.999), eps: float = 1e-8):
        self.params = params  # name -> (G, K, ...) leaf tensors (updated in place)
        self.lr = lr  # (G,)
        self.b1, self.b2 = betas
        self.eps = eps
        G = lr.shape[0]
        self.t = torch.zeros(G, device=lr.device)  # (G,) steps taken per member
        self.m = {n: torch.zeros_like(p) for n, p in params.items()}
        self.v = {n: torch.zeros_like(p) for n, p in params.items()}

    @torch.no_grad()
    def step(self, grads: dict[str, torch.Tensor], active: torch.Tensor, all_active: bool | None = None) -> None:
        """grads: name -> (G, K, ...); active (G,) bool; all_active: bool(active.all()) if the
        caller knows it (saves a host-device sync per optimiser)."""
        if all_active is None:
            all_active = bool(active.all())  # fast path without masks
        self.t = self.t + active.to(self.t.dtype)
        bc1 = (1.0 - self.b1 ** self.t).clamp_min(1e-30)  # (G,)
        bc2 = (1.0 - self.b2 ** self.t).clamp_min(1e-30)  # (G,)
        for n, p in self.params.items():
            g = grads[n]
            view = (-1,) + (1,) * (p.dim() - 1)
            # the same arithmetic on both paths, so masking never changes an active member's numbers
            m = self.m[n] * self.b1 + g * (1.0 - self.b1)
            v = self.v[n] * self.b2 + (g * g) * (1.0 - self.b2)
            upd = (self.lr / bc1).view(view) * m / ((v / bc2.view(view)).sqrt() + self.eps)
            if all_active:
                p.sub_(upd)
            else:
                a = active.view(view)
                m = torch.where(a, m, self.m[n])
                v = torch.where(a, v, self.v[n])
                p.copy_(torch.where(a, p - upd, p))
            self.m[n], self.v[n] = m, v

    def state(self) -> dict:
        return {"t": self.t, "m": self.m, "v": self.v}

    def load_state(self, state: dict) -> None:
        self.t = state["t"].to(self.t.device)
        for n in self.params:
            self.m[n] = state["m"][n].to(self.m[n].device)
            self.v[n] = state["v"][n].to(self.v[n].device)


@torch.no_grad()
def foreach_step(opts: list[BatchedAdam], params: list[torch.Tensor], grads: list[torch.Tensor],
                 active: torch.Tensor) -> None:
    """One Adam step of several `BatchedAdam`s at once, in place, with `torch._foreach_*`
    over their (G, P) flat tensors `params` (the same objects as each optimiser's
    params["flat"]) and `grads` (consumed: overwritten). The same arithmetic as
    `BatchedAdam.step` for active members (bit for bit on CPU); a frozen member (active
    False) keeps its parameters and moments: its gradient is zeroed and its coefficients are
    (b1, 1 - b1) -> (1, 0), so m * 1 + 0 = m, and its update is zeroed. No host sync."""
    o0 = opts[0]
    b1, b2, eps = o0.b1, o0.b2, o0.eps
    steps = [o.t for o in opts]
    torch._foreach_add_(steps, [active.to(o0.t.dtype)] * len(steps))
    bc1 = torch._foreach_pow(b1, steps)  # b1 ** t
    bc2 = torch._foreach_pow(b2, steps)
    torch._foreach_neg_(bc1)
    torch._foreach_neg_(bc2)
    torch._foreach_add_(bc1, 1.0)  # 1 - b1 ** t (negation and a sum: the same rounding)
    torch._foreach_add_(bc2, 1.0)
    torch._foreach_clamp_min_(bc1, 1e-30)
    torch._foreach_clamp_min_(bc2, 1e-30)
    a = active[:, None]  # (G, 1)
    zero, one = torch.zeros((), device=a.device), torch.ones((), device=a.device)
    c1 = torch.where(a, torch.full_like(zero, 1.0 - b1), zero)  # (G, 1)
    d1 = torch.where(a, torch.full_like(one, b1), one)
    c2 = torch.where(a, torch.full_like(zero, 1.0 - b2), zero)
    d2 = torch.where(a, torch.full_like(one, b2), one)
    n = len(opts)
    frozen = ~a
    for g in grads:
        g.masked_fill_(frozen, 0.0)
    m = [o.m["flat"] for o in opts]
    v = [o.v["flat"] for o in opts]
    gg = torch._foreach_mul(grads, grads)  # g * g
    torch._foreach_mul_(grads, [c1] * n)  # g * (1 - b1)
    torch._foreach_mul_(m, [d1] * n)
    torch._foreach_add_(m, grads)  # m * b1 + g * (1 - b1)
    torch._foreach_mul_(gg, [c2] * n)
    torch._foreach_mul_(v, [d2] * n)
    torch._foreach_add_(v, gg)  # v * b2 + g^2 * (1 - b2)
    den = torch._foreach_div(v, [x[:, None] for x in bc2])  # v / bc2
    torch._foreach_sqrt_(den)
    torch._foreach_add_(den, eps)
    scale = torch._foreach_div([o.lr for o in opts], bc1)  # lr / bc1 (G,)
    upd = torch._foreach_mul(m, [s[:, None] for s in scale])
    torch._foreach_div_(upd, den)
    for u in upd:
        u.masked_fill_(frozen, 0.0)
    torch._foreach_sub_(params, upd)


@torch.no_grad()
def onepass_step(opts: list[BatchedAdam], owner: list[int], params: list[torch.Tensor], grads: list[torch.Tensor],
                 m: list[torch.Tensor], v: list[torch.Tensor], active: torch.Tensor) -> None:
    """Adam (CONFIG_VERSION 2 arithmetic, PyTorch's foreach-Adam form) in place over lists of
    tensors with a leading member dimension G (views into the optimisers' flat storage):
    tensor i belongs to optimiser opts[owner[i]] (its learning rates (G,) and step counts).

        m <- lerp(m, g, 1 - b1);  v <- v * b2 + (1 - b2) g^2
        p <- p - (lr sqrt(bc2) / bc1) * m / (sqrt(v) + eps sqrt(bc2))

    About 10 passes over the parameters' size (`foreach_step`: about 17, v1's arithmetic).
    Elementwise per member; no host sync. A frozen member (active False): gradient zeroed,
    lerp weight 0 and v factor 1 (moments unchanged), step 0 (the divisor becomes inf, so the
    update is exactly 0)."""
    o0 = opts[0]
    b1, b2, eps = o0.b1, o0.b2, o0.eps
    steps = [o.t for o in opts]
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
    lr = [torch.where(active, o.lr, torch.zeros_like(o.lr)) for o in opts]
    step = torch._foreach_div(torch._foreach_mul(lr, sq2), bc1)  # lr sqrt(bc2) / bc1, 0 if frozen
    eps_eff = torch._foreach_mul(sq2, eps)
    zero, one = torch.zeros((), device=active.device), torch.ones((), device=active.device)
    c1 = torch.where(active, torch.full_like(zero, 1.0 - b1), zero)  # (G,)
    d2 = torch.where(active, torch.full_like(one, b2), one)

    def per(x, t):  # (G,) -> broadcastable to t (G, ...)
        return x.view(-1, *([1] * (t.dim() - 1)))

    frozen = ~active
    for g in grads:
        g.masked_fill_(per(frozen, g), 0.0)
    torch._foreach_lerp_(m, grads, [per(c1, t) for t in m])
    torch._foreach_mul_(v, [per(d2, t) for t in v])
    torch._foreach_addcmul_(v, grads, grads, 1.0 - b2)
    den = torch._foreach_sqrt(v)
    torch._foreach_add_(den, [per(eps_eff[i], t) for i, t in zip(owner, den)])
    torch._foreach_div_(den, [per(step[i], t) for i, t in zip(owner, den)])
    torch._foreach_addcdiv_(params, m, den, -1.0)
