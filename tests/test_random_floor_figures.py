"""Issue 38 item 2 (figures and tables): every (environment, k) random-action floor from the
committed design file (2,000 episodes, 95 % Wilson interval) on every figure and table that
shows returns.

- ``runs_table`` (and ``curves_table``) rows carry the floor of their (env, k) as read from
  fb_core/experiments/data/design_checks.json, beside the run's own 50-episode
  ``random_success_rate``, which stays as recorded; the columns survive an export/read round
  trip and ``claims.check_table``;
- each return figure draws the floor of each k (a tick or line at the floor with its interval
  as a band: matplotlib artists with gid ``random_floor`` / ``random_floor_band``, recorded as
  ``fig.fb_floors``), and falls back to the runs' own baseline (gid ``random_baseline``) where
  the rows carry no floor; the heatmap draws none (said in its docstring and caption).
"""

from __future__ import annotations

import json
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import LineCollection, PolyCollection  # noqa: E402

from fb_core.analysis import curves_table, runs_table  # noqa: E402
from fb_core.analysis.tables import (
    FLOOR_COLUMNS,
    effective_horizon,
    export_results,
    floor_columns,  # noqa: E402
    read_results,
)
from fb_core.experiments import SYNTHETIC_BACKEND, RunStore, design, sweep  # noqa: E402
from fb_core.plots import CAPTIONS  # noqa: E402
from fb_core.plots import continuous as cp  # noqa: E402
from fb_core.plots.legibility import figure_problems  # noqa: E402

from test_store import tiny_profile  # noqa: E402

FD = {"env": "four-rooms", "obs": "state", "k": 10, "gamma": 0.95, "d": 50, "low_rank_d": 25, "high_gamma": 0.999}
SEEDS = (0, 1, 2)


def committed() -> dict:
    """(env, k) -> (success_rate, lo, hi, episodes) straight from the committed JSON."""
    rec = json.loads(design.DESIGN_FILE.read_text(encoding="utf-8"))
    return {
        (env, int(p["k"])): (p["random_floor"]["success_rate"], *p["random_floor"]["ci"], p["random_floor"]["episodes"])
        for env, m in rec["maps"].items()
        for p in m["points"]
    }


# ----------------------------------------------------------------------------- tables
@pytest.fixture(scope="module")
def store_tables(tmp_path_factory):
    prof = tiny_profile()
    store = RunStore(tmp_path_factory.mktemp("runs"), backend=SYNTHETIC_BACKEND)
    sweep(prof, store=store, progress=False)
    return prof, store


def test_runs_table_rows_carry_the_committed_floor_and_keep_their_own_baseline(store_tables):
    prof, store = store_tables
    rows = runs_table(store, prof)
    want = committed()
    assert rows and {(r["env"], r["k"]) for r in rows} <= set(want)
    for r in rows:
        f, lo, hi, n = want[(r["env"], r["k"])]
        assert (r["random_floor"], r["random_floor_low"], r["random_floor_high"], r["random_floor_episodes"]) == (
            f,
            lo,
            hi,
            n,
        )
        assert n >= 1000 and lo <= f <= hi
        assert r["random_success_rate"] == store.summary(r["run_id"])["random_success_rate"]  # untouched
    curves = curves_table(store, prof)
    assert curves and all(c["random_floor"] == want[(c["env"], c["k"])][0] for c in curves)


def test_a_map_and_k_without_a_committed_floor_get_no_floor_columns(store_tables, monkeypatch):
    prof, store = store_tables
    assert floor_columns("four-rooms", 7) == {} and floor_columns("no-such-map", 1) == {}
    assert floor_columns("maze", 10) == dict(zip(FLOOR_COLUMNS, committed()[("maze", 10)]))
    monkeypatch.setattr(design, "random_floors", lambda path=design.DESIGN_FILE: {})  # no design file
    rows = runs_table(store, prof)
    assert rows and not any(c in r for r in rows for c in FLOOR_COLUMNS)
    assert all("random_success_rate" in r for r in rows)


def test_floor_columns_survive_export_read_and_check_table(store_tables, tmp_path):
    from fb_core.analysis import claims as C

    prof, store = store_tables
    rows = runs_table(store, prof)
    path = tmp_path / "r.csv"
    export_results(rows, path)
    header = path.read_text().splitlines()[0].split(",")
    assert set(FLOOR_COLUMNS) <= set(header)
    back = read_results(path)
    for r, b in zip(rows, back):
        assert {c: b[c] for c in FLOOR_COLUMNS} == {c: r[c] for c in FLOOR_COLUMNS}
        assert isinstance(b["random_floor_episodes"], int) and b["random_success_rate"] == r["random_success_rate"]
    C.check_table(back)  # the floor columns are no metric the ranges check: no refusal
    export_results(back, tmp_path / "again.csv")
    assert read_results(tmp_path / "again.csv") == back


