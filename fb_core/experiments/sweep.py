"""The sweep: profile -> the runs its figures need (deduplicated) -> what is missing in the
store -> populations per shape group -> an executor. And the status of a profile's runs.
The CLI (`status`, `sweep`), the notebooks (``ensure_runs``) and the tests use these."""

from __future__ import annotations

import os
import queue as queue_mod
import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable, Sequence

from fb_core.experiments.backend import Backend
from fb_core.experiments.executors import InlineExecutor, critical_path_seconds, plan_populations, wall_seconds  # noqa: F401 (wall_seconds: re-exported)
from fb_core.experiments.figures import RunRequest, profile_runs
from fb_core.experiments.profiles import get_profile
from fb_core.experiments.slurm_jobs import overlay
from fb_core.experiments.store import RunStore


def _requests(profile, only, backend, slice_name, selection=None):
    requests = profile_runs(profile, only, backend)
    if slice_name is not None:
        from fb_core.experiments.slices import select

        requests = select(profile, requests, slice_name)
    if selection:
        what = (
            f"profile {get_profile(profile).name}"
            + (f", slice {slice_name}" if slice_name else "")
            + (f", figures {', '.join(only)}" if only else "")
        )
        requests = selection.apply(requests, backend, what)
    return requests


def status(
    profile, store=None, only: Sequence[str] | None = None, slice_name: str | None = None, selection=None
) -> list[dict]:
    """One row per run of the profile (or of its slice `slice_name`, or of a `selection`,
    fb_core.experiments.selection): run_id, status, detail, job_id, the point (env, obs, k,
    gamma, d, seed, steps), its studies, figures and claims. The status is the store's (done,
    diverged, running, missing), or, for a run a Slurm sweep submitted, pending / running /
    failed / done by its job's state (fb_core.experiments.slurm_jobs.overlay)."""
    store = RunStore.of(store)
    backend = store.backend
    rows = []
    requests = _requests(profile, only, backend, slice_name, selection)
    jobs = overlay(store, [r.run_id for r in requests])  # runs a Slurm sweep submitted
    for req in requests:
        if req.run_id in jobs:
            status_, detail, job_id = jobs[req.run_id]
        else:
            st = store.state(req.run_id)
            status_, detail, job_id = st.status, st.detail, None
        c = req.config
        rows.append(
            {
                "run_id": req.run_id,
                "status": status_,
                "detail": detail,
                "job_id": job_id,
                **{k: c.get(k) for k in ("env", "obs", "k", "gamma", "d", "seed", "steps")},
                "studies": list(req.studies),
                "figures": list(req.figures),
                "claims": list(req.claims),
                "path": str(store.run_dir(req.run_id)),
            }
        )
    rows.sort(key=lambda r: (r["env"], r["obs"], r["d"], r["gamma"], r["k"], r["seed"], r["steps"]))
    return rows


def status_counts(rows) -> dict:
    counts = Counter(r["status"] for r in rows)
    return {s: counts.get(s, 0) for s in ("done", "diverged", "pending", "running", "failed", "missing")}


@dataclass
class SweepReport:
    profile: str
    planned: int  # runs the figures need
    missing: int  # runs that were missing when the sweep started
    populations: int  # populations handed to the executor
    outcomes: list = field(default_factory=list)  # one per run handed out
    seconds: float = 0.0

    def counts(self) -> dict:
        return dict(Counter(o["outcome"] for o in self.outcomes))

    @property
    def failed(self) -> list:
        return [o for o in self.outcomes if o["outcome"] == "failed"]


class _Progress:
    """tqdm on a terminal, plain lines otherwise (and nothing at all with enabled=False)."""

    def __init__(self, total: int, enabled: bool, log: Callable):
        self.total, self.done, self.log, self.bar = total, 0, log, None
        self.enabled = enabled
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="run", desc="sweep")

    def write(self, msg: str) -> None:
        if self.bar is not None:
            self.bar.write(msg)
        elif self.enabled:
            self.log(msg)

    def advance(self, n: int, msg: str) -> None:
        self.done += n
        if self.bar is not None:
            self.bar.update(n)
            self.bar.set_postfix_str(msg[:60])
        elif self.enabled:
            self.log(f"[{self.done}/{self.total} runs] {msg}")

    def close(self):
        if self.bar is not None:
            self.bar.close()


