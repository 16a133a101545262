"""Population trainer: config round trip, member independence inside the trainer,
checkpoint/resume, divergence as a result, files for the figures, CLI."""

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from fb_core.errors import UsageError
from fb_core.train.api import train_runs
from fb_core.train.config import TrainConfig, config_from_dict, config_to_dict, make_config, shape_key

ROOT = Path(__file__).resolve().parents[1]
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
    max_steps=40,
    rbf_per_axis=5,
    replay_size=1000,
)
VOLATILE = ("wall_s", "agent_updates_per_s", "timing_s", "timing_by_interval", "population_size", "torch_threads")


pytestmark = pytest.mark.usefixtures("torch_one_thread")


def tiny(**kw):
    return make_config("reduced", **{**TINY, **kw})


def stable(summary):
    return {k: v for k, v in summary.items() if k not in VOLATILE}


def weights(run_dir):
    return torch.load(Path(run_dir) / "model.pt", weights_only=True)["flat_params"]


def metrics(run_dir):
    return [json.loads(x) for x in open(Path(run_dir) / "metrics.jsonl")]


def test_config_round_trip_and_shape_key():
    c = make_config("full", k=3, gamma=0.99, seed=4)
    d = json.loads(json.dumps(config_to_dict(c)))
    assert config_from_dict(d) == c
    for cfg in (c, TrainConfig(), make_config("reduced", obs="pixels", k=50)):  # the fast dict is asdict's
        assert config_to_dict(cfg) == dataclasses.asdict(cfg)
        assert list(config_to_dict(cfg)) == list(dataclasses.asdict(cfg))  # same order: same JSON, same run ids
    assert c.lr_f == 1e-5 and c.lr_b == 1e-6 and c.hidden == 256 and c.batch_size == 512  # the paper's table
    assert shape_key(c) == shape_key(make_config("full", k=50, gamma=0.9, seed=0, lr_f=1e-4))
    assert shape_key(c) != shape_key(make_config("full", d=50))
    assert make_config("reduced", obs="pixels").batch_size == 128
    with pytest.raises(UsageError):
        TrainConfig(k=0)
    with pytest.raises(UsageError):
        TrainConfig(gamma=1.0)
    with pytest.raises(UsageError):
        config_from_dict({**d, "bogus": 1})


def test_population_member_equals_member_alone(tmp_path):
    a, b = tiny(k=1, seed=0), tiny(k=5, seed=1, gamma=0.9, lr_f=1e-3)
    s_pop = train_runs([a, b], [tmp_path / "p0", tmp_path / "p1"], progress=False)
    s_alone = train_runs([b], [tmp_path / "alone"], progress=False)
    assert stable(s_pop[1]) == stable(s_alone[0])
    assert metrics(tmp_path / "p1") == metrics(tmp_path / "alone")
    for g, t in weights(tmp_path / "p1").items():
        assert torch.equal(t, weights(tmp_path / "alone")[g])
    s = s_pop[0]
    for key in (
        "k",
        "gamma",
        "d",
        "seed",
        "steps",
        "success_rate",
        "random_success_rate",
        "episodic_return",
        "coverage",
        "diverged",
        "diverged_step",
        "bellman_error",
        "normalized_bellman_error",
        "stable_rank",
        "spectral_entropy",
        "mean_abs_q",
    ):
        assert key in s
    assert 0 < s["coverage"] <= 1 and 1 <= s["stable_rank"] <= TINY["diag_batch"]
    assert 0 <= s["spectral_entropy"] <= 1
    assert len(metrics(tmp_path / "p0")) == 2  # eval at step 12 and 24
    for name in ("config.json", "metrics.jsonl", "summary.json", "checkpoint.pt", "model.pt", "replay.pt"):
        assert (tmp_path / "p0" / name).exists()
    # finished runs are not retrained
    again = train_runs([a], [tmp_path / "p0"], progress=False)
    assert again[0] == json.loads((tmp_path / "p0" / "summary.json").read_text())


