"""`status`, `sweep` and `claims`: the runs of a profile in the run store."""

from __future__ import annotations

import json
from pathlib import Path

from fb_core import validate
from fb_core.errors import UsageError

PROFILE_HELP = (
    "the budget: reduced (a sparse 2-core CPU budget, what CI trains), extended and long (the reduced "
    "sizes, more updates, seeds and points; long in slices) or full (the paper's settings; GPU or Slurm); "
    "`status --profile P` lists a profile's runs and what the missing ones cost"
)
RUNS_DIR_HELP = "the run store (default: $FB_RUNS_DIR, else runs/ at the repository root)"
WHERE_HELP = (
    "only the runs whose configuration field FIELD takes one of these values (repeatable, e.g. --where seed=0 "
    "--where k=1,10); their ids are the profile's own"
)
SET_HELP = (
    "write VALUE over field FIELD of every selected run (repeatable, e.g. --set steps=300): other runs, with "
    "their own ids (a smoke test of a cluster; status takes the same --where/--set to list them)"
)
#: A local sweep estimated to take longer than this on its device (three working days) says
#: so and needs --yes before it starts.
LONG_SWEEP_HOURS = 24.0


def _selection_parent():
    """The options that choose a profile's runs in a store, one parser shared by `status` and
    `sweep` (argparse parents), read by one function (``_common`` and ``_selection``): what
    `status --profile P --slice S --where F=V` lists is what the same `sweep` trains."""
    import argparse

    p = argparse.ArgumentParser(add_help=False)
    p.add_argument("--profile", required=True, help=PROFILE_HELP)
    p.add_argument("--only", nargs="+", metavar="FIGURE", help="only the runs of these figures (e.g. fig:coverage)")
    p.add_argument(
        "--slice",
        help="only the runs of this slice of a sliced profile (the long rung: long-1, ...; status --profile long "
        "lists them)",
    )
    p.add_argument("--where", action="append", metavar="FIELD=V1,V2", help=WHERE_HELP)
    p.add_argument("--set", action="append", metavar="FIELD=VALUE", help=SET_HELP)
    p.add_argument("--runs-dir", help=RUNS_DIR_HELP)
    return p


