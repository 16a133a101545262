"""The FB training agent for a population of G members (Meta Motivo's split: the networks and
inference live in `FBModel`, the losses and optimisers in `FBAgent`).

One `FBAgent.update` is one gradient step of every active member, read top to bottom:
1. z_i = proj(N(0, I)) or, with probability `z_buffer_ratio`, B(s'_perm(i)) of another batch
   state (online B, no gradient), perm a random permutation of the batch (Meta Motivo).
2. Target T = agg_k Fbar_k(s', a', z) . Bbar(s'_j), a' = mu(s', z) + clipped noise, agg the
   ensemble mean (Meta Motivo's configuration) or min (controllable_agent), `fb_target_agg`.
3. FB loss + orth_coef * orthonormality loss (`fb_core.fb.losses.fb_losses`, its dense or Gram form:
   `loss_form`), and its gradients for F, B and the pixel encoder.
4. F's, B's and the encoder's Adam step (separate learning rates for F and the encoder, B).
5. The actor's loss with the F just updated, on the features computed before the step
   (detached, as DrQ-v2 does for its encoder; both references update F, then the actor), and
   the actor's Adam step.
6. Targets of F and B: soft update with tau (target <- target + tau (online - target)).

Divergence: a member whose loss is non-finite or whose batch mean |Q| (Q = min_k F_k . z at the
actor's actions) exceeds its bound becomes inactive: every later update leaves its parameters,
moments and targets unchanged. A member stopped by its FB losses takes no step of this update;
one stopped by its actor loss or |Q| (known only after F's step) has taken this update's F / B
step, and its actor's and targets' steps are skipped.

Goal-reaching terminations are NOT used to cut the discount: training is reward-free and the
goal of an episode is unrelated to the z being trained. A training episode ends at its goal
(and at the time limit) and the environment resets, but the point's dynamics do not stop
there: from the stored s' (the true next position, before the reset) the point could move on
as anywhere else, so bootstrapping from s' with gamma_i = gamma is right for every row. A
k-step row that reaches the goal or the time limit within its k base steps is shorter than k
base steps (its s' is where the episode ended; about 0.1-0.3 % of rows on the reduced
Four-Rooms runs); it is kept with the same discount, as the references keep terminal rows of
time limits.

Every random number comes in the `noise` argument, drawn by the caller from per-member
generators, so a member's numbers do not depend on the population around it. Every matrix
product of the update runs in `precision` (fb_core/fb/layers.py); inference runs in fp32.

Tensors: G members (g of one chunk), K ensemble copies, N batch rows, o features, d embedding.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import torch

from fb_core.fb.layers import PRECISIONS, project
from fb_core.fb.losses import FB_TARGET_AGGS, LOSS_FORMS, ORTH_FORMS, fb_losses, loss_form_of, measure
from fb_core.fb.networks import (
    NetShape,
    actor_mean,
    backward_net,
    encode_pixels,
    forward_net,
    init_params,
    noisy_action,
    param_specs,
    q_value,
)
from fb_core.fb.optim import AdamState, adam_step


COMPILE_MODES = ("off", "default", "reduce-overhead", "max-autotune")


@dataclass(frozen=True)
class AgentHParams:
    """Settings shared by the population (shape-free ones may differ per member as tensors).
    The defaults are Meta Motivo's conventions; fb_core/train/config.py documents each field
    and its source (the `TrainConfig` fields of the same names)."""

    ensemble: int = 2
    actor_std: float = 0.2
    actor_clip: float = 0.3  # target-policy and actor-loss noise clip (both references)
    orth_coef: float = 1.0
    z_buffer_ratio: float = 0.5
    tau: float = 0.01
    fb_target_agg: str = "mean"  # 'mean' (Meta Motivo) | 'min' (controllable_agent)
    orth_form: str = "metamotivo"  # 'metamotivo' | 'controllable_agent'
    f_init_gain: float = 2.0**0.5  # gain of F's orthogonal init (Meta Motivo: ReLU gain; controllable_agent: 1)
    conv_init_gain: float = 2.0**0.5  # gain of the conv kernels' orthogonal init (DrQ-v2 / controllable_agent)
    precision: str = "fp32"  # the update's matrix products: 'fp32' | 'bf16' (fb_core.fb.layers.bmm)
    # the losses' form, fb_core.fb.losses.LOSS_FORMS: 'auto' (Gram under 'mean') | 'dense' | 'gram'
    loss_form: str = "auto"

    def __post_init__(self):
        for name, value, valid in (
            ("fb_target_agg", self.fb_target_agg, FB_TARGET_AGGS),
            ("orth_form", self.orth_form, ORTH_FORMS),
            ("precision", self.precision, PRECISIONS),
            ("loss_form", self.loss_form, LOSS_FORMS),
        ):
            if value not in valid:
                raise ValueError(f"invalid {name} {value!r}: choose from {valid}")
        loss_form_of(self.fb_target_agg, self.loss_form)  # 'gram' needs the mean target


class FBGrads(NamedTuple):
    """Steps 1-3 of one chunk of members (g of them), `FBAgent.fb_grads`' result."""

    metrics: dict  # name -> (g,) detached
    ok: torch.Tensor  # (g,) bool: finite FB and orthonormality losses
    grads: list  # the gradients, one (g, P) tensor per group of the leaves ('enc', 'F', 'B')
    feat: torch.Tensor  # (g, N, o) detached features of obs
    z: torch.Tensor  # (g, N, d) the training z

    @staticmethod
    def join(parts: list) -> "FBGrads":
        """The chunks' results along the member dimension (one chunk: itself, no copy)."""
        return FBGrads(
            {n: _cat([p.metrics[n] for p in parts]) for n in parts[0].metrics},
            _cat([p.ok for p in parts]),
            [_cat([p.grads[i] for p in parts]) for i in range(len(parts[0].grads))],
            _cat([p.feat for p in parts]),
            _cat([p.z for p in parts]),
        )