def test_a_runs_numbers_do_not_depend_on_its_plan_threads_or_population(tmp_path):
    """The run id promises one result whatever plan trains it: one run trained alone at 1 and
    at 2 torch threads and in a population of 2 at 2 threads gives the same summary, metrics
    and weights. At the reduced sizes (not tiny: tiny tensors never reach torch's parallel
    code paths), 40 updates with an evaluation at 20: before the orthogonal init's QR and the
    diagnostics' SVD ran on one thread, the 2-thread run's Bellman error differed already."""
    kw = dict(steps=40, warmup_steps=30, eval_interval=20, checkpoint_interval=40, eval_episodes=10)
    a, b = make_config("reduced", k=1, seed=0, **kw), make_config("reduced", k=10, seed=1, **kw)
    old = torch.get_num_threads()
    try:
        torch.set_num_threads(1)
        one = train_runs([b], [tmp_path / "t1"], progress=False)[0]
        torch.set_num_threads(2)
        two = train_runs([b], [tmp_path / "t2"], progress=False)[0]
        pop = train_runs([a, b], [tmp_path / "pa", tmp_path / "pb"], progress=False)[1]
    finally:
        torch.set_num_threads(old)
    assert (one["torch_threads"], two["torch_threads"], pop["torch_threads"]) == (1, 2, 2)
    assert (one["population_size"], pop["population_size"]) == (1, 2)
    assert stable(one) == stable(two) == stable(pop)
    assert metrics(tmp_path / "t1") == metrics(tmp_path / "t2") == metrics(tmp_path / "pb")
    for g, t in weights(tmp_path / "t1").items():
        assert torch.equal(t, weights(tmp_path / "t2")[g]) and torch.equal(t, weights(tmp_path / "pb")[g])


def test_resume_equals_uninterrupted(tmp_path):
    from fb_core.train.trainer import PopulationTrainer

    cfgs = [tiny(k=3, seed=2), tiny(k=1, seed=3)]
    full = train_runs(cfgs, [tmp_path / "u0", tmp_path / "u1"], progress=False)
    dirs = [tmp_path / "r0", tmp_path / "r1"]
    assert PopulationTrainer(cfgs, dirs).run(progress=False, stop_after=12) == []
    assert torch.load(dirs[0] / "checkpoint.pt", weights_only=True)["step"] == 12
    resumed = train_runs(cfgs, dirs, progress=False)
    for i in range(2):
        assert stable(resumed[i]) == stable(full[i])
        assert metrics(dirs[i]) == metrics(tmp_path / f"u{i}")
        for g, t in weights(dirs[i]).items():
            assert torch.equal(t, weights(tmp_path / f"u{i}")[g])


def test_divergence_is_a_result(tmp_path):
    cfgs = [tiny(seed=0), tiny(seed=1, divergence_bound=1e-12)]
    s = train_runs(cfgs, [tmp_path / "ok", tmp_path / "div"], progress=False)
    assert not s[0]["diverged"] and s[0]["diverged_step"] is None
    assert s[1]["diverged"] and s[1]["diverged_step"] == 1
    assert (tmp_path / "div" / "summary.json").exists() and (tmp_path / "div" / "model.pt").exists()


def test_population_needs_equal_shape_key(tmp_path):
    with pytest.raises(ValueError):
        train_runs([tiny(d=8), tiny(d=4)], [tmp_path / "a", tmp_path / "b"], progress=False)


def test_inference_helpers(tmp_path):
    from fb_core.train.inference import fb_spectrum, load_metrics, load_run, q_grid, sr_slice_grid, visited_xy

    train_runs([tiny(seed=5)], [tmp_path / "r"], progress=False)
    run = load_run(tmp_path / "r")
    q = q_grid(run, (0.0, 0.0), n=12)
    sr = sr_slice_grid(run, (0.0, 0.0), goal_xy=(8.0, 8.0), n=12)
    assert q.shape == sr.shape == (12, 12)
    assert torch.isnan(torch.tensor(q)).any() and torch.isfinite(torch.tensor(q)).any()
    spec = fb_spectrum(run, tmp_path / "r", n=20)
    assert 1 <= spec["stable_rank"] <= 20
    assert visited_xy(tmp_path / "r").shape[1] == 2
    assert load_metrics(tmp_path / "r")[-1]["step"] == TINY["steps"]


def _cli(*args):
    env = {"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}
    return subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), "train", *args], capture_output=True, text=True, env=env, cwd=ROOT
    )


