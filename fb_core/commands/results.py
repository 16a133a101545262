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
        "results", help="results bundles: export a profile's finished runs to one file, import one into a store",
        description="'results export --profile P FILE' packs what the book reads of the profile's finished runs "
        "(configs, summaries, metrics, the model weights and replay subsamples that figures load; no resumable "
        "checkpoints) with checksums, the code's git commit and the environment lock's hash. 'results import FILE' "
        "checks a bundle whole and adds its runs to a store; runs whose config no longer hashes to their id under "
        "today's code are reported as stale and not imported.")
    verbs = r.add_subparsers(dest="verb", required=True, metavar="VERB", parser_class=type(r))
    e = verbs.add_parser("export", help="pack a profile's finished runs into FILE (a .tar.gz)")
    e.add_argument("file", metavar="FILE", help="the bundle to write (e.g. results/extended.tar.gz)")
    e.add_argument("--profile", required=True, help="the profile whose runs are packed (see `cli.py status --help`)")
    e.add_argument("--runs-dir", help=RUNS_DIR_HELP)
    e.add_argument("--slice", help="only the runs of this slice of a sliced profile (`cli.py status --profile long` "
                                   "lists them); its bundle is results/SLICE.tar.gz")
    e.add_argument("--allow-missing", action="store_true", help="pack the complete runs even if some are missing")
    e.add_argument("--json", action="store_true", help="one JSON object: file, runs, missing, bytes")
    e.set_defaults(func=export_cmd)
    i = verbs.add_parser("import", help="check the bundle FILE and add its current runs to the store")
    i.add_argument("file", metavar="FILE", help="a bundle written by `results export`")
    i.add_argument("--runs-dir", help=RUNS_DIR_HELP)
    i.add_argument("--json", action="store_true", help="one JSON object: imported, present, stale, provenance")
    i.set_defaults(func=import_cmd)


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
    report = export_bundle(profile, store, path, allow_missing=args.allow_missing, slice_name=args.slice,
                           log=(lambda m: None) if args.json else print)
    if args.json:
        print(json.dumps({"file": str(report.path), "runs": report.runs, "missing": report.missing,
                          "bytes": report.bytes}, indent=1))
    return 0


def import_cmd(args) -> int:
    from fb_core.results.bundle import import_bundle

    path = Path(args.file)
    if not path.is_file():
        raise UsageError(f"invalid FILE {args.file!r}: no such file")
    store = _store(args)  # import_bundle checks the whole bundle before it touches the store
    report = import_bundle(path, store, log=(lambda m: None) if args.json else print)
    if args.json:
        print(json.dumps({"imported": report.imported, "present": report.present, "stale": report.stale,
                          "provenance": report.manifest}, indent=1))
    else:
        for s in report.stale:
            print(f"stale run {s['run_id']}: {s['why']}")
    return 0