def register(sub) -> None:
    selecting = _selection_parent()
    s = sub.add_parser(
        "status",
        parents=[selecting],
        help="list the runs of a profile as done, diverged, running or missing (and, for "
        "runs a Slurm sweep submitted, pending, running, failed or done with the job id)",
    )
    s.add_argument("--json", action="store_true", help="one JSON object: profile, counts, runs")
    s.add_argument(
        "--measure",
        action="store_true",
        help="estimate the missing runs' cost on THIS machine: train the largest population the sweep "
        "would train for a few updates in scratch folders under each candidate plan (worker "
        "processes x threads x population size, the workers running at once) and name the fastest "
        "(about a minute per plan on 2 CPU cores)",
    )
    s.add_argument(
        "--workers",
        default="auto",
        help="with --measure: 'auto' (default: compare the candidate plans) or the worker processes "
        "to measure (one thread each)",
    )
    s.add_argument(
        "--device", default="cpu", help="the device of the estimate (and of --measure): cpu (default) or cuda"
    )
    s.set_defaults(func=status_cmd)

    w = sub.add_parser(
        "sweep",
        parents=[selecting],
        help="train every missing run of a profile's figures (resumes, never retrains a finished run)",
    )
    w.add_argument(
        "--executor", default="local", help="local (a pool of worker processes, default) or slurm (submitit job arrays)"
    )
    w.add_argument(
        "--workers",
        default="1",
        help="local: worker processes (default 1; 0 = in this process), or 'auto': measure the candidate "
        "plans first (as status --measure) and use the fastest (its workers, threads and population size)",
    )
    w.add_argument(
        "--threads",
        default=None,
        help="local: torch threads per worker (default: the cores split between the workers); a run's "
        "numbers do not depend on it",
    )
    w.add_argument("--device", default="cpu", help="cpu (default) or cuda")
    w.add_argument("--max-population", help="most runs trained as one batched population (default: the profile's)")
    w.add_argument("--slurm-partition", help="slurm: partition")
    w.add_argument("--slurm-time", default="720", help="slurm: time limit per job in minutes (default 720)")
    w.add_argument("--slurm-logs", help="slurm: folder for submitit scripts and logs (default RUNS_DIR/_slurm)")
    w.add_argument("--runs-per-job", default="64", help="slurm: runs packed into one job (default 64)")
    w.add_argument("--slurm-cpus", default="8", help="slurm: CPUs per job (default 8)")
    w.add_argument("--slurm-wait", action="store_true", help="slurm: wait for the jobs and report their outcomes")
    w.add_argument(
        "--slurm-cluster",
        default="slurm",
        help="slurm (default), or local / debug: run the same submitit path on this machine (testing)",
    )
    w.add_argument(
        "--yes",
        action="store_true",
        help=f"start even when the estimate on this device exceeds {LONG_SWEEP_HOURS:g} hours, or when "
        "this profile's rate on this device is unmeasured (no estimate)",
    )
    w.set_defaults(func=sweep_cmd)

    c = sub.add_parser(
        "claims",
        help="the verdict on each claim of the paper from the run store, or on claims "
        "4-13 from a results table (--results)",
    )
    c.add_argument(
        "--profile",
        help=PROFILE_HELP + "; required unless --results is given (then it sets the "
        "default slice; without it the paper's)",
    )
    c.add_argument("--runs-dir", help=RUNS_DIR_HELP)
    c.add_argument(
        "--slice",
        help="judge claims 4-16 on this slice of a sliced profile alone (the long rung: long-1, "
        "...): the parts whose groups the slice holds are decided, the others are 'not "
        "testable'; a partial reading, the rung's verdicts wait for every slice",
    )
    c.add_argument(
        "--json", action="store_true", help="a JSON list of {claim, verdict, reason, evidence, parts, budget}"
    )
    c.add_argument(
        "--export-results",
        metavar="FILE.csv",
        help="also write the store's per-run results table (one row per run) to FILE.csv",
    )
    c.add_argument(
        "--results",
        metavar="FILE.csv",
        help="judge claims 4-16 from this results table alone (no store, no training); required columns: "
        "env, obs, k, gamma, d, seed, steps; then any of the summary metrics (a claim whose metric "
        "has no values is 'not testable'); a 'claim' column (as --export-results writes) judges "
        "each claim on its own rows",
    )
    c.add_argument(
        "--write-golden",
        action="store_true",
        help="rewrite results/verdicts.json: the verdicts every committed bundle gets under today's rules "
        "(commit it with the rule change that moved them)",
    )
    c.add_argument(
        "--check-golden",
        action="store_true",
        help="compare results/verdicts.json with today's verdicts of the committed bundles; exit 1 if they differ",
    )
    c.set_defaults(func=claims_cmd)

    g = sub.add_parser(
        "design",
        help="design checks run before training (no network): each map's evaluation goals "
        "against the time limit's reach, and the random-action floor of every k "
        "(2,000 episodes, 95 %% Wilson intervals)",
    )
    g.add_argument(
        "--write",
        action="store_true",
        help="rewrite fb_core/experiments/data/design_checks.json (the floors the claims read)",
    )
    g.add_argument("--json", action="store_true", help="print the checks as one JSON object")
    g.set_defaults(func=design_cmd)


def design_cmd(args) -> int:
    import torch

    from fb_core.experiments.design import DESIGN_FILE, design_checks, image_point_checks, write_design_checks

    # one thread: the random walks are small batched tensors, and beside a training job the default
    # threads wait on each other (measured: under a minute at one thread, stalled for minutes at two);
    # the floors do not depend on it
    torch.set_num_threads(1)
    rec = write_design_checks() if args.write else design_checks()
    images = image_point_checks()  # claim 12's image points (issue 41): from the committed floors and pilots
    if args.json:
        print(json.dumps({**rec, "images": images}, indent=1, sort_keys=True))
        return 0
    for env, m in rec["maps"].items():
        r = m["reachability"]
        print(
            f"{env}: {100 * r['share_reachable']:.0f} % of the evaluation goals reachable (longest shortest path "
            f"{r['longest_path_units']:g} units, reach {r['reach_units']:g})"
        )
        for pt in m["points"]:
            fl = pt["random_floor"]
            print(
                f"  k={pt['k']:<3d} random floor {fl['success_rate']:.3f} [{fl['ci'][0]:.3f}, {fl['ci'][1]:.3f}] "
                f"({fl['episodes']} episodes): {pt['check']}"
            )
    print(f"image points of the long rung (claim 12; the go pilot {images['pilot']}):")
    for pt in images["points"]:
        print(
            f"  k={pt['k']:<3d} {pt['pixel_size']} x {pt['pixel_size']}, batch {pt['batch_size']}, "
            f"pad {pt['aug_pad']}, {pt['steps']:,} updates: {pt['check']} ({'; '.join(pt['reasons'])})"
        )
    if args.write:
        print(f"wrote {DESIGN_FILE}")
    return 0


