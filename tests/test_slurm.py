"""Sweeps on a real Slurm scheduler: a one-node cluster on this machine (tests/slurm_cluster.py:
munged, slurmctld and slurmd started in a temporary folder, stopped at the end, also when the
test fails).

Through the same CLI a user types: `sweep --executor slurm` submits a small slice of the
reduced profile (six Large-Maze runs of 400 updates, `--where`/`--set`) as a job array of
three populations, with `--slurm-partition`, `--slurm-time` and `--slurm-cpus` in the sbatch
script submitit writes; `status` lists each run as pending, running, failed or done with its
job id; a second `sweep` while the jobs are queued submits nothing; one array task is cancelled
mid-run (scancel), one requeued (scontrol requeue), and both resume from their checkpoints (the
node drained and the later tasks held until the test is ready to catch each one mid-run, so
that a loaded machine's slowness cannot let a task end first); a job that exceeds its time
limit (1 minute) is reported with its run id; and the gathered summaries are identical to those
of the same runs trained by the local executor.

Skipped, with one line saying why, only where no cluster can run (not root, no Slurm);
`.ci/run` sets FB_REQUIRE_SLURM=1, which turns that skip into a failure. With
FB_SLURM_EVIDENCE=DIR the sbatch script, the squeue captures, the commands' outputs and the
compared summaries are copied to DIR."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import slurm_cluster  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
#: summary fields that depend on the plan or the machine, not on the run (tests/test_train.py)
VOLATILE = ("wall_s", "agent_updates_per_s", "timing_s", "timing_by_interval", "population_size", "torch_threads")
SMALL = ["--set", "warmup_steps=100", "--set", "eval_episodes=10", "--set", "checkpoint_interval=25"]
#: six runs: Large-Maze coverage at k 1, 3 and 10, seeds 0 and 1, 400 updates: a task's runs checkpoint every 25
#: and go on for 375 more, while the test, waiting for that first checkpoint from before the task starts (the node
#: drained, the later tasks held), cancels or requeues it within a second
SLICE = [
    "--profile",
    "reduced",
    "--only",
    "fig:coverage",
    "--where",
    "seed=0,1",
    "--where",
    "k=1,3,10",
    "--set",
    "steps=400",
    *SMALL,
]
#: one run that outlives a 1-minute time limit whatever the machine's load: 100,000 updates take
#: well over ten minutes on a free core, and Slurm kills the job a minute or two after its limit
LONG = [
    "--profile",
    "reduced",
    "--only",
    "fig:coverage",
    "--where",
    "seed=0",
    "--where",
    "k=1",
    "--set",
    "steps=100000",
    *SMALL,
    "--set",
    "checkpoint_interval=500",
]
#: the most any one wait below may take: a guard against a hang, not a timing. On CI's 2 cores, with a
#: pytest-xdist worker, the local reference sweep and two array tasks beside it, step 6's sweep waited 160 s
#: for a core (the 1-minute job holds one until Slurm kills it) and was then still training at 240 s
WAIT_S = 720


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    why = slurm_cluster.cannot_run()
    if why:
        if os.environ.get(slurm_cluster.REQUIRE_ENV):
            pytest.fail(f"{slurm_cluster.REQUIRE_ENV} is set but no Slurm cluster can run here: {why}")
        pytest.skip(f"a one-node Slurm cluster cannot run here: {why}")
    c = slurm_cluster.start_cluster(tmp_path_factory.mktemp("slurm"))
    try:
        yield c
    finally:
        c.stop()
    deadline = time.monotonic() + 10
    while c.leftovers() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not c.leftovers(), "processes of the test cluster outlived it"


class Session:
    """The CLI and the scheduler's commands against the cluster; every output kept."""

    def __init__(self, cluster, tmp: Path):
        self.cluster, self.tmp = cluster, tmp
        self.runs, self.logs = tmp / "runs", tmp / "slurm-logs"
        self.env = {**cluster.env, "PYTHONPATH": str(ROOT), "FB_PROGRESS": "0"}
        self.transcript: list[str] = []
        self.background = None  # the long run's sweep, waiting for its job
        self.reference = None  # the local executor's sweep of the same runs

    def note(self, title: str, text: str) -> None:
        self.transcript.append(f"$ {title}\n{text.rstrip()}\n")

    def cli(self, *args, check_rc: int | None = 0) -> str:
        cmd = [sys.executable, "cli.py", *args]
        r = subprocess.run(cmd, cwd=ROOT, env=self.env, capture_output=True, text=True, timeout=WAIT_S)
        out = r.stdout + r.stderr
        self.note("python cli.py " + " ".join(args), out + f"(exit {r.returncode})")
        if check_rc is not None:
            assert r.returncode == check_rc, out
        return out

    def slurm(self, *args) -> str:
        out = self.cluster.run(*args, timeout=30).stdout
        self.note(" ".join(args), out)
        return out

    def status(self, which) -> list[dict]:
        r = subprocess.run(
            [sys.executable, "cli.py", "status", *which, "--runs-dir", str(self.runs), "--json"],
            cwd=ROOT,
            env=self.env,
            capture_output=True,
            text=True,
            timeout=WAIT_S,
        )
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)["runs"]

    def squeue(self) -> dict:
        """{job id: state} of the jobs the scheduler knows (ended ones too)."""
        out = self.cluster.run("squeue", "-h", "-r", "-t", "all", "-o", "%i|%T", timeout=30).stdout
        return dict(line.split("|", 1) for line in out.split())

    def wait(self, what: str, cond, timeout: float = WAIT_S, every: float = 0.25):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = cond()
            if value:
                return value
            time.sleep(every)
        raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what}")

    def job_log(self, job_id: str) -> str:
        return "".join(p.read_text(errors="replace") for p in sorted(self.logs.glob(f"{job_id}_0_log.*")))