def sweep(
    profile,
    only: Sequence[str] | None = None,
    store=None,
    executor=None,
    max_population: int | None = None,
    progress: bool = True,
    log: Callable = print,
    slice_name: str | None = None,
    selection=None,
) -> SweepReport:
    """Train every missing run of the profile's figures (or of `only`, or of the profile's
    slice `slice_name`, fb_core.experiments.slices, or of a `selection`,
    fb_core.experiments.selection). Runs that are done, diverged, running elsewhere, or
    pending or running in a Slurm job are left alone; partial ones resume (also those of a
    job that ended early); corrupted ones are retrained. `executor` defaults to
    InlineExecutor() (this process)."""
    store = RunStore.of(store)
    backend = store.backend
    prof = get_profile(profile)
    executor = executor or InlineExecutor()
    t0 = time.perf_counter()
    requests: list[RunRequest] = _requests(prof, only, backend, slice_name, selection)
    jobs = overlay(store, [r.run_id for r in requests])  # runs of Slurm jobs: pending/running ones are left alone
    queued = [r for r in requests if jobs.get(r.run_id, ("",))[0] in ("pending", "running")]
    failed = [r for r in requests if jobs.get(r.run_id, ("",))[0] == "failed"]
    missing = [
        r
        for r in requests
        if jobs.get(r.run_id, ("",))[0] == "failed"
        or (r.run_id not in jobs and store.state(r.run_id).status == "missing")
    ]
    # at least one population per parallel worker, where the runs allow it
    pops = plan_populations(
        [r.config for r in missing],
        backend,
        max_population or prof.max_population,
        min_populations=int(getattr(executor, "workers", 1) or 1),
    )
    # longest first (members x updates), so that parallel workers finish together
    pops.sort(key=lambda p: -sum(int(c.get("steps", 0)) for c in p))
    report = SweepReport(prof.name, len(requests), len(missing), len(pops))
    if progress and queued:
        by_job: dict = {}
        for r in queued:
            by_job.setdefault(jobs[r.run_id][2], []).append(r.run_id)
        log(
            f"sweep {prof.name}: {len(queued)} run(s) left to their Slurm jobs, pending or running: "
            + "; ".join(f"job {j}: {', '.join(ids)}" for j, ids in by_job.items())
        )
    if progress and failed:
        for r in failed:
            log(
                f"run {r.run_id}: {jobs[r.run_id][1].split(';')[0]}; handed out again (a partial run resumes "
                "from its checkpoint)"
            )
    if not pops:
        if progress:
            log(f"sweep {prof.name}: all {len(requests)} runs are done, diverged, pending or running")
        return report
    store.root.mkdir(parents=True, exist_ok=True)
    bar = _Progress(len(missing), progress, log)
    bar.write(
        f"sweep {prof.name}: {len(missing)} of {len(requests)} runs to train in {len(pops)} "
        f"population(s), store {store.root}"
    )

    def on_done(pop, outcomes):
        report.outcomes.extend(outcomes)
        words = Counter(o["outcome"] for o in outcomes)
        bar.advance(len(outcomes), ", ".join(f"{n} {w}" for w, n in words.items()))
        for o in outcomes:
            if o["outcome"] == "failed":
                bar.write(f"run {o['run_id']} failed: {o['detail']}")

    try:
        executor.run(store.root, pops, backend, on_done=on_done, log=bar.write)
    finally:
        bar.close()
    report.seconds = time.perf_counter() - t0
    return report


def ensure_runs(profile, figures: Sequence[str] | None = None, store=None, device: str = "cpu") -> SweepReport:
    """For notebooks: train (in this process, no progress bars) whatever the figures need and
    the store lacks; a no-op when everything is done."""
    return sweep(profile, figures, store, InlineExecutor(device=device), progress=False, log=lambda m: None)


@dataclass(frozen=True)
class Plan:
    """How a local sweep uses the machine: `workers` processes of `threads` torch threads, each
    training populations of at most `max_population` runs. It changes the time only: a run's
    numbers do not depend on its plan (tests/test_train.py) while its population holds fewer than
    8 environments; from 8 on they depend on the population in their last bits (executors.plan_populations
    and docs/running-at-scale.md say why)."""

    workers: int
    threads: int
    max_population: int

    def describe(self) -> str:
        return f"{self.workers} worker(s) x {self.threads} thread(s), populations of at most {self.max_population}"


