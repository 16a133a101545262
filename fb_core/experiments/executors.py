"""Executors: who trains the missing runs of a sweep.

The unit of work is a *population*: runs with one ``shape_key`` (at most ``max_population``
of them), trained by one call of the trainer's ``train_runs`` as one batched model.
``train_population`` is the function every executor runs (in this process, in a pool worker
or in a Slurm job): it takes each run's lock, skips runs another process holds or has
finished, wipes corrupted ones, trains the rest, and writes each completion marker last.

- ``InlineExecutor``: in this process (notebooks, tests, ``--workers 0``).
- ``LocalExecutor``: a bounded pool of worker processes (spawn context); a worker trains one
  population at a time; torch threads are split between workers; a worker dies with its
  parent (PR_SET_PDEATHSIG), so a SIGKILL of the sweep leaves no orphan holding locks.
- ``SlurmExecutor``: submitit job arrays (``AutoExecutor``), several populations packed into
  each job up to ``runs_per_job`` runs, logs folder, time limit and partition from the
  command line; every job is recorded with its runs in the store
  (``fb_core.experiments.slurm_jobs``), which ``status`` and the next sweep read.
  ``cluster='local'`` or ``'debug'`` runs the same path without Slurm (tests);
  tests/test_slurm.py runs it against a one-node Slurm cluster.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue as queue_mod
import signal
import threading
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import filelock

from fb_core.experiments.backend import DEFAULT_BACKEND, Backend, run_id
from fb_core.experiments.store import RunStore


# --- the work of one population ------------------------------------------------------------
def train_population(
    root,
    configs: Sequence[dict],
    *,
    backend: Backend = DEFAULT_BACKEND,
    device: str = "cpu",
    progress: bool = False,
    log: Callable = print,
) -> list[dict]:
    """Train the runs of one population into the store at `root`. Returns one outcome per
    config: {'run_id', 'outcome': trained | resumed | retrained | done already | held by
    another process | failed, 'detail'}. Never raises for a training failure (the outcome
    says it; no marker is written, so the run stays missing)."""
    store = RunStore(root)
    outcomes, held, todo = [], [], []
    try:
        for cfg in configs:
            rid = run_id(cfg)
            if store.is_complete(rid):
                outcomes.append({"run_id": rid, "outcome": "done already", "detail": ""})
                continue
            lock = store.lock(rid)
            try:
                lock.acquire()
            except filelock.Timeout:
                outcomes.append({"run_id": rid, "outcome": "held by another process", "detail": ""})
                continue
            held.append(lock)
            if store.is_complete(rid):  # finished while we waited for the lock
                outcomes.append({"run_id": rid, "outcome": "done already", "detail": ""})
                continue
            before = store.prepare(rid)
            todo.append((rid, cfg, before))
        if todo:
            try:
                objs = [backend.from_dict(cfg) for _, cfg, _ in todo]
                for (rid, cfg, _), obj in zip(todo, objs):
                    if backend.to_dict(obj) != dict(cfg):
                        raise ValueError(
                            f"run {rid}: the trainer resolves its configuration differently "
                            "now than when the sweep was planned (trainer code changed?)"
                        )
                backend.train()(
                    objs, [store.run_dir(rid) for rid, _, _ in todo], device=device, progress=progress, log=log
                )
            except Exception as exc:  # a failed population must not stop the sweep
                tb = traceback.format_exc(limit=3)
                log(f"population of {len(todo)} runs failed: {type(exc).__name__}: {exc}\n{tb}")
                outcomes += [
                    {"run_id": rid, "outcome": "failed", "detail": f"{type(exc).__name__}: {exc}"} for rid, _, _ in todo
                ]
                return outcomes
            for rid, cfg, before in todo:
                try:
                    store.mark_complete(rid, cfg)
                except (OSError, ValueError) as exc:  # no valid summary.json: stays missing
                    outcomes.append(
                        {
                            "run_id": rid,
                            "outcome": "failed",
                            "detail": f"no valid summary after training: {type(exc).__name__}: {exc}",
                        }
                    )
                    continue
                word = {"absent": "trained", "partial": "resumed"}.get(before, "retrained")
                outcomes.append({"run_id": rid, "outcome": word, "detail": before})
    finally:
        for lock in held:
            lock.release()
    return outcomes


def _slurm_job_header() -> str | None:
    """Under Slurm: this job's id, node and restart count (None elsewhere)."""
    env = os.environ
    if "SLURM_JOB_ID" not in env:
        return None
    jid = env["SLURM_JOB_ID"]
    if env.get("SLURM_ARRAY_JOB_ID") and env.get("SLURM_ARRAY_TASK_ID"):
        jid = f"{env['SLURM_ARRAY_JOB_ID']}_{env['SLURM_ARRAY_TASK_ID']}"
    return (
        f"job {jid} on {env.get('SLURMD_NODENAME', '?')}, restart {env.get('SLURM_RESTART_COUNT', '0')}, "
        f"{env.get('SLURM_CPUS_PER_TASK', '?')} CPU(s)"
    )