def _stable(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in VOLATILE}


def _checkpointed(run_dir: Path) -> bool:
    """Mid-run: a checkpoint written, the run not finished."""
    return (run_dir / "checkpoint.pt").is_file() and not (run_dir / "summary.json").is_file()


@pytest.mark.slow
def test_sweep_on_a_one_node_slurm_cluster(cluster, tmp_path):
    s = Session(cluster, tmp_path)
    try:
        _scenario(s)
    except BaseException:
        print(cluster.logs())
        for p in sorted(s.logs.glob("*_log.*")) if s.logs.is_dir() else []:
            print(f"--- {p}\n" + p.read_text(errors="replace")[-3000:])
        raise
    finally:
        for proc in (s.background, s.reference):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait()
        evidence = os.environ.get("FB_SLURM_EVIDENCE")
        if evidence:
            out = Path(evidence)
            out.mkdir(parents=True, exist_ok=True)
            (out / "transcript.txt").write_text("\n".join(s.transcript))
            for p in s.logs.glob("*_submission.sh") if s.logs.is_dir() else []:
                shutil.copy(p, out / p.name)
            for name in ("slurm.conf", "jobcomp.txt"):
                if (cluster.dir / name).is_file():
                    shutil.copy(cluster.dir / name, out / name)
            if (s.runs / ".slurm-jobs.json").is_file():
                shutil.copy(s.runs / ".slurm-jobs.json", out / "slurm-jobs.json")
            for p in s.tmp.glob("*.json"):
                shutil.copy(p, out / p.name)


