"""Tidy tables from the run store: one row per run (``runs_table``) or one row per run and
evaluation step (``curves_table``). Only complete runs (a valid completion marker) are read.

Columns of ``runs_table``: run_id, status (done | diverged), studies, figures, the point
(env, obs, k, gamma, d, seed, steps), effective_discount = gamma ** (1 / k) and
effective_horizon = 1 / (1 - gamma ** (1 / k)) in base environment steps, then every number
of the trainer's summary.json (success_rate, random_success_rate, episodic_return, coverage,
diverged, diverged_step, bellman_error, normalized_bellman_error, stable_rank,
spectral_entropy, mean_abs_q, ...).

A notebook gets the table of a figure with::

    rows = figure_table("fig:abtations_k_vs_z_vs_gamma", profile)            # trains nothing
    rows = figure_table("fig:abtations_k_vs_z_vs_gamma", profile, train_missing=True)
    agg = aggregate(select(rows, gamma=0.95, d=50), by=["k"], value="episodic_return")
"""

from __future__ import annotations

from typing import Sequence

from fb_core.experiments.backend import DEFAULT_BACKEND, Backend
from fb_core.experiments.figures import figure_label, profile_runs
from fb_core.experiments.profiles import get_profile
from fb_core.experiments.store import RunStore

POINT = ("env", "obs", "k", "gamma", "d", "seed", "steps")


def _store(store) -> RunStore:
    return store if isinstance(store, RunStore) else RunStore(store)


def effective_discount(gamma: float, k: int) -> float:
    return float(gamma) ** (1.0 / int(k))


def effective_horizon(gamma: float, k: int) -> float:
    """1 / (1 - gamma ** (1 / k)): the k-repeat MDP's horizon in base environment steps."""
    return 1.0 / (1.0 - effective_discount(gamma, k))


def _requests(profile, figures, backend):
    return profile_runs(profile, [figure_label(f) for f in figures] if figures else None, backend)


def runs_table(store=None, profile="reduced", figures: Sequence[str] | None = None,
               studies: Sequence[str] | None = None, backend: Backend = DEFAULT_BACKEND) -> list[dict]:
    """One row per complete run of the profile (of `figures`, of `studies`)."""
    store = _store(store)
    rows = []
    for req in _requests(profile, figures, backend):
        if studies and not set(studies) & set(req.studies):
            continue
        state = store.state(req.run_id)
        if state.status not in ("done", "diverged"):
            continue
        c = req.config
        row = {"run_id": req.run_id, "status": state.status, "studies": list(req.studies),
               "figures": list(req.figures), **{k: c[k] for k in POINT},
               "effective_discount": effective_discount(c["gamma"], c["k"]),
               "effective_horizon": effective_horizon(c["gamma"], c["k"])}
        for key, value in store.summary(req.run_id).items():
            row.setdefault(key, value)
        rows.append(row)
    return rows


def curves_table(store=None, profile="reduced", figures: Sequence[str] | None = None,
                 studies: Sequence[str] | None = None, backend: Backend = DEFAULT_BACKEND) -> list[dict]:
    """One row per complete run and logged step: the point columns, then the metric row."""
    store = _store(store)
    out = []
    for run in runs_table(store, profile, figures, studies, backend):
        for m in store.metrics(run["run_id"]):
            out.append({"run_id": run["run_id"], **{k: run[k] for k in POINT}, **m})
    return out


def missing_runs(store=None, profile="reduced", figures: Sequence[str] | None = None,
                 backend: Backend = DEFAULT_BACKEND) -> list[str]:
    store = _store(store)
    return [r.run_id for r in _requests(profile, figures, backend)
            if store.state(r.run_id).status not in ("done", "diverged")]


def figure_table(label: str, profile="reduced", store=None, *, train_missing: bool = False,
                 device: str = "cpu", backend: Backend = DEFAULT_BACKEND) -> list[dict]:
    """The runs table of one figure. With train_missing=True, first trains (in this process,
    through the sweep, no progress bars) whatever the figure needs and the store lacks."""
    label = figure_label(label)
    get_profile(profile)
    if train_missing:
        from fb_core.experiments.sweep import ensure_runs

        ensure_runs(profile, [label], store, backend, device)
    return runs_table(store, profile, [label], backend=backend)


def free_cell_centres(env: str):
    """(x, y) centres of a maze's free cells, (n_free, 2): cell (i, j) at x = 4 j - 4, y = 4 i - 4."""
    import numpy as np

    from fb_core.maps import free_cells

    ij = free_cells(env)
    return np.stack([4.0 * ij[:, 1] - 4.0, 4.0 * ij[:, 0] - 4.0], axis=1)


def replay_positions(store, rid: str, name: str = "replay.pt"):
    """The (x, y) positions of a complete run's replay subsample (``next_obs``, first two
    columns), (N, 2) numpy; loaded with ``torch.load(weights_only=True)``."""
    import torch

    store = _store(store)
    data = torch.load(store.artifact(rid, name), weights_only=True, map_location="cpu")
    xy = data["next_obs"] if "next_obs" in data else data["obs"]
    return xy[:, :2].double().numpy()


def coverage_data(store=None, profile="reduced", backend: Backend = DEFAULT_BACKEND):
    """The fig:coverage table, each run's visited positions and the maze's free cells:
    (rows, {run_id: (N, 2)}, {env: (n_free, 2)})."""
    rows = runs_table(store, profile, ["fig:coverage"], backend=backend)
    positions = {}
    for r in rows:
        try:
            positions[r["run_id"]] = replay_positions(store, r["run_id"])
        except (FileNotFoundError, KeyError):
            pass
    cells = {env: free_cell_centres(env) for env in {r["env"] for r in rows}}
    return rows, positions, cells


def page_header(label: str, profile="reduced", store=None, backend: Backend = DEFAULT_BACKEND) -> str:
    """The lines every figure page prints: the profile and its budget, the figure's runs and
    their status in the store."""
    from collections import Counter

    from fb_core.experiments.figures import FIGURES

    prof = get_profile(profile)
    store = _store(store)
    label = figure_label(label)
    reqs = profile_runs(prof, [label], backend)
    counts = Counter(store.state(r.run_id).status for r in reqs)
    seeds = sorted({r.config["seed"] for r in reqs})
    steps = sorted({r.config["steps"] for r in reqs})
    return "\n".join([
        f"profile: {prof.description}",
        f"budget: {prof.budget}",
        f"{label} ({FIGURES[label].title}): {len(reqs)} runs, seeds {seeds}, {'/'.join(map(str, steps))} "
        f"gradient steps; " + ", ".join(f"{counts.get(s, 0)} {s}" for s in ("done", "diverged", "running", "missing")),
    ])  # no path of the store: the book must not show the build machine's folders