def _on_end_warning(signum, frame) -> None:
    print(
        f"signal {signal.Signals(signum).name}: Slurm's warning before the job's time limit; training goes on "
        "until the limit, a run it interrupts keeps its last checkpoint and `sweep` again resumes it",
        flush=True,
    )


def train_populations(
    root, populations: Sequence[Sequence[dict]], backend: Backend = DEFAULT_BACKEND, device: str = "cpu"
) -> list[dict]:
    """Several populations one after the other (one Slurm job of the array). Prints a line per
    population and per run's outcome (the job's stdout, in its logs folder).

    Under Slurm, submitit's handler of the warning signal before the time limit (SIGUSR2,
    sbatch --signal) is replaced: submitit would end a job that cannot checkpoint itself there
    and then (with a time limit under 50 minutes, as soon as the signal comes, which Slurm may
    send up to a minute early); our runs checkpoint themselves and resume, so the job trains
    on until Slurm stops it at its limit (the scheduler then reports TIMEOUT, and `status`
    names the job and its runs)."""
    header = _slurm_job_header()
    if header is not None:
        print(header, flush=True)
        cpus = os.environ.get("SLURM_CPUS_PER_TASK", "")
        if cpus.isdigit():  # torch would take every core of the node, not the job's share
            try:
                import torch

                torch.set_num_threads(int(cpus))
            except ImportError:
                pass
        try:
            signal.signal(signal.SIGUSR2, _on_end_warning)
        except ValueError:  # not the main thread (submitit's local executors)
            pass
    out = []
    for i, pop in enumerate(populations):
        print(
            f"population {i + 1} of {len(populations)}: {len(pop)} run(s): {', '.join(run_id(c) for c in pop)}",
            flush=True,
        )
        outcomes = train_population(
            root, pop, backend=backend, device=device, progress=False, log=lambda m: print(m, flush=True)
        )
        for o in outcomes:
            print(f"run {o['run_id']}: {o['outcome']}" + (f" ({o['detail']})" if o["detail"] else ""), flush=True)
        out += outcomes
    return out


def _work(cfg: dict) -> int:
    """A member's share of a population's cost: its gradient updates."""
    return int(cfg.get("steps", 1))


def _partition(works: Sequence[int], n: int, cap: int) -> list[int]:
    """Cut the ordered list `works` into `n` contiguous chunks of at most `cap` items each,
    with the largest chunk sum as small as possible (ties: the chunk sizes as equal as
    possible); returns the chunk sizes. Dynamic programming, O(n len^2): len is a few tens."""
    m = len(works)
    prefix = [0]
    for w in works:
        prefix.append(prefix[-1] + w)
    inf = (float("inf"), float("inf"))
    # best[j][i]: (largest sum, largest size) of cutting the first i items into j chunks
    best = [[inf] * (m + 1) for _ in range(n + 1)]
    cut = [[0] * (m + 1) for _ in range(n + 1)]
    best[0][0] = (0, 0)
    for j in range(1, n + 1):
        for i in range(j, m + 1):
            for h in range(max(j - 1, i - cap), i):  # the last chunk is items h..i-1
                prev = best[j - 1][h]
                if prev == inf:
                    continue
                cand = (max(prev[0], prefix[i] - prefix[h]), max(prev[1], i - h))
                if cand < best[j][i]:
                    best[j][i], cut[j][i] = cand, h
    sizes, i = [], m
    for j in range(n, 0, -1):
        h = cut[j][i]
        sizes.append(i - h)
        i = h
    return sizes[::-1]