@pytest.mark.parametrize(
    "bad",
    [
        ["--env", "nowhere"],
        ["--obs", "rgb"],
        ["--k", "0"],
        ["--gamma", "1.5"],
        ["--d", "0"],
        ["--steps", "0"],
        ["--k", "1,x"],
        ["--set", "bogus=1"],
    ],
)
def test_cli_bad_input(tmp_path, bad):
    out = tmp_path / "out"
    r = _cli(*bad, "--out", str(out))
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_cli_unwritable_out(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    r = _cli("--out", str(f / "sub"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


def test_cli_trains_population_json(tmp_path):
    sets = [x for k, v in TINY.items() if k != "steps" for x in ("--set", f"{k}={v}")]
    r = _cli(
        "--k",
        "1,3",
        "--seed",
        "0",
        "--steps",
        "12",
        "--threads",
        "1",
        "--no-progress",
        "--json",
        *sets,
        "--out",
        str(tmp_path),
    )
    assert r.returncode == 0, r.stderr
    rows = [json.loads(x) for x in r.stdout.splitlines()]
    assert [x["k"] for x in rows] == [1, 3] and all(x["steps"] == 12 for x in rows)
    for key in ("success_rate", "random_success_rate", "episodic_return", "coverage", "diverged"):
        assert key in rows[0]


def test_reward_inference_evaluation(tmp_path):
    s = train_runs([tiny(seed=6, eval_z="reward", steps=12)], [tmp_path / "r"], progress=False)
    assert 0.0 <= s[0]["success_rate"] <= 1.0


def test_pixel_runs_and_member_independence(tmp_path):
    kw = dict(
        steps=6,
        warmup_steps=4,
        hidden=16,
        d=8,
        batch_size=8,
        eval_interval=6,
        checkpoint_interval=6,
        eval_episodes=2,
        diag_batch=8,
        max_steps=20,
        cnn_channels=4,
        obs="pixels",
    )
    a, b = make_config("reduced", seed=0, **kw), make_config("reduced", seed=1, k=3, **kw)
    s = train_runs([a, b], [tmp_path / "a", tmp_path / "b"], progress=False)
    alone = train_runs([b], [tmp_path / "alone"], progress=False)
    assert stable(s[1]) == stable(alone[0])
    for g, t in weights(tmp_path / "b").items():
        assert torch.equal(t, weights(tmp_path / "alone")[g])


def test_cli_bench_quick_json():
    r = _cli("bench", "--quick", "--json", "--threads", "1")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["population_speedup"] > 0 and out["update"][0]["agent_updates_per_s"] > 0


def test_aten_runs_its_avx2_kernels_on_x86_so_numbers_do_not_depend_on_the_plan():
    """fb_core pins ATEN_CPU_CAPABILITY to avx2 on x86 (fb_core/__init__.py): with AVX-512
    kernels a member's last bits depend on its population's size (the tests above fail)."""
    import platform

    import torch

    import fb_core  # noqa: F401

    if platform.machine().lower() in ("x86_64", "amd64"):
        assert os.environ.get("ATEN_CPU_CAPABILITY") == "avx2"
        assert torch.backends.cpu.get_cpu_capability() in ("AVX2", "DEFAULT")


def test_coverage_curve_counts_moves_at_fixed_base_steps(tmp_path):
    """The coverage curve is recorded at the trainer's base-step grid (every 1,000 base steps
    here), the same for every k; reset starts are not counted (coverage 0 before any move);
    the curve is non-decreasing and its last point is the coverage after those base steps;
    a member's curve does not depend on its population companions."""
    from fb_core.envs.exploration import coverage_checkpoints
    from fb_core.train.trainer import PopulationTrainer

    assert coverage_checkpoints(3_500) == [1_000, 2_000, 3_000]
    assert coverage_checkpoints(100_000)[-1] == 100_000 and coverage_checkpoints(120_000)[-2:] == [110_000, 120_000]
    cfgs = [tiny(env="large-maze", k=k, warmup_steps=300, steps=24) for k in (10, 5)]
    tr = PopulationTrainer(cfgs, [tmp_path / "a", tmp_path / "b"], log=lambda *a: None)
    assert tr.coverage().tolist() == [0.0, 0.0]  # the reset starts are not exploration
    for _ in range(300):  # warm-up steps only: random actions
        tr.collect()
    curves = [tr.coverage_curve(g) for g in range(2)]
    assert curves[0]["base_steps"] == [1_000, 2_000, 3_000] and curves[1]["base_steps"] == [1_000]
    for g, cv in enumerate(curves):
        assert cv["coverage"] == sorted(cv["coverage"]) and cv["coverage"][0] > 0
    assert curves[0]["coverage"][-1] == pytest.approx(float(tr.coverage()[0]), abs=1e-6)
    alone = PopulationTrainer(cfgs[:1], [tmp_path / "c"], log=lambda *a: None)
    for _ in range(300):
        alone.collect()
    assert alone.coverage_curve(0) == curves[0]
