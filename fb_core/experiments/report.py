"""What `status` reports, computed: a profile's (or slice's, or selection's) runs with their
state, the counts, the cost estimate of the missing runs from the profile's measured rate (or,
with measure=True, from plans measured on this machine), the slices and the width check. The
CLI's handler only prints it (fb_core.commands.experiments.status_cmd)."""

from __future__ import annotations

from fb_core.errors import UsageError


def status_report(
    profile,
    store,
    only=None,
    *,
    slice_name=None,
    selection=None,
    device: str = "cpu",
    measure: bool = False,
    workers=1,
    log=print,
) -> dict:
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
    estimate = {
        "missing_agent_updates": todo,
        "device": device,
        "assumed_agent_updates_per_s": rate.agent_updates_per_s if rate else None,
        "rate_measured": rate.measured if rate else None,
        "estimated_seconds": missing_wall_seconds(profile, store, rate, only, slice_name, selection=selection)
        if rate
        else None,
    }
    if measure and todo:
        plans = None if workers == "auto" else [Plan(workers, 1, profile.max_population)]
        m = measure_plans(profile, store, device=device, plans=plans, log=log, slice_name=slice_name)
        estimate["measured"] = {
            "plans": [
                {
                    **{k: v for k, v in x.items() if k != "plan"},
                    "workers": x["plan"].workers,
                    "threads": x["plan"].threads,
                    "max_population": x["plan"].max_population,
                }
                for x in m["plans"]
            ],
            "best": {
                "workers": m["best"]["plan"].workers,
                "threads": m["best"]["plan"].threads,
                "max_population": m["best"]["plan"].max_population,
                "agent_updates_per_s": m["best"]["agent_updates_per_s"],
            },
            **m["estimate"],
        }
    slices = slice_status(profile, store, rate if rate and device == "cpu" else None) if profile.slices else []
    if (
        slices
        and slice_name is None
        and rate
        and device == "cpu"
        and all(sl["missing_hours"] is not None for sl in slices)
    ):
        estimate["estimated_seconds"] = 3600 * sum(sl["missing_hours"] for sl in slices)  # each slice at its rate
        estimate["estimate_by_slice"] = True
    width = width_check(_requests(profile, only, DEFAULT_BACKEND, slice_name, selection))  # the rows' runs
    return {
        "profile": profile,
        "runs": rows,
        "counts": counts,
        "rate": rate,
        "estimate": estimate,
        "slices": slices,
        "width": width,
    }


def missing_cost(
    profile, store, only=None, *, slice_name=None, selection=None, device: str = "cpu", max_population=None
) -> tuple:
    """(missing agent-updates, the Throughput assumed (the slice's own where it has one; None:
    unmeasured on this device), the estimated hours on the critical path or None): what a
    local sweep checks before it starts."""
    from fb_core.experiments import get_profile, status
    from fb_core.experiments.slices import get_slice
    from fb_core.experiments.sweep import missing_wall_seconds

    profile = get_profile(profile)
    todo = sum(
        r["steps"]
        for r in status(profile, store, only, slice_name=slice_name, selection=selection)
        if r["status"] in ("missing", "failed")
    )
    rate = profile.throughput(device)
    if slice_name is not None:
        rate = get_slice(profile, slice_name).throughput or rate
    hours = (
        missing_wall_seconds(profile, store, rate, only, slice_name, max_population, selection=selection) / 3600.0
        if rate is not None
        else None
    )
    return todo, rate, hours


def duration(seconds: float) -> str:
    """'42 min', '3.5 hours' or '120 hours (5.0 days)'."""
    minutes = seconds / 60.0
    if minutes < 120:
        return f"{minutes:.0f} min"
    hours = minutes / 60.0
    return f"{hours:,.0f} hours ({hours / 24:,.1f} days)" if hours >= 48 else f"{hours:.1f} hours"


def rate_words(rate) -> str:
    """A measured rate as the commands print it."""
    return f"{rate.agent_updates_per_s:g} agent-updates/s (measured: {rate.measured})"


def status_json(rep: dict, profile, store, slice_name=None) -> dict:
    """`status --json`: the report as one JSON object."""
    width = rep["width"]
    return {
        "profile": profile.name,
        "slice": slice_name,
        "runs_dir": str(store.root),
        "counts": rep["counts"],
        "estimate": rep["estimate"],
        "slices": rep["slices"],
        "runs": rep["runs"],
        "width": {"above": width["above"], "largest_d_width": width["largest"]},
    }