def _common(args, *, writes: bool = False):
    """Profile, figures and run store of a command: a store to read may be missing (it reads as
    empty: every run missing), one the command `writes` (sweep) must be creatable and writable."""
    from fb_core.experiments import RunStore, default_runs_dir, figure_label, get_profile

    from fb_core.experiments.profiles import PROFILES

    profile = get_profile(validate.choice("profile", args.profile, PROFILES))
    only = [figure_label(n) for n in args.only] if getattr(args, "only", None) else None
    if args.runs_dir is not None:
        check = validate.writable_dir if writes else validate.readable_dir
        runs_dir = check("runs-dir", args.runs_dir)
    else:
        runs_dir = default_runs_dir()
        if writes:
            validate.writable_dir("runs-dir (default)", runs_dir)
    if getattr(args, "slice", None) is not None:
        from fb_core.experiments.slices import get_slice

        get_slice(profile, args.slice)  # a UsageError naming the profile's slices
    return profile, only, RunStore(runs_dir)


def _selection(args, profile, only):
    """--where / --set as a Selection (checked against the profile's runs: a --where that
    keeps nothing is a UsageError naming the values there are)."""
    from fb_core.experiments.selection import parse, train_config_fields
    from fb_core.experiments.sweep import _requests

    sel = parse(getattr(args, "where", None), getattr(args, "set", None), train_config_fields())
    if sel:
        from fb_core.experiments import DEFAULT_BACKEND

        _requests(profile, only, DEFAULT_BACKEND, getattr(args, "slice", None), sel)
    return sel


def _measure_workers(text):
    if str(text).strip().lower() == "auto":
        return "auto"
    return validate.positive_int("workers", text)


def status_cmd(args) -> int:
    from fb_core.experiments.report import status_json, status_lines, status_report

    profile, only, store = _common(args)
    selection = _selection(args, profile, only)
    workers = _measure_workers(args.workers)
    device = validate.choice("device", args.device, ("cpu", "cuda"))
    slice_name = getattr(args, "slice", None)
    log = (lambda m: None) if args.json else (lambda m: print(m, flush=True))
    rep = status_report(
        profile,
        store,
        only,
        slice_name=slice_name,
        selection=selection,
        device=device,
        measure=args.measure,
        workers=workers,
        log=log,
    )
    if args.json:
        print(json.dumps(status_json(rep, profile, store, slice_name), indent=1))
        return 0
    for line in status_lines(rep, profile, store, slice_name=slice_name, selection=selection, device=device):
        print(line)
    return 0


def sweep_cmd(args) -> int:
    from fb_core.experiments import sweep
    from fb_core.experiments.launch import SlurmOptions, check_cost, make_executor, measured_executor

    profile, only, store = _common(args, writes=True)
    selection = _selection(args, profile, only)
    kind = validate.choice("executor", args.executor, ("local", "slurm"))
    device = validate.choice("device", args.device, ("cpu", "cuda"))
    auto = str(args.workers).strip().lower() == "auto"
    workers = None if auto else validate.positive_int("workers", args.workers, minimum=0)
    threads = validate.positive_int("threads", args.threads) if args.threads is not None else None
    max_pop = validate.positive_int("max-population", args.max_population) if args.max_population is not None else None
    slurm = None
    if kind == "slurm":
        cluster = validate.choice("slurm-cluster", args.slurm_cluster, ("slurm", "local", "debug"))
        logs = validate.writable_dir("slurm-logs", args.slurm_logs) if args.slurm_logs else store.root / "_slurm"
        slurm = SlurmOptions(
            logs_dir=Path(logs),
            partition=args.slurm_partition,
            time_min=validate.positive_int("slurm-time", args.slurm_time),
            runs_per_job=validate.positive_int("runs-per-job", args.runs_per_job),
            cpus_per_task=validate.positive_int("slurm-cpus", args.slurm_cpus),
            cluster=cluster,
            wait=args.slurm_wait,
        )
    executor = make_executor(kind, device, workers, threads, slurm)
    log = lambda m: print(m, flush=True)  # noqa: E731
    if kind == "local":  # a local sweep says what it costs first (and refuses an unknown or huge one)
        todo, _, _ = check_cost(
            profile,
            store,
            only,
            slice_name=args.slice,
            selection=selection,
            device=device,
            max_population=max_pop,
            yes=args.yes,
            limit_hours=LONG_SWEEP_HOURS,
        )
        if auto:
            executor, max_pop = measured_executor(
                profile,
                store,
                device=device,
                threads=threads,
                max_population=max_pop,
                slice_name=args.slice,
                todo=todo,
                log=log,
            )
    report = sweep(
        profile,
        only,
        store,
        executor,
        max_population=max_pop,
        progress=True,
        log=log,
        slice_name=args.slice,
        selection=selection,
    )
    counts = report.counts()
    if report.missing and not report.outcomes:
        print(
            f"sweep {profile.name}: {report.missing} missing runs handed to the {kind} executor (not waited for)",
            flush=True,
        )
        return 0
    print(
        f"sweep {profile.name}: {report.planned} runs planned, {report.missing} were missing; "
        + (", ".join(f"{n} {w}" for w, n in counts.items()) or "nothing to do")
        + f" ({report.seconds:.0f} s)",
        flush=True,
    )
    return 1 if report.failed else 0


