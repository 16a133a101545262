"""`readme`: the README's scorecard of the longest rung, generated from the golden file
(fb_core/results/readme.py)."""

from __future__ import annotations


def register(sub) -> None:
    r = sub.add_parser(
        "readme",
        help="print, write or check the README's scorecard (generated from results/verdicts.json)",
        description="The README's table of what reproduces (the verdicts of the longest rung of the ladder, a sliced "
        "rung read across its committed slices together) is generated from the golden file results/verdicts.json "
        "and sits between two marker lines of README.md. Without an option: print the block. --write: put it into "
        "the README (nothing else changes). --check: exit 1, with a diff, when the README's block differs from the "
        "golden file's; 0 when they agree. Bad input (a missing file, a golden file that is not one, a README "
        "without its markers) exits 2 and writes nothing.",
    )
    how = r.add_mutually_exclusive_group()
    how.add_argument("--write", action="store_true", help="regenerate the README's block from the golden file")
    how.add_argument("--check", action="store_true", help="exit 1 when the README's block and the golden file differ")
    r.add_argument("--readme", default=None, metavar="FILE", help="the README (default: README.md of the repository)")
    r.add_argument("--golden", default=None, metavar="FILE", help="the golden file (default: results/verdicts.json)")
    r.set_defaults(func=readme_cmd)


def readme_cmd(args) -> int:
    from fb_core import validate
    from fb_core.results import readme as R
    from fb_core.results.golden import GOLDEN

    path = validate.readable_file("README", args.readme) if args.readme is not None else R.README
    golden = validate.readable_file("golden file", args.golden) if args.golden is not None else GOLDEN
    shown_path, shown_golden = R.shown(path), R.shown(golden)
    if args.check:
        diff = R.check_readme(path, golden)
        if diff:
            print(f"{shown_path}: its scorecard differs from {shown_golden}: run `python cli.py readme --write`")
            print("\n".join(diff))
            return 1
        print(f"{shown_path}: its scorecard equals the longest-rung verdicts of {shown_golden}")
        return 0
    if args.write:
        if args.readme is not None:
            validate.writable_file("README", path)
        changed = R.write_readme(path, golden)
        print(f"{shown_path}: scorecard {'written' if changed else 'already up to date'} from {shown_golden}")
        return 0
    print(R.render(R.load_golden(golden)))
    return 0
