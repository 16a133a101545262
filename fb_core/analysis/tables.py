"""Tidy tables from the run store: one row per run (``runs_table``) or one row per run and
evaluation step (``curves_table``). Only complete runs (a valid completion marker) are read.

Columns of ``runs_table``: run_id, status (done | diverged), studies, figures, the point
(env, obs, k, gamma, d, seed, steps), effective_discount = gamma ** (1 / k) and
effective_horizon = 1 / (1 - gamma ** (1 / k)) in base environment steps, then every number
of the trainer's summary.json (success_rate, random_success_rate, episodic_return, coverage,
diverged, diverged_step, bellman_error, normalized_bellman_error, stable_rank,
spectral_entropy, mean_abs_q, ...), for a run with a coverage curve its coverage at each
of claim 13's checkpoints it reached (``coverage_at_6000``: coverage_columns), and where the
committed design file has the run's (env, k) that map and k's random floor (FLOOR_COLUMNS:
random actions held k steps, 2,000 episodes, 95 % Wilson interval; ``floor_columns``), beside
the run's own 50-episode ``random_success_rate``, which stays as recorded.

A notebook gets the table of a figure with (analysis never trains: a figure page trains what
its rung lacks through fb_core.booktools.pages.open_figure_page)::

    rows = figure_table("fig:abtations_k_vs_z_vs_gamma", profile)
    agg = aggregate(select(rows, gamma=0.95, d=50), by=["k"], value="episodic_return")
"""

from __future__ import annotations

from typing import Sequence

from fb_core.analysis.decide import coverage_column
from fb_core.experiments.figures import figure_label, profile_runs
from fb_core.experiments.profiles import COVERAGE_CHECKPOINTS, get_profile
from fb_core.experiments.store import RunStore

POINT = ("env", "obs", "k", "gamma", "d", "seed", "steps")


def effective_discount(gamma: float, k: int) -> float:
    return float(gamma) ** (1.0 / int(k))


def effective_horizon(gamma: float, k: int) -> float:
    """1 / (1 - gamma ** (1 / k)): the k-repeat MDP's horizon in base environment steps."""
    return 1.0 / (1.0 - effective_discount(gamma, k))


#: The committed random floor of a row's (env, k) (fb_core.experiments.design.random_floors, from
#: ``python cli.py design --write``): the success rate of uniform random actions held k base steps
#: on 2,000 fresh evaluation episodes of the map (the return equals it: reward 1 at the goal, the
#: episode ends), its 95 % Wilson interval and its episodes. A property of the map and k, the same
#: for every gamma, d, seed and budget; what the return figures draw as each k's baseline.
FLOOR_COLUMNS = ("random_floor", "random_floor_low", "random_floor_high", "random_floor_episodes")


def floor_columns(env: str, k: int, floors: dict | None = None) -> dict:
    """{random_floor, random_floor_low, random_floor_high, random_floor_episodes} of map `env`
    at action repeat `k` from `floors` ((env, k) -> record, default the committed design file:
    ``random_floors()``); {} where it has no such (env, k)."""
    if floors is None:
        from fb_core.experiments.design import random_floors

        floors = random_floors()
    try:
        fl = floors.get((env, int(k)))
    except (TypeError, ValueError):
        return {}
    if not fl:
        return {}
    lo, hi = fl["ci"]
    return {
        "random_floor": float(fl["success_rate"]),
        "random_floor_low": float(lo),
        "random_floor_high": float(hi),
        "random_floor_episodes": int(fl["episodes"]),
    }


def coverage_columns(row: dict) -> dict:
    """{coverage_at_B: value} for each of claim 13's checkpoints B of the row's maze
    (fb_core.experiments.profiles.COVERAGE_CHECKPOINTS) that its coverage curve (the summary's
    ``coverage_curve``) reached; {} for a run without a curve."""
    curve = row.get("coverage_curve") or {}
    at = dict(zip(curve.get("base_steps", []), curve.get("coverage", [])))
    out = {coverage_column(b): float(at[b]) for b in COVERAGE_CHECKPOINTS.get(row.get("env"), {}).values() if b in at}
    # issue 38: the path metric at the same base steps, and both metrics at equal agent steps (the
    # checkpoints' numbers read as agent steps: the paper's "one interaction per training step")
    path = row.get("path_coverage_curve") or {}
    at = dict(zip(path.get("base_steps", []), path.get("coverage", [])))
    out.update(
        {
            coverage_column(b, "path"): float(at[b])
            for b in COVERAGE_CHECKPOINTS.get(row.get("env"), {}).values()
            if b in at
        }
    )
    agent = row.get("coverage_curve_agent") or {}
    at = dict(zip(agent.get("agent_steps", []), agent.get("coverage", [])))
    out.update(
        {
            coverage_column(b, "agent"): float(at[b])
            for b in COVERAGE_CHECKPOINTS.get(row.get("env"), {}).values()
            if b in at
        }
    )
    return out


