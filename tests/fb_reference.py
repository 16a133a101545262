"""An independent reference FB agent for the tests: one agent, unbatched, ordinary torch.nn
modules and torch.optim.Adam, written from docs/fb-algorithm.md and from reading
the reference code bases (facebookresearch/metamotivo: metamotivo/fb/agent.py and
metamotivo/nn_models.py; facebookresearch/controllable_agent: url_benchmark/agent/fb_ddpg.py
and url_benchmark/utils.py), NOT from fb_core: it imports nothing from fb_core.

It computes the losses the way the references write them (full N x N matrices with an
off-diagonal mask, a Python loop over the ensemble, separate optimisers stepped one after the
other), so an agreement with fb_core's batched, fused arithmetic is a check of that arithmetic.

The random numbers of one update come in a dict (the same names as fb_core's noise):
z_normal (N, d), eps_target (N, 2), eps_actor (N, 2) standard normals; u_mix (N,), u_perm (N,)
uniforms in [0, 1). A uniform vector becomes a random permutation by sorting it.
"""

from __future__ import annotations

import math

import torch
from torch import nn

ACTION_DIM = 2


def proj(x: torch.Tensor) -> torch.Tensor:
    """sqrt(d) x / ||x||: the sphere of radius sqrt(d) (Meta Motivo's Norm / project_z)."""
    return math.sqrt(x.shape[-1]) * nn.functional.normalize(x, dim=-1)