def _scenario(s: Session) -> None:
    runs = ["--runs-dir", str(s.runs)]
    slurm = ["--executor", "slurm", "--slurm-partition", "debug", "--slurm-cpus", "1", "--slurm-logs", str(s.logs)]
    t0 = time.monotonic()

    # 1. The time-limit job first (it takes one of the node's two cores for a minute and more),
    #    submitted by a sweep that waits for its job and reports it.
    long_out = s.tmp / "long_sweep.txt"
    with open(long_out, "w") as fh:
        s.background = background = subprocess.Popen(
            [sys.executable, "cli.py", "sweep", *LONG, *runs, *slurm, "--slurm-time", "1", "--slurm-wait"],
            cwd=ROOT,
            env=s.env,
            stdout=fh,
            stderr=subprocess.STDOUT,
        )
    long_rows = s.wait(
        "the long run's job to be submitted", lambda: [r for r in s.status(LONG) if r["job_id"]], timeout=60
    )
    long_job = long_rows[0]["job_id"]
    # status while a job trains (before the slice is submitted, so that no short job races it):
    # the long run's job holds its run's lock for minutes
    long_rows = s.wait("the long run's job to run", lambda: [r for r in s.status(LONG) if r["status"] == "running"])
    assert long_rows[0]["job_id"] == long_job, long_rows
    s.note(
        "status (job running)",
        "\n".join(f"{r['run_id']}  {r['status']:8} {r['job_id']:6} {r['detail']}" for r in long_rows),
    )

    # 2. The slice: three populations of two runs, one array task each. The node is drained first and
    #    the second and third tasks held, so that no task starts before the test is ready to catch it
    #    mid-run: on a loaded machine a task's runs used to end while the test was still in step 3.
    s.slurm("scontrol", "update", f"NodeName={s.cluster.node}", "State=DRAIN", "Reason=the-test-holds-the-slice")
    out = s.cli("sweep", *SLICE, *runs, *slurm, "--slurm-time", "5", "--max-population", "2", "--runs-per-job", "2")
    assert "submitted 3 job(s) (job array" in out, out
    rows = s.status(SLICE)
    assert len(rows) == 6 and all(r["job_id"] for r in rows)
    jobs = sorted({r["job_id"] for r in rows})
    array = jobs[0].split("_")[0]
    assert jobs == [f"{array}_{i}" for i in range(3)]
    by_job = {j: [r["run_id"] for r in rows if r["job_id"] == j] for j in jobs}
    assert all(len(v) == 2 for v in by_job.values())
    for job in jobs[1:]:
        s.slurm("scontrol", "hold", job)
    script = (s.logs / f"{array}_submission.sh").read_text()
    s.note(f"cat {s.logs}/{array}_submission.sh", script)
    for flag in ("--partition=debug", "--time=5", "--cpus-per-task=1", "--array=0-2%3", "--job-name=fb-sweep"):
        assert f"#SBATCH {flag}\n" in script, (flag, script)

    # The local executor trains the same six runs into a store of its own (one population of
    # six), meanwhile: the reference of step 9.
    ref = s.tmp / "local-runs"
    ref_cmd = ["sweep", *SLICE, "--runs-dir", str(ref), "--executor", "local", "--workers", "1", "--threads", "1"]
    with open(s.tmp / "local_sweep.txt", "w") as fh:
        s.reference = subprocess.Popen(
            [sys.executable, "cli.py", *ref_cmd], cwd=ROOT, env=s.env, stdout=fh, stderr=subprocess.STDOUT
        )

    # 3. While jobs are queued: status says pending/running with the job ids; a second sweep
    #    submits nothing twice.
    s.slurm("squeue", "-r")
    rows = s.status(SLICE)
    s.note(
        "status (right after submitting)",
        "\n".join(f"{r['run_id']}  {r['status']:8} {r['job_id']:6} {r['detail']}" for r in rows),
    )
    assert {r["status"] for r in rows} <= {"pending", "running"}
    assert sum(r["status"] == "pending" for r in rows) >= 2  # two cores: at most two jobs run at once
    known = set(s.squeue())
    record = (s.runs / ".slurm-jobs.json").read_text()
    out = s.cli("sweep", *SLICE, *runs, *slurm, "--slurm-time", "5", "--max-population", "2", "--runs-per-job", "2")
    assert "left to their Slurm jobs" in out and "submitted" not in out, out
    assert set(s.squeue()) == known and (s.runs / ".slurm-jobs.json").read_text() == record

    # 4. Cancel the first task mid-run (its runs have a checkpoint, no summary), as soon as the
    #    checkpoint is there: the node takes jobs again only now, so the wait starts before the task
    #    does (its 400-update runs end seconds after their first checkpoint).
    s.slurm("scontrol", "update", f"NodeName={s.cluster.node}", "State=RESUME")
    s.slurm("scontrol", "release", jobs[2])  # the third task is caught by nothing: it may train from now on
    cancelled = jobs[0]
    s.wait(
        f"a checkpoint of job {cancelled}'s runs",
        lambda: all(_checkpointed(s.runs / rid) for rid in by_job[cancelled]),
        every=0.1,
    )
    s.slurm("scancel", cancelled)
    s.slurm("squeue", "-r")
    s.wait(f"job {cancelled} to end", lambda: s.squeue().get(cancelled) == "CANCELLED")
    rows = {r["run_id"]: r for r in s.status(SLICE)}
    for rid in by_job[cancelled]:
        assert rows[rid]["status"] == "failed" and rows[rid]["job_id"] == cancelled, rows[rid]
        assert "cancelled" in rows[rid]["detail"] and "partial" in rows[rid]["detail"], rows[rid]
    s.note(
        "status (after scancel)",
        "\n".join(f"{r['run_id']}  {r['status']:8} {r['job_id']:6} {r['detail']}" for r in rows.values()),
    )

    # 5. Requeue the second task mid-run (as soon as its checkpoint is there; it is released from its
    #    hold only now): Slurm puts it back in the queue, it starts again and resumes its runs from
    #    their checkpoints.
    requeued = jobs[1]
    s.slurm("scontrol", "release", requeued)
    s.wait(
        f"a checkpoint of job {requeued}'s runs",
        lambda: all(_checkpointed(s.runs / rid) for rid in by_job[requeued]),
        every=0.1,
    )
    s.slurm("scontrol", "requeue", requeued)
    s.slurm("squeue", "-r")

    # 6. Sweep again and wait: only the cancelled task's runs are submitted; they resume.
    out = s.cli(
        "sweep",
        *SLICE,
        *runs,
        *slurm,
        "--slurm-time",
        "5",
        "--max-population",
        "2",
        "--runs-per-job",
        "2",
        "--slurm-wait",
    )
    assert "submitted 1 job(s)" in out and "2 resumed" in out, out
    for rid in by_job[cancelled]:
        assert f"run {rid}" in out
    s.slurm("squeue", "-r")

    # 7. The local executor's sweep (started in step 2) has trained the same six runs.
    s.wait("the local sweep", lambda: s.reference.poll() is not None, every=1)
    s.note(
        "python cli.py " + " ".join(ref_cmd),
        (s.tmp / "local_sweep.txt").read_text() + f"(exit {s.reference.returncode})",
    )
    assert s.reference.returncode == 0

    # 8. Every job ends: the slice is done (the requeued task resumed), the long run's job
    #    exceeded its time limit and is reported with its run id.
    s.wait(
        "every job to end",
        lambda: all(v not in ("PENDING", "RUNNING", "COMPLETING", "CONFIGURING") for v in s.squeue().values()),
        every=2,
    )
    s.slurm("squeue", "-r", "-t", "all")
    rows = s.status(SLICE)
    assert all(r["status"] == "done" for r in rows), rows
    text = s.cli("status", *SLICE, *runs)
    assert "6 done" in text
    log = s.job_log(requeued)
    s.note(f"cat {s.logs}/{requeued}_0_log.out", log)
    assert "restart 1" in log and "resumed 2 run(s) at step" in log, log
    resumed_job = {r["job_id"] for r in rows if r["run_id"] in by_job[cancelled]}
    assert len(resumed_job) == 1 and resumed_job != {cancelled}
    assert "resumed 2 run(s) at step" in s.job_log(resumed_job.pop())

    long_rows = s.status(LONG)
    assert long_rows[0]["status"] == "failed" and long_rows[0]["job_id"] == long_job, long_rows
    assert "exceeded its time limit (TIMEOUT), time limit 1 min" in long_rows[0]["detail"], long_rows
    s.cli("status", *LONG, *runs)
    s.wait("the long sweep to report", lambda: background.poll() is not None, timeout=60)
    report = long_out.read_text()
    s.note(
        "python cli.py sweep " + " ".join([*LONG, *runs, *slurm, "--slurm-time", "1", "--slurm-wait"]),
        report + f"(exit {background.returncode})",
    )
    assert background.returncode == 1, report
    assert (
        f"job {long_job} exceeded its time limit (TIMEOUT) (time limit 1 min): run(s) "
        f"{long_rows[0]['run_id']} not finished" in report
    ), report

    # 9. The gathered summaries (and metrics) are those of the local executor.
    from fb_core.experiments import RunStore

    a, b = RunStore(s.runs), RunStore(ref)
    ids = [r["run_id"] for r in rows]
    slurm_s = {rid: _stable(a.summary(rid)) for rid in ids}
    local_s = {rid: _stable(b.summary(rid)) for rid in ids}
    (s.tmp / "summaries_slurm.json").write_text(json.dumps(slurm_s, indent=1, sort_keys=True))
    (s.tmp / "summaries_local.json").write_text(json.dumps(local_s, indent=1, sort_keys=True))
    assert slurm_s == local_s
    for rid in ids:
        assert a.metrics(rid) == b.metrics(rid)
    s.note("wall time", f"{time.monotonic() - t0:.0f} s")