# ----------------------------------------------------------------------------- figures
def _row(env, obs, k, gamma, d, seed, floor=True):
    ret = min(0.2 + 0.05 * math.log(k) + d / 1000 + 0.01 * seed + (0.1 if gamma < 0.99 else 0.0), 0.99)
    r = {
        "run_id": f"{env}-{obs}-{k}-{gamma}-{d}-{seed}",
        "env": env,
        "obs": obs,
        "k": k,
        "gamma": gamma,
        "d": d,
        "seed": seed,
        "steps": 3000,
        "effective_horizon": effective_horizon(gamma, k),
        "episodic_return": ret,
        "success_rate": ret,
        "random_episodic_return": 0.3 + 0.01 * seed,
        "random_success_rate": 0.3 + 0.01 * seed,
        "coverage": 0.5,
    }
    return {**r, **(floor_columns(env, k) if floor else {})}


def crafted(floor=True):
    """The return figure's points (every k at the default slice, d and gamma at k 1 and 10)
    plus image runs at k 1 and 10, three seeds each."""
    pts = [("state", k, 0.95, 50) for k in (1, 3, 10, 50)] + [("state", k, 0.95, 25) for k in (1, 10)]
    pts += [("state", k, 0.999, 50) for k in (1, 10)] + [("pixels", k, 0.95, 50) for k in (1, 10)]
    return [_row("four-rooms", o, k, g, d, s, floor) for o, k, g, d in pts for s in SEEDS]


def _curves(rows):
    return [
        {
            **r,
            "step": step,
            "profile": "reduced",
            "random_episodic_return": r["random_episodic_return"],
            "random_success_rate": r["random_success_rate"],
        }
        for r in rows
        if r["obs"] == "state"
        for step in (1000, 2000)
    ]


def artists(ax, gid):
    return [c for c in ax.collections if c.get_gid() == gid]


def tick_ys(ax, gid):
    return sorted(
        {
            round(float(seg[0][1]), 9)
            for c in artists(ax, gid)
            if isinstance(c, LineCollection)
            for seg in c.get_segments()
        }
    )


def band_spans(ax):
    out = set()
    for c in artists(ax, "random_floor_band"):
        assert isinstance(c, PolyCollection)
        ys = np.concatenate([p.vertices[:, 1] for p in c.get_paths()])
        out.add((round(float(ys.min()), 9), round(float(ys.max()), 9)))
    return sorted(out)


def want_floors(ks, env="four-rooms"):
    c = committed()
    return sorted(round(c[(env, k)][0], 9) for k in ks), sorted(
        (round(c[(env, k)][1], 9), round(c[(env, k)][2], 9)) for k in ks
    )


def test_return_ablations_draw_each_ks_committed_floor_with_its_interval():
    fig = cp.return_ablations(crafted(), FD)
    ticks, bands = want_floors((1, 3, 10, 50))
    assert tick_ys(fig.axes[0], "random_floor") == ticks and band_spans(fig.axes[0]) == bands
    for ax in fig.axes[1:3]:  # (b), (c): every k at the default slice, the other d or gamma at k 1 and 10
        assert tick_ys(ax, "random_floor") == ticks and band_spans(ax) == bands
        n_bars = len([p for p in ax.patches if p.get_height()])
        assert len([s for c in artists(ax, "random_floor") for s in c.get_segments()]) == n_bars == 4 + 2
    assert not any(artists(ax, "random_baseline") for ax in fig.axes)
    assert {(f["panel"], f["k"]) for f in fig.fb_floors} >= {("(a)", k) for k in (1, 3, 10, 50)}
    assert all(f["random_floor_episodes"] == 2000 and f["env"] == "four-rooms" for f in fig.fb_floors)
    assert "random floor" in fig.axes[0].get_title()
    problems = figure_problems(fig)
    assert (problems["legend_overlaps"], problems["low_contrast"], problems["text_overlaps"]) == ([], [], [])
    plt.close(fig)


def test_return_ablations_fall_back_to_the_runs_own_baseline_without_a_floor():
    fig = cp.return_ablations(crafted(floor=False), FD)
    ax = fig.axes[0]
    assert not artists(ax, "random_floor") and not artists(ax, "random_floor_band")
    assert tick_ys(ax, "random_baseline") == [0.31]  # the seeds' mean of random_episodic_return
    assert all(c.get_linestyle()[0][1] is not None for c in artists(ax, "random_baseline"))  # dashed
    assert not getattr(fig, "fb_floors", []) and "dashed" in ax.get_title()
    plt.close(fig)
    # a table with the floor for some k only: the floor where it has one, the runs' own elsewhere
    mixed = [r if r["k"] != 3 else {c: v for c, v in r.items() if c not in FLOOR_COLUMNS} for r in crafted()]
    fig = cp.return_ablations(mixed, FD)
    assert tick_ys(fig.axes[0], "random_floor") == want_floors((1, 10, 50))[0]
    assert tick_ys(fig.axes[0], "random_baseline") == [0.31]
    plt.close(fig)