def _path_words(t) -> str:
    """How a wall-time estimate is made from a measured rate."""
    return (
        f"the critical path: each population at its worker's share of the rate, {t.workers} worker(s), the "
        "longest worker's total"
    )


def status_lines(rep: dict, profile, store, *, slice_name=None, selection=None, device: str = "cpu") -> list[str]:
    """`status`'s text: the runs, their counts, the width check, the slices with their costs and
    the estimate of the missing runs (``status_report``'s `rep`)."""
    from fb_core.experiments.figures import width_line

    out = []
    rows, counts, estimate, slices, width = (rep[k] for k in ("runs", "counts", "estimate", "slices", "width"))
    rate, todo = rep["rate"], estimate["missing_agent_updates"]
    out.append(
        f"profile {profile.name}"
        + (f", slice {slice_name}" if slice_name else "")
        + (f", {selection.describe()}" if selection else "")
        + f": {len(rows)} runs in {store.root}"
    )
    jobs = any(r["job_id"] for r in rows)
    out.append(
        f"{'run id':16}  {'status':8}  "
        + (f"{'job':10}  " if jobs else "")
        + f"{'env':10} {'obs':6} {'k':>3} {'gamma':>6} {'d':>4} {'seed':>4} {'steps':>8}  detail"
    )
    for r in rows:
        out.append(
            f"{r['run_id']:16}  {r['status']:8}  "
            + (f"{r['job_id'] or '-':10}  " if jobs else "")
            + f"{r['env']:10} {r['obs']:6} {r['k']:>3} {r['gamma']:>6} "
            f"{r['d']:>4} {r['seed']:>4} {r['steps']:>8}  {r['detail']}"
        )
    out.append(", ".join(f"{n} {s}" for s, n in counts.items() if n or s in ("done", "diverged", "running", "missing")))
    out.append(width_line(width))
    if slices:
        out.append(
            f"slices of {profile.name} (each its own bundle, results/SLICE.tar.gz; a figure page leads with the "
            "rung once the slices of its runs are in the store, the claims page reads each slice):"
        )
        out.append(
            f"  {'slice':8} {'runs':>4} {'in store':>8}  {'committed':9} {'agent-updates':>13}  "
            f"{'cost (cpu)':>12}  holds"
        )
        for sl in slices:
            cost = duration(sl["hours"] * 3600) if sl["hours"] is not None else "unmeasured"
            out.append(
                f"  {sl['slice']:8} {sl['runs']:>4} {sl['done']:>8}  {'yes' if sl['committed'] else 'no':9} "
                f"{sl['agent_updates']:>13.3g}  {cost:>12}  {sl['why']}"
            )
        if rate and device == "cpu":
            out.append(f"  cost at {rate_words(rate)}; {_path_words(rate)}")
        own = {}
        for sl in slices:
            if sl["rate_measured"]:
                own.setdefault(sl["rate_measured"], []).append(sl["slice"])
        for text, names in own.items():
            out.append(f"  {', '.join(names)} at a slice's measured rate ({text})")
    if todo and rate:
        how = "the sum of the slices' costs above" if estimate.get("estimate_by_slice") else rate_words(rate)
        out.append(
            f"missing: {todo:.3g} agent-updates, about {duration(estimate['estimated_seconds'])} on {device} at "
            f"{how}; --measure measures this machine"
        )
    elif todo:
        out.append(
            f"missing: {todo:.3g} agent-updates; no estimate on {device}: this profile's rate there is "
            "unmeasured (--measure measures this machine)"
        )
    if "measured" in estimate:
        m, b = estimate["measured"], estimate["measured"]["best"]
        out.append(
            f"fastest plan measured here ({device}): {b['workers']} worker(s) x {b['threads']} thread(s), "
            f"populations of at most {b['max_population']}: {b['agent_updates_per_s']:.0f} agent-updates/s in "
            f"all, about {duration(m['estimated_seconds'])} for the missing runs: python cli.py sweep --profile "
            f"{profile.name} --workers {b['workers']} --threads {b['threads']} --max-population "
            f"{b['max_population']}"
        )
    return out
