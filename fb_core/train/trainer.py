"""The population trainer: G FB agents with the same shape settings, trained in lockstep as
one batched model, each with its own k-repeat environment(s), replay buffer, z's and random
streams.

Per agent step (all members at once):
1. acting z: held for `z_hold` agent steps, redrawn at episode start; drawn like the training
   z (proj(N(0, I)), or with prob. `z_buffer_ratio` B of a random replay state);
2. actions: uniform random during the `warmup_steps` first agent steps, then the actor's mean
   plus Gaussian noise (std `actor_std`, unclipped as in both references), clamped to the box
   (straight-through, `noisy_action`);
3. one k-repeat environment step per environment; the transition (s, a, s') goes to the
   member's replay (s' = the true next position, before any auto-reset);
4. after warm-up, one gradient step (`FBAgent.update`) on `batch_size` replay transitions.

Random numbers: member g has its own streams (network init, agent noise, environment,
diagnostics), seeded from its `seed` only, and draws the same amounts whatever the
population, so a member trained alone and in a population gives the same numbers (CPU).

The simulation (TrainConfig.sim = 'device'): all members' environments are one PointMaze of
G * num_envs environments on the trainer's device, stepped with a per-environment k by masking
(`PointMaze.step_masked`); the agent's and the environments' random numbers come from
counter-based streams on the device (fb_core/train/rng.py; the counter is the agent step or
the gradient step, so a resume needs no generator state); the replay, the visited cells and
the divergence bookkeeping stay on the device. A training step has no host sync and no
host-to-device copy: the host reads values only at evaluations, checkpoints and the
all-diverged check (made at each evaluation). Evaluation runs every member's episodes in one
batched PointMaze on the device too.

Execution options (fb_core/train/options.py: TF32, grouped pixel convolutions, torch.compile)
change how, not what, except TF32 on CUDA.

Every `eval_interval` gradient steps (and at the end): evaluation (fb_core/train/evaluation.py),
diagnostics (fb_core/train/diagnostics.py), the means of the training losses since the last
evaluation; appended to metrics.jsonl. Every `checkpoint_interval` steps (and at the end):
checkpoint.pt with everything needed to resume exactly.
"""

from __future__ import annotations

import bisect
import math
import pathlib
import time

import torch

from fb_core.envs import PointMaze, RBFEncoder
from fb_core.envs.exploration import coverage_checkpoints
from fb_core.envs.pointmaze import tasks_from_draws
from fb_core.fb.agent import FBAgent
from fb_core.fb.buffer import PopulationReplay
from fb_core.fb.layers import bmm, one_thread, project
from fb_core.fb.networks import NetShape, backward_net, noisy_action
from fb_core.io import atomic_torch_save, atomic_write_json, atomic_write_text
from fb_core.train.config import TrainConfig, agent_hparams, config_to_dict
from fb_core.train.diagnostics import compute_diagnostics
from fb_core.train.evaluation import derive_seed, eval_tasks, random_baseline, run_episodes_device
from fb_core.train.options import TrainerOptions
from fb_core.train.rng import CounterRNG

CHECKPOINT = "checkpoint.pt"
MODEL = "model.pt"
REPLAY = "replay.pt"
METRICS = "metrics.jsonl"
SUMMARY = "summary.json"
CONFIG = "config.json"
REPLAY_SAMPLE = 20_000  # visited positions saved for the coverage scatter
TRAIN_METRICS = (
    "loss_fb",
    "fb_offdiag",
    "fb_diag",
    "loss_orth",
    "orth_error",
    "loss_actor",
    "train_mean_abs_q",
    "fb_mean",
)
#: The last evaluation's values that a run's summary.json carries (non-finite -> None).
SUMMARY_METRICS = (
    "success_rate",
    "random_success_rate",
    "episodic_return",
    "random_episodic_return",
    "coverage",
    "path_coverage",
    "bellman_error",
    "normalized_bellman_error",
    "stable_rank",
    "spectral_entropy",
    "mean_abs_q",
    "fb_row_mean",
    "fb_diag_mean",
    "orth_error",
    "loss_fb",
    "mean_episode_length",
)

# Seeds of a member's independent random streams.
_INIT, _AGENT, _ENV, _DIAG = 1, 2, 3, 4
# Streams of the counter-based generators.
S_ZACT, S_EPS, S_MIX, S_ZIDX, S_ACT, S_IDX, S_UPD_N, S_UPD_U = range(8)
S_CELL_A, S_CELL_B, S_NOISE = range(3)


