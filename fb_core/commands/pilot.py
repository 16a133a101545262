"""`pilot`: claim 12's image pilots (fb_core/experiments/pilots.py): judge a finished image run
by the pilot rule written before it ran, and record it."""

from __future__ import annotations

import json


def register(sub) -> None:
    p = sub.add_parser(
        "pilot",
        help="judge a finished image run by the image pilot's go / no-go rule (fb_core/experiments/pilots.py) "
        "and, with --write, record it in fb_core/experiments/data/pixel_pilots.json",
    )
    p.add_argument("run", metavar="RUN_DIR", help="the image run's folder (written by `cli.py train --obs pixels`)")
    p.add_argument("--state", metavar="RUN_DIR", help="the state run of the same budget and batch, read beside it")
    p.add_argument("--name", default="", help="the pilot's name in the record (default: from its design)")
    p.add_argument("--why", default="", help="why this pilot: the one thing it changes, and the reason")
    p.add_argument("--write", action="store_true", help="add it to fb_core/experiments/data/pixel_pilots.json")
    p.add_argument("--json", action="store_true", help="print the record as one JSON object")
    p.set_defaults(func=pilot_cmd)


def pilot_cmd(args) -> int:
    from pathlib import Path

    from fb_core.experiments.pilots import PILOTS_FILE, pilot_lines, pilot_record, write_pilot

    rec = pilot_record(Path(args.run), Path(args.state) if args.state else None, args.name, args.why)
    if args.write:
        write_pilot(rec)
    if args.json:
        print(json.dumps(rec, indent=1))
    else:
        print("\n".join(pilot_lines(rec)) + (f"\nrecorded in {PILOTS_FILE.name}" if args.write else ""))
    return 0
