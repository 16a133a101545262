"""The table under a figure holds the same groups and means as the figure.

Each continuous figure chooses its runs through one function of fb_core.analysis.panels, and
the book's tables are built from the same panels (``panel_table`` grouped by
``panel_columns``). These tests craft runs of two mazes (the default Four-Rooms and Maze, at
the same points and seeds, with other returns) plus image runs and points outside every
panel, then read what each figure draws (its recorded intervals, its heatmap cells, its
markers) and compare it with the table: the same groups, the same seeds, the same means. A
selection on fewer columns than the figure (the Maze runs pooled into the Four-Rooms rows)
changes the means and the seeds, and fails them.
"""

from __future__ import annotations

import ast
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from fb_core.analysis import panels as P  # noqa: E402
from fb_core.analysis.intervals import summarise  # noqa: E402
from fb_core.analysis.tables import effective_horizon  # noqa: E402
from fb_core.plots import continuous as cp  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FD = {"env": "four-rooms", "obs": "state", "k": 10, "gamma": 0.95, "d": 50, "low_rank_d": 25, "high_gamma": 0.999}
SEEDS = (0, 1, 2)
METRICS = (
    "episodic_return",
    "success_rate",
    "bellman_error",
    "normalized_bellman_error",
    "mean_abs_q",
    "stable_rank",
    "spectral_entropy",
    "coverage",
)


def _row(env, obs, k, gamma, d, seed, steps=3000):
    """One run with metrics that depend on every point column and the seed (Maze: other values)."""
    shift = 0.3 if env == "maze" else 0.0
    base = 0.1 + 0.05 * math.log(k) + (0.1 if gamma < 0.99 else 0.0) + d / 1000 + 0.01 * seed + shift
    ret = min(base, 0.99)
    return {
        "run_id": f"{env}-{obs}-{k}-{gamma}-{d}-{seed}",
        "env": env,
        "obs": obs,
        "k": k,
        "gamma": gamma,
        "d": d,
        "seed": seed,
        "steps": steps,
        "effective_horizon": effective_horizon(gamma, k),
        "episodic_return": ret,
        "success_rate": ret,
        "random_episodic_return": ret / 3,
        "random_success_rate": ret / 3,
        "coverage": min(0.5 + ret / 2, 1.0),
        "bellman_error": 1.0 + base,
        "normalized_bellman_error": 0.5 + base / 2,
        "mean_abs_q": 2.0 + base,
        "stable_rank": 1.0 + 10 * base,
        "spectral_entropy": min(0.2 + base / 2, 0.99),
    }


def crafted_rows() -> list[dict]:
    """Four-Rooms and Maze runs at the same points: every k at the default slice, d 25 and 100
    at k 1, 10 and 50, gamma 0.999 and 0.99 at k 1 and 10; image runs at k 1 and 10; and a
    point in no panel (gamma 0.99, d 25)."""
    points = [(k, 0.95, 50) for k in (1, 3, 10, 50)]
    points += [(k, 0.95, d) for k in (1, 10, 50) for d in (25, 100)]
    points += [(k, g, 50) for k in (1, 10) for g in (0.99, 0.999)]
    points += [(10, 0.99, 25)]
    rows = [_row(env, "state", k, g, d, s) for env in ("four-rooms", "maze") for k, g, d in points for s in SEEDS]
    rows += [_row("four-rooms", "pixels", k, 0.95, 50, s) for k in (1, 10) for s in SEEDS]
    rows += [_row("four-rooms", "pixels", 10, 0.95, 100, s) for s in SEEDS]  # image runs off the default d
    return rows


ROWS = crafted_rows()
PANELS = {
    "returns": P.return_panels,
    "bellman": P.bellman_panels,
    "spectral": P.spectral_panels,
    "heatmaps": P.heatmap_panels,
    "extra": P.extra_panels,
}


def _key(d: dict, cols) -> tuple:
    return tuple(round(float(d[c]), 9) if isinstance(d.get(c), float) else d.get(c) for c in cols)


def table(panels, metric) -> dict:
    """What the page's table shows: ``panel_table`` grouped by ``panel_columns`` (as
    ``show_summary`` does), as {(panel, column values...): (seeds, mean)}."""
    cols = P.panel_columns(panels)
    return {_key(a, cols): (a["n"], a["mean"]) for a in summarise(P.panel_table(panels), cols, metric) if a["n"]}


def drawn_intervals(fig, cols, metric=None) -> dict:
    """What a bar or curve figure draws, from its recorded intervals: {(panel, values...): (n, mean)}."""
    return {_key(r, cols): (r["n"], r["mean"]) for r in fig.fb_intervals if metric in (None, r["metric"])}


