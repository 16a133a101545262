"""The run store and the executors, against the synthetic stand-in trainer (milliseconds)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fb_core.errors import UsageError
from fb_core.experiments import (
    SYNTHETIC_BACKEND,
    LocalExecutor,
    Profile,
    RunStore,
    SlurmExecutor,
    Study,
    figure_label,
    plan_populations,
    profile_runs,
    run_id,
    status,
    status_counts,
    sweep,
)
from fb_core.experiments.executors import train_population

REPO = Path(__file__).resolve().parents[1]


def tiny_profile(steps: int = 20) -> Profile:
    """Every study name, a few synthetic points; duplicates across studies on purpose."""
    pts = lambda *ks, **kw: tuple({"k": k, "steps": steps, **kw} for k in ks)  # noqa: E731
    return Profile(
        name="tiny",
        train_profile="reduced",
        description="tiny",
        budget="tests",
        figure_defaults={
            "env": "four-rooms",
            "obs": "state",
            "k": 10,
            "gamma": 0.95,
            "d": 50,
            "low_rank_d": 25,
            "high_gamma": 0.999,
        },
        studies=(
            Study("k", pts(1, 10, gamma=0.95, d=50), (0, 1), (5,), "test"),
            Study("k_x_d", pts(1, gamma=0.95, d=25) + pts(1, gamma=0.95, d=50), (0,), (7,), "test"),
            Study("k_x_gamma", pts(1, 10, gamma=0.999, d=50), (0,), (8,), "test"),
            Study("pixels", (), (0,), (12,), "test"),
            Study("coverage", pts(1, 10, env="large-maze", gamma=0.95, d=50), (0,), (13,), "test"),
            Study("lr_ratio", (), (0,), (), "test"),
        ),
        max_population=3,
    )


def summaries(store: RunStore) -> dict:
    return {rid: store.summary(rid) for rid in store.complete_ids()}


def test_run_id_is_a_hash_of_the_canonical_config():
    a = {"k": 1, "gamma": 0.95, "nested": {"x": 1, "y": 2}}
    b = {"nested": {"y": 2, "x": 1}, "gamma": 0.95, "k": 1}
    assert run_id(a) == run_id(b) and len(run_id(a)) == 16
    assert run_id(a) != run_id({**a, "k": 2})


def test_figures_declare_runs_and_the_union_is_deduplicated():
    prof = tiny_profile()
    runs = profile_runs(prof, backend=SYNTHETIC_BACKEND)
    ids = [r.run_id for r in runs]
    assert len(ids) == len(set(ids))
    # k: 2 points x 2 seeds; k_x_d: d25 new, d50 k1 seed0 duplicates k; k_x_gamma 2; coverage 2
    assert len(runs) == 4 + 1 + 2 + 2
    dup = next(
        r
        for r in runs
        if r.config["k"] == 1
        and r.config["d"] == 50
        and r.config["gamma"] == 0.95
        and r.config["seed"] == 0
        and r.config["env"] == "four-rooms"
    )
    assert set(dup.studies) == {"k", "k_x_d"} and "fig:cover_full" in dup.figures
    cover = profile_runs(prof, ["cover_full"], backend=SYNTHETIC_BACKEND)
    assert len(cover) == 4
    assert figure_label("coverage") == "fig:coverage"
    with pytest.raises(UsageError):
        figure_label("fig:nope")


def test_real_profiles_resolve_and_reduced_is_sparse():
    reduced = profile_runs("reduced")
    full = profile_runs("full")
    assert 20 <= len(reduced) <= 40 and len(full) == 310
    assert all(r.config["steps"] in (2000, 3000) for r in reduced)
    assert all(r.config["steps"] == 1_000_000 for r in full)
    assert {r.config["k"] for r in full} == {1, 3, 5, 10, 20, 50}
    with pytest.raises(UsageError):
        profile_runs("medium")
    # computed once per profile and figures (fb_core.experiments.figures._PROFILE_RUNS); every
    # caller gets its own dicts, and the cached answer is the computed one
    from fb_core.experiments import figures

    again = profile_runs("reduced")
    assert again == reduced and again[0].config is not reduced[0].config
    again[0].config["k"] = 999
    assert profile_runs("reduced") == reduced
    figures._PROFILE_RUNS.clear()
    assert profile_runs("reduced") == reduced


def test_plan_populations_groups_by_shape_and_chunks():
    cfgs = [r.config for r in profile_runs(tiny_profile(), backend=SYNTHETIC_BACKEND)]
    pops = plan_populations(cfgs, SYNTHETIC_BACKEND, max_population=3)
    assert sorted(len(c) for p in pops for c in [p]) and sum(len(p) for p in pops) == len(cfgs)
    for p in pops:
        assert len(p) <= 3 and len({SYNTHETIC_BACKEND.key(c) for c in p}) == 1


def test_plan_populations_orders_each_group_by_k():
    """Chunks as k-homogeneous as the sizes allow (the batched simulation steps a population kmax
    base steps per agent step): within a shape group, k never decreases from chunk to chunk."""
    base = [r.config for r in profile_runs(tiny_profile(), backend=SYNTHETIC_BACKEND)][0]
    cfgs = [{**base, "k": k, "seed": s} for s in range(3) for k in (50, 1, 10, 3)]  # mixed order
    pops = plan_populations(cfgs, SYNTHETIC_BACKEND, max_population=6)
    assert [[c["k"] for c in p] for p in pops] == [[1, 1, 1, 3, 3, 3], [10, 10, 10, 50, 50, 50]]
    assert [c["seed"] for c in pops[0]] == [0, 1, 2, 0, 1, 2]  # stable within a k


def _brute_force_bottleneck(works, n, cap):
    """The smallest possible largest chunk sum over every cut of `works` into n contiguous
    chunks of 1..cap items: itertools over the cut points (the independent check of
    executors._partition)."""
    import itertools

    best = None
    for cuts in itertools.combinations(range(1, len(works)), n - 1):
        bounds = (0, *cuts, len(works))
        sizes = [b - a for a, b in zip(bounds, bounds[1:])]
        if max(sizes) > cap:
            continue
        worst = max(sum(works[a:b]) for a, b in zip(bounds, bounds[1:]))
        best = worst if best is None else min(best, worst)
    return best


def test_partition_matches_brute_force():
    import random

    from fb_core.experiments.executors import _partition

    rng = random.Random(0)
    for _ in range(200):
        m = rng.randint(1, 9)
        works = [rng.choice((600, 5000, 19000, 45000, 59000)) for _ in range(m)]
        n = rng.randint(1, m)
        cap = rng.randint(-(-m // n), m)
        sizes = _partition(works, n, cap)
        assert len(sizes) == n and sum(sizes) == m and all(1 <= x <= cap for x in sizes), (works, n, cap, sizes)
        bounds = [0]
        for x in sizes:
            bounds.append(bounds[-1] + x)
        got = max(sum(works[a:b]) for a, b in zip(bounds, bounds[1:]))
        assert got == _brute_force_bottleneck(works, n, cap), (works, n, cap, sizes)


def test_plan_populations_gives_every_worker_a_population_balanced_by_work():
    """A slice of 15 equal runs under a cap of 16 is one population unless there are two
    workers to feed; runs of unequal length are cut so that the heaviest population is as light
    as the k order allows (the long rung's coverage slice: k = 1 runs are 10x longer), while no
    population holds more than a worker's share of the work."""
    base = [r.config for r in profile_runs(tiny_profile(), backend=SYNTHETIC_BACKEND)][0]
    equal = [{**base, "k": k, "seed": s, "steps": 45000} for k in (1, 10, 50) for s in range(5)]
    assert [len(p) for p in plan_populations(equal, SYNTHETIC_BACKEND, 16)] == [15]
    two = plan_populations(equal, SYNTHETIC_BACKEND, 16, min_populations=2)
    assert sorted(len(p) for p in two) == [7, 8] and sum(map(len, two)) == 15
    steps = {1: 59000, 3: 19000, 10: 5000, 50: 600}
    cover = [{**base, "k": k, "seed": s, "steps": steps[k]} for k in steps for s in range(5)]
    pops = plan_populations(cover, SYNTHETIC_BACKEND, 16, min_populations=2)
    works = [sum(c["steps"] for c in p) for p in pops]
    # (synthetic and real backends alike put steps in the shape key: one group per k here) the
    # k = 1 group, 295,000 of 418,000 updates, would keep one worker busy alone: it is cut in two
    assert sorted(works, reverse=True) == [3 * 59000, 2 * 59000, 5 * 19000, 5 * 5000, 5 * 600], works
    assert sorted(len(p) for p in plan_populations(cover, SYNTHETIC_BACKEND, 16)) == [5, 5, 5, 5]  # one worker
    assert len(plan_populations(cover[:1], SYNTHETIC_BACKEND, 16, min_populations=4)) == 1  # one run: one population


def test_critical_path_is_the_longest_worker():
    from fb_core.experiments.executors import critical_path_seconds

    pops = [[{"steps": 100}] * 3, [{"steps": 100}] * 2, [{"steps": 100}]]  # work 300, 200, 100
    assert critical_path_seconds(pops, agent_updates_per_s=20.0, workers=2) == pytest.approx(300 / 10)
    assert critical_path_seconds(pops, agent_updates_per_s=20.0, workers=1) == pytest.approx(600 / 20)
    assert critical_path_seconds(pops[:1], agent_updates_per_s=20.0, workers=2) == pytest.approx(300 / 10)
    assert critical_path_seconds([], 20.0, 2) == 0.0


def test_sweep_trains_once_then_nothing(tmp_path):
    prof = tiny_profile()
    store = RunStore(tmp_path / "runs", backend=SYNTHETIC_BACKEND)
    rows = status(prof, store)
    assert status_counts(rows)["missing"] == len(rows)
    rep = sweep(prof, store=store, progress=False)
    assert rep.counts() == {"trained": len(rows)}
    counts = status_counts(status(prof, store))
    assert counts["done"] + counts["diverged"] == len(rows) and counts["diverged"] == 0
    again = sweep(prof, store=store, progress=False)
    assert again.missing == 0 and again.outcomes == []


def test_corrupted_run_is_detected_never_read_and_retrained(tmp_path):
    prof = tiny_profile()
    store = RunStore(tmp_path, backend=SYNTHETIC_BACKEND)
    sweep(prof, store=store, progress=False)
    before = summaries(store)
    rid = sorted(before)[0]
    path = store.run_dir(rid) / "summary.json"
    path.write_text(path.read_text().replace('"k"', '"K"'))  # same length, different bytes
    assert store.state(rid).status == "missing" and store.state(rid).detail.startswith("corrupt")
    with pytest.raises(FileNotFoundError):
        store.summary(rid)
    rid2 = sorted(before)[1]
    (store.run_dir(rid2) / "summary.json").unlink()
    assert "missing" in store.state(rid2).detail
    rep = sweep(prof, store=store, progress=False)
    assert rep.counts() == {"retrained": 2}
    assert summaries(store) == before
    calls = (store.run_dir(rid) / "train_calls.log").read_text().split()
    assert calls == ["start", "0"]  # wiped and trained from scratch


def test_partial_run_resumes_from_its_checkpoint(tmp_path):
    prof = tiny_profile()
    ref = RunStore(tmp_path / "ref", backend=SYNTHETIC_BACKEND)
    sweep(prof, store=ref, progress=False)
    store = RunStore(tmp_path / "s", backend=SYNTHETIC_BACKEND)
    sweep(prof, store=store, progress=False)
    rid = store.complete_ids()[0]
    (store.run_dir(rid) / "COMPLETE.json").unlink()  # as if killed after the trainer's last write
    assert store.state(rid).detail == "partial"
    rep = sweep(prof, store=store, progress=False)
    assert rep.counts() == {"resumed": 1}
    assert summaries(store) == summaries(ref)


def test_a_held_lock_means_running_and_is_not_trained_twice(tmp_path):
    prof = tiny_profile()
    store = RunStore(tmp_path, backend=SYNTHETIC_BACKEND)
    req = profile_runs(prof, backend=SYNTHETIC_BACKEND)[0]
    code = (
        "import sys, time, filelock; l = filelock.FileLock(sys.argv[1]); l.acquire(); "
        "print('locked', flush=True); time.sleep(30)"
    )
    (tmp_path / ".locks").mkdir(parents=True)
    holder = subprocess.Popen(
        [sys.executable, "-c", code, str(tmp_path / ".locks" / f"{req.run_id}.lock")], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        assert store.state(req.run_id).status == "running"
        out = train_population(tmp_path, [req.config], backend=SYNTHETIC_BACKEND, log=lambda m: None)
        assert out[0]["outcome"] == "held by another process"
        rep = sweep(prof, store=store, progress=False)
        assert req.run_id not in {o["run_id"] for o in rep.outcomes}  # planned as running, skipped
    finally:
        holder.kill()
        holder.wait()
    assert store.state(req.run_id).status == "missing"  # the kernel released the lock


def test_local_pool_gives_the_same_numbers_as_inline(tmp_path):
    prof = tiny_profile()
    a, b = RunStore(tmp_path / "a", backend=SYNTHETIC_BACKEND), RunStore(tmp_path / "b", backend=SYNTHETIC_BACKEND)
    sweep(prof, store=a, progress=False)
    lines = []
    rep = sweep(prof, store=b, executor=LocalExecutor(workers=2), log=lines.append)
    assert rep.counts() == {"trained": rep.missing} and not rep.failed
    assert summaries(a) == summaries(b)
    assert any("[worker" in m for m in lines) and any("runs]" in m for m in lines)


def test_slurm_path_through_submitit_local_executor(tmp_path):
    prof = tiny_profile()
    ref = RunStore(tmp_path / "ref", backend=SYNTHETIC_BACKEND)
    sweep(prof, store=ref, progress=False)
    ex = SlurmExecutor(
        logs_dir=tmp_path / "logs",
        runs_per_job=4,
        time_min=5,
        device="cpu",
        cpus_per_task=1,
        cluster="local",
        partition="gpu",
    )
    pops = plan_populations(
        [r.config for r in profile_runs(prof, backend=SYNTHETIC_BACKEND)], SYNTHETIC_BACKEND, prof.max_population
    )
    jobs = ex.pack(pops)
    assert len(jobs) >= 2 and all(sum(map(len, j)) <= 4 for j in jobs)
    store = RunStore(tmp_path / "s", backend=SYNTHETIC_BACKEND)
    rep = sweep(prof, store=store, executor=ex, log=lambda m: None)
    assert not rep.failed and rep.counts() == {"trained": rep.missing}
    assert summaries(store) == summaries(ref)
    assert any((tmp_path / "logs").iterdir())


SWEEP_SCRIPT = """
import sys
from fb_core.experiments import SYNTHETIC_BACKEND, LocalExecutor, RunStore, sweep
sys.path.insert(0, {tests!r})
from test_store import tiny_profile
sweep(tiny_profile(steps=40), store=RunStore(sys.argv[1], backend=SYNTHETIC_BACKEND),
      executor=LocalExecutor(workers=1), max_population=1, log=lambda m: print(m, flush=True))
"""


def test_sigkill_mid_sweep_then_resume_gives_the_uninterrupted_numbers(tmp_path):
    prof = tiny_profile(steps=40)
    ref = RunStore(tmp_path / "ref", backend=SYNTHETIC_BACKEND)
    sweep(prof, store=ref, progress=False)
    root = tmp_path / "killed"
    env = {**os.environ, "FB_SYNTHETIC_STEP_SLEEP": "0.01", "PYTHONPATH": str(REPO)}
    proc = subprocess.Popen(
        [sys.executable, "-c", SWEEP_SCRIPT.format(tests=str(REPO / "tests")), str(root)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    store = RunStore(root, backend=SYNTHETIC_BACKEND)
    deadline = time.time() + 60
    while time.time() < deadline and len(store.complete_ids()) < 2:
        time.sleep(0.05)
    time.sleep(0.2)  # into the middle of the next run
    os.kill(proc.pid, signal.SIGKILL)  # the sweep process only: its worker must die with it
    proc.wait()
    finished = store.complete_ids()
    assert 2 <= len(finished) < len(ref.complete_ids())
    time.sleep(0.5)
    rows = status(prof, store)
    assert status_counts(rows)["running"] == 0  # no orphan worker holds a lock
    rep = sweep(prof, store=store, progress=False)
    assert {o["run_id"] for o in rep.outcomes}.isdisjoint(finished)  # finished runs not retrained
    assert "resumed" in rep.counts()
    for rid in finished:
        assert (store.run_dir(rid) / "train_calls.log").read_text().count("start") == 1
    assert summaries(store) == summaries(ref)


def test_a_trainer_that_fails_leaves_runs_missing_and_the_sweep_goes_on(tmp_path, monkeypatch):
    prof = tiny_profile()
    store = RunStore(tmp_path, backend=SYNTHETIC_BACKEND)
    monkeypatch.setenv("FB_SYNTHETIC_FAIL_K", "10")
    rep = sweep(prof, store=store, progress=False)
    failed = {o["run_id"] for o in rep.failed}
    assert failed and len(failed) < rep.missing
    assert all(store.state(rid).status == "missing" for rid in failed)
    monkeypatch.delenv("FB_SYNTHETIC_FAIL_K")
    again = sweep(prof, store=store, progress=False)
    assert not again.failed and {o["run_id"] for o in again.outcomes} >= failed


CONCURRENT_SCRIPT = """
import sys
from fb_core.experiments import SYNTHETIC_BACKEND, InlineExecutor, RunStore, sweep
sys.path.insert(0, {tests!r})
from test_store import tiny_profile
sweep(tiny_profile(steps=20), store=RunStore(sys.argv[1], backend=SYNTHETIC_BACKEND),
      executor=InlineExecutor(), max_population=1, progress=False)
"""


def test_two_concurrent_sweeps_train_every_run_exactly_once(tmp_path):
    env = {**os.environ, "FB_SYNTHETIC_STEP_SLEEP": "0.005", "PYTHONPATH": str(REPO)}
    cmd = [sys.executable, "-c", CONCURRENT_SCRIPT.format(tests=str(REPO / "tests")), str(tmp_path)]
    procs = [subprocess.Popen(cmd, env=env) for _ in range(2)]
    assert [p.wait(timeout=120) for p in procs] == [0, 0]
    store = RunStore(tmp_path, backend=SYNTHETIC_BACKEND)
    prof = tiny_profile(steps=20)
    assert status_counts(status(prof, store))["done"] == len(store.complete_ids()) == 9
    for rid in store.complete_ids():
        assert (store.run_dir(rid) / "train_calls.log").read_text().count("start") == 1, rid


def test_a_diverged_run_is_complete_and_reported_as_diverged(tmp_path):
    cfg = SYNTHETIC_BACKEND.make("reduced", {"k": 1, "gamma": 0.999, "seed": 2, "steps": 10})
    out = train_population(tmp_path, [cfg], backend=SYNTHETIC_BACKEND, log=lambda m: None)
    assert out[0]["outcome"] == "trained"
    state = RunStore(tmp_path).state(run_id(cfg))
    assert state.status == "diverged" and state.detail == "complete"


def test_population_timings_group_members_and_find_a_slowdown():
    from fb_core.experiments.timing import population_timings

    iv = [
        {"step": 100, "collect_s": 1.0, "update_s": 2.0, "eval_s": 0.1, "checkpoint_s": 0.0},
        {"step": 200, "collect_s": 1.0, "update_s": 4.0, "eval_s": 0.1, "checkpoint_s": 0.0},
    ]
    other = [{"step": 100, "collect_s": 1.0, "update_s": 2.0, "eval_s": 0.1, "checkpoint_s": 0.0}]
    sums = [{"env": "maze", "k": k, "population_size": 2, "timing_by_interval": iv, "wall_s": 8.0} for k in (1, 10)]
    sums += [
        {"env": "maze", "k": 3, "population_size": 1, "timing_by_interval": other},
        {"env": "maze", "k": 5, "population_size": 1},
    ]  # trained before interval timings: skipped
    rows = population_timings(sums)
    assert [(r["G"], r["ks"]) for r in rows] == [(1, [3]), (2, [1, 10])]
    two = rows[1]
    assert two["update_ms_per_agent_update"] == [10.0, 20.0] and two["update_ratio_last_first"] == 2.0
    assert two["train_ms_per_agent_update"] == [15.0, 25.0] and two["kmax"] == 10
