"""What `sweep` does before it trains: build the executor a user asked for, and refuse a local
sweep whose estimated cost is unknown or beyond a limit unless the user says yes. The command
(fb_core/commands/experiments.py) parses and checks its arguments, then calls these; every
refusal is a UsageError naming the bad value and the way out (exit code 2, nothing written)."""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from fb_core.errors import UsageError


@dataclass(frozen=True)
class SlurmOptions:
    """A Slurm sweep's settings (`sweep --executor slurm`)."""

    logs_dir: Path  # submitit's scripts and logs
    partition: str | None = None  # the partition; None: the cluster's default
    time_min: int = 720  # time limit per job, minutes
    runs_per_job: int = 64  # runs packed into one job
    cpus_per_task: int = 8  # CPUs per job
    cluster: str = "slurm"  # 'slurm', or 'local' / 'debug': submitit's same path on this machine (testing)
    wait: bool = False  # wait for the jobs and report their outcomes


def make_executor(
    kind: str, device: str, workers: int | None = 1, threads: int | None = None, slurm: SlurmOptions | None = None
):
    """The executor of a sweep: kind 'local' with `workers` processes (0: in this process; None:
    chosen later by measurement, see `measured_executor`) of `threads` torch threads each, or
    'slurm' with `slurm`'s options. Returns None for workers None."""
    from fb_core.experiments import InlineExecutor, LocalExecutor, SlurmExecutor

    if kind == "local":
        if device == "cuda":
            import torch

            if not torch.cuda.is_available():
                raise UsageError("invalid device 'cuda': no CUDA device is available here; choose 'cpu'")
        if workers is None:
            return None
        if workers == 0:
            return InlineExecutor(device=device)
        return LocalExecutor(workers=workers, device=device, threads=threads)
    if slurm is None:
        raise ValueError("make_executor('slurm') needs its SlurmOptions")
    if slurm.cluster == "slurm" and shutil.which("sbatch") is None:
        raise UsageError(
            "invalid executor 'slurm': no sbatch on this machine; run it on a Slurm "
            "login node, or use --slurm-cluster local to test the path here"
        )
    return SlurmExecutor(
        logs_dir=Path(slurm.logs_dir),
        partition=slurm.partition,
        time_min=slurm.time_min,
        runs_per_job=slurm.runs_per_job,
        cpus_per_task=slurm.cpus_per_task,
        device=device,
        cluster=None if slurm.cluster == "slurm" else slurm.cluster,
        wait=slurm.wait,
    )


def check_cost(
    profile,
    store,
    only=None,
    *,
    slice_name=None,
    selection=None,
    device: str = "cpu",
    max_population: int | None = None,
    yes: bool = False,
    limit_hours: float = 24.0,
) -> tuple:
    """The missing runs' cost of a local sweep, (agent-updates, rate or None, hours or None);
    a UsageError when the rate on `device` is unmeasured or the estimate exceeds `limit_hours`,
    unless `yes`."""
    from fb_core.experiments.report import duration, missing_cost, rate_words

    todo, rate, hours = missing_cost(
        profile, store, only, slice_name=slice_name, selection=selection, device=device, max_population=max_population
    )
    if yes:
        return todo, rate, hours
    if rate is None and todo:
        raise UsageError(
            f"sweep {profile.name} on {device}: {todo:.3g} missing agent-updates and no estimate (this "
            f"profile's rate on {device} is unmeasured; status --profile {profile.name} --device "
            f"{device} --measure measures it); add --yes to start it anyway"
        )
    if rate is not None and hours > limit_hours:
        raise UsageError(
            f"sweep {profile.name} on {device}: {todo:.3g} missing agent-updates, about "
            f"{duration(hours * 3600)} at {rate_words(rate)}, more than {limit_hours:g} "
            "hours; add --yes to start it anyway, or see docs/running-at-scale.md"
        )
    return todo, rate, hours


def measured_executor(
    profile,
    store,
    *,
    device: str = "cpu",
    threads: int | None = None,
    max_population: int | None = None,
    slice_name=None,
    todo: float = 1.0,
    log: Callable = print,
) -> tuple:
    """`--workers auto`: measure the candidate plans on this machine (as `status --measure`)
    and return (the fastest plan's LocalExecutor, its population size unless `max_population`
    is given). With nothing to train, one worker and nothing measured."""
    from fb_core.experiments import LocalExecutor
    from fb_core.experiments.report import duration
    from fb_core.experiments.sweep import measure_plans

    if not todo:
        return LocalExecutor(workers=1, device=device, threads=threads), max_population
    m = measure_plans(profile, store, device=device, log=log, slice_name=slice_name)
    plan = m["best"]["plan"]
    log(
        f"sweep {profile.name}: the fastest plan measured here is {plan.describe()} "
        f"({m['best']['agent_updates_per_s']:.0f} agent-updates/s in all, about "
        f"{duration(m['estimate']['estimated_seconds'])})"
    )
    return (
        LocalExecutor(workers=plan.workers, device=device, threads=threads or plan.threads),
        max_population or plan.max_population,
    )
