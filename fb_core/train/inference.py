"""Loading trained runs (never executing code: `torch.load(weights_only=True)`, JSON) and the
quantities the figures need: Q over a grid, the SR slice F(s0, a, z)^T B(s') over a grid, the
effective rank of F B^T on the saved replay transitions, the visited positions.

All functions work on one run (G = 1 internally).
"""

from __future__ import annotations

import json
import pathlib
from dataclasses import dataclass

import numpy as np
import torch

from fb_core.envs import PointMaze
from fb_core.fb.agent import FBModel
from fb_core.fb.layers import one_thread, project
from fb_core.fb.networks import NetShape, backward_net
from fb_core.train.config import TrainConfig, config_from_dict
from fb_core.train.diagnostics import spectral_metrics
from fb_core.train.evaluation import derive_seed

#: The four cardinal action directions (Q and the SR slice are averaged over them, as the
#: paper's fig:cover does).
CARDINAL_ACTIONS = torch.tensor([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


@dataclass
class LoadedRun:
    cfg: TrainConfig
    model: FBModel  # G = 1
    featurize: object  # positions (..., 2) -> features or images

    def features(self, xy: torch.Tensor) -> torch.Tensor:
        """(N, 2) positions -> (1, N, o) model inputs."""
        return self.model.features(self.featurize(xy.reshape(1, -1, 2).float()))


def load_run(run_dir) -> LoadedRun:
    """The final model of a run dir (model.pt, config.json)."""
    from fb_core.train.trainer import MODEL, Featurizer

    run_dir = pathlib.Path(run_dir)
    blob = torch.load(run_dir / MODEL, weights_only=True)
    cfg = config_from_dict(blob["config"])
    feat = Featurizer(cfg, "cpu")
    flat = {g: t[None].clone() for g, t in blob["flat_params"].items()}  # (1, P)
    return LoadedRun(cfg=cfg, model=FBModel(_shape(cfg, feat), flat), featurize=feat)


def _shape(cfg: TrainConfig, feat) -> NetShape:
    return NetShape(
        obs_dim=feat.obs_dim,
        d=cfg.d,
        hidden=cfg.hidden,
        ensemble=cfg.ensemble,
        pixels=cfg.obs == "pixels",
        pixel_size=cfg.pixel_size,
        cnn_channels=cfg.cnn_channels,
    )


def grid_points(env_name: str, n: int = 64) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An n x n grid of pixel centres over the arena: (xs (n,), ys (n,), free (n, n) bool,
    indexed [iy, ix])."""
    env = PointMaze(env_name, num_envs=1, seed=0)
    xmin, xmax, ymin, ymax = env.bounds
    xs = xmin + (np.arange(n) + 0.5) * (xmax - xmin) / n
    ys = ymin + (np.arange(n) + 0.5) * (ymax - ymin) / n
    X, Y = np.meshgrid(xs, ys)  # (n, n) indexed [iy, ix]
    xy = torch.tensor(np.stack([X, Y], -1).reshape(-1, 2), dtype=torch.float32)
    free = ~env.in_wall(xy).numpy().reshape(n, n)
    return xs, ys, free


def _grid_xy(env_name: str, n: int) -> torch.Tensor:
    xs, ys, _ = grid_points(env_name, n)
    X, Y = np.meshgrid(xs, ys)
    return torch.tensor(np.stack([X, Y], -1).reshape(-1, 2), dtype=torch.float32)  # (n*n, 2)


@torch.no_grad()
def goal_z(run: LoadedRun, goal_xy) -> torch.Tensor:
    """z = proj(B(goal)) (1, d)."""
    return run.model.goal_z(run.features(torch.as_tensor(goal_xy, dtype=torch.float32).reshape(1, 2)))[0]


@torch.no_grad()
def q_grid(run: LoadedRun, goal_xy, n: int = 64, agg: str = "min") -> np.ndarray:
    """Q(s, a, z_goal) = agg_k F_k(s, a, z) . z over an n x n grid of s, mean over the four
    cardinal actions; (n, n) indexed [iy, ix], NaN inside walls."""
    z = goal_z(run, goal_xy)  # (1, d)
    xy = _grid_xy(run.cfg.env, n)
    f = run.features(xy)  # (1, M, o)
    M = xy.shape[0]
    qs = [run.model.q(f, a.expand(1, M, 2), z.expand(1, M, -1), agg)[0] for a in CARDINAL_ACTIONS]
    q = torch.stack(qs).mean(0).reshape(n, n).numpy()
    _, _, free = grid_points(run.cfg.env, n)
    return np.where(free, q, np.nan)


@torch.no_grad()
def sr_slice_grid(run: LoadedRun, start_xy, z=None, goal_xy=None, n: int = 64) -> np.ndarray:
    """F(s0, a, z)^T B(s') (ensemble mean) for s' over an n x n grid, mean over the four
    cardinal actions a; z = proj(B(goal_xy)) when a goal is given, else the given z (d,),
    else the z of s0 itself. (n, n) indexed [iy, ix], NaN inside walls."""
    s0 = torch.as_tensor(start_xy, dtype=torch.float32).reshape(1, 2)
    if z is None:
        z = goal_z(run, goal_xy if goal_xy is not None else s0)
    z = torch.as_tensor(z, dtype=torch.float32).reshape(1, 1, -1)
    f0 = run.features(s0).expand(1, 4, -1) if not run.cfg.obs == "pixels" else run.features(s0.expand(4, 2))
    xy = _grid_xy(run.cfg.env, n)
    sr = run.model.sr(f0, CARDINAL_ACTIONS[None], z.expand(1, 4, -1), run.features(xy))[0]  # (4, M)
    _, _, free = grid_points(run.cfg.env, n)
    return np.where(free, sr.mean(0).reshape(n, n).numpy(), np.nan)


def init_run(run_or_cfg) -> LoadedRun:
    """A run's networks as the trainer initialises them (a LoadedRun, or a TrainConfig before any
    training): the init generator it seeds from the config's seed (trainer._INIT) and the config's
    init gains, before any update."""
    from fb_core.fb.networks import init_params
    from fb_core.train.config import agent_hparams
    from fb_core.train.trainer import _INIT, Featurizer

    cfg = run_or_cfg.cfg if isinstance(run_or_cfg, LoadedRun) else run_or_cfg
    feat = run_or_cfg.featurize if isinstance(run_or_cfg, LoadedRun) else Featurizer(cfg, "cpu")
    shape, hp = _shape(cfg, feat), agent_hparams(cfg)
    gen = torch.Generator().manual_seed(derive_seed(cfg.seed, _INIT))
    flat = init_params(shape, [gen], "cpu", hp.f_init_gain, hp.conv_init_gain)
    return LoadedRun(cfg=cfg, model=FBModel(shape, flat), featurize=feat)


#: The grid whose free cell centres representation_spread reads (24 x 24: 464 free points on Four-Rooms).
SPREAD_GRID = 24


@torch.no_grad()
def representation_spread(run: LoadedRun, n: int = SPREAD_GRID) -> dict:
    """How much a run's representation tells states apart, over the free points of an n x n grid
    of the arena (issue 41's diagnosis of the image pilots' rank-1 start):

    - feature_spread: the mean distance of the observation features (RBF, or the pixel encoder's
      output) from their mean, over the norm of that mean (0: every state looks the same);
    - b_mean_cosine: the mean cosine between the B embeddings of every pair of points (1: B
      gives every state the same direction, so F B^T has rank 1);
    - b_stable_rank: sum of squared singular values over the largest squared one, of the (M, d)
      matrix of B embeddings (1 to d)."""
    xs, ys, free = grid_points(run.cfg.env, n)
    X, Y = np.meshgrid(xs, ys)
    xy = torch.tensor(np.stack([X, Y], -1).reshape(-1, 2)[free.reshape(-1)], dtype=torch.float32)  # (M, 2)
    x = run.features(xy)  # (1, M, o)
    b = backward_net(run.model.params["B"], x)[0].double()  # (M, d)
    x = x[0].double()
    mean = x.mean(0)
    unit = b / b.norm(dim=1, keepdim=True)
    with one_thread():  # LAPACK's roundings depend on the thread count
        sv = torch.linalg.svdvals(b)
    return {
        "points": int(xy.shape[0]),
        "feature_spread": float((x - mean).norm(dim=1).mean() / mean.norm()),
        "b_mean_cosine": float((unit @ unit.T).mean()),
        "b_stable_rank": float((sv**2).sum() / sv[0] ** 2),
    }


def load_replay(run_dir) -> dict:
    """replay.pt: obs, action, next_obs (up to 20k rows of (x, y) / actions) and visited_cells."""
    from fb_core.train.trainer import REPLAY

    return torch.load(pathlib.Path(run_dir) / REPLAY, weights_only=True)


def visited_xy(run_dir) -> np.ndarray:
    """Visited positions (M, 2) for the coverage scatter."""
    return load_replay(run_dir)["next_obs"].numpy()


@torch.no_grad()
def fb_spectrum(run: LoadedRun, run_dir, n: int = 512, seed: int = 0) -> dict:
    """The paper's continuous spectral metrics recomputed from the saved model and replay:
    n replay transitions, one z ~ proj(N(0, I)) (from `seed`), rows of F B^T softmax-normalised
    to sum to 1 / (1 - gamma). Returns singular values, stable_rank, spectral_entropy."""
    rep = load_replay(run_dir)
    gen = torch.Generator().manual_seed(int(seed))
    m = rep["obs"].shape[0]
    idx = torch.randperm(m, generator=gen)[: min(n, m)]
    z = project(torch.randn(1, 1, run.cfg.d, generator=gen)).expand(1, len(idx), -1)
    f, a, f2 = run.features(rep["obs"][idx]), rep["action"][idx][None], run.features(rep["next_obs"][idx])
    M = run.model.sr(f, a, z, f2)  # (1, n, n)
    gamma = torch.tensor([run.cfg.gamma])
    Mn = torch.softmax(M.double(), -1) / (1 - gamma.double())[:, None, None]
    out = {k: float(v[0]) for k, v in spectral_metrics(M, gamma).items()}
    with one_thread():  # LAPACK's roundings depend on the thread count
        out["singular_values"] = torch.linalg.svdvals(Mn)[0].numpy()
    return out


def load_metrics(run_dir) -> list[dict]:
    """The training curve: one dict per evaluation (metrics.jsonl)."""
    with open(pathlib.Path(run_dir) / "metrics.jsonl", encoding="utf-8") as fh:
        return [json.loads(line) for line in fh if line.strip()]