class Featurizer:
    """Positions -> network inputs: RBF features (state) or rendered images (pixels)."""

    def __init__(self, cfg: TrainConfig, device):
        env = PointMaze(cfg.env, num_envs=1, seed=0)
        self.bounds = env.bounds
        self.pixels = cfg.obs == "pixels"
        self.device = torch.device(device)
        if self.pixels:
            from fb_core.envs import PixelRenderer

            self.renderer = PixelRenderer(cfg.env, size=cfg.pixel_size, device=self.device)
            self.obs_dim = 0
        else:
            self.rbf = RBFEncoder(self.bounds, n_per_axis=cfg.rbf_per_axis).to(self.device)
            self.obs_dim = self.rbf.out_dim

    def __call__(self, xy: torch.Tensor) -> torch.Tensor:
        """xy (..., 2) -> (..., o) float features or (..., H, W, 3) uint8 images."""
        xy = xy.to(self.device)
        if self.pixels:
            lead = xy.shape[:-1]
            img = self.renderer.render(xy.reshape(-1, 2))  # (M, H, W, 3)
            return img.reshape(*lead, *img.shape[1:])
        return self.rbf(xy)


def random_shift(img: torch.Tensor, u: torch.Tensor, pad: int) -> torch.Tensor:
    """DrQ random shift: img (M, H, W, 3), u (M, 2) uniforms -> shifted by up to +-pad pixels
    (replicate padding)."""
    if pad == 0:
        return img
    M, H, W, C = img.shape
    x = img.permute(0, 3, 1, 2).float()
    x = torch.nn.functional.pad(x, (pad, pad, pad, pad), mode="replicate")  # (M, C, H+2p, W+2p)
    off = (u * (2 * pad + 1)).long().clamp_max(2 * pad)  # (M, 2)
    rows = off[:, 0, None] + torch.arange(H, device=img.device)  # (M, H)
    cols = off[:, 1, None] + torch.arange(W, device=img.device)  # (M, W)
    m = torch.arange(M, device=img.device)[:, None, None]
    out = x.permute(0, 2, 3, 1)[m, rows[:, :, None], cols[:, None, :]]  # (M, H, W, C)
    return out


