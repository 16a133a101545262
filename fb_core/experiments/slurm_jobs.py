"""The Slurm jobs of a run store: which job trains which run, and what state each job is in.

A Slurm sweep records every job it submits in ``RUNS_DIR/.slurm-jobs.json`` (JSON, written
atomically under a file lock; never pickles)::

    {"version": 1, "jobs": {"12_0": {"runs": [RUN_ID, ...], "submitted": ISO time, "logs": FOLDER,
                                     "time_min": 5, "partition": "debug", "cpus": 1}, ...}}

A run's job is the last one submitted with it. ``job_states`` asks the scheduler about jobs,
in this order: ``squeue`` (live jobs, and ended ones while slurmctld still remembers them,
MinJobAge), ``sacct`` (where the cluster keeps accounting), then the job's own files in its
logs folder (Slurm writes "CANCELLED ... DUE TO TIME LIMIT" into the job's stderr; submitit
writes its result file when the job's function returns). ``overlay`` turns a run's store
state and its job's state into what ``status`` lists:

- ``done`` / ``diverged``: complete in the store (whatever its job did), with the job id;
- ``running``: its lock is held (a job, or any other process, trains it now);
- ``pending``: its job is queued (PENDING, requeued), or running but not yet at this run
  (a job trains its populations one after another);
- ``failed``: its job ended (TIMEOUT, CANCELLED, FAILED, NODE_FAIL, PREEMPTED, ..., or
  COMPLETED with the run's training failed) and the run is not complete: ``sweep`` again
  resubmits it and it resumes from its last checkpoint;
- ``missing``: never submitted (or its store state says so and no job is known).

A sweep skips runs that are ``pending`` or ``running``, so a second ``sweep`` while jobs are
queued submits nothing twice."""

from __future__ import annotations

import datetime as _dt
import json
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping

import filelock

from fb_core.io import atomic_write_json

JOBS_FILE = ".slurm-jobs.json"
VERSION = 1
#: squeue/sacct states of a job that has not started (or was put back in the queue)
PENDING_STATES = frozenset({"PENDING", "REQUEUED", "REQUEUE_HOLD", "REQUEUE_FED", "RESV_DEL_HOLD", "CONFIGURING"})
#: states of a job that holds its node(s)
RUNNING_STATES = frozenset({"RUNNING", "COMPLETING", "SUSPENDED", "STOPPED", "SIGNALING", "STAGE_OUT", "RESIZING"})
#: what each end state means for the job's runs, in words
ENDED_WORDS = {
    "TIMEOUT": "exceeded its time limit",
    "CANCELLED": "was cancelled",
    "FAILED": "failed",
    "NODE_FAIL": "lost its node",
    "PREEMPTED": "was preempted",
    "OUT_OF_MEMORY": "ran out of memory",
    "BOOT_FAIL": "failed to boot its node",
    "DEADLINE": "missed its deadline",
    "COMPLETED": "completed",
    "ENDED": "ended",
    "UNKNOWN": "is no longer known to the scheduler",
}
QUERY_TIMEOUT_S = 20


@dataclass(frozen=True)
class JobState:
    job_id: str
    state: str  # a Slurm job state (PENDING, RUNNING, TIMEOUT, ...), ENDED or UNKNOWN
    reason: str = ""  # squeue's reason (Resources, Priority, BeginTime, ...) for a pending job
    node: str = ""  # the node(s) of a running job
    source: str = ""  # squeue | sacct | logs | none

    @property
    def pending(self) -> bool:
        return self.state in PENDING_STATES

    @property
    def running(self) -> bool:
        return self.state in RUNNING_STATES

    @property
    def live(self) -> bool:
        return self.pending or self.running

    def words(self) -> str:
        if self.pending:
            return f"job {self.job_id} pending" + (f" ({self.reason})" if self.reason and self.reason != "None" else "")
        if self.running:
            return f"job {self.job_id} {self.state.lower()}" + (f" on {self.node}" if self.node else "")
        return f"job {self.job_id} {ENDED_WORDS.get(self.state, self.state.lower())} ({self.state})"


# --- the record ------------------------------------------------------------------------------
def jobs_path(root) -> Path:
    return Path(root) / JOBS_FILE


def read_jobs(root) -> dict:
    """{job_id: entry} of the store at `root` ({} when no job was ever recorded)."""
    path = jobs_path(root)
    if not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    jobs = data.get("jobs") if isinstance(data, dict) else None
    return dict(jobs) if isinstance(jobs, dict) else {}


def record_jobs(root, jobs: Mapping[str, Iterable[str]], **meta) -> None:
    """Add submitted jobs ({job_id: run ids}) with `meta` (logs, time_min, partition, cpus) to
    the store's record, under its lock (several sweeps may submit at once)."""
    root = Path(root)
    (root / ".locks").mkdir(parents=True, exist_ok=True)
    now = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    with filelock.FileLock(root / ".locks" / "slurm-jobs.lock", timeout=60):
        current = read_jobs(root)
        for job_id, rids in jobs.items():
            current.pop(str(job_id), None)  # a re-used id (another cluster): the newest counts
            current[str(job_id)] = {"runs": list(rids), "submitted": now, **meta}
        atomic_write_json(jobs_path(root), {"version": VERSION, "jobs": current})


def latest_jobs(root, rids: Iterable[str] | None = None) -> dict:
    """{run id: (job id, entry)}: each run's last submitted job (only for `rids` if given)."""
    want = set(rids) if rids is not None else None
    out = {}
    for job_id, entry in read_jobs(root).items():  # in submission order
        for rid in entry.get("runs", ()):
            if want is None or rid in want:
                out[rid] = (job_id, entry)
    return out


