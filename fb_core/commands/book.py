"""`figures` and `book`: execute the book's notebooks (papermill) and build the HTML book."""

from __future__ import annotations

PROFILE_HELP = "reduced (every figure on a laptop CPU in minutes) or full (the paper's settings; GPU or cluster)"


def register(sub) -> None:
    p = sub.add_parser("figures", help="execute the book's notebooks with papermill (regenerates every figure)")
    p.add_argument("--profile", required=True, help=PROFILE_HELP)
    p.add_argument("--only", nargs="+", metavar="NAME", help="only these notebooks (names of book/NAME.py)")
    p.add_argument(
        "--workers", default=None, help="worker processes training the missing runs first (default: min(2, cores))"
    )
    p.set_defaults(func=figures_cmd)
    b = sub.add_parser(
        "book",
        help="run the figures, build the HTML book strictly (-W) into _build/html, and "
        "screenshot three pages at 1280 px into _build/screenshots",
    )
    b.add_argument("--profile", required=True, help=PROFILE_HELP)
    b.add_argument(
        "--workers", default=None, help="worker processes training the missing runs first (default: min(2, cores))"
    )
    b.set_defaults(func=book_cmd)


def _log(msg: str) -> None:
    print(msg, flush=True)


def _workers(args):
    from fb_core import validate

    return None if args.workers is None else validate.positive_int("workers", args.workers)


def figures_cmd(args) -> int:
    from fb_core.booktools.build import run_figures

    run_figures(args.profile, args.only, log=_log, workers=_workers(args))
    return 0


def book_cmd(args) -> int:
    import time

    from fb_core.booktools.browser import screenshots
    from fb_core.booktools.build import build_book, run_figures

    t0 = time.perf_counter()
    run_figures(args.profile, None, log=_log, workers=_workers(args))
    html = build_book(log=_log)
    screenshots(html, log=_log)
    _log(f"book (profile {args.profile}) done in {time.perf_counter() - t0:.0f} s")
    return 0
