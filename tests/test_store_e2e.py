"""End to end with the real trainer at a tiny size: a sweep killed with SIGKILL resumes
without retraining finished runs and ends with the numbers of an uninterrupted sweep."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fb_core.experiments import Profile, RunStore, Study, status, status_counts, sweep

REPO = Path(__file__).resolve().parents[1]
ONLY = ["fig:abtations_k_vs_z_vs_gamma"]
TIMING_KEYS = {"wall_s", "agent_updates_per_s", "timing_s", "timing_by_interval", "population_size", "torch_threads"}


def real_tiny_profile() -> Profile:
    """Three runs of the real trainer at toy sizes (seconds each on a CPU)."""
    tiny = dict(
        steps=40,
        hidden=8,
        d=4,
        batch_size=16,
        rbf_per_axis=5,
        eval_episodes=2,
        eval_interval=20,
        checkpoint_interval=20,
        warmup_steps=10,
        replay_size=1000,
        max_steps=50,
        diag_batch=32,
    )
    return Profile(
        name="tiny-real",
        train_profile="reduced",
        description="tiny",
        budget="tests",
        figure_defaults={
            "env": "four-rooms",
            "obs": "state",
            "k": 5,
            "gamma": 0.95,
            "d": 4,
            "low_rank_d": 2,
            "high_gamma": 0.999,
        },
        overrides=tiny,
        studies=(
            Study("k", ({"k": 1}, {"k": 5}), (0,), (5,), "test"),
            Study("k_x_d", (), (0,), (7,), "test"),
            Study("k_x_gamma", ({"k": 1, "gamma": 0.99},), (0,), (8,), "test"),
            Study("pixels", (), (0,), (12,), "test"),
            Study("coverage", (), (0,), (13,), "test"),
            Study("lr_ratio", (), (0,), (), "test"),
        ),
        max_population=2,
    )


def numbers(store: RunStore) -> dict:
    return {rid: {k: v for k, v in store.summary(rid).items() if k not in TIMING_KEYS} for rid in store.complete_ids()}


SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
from test_store_e2e import ONLY, real_tiny_profile
from fb_core.experiments import LocalExecutor, RunStore, sweep
sweep(real_tiny_profile(), ONLY, RunStore(sys.argv[1]), LocalExecutor(workers=1), log=lambda m: print(m, flush=True))
"""


@pytest.mark.slow
def test_real_trainer_sigkill_then_resume_matches_uninterrupted(tmp_path):
    prof = real_tiny_profile()
    ref = RunStore(tmp_path / "ref")
    rep = sweep(prof, ONLY, ref, progress=False)
    assert rep.counts() == {"trained": 3}, rep.outcomes
    assert status_counts(status(prof, ref, ONLY))["missing"] == 0

    root = tmp_path / "killed"
    store = RunStore(root)
    proc = subprocess.Popen(
        [sys.executable, "-c", SCRIPT.format(tests=str(REPO / "tests")), str(root)],
        env={**os.environ, "PYTHONPATH": str(REPO)},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )

    def mid_run():  # one population finished, a run of the next one has a checkpoint
        done = store.complete_ids()
        partial = [p for p in root.glob("*/checkpoint.pt") if p.parent.name not in done]
        return len(done) >= 1 and partial

    deadline = time.time() + 240
    while time.time() < deadline and proc.poll() is None and not mid_run():
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be killed mid-run"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = set(store.complete_ids())
    assert 1 <= len(finished) < 3
    time.sleep(0.5)  # the worker dies with its parent (PR_SET_PDEATHSIG)
    counts = status_counts(status(prof, store, ONLY))
    assert counts["running"] == 0 and counts["missing"] == 3 - len(finished)

    marker_times = {rid: (store.run_dir(rid) / "COMPLETE.json").stat().st_mtime_ns for rid in finished}
    rep = sweep(prof, ONLY, store, progress=False)
    assert {o["run_id"] for o in rep.outcomes}.isdisjoint(finished)
    assert "resumed" in rep.counts(), rep.outcomes
    assert {rid: (store.run_dir(rid) / "COMPLETE.json").stat().st_mtime_ns for rid in finished} == marker_times
    assert numbers(store) == numbers(ref)


@pytest.mark.slow
def test_plans_are_measured_with_their_workers_running_at_once(tmp_path):
    """measure_plans trains the probe population in each plan's worker processes at once and
    names the fastest; the estimate uses its aggregate rate (real trainer, toy sizes)."""
    from fb_core.experiments.sweep import Plan, measure_plans

    m = measure_plans(
        real_tiny_profile(), tmp_path / "store", updates=10, plans=[Plan(1, 1, 2), Plan(2, 1, 2), Plan(1, 1, 1)]
    )
    assert len(m["plans"]) == 3 and m["best"] is m["plans"][0]
    assert [x["agent_updates_per_s"] for x in m["plans"]] == sorted(
        (x["agent_updates_per_s"] for x in m["plans"]), reverse=True
    )
    two = next(x for x in m["plans"] if x["plan"].workers == 2)
    assert len(two["agent_updates_per_s_per_worker"]) == 2 and two["measured_population"] == 2
    assert next(x for x in m["plans"] if x["plan"].max_population == 1)["measured_population"] == 1
    from fb_core.experiments import profile_runs

    assert m["estimate"]["missing_runs"] == len(profile_runs(real_tiny_profile()))
    assert 0 < m["estimate"]["estimated_seconds"] < float("inf")
    assert not (tmp_path / "store").exists()