class FBModel:
    """Inference model: parameters of enc (pixels), F, B, actor for G members, and the
    functions of inference. `flat[group]` is the (G, P) parameter tensor of a group;
    `params[group]` its named (G, K, ...) views."""

    def __init__(self, shape: NetShape, flat: dict[str, torch.Tensor], grouped_conv: bool = False):
        self.shape = shape
        self.specs = param_specs(shape)
        self.flat = flat
        self.grouped_conv = grouped_conv  # pixels: one grouped convolution for all members

    @property
    def params(self) -> dict[str, dict[str, torch.Tensor]]:
        """group -> name -> (G, K, ...) views of the flat parameters, detached (inference, the
        target policy, F inside the actor's loss: never differentiated through), made once per
        flat tensor (the parameters change in place; a new tensor gets new views)."""
        cache = self.__dict__.setdefault("_views", {})
        out = {}
        for g, t in self.flat.items():
            hit = cache.get(g)
            if hit is None or hit[0] is not t:
                hit = (t, self.specs[g].views(t.detach()))
                cache[g] = hit
            out[g] = hit[1]
        return out

    def features(self, obs: torch.Tensor, enc: dict | None = None, precision: str = "fp32") -> torch.Tensor:
        """(G, N, o) features (state) or (G, N, H, W, 3) images -> (G, N, o)."""
        if self.shape.pixels:
            return encode_pixels(
                self.params["enc"] if enc is None else enc, obs, grouped=self.grouped_conv, precision=precision
            )
        return obs

    @torch.no_grad()
    def goal_z(self, goal_feat: torch.Tensor) -> torch.Tensor:
        """z = proj(B(goal)): goal features (G, N, o) -> (G, N, d)."""
        return project(backward_net(self.params["B"], goal_feat))

    @torch.no_grad()
    def reward_z(self, feat: torch.Tensor, reward: torch.Tensor) -> torch.Tensor:
        """Reward inference z_R = proj(sum_i r(s_i) B(s_i)): feat (G, N, o), reward (G, N) -> (G, d)."""
        B = backward_net(self.params["B"], feat)  # (G, N, d)
        return project((reward.unsqueeze(-1) * B).sum(1))

    @torch.no_grad()
    def act(self, feat: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """Deterministic action mu(s, z) (G, N, 2)."""
        return actor_mean(self.params["actor"], feat, z)

    @torch.no_grad()
    def q(self, feat: torch.Tensor, action: torch.Tensor, z: torch.Tensor, agg: str = "min") -> torch.Tensor:
        """Q(s, a, z) = agg_k F_k(s, a, z) . z -> (G, N)."""
        return q_value(forward_net(self.params["F"], feat, action, z), z, agg)

    @torch.no_grad()
    def sr(self, feat: torch.Tensor, action: torch.Tensor, z: torch.Tensor, col_feat: torch.Tensor) -> torch.Tensor:
        """Ensemble-mean F(s_i, a_i, z_i)^T B(s'_j): (G, N, o), (G, N, 2), (G, N, d), (G, M, o) -> (G, N, M)."""
        F = forward_net(self.params["F"], feat, action, z)  # (G, K, N, d)
        return measure(F, backward_net(self.params["B"], col_feat)).mean(1)


class FBAgent:
    """Training agent of a population: FBModel + targets + Adam states + the update step."""

    def __init__(
        self,
        shape: NetShape,
        hp: AgentHParams,
        generators: list[torch.Generator],
        *,
        gamma,
        lr_f,
        lr_b,
        lr_actor,
        divergence_bound,
        device="cpu",
        grouped_conv: bool = False,
        compile_mode: str = "off",
        compile_backend: str = "inductor",
    ):
        """gamma, lr_f, lr_b, lr_actor, divergence_bound: a value or one per member.
        grouped_conv: pixels, one grouped convolution for the population (fb_core/train/options.py).
        compile_mode: 'off', or a torch.compile mode ('default', 'reduce-overhead' = CUDA graphs,
        'max-autotune') for the FB losses and their backward (`fb_grads`), the actor's step
        (`actor_grad`) and Adam, with `compile_backend`; the gradient calls are the graph breaks."""
        if compile_mode not in COMPILE_MODES:
            raise ValueError(f"invalid compile_mode {compile_mode!r}: choose from {COMPILE_MODES}")
        self.shape, self.hp, self.device, self.G = shape, hp, torch.device(device), len(generators)
        flat = init_params(shape, generators, device, hp.f_init_gain, hp.conv_init_gain)  # group -> (G, P)
        self.model = FBModel(shape, flat, grouped_conv=grouped_conv)
        self.target_flat = {g: flat[g].clone() for g in ("F", "B")}
        vec = lambda x: torch.as_tensor(x, dtype=torch.float32, device=self.device).reshape(-1).expand(self.G).clone()  # noqa: E731
        self.gamma, self.bound = vec(gamma), vec(divergence_bound)  # (G,), (G,)
        lrs = {"F": vec(lr_f), "B": vec(lr_b), "actor": vec(lr_actor), "enc": vec(lr_f)}  # the encoder: F's rate
        self.opt = {g: AdamState(t, lrs[g]) for g, t in flat.items()}
        self._fb_grads, self._actor_grad, self._adam = self.fb_grads, self.actor_grad, adam_step
        if compile_mode != "off":
            kw = dict(mode=None if compile_mode == "default" else compile_mode, backend=compile_backend, dynamic=False)
            self._fb_grads, self._actor_grad, self._adam = (
                torch.compile(f, **kw) for f in (self.fb_grads, self.actor_grad, adam_step)
            )

    @property
    def params(self):
        return self.model.params

    @property
    def target(self) -> dict[str, dict[str, torch.Tensor]]:
        return {g: self.model.specs[g].views(t) for g, t in self.target_flat.items()}

    def noise_sizes(self, N: int) -> tuple[int, int]:
        """(normals, uniforms) one update draws per member."""
        return N * (self.shape.d + 4), 2 * N

    def split_noise(self, normal: torch.Tensor, uniform: torch.Tensor, N: int) -> dict:
        """normal (G, N*(d+4)), uniform (G, 2N) -> the named noise tensors."""
        G, d = normal.shape[0], self.shape.d
        z = normal[:, : N * d].reshape(G, N, d)
        eps = normal[:, N * d :].reshape(G, N, 4)
        return {
            "z_normal": z,
            "eps_target": eps[..., :2],
            "eps_actor": eps[..., 2:],
            "u_mix": uniform[:, :N],
            "u_perm": uniform[:, N:],
        }

    def sample_z(
        self, B_cols: torch.Tensor, z_normal: torch.Tensor, u_mix: torch.Tensor, u_perm: torch.Tensor
    ) -> torch.Tensor:
        """Training z (G, N, d): proj(normal), or with prob. z_buffer_ratio B of another batch
        state, row perm(i) with perm = argsort(u_perm) a uniformly random permutation of the batch
        (Meta Motivo: next_obs[randperm(N)]; controllable_agent permutes obs)."""
        perm = torch.argsort(u_perm, dim=1)  # (G, N)
        from_buffer = torch.gather(B_cols, 1, perm.unsqueeze(-1).expand(-1, -1, B_cols.shape[-1]))  # (G, N, d)
        use = (u_mix < self.hp.z_buffer_ratio).unsqueeze(-1)  # (G, N, 1)
        return torch.where(use, from_buffer, project(z_normal))

    def chunks(self, N: int) -> list[slice]:
        """The members of one update in chunks: on CPU about 4M entries per (chunk, K, N, N)
        tensor (beyond that the N x N products and their elementwise ops fall out of cache; a
        probe at the paper's sizes ran 2.3x slower per agent at G = 32 than at G = 8); one chunk
        on a GPU. Chunking changes no number: every member's arithmetic is the same."""
        c = self.G if self.device.type != "cpu" else max(1, min(self.G, (4 * 2**20) // (self.shape.ensemble * N * N)))
        return [slice(a, min(a + c, self.G)) for a in range(0, self.G, c)]

    def leaves(self, group: str, sl: slice = slice(None)) -> dict[str, torch.Tensor]:
        """The members `sl` of a group as one gradient leaf per named tensor, each a view of the
        flat storage (no full-size zero gradient per view); made outside the compiled region."""
        views = self.model.specs[group].views(self.model.flat[group][sl].detach())
        return {n: v.detach().requires_grad_(True) for n, v in views.items()}

    def update(
        self, obs: torch.Tensor, action: torch.Tensor, next_obs: torch.Tensor, noise: dict, active: torch.Tensor
    ) -> tuple[dict, torch.Tensor]:
        """One gradient step of every active member (steps 1-6 of the module docstring).
        obs/next_obs: (G, N, o) features or (G, N, H, W, 3) images (already augmented); action
        (G, N, 2); noise from `split_noise`; active (G,) bool.
        Returns (metrics: name -> (G,) detached tensors, the new active mask (G,))."""
        flat = self.model.flat
        fb_groups = [g for g in flat if g != "actor"]  # ['enc' (pixels),] 'F', 'B'
        # 1-3. z, targets, FB + orthonormality losses and their gradients, chunk by chunk of members
        fb = FBGrads.join(
            [
                self._fb_grads(
                    {g: self.leaves(g, sl) for g in fb_groups},
                    sl,
                    obs[sl],
                    action[sl],
                    next_obs[sl],
                    {n: x[sl] for n, x in noise.items()},
                )
                for sl in self.chunks(action.shape[1])
            ]
        )  # each field (G, ...)
        # 4. the F, B (and encoder) step
        active = active & fb.ok
        self._adam([self.opt[g] for g in fb_groups], [flat[g] for g in fb_groups], fb.grads, active)
        # 5. the actor's loss with the F just updated, and its step
        m_actor, ok_actor, g_actor = self._actor_grad(self.leaves("actor"), fb.feat, fb.z, noise["eps_actor"])
        active = active & ok_actor
        self._adam([self.opt["actor"]], [flat["actor"]], [g_actor], active)
        # 6. soft update of the targets (frozen members: tau 0)
        tau = torch.where(active, torch.full_like(self.gamma, self.hp.tau), torch.zeros_like(self.gamma))[:, None]
        torch._foreach_lerp_([self.target_flat["F"], self.target_flat["B"]], [flat["F"], flat["B"]], [tau, tau])
        return {**fb.metrics, **m_actor}, active

    def fb_grads(self, leaves: dict, sl: slice, obs, action, next_obs, noise: dict) -> FBGrads:
        """Steps 1-3 for the members `sl` (g of them), their F, B (and encoder) parameters as
        `leaves` (group -> name -> leaf). Returns an `FBGrads` (metrics: name -> (g,), ok (g,),
        the gradients [(g, P) per group of `leaves`], detached features (g, N, o), z (g, N, d))."""
        hp, prec, specs = self.hp, self.hp.precision, self.model.specs
        p = {**leaves, "actor": specs["actor"].views(self.model.flat["actor"][sl])}
        target = {g: specs[g].views(self.target_flat[g][sl]) for g in ("F", "B")}
        f_obs = self.model.features(obs, p.get("enc"), prec)  # (g, N, o)
        f_next = self.model.features(next_obs, p.get("enc"), prec)  # (g, N, o)
        N = f_obs.shape[1]
        Bn = backward_net(p["B"], f_next, prec)  # (g, N, d)
        with torch.no_grad():
            fn = f_next.detach()
            z = self.sample_z(Bn.detach(), noise["z_normal"], noise["u_mix"], noise["u_perm"])  # (g, N, d)
            a_next = noisy_action(
                actor_mean(p["actor"], fn, z, prec), noise["eps_target"], hp.actor_std, hp.actor_clip
            )  # (g, N, 2)
            Ft = forward_net(target["F"], fn, a_next, z, prec)  # (g, K, N, d)
            Bt = backward_net(target["B"], fn, prec)  # (g, N, d)
        F = forward_net(p["F"], f_obs, action, z, prec)  # (g, K, N, d)
        discount = self.gamma[sl, None].expand(-1, N)  # (g, N)
        L = fb_losses(
            F, Bn, Ft, Bt, discount, agg=hp.fb_target_agg, form=hp.loss_form, orth_form=hp.orth_form, precision=prec
        )
        wrt = [x for g in leaves for x in leaves[g].values()]
        grads = torch.autograd.grad((L.fb + hp.orth_coef * L.orth).sum(), wrt, allow_unused=True)
        grads = iter([torch.zeros_like(w) if x is None else x for x, w in zip(grads, wrt)])
        flat_grads = [_flat([next(grads) for _ in leaves[g]]) for g in leaves]  # (g, P) per group
        with torch.no_grad():
            ok = torch.isfinite(L.fb) & torch.isfinite(L.orth)
            metrics = {
                "loss_fb": L.fb.detach(),
                "fb_offdiag": L.offdiag.detach(),
                "fb_diag": L.diag.detach(),
                "loss_orth": L.orth.detach(),
                "orth_error": L.orth_error.detach(),
                "fb_mean": L.fb_mean,
            }
        return FBGrads(metrics, ok, flat_grads, f_obs.detach(), z)

    def actor_grad(self, leaves: dict, feat: torch.Tensor, z: torch.Tensor, eps: torch.Tensor):
        """Step 5's gradient: the actor loss -mean_i min_k F_k(s_i, a_i, z_i) . z_i with a_i =
        noisy mu(s_i, z_i) (reparameterised, clipped noise, straight-through clamp) and F's
        current parameters, detached. leaves: the actor's (name -> leaf); feat (G, N, o)
        detached; z (G, N, d); eps (G, N, 2). Returns (metrics, ok (G,), gradient (G, P))."""
        hp, prec = self.hp, self.hp.precision
        a_pi = noisy_action(actor_mean(leaves, feat, z, prec), eps, hp.actor_std, hp.actor_clip)  # (G, N, 2)
        q = q_value(forward_net(self.params["F"], feat, a_pi, z, prec), z, "min")  # (G, N)
        l_actor = -q.mean(dim=1)  # (G,)
        grad = _flat(torch.autograd.grad(l_actor.sum(), list(leaves.values())))
        with torch.no_grad():
            abs_q = q.abs().mean(dim=1)  # (G,)
            ok = torch.isfinite(l_actor) & (abs_q <= self.bound)
        return {"loss_actor": l_actor.detach(), "train_mean_abs_q": abs_q}, ok, grad

    # ------------------------------------------------------------------ checkpoints
    def member_state(self, g: int) -> dict:
        """Member g's flat parameters, targets and optimiser moments (CPU tensors)."""
        return {
            "params": {grp: t[g].detach().cpu().clone() for grp, t in self.model.flat.items()},
            "target": {grp: t[g].cpu().clone() for grp, t in self.target_flat.items()},
            "opt": {
                grp: {"t": o.t[g].cpu().clone(), "m": o.m[g].cpu().clone(), "v": o.v[g].cpu().clone()}
                for grp, o in self.opt.items()
            },
        }

    @torch.no_grad()
    def load_member_state(self, g: int, state: dict) -> None:
        for grp, t in self.model.flat.items():
            t[g] = state["params"][grp].to(t.device)
        for grp, t in self.target_flat.items():
            t[g] = state["target"][grp].to(t.device)
        for grp, o in self.opt.items():
            o.t[g] = state["opt"][grp]["t"].to(o.t.device)
            o.m[g] = state["opt"][grp]["m"].to(o.t.device)
            o.v[g] = state["opt"][grp]["v"].to(o.t.device)


def _flat(grads) -> torch.Tensor:
    """Per-tensor gradients (g, K, ...) of one group, in its spec's order -> one (g, P) tensor."""
    return torch.cat([t.reshape(t.shape[0], -1) for t in grads], dim=1)


def _cat(parts: list) -> torch.Tensor:
    """The chunks' tensors along the member dimension (one chunk: itself, no copy)."""
    return parts[0] if len(parts) == 1 else torch.cat(parts)
