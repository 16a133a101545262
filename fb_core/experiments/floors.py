"""The committed random floors (issue 38): the success rate of uniform random actions held k base
steps on each map, 2,000 episodes, with its 95 % Wilson interval, as fb_core.experiments.design
writes them (``python cli.py design --write``) into fb_core/experiments/data/design_checks.json.
A leaf module, so that what reads the floors (the pilots, the tables, the rules) needs none of
the design checks' imports."""

from __future__ import annotations

import functools
from pathlib import Path

#: The committed design checks: every map's reachability and the random floor of every paper k
#: (``python cli.py design --write`` regenerates it; ``random_floors`` reads it).
DESIGN_FILE = Path(__file__).resolve().parent / "data" / "design_checks.json"


def random_floors(path=DESIGN_FILE) -> dict:
    """(env, k) -> the committed random floor of that map and k (``random_floor``'s record);
    empty when the file is absent. Read once per version of the file (every claim of every
    simulated table asks for it)."""
    p = Path(path)
    if not p.exists():
        return {}
    return dict(_read_floors(str(p.resolve()), p.stat().st_mtime_ns))


@functools.lru_cache(maxsize=4)
def _read_floors(path: str, mtime_ns: int) -> dict:
    import json

    rec = json.loads(Path(path).read_text(encoding="utf-8"))
    return {(env, int(pt["k"])): pt["random_floor"] for env, m in rec["maps"].items() for pt in m["points"]}