def assert_same(drawn: dict, tab: dict):
    assert set(drawn) == set(tab), sorted(set(drawn) ^ set(tab), key=str)
    for key, (n, mean) in drawn.items():
        assert tab[key][0] == n == len(SEEDS), key  # one maze: three seeds, never six
        assert tab[key][1] == pytest.approx(mean, rel=1e-12), key


@pytest.mark.parametrize("name", list(PANELS))
def test_every_panel_fixes_every_point_column_of_its_figure(name):
    for p in PANELS[name](ROWS, FD):
        assert p.rows, p.name
        assert {r["env"] for r in p.rows} == {"four-rooms"}, p.name  # the Maze runs are never pooled in
        for col, value in p.fixed.items():
            assert all(
                r[col] == pytest.approx(value) if isinstance(value, float) else r[col] == value for r in p.rows
            ), (p.name, col)
        assert "env" in p.fixed and ("obs" in p.fixed or "obs" in p.by)
        for agg in P.panel_groups([p], "episodic_return"):
            assert agg["n"] == len(SEEDS)


def test_heatmap_cells_are_the_rows_of_its_table():
    panels = P.heatmap_panels(ROWS, FD)
    fig = cp.heatmaps(ROWS, FD)
    cells = {}
    for ax, p in zip(fig.axes, panels):  # the first two axes are the panels (then the colour bars)
        axis = p.by[0]
        grid = ax.images[0].get_array()
        ks = [int(t.get_text()) for t in ax.get_xticklabels()]
        vals = p.values(axis)
        assert [t.get_text() for t in ax.get_yticklabels()] == [f"{v:g}" for v in vals]
        for i, v in enumerate(vals):
            for j, k in enumerate(ks):
                if not grid.mask[i, j] if hasattr(grid, "mask") else math.isfinite(grid[i, j]):
                    fixed = {c: x for c, x in p.fixed.items() if c in ("gamma", "d")}
                    cell = {"panel": p.name, "k": k, axis: v, **fixed}
                    cells[_key(cell, P.panel_columns(panels))] = (len(SEEDS), float(grid[i, j]))
    plt.close(fig)
    tab = table(panels, "episodic_return")
    assert_same(cells, tab)
    # the selection the issue found (the input type only) pools the Maze runs: other means, six seeds
    pooled = {
        _key(a, ["gamma", "d", "k"]): (a["n"], a["mean"])
        for a in summarise([r for r in ROWS if r["obs"] == "state"], ["gamma", "d", "k"], "episodic_return")
    }
    ours = {key[1:]: v for key, v in tab.items()}
    assert any(pooled[key] != v for key, v in ours.items())
    assert all(pooled[key][0] == 2 * len(SEEDS) for key in ours)


@pytest.mark.parametrize(
    "plot, panels, metric",
    [
        (cp.return_ablations, P.return_panels, "episodic_return"),
        (cp.bellman_ablations, P.bellman_panels, "bellman_error"),
        (
            lambda r, fd: cp.bellman_ablations(r, fd, "normalized_bellman_error"),
            P.bellman_panels,
            "normalized_bellman_error",
        ),
    ],
)
def test_bar_figures_draw_the_groups_of_their_table(plot, panels, metric):
    ps = panels(ROWS, FD)
    fig = plot(ROWS, FD)
    cols = P.panel_columns(ps)
    assert_same(drawn_intervals(fig, cols, metric), table(ps, metric))
    plt.close(fig)


@pytest.mark.parametrize("metric", ["stable_rank", "spectral_entropy"])
def test_spectral_figure_draws_the_groups_of_its_tables(metric):
    vs_k, vs_gamma = P.spectral_panels(ROWS, FD)
    fig = cp.spectral_continuous(ROWS, FD)
    drawn = [r for r in fig.fb_intervals if r["metric"] == metric]
    plt.close(fig)
    for p in (vs_k, vs_gamma):  # the page shows one table per panel, grouped by its own column
        (axis,) = p.by
        mine = {
            _key(r, [axis]): (r["n"], r["mean"])
            for r in drawn
            if all(r.get(c) == pytest.approx(v) for c, v in p.fixed.items() if c in ("k", "gamma", "d"))
            and len({x[axis] for x in drawn if x["panel"] == r["panel"]}) > 1
        }
        tab = {_key(a, [axis]): (a["n"], a["mean"]) for a in summarise(p.rows, list(p.by), metric)}
        assert_same(mine, tab)