def coverage_curve_table(rows: Sequence[dict], env: str | None = None) -> list[dict]:
    """One row per run (of maze `env`, or every maze) and point of its coverage curve: run_id,
    env, obs, k, gamma, d, seed, steps, base_steps, coverage (runs without a curve give none)."""
    out = []
    for r in rows:
        if env is not None and r.get("env") != env:
            continue
        curve = r.get("coverage_curve") or {}
        for b, c in zip(curve.get("base_steps", []), curve.get("coverage", [])):
            out.append(
                {"run_id": r.get("run_id"), **{k: r.get(k) for k in POINT}, "base_steps": int(b), "coverage": float(c)}
            )
    return out


def coverage_curve_text(curve_rows: Sequence[dict], env: str) -> str:
    """One computed sentence per checkpoint of claim 13 that every k's runs reached: the mean
    coverage of each k there (the numbers the rule compares)."""
    from fb_core.experiments.profiles import COVERAGE_CHECKPOINTS

    sel = [r for r in curve_rows if r.get("env") == env]
    ks = sorted({r["k"] for r in sel})
    bits = []
    for share, b in sorted(COVERAGE_CHECKPOINTS.get(env, {}).items()):
        at = {k: [r["coverage"] for r in sel if r["k"] == k and r["base_steps"] == b] for k in ks}
        if ks and all(at.values()):
            bits.append(
                f"at {b:,} base steps (random actions at k = 1 cover {100 * share:.0f} %): "
                + ", ".join(f"k = {k} {sum(v) / len(v):.2f}" for k, v in at.items())
            )
    if not bits:
        return (
            f"On {env} no checkpoint of claim 13 was reached by every k's runs, so the rule compares "
            "their final coverage."
        )
    return f"Coverage of {env} (mean over seeds) " + "; ".join(bits) + "."


def _requests(profile, figures, backend):
    return profile_runs(profile, [figure_label(f) for f in figures] if figures else None, backend)


def runs_table(
    store=None, profile="reduced", figures: Sequence[str] | None = None, studies: Sequence[str] | None = None
) -> list[dict]:
    """One row per complete run of the profile (of `figures`, of `studies`)."""
    from fb_core.experiments.design import random_floors

    store = RunStore.of(store)
    backend = store.backend
    floors = random_floors()  # read once: the committed floor of every (env, k)
    rows = []
    for req in _requests(profile, figures, backend):
        if studies and not set(studies) & set(req.studies):
            continue
        state = store.state(req.run_id)
        if state.status not in ("done", "diverged"):
            continue
        c = req.config
        row = {
            "run_id": req.run_id,
            "status": state.status,
            "studies": list(req.studies),
            "figures": list(req.figures),
            **{k: c[k] for k in POINT},
            "effective_discount": effective_discount(c["gamma"], c["k"]),
            "effective_horizon": effective_horizon(c["gamma"], c["k"]),
        }
        for key, value in store.summary(req.run_id).items():
            row.setdefault(key, value)
        row.update(coverage_columns(row))
        for key, value in floor_columns(c["env"], c["k"], floors).items():  # the run's own random_* untouched
            row.setdefault(key, value)
        row.setdefault("eval_episodes", c.get("eval_episodes"))
        if "env_steps" not in row:  # base environment steps of the run (its last metrics row)
            last = store.metrics(req.run_id)[-1:] if hasattr(store, "metrics") else []
            row["env_steps"] = last[0].get("env_steps") if last else None
        rows.append(row)
    return rows