class PopulationTrainer:
    def __init__(
        self,
        configs: list[TrainConfig],
        run_dirs: list[pathlib.Path],
        device="cpu",
        log=print,
        options: TrainerOptions | None = None,
    ):
        torch.set_flush_denormal(True)
        self.opts = TrainerOptions() if options is None else options
        self.cfgs = list(configs)
        self.dirs = [pathlib.Path(p) for p in run_dirs]
        self.device = torch.device(device)
        self.log = log
        c = self.cfgs[0]
        self.c = c
        self.G = G = len(self.cfgs)
        if self.device.type == "cuda":  # TF32 is process-wide in torch
            torch.backends.cuda.matmul.allow_tf32 = bool(self.opts.tf32)
            torch.backends.cudnn.allow_tf32 = bool(self.opts.tf32)
        self.feat = Featurizer(c, self.device)
        self.shape = NetShape(
            obs_dim=self.feat.obs_dim,
            d=c.d,
            hidden=c.hidden,
            ensemble=c.ensemble,
            pixels=c.obs == "pixels",
            pixel_size=c.pixel_size,
            cnn_channels=c.cnn_channels,
        )
        hp = agent_hparams(c)
        init_gens = [torch.Generator().manual_seed(derive_seed(cfg.seed, _INIT)) for cfg in self.cfgs]
        self.agent = FBAgent(
            self.shape,
            hp,
            init_gens,
            gamma=[x.gamma for x in self.cfgs],
            lr_f=[x.lr_f for x in self.cfgs],
            lr_b=[x.lr_b for x in self.cfgs],
            lr_actor=[x.lr_actor for x in self.cfgs],
            divergence_bound=[x.divergence_bound for x in self.cfgs],
            device=self.device,
            grouped_conv=self.opts.use_grouped_conv(self.device),
            compile_mode=self.opts.compile,
            compile_backend=self.opts.compile_backend,
        )
        n = c.num_envs
        self.rng = CounterRNG([derive_seed(cfg.seed, _AGENT) for cfg in self.cfgs], self.device)
        self.env_rng = CounterRNG([derive_seed(cfg.seed, _ENV) for cfg in self.cfgs], self.device)
        self.env = PointMaze(c.env, num_envs=G * n, device=self.device, seed=0, max_steps=c.max_steps)
        self.k_env = torch.tensor([cfg.k for cfg in self.cfgs], device=self.device).repeat_interleave(n)  # (G*n,)
        self.kmax = max(cfg.k for cfg in self.cfgs)
        self.max_steps_env = torch.full((G * n,), c.max_steps, dtype=torch.long, device=self.device)
        start, goal = self._env_tasks(-1)
        self.env.pos, self.env.goal = start, goal
        self.env.steps = torch.zeros(G * n, dtype=torch.long, device=self.device)
        self._env_step = self.env.step_masked
        if self.opts.compile != "off":
            mode = None if self.opts.compile == "default" else self.opts.compile
            self._env_step = torch.compile(
                self.env.step_masked, mode=mode, backend=self.opts.compile_backend, dynamic=False
            )
        cap = min(c.replay_size, (c.warmup_steps + c.steps) * n)
        self.buffer = PopulationReplay(G, cap, {"obs": 2, "action": 2, "next_obs": 2}, device=self.device)
        rows, cols = self.env.shape
        self.grid_shape = (rows, cols)
        self.free = torch.zeros(rows * cols, dtype=torch.bool, device=self.device)
        fc = self.env.free_cells
        self.free[fc[:, 0] * cols + fc[:, 1]] = True
        self.eval_starts, self.eval_goals = eval_tasks(c.env, c.eval_episodes, c.eval_seed)
        # mutable training state
        self.step = 0  # gradient steps done
        self.agent_step = 0  # agent (environment) steps done
        self.obs_xy = self.env.pos.reshape(G, n, 2).clone()  # (G, n, 2)
        self.z_act = torch.zeros(G, n, c.d, device=self.device)  # (G, n, d)
        self.hold = torch.zeros(G, n, dtype=torch.long, device=self.device)  # agent steps since z was drawn
        self.new_episode = torch.ones(G, n, dtype=torch.bool, device=self.device)
        # cells reached by a move (a reset start is not exploration: uniform starts alone would
        # cover most cells), and the coverage curve at fixed base steps (coverage_checkpoints)
        # Two counts of the cells reached (issue 38): `visited`, the position at the end of each agent step
        # (the replay's next states: one position per decision, so at equal base steps a k = 50 run records a
        # fiftieth of k = 1's positions), and `visited_path`, the position after every base step of every
        # repeat (coverage along the path; its last column is a sink for base steps not taken). The path
        # metric only reads positions: every other number of a run is the same bits with or without it.
        self.visited = torch.zeros(G, rows * cols, dtype=torch.bool, device=self.device)
        self.visited_path = torch.zeros(G, rows * cols + 1, dtype=torch.bool, device=self.device)
        self.base_per_step = [cfg.k * n for cfg in self.cfgs]  # nominal base steps per agent step
        self.cov_at = [coverage_checkpoints(b * (c.warmup_steps + c.steps)) for b in self.base_per_step]
        C = max(1, max(len(x) for x in self.cov_at))
        self.cov_curve = torch.full((G, C), -1.0, device=self.device)  # (G, C) endpoint metric at base steps
        self.cov_curve_path = torch.full((G, C), -1.0, device=self.device)  # (G, C) path metric at base steps
        # the same two metrics at equal AGENT steps (the paper's way: one interaction in the k-repeat
        # environment per training step), on the same grid counted in agent steps (all environments together)
        self.cov_at_agent = coverage_checkpoints(n * (c.warmup_steps + c.steps))
        Ca = max(1, len(self.cov_at_agent))
        self.cov_agent = torch.full((G, 2, Ca), -1.0, device=self.device)  # (G, [endpoint, path], Ca)
        self.active = torch.ones(G, dtype=torch.bool, device=self.device)
        self.all_diverged = False  # updated at each evaluation (a host read)
        self.diverged_step = torch.full((G,), -1, dtype=torch.long, device=self.device)
        self.acc = {m: torch.zeros(G, dtype=torch.float64, device=self.device) for m in TRAIN_METRICS}
        self.acc_n = 0
        self.history: list[list[dict]] = [[] for _ in range(G)]
        self.timing = {"collect": 0.0, "update": 0.0, "eval": 0.0, "checkpoint": 0.0}
        # seconds per evaluation interval (collect, update, eval, checkpoint), for finding where
        # and when a run slows down; in the summary and in one log line per evaluation
        self.timing_intervals: list[dict] = []
        self._timing_mark = dict(self.timing)
        self.finished = False

    # ------------------------------------------------------------------ helpers
    def _env_tasks(self, t: int) -> tuple[torch.Tensor, torch.Tensor]:
        """The reset draws of agent step t (for every environment; used where one
        finishes): (start (G*n, 2), goal (G*n, 2)) from the members' environment streams."""
        n, F = self.c.num_envs, self.env.free_cells.shape[0]
        t = t + 1  # counter >= 0 (t = -1: the first episodes)
        a, b, u = self.env_rng.draws(
            [("index", S_CELL_A, t, n, F), ("index", S_CELL_B, t, n, F - 1), ("uniform", S_NOISE, t, 4 * n)]
        )  # (G, n), (G, n), (G, 4n)
        u = u.reshape(self.G, n, 4)
        start, goal = tasks_from_draws(self.env.free_cells, a, b, u)  # (G, n, 2)
        return start.reshape(-1, 2), goal.reshape(-1, 2)

    def _visit(self, xy: torch.Tensor) -> None:
        cells = self.env.cell_of(xy)  # (G, n, 2)
        rows, cols = self.grid_shape
        flat = (cells[..., 0].clamp(0, rows - 1) * cols + cells[..., 1].clamp(0, cols - 1)).reshape(self.G, -1)
        self.visited.scatter_(1, flat, True)

    def _visit_path(self, path_obs: torch.Tensor, path_active: torch.Tensor) -> None:
        """Mark the cell of every base step taken: path_obs (kmax, G*n, 2), path_active (kmax, G*n)."""
        rows, cols = self.grid_shape
        cells = self.env.cell_of(path_obs)  # (kmax, G*n, 2)
        flat = cells[..., 0].clamp(0, rows - 1) * cols + cells[..., 1].clamp(0, cols - 1)  # (kmax, G*n)
        flat = torch.where(path_active, flat, torch.full_like(flat, rows * cols))  # not taken -> the sink column
        kmax, n = flat.shape[0], self.c.num_envs
        flat = flat.reshape(kmax, self.G, n).permute(1, 0, 2).reshape(self.G, kmax * n)  # (G, kmax*n)
        self.visited_path.scatter_(1, flat, True)

    def coverage(self, path: bool = False) -> torch.Tensor:
        """Share of free maze cells reached by a move of each member (G,): the cells of the
        replay's next states (reset starts are not counted), or with path=True the cells of every
        base step's position (coverage along the path)."""
        vis = self.visited_path[:, :-1] if path else self.visited
        return (vis & self.free).sum(1).float() / self.free.sum()

    def _record_coverage(self) -> None:
        """After agent step self.agent_step: write the coverage of each member whose base steps
        passed one or more of its checkpoints (a host-side schedule: no device sync)."""
        t, cov = self.agent_step, None
        for g, per in enumerate(self.base_per_step):
            i, j = bisect.bisect_right(self.cov_at[g], (t - 1) * per), bisect.bisect_right(self.cov_at[g], t * per)
            if j > i:  # checkpoints i..j-1 passed during this step
                cov = (self.coverage(), self.coverage(path=True)) if cov is None else cov
                self.cov_curve[g, i:j] = cov[0][g]
                self.cov_curve_path[g, i:j] = cov[1][g]
        n = self.c.num_envs
        i, j = bisect.bisect_right(self.cov_at_agent, (t - 1) * n), bisect.bisect_right(self.cov_at_agent, t * n)
        if j > i:  # agent-step checkpoints (the same for every member)
            cov = (self.coverage(), self.coverage(path=True)) if cov is None else cov
            self.cov_agent[:, 0, i:j] = cov[0][:, None]
            self.cov_agent[:, 1, i:j] = cov[1][:, None]

    def coverage_curve(self, g: int) -> dict:
        """Member g's coverage curve: {"base_steps": [...], "coverage": [...]} at the checkpoints
        reached so far."""
        vals = self.cov_curve[g].cpu().tolist()
        pts = [(b, v) for b, v in zip(self.cov_at[g], vals) if v >= 0]
        return {"base_steps": [b for b, _ in pts], "coverage": [round(v, 6) for _, v in pts]}

    def path_coverage_curve(self, g: int) -> dict:
        """Member g's coverage along the path at the same base-step checkpoints."""
        vals = self.cov_curve_path[g].cpu().tolist()
        pts = [(b, v) for b, v in zip(self.cov_at[g], vals) if v >= 0]
        return {"base_steps": [b for b, _ in pts], "coverage": [round(v, 6) for _, v in pts]}

    def agent_coverage_curve(self, g: int) -> dict:
        """Member g's two coverage metrics at equal agent steps: {"agent_steps", "coverage" (the
        endpoint metric), "path_coverage"} at the agent-step checkpoints reached so far."""
        end, path = self.cov_agent[g].cpu().tolist()
        pts = [(a, e, p) for a, e, p in zip(self.cov_at_agent, end, path) if e >= 0]
        return {
            "agent_steps": [a for a, _, _ in pts],
            "coverage": [round(e, 6) for _, e, _ in pts],
            "path_coverage": [round(p, 6) for _, _, p in pts],
        }

    def _features(self, xy: torch.Tensor, u_shift: torch.Tensor | None = None) -> torch.Tensor:
        """(G, N, 2) -> (G, N, o) RBF features, or (G, N, H, W, 3) (augmented if u_shift)."""
        f = self.feat(xy)
        if self.shape.pixels and u_shift is not None:
            G, N = xy.shape[:2]
            f = random_shift(f.reshape(G * N, *f.shape[2:]), u_shift.reshape(G * N, 2), self.c.aug_pad)
            f = f.reshape(G, N, *f.shape[1:])
        return f

    # ------------------------------------------------------------------ one agent step
    @torch.no_grad()
    @one_thread()  # small products whose MKL roundings depend on the thread count; too small to gain from 2
    def collect(self) -> None:
        """One agent step of every member on the device: no host sync, no host-to-device copy."""
        c, G, n, d, t = self.c, self.G, self.c.num_envs, self.c.d, self.agent_step
        need = self.new_episode | (self.hold >= c.z_hold)  # (G, n)
        warm = t < c.warmup_steps
        # every draw of this step at once (CounterRNG.draws: the numbers of one call each)
        req = [("normal", S_ZACT, t, n * d), ("uniform", S_ACT, t, 2 * n) if warm else ("normal", S_EPS, t, 2 * n)]
        if self.buffer.size > 0:
            req += [("index", S_ZIDX, t, n, self.buffer.size), ("uniform", S_MIX, t, n)]
        drawn = self.rng.draws(req)
        z_new = project(drawn[0].reshape(G, n, d))
        if self.buffer.size > 0:
            idx, u_mix = drawn[2], drawn[3]  # (G, n), (G, n)
            zb = backward_net(self.agent.params["B"], self.model_features(self.buffer.gather("next_obs", idx)))
            z_new = torch.where((u_mix < c.z_buffer_ratio).unsqueeze(-1), zb, z_new)
        self.z_act = torch.where(need.unsqueeze(-1), z_new, self.z_act)
        self.hold = torch.where(need, torch.ones_like(self.hold), self.hold + 1)
        obs = self.obs_xy
        if warm:
            action = drawn[1].reshape(G, n, 2) * 2.0 - 1.0
        else:
            mu = self.agent.model.act(self.model_features(obs), self.z_act)
            action = noisy_action(mu, drawn[1].reshape(G, n, 2), c.actor_std, None)  # unclipped (both references)
        start, goal = self._env_tasks(t)
        res = self._env_step(
            action.reshape(G * n, 2), self.k_env, self.kmax, self.max_steps_env, start, goal, path=True
        )
        final = res.final_obs.reshape(G, n, 2)
        self.buffer.add(obs=obs, action=action, next_obs=final)
        self._visit(final)
        self._visit_path(res.path_obs, res.path_active)
        self.obs_xy = res.obs.reshape(G, n, 2)
        self.new_episode = (res.terminated | res.truncated).reshape(G, n)
        self.agent_step += 1
        self._record_coverage()

    def model_features(self, xy: torch.Tensor) -> torch.Tensor:
        """Positions (G, N, 2) -> the model's input features (G, N, o) (pixels: encoded)."""
        f = self._features(xy)
        return self.agent.model.features(f)

    def update(self) -> None:
        G, N = self.G, self.c.batch_size
        nn_, nu = self.agent.noise_sizes(N)
        n_shift = 4 * N if self.shape.pixels else 0
        t = self.step
        idx, nrm, uni = self.rng.draws(
            [
                ("index", S_IDX, t, N, self.buffer.size),
                ("normal", S_UPD_N, t, nn_),
                ("uniform", S_UPD_U, t, nu + n_shift),
            ]
        )  # (G, N), (G, nn_), (G, nu')
        noise = self.agent.split_noise(nrm, uni[:, :nu].float(), N)
        obs_xy, action, next_xy = (self.buffer.gather(k, idx) for k in ("obs", "action", "next_obs"))
        if self.shape.pixels:
            sh = uni[:, nu:].float().reshape(G, N, 4)
            obs, nxt = self._features(obs_xy, sh[..., :2]), self._features(next_xy, sh[..., 2:])
        else:
            obs, nxt = self._features(obs_xy), self._features(next_xy)
        metrics, new_active = self.agent.update(obs, action, nxt, noise, self.active)
        self.step += 1
        newly = self.active & ~new_active
        self.diverged_step = torch.where(newly, torch.full_like(self.diverged_step, self.step), self.diverged_step)
        self.active = new_active
        for m in TRAIN_METRICS:
            self.acc[m] += metrics[m].double()
        self.acc_n += 1

    # ------------------------------------------------------------------ evaluation
    @torch.no_grad()
    @one_thread()  # as collect: MKL rounds the (E x h) products of the episodes differently with 2 threads
    def evaluate(self) -> list[dict]:
        c, G = self.c, self.G
        model = self.agent.model
        goals = self.eval_goals.to(self.device).expand(G, -1, -1)  # (G, E, 2)
        z_goal = model.goal_z(self.model_features(goals))  # (G, E, d)
        if c.eval_z == "reward":
            z_goal = self.reward_z(goals, z_goal)

        def policy(t, obs, running):
            return model.act(self.model_features(obs), z_goal)

        out = run_episodes_device(
            c.env, [x.k for x in self.cfgs], c.max_steps, self.eval_starts, self.eval_goals, policy, self.device
        )
        out = {k: v.cpu() for k, v in out.items()}
        # diagnostics batch: per member, seeded by (seed, step)
        Nd = min(c.diag_batch, self.buffer.size)
        dg = [torch.Generator().manual_seed(derive_seed(x.seed, _DIAG, self.step)) for x in self.cfgs]
        u = torch.stack([torch.rand(Nd, generator=g, dtype=torch.float64) for g in dg]).to(self.device)
        zn = torch.stack([torch.randn(c.d, generator=g) for g in dg]).to(self.device)
        idx = self.buffer.indices(u)
        o, a, s2 = (self.buffer.gather(k, idx) for k in ("obs", "action", "next_obs"))
        diag = compute_diagnostics(
            model, self.agent.gamma, self.model_features(o), a, self.model_features(s2), self.model_features(goals), zn
        )
        cov, cov_path = self.coverage().cpu(), self.coverage(path=True).cpu()
        train = {m: (self.acc[m] / max(self.acc_n, 1)).tolist() for m in TRAIN_METRICS}
        diag = {k: v.tolist() for k, v in diag.items()}
        rows = []
        for g, cfg in enumerate(self.cfgs):
            rb = random_baseline(c.env, cfg.k, c.max_steps, self.eval_starts, self.eval_goals, c.eval_seed)
            row = {
                "step": self.step,
                "agent_steps": self.agent_step,
                "env_steps": self.agent_step * c.num_envs * cfg.k,
                "success_rate": float(out["success"][g].float().mean()),
                "episodic_return": float(out["ret"][g].mean()),
                "mean_episode_length": float(out["length"][g].float().mean()),
                **rb,
                "coverage": float(cov[g]),
                "path_coverage": float(cov_path[g]),
                **{m: (train[m][g] if self.acc_n else None) for m in TRAIN_METRICS},
                **{k: v[g] for k, v in diag.items()},
            }
            rows.append(row)
        for m in TRAIN_METRICS:
            self.acc[m].zero_()
        self.acc_n = 0
        return rows

    @torch.no_grad()
    def reward_z(self, goals: torch.Tensor, fallback: torch.Tensor) -> torch.Tensor:
        """Reward inference z_R = proj(sum_i r(s_i) B(s_i)) over replay states s_i (a fixed
        deterministic subsample), r = 1 within the goal radius: goals (G, E, 2) -> (G, E, d);
        `fallback` where no replay state is rewarded."""
        from fb_core.envs import GOAL_TOL

        R = min(self.c.reward_samples, self.buffer.size)
        idx = torch.linspace(0, self.buffer.size - 1, R, device=self.device).long().expand(self.G, R)
        xy = self.buffer.gather("next_obs", idx)  # (G, R, 2)
        B = backward_net(self.agent.params["B"], self.model_features(xy))  # (G, R, d)
        # squared distances elementwise (cdist's matrix product would round by position in the batch)
        r = ((goals[:, :, None, :] - xy[:, None, :, :]).square().sum(-1) <= GOAL_TOL**2).float()  # (G, E, R)
        z = project(bmm(r, B))  # (G, E, d)
        return torch.where((r.sum(-1) > 0).unsqueeze(-1), z, fallback)

    # ------------------------------------------------------------------ checkpoints
    def _env_state(self, g: int) -> dict:
        """Member g's rows of the batched environment (the random streams are stateless)."""
        n = self.c.num_envs
        sl = slice(g * n, (g + 1) * n)
        return {
            "pos": self.env.pos[sl].cpu().clone(),
            "goal": self.env.goal[sl].cpu().clone(),
            "steps": self.env.steps[sl].cpu().clone(),
        }

    def member_checkpoint(self, g: int) -> dict:
        return {
            "version": 1,
            "config": config_to_dict(self.cfgs[g]),
            "step": self.step,
            "agent_step": self.agent_step,
            "finished": self.finished,
            "agent": self.agent.member_state(g),
            "buffer": self.buffer.state(g),
            "gen": None,  # version-1 checkpoints held CPU generator states here; the streams are stateless
            "env": self._env_state(g),
            "obs_xy": self.obs_xy[g].cpu().clone(),
            "z_act": self.z_act[g].cpu().clone(),
            "hold": self.hold[g].cpu().clone(),
            "new_episode": self.new_episode[g].cpu().clone(),
            "visited": self.visited[g].cpu().clone(),
            "cov_curve": self.cov_curve[g].cpu().clone(),
            "visited_path": self.visited_path[g].cpu().clone(),
            "cov_curve_path": self.cov_curve_path[g].cpu().clone(),
            "cov_agent": self.cov_agent[g].cpu().clone(),
            "active": bool(self.active[g]),
            "diverged_step": int(self.diverged_step[g]),
            "acc": {m: float(self.acc[m][g]) for m in TRAIN_METRICS},
            "acc_n": self.acc_n,
            "history": self.history[g],
        }

    def load_member_checkpoint(self, g: int, ck: dict) -> None:
        self.step, self.agent_step, self.finished = int(ck["step"]), int(ck["agent_step"]), bool(ck["finished"])
        self.agent.load_member_state(g, ck["agent"])
        self.buffer.load_state(g, ck["buffer"])
        n = self.c.num_envs
        sl = slice(g * n, (g + 1) * n)
        for key in ("pos", "goal", "steps"):
            t = getattr(self.env, key).clone()
            t[sl] = ck["env"][key].to(t.device)
            setattr(self.env, key, t)
        dev = self.obs_xy.device
        self.obs_xy[g] = ck["obs_xy"].to(dev)
        self.z_act[g] = ck["z_act"].to(self.device)
        self.hold[g] = ck["hold"].to(dev)
        self.new_episode[g] = ck["new_episode"].to(dev)
        self.visited[g] = ck["visited"].to(dev)
        self.cov_curve[g] = ck["cov_curve"].to(dev)
        if "visited_path" in ck:  # checkpoints before the path metric (issue 38) resume without it
            self.visited_path[g] = ck["visited_path"].to(dev)
            self.cov_curve_path[g] = ck["cov_curve_path"].to(dev)
            self.cov_agent[g] = ck["cov_agent"].to(dev)
        self.active[g] = bool(ck["active"])
        self.diverged_step[g] = int(ck["diverged_step"])
        for m in TRAIN_METRICS:
            self.acc[m][g] = float(ck["acc"][m])
        self.acc_n = int(ck["acc_n"])
        self.history[g] = list(ck["history"])

    def save_checkpoints(self) -> None:
        t0 = time.perf_counter()
        for g, d in enumerate(self.dirs):
            atomic_torch_save(d / CHECKPOINT, self.member_checkpoint(g))
        self.timing["checkpoint"] += time.perf_counter() - t0

    def write_metrics(self) -> None:
        import json

        for g, d in enumerate(self.dirs):
            atomic_write_text(d / METRICS, "".join(json.dumps(r, sort_keys=True) + "\n" for r in self.history[g]))

    # ------------------------------------------------------------------ the loop
    def run(self, progress: bool = True, stop_after: int | None = None) -> list[dict]:
        """Train to the end (or, for tests, stop after `stop_after` gradient steps, right after
        a checkpoint, returning []). Resumes from checkpoints found in the run dirs."""
        c = self.c
        for d, cfg in zip(self.dirs, self.cfgs):
            d.mkdir(parents=True, exist_ok=True)
            atomic_write_json(d / CONFIG, config_to_dict(cfg))
        cks = [d / CHECKPOINT for d in self.dirs]
        if any(p.exists() for p in cks):
            loaded = [torch.load(p, weights_only=True) if p.exists() else None for p in cks]
            steps = {ck["step"] if ck else 0 for ck in loaded}
            if len(steps) != 1 or any(ck is None for ck in loaded):
                raise ValueError(
                    "run dirs of one population hold checkpoints of different steps; "
                    "train them in groups of equal step (fb_core.train.api.train_runs does)"
                )
            for g, ck in enumerate(loaded):
                self.load_member_checkpoint(g, ck)
            self.all_diverged = not bool(self.active.any())
            self.log(f"resumed {self.G} run(s) at step {self.step}")
        total = c.warmup_steps + c.steps
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=c.steps, initial=self.step, desc=f"train G={self.G}", unit="upd")
        t_start = time.perf_counter()
        start_step = self.step
        while not self.finished and self.agent_step < total:
            # all diverged: checked at evaluations only (no host sync in a step)
            if self.all_diverged and self.agent_step >= c.warmup_steps:
                self.step = c.steps  # every member diverged: nothing left to train
                self.agent_step = total
                break
            t0 = time.perf_counter()
            self.collect()
            t1 = time.perf_counter()
            self.timing["collect"] += t1 - t0
            if self.agent_step > c.warmup_steps:
                self.update()
                self.timing["update"] += time.perf_counter() - t1
                if bar is not None:
                    bar.update(1)
                last = self.step == c.steps
                if self.step % c.eval_interval == 0 and not last:
                    self._eval_and_log()
                if self.step % c.checkpoint_interval == 0 and not last:
                    self.save_checkpoints()
                    if stop_after is not None and self.step >= stop_after:
                        if bar is not None:
                            bar.close()
                        return []
        if bar is not None:
            bar.close()
        if not self.finished:
            self._eval_and_log(final=True)
            self.finished = True
            self.save_checkpoints()
        wall = time.perf_counter() - t_start
        return self.finalise(wall, self.step - start_step)

    def _eval_and_log(self, final: bool = False) -> None:
        t0 = time.perf_counter()
        rows = self.evaluate()
        self.all_diverged = not bool(self.active.any())
        for g, row in enumerate(rows):
            if final or bool(self.active[g]) or not self.history[g]:
                row["diverged"] = self.diverged_step[g].item() >= 0
                self.history[g].append(row)
        self.write_metrics()
        self.timing["eval"] += time.perf_counter() - t0
        spent = {k: self.timing[k] - self._timing_mark[k] for k in self.timing}
        self._timing_mark = dict(self.timing)
        self.timing_intervals.append({"step": self.step, **{f"{k}_s": round(v, 3) for k, v in spent.items()}})
        self.log(
            f"step {self.step}/{self.c.steps} (G={self.G}, kmax={max(x.k for x in self.cfgs)}): "
            + ", ".join(f"{k} {v:.1f} s" for k, v in spent.items())
            + " since the last evaluation"
        )

    def finalise(self, wall: float, updates: int) -> list[dict]:
        summaries = []
        for g, (cfg, d) in enumerate(zip(self.cfgs, self.dirs)):
            last = self.history[g][-1]
            summary = {
                "env": cfg.env,
                "obs": cfg.obs,
                "k": cfg.k,
                "gamma": cfg.gamma,
                "d": cfg.d,
                "seed": cfg.seed,
                "steps": cfg.steps,
                "gamma_eff": cfg.gamma ** (1.0 / cfg.k),
                "effective_horizon": 1.0 / (1.0 - cfg.gamma ** (1.0 / cfg.k)),
                "diverged": bool(self.diverged_step[g] >= 0),
                "diverged_step": int(self.diverged_step[g]) if self.diverged_step[g] >= 0 else None,
                # the plan that trained it (none of it changes the numbers on CPU: tests/test_train.py)
                "population_size": self.G,
                "device": str(self.device),
                "torch_threads": torch.get_num_threads(),
                "wall_s": wall,
                "agent_updates_per_s": (updates * self.G / wall) if wall > 0 and updates else None,
                "timing_s": dict(self.timing),
                "timing_by_interval": list(self.timing_intervals),
            }
            for key in SUMMARY_METRICS:
                v = last.get(key)
                summary[key] = None if v is None or (isinstance(v, float) and not math.isfinite(v)) else v
            summary["coverage_curve"] = self.coverage_curve(g)  # at fixed base steps (coverage_checkpoints)
            summary["path_coverage_curve"] = self.path_coverage_curve(g)  # the path metric, the same base steps
            summary["coverage_curve_agent"] = self.agent_coverage_curve(g)  # both metrics at equal agent steps
            # model weights and a replay subsample for the figures
            sl = {grp: t[g].detach().cpu().clone() for grp, t in self.agent.model.flat.items()}  # group -> (P,)
            atomic_torch_save(
                d / MODEL,
                {"version": 1, "config": config_to_dict(cfg), "flat_params": sl, "obs_dim": self.shape.obs_dim},
            )
            size = self.buffer.size
            gen = torch.Generator().manual_seed(derive_seed(cfg.seed, 5))
            pick = torch.randperm(size, generator=gen)[: min(REPLAY_SAMPLE, size)].to(self.buffer.data["obs"].device)
            rep = {k: self.buffer.data[k][g, pick].cpu().clone() for k in ("obs", "action", "next_obs")}
            atomic_torch_save(
                d / REPLAY,
                {
                    "version": 1,
                    **rep,
                    "visited_cells": self.visited[g].reshape(self.grid_shape).cpu(),
                    "visited_cells_path": self.visited_path[g, :-1].reshape(self.grid_shape).cpu(),
                },
            )
            # JSON cannot hold NaN/inf reliably across tools: map non-finite to None
            atomic_write_json(d / SUMMARY, summary)
            summaries.append(summary)
        return summaries
