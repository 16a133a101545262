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
