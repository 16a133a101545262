"""The FB training agent for a population of G members (Meta Motivo's split: the networks and
inference live in `FBModel`, the losses and optimisers in `FBAgent`).

One `FBAgent.update` is one gradient step of every active member:
1. z_i = proj(N(0, I)) or, with probability `z_buffer_ratio`, B(s'_perm(i)) of another batch
   state (online B, no gradient).
2. Target T = min_k Fbar_k(s', a', z) . Bbar(s'_j), a' = mu(s', z) + clipped noise.
3. FB loss + orth_coef * orthonormality loss (F, B, and the pixel encoder), actor loss (actor
   only); one backward pass, separate Adam learning rates for F (and the encoder), B, actor.
4. Divergence: a member whose loss is non-finite or whose batch mean |Q| (Q = min_k F_k . z
   at the actor's actions) exceeds its bound becomes inactive: this update and every later
   one leaves its parameters, moments and targets unchanged.
5. Targets of F and B: soft update with tau.

Goal-reaching terminations are NOT used to cut the discount: training is reward-free, the goal
of an episode is unrelated to the z being trained, and the point keeps its dynamics after
reaching it (gamma_i = gamma for every row).

Every random number comes in the `noise` argument, drawn by the caller from per-member
generators, so a member's numbers do not depend on the population around it.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from fb_core.fb.layers import project
from fb_core.fb.losses import fb_loss, measure, measure_diag, orth_loss
from fb_core.fb.networks import (NetShape, actor_mean, backward_net, encode_pixels, forward_net, init_params,
                                 noisy_action, param_specs, q_value)
from fb_core.fb.optim import BatchedAdam, foreach_step, onepass_step


@dataclass(frozen=True)
class AgentHParams:
    """Settings shared by the population (shape-free ones may differ per member as tensors)."""

    ensemble: int = 2
    actor_std: float = 0.2
    actor_clip: float = 0.3
    orth_coef: float = 1.0
    z_buffer_ratio: float = 0.5
    tau: float = 0.01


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
        return {g: self.specs[g].views(t) for g, t in self.flat.items()}

    def features(self, obs: torch.Tensor, enc: dict | None = None) -> torch.Tensor:
        """(G, N, o) features (state) or (G, N, H, W, 3) images -> (G, N, o)."""
        if self.shape.pixels:
            return encode_pixels(self.params["enc"] if enc is None else enc, obs, grouped=self.grouped_conv)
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
    """Training agent of a population: FBModel + targets + optimisers + the update step."""

    def __init__(self, shape: NetShape, hp: AgentHParams, generators: list[torch.Generator], *,
                 gamma, lr_f, lr_b, lr_actor, divergence_bound, device="cpu", lean_grads: bool = False,
                 fused_adam: bool = False, grouped_conv: bool = False, adam: str = "v1", compile_mode: str = "off",
                 compile_backend: str = "inductor"):
        """lean_grads, fused_adam, grouped_conv: execution options (fb_core/train/options.py;
        False = the baseline path). adam: 'v1' (the arithmetic of CONFIG_VERSION 1) or
        'onepass' (`fb_core.fb.optim.onepass_step`, fewer passes over memory; other roundings).
        compile_mode: 'off', or a torch.compile mode ('default', 'reduce-overhead' = CUDA graphs,
        'max-autotune') for the losses and their backward (`_chunk`; the gradient call itself
        is the one graph break), with `compile_backend`."""
        if adam not in ("v1", "onepass"):
            raise ValueError(f"invalid adam {adam!r}: choose from 'v1', 'onepass'")
        self.shape, self.hp, self.device = shape, hp, torch.device(device)
        self.lean_grads, self.fused_adam, self.adam = bool(lean_grads), bool(fused_adam), adam
        G = len(generators)
        flat = init_params(shape, generators, device)  # group -> (G, P) leaves
        for t in flat.values():
            t.requires_grad_(True)
        self.model = FBModel(shape, flat, grouped_conv=grouped_conv)
        self._chunk_fn = self._chunk
        if compile_mode != "off":
            if compile_mode not in ("default", "reduce-overhead", "max-autotune"):
                raise ValueError(f"invalid compile_mode {compile_mode!r}: choose from 'off', 'default', "
                                 "'reduce-overhead', 'max-autotune'")
            self._chunk_fn = torch.compile(self._chunk, mode=None if compile_mode == "default" else compile_mode,
                                           backend=compile_backend, dynamic=False)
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
        """Training z (G, N, d): proj(normal), or with prob. z_buffer_ratio B of a batch state."""
        N = B_cols.shape[1]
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
        flat = self.model.flat
        groups = list(flat)
        N = action.shape[1]
        c = self.chunk_size(N)
        views = None  # lean, one chunk: per-tensor gradients (G, K, ...) of each group, no flat copy
        if c >= self.G:
            leaves = flat
            metrics, ok, grads = self._chunk_fn(self._leaves(leaves), self.target_flat, slice(None), obs, action,
                                                next_obs, noise)
            if self.lean_grads and self.adam == "onepass" and self.device.type == "cuda":
                views = grads  # multi-tensor kernels on CUDA; on CPU the 4 flat tensors are faster (per-tensor overhead)
            else:
                grads = dict(zip(groups, [self._flat_grad(x) for x in grads]))
        else:
            grads = {g: torch.empty_like(t) for g, t in flat.items()}
            parts, oks = [], []
            for a in range(0, self.G, c):
                sl = slice(a, min(a + c, self.G))
                leaves = {g: t[sl].detach().requires_grad_(True) for g, t in flat.items()}
                target = {g: t[sl] for g, t in self.target_flat.items()}
                m, ok_c, gr = self._chunk_fn(self._leaves(leaves), target, sl, obs[sl], action[sl], next_obs[sl],
                                          {k: v[sl] for k, v in noise.items()})
                for g, x in zip(groups, gr):
                    grads[g][sl] = self._flat_grad(x)
                parts.append(m)
                oks.append(ok_c)
            metrics = {k: torch.cat([m[k] for m in parts]) for k in parts[0]}
            ok = torch.cat(oks)
        with torch.no_grad():
            new_active = active & ok
            tau = torch.where(new_active, torch.full_like(self.gamma, self.hp.tau), torch.zeros_like(self.gamma))
            if self.adam == "onepass":  # in place over every tensor of every group, no host sync
                opts = [self.opt[g] for g in groups]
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
                onepass_step(opts, owner, ps, gs, ms, vs, new_active)
                torch._foreach_lerp_([self.target_flat[g] for g in ("F", "B")], [flat[g].detach() for g in ("F", "B")],
                                     [tau[:, None]] * 2)
                return metrics, new_active
            if self.fused_adam:  # in place over all groups, no host sync
                foreach_step([self.opt[g] for g in groups], [flat[g].detach() for g in groups],
                             [grads[g] for g in groups], new_active)
                torch._foreach_lerp_([self.target_flat[g] for g in ("F", "B")], [flat[g].detach() for g in ("F", "B")],
                                     [tau[:, None]] * 2)
                return metrics, new_active
            all_active = bool(new_active.all())  # one host sync per update
            for g in groups:
                self.opt[g].step({"flat": grads[g]}, new_active, all_active)
            for g in ("F", "B"):
                self.target_flat[g].lerp_(flat[g].detach(), tau[:, None])
        return metrics, new_active

    def _leaves(self, flat: dict) -> dict:
        """lean_grads: one leaf per named tensor, a view of the flat storage (no zero-padded
        gradients); made outside `_chunk` so a compiled `_chunk` creates no leaf."""
        if not self.lean_grads:
            return flat
        specs = self.model.specs
        return {g: {n: v.detach().requires_grad_(True) for n, v in specs[g].views(t.detach()).items()}
                for g, t in flat.items()}

    def _chunk(self, leaves: dict, target_flat: dict, sl: slice, obs, action, next_obs, noise):
        """Losses and gradients of the members in `sl` (their flat parameters `leaves`, or
        their per-tensor leaves from `_leaves`)."""
        specs = self.model.specs
        if self.lean_grads:
            p = leaves if isinstance(next(iter(leaves.values())), dict) else self._leaves(leaves)
        else:
            p = {g: specs[g].views(t) for g, t in leaves.items()}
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
            a_next = noisy_action(actor_mean(p["actor"], fn, z), noise["eps_target"], hp.actor_std, hp.actor_clip)
            Ft = forward_net(target["F"], fn, a_next, z)  # (G, K, N, d)
            Bt = backward_net(target["B"], fn)  # (G, N, d)
            T = measure(Ft, Bt).amin(dim=1)  # (G, N, N)
            T_diag = measure_diag(Ft, Bt).amin(dim=1)  # (G, N)
        F, e_sz = forward_net(p["F"], f_obs, action, z, return_e_sz=True)  # (G, K, N, d)
        M = measure(F, Bn)  # (G, K, N, N)
        discount = gamma[:, None].expand(-1, N)  # (G, N)
        l_fb, offdiag, diag = fb_loss(M, T, discount, measure_diag(F, Bn), T_diag)
        l_orth, orth_err = orth_loss(Bn)
        # actor: F's parameters and the features detached
        fo = f_obs.detach()
        a_pi = noisy_action(actor_mean(p["actor"], fo, z), noise["eps_actor"], hp.actor_std, hp.actor_clip)
        # Emb(s ++ z) does not depend on the action: reuse the FB pass's, detached
        F_pi = forward_net({n: t.detach() for n, t in p["F"].items()}, fo, a_pi, z, e_sz=e_sz.detach())
        q = q_value(F_pi, z, "min")  # (G, N)
        l_actor = -q.mean(dim=1)  # (G,)
        total = (l_fb + hp.orth_coef * l_orth + l_actor).sum()
        if self.lean_grads:  # per group, the list of per-tensor gradients
            wrt = [x for grp in p.values() for x in grp.values()]
            parts = torch.autograd.grad(total, wrt, allow_unused=True)
            parts = [x if x is not None else torch.zeros_like(w) for x, w in zip(parts, wrt)]
            grads, i = [], 0
            for grp in p.values():
                grads.append(parts[i: i + len(grp)])
                i += len(grp)
        else:
            grads = torch.autograd.grad(total, list(leaves.values()))
        with torch.no_grad():
            abs_q = q.abs().mean(dim=1)  # (G,)
            ok = torch.isfinite(l_fb) & torch.isfinite(l_orth) & torch.isfinite(l_actor) & (abs_q <= bound)
            metrics = {
                "loss_fb": l_fb.detach(), "fb_offdiag": offdiag.detach(), "fb_diag": diag.detach(),
                "loss_orth": l_orth.detach(), "orth_error": orth_err.detach(), "loss_actor": l_actor.detach(),
                "train_mean_abs_q": abs_q, "fb_mean": M.detach().mean(dim=(1, 2, 3)),
            }
        return metrics, ok, grads

    @staticmethod
    def _flat_grad(x):
        """A group's gradient as one (G, P) tensor: the flat gradient itself, or the per-tensor
        gradients (lean_grads) concatenated in the spec's order."""
        if isinstance(x, torch.Tensor):
            return x
        return torch.cat([t.reshape(t.shape[0], -1) for t in x], dim=1)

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