class Embedding(nn.Module):
    """Linear -> LayerNorm -> tanh -> Linear(h, h/2) -> ReLU (Meta Motivo's simple_embedding
    with two layers)."""

    def __init__(self, fan_in: int, h: int):
        super().__init__()
        self.l0, self.ln, self.l1 = nn.Linear(fan_in, h), nn.LayerNorm(h), nn.Linear(h, h // 2)

    def forward(self, x):
        return torch.relu(self.l1(torch.tanh(self.ln(self.l0(x)))))


class ForwardMember(nn.Module):
    """One member of the F ensemble: Emb(s ++ a) ++ Emb(s ++ z) -> Linear -> ReLU -> Linear(h, d)."""

    def __init__(self, o: int, d: int, h: int):
        super().__init__()
        self.sa, self.sz = Embedding(o + ACTION_DIM, h), Embedding(o + d, h)
        self.h0, self.out = nn.Linear(h, h), nn.Linear(h, d)

    def forward(self, s, a, z):
        x = torch.cat([self.sa(torch.cat([s, a], -1)), self.sz(torch.cat([s, z], -1))], -1)
        return self.out(torch.relu(self.h0(x)))


class Forward(nn.Module):
    def __init__(self, o: int, d: int, h: int, K: int):
        super().__init__()
        self.members = nn.ModuleList([ForwardMember(o, d, h) for _ in range(K)])

    def forward(self, s, a, z):
        return torch.stack([m(s, a, z) for m in self.members])  # (K, N, d)


class Backward(nn.Module):
    """Linear -> LayerNorm -> tanh -> Linear -> ReLU -> Linear(h, d) -> proj."""

    def __init__(self, o: int, d: int, h: int):
        super().__init__()
        self.l0, self.ln, self.l1, self.out = nn.Linear(o, h), nn.LayerNorm(h), nn.Linear(h, h), nn.Linear(h, d)

    def forward(self, s):
        return proj(self.out(torch.relu(self.l1(torch.tanh(self.ln(self.l0(s)))))))


class Actor(nn.Module):
    """Emb(s) ++ Emb(s ++ z) -> Linear -> ReLU -> Linear(h, 2) -> tanh: the mean action."""

    def __init__(self, o: int, d: int, h: int):
        super().__init__()
        self.s, self.sz = Embedding(o, h), Embedding(o + d, h)
        self.h0, self.out = nn.Linear(h, h), nn.Linear(h, ACTION_DIM)

    def forward(self, s, z):
        x = torch.cat([self.s(s), self.sz(torch.cat([s, z], -1))], -1)
        return torch.tanh(self.out(torch.relu(self.h0(x))))


class Encoder(nn.Module):
    """DrQ-v2 / controllable_agent's Encoder: 4 convs 3x3 (the first stride 2), ReLU, x/255 - 0.5."""

    def __init__(self, channels: int):
        super().__init__()
        self.c0 = nn.Conv2d(3, channels, 3, stride=2)
        self.c1, self.c2, self.c3 = (nn.Conv2d(channels, channels, 3) for _ in range(3))

    def forward(self, img):  # (N, H, W, 3) -> (N, features)
        x = img.float().permute(0, 3, 1, 2) / 255.0 - 0.5
        for c in (self.c0, self.c1, self.c2, self.c3):
            x = torch.relu(c(x))
        return x.flatten(1)


def sample_action(mu, eps, std, clip):
    """TruncatedNormal.sample(clip) of the references: mu + clip(std eps), then the
    straight-through clamp to [-1 + 1e-6, 1 - 1e-6]."""
    noise = std * eps
    if clip is not None:
        noise = torch.clamp(noise, -clip, clip)
    x = mu + noise
    return x - x.detach() + torch.clamp(x, -1.0 + 1e-6, 1.0 - 1e-6).detach()


class ReferenceFB:
    """One FB agent. conventions: fb_target_agg 'mean' | 'min', orth_form 'metamotivo' |
    'controllable_agent'; the actor updates after F and B (both references)."""

    def __init__(
        self,
        o,
        d,
        h,
        K,
        *,
        gamma,
        lr_f,
        lr_b,
        lr_actor,
        tau=0.01,
        orth_coef=1.0,
        z_ratio=0.5,
        std=0.2,
        clip=0.3,
        pixels_channels=None,
        fb_target_agg="mean",
        orth_form="metamotivo",
    ):
        self.enc = Encoder(pixels_channels) if pixels_channels else None
        self.F, self.B, self.actor = Forward(o, d, h, K), Backward(o, d, h), Actor(o, d, h)
        self.F_target, self.B_target = Forward(o, d, h, K), Backward(o, d, h)
        self.gamma, self.tau, self.orth_coef, self.z_ratio = gamma, tau, orth_coef, z_ratio
        self.std, self.clip, self.agg, self.orth_form = std, clip, fb_target_agg, orth_form
        self.lrs = (lr_f, lr_b, lr_actor)

    def make_optimisers(self):
        """Adam per network (call after loading parameters); the encoder trains with F's rate."""
        lr_f, lr_b, lr_actor = self.lrs
        self.opt_f = torch.optim.Adam(self.F.parameters(), lr=lr_f, foreach=False)
        self.opt_b = torch.optim.Adam(self.B.parameters(), lr=lr_b, foreach=False)
        self.opt_a = torch.optim.Adam(self.actor.parameters(), lr=lr_actor, foreach=False)
        self.opt_e = torch.optim.Adam(self.enc.parameters(), lr=lr_f, foreach=False) if self.enc else None

    def features(self, x):
        return self.enc(x) if self.enc is not None else x

    def update(self, obs, action, next_obs, noise) -> dict:
        """One update on one batch; returns the losses and the target matrix T."""
        N = action.shape[0]
        s, s2 = self.features(obs), self.features(next_obs)
        s2d = s2.detach()
        with torch.no_grad():  # training z
            other = torch.argsort(noise["u_perm"])
            z_goal = proj(self.B(s2d[other]))
            z = torch.where((noise["u_mix"] < self.z_ratio)[:, None], z_goal, proj(noise["z_normal"]))
        with torch.no_grad():  # target
            a2 = sample_action(self.actor(s2d, z), noise["eps_target"], self.std, self.clip)
            Mt = torch.stack([Fk @ self.B_target(s2d).T for Fk in self.F_target(s2d, a2, z)])  # (K, N, N)
            T = Mt.mean(0) if self.agg == "mean" else Mt.min(0).values
        Fs = self.F(s, action, z)  # (K, N, d)
        Bn = self.B(s2)
        off = 1.0 - torch.eye(N)
        fb_off, fb_diag = 0.0, 0.0
        for Fk in Fs:
            Mk = Fk @ Bn.T
            fb_off = fb_off + 0.5 * ((Mk - self.gamma * T) ** 2 * off).sum() / off.sum()
            fb_diag = fb_diag - torch.diagonal(Mk).mean()
        C = Bn @ Bn.T
        c_off, c_diag = (C**2 * off).sum() / off.sum(), torch.diagonal(C).mean()
        orth = 0.5 * c_off - c_diag if self.orth_form == "metamotivo" else c_off - 2.0 * c_diag
        loss = fb_off + fb_diag + self.orth_coef * orth
        nets = [self.opt_f, self.opt_b] + ([self.opt_e] if self.opt_e else [])

        def actor_loss():
            a = sample_action(self.actor(s.detach(), z), noise["eps_actor"], self.std, self.clip)
            q = torch.stack([(Fk * z).sum(-1) for Fk in self.F(s.detach(), a, z)]).min(0).values  # (N,)
            return -q.mean(), q

        for opt in nets + [self.opt_a]:
            opt.zero_grad(set_to_none=True)
        loss.backward()  # both references: update_fb, then update_actor
        for opt in nets:
            opt.step()
        l_actor, q = actor_loss()
        self.opt_a.zero_grad(set_to_none=True)
        l_actor.backward()
        self.opt_a.step()
        with torch.no_grad():  # Polyak averaging of the targets
            for net, tgt in ((self.F, self.F_target), (self.B, self.B_target)):
                for p, pt in zip(net.parameters(), tgt.parameters()):
                    pt.mul_(1.0 - self.tau).add_(p, alpha=self.tau)
        K = Fs.shape[0]
        val = lambda x: float(x.detach())  # noqa: E731
        return {
            "loss_fb": val(fb_off + fb_diag),
            "fb_offdiag": val(fb_off) / K,
            "fb_diag": -val(fb_diag) / K,
            "loss_orth": val(orth),
            "orth_error": val(c_off - 2.0 * c_diag) + Bn.shape[1],
            "loss_actor": val(l_actor),
            "train_mean_abs_q": val(q.abs().mean()),
            "T": T,
            "z": z,
        }