def test_input_and_horizon_figure_draws_the_groups_of_its_table():
    panels = P.extra_panels(ROWS, FD)
    assert [p.name for p in panels] == ["(a)", "(b)"]
    fig = cp.ablations_extra(ROWS, FD)
    cols = P.panel_columns(panels)
    tab = table(panels, "episodic_return")
    bars = drawn_intervals(fig, ["panel", "k", "obs"])
    assert {key[1:] for key in bars} == {(k, o) for k in (1, 10) for o in ("state", "pixels")}
    assert_same(
        {
            _key({"panel": "(a)", "gamma": FD["gamma"], "d": FD["d"], "k": k, "obs": o}, cols): v
            for (_, k, o), v in bars.items()
        },
        {k: v for k, v in tab.items() if k[0] == "(a)"},
    )
    # (b): one marker per (gamma, k) of the table, at its horizon, its area an affine map of the mean
    ax = fig.axes[1]
    offsets = [c.get_offsets() for c in ax.collections if len(c.get_offsets())]
    sizes = [float(c.get_sizes()[0]) for c in ax.collections if len(c.get_offsets())]
    plt.close(fig)
    groups = [a for a in P.panel_groups([panels[1]], "episodic_return")]
    assert len(offsets) == len(groups) == len({k for k in tab if k[0] == "(b)"})
    lo, hi = min(a["mean"] for a in groups), max(a["mean"] for a in groups)
    for off, size, a in zip(offsets, sizes, groups):
        assert tuple(off[0]) == pytest.approx((a["k"], effective_horizon(a["gamma"], a["k"])))
        assert size == pytest.approx(20 + 300 * (a["mean"] - lo) / (hi - lo))
        key = _key({**a, "panel": "(b)", "obs": "state"}, cols)
        assert tab[key] == (a["n"], pytest.approx(a["mean"]))


def test_the_default_slice_without_image_runs_has_no_input_panel():
    state = [r for r in ROWS if r["obs"] == "state"]
    assert [p.name for p in P.extra_panels(state, FD)] == ["(b)"]
    assert "obs" not in P.panel_columns(P.extra_panels(state, FD))


def test_coverage_tables_group_per_maze_and_every_varying_setting():
    rows = [_row("large-maze", "state", k, 0.95, 50, s, steps=20_000 // k) for k in (1, 10, 50) for s in SEEDS]
    rows += [_row("maze", "state", k, 0.95, 50, s) for k in (1, 10) for s in SEEDS]
    panels = P.coverage_panels(rows)
    assert [p.name for p in panels] == ["large-maze", "maze"]
    assert panels[0].by == ("k", "steps") and panels[1].by == ("k",)
    tab = table(panels, "coverage")
    assert len(tab) == 5 and all(n == len(SEEDS) for n, _ in tab.values())


def test_training_and_ladder_curves_read_their_panels():
    curves = [{**r, "step": step, "profile": "reduced"} for r in ROWS if r["obs"] == "state" for step in (1000, 2000)]
    fig = cp.training_curves(curves, FD)
    ps = P.training_panels(curves, FD)
    drawn = drawn_intervals(fig, ["panel", "gamma", "d", "k", "step"])
    plt.close(fig)
    tab = {
        _key(a, ["panel", "gamma", "d", "k", "step"]): (a["n"], a["mean"])
        for a in summarise(P.panel_table(ps), ["panel", "gamma", "d", "k", "step"], "episodic_return")
    }
    assert_same(drawn, tab)
    assert {r["env"] for r in P.figure_rows(P.ladder_panels(curves, FD))} == {"four-rooms"}


#: Names whose subscripts select runs by a point column.
_POINT = {"env", "obs", "k", "gamma", "d", "steps"}


def test_no_book_page_selects_runs_itself():
    """A notebook calls the library for its selections: no comparison on a point column of a
    row (``r["env"] == ...``) and no ``select(...)`` in book/*.py, where a table could drift
    from its figure again."""
    found = []
    for path in sorted((ROOT / "book").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Compare)
                and isinstance(node.left, ast.Subscript)
                and isinstance(node.left.value, ast.Name)
            ):  # a table row's column (not a run's config)
                key = node.left.slice
                if isinstance(key, ast.Constant) and key.value in _POINT:
                    found.append(f"{path.name}:{node.lineno}")
            if isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", None)) == "select":
                found.append(f"{path.name}:{node.lineno}")
    assert found == [], f"book pages selecting runs by hand (use fb_core.analysis.panels): {found}"