# --- without a scheduler: the selection, the job record and the states it gives (milliseconds) ---
def test_where_keeps_the_profiles_ids_and_set_makes_runs_of_their_own():
    from fb_core.experiments import profile_runs
    from fb_core.experiments.selection import Selection
    from fb_core.experiments.sweep import _requests

    ids = {r.run_id for r in profile_runs("reduced")}
    kept = _requests("reduced", None, _backend(), None, Selection.of({"seed": [0], "k": [1, 10]}))
    assert kept and {r.run_id for r in kept} <= ids and {r.config["seed"] for r in kept} == {0}
    changed = _requests("reduced", None, _backend(), None, Selection.of({"seed": [0], "k": [1, 10]}, {"steps": 200}))
    assert len(changed) == len(kept) and not ({r.run_id for r in changed} & ids)
    assert {r.config["steps"] for r in changed} == {200}


def _backend():
    from fb_core.experiments import DEFAULT_BACKEND

    return DEFAULT_BACKEND


class _Capture:
    """An executor that records what it is handed and trains nothing."""

    workers = 1

    def __init__(self):
        self.populations = []

    def run(self, root, populations, backend, *, on_done, log):
        self.populations += populations


def test_status_and_sweep_read_the_job_record(tmp_path, monkeypatch):
    """A pending and a running job's runs are left alone by a sweep; a timed-out job's runs are
    listed as failed with its job id (from the job's own log where squeue and sacct know
    nothing) and handed out again; a run done whatever its job did is done."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_store import tiny_profile

    from fb_core.experiments import SYNTHETIC_BACKEND, RunStore, run_id, slurm_jobs, status, status_counts, sweep

    prof = tiny_profile()
    store = RunStore(tmp_path / "runs", backend=SYNTHETIC_BACKEND)
    rows = status(prof, store)
    rids = [r["run_id"] for r in rows]
    assert len(rids) >= 6
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "7_2_0_log.err").write_text(
        "slurmstepd-vm: error: *** JOB 9 ON vm CANCELLED AT 2026-12-21T13:38:40 DUE TO TIME LIMIT ***\n"
    )
    slurm_jobs.record_jobs(
        store.root,
        {"7_0": rids[0:2], "7_1": rids[2:4], "7_2": rids[4:6]},
        logs=str(logs),
        time_min=1,
        partition="debug",
        cpus=1,
    )
    monkeypatch.setattr(
        slurm_jobs,
        "squeue_states",
        lambda ids: {
            j: slurm_jobs.JobState(
                j, s, "Resources" if s == "PENDING" else "", "vm" if s == "RUNNING" else "", "squeue"
            )
            for j, s in (("7_0", "PENDING"), ("7_1", "RUNNING"))
            if j in ids
        },
    )
    monkeypatch.setattr(slurm_jobs, "sacct_states", lambda ids: {})
    lock = store.lock(rids[2])
    lock.acquire()  # the running job trains its first run now
    try:
        by_id = {r["run_id"]: r for r in status(prof, store)}
        assert [by_id[r]["status"] for r in rids[:6]] == [
            "pending",
            "pending",
            "running",
            "pending",
            "failed",
            "failed",
        ]
        assert [by_id[r]["job_id"] for r in rids[:6]] == ["7_0", "7_0", "7_1", "7_1", "7_2", "7_2"]
        assert "pending (Resources)" in by_id[rids[0]]["detail"]
        assert "exceeded its time limit (TIMEOUT), time limit 1 min" in by_id[rids[4]]["detail"]
        assert all(by_id[r]["job_id"] is None and by_id[r]["status"] == "missing" for r in rids[6:])
        counts = status_counts(by_id.values())
        assert (counts["pending"], counts["running"], counts["failed"]) == (3, 1, 2)
        cap, lines = _Capture(), []
        sweep(prof, store=store, executor=cap, log=lines.append)
        handed = {run_id(c) for p in cap.populations for c in p}
        assert handed == set(rids[4:])  # the failed and the never submitted, nothing queued twice
        assert any("left to their Slurm jobs" in m for m in lines)
        assert any(f"run {rids[4]}: job 7_2 exceeded its time limit" in m for m in lines)
    finally:
        lock.release()


def test_a_job_state_from_its_log_when_the_scheduler_forgot_it(tmp_path):
    from fb_core.experiments.slurm_jobs import log_state

    (tmp_path / "3_0_log.err").write_text(
        "slurmstepd-vm: error: *** JOB 3 ON vm CANCELLED AT 2026-12-21T13:40:15 ***\n"
    )
    (tmp_path / "4_1_0_log.err").write_text("*** JOB 9 ON n1 CANCELLED AT 2026-12-21T13:40:15 DUE TO PREEMPTION ***\n")
    (tmp_path / "5_0_result.pkl").write_bytes(b"")
    assert log_state("3", tmp_path).state == "CANCELLED"
    assert log_state("4_1", tmp_path).state == "PREEMPTED"
    assert log_state("5", tmp_path).state == "ENDED"
    assert log_state("6", tmp_path).state == "UNKNOWN" and log_state("6", None).state == "UNKNOWN"