def candidate_plans(profile, cpus: int | None = None) -> list[Plan]:
    """The plans `measure_plans` compares: one worker per core (1 thread each) and one worker
    with every core (and half as many workers as cores where there are 4 or more), each at the
    profile's max_population and at twice it."""
    prof = get_profile(profile)
    cpus = max(1, cpus or os.cpu_count() or 1)
    workers = sorted({cpus, 1} | ({cpus // 2} if cpus >= 4 else set()), reverse=True)
    return [Plan(w, max(1, cpus // w), m) for w in workers for m in (prof.max_population, 2 * prof.max_population)]


def _probe_process(queue, barrier, cfg_dicts, backend, device, threads, tmp) -> None:
    """One worker of a plan's probe (a spawned process): train the probe population after every
    worker of the plan is ready, report its collection, update and evaluation seconds."""
    import pathlib

    import torch

    torch.set_num_threads(threads)
    try:
        objs = [backend.from_dict(c) for c in cfg_dicts]
        dirs = [pathlib.Path(tmp) / str(i) for i in range(len(objs))]
        barrier.wait(timeout=600)
        summaries = backend.train()(objs, dirs, device=device, progress=False, log=lambda m: None)
        queue.put({"ok": True, "timing": summaries[0].get("timing_s") or {}})
    except Exception as exc:  # reported, never raised in the parent's place
        queue.put({"ok": False, "error": f"{type(exc).__name__}: {exc}"})


def _probe_configs(pop: list[dict], updates: int, backend: Backend) -> list[dict]:
    import copy

    probe = []
    for cfg in pop:
        c = copy.deepcopy(dict(cfg))
        c.update(
            steps=updates,
            warmup_steps=min(int(c.get("warmup_steps", 0)), 50),
            eval_interval=updates,
            checkpoint_interval=updates,
        )
        probe.append(backend.to_dict(backend.from_dict(c)))
    return probe


def measure_plan(
    profile, plan: Plan, store=None, device: str = "cpu", updates: int = 200, slice_name: str | None = None
) -> dict:
    """Train, in `plan.workers` processes at once (`plan.threads` threads each), the largest
    population the sweep would train under the plan (the profile's sizes, `updates` gradient
    steps, in scratch folders) and return the aggregate rate: the sum over the workers of
    members x updates / (collection + update seconds), and the seconds of one member's
    evaluation. The workers run together, so the rate includes what they cost each other."""
    store = RunStore.of(store)
    backend = store.backend
    import multiprocessing as mp
    import tempfile

    prof = get_profile(profile)
    requests = _requests(prof, None, backend, slice_name)
    missing = [r for r in requests if store.state(r.run_id).status == "missing"] or requests
    pops = plan_populations([r.config for r in missing], backend, plan.max_population, plan.workers)
    probe = _probe_configs(max(pops, key=len), updates, backend)
    G = len(probe)
    ctx = mp.get_context("spawn")
    queue, barrier = ctx.Queue(), ctx.Barrier(plan.workers)
    with tempfile.TemporaryDirectory(prefix="fb-measure-") as tmp:
        procs = [
            ctx.Process(
                target=_probe_process,
                args=(queue, barrier, probe, backend, device, plan.threads, os.path.join(tmp, str(w))),
                daemon=True,
            )
            for w in range(plan.workers)
        ]
        for p in procs:
            p.start()
        results = []
        while len(results) < len(procs):  # a worker that dies without a report fails the measurement
            try:
                results.append(queue.get(timeout=5))
            except queue_mod.Empty:
                dead = [p.exitcode for p in procs if not p.is_alive() and p.exitcode not in (0, None)]
                if dead:
                    for p in procs:
                        p.kill()
                    raise RuntimeError(f"measuring {plan.describe()}: a worker exited with code {dead[0]}")
        for p in procs:
            p.join(timeout=60)
    failed = [r["error"] for r in results if not r["ok"]]
    if failed:
        raise RuntimeError(f"measuring {plan.describe()} failed: {failed[0]}")
    rates, evals = [], []
    for r in results:
        t = r["timing"]
        train_s = float(t.get("collect", 0.0)) + float(t.get("update", 0.0))
        rates.append(G * updates / train_s if train_s > 0 else 0.0)
        evals.append(float(t.get("eval", 0.0)) / G)  # one final evaluation per member
    return {
        "plan": plan,
        "measured_population": G,
        "measured_updates": updates,
        "device": device,
        "agent_updates_per_s": sum(rates),
        "agent_updates_per_s_per_worker": rates,
        "eval_s_per_member": sum(evals) / len(evals),
    }


def missing_wall_seconds(
    profile,
    store,
    rate,
    only: Sequence[str] | None = None,
    slice_name: str | None = None,
    max_population: int | None = None,
    selection=None,
) -> float:
    """`wall_seconds` of the profile's (or its slice's) missing runs at a measured rate (a
    profiles.Throughput: its aggregate agent-updates/s and the workers it was measured with),
    under the profile's max_population unless another is given."""
    prof, store = get_profile(profile), RunStore.of(store)
    backend = store.backend
    todo = [
        r.config
        for r in _requests(prof, only, backend, slice_name, selection)
        if store.state(r.run_id).status == "missing"
    ]
    return wall_seconds(todo, rate.agent_updates_per_s, rate.workers, max_population or prof.max_population, backend)


def estimate_seconds(
    profile,
    rate: float,
    eval_s_per_member: float,
    workers: int,
    store=None,
    slice_name: str | None = None,
    max_population: int | None = None,
) -> dict:
    """The missing runs' cost at an aggregate `rate` (agent-updates/s of the whole plan): the
    critical path of their populations over the workers (`wall_seconds`) + evaluations x
    seconds per member evaluation / workers. It ignores how the cost per update changes with d,
    k or the environment across populations (a few tens of percent)."""
    store = RunStore.of(store)
    backend = store.backend
    prof = get_profile(profile)
    todo = [r for r in _requests(prof, None, backend, slice_name) if store.state(r.run_id).status == "missing"]
    updates_todo = sum(int(r.config["steps"]) for r in todo)
    evals = sum(-(-int(r.config["steps"]) // int(r.config.get("eval_interval", r.config["steps"]))) for r in todo)
    train_s = wall_seconds([r.config for r in todo], rate, workers, max_population or prof.max_population, backend)
    seconds = (train_s + evals * eval_s_per_member / max(1, workers)) if rate > 0 else float("inf")
    return {
        "missing_runs": len(todo),
        "missing_agent_updates": updates_todo,
        "evaluations": evals,
        "estimated_seconds": seconds,
    }


def measure_plans(
    profile,
    store=None,
    device: str = "cpu",
    updates: int = 200,
    plans: Sequence[Plan] | None = None,
    log: Callable = lambda m: None,
    slice_name: str | None = None,
) -> dict:
    """`measure_plan` for every candidate plan (`candidate_plans`; on a GPU one worker of one
    thread at the profile's population and twice it), one after the other, and the fastest:
    {'plans': [measurements, fastest first], 'best': the fastest, 'estimate': the missing runs'
    cost under it (`estimate_seconds`)}."""
    store = RunStore.of(store)
    prof = get_profile(profile)
    if plans is None:
        plans = (
            candidate_plans(prof)
            if device == "cpu"
            else [Plan(1, 1, m) for m in (prof.max_population, 2 * prof.max_population)]
        )
    out = []
    for plan in plans:
        m = measure_plan(prof, plan, store, device, updates, slice_name)
        log(
            f"measured {plan.describe()}: {m['agent_updates_per_s']:.0f} agent-updates/s in all "
            f"(population of {m['measured_population']}, {updates} updates), "
            f"{m['eval_s_per_member']:.2f} s per member evaluation"
        )
        out.append(m)
    out.sort(key=lambda m: -m["agent_updates_per_s"])
    best = out[0]
    est = estimate_seconds(
        prof,
        best["agent_updates_per_s"],
        best["eval_s_per_member"],
        best["plan"].workers,
        store,
        slice_name,
        best["plan"].max_population,
    )
    return {"plans": out, "best": best, "estimate": est}


def measure_throughput(
    profile, store=None, device: str = "cpu", updates: int = 200, workers: int = 1, log: Callable = lambda m: None
) -> dict:
    """The cost of the profile's missing runs HERE with `workers` processes of one thread each
    at the profile's max_population (`measure_plan`, its workers running together), in the
    flat form `status --measure --json` reported before plans were measured."""
    store = RunStore.of(store)
    prof = get_profile(profile)
    m = measure_plan(prof, Plan(workers, 1, prof.max_population), store, device, updates)
    est = estimate_seconds(prof, m["agent_updates_per_s"], m["eval_s_per_member"], workers, store)
    log(
        f"measured here: {m['agent_updates_per_s']:.0f} agent-updates/s for {workers} worker(s) of 1 thread, "
        f"population of {m['measured_population']}, {m['eval_s_per_member']:.2f} s per member evaluation"
    )
    return {
        "measured_population": m["measured_population"],
        "measured_updates": updates,
        "device": device,
        "agent_updates_per_s": m["agent_updates_per_s"],
        "eval_s_per_member": m["eval_s_per_member"],
        "workers": workers,
        **est,
    }
