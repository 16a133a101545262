"""`results export` and `results import`: results bundles (fb_core/results/bundle.py), so
that a book can be built from runs trained elsewhere, without training."""

from __future__ import annotations

import json
from pathlib import Path

from fb_core import validate
from fb_core.errors import UsageError

RUNS_DIR_HELP = "the run store (default: $FB_RUNS_DIR, else runs/ at the repository root)"


def register(sub) -> None:
    r = sub.add_parser(
        "results",
        help="results bundles: export a profile's finished runs to one file, import one into a store, "
        "verify one by retraining its runs",
        description="'results export --profile P FILE' packs what the book reads of the profile's finished runs "
        "(configs, summaries, metrics, the model weights and replay subsamples that figures load; no resumable "
        "checkpoints) with checksums, the code's git commit and the environment lock's hash. 'results import FILE' "
        "checks a bundle whole and adds its runs to a store; runs whose config no longer hashes to their id under "
        "today's code are reported as stale and not imported. 'results verify FILE' retrains runs of a bundle "
        "into a scratch store and checks that they equal it bit for bit (exit 0), or names the first differing "
        "field (exit 1).",
    )
    verbs = r.add_subparsers(dest="verb", required=True, metavar="VERB", parser_class=type(r))
    e = verbs.add_parser("export", help="pack a profile's finished runs into FILE (a .tar.gz)")
    e.add_argument("file", metavar="FILE", help="the bundle to write (e.g. results/extended.tar.gz)")
    e.add_argument("--profile", required=True, help="the profile whose runs are packed (see `cli.py status --help`)")
    e.add_argument("--runs-dir", help=RUNS_DIR_HELP)
    e.add_argument(
        "--slice",
        help="only the runs of this slice of a sliced profile (`cli.py status --profile long` "
        "lists them); its bundle is results/SLICE.tar.gz",
    )
    e.add_argument("--allow-missing", action="store_true", help="pack the complete runs even if some are missing")
    e.add_argument("--json", action="store_true", help="one JSON object: file, runs, missing, bytes")
    e.set_defaults(func=export_cmd)
    i = verbs.add_parser("import", help="check the bundle FILE and add its current runs to the store")
    i.add_argument("file", metavar="FILE", help="a bundle written by `results export`")
    i.add_argument("--runs-dir", help=RUNS_DIR_HELP)
    i.add_argument("--json", action="store_true", help="one JSON object: imported, present, stale, provenance")
    i.set_defaults(func=import_cmd)
    v = verbs.add_parser(
        "verify",
        help="retrain runs of the bundle FILE and compare every recorded number with it",
        description="Retrain runs of a results bundle with their recorded configurations into a scratch store (a "
        "temporary folder, removed after) and compare every recorded number with the bundle's: config, summary, "
        "every metrics row, spectrum, and the tensors of the weights and replay files where the bundle has them; "
        "only timings and the training plan are not compared (fb_core.results.verify.IGNORED_FIELDS). Prints each "
        "run's outcome (equal, or the first differing field with the bundle's and the retrained value) and a final "
        "line; exit 0 when every run is equal, 1 on a difference, 2 on bad input. Without --sample, --all or "
        "--runs it checks a covering sample: the runs of least total cost that together exercise every k, environment, "
        "observation type, precision and other categorical setting of the bundle's configurations, and every kind "
        "of file it records (weights, replay subsample, spectrum), at the least cost (an exact set cover; cost: "
        "each run's share of the training time the bundle records).",
    )
    v.add_argument("file", metavar="FILE", help="a bundle written by `results export` (e.g. results/reduced.tar.gz)")
    which = v.add_mutually_exclusive_group()
    which.add_argument(
        "--sample",
        metavar="N",
        default=None,
        help="check N runs chosen to cover the bundle's code paths at the least cost (fewer than a "
        "cover: the N that cover most, the rest listed as uncovered; default: a whole cover)",
    )
    which.add_argument("--all", action="store_true", help="check every run of the bundle")
    v.add_argument(
        "--runs",
        metavar="ID,...",
        default=None,
        help="only these runs (comma-separated ids; with --sample N: a sample of them)",
    )
    v.add_argument(
        "--threads",
        default="1",
        help="torch CPU threads (default 1, the fastest on a loaded machine; the numbers do not depend on it)",
    )
    v.add_argument(
        "--workers",
        default="1",
        help="processes that retrain populations side by side, one torch thread each (default 1: "
        "one after the other in this process, with --threads; the numbers do not depend on it)",
    )
    v.add_argument(
        "--scratch",
        default=None,
        metavar="DIR",
        help="where the scratch store is made (default: the system's temporary folder)",
    )
    v.add_argument(
        "--dry-run",
        action="store_true",
        help="print the runs chosen, what they cover and their cost, and train nothing",
    )
    v.set_defaults(func=verify_cmd)


def _store(args):
    from fb_core.experiments import RunStore, default_runs_dir

    runs_dir = validate.writable_dir("runs-dir", args.runs_dir) if args.runs_dir else default_runs_dir()
    return RunStore(runs_dir)


def export_cmd(args) -> int:
    from fb_core.results.bundle import export_bundle
    from fb_core.experiments.profiles import PROFILES, get_profile

    from fb_core.experiments.slices import get_slice

    profile = get_profile(validate.choice("profile", args.profile, PROFILES))
    if args.slice is not None:
        get_slice(profile, args.slice)
    path = validate.writable_file("FILE", args.file)
    if not str(path).endswith((".tar.gz", ".tgz")):
        raise UsageError(f"invalid FILE {args.file!r}: a bundle is a gzip tar archive, name it NAME.tar.gz")
    store = _store(args)
    if not store.root.is_dir():
        raise UsageError(f"invalid runs-dir {str(store.root)!r}: no run store there")
    report = export_bundle(
        profile,
        store,
        path,
        allow_missing=args.allow_missing,
        slice_name=args.slice,
        log=(lambda m: None) if args.json else print,
    )
    if args.json:
        print(
            json.dumps(
                {"file": str(report.path), "runs": report.runs, "missing": report.missing, "bytes": report.bytes},
                indent=1,
            )
        )
    return 0


