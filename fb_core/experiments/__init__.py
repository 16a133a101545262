"""Experiments: profiles (data), figure -> runs declarations, run ids, the run store and the
executors (local pool, Slurm through submitit).

Typical use::

    from fb_core.experiments import RunStore, profile_runs, sweep, status
    runs = profile_runs("reduced")              # every run the figures need, deduplicated
    sweep("reduced", executor=LocalExecutor(workers=1))
    status("reduced")                           # done / diverged / running / missing

A ``RunStore`` carries its folder and its backend (the trainer whose configurations name its
runs): every function that reads or fills a store takes the store alone (a folder or None is
read as ``RunStore.of(...)``, the default backend), e.g. a test's stand-in trainer::

    store = RunStore(tmp_path, backend=SYNTHETIC_BACKEND)
    sweep("reduced", store=store); runs_table(store, "reduced")
"""

from fb_core.experiments.backend import DEFAULT_BACKEND, SYNTHETIC_BACKEND, Backend, run_id
from fb_core.experiments.executors import InlineExecutor, LocalExecutor, SlurmExecutor, plan_populations
from fb_core.experiments.figures import FIGURES, Figure, RunRequest, figure_label, figure_runs, profile_runs
from fb_core.experiments.profiles import PROFILES, Profile, Study, get_profile
from fb_core.experiments.store import RunStore, default_runs_dir
from fb_core.experiments.sweep import ensure_runs, status, status_counts, sweep

__all__ = [
    "Backend",
    "DEFAULT_BACKEND",
    "SYNTHETIC_BACKEND",
    "run_id",
    "InlineExecutor",
    "LocalExecutor",
    "SlurmExecutor",
    "plan_populations",
    "FIGURES",
    "Figure",
    "RunRequest",
    "figure_label",
    "figure_runs",
    "profile_runs",
    "PROFILES",
    "Profile",
    "Study",
    "get_profile",
    "RunStore",
    "default_runs_dir",
    "ensure_runs",
    "status",
    "status_counts",
    "sweep",
]
