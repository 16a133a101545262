"""The FB training agent for a population of G members (Meta Motivo's split: the networks and
inference live in `FBModel`, the losses and optimisers in `FBAgent`).

One `FBAgent.update` is one gradient step of every active member:
1. z_i = proj(N(0, I)) or, with probability `z_buffer_ratio`, B(s'_perm(i)) of another batch
   state (online B, no gradient); perm a random permutation of the batch (Meta Motivo) or,
   legacy, independent uniform indices (`z_other_state`).
2. Target T = agg_k Fbar_k(s', a', z) . Bbar(s'_j), a' = mu(s', z) + clipped noise, agg the
   ensemble mean (Meta Motivo's configuration) or min (controllable_agent), `fb_target_agg`.
3. FB loss + orth_coef * orthonormality loss (F, B, and the pixel encoder), actor loss (actor
   only), separate Adam learning rates for F (and the encoder), B, actor. `actor_update`:
   'after_f' (both references): F, B and the encoder take their Adam step first, then the
   actor's loss is computed with the updated F (on the features computed before the step,
   detached, as DrQ-v2 does for its encoder); 'joint' (our legacy): one backward pass, the
   actor's loss uses F from before the step.
4. Divergence: a member whose loss is non-finite or whose batch mean |Q| (Q = min_k F_k . z
   at the actor's actions) exceeds its bound becomes inactive: every later update leaves its
   parameters, moments and targets unchanged, and so does this one in 'joint' mode; in
   'after_f' mode a member stopped by its actor loss or |Q| (known only after F's step) has
   already taken this update's F / B step, the actor's and the targets' are skipped.
5. Targets of F and B: soft update with tau (target <- target + tau (online - target)).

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
generators, so a member's numbers do not depend on the population around it.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from fb_core.fb.layers import project
from fb_core.fb.layers import ARITHS, PRECISIONS, arith, matmul_precision
from fb_core.fb.losses import (ORTH_FORMS, fb_loss, fb_loss_gram, measure, measure_diag, orth_loss,
                              orth_loss_gram)
from fb_core.fb.networks import (NetShape, actor_mean, backward_net, encode_pixels, forward_net, init_params,
                                 noisy_action, param_specs, q_value)
from fb_core.fb.optim import BatchedAdam, foreach_step, onepass_step


FB_TARGET_AGGS = ("mean", "min")
ACTOR_UPDATES = ("after_f", "joint")
Z_OTHER_STATES = ("permutation", "with_replacement")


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
    fb_target_agg: str = "mean"  # 'mean' | 'min'
    orth_form: str = "metamotivo"  # 'metamotivo' | 'controllable_agent'
    actor_update: str = "after_f"  # 'after_f' | 'joint'
    straight_through: bool = True  # straight-through action clamp (False: plain clamp)
    z_other_state: str = "permutation"  # 'permutation' | 'with_replacement'
    f_init_gain: float = 2.0**0.5  # gain of F's orthogonal init (Meta Motivo: ReLU gain)
    conv_init_gain: float = 2.0**0.5  # gain of the conv kernels' orthogonal init (DrQ-v2 / CA)
    arith: str = "v3"  # networks' and losses' arithmetic: 'v3' | 'v2' (CONFIG_VERSION 2's; fb_core.fb.layers.arith)
    precision: str = "fp32"  # the update's matrix products: 'fp32' | 'bf16' (fb_core.fb.layers.matmul_precision)

    def __post_init__(self):
        for name, value, valid in (("fb_target_agg", self.fb_target_agg, FB_TARGET_AGGS),
                                   ("orth_form", self.orth_form, ORTH_FORMS),
                                   ("arith", self.arith, ARITHS),
                                   ("precision", self.precision, PRECISIONS),
                                   ("actor_update", self.actor_update, ACTOR_UPDATES),
                                   ("z_other_state", self.z_other_state, Z_OTHER_STATES)):
            if value not in valid:
                raise ValueError(f"invalid {name} {value!r}: choose from {valid}")


class FBModel:
    """Inference model: parameters of enc (pixels), F, B, actor for G members, and the
    functions of inference. `flat[group]` is the (G, P) parameter tensor of a group;
    `params[group]` its named (G, K, ...) views."""

    def __init__(self, shape: NetShape, flat: dict[str, torch.Tensor], grouped_conv: bool = False,
                 arith_name: str = "v3"):
        self.shape = shape
        self.specs = param_specs(shape)
        self.flat = flat
        self.grouped_conv = grouped_conv  # pixels: one grouped convolution for all members
        self.arith = arith_name  # the networks' arithmetic (TrainConfig.arith)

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

    def numerics(self):
        """The context of this model's arithmetic, for callers of the network functions
        (the trainer's collection and evaluation, the diagnostics); inference in fp32."""
        return arith(self.arith)

    def features(self, obs: torch.Tensor, enc: dict | None = None) -> torch.Tensor:
        """(G, N, o) features (state) or (G, N, H, W, 3) images -> (G, N, o)."""
        if self.shape.pixels:
            return encode_pixels(self.params["enc"] if enc is None else enc, obs, grouped=self.grouped_conv)
        return obs

    @torch.no_grad()
    def goal_z(self, goal_feat: torch.Tensor) -> torch.Tensor:
        """z = proj(B(goal)): goal features (G, N, o) -> (G, N, d)."""
        with self.numerics():
            return project(backward_net(self.params["B"], goal_feat))

    @torch.no_grad()
    def reward_z(self, feat: torch.Tensor, reward: torch.Tensor) -> torch.Tensor:
        """Reward inference z_R = proj(sum_i r(s_i) B(s_i)): feat (G, N, o), reward (G, N) -> (G, d)."""
        with self.numerics():
            B = backward_net(self.params["B"], feat)  # (G, N, d)
        return project((reward.unsqueeze(-1) * B).sum(1))

    @torch.no_grad()
    def act(self, feat: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """Deterministic action mu(s, z) (G, N, 2)."""
        with self.numerics():
            return actor_mean(self.params["actor"], feat, z)

    @torch.no_grad()
    def q(self, feat: torch.Tensor, action: torch.Tensor, z: torch.Tensor, agg: str = "min") -> torch.Tensor:
        """Q(s, a, z) = agg_k F_k(s, a, z) . z -> (G, N)."""
        with self.numerics():
            return q_value(forward_net(self.params["F"], feat, action, z), z, agg)

    @torch.no_grad()
    def sr(self, feat: torch.Tensor, action: torch.Tensor, z: torch.Tensor, col_feat: torch.Tensor) -> torch.Tensor:
        """Ensemble-mean F(s_i, a_i, z_i)^T B(s'_j): (G, N, o), (G, N, 2), (G, N, d), (G, M, o) -> (G, N, M)."""
        with self.numerics():
            F = forward_net(self.params["F"], feat, action, z)  # (G, K, N, d)
            return measure(F, backward_net(self.params["B"], col_feat)).mean(1)


class FBAgent:
    """Training agent of a population: FBModel + targets + optimisers + the update step."""

    def __init__(self, shape: NetShape, hp: AgentHParams, generators: list[torch.Generator], *,
                 gamma, lr_f, lr_b, lr_actor, divergence_bound, device="cpu", lean_grads: bool = False,
                 fused_adam: bool = False, grouped_conv: bool = False, adam: str = "v1", compile_mode: str = "off",
                 compile_backend: str = "inductor"):
        """lean_grads, fused_adam, grouped_conv: execution options (fb_core/train/options.py;
        False = the baseline path). adam: 'v1' (the arithmetic of CONFIG_VERSION 1) or
        'onepass' (`fb_core.fb.optim.onepass_step`, fewer passes over memory; other roundings).
        compile_mode: 'off', or a torch.compile mode ('default', 'reduce-overhead' = CUDA graphs,
        'max-autotune') for the losses and their backward (`_chunk`), the actor's step and the
        one-pass Adam (the two gradient calls are the graph breaks), with `compile_backend`."""
        if adam not in ("v1", "onepass"):
            raise ValueError(f"invalid adam {adam!r}: choose from 'v1', 'onepass'")
        self.shape, self.hp, self.device = shape, hp, torch.device(device)
        self.lean_grads, self.fused_adam, self.adam = bool(lean_grads), bool(fused_adam), adam
        G = len(generators)
        flat = init_params(shape, generators, device, hp.f_init_gain, hp.conv_init_gain)  # group -> (G, P) leaves
        for t in flat.values():
            t.requires_grad_(True)
        self.model = FBModel(shape, flat, grouped_conv=grouped_conv, arith_name=hp.arith)
        self._chunk_fn, self._actor_fn, self._onepass_fn = self._chunk, self._actor_step, onepass_step
        if compile_mode != "off":
            if compile_mode not in ("default", "reduce-overhead", "max-autotune"):
                raise ValueError(f"invalid compile_mode {compile_mode!r}: choose from 'off', 'default', "
                                 "'reduce-overhead', 'max-autotune'")
            kw = dict(mode=None if compile_mode == "default" else compile_mode, backend=compile_backend, dynamic=False)
            # the losses and their backward; the actor's step (after_f); the one-pass Adam (its
            # foreach ops fuse into a few kernels). Each gradient call is a graph break.
            self._chunk_fn = torch.compile(self._chunk, **kw)
            self._actor_fn = torch.compile(self._actor_step, **kw)
            self._onepass_fn = torch.compile(onepass_step, **kw)
        self.target_flat = {g: flat[g].detach().clone() for g in ("F", "B")}
        vec = lambda x: torch.as_tensor(x, dtype=torch.float32, device=self.device).reshape(-1).expand(G).clone()  # noqa: E731
        self.gamma = vec(gamma)  # (G,)
        self.bound = vec(divergence_bound)  # (G,)
        lr_f, lr_b, lr_actor = vec(lr_f), vec(lr_b), vec(lr_actor)
        lrs = {"F": lr_f, "B": lr_b, "actor": lr_actor, "enc": lr_f}  # the encoder trains with F's rate
        self.opt = {g: BatchedAdam({"flat": t}, lrs[g]) for g, t in flat.items()}
        self.G = G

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
        eps = normal[:, N * d:].reshape(G, N, 4)
        return {"z_normal": z, "eps_target": eps[..., :2], "eps_actor": eps[..., 2:],
                "u_mix": uniform[:, :N], "u_perm": uniform[:, N:]}

    def sample_z(self, B_cols: torch.Tensor, z_normal: torch.Tensor, u_mix: torch.Tensor, u_perm: torch.Tensor) -> torch.Tensor:
        """Training z (G, N, d): proj(normal), or with prob. z_buffer_ratio B of another batch
        state. 'permutation': the other state of row i is perm(i), perm = argsort(u_perm) a
        uniformly random permutation of the batch (Meta Motivo: next_obs[randperm(N)];
        controllable_agent permutes obs); 'with_replacement': index floor(u_perm * N)."""
        N = B_cols.shape[1]
        if self.hp.z_other_state == "permutation":
            perm = torch.argsort(u_perm, dim=1)  # (G, N)
        else:
            perm = (u_perm * N).long().clamp_max(N - 1)  # (G, N)
        from_buffer = torch.gather(B_cols, 1, perm.unsqueeze(-1).expand(-1, -1, B_cols.shape[-1]))  # (G, N, d)
        use = (u_mix < self.hp.z_buffer_ratio).unsqueeze(-1)  # (G, N, 1)
        return torch.where(use, from_buffer, project(z_normal))

    def chunk_size(self, N: int) -> int:
        """Members per chunk of one update on CPU: about 4M entries per (chunk, K, N, N) tensor
        (beyond that the N x N products and their elementwise ops fall out of cache; a probe at
        the paper's sizes ran 2.3x slower per agent at G = 32 than at G = 8). No chunks on GPU.
        Chunking changes no number: every member's arithmetic is the same."""
        if self.device.type != "cpu":
            return self.G
        return max(1, min(self.G, (4 * 2**20) // (self.shape.ensemble * N * N)))

    def update(self, obs: torch.Tensor, action: torch.Tensor, next_obs: torch.Tensor, noise: dict,
               active: torch.Tensor) -> tuple[dict, torch.Tensor]:
        """One gradient step. obs/next_obs: (G, N, o) features or (G, N, H, W, 3) images (already
        augmented); action (G, N, 2); noise from `split_noise`; active (G,) bool.
        Returns (metrics: name -> (G,) detached tensors, new active mask (G,))."""
        with matmul_precision(self.hp.precision), arith(self.hp.arith):
            return self._update(obs, action, next_obs, noise, active)

    def _update(self, obs, action, next_obs, noise, active):
        flat = self.model.flat
        joint = self.hp.actor_update == "joint"
        groups = list(flat) if joint else [g for g in flat if g != "actor"]
        metrics, ok, grads, views, carry = self._over_chunks(groups, obs, action, next_obs, noise, with_actor=joint)
        with torch.no_grad():
            new_active = active & ok
            self._adam_step(groups, grads, views, new_active)
        if not joint:  # the actor's step with the F just updated (both references)
            leaf = self._leaves({"actor": flat["actor"]})["actor"]  # outside the compiled region, as for _chunk
            m_actor, ok_actor, g_actor = self._actor_fn(leaf, *carry, noise["eps_actor"])
            metrics.update(m_actor)
            with torch.no_grad():
                new_active = new_active & ok_actor
                self._adam_step(["actor"], {"actor": g_actor}, None, new_active)
        with torch.no_grad():
            tau = torch.where(new_active, torch.full_like(self.gamma, self.hp.tau), torch.zeros_like(self.gamma))
            if self.fused_adam or self.adam == "onepass":  # in place, no host sync
                torch._foreach_lerp_([self.target_flat[g] for g in ("F", "B")], [flat[g].detach() for g in ("F", "B")],
                                     [tau[:, None]] * 2)
            else:
                for g in ("F", "B"):
                    self.target_flat[g].lerp_(flat[g].detach(), tau[:, None])
        return metrics, new_active

    @torch.no_grad()
    def _adam_step(self, groups: list, grads: dict, views: list | None, active: torch.Tensor) -> None:
        """Adam step of the parameter groups `groups` (frozen members unchanged). grads: group ->
        (G, P) flat gradient; views (lean on CUDA with adam='onepass'): per group the list of
        per-tensor gradients instead. 'onepass' and fused_adam: in place over every tensor,
        no host sync; otherwise `BatchedAdam.step` (one host sync)."""
        flat = self.model.flat
        opts = [self.opt[g] for g in groups]
        if self.adam == "onepass":
            if views is None:  # the flat (G, P) tensors
                owner, ps, gs = list(range(len(groups))), [flat[g].detach() for g in groups], [grads[g] for g in groups]
                ms, vs = [o.m["flat"] for o in opts], [o.v["flat"] for o in opts]
            else:
                owner, ps, gs, ms, vs = [], [], [], [], []
                specs = self.model.specs
                for i, (g, gr) in enumerate(zip(groups, views)):
                    owner += [i] * len(gr)
                    gs += list(gr)
                    ps += list(specs[g].views(flat[g].detach()).values())
                    ms += list(specs[g].views(opts[i].m["flat"]).values())
                    vs += list(specs[g].views(opts[i].v["flat"]).values())
            self._onepass_fn(opts, owner, ps, gs, ms, vs, active)
        elif self.fused_adam:
            foreach_step(opts, [flat[g].detach() for g in groups], [grads[g] for g in groups], active)
        else:
            all_active = bool(active.all())  # one host sync
            for g, o in zip(groups, opts):
                o.step({"flat": grads[g]}, active, all_active)

    def _over_chunks(self, groups: list, obs, action, next_obs, noise, with_actor: bool):
        """`_chunk` over chunks of members (`chunk_size`): (metrics, ok (G,), grads of `groups`
        as (G, P) flat tensors, views (per-tensor gradients, lean on CUDA with adam='onepass';
        else None), carry = (detached features (G, N, o), z (G, N, d)))."""
        flat = self.model.flat
        N = action.shape[1]
        c = self.chunk_size(N)
        if c >= self.G:
            leaves = self._leaves({g: flat[g] for g in groups})
            metrics, ok, gr, carry = self._chunk_fn(leaves, self.target_flat, slice(None), obs, action, next_obs,
                                                    noise, with_actor, groups)
            if self.lean_grads and self.adam == "onepass" and self.device.type == "cuda":
                return metrics, ok, None, gr, carry  # multi-tensor kernels on CUDA (on CPU 4 flat tensors are faster)
            return metrics, ok, {g: self._flat_grad(x) for g, x in zip(groups, gr)}, None, carry
        grads = {g: torch.empty_like(flat[g]) for g in groups}
        parts, oks, carries = [], [], []
        for a in range(0, self.G, c):
            sl = slice(a, min(a + c, self.G))
            leaves = self._leaves({g: flat[g][sl].detach().requires_grad_(g in groups) for g in flat}, groups)
            target = {g: t[sl] for g, t in self.target_flat.items()}
            m, ok_c, gr, car = self._chunk_fn(leaves, target, sl, obs[sl], action[sl], next_obs[sl],
                                              {k: v[sl] for k, v in noise.items()}, with_actor, groups)
            for g, x in zip(groups, gr):
                grads[g][sl] = self._flat_grad(x)
            parts.append(m)
            oks.append(ok_c)
            carries.append(car)
        metrics = {k: torch.cat([m[k] for m in parts]) for k in parts[0]}
        carry = tuple(torch.cat([car[i] for car in carries]) for i in range(2))
        return metrics, torch.cat(oks), grads, None, carry

    def _leaves(self, flat: dict, groups: list | None = None) -> dict:
        """lean_grads: one leaf per named tensor of the groups `groups` (default all), a view of
        the flat storage (no zero-padded gradients); made outside `_chunk` so that a compiled
        `_chunk` creates no leaf. Without lean_grads: `flat` as it is."""
        if not self.lean_grads:
            return flat
        specs = self.model.specs
        groups = list(flat) if groups is None else groups
        return {g: ({n: v.detach().requires_grad_(True) for n, v in specs[g].views(t.detach()).items()}
                    if g in groups else t) for g, t in flat.items()}

    @staticmethod
    def _flat_grad(x):
        """A group's gradient as one (G, P) tensor: the flat gradient itself, or the per-tensor
        gradients (lean_grads) concatenated in the spec's order."""
        if isinstance(x, torch.Tensor):
            return x
        return torch.cat([t.reshape(t.shape[0], -1) for t in x], dim=1)

    def _actor_loss(self, p_actor: dict, p_F: dict, fo, z, eps, e_sz=None):
        """Actor loss -mean_i min_k F_k(s_i, a_i, z_i) . z_i with a_i = noisy mu(s_i, z_i)
        (reparameterised, clipped noise, the action clamp of `straight_through`); F's
        parameters detached. Returns (loss (G,), q (G, N))."""
        hp = self.hp
        a_pi = noisy_action(actor_mean(p_actor, fo, z), eps, hp.actor_std, hp.actor_clip, hp.straight_through)
        F_pi = forward_net({n: t.detach() for n, t in p_F.items()}, fo, a_pi, z, e_sz=e_sz)
        q = q_value(F_pi, z, "min")  # (G, N)
        return -q.mean(dim=1), q

    def _actor_step(self, leaf: torch.Tensor, fo: torch.Tensor, z: torch.Tensor, eps: torch.Tensor):
        """Actor gradient with the current (just updated) F: leaf (G, P_actor) (lean_grads: the
        per-tensor leaves of `_leaves`, name -> view), fo (G, N, o) detached features,
        z (G, N, d) -> (metrics, ok (G,), grad (G, P_actor))."""
        if self.lean_grads:  # per-tensor leaves: no zero-padded flat gradient
            p_actor = leaf
            l_actor, q = self._actor_loss(p_actor, self.params["F"], fo, z, eps)
            grad = self._flat_grad(torch.autograd.grad(l_actor.sum(), list(p_actor.values())))
        else:
            p_actor = self.model.specs["actor"].views(leaf)
            l_actor, q = self._actor_loss(p_actor, self.params["F"], fo, z, eps)
            (grad,) = torch.autograd.grad(l_actor.sum(), [leaf])
        with torch.no_grad():
            abs_q = q.abs().mean(dim=1)  # (G,)
            ok = torch.isfinite(l_actor) & (abs_q <= self.bound)
        return {"loss_actor": l_actor.detach(), "train_mean_abs_q": abs_q}, ok, grad

    def _chunk(self, leaves: dict, target_flat: dict, sl: slice, obs, action, next_obs, noise, with_actor: bool,
               groups: list | None = None):
        """Losses and gradients of the members in `sl` (their flat parameters `leaves`; gradients
        of the groups `groups`, default all of `leaves`); the actor's loss too if with_actor."""
        specs = self.model.specs
        groups = list(leaves) if groups is None else groups
        p = {g: (t if isinstance(t, dict) else specs[g].views(t)) for g, t in leaves.items()}  # per-tensor leaves: lean
        if "actor" not in p:
            p["actor"] = self.params["actor"] if sl == slice(None) else specs["actor"].views(self.model.flat["actor"][sl])
        target = {g: specs[g].views(t) for g, t in target_flat.items()}
        hp = self.hp
        gamma, bound = self.gamma[sl], self.bound[sl]
        enc = p.get("enc")
        f_obs = self.model.features(obs, enc)  # (G, N, o)
        f_next = self.model.features(next_obs, enc)  # (G, N, o)
        N = f_obs.shape[1]
        Bn = backward_net(p["B"], f_next)  # (G, N, d)
        with torch.no_grad():
            fn = f_next.detach()
            # online B of the batch states: the same numbers as Bn (no second B pass when lean)
            B_cols = Bn.detach() if self.lean_grads else backward_net(p["B"], fn)
            z = self.sample_z(B_cols, noise["z_normal"], noise["u_mix"], noise["u_perm"])  # (G, N, d)
            a_next = noisy_action(actor_mean(p["actor"], fn, z), noise["eps_target"], hp.actor_std, hp.actor_clip,
                                  hp.straight_through)
            Ft = forward_net(target["F"], fn, a_next, z)  # (G, K, N, d)
            Bt = backward_net(target["B"], fn)  # (G, N, d)
            gram = hp.fb_target_agg == "mean" and hp.arith == "v3"
            if gram:  # no N x N matrix (fb_loss_gram)
                Fm = Ft.mean(dim=1)  # (G, N, d)
            elif hp.fb_target_agg == "mean":  # mean_k Fbar_k . Bbar = (mean_k Fbar_k) . Bbar: one product
                Fm = Ft.mean(dim=1, keepdim=True)  # (G, 1, N, d)
                T, T_diag = measure(Fm, Bt)[:, 0], measure_diag(Fm, Bt)[:, 0]  # (G, N, N), (G, N)
            else:
                T = measure(Ft, Bt).amin(dim=1)  # (G, N, N)
                T_diag = measure_diag(Ft, Bt).amin(dim=1)  # (G, N)
        F, e_sz = forward_net(p["F"], f_obs, action, z, return_e_sz=True)  # (G, K, N, d)
        discount = gamma[:, None].expand(-1, N)  # (G, N)
        if gram:
            l_fb, offdiag, diag, fb_mean = fb_loss_gram(F, Bn, Fm, Bt, discount)
            l_orth, orth_err = orth_loss_gram(Bn, hp.orth_form)
        else:
            M = measure(F, Bn)  # (G, K, N, N)
            l_fb, offdiag, diag = fb_loss(M, T, discount, measure_diag(F, Bn), T_diag)
            l_orth, orth_err = orth_loss(Bn, hp.orth_form)
            fb_mean = M.detach().mean(dim=(1, 2, 3))
        total = l_fb + hp.orth_coef * l_orth
        fo = f_obs.detach()
        if with_actor:  # legacy 'joint': F from before this step; Emb(s ++ z) reused, detached
            l_actor, q = self._actor_loss(p["actor"], p["F"], fo, z, noise["eps_actor"], e_sz=e_sz.detach())
            total = total + l_actor
        if self.lean_grads and isinstance(leaves[groups[0]], dict):  # per group, the list of per-tensor gradients
            wrt = [x for g in groups for x in leaves[g].values()]
            flat_parts = torch.autograd.grad(total.sum(), wrt, allow_unused=True)
            flat_parts = [x if x is not None else torch.zeros_like(w) for x, w in zip(flat_parts, wrt)]
            grads, i = [], 0
            for g in groups:
                grads.append(flat_parts[i: i + len(leaves[g])])
                i += len(leaves[g])
        else:
            grads = torch.autograd.grad(total.sum(), [leaves[g] for g in groups])
        with torch.no_grad():
            ok = torch.isfinite(l_fb) & torch.isfinite(l_orth)
            metrics = {
                "loss_fb": l_fb.detach(), "fb_offdiag": offdiag.detach(), "fb_diag": diag.detach(),
                "loss_orth": l_orth.detach(), "orth_error": orth_err.detach(), "fb_mean": fb_mean,
            }
            if with_actor:
                abs_q = q.abs().mean(dim=1)  # (G,)
                ok = ok & torch.isfinite(l_actor) & (abs_q <= bound)
                metrics.update(loss_actor=l_actor.detach(), train_mean_abs_q=abs_q)
        return metrics, ok, grads, (fo, z)

    # ------------------------------------------------------------------ checkpoints
    def member_state(self, g: int) -> dict:
        """Member g's flat parameters, targets and optimiser moments (CPU tensors)."""
        return {
            "params": {grp: t[g].detach().cpu().clone() for grp, t in self.model.flat.items()},
            "target": {grp: t[g].cpu().clone() for grp, t in self.target_flat.items()},
            "opt": {grp: {"t": o.t[g].cpu().clone(), "m": o.m["flat"][g].cpu().clone(),
                          "v": o.v["flat"][g].cpu().clone()} for grp, o in self.opt.items()},
        }

    @torch.no_grad()
    def load_member_state(self, g: int, state: dict) -> None:
        for grp, t in self.model.flat.items():
            t[g] = state["params"][grp].to(t.device)
        for grp, t in self.target_flat.items():
            t[g] = state["target"][grp].to(t.device)
        for grp, o in self.opt.items():
            o.t[g] = state["opt"][grp]["t"].to(o.t.device)
            o.m["flat"][g] = state["opt"][grp]["m"].to(o.t.device)
            o.v["flat"][g] = state["opt"][grp]["v"].to(o.t.device)
