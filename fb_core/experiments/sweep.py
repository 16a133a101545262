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
