"""What `status` reports, computed: a profile's (or slice's, or selection's) runs with their
state, the counts, the cost estimate of the missing runs from the profile's measured rate (or,
with measure=True, from plans measured on this machine), the slices and the width check. The
CLI's handler only prints it (fb_core.commands.experiments.status_cmd)."""

from __future__ import annotations

from fb_core.errors import UsageError


def status_report(profile, store, only=None, *, slice_name=None, selection=None, device: str = "cpu",
                  measure: bool = False, workers=1, log=print) -> dict:
    """{profile, runs, counts, rate, estimate, slices, width}: `runs` one row per run
    (fb_core.experiments.status), `rate` the Throughput the estimate assumes (None: unmeasured
    on this device), `estimate` {missing_agent_updates, device, assumed_agent_updates_per_s,
    rate_measured, estimated_seconds, [estimate_by_slice], [measured]}, `slices`
    (slices.slice_status; [] for a profile without slices), `width` (figures.width_check of
    the listed runs). measure=True measures the candidate plans (`workers`: 'auto' or a
    number of workers) before estimating; UsageError for device 'cuda' without one."""
    from fb_core.experiments import DEFAULT_BACKEND, get_profile, status, status_counts
    from fb_core.experiments.figures import width_check
    from fb_core.experiments.slices import get_slice, slice_status
    from fb_core.experiments.sweep import Plan, _requests, measure_plans, missing_wall_seconds

    profile = get_profile(profile)
    if measure and device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise UsageError("invalid device 'cuda': no CUDA device is available here; choose 'cpu'")
    rows = status(profile, store, only, slice_name=slice_name, selection=selection)
    counts = status_counts(rows)
    todo = sum(r["steps"] for r in rows if r["status"] in ("missing", "failed"))
    rate = profile.throughput(device)
    if slice_name is not None:
        rate = get_slice(profile, slice_name).throughput or rate
    estimate = {"missing_agent_updates": todo, "device": device,
                "assumed_agent_updates_per_s": rate.agent_updates_per_s if rate else None,
                "rate_measured": rate.measured if rate else None,
                "estimated_seconds": missing_wall_seconds(profile, store, rate, only, slice_name,
                                                          selection=selection) if rate else None}
    if measure and todo:
        plans = None if workers == "auto" else [Plan(workers, 1, profile.max_population)]
        m = measure_plans(profile, store, device=device, plans=plans, log=log, slice_name=slice_name)
        estimate["measured"] = {
            "plans": [{**{k: v for k, v in x.items() if k != "plan"}, "workers": x["plan"].workers,
                       "threads": x["plan"].threads, "max_population": x["plan"].max_population} for x in m["plans"]],
            "best": {"workers": m["best"]["plan"].workers, "threads": m["best"]["plan"].threads,
                     "max_population": m["best"]["plan"].max_population,
                     "agent_updates_per_s": m["best"]["agent_updates_per_s"]},
            **m["estimate"]}
    slices = slice_status(profile, store, rate if rate and device == "cpu" else None) if profile.slices else []
    if slices and slice_name is None and rate and device == "cpu" and all(sl["missing_hours"] is not None for sl in slices):
        estimate["estimated_seconds"] = 3600 * sum(sl["missing_hours"] for sl in slices)  # each slice at its rate
        estimate["estimate_by_slice"] = True
    width = width_check(_requests(profile, only, DEFAULT_BACKEND, slice_name, selection))  # the rows' runs
    return {"profile": profile, "runs": rows, "counts": counts, "rate": rate, "estimate": estimate,
            "slices": slices, "width": width}


def missing_cost(profile, store, only=None, *, slice_name=None, selection=None, device: str = "cpu",
                 max_population=None) -> tuple:
    """(missing agent-updates, the Throughput assumed (the slice's own where it has one; None:
    unmeasured on this device), the estimated hours on the critical path or None): what a
    local sweep checks before it starts."""
    from fb_core.experiments import get_profile, status
    from fb_core.experiments.slices import get_slice
    from fb_core.experiments.sweep import missing_wall_seconds

    profile = get_profile(profile)
    todo = sum(r["steps"] for r in status(profile, store, only, slice_name=slice_name, selection=selection)
               if r["status"] in ("missing", "failed"))
    rate = profile.throughput(device)
    if slice_name is not None:
        rate = get_slice(profile, slice_name).throughput or rate
    hours = (missing_wall_seconds(profile, store, rate, only, slice_name, max_population, selection=selection) / 3600.0
             if rate is not None else None)
    return todo, rate, hours