def plan_populations(
    configs: Sequence[dict], backend: Backend, max_population: int, min_populations: int = 1
) -> list[list[dict]]:
    """Group configs by the trainer's shape_key (groups in the order of first appearance),
    order each group by action repeat k (stable), and cut it into contiguous chunks of at most
    max_population, balanced by work (the members' updates: a chunk's largest total as small
    as possible). While there are fewer chunks than `min_populations` (the executor's
    workers), or while cutting the group of the heaviest chunk once more shortens the longest
    worker (the populations handed out longest first), that group is cut once more: parallel
    workers each get a population, and a slice of few, long runs does not leave a worker idle
    while another trains them all (with one worker nothing is cut beyond max_population).

    Ordering by k makes each chunk as k-homogeneous as the sizes allow: the batched simulation
    (sim='device') steps every environment of a population kmax base steps per agent step,
    masking those of smaller k, so a chunk that mixes k = 1 and k = 50 pays 50 base steps for
    its k = 1 members (measured on the reduced sweep: collection 224 s against 71 s for the
    same 5000 steps of a population of 6, kmax 50 against kmax 10). A member's numbers do not
    depend on its population below 8 environments (tested), so there the plan changes the cost,
    never the results. From 8 environments on they do, in the last bits: the actor's tanh over a
    collection step's members x envs x 2 actions fills one of ATen's vector blocks, whose rounding
    differs from the scalar code that computes a shorter tail (docs/running-at-scale.md, "A
    population of 8 environments or more"; `results verify` retrains such a run in its recorded
    population). A fix changes the numbers of every bundle on one side of that line: it waits for
    a CONFIG_VERSION bump and the retraining it asks."""
    groups: dict[tuple, list[dict]] = {}
    for cfg in configs:
        groups.setdefault(backend.key(cfg), []).append(cfg)
    members = [sorted(g, key=lambda c: int(c.get("k", 1))) for g in groups.values()]
    n_chunks = [-(-len(g) // max_population) for g in members]

    def chunks(i: int, n: int) -> list[int]:  # the works of group i's chunks when cut in n
        sizes, start, out = _partition([_work(c) for c in members[i]], n, max_population), 0, []
        for size in sizes:
            out.append(sum(_work(c) for c in members[i][start : start + size]))
            start += size
        return out

    def makespan(counts) -> int:  # the longest worker under longest-first handout (critical_path_seconds)
        loads = [0] * max(1, min_populations)
        for w in sorted((w for i, n in enumerate(counts) for w in chunks(i, n)), reverse=True):
            loads[loads.index(min(loads))] += w
        return max(loads)

    while True:
        can = [i for i, g in enumerate(members) if len(g) > n_chunks[i]]
        if not can:
            break
        i = max(can, key=lambda j: max(chunks(j, n_chunks[j])))
        more = [n + (j == i) for j, n in enumerate(n_chunks)]
        # too few populations for the workers, or a cut that shortens the longest worker
        if sum(n_chunks) >= min_populations and makespan(more) >= makespan(n_chunks):
            break
        n_chunks = more
    out = []
    for g, n in zip(members, n_chunks):
        start = 0
        for size in _partition([_work(c) for c in g], n, max_population):
            out.append(g[start : start + size])
            start += size
    return out


def critical_path_seconds(populations: Sequence[Sequence[dict]], agent_updates_per_s: float, workers: int) -> float:
    """The wall time of training `populations` on `workers` parallel workers whose aggregate
    rate is `agent_updates_per_s` (each worker at its share of it): the longest worker's work,
    the populations handed out longest first to whichever worker is free first (what the
    executors do). A slice of few, long runs is bounded by its longest population, not by its
    total over the aggregate rate."""
    per_worker = agent_updates_per_s / max(1, workers)
    loads = [0.0] * max(1, workers)
    for w in sorted((sum(_work(c) for c in p) for p in populations), reverse=True):
        i = loads.index(min(loads))
        loads[i] += w / per_worker
    return max(loads) if populations else 0.0


# --- executors -------------------------------------------------------------------------------
@dataclass
class InlineExecutor:
    """Trains the populations one after the other in this process."""

    device: str = "cpu"

    def run(self, root, populations, backend, *, on_done, log) -> None:
        for pop in populations:
            on_done(pop, train_population(root, pop, backend=backend, device=self.device, log=log))


_worker_queue = None


def _worker_init(log_queue, threads: int, parent_pid: int) -> None:
    global _worker_queue
    _worker_queue = log_queue
    try:  # die with the parent (Linux): a SIGKILLed sweep leaves no worker holding locks
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent_pid:
        os._exit(1)
    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:
        pass


def _worker_log(message: str) -> None:
    _worker_queue.put(f"[worker {os.getpid()}] {message}")


def _worker_train(root, pop, backend, device) -> list[dict]:
    return train_population(root, pop, backend=backend, device=device, log=_worker_log)


@dataclass
class LocalExecutor:
    """A bounded pool of `workers` processes (spawn); each trains one population at a time with
    `threads` torch threads (default: the cores split between the workers). The plan changes
    the time, never a run's numbers (tests/test_train.py)."""

    workers: int = 1
    device: str = "cpu"
    heartbeat_s: float = 60.0  # a line every this many seconds while populations train
    threads: int | None = None

    def run(self, root, populations, backend, *, on_done, log) -> None:
        ctx = mp.get_context("spawn")
        log_queue = ctx.Queue()
        threads = self.threads or max(1, (os.cpu_count() or 1) // self.workers)
        stop = threading.Event()

        def drain():
            while not stop.is_set() or not log_queue.empty():
                try:
                    log(log_queue.get(timeout=0.2))
                except queue_mod.Empty:
                    pass
                except (EOFError, OSError):
                    return

        drainer = threading.Thread(target=drain, daemon=True)
        drainer.start()
        try:
            with ProcessPoolExecutor(
                max_workers=self.workers,
                mp_context=ctx,
                initializer=_worker_init,
                initargs=(log_queue, threads, os.getpid()),
            ) as pool:
                futures = {pool.submit(_worker_train, str(root), pop, backend, self.device): pop for pop in populations}
                pending = set(futures)
                t0 = time.perf_counter()
                while pending:
                    done, pending = wait(pending, timeout=self.heartbeat_s, return_when=FIRST_COMPLETED)
                    if not done:
                        log(f"{len(pending)} population(s) still to finish, {time.perf_counter() - t0:.0f} s elapsed")
                    for fut in done:
                        pop = futures[fut]
                        try:
                            outcomes = fut.result()
                        except Exception as exc:  # a worker crashed (e.g. killed for memory)
                            outcomes = [
                                {
                                    "run_id": run_id(c),
                                    "outcome": "failed",
                                    "detail": f"worker: {type(exc).__name__}: {exc}",
                                }
                                for c in pop
                            ]
                        on_done(pop, outcomes)
        finally:
            stop.set()
            drainer.join(timeout=5)


@dataclass
class SlurmExecutor:
    """submitit job arrays. `cluster=None` auto-detects Slurm; 'local'/'debug' for tests.

    Every submitted job is recorded with its runs in the store
    (fb_core.experiments.slurm_jobs), which `status` and the next `sweep` read: a run whose
    job is pending or running is not submitted again."""

    logs_dir: Path
    partition: str | None = None
    time_min: int = 720
    runs_per_job: int = 64
    device: str = "cuda"
    cpus_per_task: int = 8
    mem_gb: float | None = None
    array_parallelism: int = 64
    cluster: str | None = None
    wait: bool = False  # block until the jobs end (the debug/local clusters always wait)
    poll_s: float = 10.0  # with wait on a real cluster: seconds between squeue calls

    def pack(self, populations) -> list[list[list[dict]]]:
        """Consecutive populations into jobs of at most runs_per_job runs (at least one each)."""
        jobs, current, count = [], [], 0
        for pop in populations:
            if current and count + len(pop) > self.runs_per_job:
                jobs.append(current)
                current, count = [], 0
            current.append(pop)
            count += len(pop)
        if current:
            jobs.append(current)
        return jobs

    def executor(self):
        import submitit

        ex = submitit.AutoExecutor(folder=str(self.logs_dir), cluster=self.cluster)
        params = dict(
            timeout_min=int(self.time_min),
            cpus_per_task=int(self.cpus_per_task),
            name="fb-sweep",
            slurm_array_parallelism=int(self.array_parallelism),
        )
        if self.device == "cuda":
            params["gpus_per_node"] = 1
        if self.mem_gb:
            params["mem_gb"] = float(self.mem_gb)
        if self.partition:
            params["slurm_partition"] = self.partition
        ex.update_parameters(**params)
        return ex

    def submit(self, root, populations, backend):
        jobs_args = self.pack(populations)
        ex = self.executor()
        n = len(jobs_args)
        jobs = ex.map_array(train_populations, [str(root)] * n, jobs_args, [backend] * n, [self.device] * n)
        if self.cluster not in ("local", "debug"):
            from fb_core.experiments.slurm_jobs import record_jobs

            record_jobs(
                root,
                {j.job_id: [run_id(c) for pop in pops for c in pop] for j, pops in zip(jobs, jobs_args)},
                logs=str(Path(self.logs_dir).resolve()),
                time_min=int(self.time_min),
                partition=self.partition,
                cpus=int(self.cpus_per_task),
            )
        return jobs, jobs_args

    def run(self, root, populations, backend, *, on_done, log) -> None:
        jobs, jobs_args = self.submit(root, populations, backend)
        ids = [j.job_id for j in jobs]
        array = ids[0].split("_")[0] if ids and "_" in ids[0] else None
        log(
            f"submitted {len(jobs)} job(s)" + (f" (job array {array})" if array else "") + f": {', '.join(ids)}; "
            f"logs in {self.logs_dir}"
        )
        for j, pops in zip(jobs, jobs_args):
            log(
                f"  job {j.job_id}: {len(pops)} population(s), {sum(map(len, pops))} run(s): "
                + ", ".join(run_id(c) for pop in pops for c in pop)
            )
        script = getattr(getattr(jobs[0], "paths", None), "submission_file", None) if jobs else None
        if script is not None and Path(script).is_file():
            log(f"  sbatch script: {script}")
        if self.cluster in ("local", "debug"):
            self._collect_submitit(jobs, jobs_args, on_done)
            return
        if not self.wait:
            log(
                "not waiting: `python cli.py status --profile ... --runs-dir ...` lists each run as pending, running, "
                "failed or done with its job id; run `sweep` again to resubmit what a timed-out, cancelled or failed "
                "job left missing (it resumes from its checkpoints)"
            )
            return
        self._wait_slurm(root, jobs, jobs_args, on_done, log)

    @staticmethod
    def _collect_submitit(jobs, jobs_args, on_done) -> None:
        for job, pops in zip(jobs, jobs_args):
            try:
                outcomes = job.result()
            except Exception as exc:
                outcomes = [
                    {
                        "run_id": run_id(c),
                        "outcome": "failed",
                        "detail": f"job {job.job_id}: {type(exc).__name__}: {str(exc)[:200]}",
                    }
                    for pop in pops
                    for c in pop
                ]
            on_done([c for pop in pops for c in pop], outcomes)

    def _wait_slurm(self, root, jobs, jobs_args, on_done, log) -> None:
        """Poll squeue (then sacct, then the jobs' files: slurm_jobs.job_states) until every job
        has ended, printing each change of state; then each job's outcomes: its function's
        (submitit's result) where it returned, else the store's word on each of its runs."""
        from fb_core.experiments.slurm_jobs import job_states

        entries = {j.job_id: {"logs": str(self.logs_dir)} for j in jobs}
        seen: dict[str, str] = {}
        pending = {j.job_id: (j, pops) for j, pops in zip(jobs, jobs_args)}
        store = RunStore(root)
        while pending:
            states = job_states({jid: entries[jid] for jid in pending})
            for jid, st in states.items():
                if seen.get(jid) != st.words():
                    seen[jid] = st.words()
                    log(st.words())
            for jid in [j for j, st in states.items() if not st.live]:
                job, pops = pending.pop(jid)
                st = states[jid]
                configs = [c for pop in pops for c in pop]
                outcomes = None
                if st.state in ("COMPLETED", "ENDED") and job.paths.result_pickle.is_file():
                    try:
                        outcomes = job.result()
                    except Exception as exc:
                        log(f"job {jid}: {type(exc).__name__}: {str(exc)[:300]}")
                if outcomes is None:
                    outcomes = [
                        {"run_id": run_id(c), "outcome": "trained", "detail": f"job {jid}"}
                        if store.is_complete(run_id(c))
                        else {
                            "run_id": run_id(c),
                            "outcome": "failed",
                            "detail": f"{st.words()}, run {store.check(run_id(c))[0]}",
                        }
                        for c in configs
                    ]
                    left = [o["run_id"] for o in outcomes if o["outcome"] == "failed"]
                    if left:
                        why = f" (time limit {self.time_min} min)" if st.state == "TIMEOUT" else ""
                        log(
                            f"{st.words()}{why}: run(s) {', '.join(left)} not finished; `sweep` again resumes them "
                            "from their checkpoints"
                        )
                on_done(configs, outcomes)
            if pending:
                time.sleep(self.poll_s)


def wall_seconds(
    configs: Sequence[dict],
    agent_updates_per_s: float,
    workers: int,
    max_population: int,
    backend: Backend = DEFAULT_BACKEND,
) -> float:
    """The wall time of training `configs` as the sweep would (its populations under
    `max_population`, at least one per worker) on `workers` parallel workers whose aggregate
    rate is `agent_updates_per_s`: the critical path (critical_path_seconds), which
    for a few long runs is well above sum(steps) / rate."""
    if not configs or agent_updates_per_s <= 0:
        return 0.0 if not configs else float("inf")
    pops = plan_populations(list(configs), backend, max_population, min_populations=workers)
    return critical_path_seconds(pops, agent_updates_per_s, workers)
