"""Slices: a long rung of the budget ladder trained and committed piece by piece.

A profile may list ``slices`` (``Slice``): named lists of whole runs, each small enough to
train in one sitting (about 2 hours on 2 CPU cores) and committed as its own results bundle,
``results/SLICE.tar.gz``. A run belongs to the first slice whose ``match`` it satisfies (every
listed config field takes one of the listed values); every run of the profile belongs to
exactly one slice (``check_slices``, a test). The rung is complete once every slice's runs
are in the store; a figure page leads with it once the slices holding that figure's runs are
(fb_core.analysis.rungs), and the claims page reads each committed slice;
``slice_status`` says which slices are committed,
which are in the store and what the missing ones cost.

A profile without slices is one bundle, ``results/PROFILE.tar.gz``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Mapping

from fb_core.errors import UsageError
from fb_core.experiments.figures import RunRequest, profile_runs
from fb_core.experiments.profiles import Slice, get_profile  # noqa: F401 (Slice: the data, defined with the profiles)

REPO_ROOT = Path(__file__).resolve().parents[2]
SHIPPED_DIR = REPO_ROOT / "results"


def _matches(config: dict, match: Mapping) -> bool:
    for key, values in match.items():
        v = config.get(key)
        if not any(
            (isinstance(x, float) or isinstance(v, float))
            and v is not None
            and math.isclose(float(v), float(x))
            or v == x
            for x in values
        ):
            return False
    return True


def slice_of(profile, req: RunRequest) -> str | None:
    """The name of the slice run `req` belongs to (None: the profile has no slices)."""
    prof = get_profile(profile)
    for s in getattr(prof, "slices", ()):
        if _matches(req.config, s.match):
            return s.name
    return None


def slice_names(profile) -> list[str]:
    return [s.name for s in getattr(get_profile(profile), "slices", ())]


def get_slice(profile, name: str) -> Slice:
    """The profile's slice `name`; UsageError naming the valid ones otherwise."""
    prof = get_profile(profile)
    names = slice_names(prof)
    if not names:
        raise UsageError(f"invalid slice {name!r}: profile {prof.name!r} has no slices")
    for s in prof.slices:
        if s.name == name:
            return s
    raise UsageError(f"invalid slice {name!r}: profile {prof.name!r} has the slices {', '.join(names)}")


def slice_runs(profile, name: str, backend=None) -> list[RunRequest]:
    """The runs of one slice."""
    from fb_core.experiments.backend import DEFAULT_BACKEND

    get_slice(profile, name)
    return [r for r in profile_runs(profile, backend=backend or DEFAULT_BACKEND) if slice_of(profile, r) == name]


def select(profile, requests, name: str | None) -> list[RunRequest]:
    """The requests of slice `name` (all of them when name is None); UsageError naming the
    profile's slices when `name` is not one of them."""
    if name is None:
        return list(requests)
    get_slice(profile, name)
    return [r for r in requests if slice_of(profile, r) == name]


def check_slices(profile) -> list[str]:
    """The problems of a profile's slices: runs in no slice, empty slices (empty: none)."""
    prof = get_profile(profile)
    if not getattr(prof, "slices", ()):
        return []
    problems, counts = [], {s.name: 0 for s in prof.slices}
    for r in profile_runs(prof):
        name = slice_of(prof, r)
        if name is None:
            problems.append(
                f"run {r.run_id} ({r.config['env']}, k {r.config['k']}, d {r.config['d']}, gamma "
                f"{r.config['gamma']}, seed {r.config['seed']}) is in no slice"
            )
        else:
            counts[name] += 1
    problems += [f"slice {n} has no runs" for n, c in counts.items() if c == 0]
    return problems


def bundle_path(name: str, root: Path = SHIPPED_DIR) -> Path:
    """Where a profile's or slice's committed bundle lives: results/NAME.tar.gz."""
    return root / f"{name}.tar.gz"


def shipped_bundles(profile, root: Path = SHIPPED_DIR) -> list[Path]:
    """The committed bundles of a profile: one per slice that is committed, or the profile's own."""
    prof = get_profile(profile)
    names = slice_names(prof) or [prof.name]
    return [p for p in (bundle_path(n, root) for n in names) if p.is_file()]


def slice_status(profile, store, rate=None, root: Path = SHIPPED_DIR) -> list[dict]:
    """One row per slice: name, runs, done (complete in the store), committed (its bundle is
    in results/), agent-updates, and the estimated wall hours on the CPU at `rate` (a
    profiles.Throughput, or a bare agent-updates/s of one worker; None: not estimated; a
    slice's own measured rate, ``Slice.throughput``, wins over `rate`). The hours are the
    critical path of the slice's populations over the rate's workers
    (executors.wall_seconds): a slice of few, long runs costs its longest population."""
    from fb_core.experiments.store import RunStore
    from fb_core.experiments.executors import wall_seconds

    store = RunStore.of(store)
    prof = get_profile(profile)
    out = []
    for s in getattr(prof, "slices", ()):
        runs = slice_runs(prof, s.name)
        states = [store.state(r.run_id).status for r in runs]
        done = sum(st in ("done", "diverged") for st in states)
        updates = sum(int(r.config["steps"]) for r in runs)
        own = getattr(s, "throughput", None) or rate
        per_s = getattr(own, "agent_updates_per_s", own)
        workers = getattr(own, "workers", 1)

        def hours(reqs):
            if not per_s:
                return None
            return wall_seconds([r.config for r in reqs], per_s, workers, prof.max_population) / 3600

        out.append(
            {
                "slice": s.name,
                "runs": len(runs),
                "done": done,
                "committed": bundle_path(s.name, root).is_file(),
                "agent_updates": updates,
                "hours": hours(runs),
                "missing_hours": hours([r for r, st in zip(runs, states) if st == "missing"]),
                "rate_measured": s.throughput.measured if getattr(s, "throughput", None) else None,
                "why": s.why,
            }
        )
    return out