def test_a_metric_without_a_floor_draws_none():
    fig = cp.return_ablations(crafted(), FD, metric="coverage")
    assert not any(artists(ax, g) for ax in fig.axes for g in ("random_floor", "random_floor_band", "random_baseline"))
    plt.close(fig)


def test_input_panel_draws_the_floor_on_both_inputs_and_falls_back():
    fig = cp.ablations_extra(crafted(), FD)
    ax = fig.axes[0]
    assert tick_ys(ax, "random_floor") == want_floors((1, 10))[0] and band_spans(ax) == want_floors((1, 10))[1]
    assert len([s for c in artists(ax, "random_floor") for s in c.get_segments()]) == 4  # 2 k x 2 inputs
    assert not artists(fig.axes[1], "random_floor")  # (b): marker areas, no floor (docstring says so)
    plt.close(fig)
    fig = cp.ablations_extra(crafted(floor=False), FD)
    assert not artists(fig.axes[0], "random_floor") and tick_ys(fig.axes[0], "random_baseline") == [0.31]
    plt.close(fig)


def test_training_curves_draw_the_floor_of_the_curves_k_and_fall_back():
    fig = cp.training_curves(_curves(crafted()), FD)
    a, b, c = fig.axes[:3]
    for ax in (a, b):  # k = 1 only: one grey floor
        assert tick_ys(ax, "random_floor") == want_floors((1,))[0] and band_spans(ax) == want_floors((1,))[1]
    assert tick_ys(c, "random_floor") == want_floors((1, 3, 10, 50))[0]
    assert band_spans(c) == want_floors((1, 3, 10, 50))[1]
    seg = artists(c, "random_floor")[0].get_segments()[0]
    assert (seg[0][0], seg[-1][0]) == (1000, 2000)  # across the curves' steps
    assert not [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert figure_problems(fig)["legend_overlaps"] == []
    plt.close(fig)
    fig = cp.training_curves(_curves(crafted(floor=False)), FD)
    dashed = [ln for ln in fig.axes[2].get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) == 4 and all(np.allclose(ln.get_ydata(), 0.31) for ln in dashed)
    assert not any(artists(ax, "random_floor") for ax in fig.axes)
    plt.close(fig)


def test_ladder_curves_draw_each_ks_floor_once_in_a_style_no_profile_has():
    curves = _curves(crafted())
    both = curves + [{**r, "profile": "extended", "step": 4 * r["step"]} for r in curves]
    fig = cp.ladder_curves(both, FD)
    ax = fig.axes[0]
    assert tick_ys(ax, "random_floor") == want_floors((1, 3, 10, 50))[0]
    assert len(artists(ax, "random_floor")) == 4 and band_spans(ax) == want_floors((1, 3, 10, 50))[1]
    assert len(ax.get_lines()) == 8  # the curves: 4 k x 2 profiles (the floors are no Line2D)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [f"k={k}" for k in (1, 3, 10, 50)] + ["reduced", "extended"]
    plt.close(fig)
    fig = cp.ladder_curves(_curves(crafted(floor=False)), FD)
    assert not artists(fig.axes[0], "random_floor")
    plt.close(fig)


def test_parallel_plot_marks_each_ks_floor_beside_the_return_axis():
    rows = crafted()
    fig = cp.parallel_plot(rows, FD)
    ax, fax = fig.axes[:2]  # the lines and their return axis; the floors' panel on the same scale
    ks = (1, 3, 10, 50)
    assert fax.get_shared_y_axes().joined(ax, fax)
    assert tick_ys(fax, "random_floor") == want_floors(ks)[0] and band_spans(fax) == want_floors(ks)[1]
    assert [t.get_text() for t in fax.get_xticklabels()] == [str(k) for k in ks]
    assert not artists(ax, "random_floor")
    plt.close(fig)
    fig = cp.parallel_plot(crafted(floor=False), FD)
    assert not any(artists(a, "random_floor") for a in fig.axes)
    assert not any("random" in a.get_title() for a in fig.axes)
    plt.close(fig)


def test_heatmaps_draw_no_floor_and_say_so():
    fig = cp.heatmaps(crafted(), FD)
    assert not any(artists(ax, "random_floor") for ax in fig.axes)
    plt.close(fig)
    assert "no random floor" in " ".join(cp.heatmaps.__doc__.split()).lower()
    assert "random floor" in CAPTIONS["heatmaps"]


def test_captions_and_docstrings_name_the_floor():
    text = cp.FLOOR_TEXT
    n = json.loads(design.DESIGN_FILE.read_text(encoding="utf-8"))["episodes"]
    assert text == f"random actions held k steps, {n:,} episodes, 95 % Wilson interval"
    for name in ("return_ablations", "ablations_extra", "parallel_plot", "training_curves", "heatmaps"):
        assert text in CAPTIONS[name], name
    for f in (
        cp.return_ablations,
        cp.ablations_extra,
        cp.parallel_plot,
        cp.training_curves,
        cp.ladder_curves,
        cp.heatmaps,
    ):
        assert text in " ".join(f.__doc__.split()), f.__name__
