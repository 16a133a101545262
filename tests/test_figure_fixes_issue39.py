"""Issue 39, "figures that do not read": each fix checked on small crafted data from
matplotlib's own extents (display pixels after a draw), as a reader would see it.

- Fig. 8 (parallel coordinates): no value label under a line, a numeric return axis whose
  labels sit outside the lines, a colour bar for the lines' colour, the floors beside it;
- Fig. 7 (heatmaps): a perceptually ordered colour map, each panel only its trained rows and
  columns with the untrained cells hatched and said why, no tick mark running into a value;
- coverage against base steps: the checkpoint labels clear of the title;
- return bars: the random floor's tick readable on any bar (WCAG contrast);
- the training ladder: its caption names the rungs it draws;
- the cover page's Q ascent: what it measures (stopping where an episode stops, at the goal);
- the environments page's label, and the hyperparameters page's lead rung.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from fb_core.analysis.panels import heatmap_cells_text, heatmap_panels  # noqa: E402
from fb_core.plots import continuous as cp  # noqa: E402
from fb_core.plots.legibility import AA_RATIO, _background, contrast_ratio, text_overlaps  # noqa: E402

from test_random_floor_figures import FD, artists, committed, crafted  # noqa: E402


def _along(segments, transform, n: int = 40) -> np.ndarray:
    """Display points sampled along each segment (data coordinates through `transform`)."""
    out = []
    for seg in segments:
        seg = transform.transform(np.asarray(seg, float))
        t = np.linspace(0.0, 1.0, n)[:, None]
        for a, b in zip(seg[:-1], seg[1:]):
            out.append(a + t * (b - a))
    return np.concatenate(out) if out else np.zeros((0, 2))


def _inside(pts, box, pad: float = 0.5) -> int:
    return int(
        (
            (pts[:, 0] > box.x0 + pad)
            & (pts[:, 0] < box.x1 - pad)
            & (pts[:, 1] > box.y0 + pad)
            & (pts[:, 1] < box.y1 - pad)
        ).sum()
    )


def _colour_bars(fig):
    return [a._colorbar for a in fig.axes if getattr(a, "_colorbar", None) is not None]


# ----------------------------------------------------------------------------- Fig. 8: parallel coordinates
def test_parallel_value_labels_are_boxes_no_line_crosses():
    fig = cp.parallel_plot(crafted(), FD)
    fig.canvas.draw()
    ax = fig.axes[0]
    values = [t for t in ax.texts if t.get_gid() == "parallel_value"]
    assert sorted(t.get_text() for t in values) == sorted(["1", "3", "10", "50", "0.95", "0.999", "25", "50"])
    (runs,) = [c for c in ax.collections if c.get_gid() == "parallel_runs"]
    pts = _along(runs.get_segments(), ax.transData)
    assert len(pts)
    for t in values:  # a line enters and leaves a value's box at its edges, never under its text
        assert t.get_zorder() > runs.get_zorder()
        assert _inside(pts, t.get_bbox_patch().get_window_extent()) == 0, t.get_text()
        assert _inside(pts, t.get_window_extent()) == 0, t.get_text()
    assert text_overlaps(fig) == []
    plt.close(fig)


def test_parallel_return_axis_is_numeric_outside_the_lines_with_a_colour_bar():
    rows = crafted()
    fig = cp.parallel_plot(rows, FD)
    fig.canvas.draw()
    ax = fig.axes[0]
    returns = [r["episodic_return"] for r in rows if r["obs"] == "state"]
    lo, hi = ax.get_ylim()
    ticks = [t for t, lab in zip(ax.get_yticks(), ax.get_yticklabels()) if lo <= t <= hi and lab.get_text()]
    assert len(ticks) >= 4  # not just the two ends
    area = ax.get_window_extent()
    for lab in ax.get_yticklabels():  # the return axis's labels right of its spine, outside the lines
        if lab.get_text():
            assert lab.get_window_extent().x0 >= area.x1 - 0.5, lab.get_text()
    (runs,) = [c for c in ax.collections if c.get_gid() == "parallel_runs"]
    ends = sorted(round(float(s[-1][1]), 9) for s in runs.get_segments() if s[-1][0] == 3)
    assert ends == sorted(round(v, 9) for v in returns)  # each run ends at its return on that axis
    (bar,) = _colour_bars(fig)
    assert "return" in bar.ax.get_ylabel()
    assert (bar.norm.vmin, bar.norm.vmax) == pytest.approx((min(returns), max(returns)))
    plt.close(fig)


def test_parallel_floors_share_the_return_scale():
    fig = cp.parallel_plot(crafted(), FD)
    ax, fax = fig.axes[:2]
    assert ax.get_ylim() == fax.get_ylim()
    want = sorted(round(committed()[("four-rooms", k)][0], 9) for k in (1, 3, 10, 50))
    got = sorted({round(float(s[0][1]), 9) for c in artists(fax, "random_floor") for s in c.get_segments()})
    assert got == want
    plt.close(fig)


# ----------------------------------------------------------------------------- Fig. 7: heatmaps
def _heat_rows():
    """crafted() plus a k = 5 run at gamma 0.999 only: a column panel (b) has and (a) lacks."""
    rows = crafted()
    extra = [
        dict(r, k=5, run_id=r["run_id"] + "-k5")
        for r in rows
        if r["obs"] == "state" and r["k"] == 10 and r["gamma"] == 0.999
    ]
    return rows + extra


def test_heatmaps_use_a_perceptually_ordered_map_with_readable_values():
    fig = cp.heatmaps(_heat_rows(), FD)
    fig.canvas.draw()
    images = [ax.images[0] for ax in fig.axes if ax.images]
    assert len(images) == 2
    for im in images:
        assert im.get_cmap().name in ("viridis", "cividis")
        lum = [contrast_ratio(im.get_cmap()(x), "black") for x in np.linspace(0, 1, 32)]
        assert all(b > a for a, b in zip(lum, lum[1:]))  # lightness rises along the map: no mid-range hue
    from fb_core.plots.legibility import low_contrast_texts

    assert low_contrast_texts(fig) == []
    assert _colour_bars(fig)  # one shared scale
    plt.close(fig)


def test_heatmap_panels_keep_their_own_rows_and_columns_and_hatch_the_rest():
    rows = _heat_rows()
    fig = cp.heatmaps(rows, FD)
    a, b = [ax for ax in fig.axes if ax.images]
    assert [t.get_text() for t in a.get_xticklabels()] == ["1", "3", "10", "50"]  # no k = 5 column in (a)
    assert [t.get_text() for t in b.get_xticklabels()] == ["1", "3", "5", "10", "50"]
    for ax, trained in ((a, 6), (b, 7)):
        grid = ax.images[0].get_array()
        cells = grid.shape[0] * grid.shape[1]
        assert int(np.isfinite(np.ma.filled(grid, np.nan)).sum()) == trained
        assert len([p for p in ax.patches if p.get_gid() == "untrained_cell"]) == cells - trained
    plt.close(fig)
    text = heatmap_cells_text(heatmap_panels(rows, FD))
    assert "panel (a) has 6 of its 8 cells trained" in text.lower() and "7 of its 10 cells" in text
    assert "d 50 at every k" in text and "d 25 at k = 1, 10" in text and "hatched cell was not trained" in text
    # a rung in training: the cells its runs list but the store lacks are still to train, not left out
    some = [r for r in rows if not (r["k"] == 10 and r["d"] == 25)]
    text = heatmap_cells_text(heatmap_panels(some, FD), "long", heatmap_panels(rows, FD))
    assert text.startswith("In the long rung, panel (a) has 5 of its 8 cells trained")
    assert "1 more in slices still to train" in text and "still to train is hatched" in text


def test_heatmap_ticks_never_run_into_a_value():
    fig = cp.heatmaps(_heat_rows(), FD)
    fig.canvas.draw()
    for ax in (ax for ax in fig.axes if ax.images):
        assert all(t.tick1line.get_markersize() == 0 for t in ax.yaxis.get_major_ticks() + ax.xaxis.get_major_ticks())
        values = [t for t in ax.texts if t.get_gid() == "cell_value"]
        assert values
        labels = [t for t in ax.get_xticklabels() + ax.get_yticklabels() if t.get_text()]
        for v in values:
            box = v.get_window_extent()
            j, i = v.get_position()
            cell = ax.transData.transform([(j - 0.5, i - 0.5), (j + 0.5, i + 0.5)])
            assert cell[0][0] < box.x0 and box.x1 < cell[1][0] and cell[0][1] < box.y0 and box.y1 < cell[1][1]
            for lab in labels:
                assert not lab.get_window_extent().overlaps(box), (lab.get_text(), v.get_text())
    assert text_overlaps(fig) == []
    plt.close(fig)


# ----------------------------------------------------------------------------- coverage against base steps
def test_coverage_checkpoint_labels_clear_the_title():
    from fb_core.experiments.profiles import COVERAGE_CHECKPOINTS

    steps = [1_000 * 2**i for i in range(7)]  # up to 64,000 base steps: past every checkpoint
    rows = [
        {
            "run_id": f"r{k}-{s}",
            "env": "large-maze",
            "obs": "state",
            "k": k,
            "gamma": 0.95,
            "d": 50,
            "seed": s,
            "steps": 1000,
            "base_steps": b,
            "coverage": min(1.0, 0.1 + 0.15 * math.log2(b / 1000) + 0.01 * s),
        }
        for k in (1, 10)
        for s in (0, 1, 2)
        for b in steps
    ]
    fig = cp.coverage_curves(rows, "large-maze")
    fig.canvas.draw()
    ax = fig.axes[0]
    title = ax.title.get_window_extent()
    marks = [t for a in [ax, *ax.child_axes] for t in a.get_xticklabels() if t.get_text().endswith(" %")]
    want = [f"{100 * s:.0f} %" for s in sorted(COVERAGE_CHECKPOINTS["large-maze"])]
    assert [t.get_text() for t in marks] == want
    for t in marks:
        box = t.get_window_extent()
        assert not box.overlaps(title) and box.y1 <= title.y0, t.get_text()
    assert text_overlaps(fig) == []
    plt.close(fig)


# ----------------------------------------------------------------------------- return bars: the floor's tick
def _stroke_colour(collection):
    from matplotlib import patheffects

    for pe in collection.get_path_effects():
        if isinstance(pe, patheffects.Stroke):
            return getattr(pe, "_gc", {}).get("foreground")
    return None


def test_floor_ticks_read_on_every_bar():
    fig = cp.return_ablations(crafted(), FD)
    fig.canvas.draw()
    n = 0
    for ax in fig.axes[:3]:
        for c in artists(ax, "random_floor"):
            core = c.get_colors()[0]
            stroke = _stroke_colour(c)
            assert stroke is not None  # an outline in the other colour
            assert contrast_ratio(core, stroke) >= AA_RATIO
            for seg in c.get_segments():
                x, y = ax.transData.transform(np.asarray(seg, float).mean(axis=0))
                bg = _background(ax, x, y)  # the bar under the tick (or the axes)
                assert max(contrast_ratio(core, bg), contrast_ratio(stroke, bg)) >= AA_RATIO, bg
                n += 1
    assert n >= 4 + 6 + 6
    plt.close(fig)


def test_black_and_white_outline_reads_on_any_colour():
    for g in np.linspace(0, 1, 101):  # the worst background is a mid grey: 4.58 either way
        assert max(contrast_ratio("black", (g, g, g)), contrast_ratio("white", (g, g, g))) >= AA_RATIO


# ----------------------------------------------------------------------------- the training ladder's caption
from test_provenance_issue39 import _html, book  # noqa: E402,F401  (the fixture: a data folder and store of its own)


def _ladder_rows(rungs) -> list[dict]:
    """Curve rows of today's run ids of each rung's training figure at its default slice, two
    evaluations each, tagged with the rung as the page tags them."""
    from fb_core.experiments import get_profile
    from fb_core.experiments.figures import profile_runs

    rows = []
    for rung in rungs:
        fd = get_profile(rung).figure_defaults
        for q in profile_runs(rung, ["fig:supplement-training"]):
            c = q.config
            if (c["env"], c["obs"], c["gamma"], c["d"]) != (fd["env"], "state", fd["gamma"], fd["d"]):
                continue
            rows += [
                {
                    "run_id": q.run_id,
                    "profile": rung,
                    "env": c["env"],
                    "obs": c["obs"],
                    "k": c["k"],
                    "gamma": c["gamma"],
                    "d": c["d"],
                    "seed": c["seed"],
                    "steps": c["steps"],
                    "step": s,
                    "success_rate": 0.1 + 0.01 * c["k"] * s / c["steps"],
                }
                for s in (c["steps"] // 2, c["steps"])
            ]
    return rows


@pytest.mark.parametrize("rungs", [("reduced", "extended"), ("reduced", "extended", "long")])
def test_the_ladder_caption_names_every_rung_it_draws(book, rungs):  # noqa: F811
    from fb_core import booktools
    from fb_core.analysis.panels import figure_rows, ladder_panels
    from fb_core.experiments import get_profile

    _, shown = book
    fd = get_profile("reduced").figure_defaults
    rows = _ladder_rows(rungs)
    fig = cp.ladder_curves(rows, fd)
    assert fig.axes[0].get_title().endswith(", ".join(rungs))
    # as book/continuous_training.py calls it: the page's own profile (reduced) passed, the runs naming their rungs
    booktools.show_figure(
        fig,
        figure_rows(ladder_panels(rows, fd)),
        "Success rate up the ladder.",
        name="continuous_training_ladder",
        profile="reduced",
    )
    html = _html(shown)
    assert "Rungs " + ", ".join(f"<code>{r}</code>" for r in rungs) + ";" in html
    assert "Profile <code>reduced</code>" not in html


# ----------------------------------------------------------------------------- the cover page's Q ascent
def test_an_ascent_through_the_goal_reaches_it_as_an_episode_does():
    from fb_core.analysis.landscape import q_landscape

    # a corridor 1 x 9 whose Q rises past the goal (column 4) to a peak at its end, as the trained FB maps do:
    # every ascent from the left passes the goal on its way to the peak; the episode would have ended there
    q = np.arange(9, dtype=float)[None, :]
    got = q_landscape(q, (0, 4), radius=0.0)
    assert got["local_maxima"] == 1 and not got["max_at_goal"]
    assert got["reach"] == pytest.approx(5 / 9)  # columns 0-4 reach it; 5-8 climb away from it
    # a trap before the goal still fails: a local maximum at column 2
    q = np.array([[0.0, 1.0, 5.0, 2.0, 3.0, 4.0, 6.0]])
    assert q_landscape(q, (0, 6), radius=0.0)["reach"] == pytest.approx(3 / 7)  # columns 4-6; 0-3 end at 2


def test_the_cover_page_says_what_the_ascent_measures_beside_the_success_rate():
    from fb_core.analysis.landscape import ascent_against_success, cover_landscapes

    q = np.tile(np.arange(8, dtype=float), (8, 1))  # Q rises to the right
    cols = [{"title": t, "label": t, "q": q} for t in ("Baseline", "Temp. Abs.")]
    lands = cover_landscapes(cols, (6.0, 4.0), extent=(0.0, 8.0, 0.0, 8.0))
    assert lands[0]["grid"] == (8, 8) and lands[0]["radius_cells"] == pytest.approx(1.0)
    text = ascent_against_success(
        lands, [{"column": "Baseline", "success_rate": 0.04}, {"column": "Temp. Abs.", "success_rate": 0.62}]
    )
    assert "8 x 8 grid" in text and "1.0 grid cells" in text and "It is not the success rate" in text
    pct = f"{100 * lands[1]['reach']:.0f} %"
    assert f"Temp. Abs. {pct} of cells against 62 % success" in text
    page = (Path(__file__).parents[1] / "book" / "continuous_cover.py").read_text()
    assert "show_text(ascent_against_success(landscapes, used))" in page


# ----------------------------------------------------------------------------- the environments page's label
def test_the_environments_page_names_its_figure_in_words_not_a_raw_label():
    import re

    page = (Path(__file__).parents[1] / "book" / "environments.py").read_text()
    small = re.search(r"<small>(.*?)</small>", page).group(1)
    assert "paper label:" not in small and small.startswith("The paper's Fig. 3")
    assert "<code>fig:environments</code>" in small  # the label kept, as code, for a reader who greps the source


# ----------------------------------------------------------------------------- the hyperparameters page's lead rung
def test_page_leads_put_the_strongest_rung_a_figure_page_leads_with_first(monkeypatch):
    from fb_core.analysis import rungs

    # the store as the default book's: the long rung complete for the coverage and cover figures only, extended
    # for every figure
    long_done = {"fig:coverage", "fig:cover_full"}
    monkeypatch.setattr(
        rungs,
        "complete_for",
        lambda rung, labels, store=None: rung == "extended" or (rung == "long" and set(labels) <= long_done),
    )
    leads = rungs.page_leads("reduced")
    assert [e["rung"] for e in leads] == ["long", "extended", "reduced"]
    assert leads[0]["figures"] == ["Fig. 10", "Fig. 12"] and "Fig. 4" in leads[1]["figures"]
    assert leads[2]["figures"] == []  # the rung this book regenerated, kept: no page leads with it
    monkeypatch.setattr(rungs, "complete_for", lambda rung, labels, store=None: False)
    assert [e["rung"] for e in rungs.page_leads("reduced")] == ["reduced"]


def test_the_hyperparameters_page_leads_with_that_rung_and_keeps_the_built_one():
    page = (Path(__file__).parents[1] / "book" / "continuous_hyperparameters.py").read_text()
    assert "leads = page_leads(profile)" in page and 'rung = leads[0]["rung"]' in page
    assert "show_departures(rung)" in page and "show_departures(profile)" not in page
    assert "for other in leads[1:]:" in page and 'departures(other["rung"])' in page  # the reduced one kept, folded
    assert "hyperparameter_sections(rung)" in page