# ----------------------------------------------------------------------------- results tables
#: Columns a results table must have: the point of each run. The summary metrics the
#: continuous claims read (claims 4-16) are optional: a table may carry only some of them (a
#: claim whose metric has no values is "not testable", naming the column), and empty cells are
#: allowed (a metric not measured, e.g. after divergence); every other cell must parse.
RESULT_POINT = POINT
RESULT_METRICS = (
    "episodic_return",
    "success_rate",
    "coverage",
    "bellman_error",
    "normalized_bellman_error",
    "stable_rank",
    "spectral_entropy",
)
#: Optional columns, read when present: the claim a row is judged for (the decision table
#: of ``claims --export-results``), the profile whose defaults it is judged at, the rules'
#: version and hash it was exported under, base environment steps of the run, evaluation
#: episodes per run, the success rate of random actions held k steps, the run's status, and the
#: committed random floor of the row's (env, k) (FLOOR_COLUMNS; never read by the rules, which
#: read the design file itself).
RESULT_OPTIONAL = (
    "claim",
    "profile",
    "rules_version",
    "rules_hash",
    "env_steps",
    "eval_episodes",
    "random_success_rate",
    "status",
    "run_id",
    "design",
    *FLOOR_COLUMNS,
)
#: claim 13's designs (``design``: fb_core.analysis.claims.EQUAL_UPDATES / EQUAL_BASE_STEPS)
DESIGNS = ("equal updates", "equal base steps")
_TEXT_COLUMNS = ("env", "obs", "run_id", "status", "profile", "rules_hash", "design")
_INT_COLUMNS = (
    "k",
    "d",
    "seed",
    "steps",
    "env_steps",
    "eval_episodes",
    "claim",
    "rules_version",
    "random_floor_episodes",
)
_OBS = ("state", "pixels")
#: The largest action repeat a results table may carry: OGBench's time limit, MAX_STEPS = 1,000
#: base steps (fb_core.envs.pointmaze; kept here as a number so that reading a table imports no
#: simulator, and a test pins the two equal). A larger k holds one action for longer than a whole
#: episode, so no run of it is a k-repeat agent at all; and an absurd k (1e17) makes gamma ** (1 / k)
#: round to 1, an infinite effective horizon. The paper's largest k is 50.
MAX_K = 1000


def _read_by_rules(col: str, known) -> bool:
    """Whether the rules or the table check read column `col`: a column of the results schema
    (`known`: point, metrics, optional columns), a metric of fb_core.analysis.decide (claim 13's
    coverage at a checkpoint among them) or a column with a range (intervals.METRIC_RANGES).
    Every other column is another implementation's or the trainer's own (``wall_s``, timings):
    kept, never read, and a non-finite value there is read as missing."""
    from fb_core.analysis.decide import METRICS
    from fb_core.analysis.intervals import metric_range

    return col in known or col in METRICS or metric_range(col) != (None, None)


