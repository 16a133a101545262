"""The sweep: profile -> the runs its figures need (deduplicated) -> what is missing in the
store -> populations per shape group -> an executor. And the status of a profile's runs.
The CLI (`status`, `sweep`), the notebooks (``ensure_runs``) and the tests use these."""

from __future__ import annotations

import sys
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Callable, Sequence

from fb_core.experiments.backend import DEFAULT_BACKEND, Backend
from fb_core.experiments.executors import InlineExecutor, plan_populations
from fb_core.experiments.figures import RunRequest, profile_runs
from fb_core.experiments.profiles import get_profile
from fb_core.experiments.store import RunStore


def _store(store) -> RunStore:
    return store if isinstance(store, RunStore) else RunStore(store)


def status(profile, store=None, only: Sequence[str] | None = None,
           backend: Backend = DEFAULT_BACKEND) -> list[dict]:
    """One row per run of the profile: run_id, status, detail, the point (env, obs, k, gamma,
    d, seed, steps), its studies, figures and claims."""
    store = _store(store)
    rows = []
    for req in profile_runs(profile, only, backend):
        st = store.state(req.run_id)
        c = req.config
        rows.append({"run_id": req.run_id, "status": st.status, "detail": st.detail,
                     **{k: c.get(k) for k in ("env", "obs", "k", "gamma", "d", "seed", "steps")},
                     "studies": list(req.studies), "figures": list(req.figures), "claims": list(req.claims),
                     "path": str(store.run_dir(req.run_id))})
    rows.sort(key=lambda r: (r["env"], r["obs"], r["d"], r["gamma"], r["k"], r["seed"], r["steps"]))
    return rows


def status_counts(rows) -> dict:
    counts = Counter(r["status"] for r in rows)
    return {s: counts.get(s, 0) for s in ("done", "diverged", "running", "missing")}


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


def sweep(profile, only: Sequence[str] | None = None, store=None, executor=None,
          backend: Backend = DEFAULT_BACKEND, max_population: int | None = None,
          progress: bool = True, log: Callable = print) -> SweepReport:
    """Train every missing run of the profile's figures (or of `only`). Runs that are done,
    diverged, or running elsewhere are left alone; partial ones resume; corrupted ones are
    retrained. `executor` defaults to InlineExecutor() (this process)."""
    prof = get_profile(profile)
    store = _store(store)
    executor = executor or InlineExecutor()
    t0 = time.perf_counter()
    requests: list[RunRequest] = profile_runs(prof, only, backend)
    missing = [r for r in requests if store.state(r.run_id).status == "missing"]
    pops = plan_populations([r.config for r in missing], backend, max_population or prof.max_population)
    # longest first (members x updates), so that parallel workers finish together
    pops.sort(key=lambda p: -sum(int(c.get("steps", 0)) for c in p))
    report = SweepReport(prof.name, len(requests), len(missing), len(pops))
    if not pops:
        if progress:
            log(f"sweep {prof.name}: all {len(requests)} runs are done, diverged or running")
        return report
    store.root.mkdir(parents=True, exist_ok=True)
    bar = _Progress(len(missing), progress, log)
    bar.write(f"sweep {prof.name}: {len(missing)} of {len(requests)} runs to train in {len(pops)} "
              f"population(s), store {store.root}")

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


def ensure_runs(profile, figures: Sequence[str] | None = None, store=None,
                backend: Backend = DEFAULT_BACKEND, device: str = "cpu") -> SweepReport:
    """For notebooks: train (in this process, no progress bars) whatever the figures need and
    the store lacks; a no-op when everything is done."""
    return sweep(profile, figures, store, InlineExecutor(device=device), backend, progress=False,
                 log=lambda m: None)


def measure_throughput(profile, store=None, backend: Backend = DEFAULT_BACKEND, device: str = "cpu",
                       updates: int = 200, workers: int = 1, log: Callable = lambda m: None) -> dict:
    """Measure what the profile's missing runs would cost HERE: train the largest population
    the sweep would train (at most the profile's max_population members, the profile's sizes)
    for `updates` gradient steps in a scratch folder with the real trainer, and scale.

    agent_updates_per_s = members x updates / (collection + update time) of that population
    (one process, 1 torch thread, as each sweep worker runs); seconds per evaluation of one
    member = its evaluation time / members. The estimate for the missing runs is
    sum(steps) / (agent_updates_per_s x workers) + evaluations x seconds per evaluation /
    workers: it assumes `workers` processes on as many free cores and ignores how the cost per
    update changes with d, k or the environment across populations (a few tens of percent)."""
    import copy
    import pathlib
    import tempfile

    import torch

    prof = get_profile(profile)
    store = _store(store)
    requests = profile_runs(prof, None, backend)
    missing = [r for r in requests if store.state(r.run_id).status == "missing"] or requests
    pops = plan_populations([r.config for r in missing], backend, prof.max_population)
    pop = max(pops, key=len)
    probe = []
    for cfg in pop:
        c = copy.deepcopy(dict(cfg))
        c.update(steps=updates, warmup_steps=min(int(c.get("warmup_steps", 0)), 50),
                 eval_interval=updates, checkpoint_interval=updates)
        probe.append(backend.from_dict(c))
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with tempfile.TemporaryDirectory(prefix="fb-measure-") as tmp:
            dirs = [pathlib.Path(tmp) / str(i) for i in range(len(probe))]
            summaries = backend.train()(probe, dirs, device=device, progress=False, log=lambda m: None)
    finally:
        torch.set_num_threads(old)
    timing = summaries[0].get("timing_s") or {}
    G = len(probe)
    train_s = float(timing.get("collect", 0.0)) + float(timing.get("update", 0.0))
    rate = G * updates / train_s if train_s > 0 else float(summaries[0].get("agent_updates_per_s") or 0)
    eval_s = float(timing.get("eval", 0.0)) / G  # one final evaluation per member
    todo = [r for r in requests if store.state(r.run_id).status == "missing"]
    updates_todo = sum(int(r.config["steps"]) for r in todo)
    evals = sum(-(-int(r.config["steps"]) // int(r.config.get("eval_interval", r.config["steps"]))) for r in todo)
    seconds = (updates_todo / rate + evals * eval_s) / max(1, workers) if rate > 0 else float("inf")
    out = {"measured_population": G, "measured_updates": updates, "device": device,
           "agent_updates_per_s": rate, "eval_s_per_member": eval_s, "workers": workers,
           "missing_runs": len(todo), "missing_agent_updates": updates_todo, "evaluations": evals,
           "estimated_seconds": seconds}
    log(f"measured here: {rate:.0f} agent-updates/s for a population of {G} (1 thread), "
        f"{eval_s:.2f} s per member evaluation")
    return out
