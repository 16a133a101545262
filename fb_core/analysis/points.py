"""The one notion of "the same training point" (issue 40), defined once: row selection
(fb_core.analysis.stats.select), the table check (fb_core.analysis.claims.check_table), every
claim's groups and the simulations of the rules (fb_core.analysis.operating) read it from here.

Two runs are of **the same training point** when they agree on every column of POINT_KEY (the
map, the observations, k, gamma, d and the updates) and on every other setting of the run that
the table carries (SETTINGS: the fields of the trainer's configuration,
fb_core.train.config.TrainConfig, but the seed): only their seeds differ. Integers and text are
compared exactly; floats agree when they differ by at most TOLERANCE relative to the larger. A
missing cell agrees only with a missing cell.

A near-equal value is **refused as ambiguous, never merged** (``check_points``): a table that
writes one column's value two ways within the tolerance (gamma 0.95 and 0.95 + 1e-10) gets one
line and exit 2. Merging would have the rules judge a value the table does not hold, and a
near-copy of a slice is how a table inflates its seeds or its settings (issue 40: claim 10's
only slice copied to 0.95 + 1e-10 lifted its "too few settings" cap). After the check every two
values of a column are either equal or further apart than the tolerance, so an exact comparison
and a tolerant one give the same answer everywhere: no part can pool two values that another
keeps apart. The check also refuses a setting that varies within one POINT_KEY (two learning
rates at one k, gamma, d and budget): the rules' groups are chosen by POINT_KEY, so such runs
would be pooled as seeds of one point; judge each setting's table on its own. After both checks,
a row's POINT_KEY values (``point_of``) identify its training point.
"""

from __future__ import annotations

import math
from dataclasses import fields

#: The design factors that name a training point in every results table (with its seed, a run).
POINT_KEY = ("env", "obs", "k", "gamma", "d", "steps")
#: Floats within this relative difference are one value: the precision of a number written with six
#: significant digits (``%g``, the verdicts' own print: two values that print alike in a verdict are
#: closer than this), so one value written two ways falls within it (0.7737809375 and 0.773781),
#: while the points of a design lie far apart (the closest gammas here, 0.995 and 0.999, differ by
#: 4e-3). Two genuinely different values closer than this cannot be told apart in any verdict's
#: text, and a table holding both is refused (``check_points``), never judged as one or as two.
TOLERANCE = 1e-5


def _settings() -> tuple:
    from fb_core.train.config import TrainConfig

    return tuple(f.name for f in fields(TrainConfig) if f.name not in (*POINT_KEY, "seed"))


#: Every other setting of a run (the trainer's configuration fields but POINT_KEY and the seed): a
#: table that carries one of these columns (``lr_b``, ``batch_size``, ``eval_episodes``, ...) makes it
#: part of the training point.
SETTINGS = _settings()


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def same_value(col: str, a, b) -> bool:
    """Whether two cells of column `col` are one value of a training point (module doc)."""
    if a is None or b is None:
        return a is None and b is None
    if not (_number(a) and _number(b)):
        return a == b
    if a == b:
        return True
    if isinstance(a, int) and isinstance(b, int):
        return False
    x, y = float(a), float(b)
    if not (math.isfinite(x) and math.isfinite(y)):
        return False
    return math.isclose(x, y, rel_tol=TOLERANCE, abs_tol=0.0)


def point_columns(rows) -> tuple:
    """POINT_KEY and the settings (SETTINGS) that some row of the table carries."""
    present = {c for r in rows for c, v in r.items() if v is not None and c in SETTINGS}
    return POINT_KEY + tuple(c for c in SETTINGS if c in present)


def point_of(row: dict) -> tuple:
    """The row's training point as a key: its POINT_KEY values (in a checked table these
    identify the point: ``check_points``)."""
    return tuple(row.get(c) for c in POINT_KEY)


def same_point(row: dict, point: dict) -> bool:
    """Whether the row matches every column of `point` (a dict of point columns) as one
    training point (``same_value``)."""
    return all(same_value(c, row.get(c), v) for c, v in point.items())


def point_text(point: dict) -> str:
    """A point in words: "env=four-rooms, obs=state, k=1, gamma=0.95, d=50, steps=5000"."""
    return ", ".join(f"{c}={v:g}" if isinstance(v, float) else f"{c}={v}" for c, v in point.items())


def check_points(rows: list, name: str = "results") -> None:
    """Refuse a table whose training points are ambiguous (fb_core.errors.UsageError, one line
    naming the row (1 = the first data row), the column and the other row; module doc):

    - two values of one point column (POINT_KEY or a carried setting) that differ but lie within
      TOLERANCE of each other (``same_value``): one value written two ways, never merged;
    - a carried setting that differs (or is missing in one row) between two rows of one
      POINT_KEY: different training points that every rule would pool as seeds of one.
    """
    from fb_core.errors import UsageError

    cols = point_columns(rows)
    for col in cols:
        first: dict = {}
        for i, r in enumerate(rows, start=1):
            v = r.get(col)
            if _number(v) and math.isfinite(float(v)):
                first.setdefault(v, i)
        values = sorted(first, key=float)
        for lo, hi in zip(values, values[1:]):
            if lo != hi and same_value(col, lo, hi):
                i, j = sorted((first[lo], first[hi]))
                a, b = (lo, hi) if first[lo] == i else (hi, lo)
                raise UsageError(
                    f"invalid results {name!r}: row {j}, column {col!r}: {b!r} and {a!r} (row {i}) are "
                    f"within the relative tolerance {TOLERANCE:g} that makes two values one training point: "
                    "one value written two ways, or two points the rules cannot tell apart (write each "
                    "point's value once)"
                )
    settings = cols[len(POINT_KEY) :]
    if not settings:
        return
    seen: dict = {}
    for i, r in enumerate(rows, start=1):
        key = point_of(r)
        if key not in seen:
            seen[key] = (i, r)
            continue
        j, other = seen[key]
        for col in settings:
            if not same_value(col, r.get(col), other.get(col)):
                where = point_text(dict(zip(POINT_KEY, key)))
                raise UsageError(
                    f"invalid results {name!r}: row {i}, column {col!r}: {r.get(col)!r} where row {j} has "
                    f"{other.get(col)!r} at the same ({where}): runs that differ in a setting are different "
                    "training points, and the rules' groups are chosen by env, obs, k, gamma, d and steps "
                    "(judge each setting's table on its own)"
                )