def import_cmd(args) -> int:
    from fb_core.results.bundle import import_bundle

    path = Path(args.file)
    if not path.is_file():
        raise UsageError(f"invalid FILE {args.file!r}: no such file")
    store = _store(args)  # import_bundle checks the whole bundle before it touches the store
    report = import_bundle(path, store, log=(lambda m: None) if args.json else print)
    if args.json:
        print(
            json.dumps(
                {
                    "imported": report.imported,
                    "present": report.present,
                    "stale": report.stale,
                    "provenance": report.manifest,
                },
                indent=1,
            )
        )
    else:
        for s in report.stale:
            print(f"stale run {s['run_id']}: {s['why']}")
    return 0


def verify_cmd(args) -> int:
    from functools import partial

    from fb_core.results import verify as V

    say = partial(print, flush=True)  # progress goes to stderr as it happens: keep the two in order

    path = validate.readable_file("FILE", args.file)
    sample = validate.positive_int("sample", args.sample) if args.sample is not None else None
    threads = validate.positive_int("threads", args.threads)
    workers = validate.positive_int("workers", args.workers)
    scratch = validate.writable_dir("scratch", args.scratch) if args.scratch is not None else None
    ids = [x.strip() for x in args.runs.split(",") if x.strip()] if args.runs is not None else None
    manifest, runs, unit = V.bundle_runs(path)  # BundleError (exit 2) for a damaged or foreign file
    chosen, sample_ = V.select_runs(runs, ids=ids, sample=sample, all_runs=args.all)
    import torch

    torch.set_num_threads(threads)
    code = manifest.get("code") or {}
    say(
        f"bundle {path}: {len(runs)} runs of profile {manifest.get('profile')}"
        + (f", slice {manifest['slice']}" if manifest.get("slice") else "")
        + f", trainer version {manifest.get('trainer_version')}, code {str(code.get('commit') or 'unrecorded')[:10]}"
        + (" (modified)" if code.get("dirty") else "")
        + f", trained on {', '.join(manifest.get('devices') or ['?'])}"
    )

    def fmt(c: float) -> str:
        return (f"{c:,.0f} s" if c >= 10 else f"{c:.1f} s") if unit == "s" else f"{c:,.0f} updates x k"

    proxy = (
        "each run's share of the training time the bundle records, wall_s / population_size, on the "
        "machine that trained it"
        if unit == "s"
        else "updates x k (the bundle records no wall_s)"
    )
    cost = {r.run_id: r.cost for r in runs}
    every = set().union(*(r.paths for r in runs))
    if sample_ is not None:
        how = "the cheapest cover" if sample is None else f"at most {sample}: the most paths, then the least cost"
        say(
            f"sample of {len(chosen)} run(s) chosen to cover every code path ({how}, "
            f"{'exact search' if sample_.exact else 'greedy set cover'}):"
        )
        say(f"  covers: {V.describe_paths(sample_.covered, every)}")
        if sample_.uncovered:
            say(
                f"  leaves uncovered: {V.describe_paths(sample_.uncovered, every)} (the smallest covering sample "
                f"has {sample_.cover_size} runs: --sample {sample_.cover_size})"
            )
        else:
            say("  leaves uncovered: nothing")
    pops = list(dict.fromkeys(r.population for r in chosen if r.population))
    for pop in pops:
        say(
            f"  retrained as trained: the population of {len(pop)} "
            f"({V._label(next(r.config for r in runs if r.run_id == pop[0])).split(', k ')[0]}) "
            f"that the bundle records {', '.join(pop)} in "
            f"(at least {V.PLAN_SENSITIVE_ENVS} environments: the plan changes "
            "a member's numbers there; fb_core/results/verify.py)"
        )
    say(
        f"cost: {fmt(sum(cost[r.run_id] for r in chosen))} for the {len(chosen)} run(s) checked; "
        f"{fmt(sum(cost.values()))} for all {len(runs)} runs (--all); cost proxy: {proxy}"
        + ("; a run retrained alone, not in a population, takes longer" if unit == "s" else "")
    )
    if args.dry_run:
        for r in chosen:
            say(f"run {r.run_id} ({V._label(r.config)}): cost {fmt(r.cost)}")
        say(f"verify {path}: dry run, {len(chosen)} run(s) chosen, nothing trained")
        return 0
    report = V.verify_runs(path, chosen, bundle_size=len(runs), scratch=scratch, workers=workers, log=say)
    new = sorted({f for c in report.checks for f in c.new_fields})
    if new:
        say(f"fields today's trainer writes that the bundle does not record (not compared): {', '.join(new)}")
    bad = [c for c in report.checks if c.outcome != "equal"]
    ignored = ", ".join(V.IGNORED_FIELDS)
    if not bad:
        say(
            f"verify {path}: all {len(report.checks)} run(s) checked equal the bundle bit for bit (not compared: "
            f"{ignored}) in {report.seconds:.0f} s"
        )
        return 0
    say(
        f"verify {path}: {len(bad)} of {len(report.checks)} run(s) checked differ from the bundle: "
        + ", ".join(f"{c.run_id} ({c.outcome})" for c in bad)
        + f" (in {report.seconds:.0f} s)"
    )
    return 1