def runs_of_job(root, job_id: str) -> list[str]:
    return list(read_jobs(root).get(str(job_id), {}).get("runs", ()))


# --- asking the scheduler ----------------------------------------------------------------------
def _run(cmd: list[str]) -> subprocess.CompletedProcess | None:
    if shutil.which(cmd[0]) is None:
        return None
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=QUERY_TIMEOUT_S)
    except (OSError, subprocess.SubprocessError):
        return None


def _array_ids(job_ids: Iterable[str]) -> list[str]:
    return sorted({str(j).split("_")[0] for j in job_ids}, key=lambda x: (len(x), x))


def squeue_states(job_ids: Iterable[str]) -> dict:
    """{job id: JobState} of the jobs squeue knows (live ones, and ended ones slurmctld still
    remembers); array tasks one by one (-r)."""
    ids = list(job_ids)
    if not ids:
        return {}
    r = _run(["squeue", "-h", "-r", "-t", "all", "-j", ",".join(_array_ids(ids)), "-o", "%i|%T|%r|%N"])
    out = {}
    if r is None or r.returncode != 0:  # 'Invalid job id specified' when it knows none of them
        return out
    for line in r.stdout.splitlines():
        parts = line.strip().split("|")
        if len(parts) >= 4:
            out[parts[0]] = JobState(parts[0], parts[1].split()[0], parts[2], parts[3], "squeue")
    return out


def sacct_states(job_ids: Iterable[str]) -> dict:
    """{job id: JobState} from accounting (empty where the cluster keeps none)."""
    ids = list(job_ids)
    if not ids:
        return {}
    r = _run(["sacct", "-n", "-P", "-X", "-j", ",".join(ids), "-o", "JobID,State"])
    out = {}
    if r is None or r.returncode != 0:
        return out
    for line in r.stdout.splitlines():
        parts = line.strip().split("|")
        if len(parts) >= 2 and parts[1]:
            out[parts[0]] = JobState(parts[0], parts[1].split()[0].rstrip("+"), source="sacct")
    return out


_SLURM_END = re.compile(r"\*\*\* (?:JOB|STEP) \S+ ON \S+ CANCELLED AT \S+(?: DUE TO ([A-Z ]+))?")
_DUE = {"TIME LIMIT": "TIMEOUT", "PREEMPTION": "PREEMPTED", "NODE FAILURE": "NODE_FAIL"}


def log_state(job_id: str, logs_dir) -> JobState:
    """What a finished job's own files say: Slurm's cancellation line in its stderr (a time
    limit, a preemption, a node failure or scancel), else submitit's result file (its
    function returned or raised), else UNKNOWN."""
    logs = Path(logs_dir) if logs_dir else None
    if logs is None or not logs.is_dir():
        return JobState(job_id, "UNKNOWN", source="none")
    try:  # submitit's names for task 0 of the job (an array task's id is ARRAY_TASK)
        from submitit.core.utils import JobPaths

        paths = JobPaths(logs, job_id=job_id, task_id=0)
        err, result = paths.stderr, paths.result_pickle
    except ImportError:
        err, result = logs / f"{job_id}_0_log.err", logs / f"{job_id}_0_result.pkl"
    if err.is_file():
        try:
            text = err.read_text(errors="replace")
        except OSError:
            text = ""
        found = _SLURM_END.findall(text)
        if found:
            due = found[-1].strip()
            return JobState(job_id, _DUE.get(due, "CANCELLED" if not due else due.replace(" ", "_")), source="logs")
    if result.is_file():
        return JobState(job_id, "ENDED", source="logs")
    return JobState(job_id, "UNKNOWN", source="none")


def job_states(entries: Mapping[str, Mapping]) -> dict:
    """{job id: JobState} for recorded jobs ({job id: entry}): squeue, then sacct, then the
    job's files."""
    ids = list(entries)
    out = squeue_states(ids)
    rest = [j for j in ids if j not in out]
    if rest:
        out.update({j: s for j, s in sacct_states(rest).items() if j in entries})
    for j in ids:
        if j not in out:
            out[j] = log_state(j, entries[j].get("logs"))
    return out


# --- a run's state with its job ------------------------------------------------------------
def overlay(store, rids: Iterable[str]) -> dict:
    """{run id: (status, detail, job id)} for the runs that have a recorded job: the store's
    state of each run combined with its last job's (module docstring). Runs without a job are
    left out (their store state is their status). One squeue call for all of them."""
    rids = list(rids)
    if not jobs_path(store.root).is_file():
        return {}
    latest = latest_jobs(store.root, rids)
    if not latest:
        return {}
    base = {rid: store.state(rid) for rid in latest}
    ask = {job_id: entry for rid, (job_id, entry) in latest.items() if base[rid].status in ("running", "missing")}
    states = job_states(ask) if ask else {}
    out = {}
    for rid, (job_id, entry) in latest.items():
        st = base[rid]
        if st.status in ("done", "diverged"):
            out[rid] = (st.status, f"{st.detail}, job {job_id}", job_id)
            continue
        js = states[job_id]
        if st.status == "running":
            out[rid] = ("running", js.words() if js.running else f"locked ({js.words()})", job_id)
        elif js.pending:
            out[rid] = ("pending", js.words(), job_id)
        elif js.running:
            out[rid] = ("pending", f"{js.words()}, this run waits its turn in it", job_id)
        else:
            limit = f", time limit {entry['time_min']} min" if js.state == "TIMEOUT" and entry.get("time_min") else ""
            then = "resumes it from its checkpoint" if st.detail == "partial" else "trains it"
            out[rid] = ("failed", f"{js.words()}{limit}; the run is {st.detail}: sweep again {then}", job_id)
    return out