def _print_claims(rows) -> None:
    from fb_core.analysis.verdicts import RULES_VERSION, rules_hash

    print(f"rules version {RULES_VERSION} (hash {rules_hash()}); every interval 95 %, over seeds")
    for r in rows:
        reason = f" ({r.reason})" if r.reason else ""
        print(f"claim {r.claim:>2}: {r.verdict}{reason}\n          {r.evidence}")


def claims_cmd(args) -> int:
    from fb_core.analysis.claims import all_claims, judge_results, results_rows
    from fb_core.analysis.schema import verdicts_json
    from fb_core.analysis.tables import export_results, read_results
    from fb_core.experiments import get_profile

    if args.write_golden or args.check_golden:
        from fb_core.results.golden import GOLDEN, golden_differences, write_golden

        if args.write_golden:
            rec = write_golden()
            print(
                f"wrote {GOLDEN.name}: rules version {rec['rules_version']}, hash {rec['rules_hash']}, "
                f"{len(rec['bundles'])} bundle(s)"
            )
            return 0
        diffs = golden_differences()
        for d in diffs:
            print(d)
        print(f"{GOLDEN.name}: " + ("up to date" if not diffs else f"{len(diffs)} difference(s)"))
        return 1 if diffs else 0
    if args.results:
        if args.export_results:
            raise UsageError(
                "invalid option --export-results: it exports a store's table; with --results the table is given"
            )
        if args.slice:
            raise UsageError("invalid option --slice: it cuts a store's table; with --results the table is given")
        from fb_core.experiments.profiles import PROFILES

        profile = get_profile(validate.choice("profile", args.profile, PROFILES)) if args.profile else None
        rows = judge_results(read_results(args.results), profile, name=Path(args.results).name)
    else:
        if not args.profile:
            raise UsageError("missing --profile: choose 'reduced', 'extended' or 'full' (or give --results FILE.csv)")
        profile, _, store = _common(args)
        out = validate.writable_file("export-results", args.export_results) if args.export_results else None
        if args.slice is not None:
            from fb_core.analysis.claims import slice_claims
            from fb_core.experiments.slices import slice_runs

            runs = slice_runs(profile, args.slice)
            done = sum(store.is_complete(r.run_id) for r in runs)
            if not args.json:
                print(
                    f"slice {args.slice} of {profile.name}, judged on its own runs ({done} of {len(runs)} complete "
                    f"in {store.root}): a partial reading; the {profile.name} rung's verdicts wait for every slice"
                )
            rows = slice_claims(store, profile, args.slice)
        else:
            rows = all_claims(store, profile)
        if out is not None:
            try:
                out.parent.mkdir(parents=True, exist_ok=True)
                n = export_results(results_rows(store, profile), out)
            except OSError as exc:
                raise UsageError(f"invalid export-results {str(out)!r}: cannot be written ({exc.strerror})") from None
            print(f"wrote {n} runs to {out}", file=__import__("sys").stderr)
    if args.json:
        print(json.dumps(verdicts_json(rows), indent=1))
        return 0
    _print_claims(rows)
    return 0
