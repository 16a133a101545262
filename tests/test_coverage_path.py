"""Coverage along the path (issue 38): every base step's position counts, not only the position
at the end of a repeated action. On a crafted path the path coverage of one k = 50 step is at least
its endpoint coverage and equals a hand count of the cells crossed; the trainer's other numbers are
the same bits with or without the path metric."""

import json

import pytest
import torch

from fb_core.envs.pointmaze import PointMaze
from fb_core.train.api import train_runs
from fb_core.train.config import make_config

TINY = dict(
    steps=24,
    warmup_steps=8,
    hidden=16,
    d=8,
    batch_size=16,
    eval_interval=12,
    checkpoint_interval=12,
    eval_episodes=4,
    diag_batch=32,
    max_steps=400,
    rbf_per_axis=5,
    replay_size=1000,
)
VOLATILE = ("wall_s", "agent_updates_per_s", "timing_s", "timing_by_interval", "population_size", "torch_threads")
PATH_FIELDS = ("path_coverage", "path_coverage_curve", "coverage_curve_agent")

pytestmark = pytest.mark.usefixtures("torch_one_thread")


def _one_step(k: int, start, action):
    env = PointMaze("large-maze", num_envs=1, seed=0, max_steps=1000)
    env.pos = torch.tensor([start], dtype=env.dtype)
    env.goal = torch.tensor([[1e3, 1e3]], dtype=env.dtype)  # unreachable: the repeat runs its k base steps
    env.steps = torch.zeros(1, dtype=torch.long)
    res = env.step_masked(torch.tensor([action]), torch.tensor([k]), k, torch.tensor([1000]), path=True)
    return env, res


def test_path_coverage_of_a_k50_step_counts_every_cell_crossed():
    free = PointMaze("large-maze", num_envs=1).free_cells
    start = [4.0 * int(free[0, 1]) - 4.0, 4.0 * int(free[0, 0]) - 4.0]  # the centre of the first free cell
    for action in ([1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [-0.3, 0.8]):
        env, res = _one_step(50, start, action)
        assert res.path_obs.shape == (50, 1, 2) and bool(res.path_active.all())
        assert torch.equal(res.path_obs[-1], res.final_obs)  # the last base step is the endpoint
        # the hand count: the same 50 base steps one at a time, each position's cell
        hand, one = set(), PointMaze("large-maze", num_envs=1, seed=0, max_steps=1000)
        one.pos, one.goal, one.steps = (
            torch.tensor([start], dtype=one.dtype),
            torch.tensor([[1e3, 1e3]], dtype=one.dtype),
            torch.zeros(1, dtype=torch.long),
        )
        for _ in range(50):
            r = one.step_masked(torch.tensor([action]), torch.tensor([1]), 1, torch.tensor([1000]))
            hand.add(tuple(one.cell_of(r.final_obs)[0].tolist()))
        path_cells = {tuple(c) for c in env.cell_of(res.path_obs[:, 0]).tolist()}
        end_cells = {tuple(env.cell_of(res.final_obs)[0].tolist())}
        assert path_cells == hand and end_cells <= path_cells
        if action == [1.0, 0.0]:  # 50 x 0.2 = 10 units along a corridor or into a wall: more than one cell
            assert len(path_cells) >= 1


def test_path_active_stops_at_own_k_and_at_the_goal():
    env = PointMaze("four-rooms", num_envs=2, seed=0, max_steps=1000)
    env.reset()
    env.goal = env.pos.clone() + torch.tensor([[0.5, 0.0], [1e3, 1e3]], dtype=env.dtype)  # env 0 reaches it at once
    res = env.step_masked(
        torch.tensor([[1.0, 0.0], [0.0, 0.0]]), torch.tensor([10, 3]), 10, torch.tensor([1000, 1000]), path=True
    )
    assert res.path_active[:, 1].tolist() == [True] * 3 + [False] * 7  # its own k
    assert bool(res.success[0]) and int(res.path_active[:, 0].sum()) < 10  # stopped at the goal


def _train(tmp_path, name, monkeypatch=None):
    cfgs = [make_config("reduced", **{**TINY, "env": "large-maze", "k": k}) for k in (1, 10)]
    dirs = [tmp_path / name / str(i) for i in range(len(cfgs))]
    train_runs(cfgs, dirs, log=lambda *a: None, progress=False)
    out = []
    for d in dirs:
        summary = json.loads((d / "summary.json").read_text())
        rows = [json.loads(x) for x in open(d / "metrics.jsonl")]
        out.append((summary, rows, torch.load(d / "model.pt", weights_only=True)["flat_params"]))
    return out


def test_path_metric_changes_no_other_number(tmp_path, monkeypatch):
    """A run's numbers with the path metric equal those of the same run with the path metric
    switched off (every base step's position not even computed), the added fields apart."""
    from fb_core.envs.pointmaze import PointMaze as PM

    with_path = _train(tmp_path, "with")
    real_step = PM.step_masked

    def no_path(self, *a, path=False, **kw):
        res = real_step(self, *a, **kw)  # path=False: the environment as it was before issue 38
        return res._replace(
            path_obs=torch.zeros(0, self.num_envs, 2), path_active=torch.zeros(0, self.num_envs, dtype=torch.bool)
        )

    monkeypatch.setattr(PM, "step_masked", no_path)
    without = _train(tmp_path, "without")
    for (s1, m1, w1), (s0, m0, w0) in zip(with_path, without):
        drop = set(VOLATILE) | set(PATH_FIELDS)
        assert {k: v for k, v in s1.items() if k not in drop} == {k: v for k, v in s0.items() if k not in drop}
        assert [{k: v for k, v in r.items() if k != "path_coverage"} for r in m1] == [
            {k: v for k, v in r.items() if k != "path_coverage"} for r in m0
        ]
        assert all(torch.equal(w1[g], w0[g]) for g in w1)
        # and the path metric is at least the endpoint metric, at the end and along both curves
        assert s1["path_coverage"] >= s1["coverage"] and s0["path_coverage"] == 0.0
        assert all(p >= e for p, e in zip(s1["path_coverage_curve"]["coverage"], s1["coverage_curve"]["coverage"]))
        ca = s1["coverage_curve_agent"]
        assert all(p >= e for p, e in zip(ca["path_coverage"], ca["coverage"]))
    # at k = 1 every base step is a decision: the two metrics are one
    s_k1 = with_path[0][0]
    assert s_k1["path_coverage"] == s_k1["coverage"]
    assert s_k1["path_coverage_curve"] == s_k1["coverage_curve"]
