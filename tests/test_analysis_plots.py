"""Every continuous plot function draws from a (synthetic) store's tables without error."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from fb_core.analysis import curves_table, runs_table  # noqa: E402
from fb_core.experiments import SYNTHETIC_BACKEND, RunStore, sweep  # noqa: E402
from fb_core.plots import continuous as cp  # noqa: E402

from test_store import tiny_profile  # noqa: E402


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    prof = tiny_profile()
    store = RunStore(tmp_path_factory.mktemp("runs"), backend=SYNTHETIC_BACKEND)
    sweep(prof, store=store, progress=False)
    rows = runs_table(store, prof)
    curves = curves_table(store, prof)
    return prof, rows, curves


def test_every_plot_returns_a_figure(tables):
    prof, rows, curves = tables
    fd = dict(prof.figure_defaults)
    figs = [
        cp.return_ablations(rows, fd),
        cp.bellman_ablations(rows, fd),
        cp.bellman_ablations(rows, fd, "normalized_bellman_error"),
        cp.spectral_continuous(rows, fd),
        cp.heatmaps(rows, fd),
        cp.ablations_extra(rows, fd),
        cp.parallel_plot(rows, fd),
        cp.training_curves(curves, fd),
    ]
    cov = [r for r in rows if "coverage" in r["studies"]]
    pos = {r["run_id"]: np.random.default_rng(0).uniform(0, 10, (50, 2)) for r in cov}
    figs.append(cp.coverage(cov, pos, "large-maze"))
    for f in figs:
        assert isinstance(f, matplotlib.figure.Figure) and f.axes
        plt.close(f)


def test_ladder_curves_draw_one_line_per_profile_and_k(tables):
    prof, rows, curves = tables
    fd = dict(prof.figure_defaults)
    both = [{**r, "profile": "reduced"} for r in curves] + [
        {**r, "profile": "extended", "step": 4 * r["step"]} for r in curves
    ]
    sel_ks = {
        r["k"]
        for r in curves
        if r["env"] == fd["env"]
        and r["obs"] == "state"
        and r["gamma"] == fd["gamma"]
        and r["d"] == fd["d"]
        and "success_rate" in r
    }
    fig = cp.ladder_curves(both, fd)
    lines = [ln for ln in fig.axes[0].get_lines()]
    assert len(lines) == 2 * len(sel_ks) > 0
    assert {ln.get_linestyle() for ln in lines} == {"-", "--"}
    # the legend: a colour per k and a style per profile, beside the axes (18 entries of 6 k x 3 rungs sat over the
    # long rung's curves inside them)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == [f"k={k}" for k in sorted(sel_ks)] + ["reduced", "extended"]
    from fb_core.plots.legibility import legend_overlaps

    assert legend_overlaps(fig) == []
    plt.close(fig)