def export_results(rows: Sequence[dict], path) -> int:
    """Write a per-run results table (``runs_table`` rows) as CSV: the point columns, the
    optional columns, every summary metric of RESULT_METRICS and then the other numeric
    summary fields. Floats are written with repr (exact round trip). Returns the rows written."""
    import csv
    import math

    extra = sorted(
        {k for r in rows for k, v in r.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
        - set(RESULT_POINT)
        - set(RESULT_METRICS)
        - set(RESULT_OPTIONAL)
    )
    optional = [c for c in RESULT_OPTIONAL if any(r.get(c) is not None for r in rows)]
    cols = [*RESULT_POINT, *optional, *RESULT_METRICS, *extra]

    def cell(v):
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            return ""
        return repr(float(v)) if isinstance(v, float) else str(v)

    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([cell(r.get(c)) for c in cols])
    return len(rows)


def read_results(path) -> list[dict]:
    """Read and check a results table (CSV with a header). Returns one dict per row with the
    point columns typed (k, d, seed, steps int; gamma float), every known numeric column a
    float, the known text columns (run_id, status, ...) text, and a column this project does
    not know kept as a number where it parses and as text otherwise (another implementation's
    table may carry its own labels; the rules never read them). Raises UsageError naming the
    row (1 = the first data row) and the column on a missing column, a column named twice in
    the header (which one a rule would read is ambiguous), an unparsable or non-finite number
    in a column the rules read, an unknown env or obs, a k, d or steps below 1, a k above MAX_K
    (the episode length: a longer repeat is no k-repeat agent, and gamma ** (1 / k) must stay
    below 1), or a gamma outside (0, 1); for a file that is not UTF-8 text or not CSV. A
    non-finite number in a column no rule reads (``wall_s``, another implementation's own) is
    read as missing. A header without data rows is an empty table (every claim "not testable",
    as for a rung slice without runs), not an error; a file without a header is refused (no
    column 'env'). The values' ranges, repeats and budgets are checked when the table is
    judged (fb_core.analysis.claims.check_table)."""
    import csv
    import io

    from fb_core.errors import UsageError

    try:
        with open(path, "rb") as fb:
            data = fb.read()
    except OSError as exc:
        raise UsageError(f"invalid results {str(path)!r}: cannot be read ({exc.strerror})") from None
    try:
        text_ = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise UsageError(
            f"invalid results {str(path)!r}: not UTF-8 text (byte {data[exc.start]:#04x} at offset "
            f"{exc.start}; a results table is a CSV file, e.g. from `claims --export-results`)"
        ) from None
    if "\0" in text_:
        raise UsageError(
            f"invalid results {str(path)!r}: not a text file (it holds NUL bytes; a results table is a "
            "CSV file, e.g. from `claims --export-results`)"
        )
    known = set(RESULT_POINT) | set(RESULT_METRICS) | set(RESULT_OPTIONAL)
    try:
        return _parse_results(csv.DictReader(io.StringIO(text_, newline="")), path, known)
    except csv.Error as exc:
        raise UsageError(f"invalid results {str(path)!r}: not a CSV table ({exc})") from None


def _parse_results(reader, path, known) -> list[dict]:
    """The rows of read_results (its docstring) from a csv.DictReader. A column of a run's
    setting (fb_core.analysis.points.SETTINGS: ``lr_b``, ``batch_size``, ...) is part of the
    training point: a number where it parses, else its text; a non-finite number is refused."""
    import math

    from fb_core.analysis.points import SETTINGS

    from fb_core.errors import UsageError
    from fb_core.maps import MAP_NAMES

    header = reader.fieldnames or []
    for j, col in enumerate(header):
        if col in header[:j]:
            raise UsageError(
                f"invalid results {str(path)!r}: column {col!r} appears twice in the header (columns "
                f"{header.index(col) + 1} and {j + 1}): a table has one column per name (which of the "
                "two a rule reads would be a guess)"
            )
    missing = [c for c in RESULT_POINT if c not in header]
    if missing:
        raise UsageError(
            f"invalid results {str(path)!r}: missing column {missing[0]!r} (required: "
            f"{', '.join(RESULT_POINT)}; optional: {', '.join(RESULT_METRICS + RESULT_OPTIONAL)})"
        )
    out = []
    for i, raw in enumerate(reader, start=1):

        def bad(col, why):
            return UsageError(f"invalid results {str(path)!r}: row {i}, column {col!r}: {why}")

        row: dict = {}
        for col, text in raw.items():
            if col is None:
                raise bad("(extra cell)", "more cells than header columns")
            text = (text or "").strip()
            if col in _TEXT_COLUMNS:
                row[col] = text or None if col not in ("env", "obs") else text
                if col == "design" and text and text not in DESIGNS:
                    raise bad(col, f"{text!r} is not a design (valid: {', '.join(map(repr, DESIGNS))}, or empty)")
                continue
            if text == "":
                if col in RESULT_POINT:
                    raise bad(col, "empty")
                row[col] = None
                continue
            try:
                v = float(text)
            except ValueError:
                if (col in SETTINGS and col not in known) or not _read_by_rules(col, known):
                    row[col] = text  # a setting in words ('fp32'), or another implementation's own label
                    continue
                raise bad(col, f"{text!r} is not a number") from None
            if not math.isfinite(v):
                if col not in SETTINGS and not _read_by_rules(col, known):  # no rule reads it (wall_s, ...)
                    row[col] = None
                    continue
                raise bad(col, f"{text!r} is not finite (leave the cell empty for a missing value)")
            if col in _INT_COLUMNS:
                if v != int(v):
                    raise bad(col, f"{text!r} is not an integer")
                v = int(v)
            row[col] = v
        if row["env"] not in MAP_NAMES:
            raise bad("env", f"unknown env {row['env']!r}: choose from {', '.join(MAP_NAMES)}")
        if row["obs"] not in _OBS:
            raise bad("obs", f"unknown obs {row['obs']!r}: choose from {', '.join(_OBS)}")
        for col in ("k", "d", "steps"):
            if row[col] < 1:
                raise bad(col, f"{row[col]} is below 1")
        if row["k"] > MAX_K:
            raise bad(
                "k",
                f"{row['k']} is above {MAX_K:,}, the episode length in base steps (a longer action "
                "repeat holds one action for more than a whole episode)",
            )
        if not 0.0 < row["gamma"] < 1.0:
            raise bad("gamma", f"{row['gamma']} is not in (0, 1)")
        row["gamma"] = float(row["gamma"])
        if effective_discount(row["gamma"], row["k"]) >= 1.0:
            raise bad(
                "gamma",
                f"{row['gamma']!r} at k = {row['k']} has gamma ** (1 / k) equal to 1 in floating "
                "point: no finite effective horizon",
            )
        row["effective_horizon"] = effective_horizon(row["gamma"], row["k"])
        out.append(row)
    return out  # a header without rows: an empty table, every claim "not testable" (judge_results)


def curves_table(
    store=None, profile="reduced", figures: Sequence[str] | None = None, studies: Sequence[str] | None = None
) -> list[dict]:
    """One row per complete run and logged step: the point columns, the metric row, then the
    run's committed random floor (FLOOR_COLUMNS) where it has one."""
    store = RunStore.of(store)
    out = []
    for run in runs_table(store, profile, figures, studies):
        floor = {k: run[k] for k in FLOOR_COLUMNS if k in run}  # each k's baseline on the curves
        for m in store.metrics(run["run_id"]):
            out.append({"run_id": run["run_id"], **{k: run[k] for k in POINT}, **m, **floor})
    return out


def missing_runs(store=None, profile="reduced", figures: Sequence[str] | None = None) -> list[str]:
    store = RunStore.of(store)
    backend = store.backend
    return [
        r.run_id
        for r in _requests(profile, figures, backend)
        if store.state(r.run_id).status not in ("done", "diverged")
    ]


def figure_table(label: str, profile="reduced", store=None) -> list[dict]:
    """The runs table of one figure: its complete runs in the store (analysis reads, never trains;
    a page trains what it lacks through fb_core.booktools.pages.open_figure_page, the CLI through
    `sweep`)."""
    store = RunStore.of(store)
    label = figure_label(label)
    get_profile(profile)
    return runs_table(store, profile, [label])


def free_cell_centres(env: str):
    """(x, y) centres of a maze's free cells, (n_free, 2): cell (i, j) at x = 4 j - 4, y = 4 i - 4."""
    import numpy as np

    from fb_core.maps import free_cells

    ij = free_cells(env)
    return np.stack([4.0 * ij[:, 1] - 4.0, 4.0 * ij[:, 0] - 4.0], axis=1)


def replay_positions(store, rid: str, name: str = "replay.pt"):
    """The (x, y) positions of a complete run's replay subsample (``next_obs``, first two
    columns), (N, 2) numpy; loaded with ``torch.load(weights_only=True)``."""
    import torch

    store = RunStore.of(store)
    data = torch.load(store.artifact(rid, name), weights_only=True, map_location="cpu")
    xy = data["next_obs"] if "next_obs" in data else data["obs"]
    return xy[:, :2].double().numpy()


def coverage_data(store=None, profile="reduced"):
    """The fig:coverage table, each run's visited positions and the maze's free cells:
    (rows, {run_id: (N, 2)}, {env: (n_free, 2)})."""
    store = RunStore.of(store)
    rows = runs_table(store, profile, ["fig:coverage"])
    positions = {}
    for r in rows:
        try:
            positions[r["run_id"]] = replay_positions(store, r["run_id"])
        except (FileNotFoundError, KeyError):
            pass
    cells = {env: free_cell_centres(env) for env in {r["env"] for r in rows}}
    return rows, positions, cells


def page_header(label: str, profile="reduced", store=None) -> str:
    """The lines every figure page prints: the profile and its budget, the figure's runs and
    their status in the store."""
    store = RunStore.of(store)
    backend = store.backend
    from collections import Counter

    from fb_core.experiments.figures import FIGURES

    prof = get_profile(profile)
    label = figure_label(label)
    reqs = profile_runs(prof, [label], backend)
    counts = Counter(store.state(r.run_id).status for r in reqs)
    seeds = sorted({r.config["seed"] for r in reqs})
    steps = sorted({r.config["steps"] for r in reqs})
    return "\n".join(
        [
            f"profile: {prof.description}",
            f"budget: {prof.budget}",
            f"{label} ({FIGURES[label].title}): {len(reqs)} runs, seeds {seeds}, {'/'.join(map(str, steps))} "
            f"gradient steps; "
            + ", ".join(f"{counts.get(s, 0)} {s}" for s in ("done", "diverged", "running", "missing")),
        ]
    )  # no path of the store: the book must not show the build machine's folders
