"""The figure checks of fb_core.plots.legibility on crafted figures: a legend over the data and
one beside it, white labels on pale heatmap cells and labels chosen by readable_on, and the WCAG
formula at its known values."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from fb_core.plots.legibility import contrast_ratio, figure_problems, legend_overlaps, low_contrast_texts, readable_on  # noqa: E402


def test_wcag_contrast_at_its_known_values():
    assert contrast_ratio("black", "white") == pytest.approx(21.0)
    assert contrast_ratio("white", "white") == pytest.approx(1.0)
    assert contrast_ratio("#777777", "white") == pytest.approx(4.48, abs=0.01)  # just below AA
    assert contrast_ratio("#767676", "white") == pytest.approx(4.54, abs=0.01)  # the lightest grey at AA
    assert readable_on("white") == "black" and readable_on("black") == "white" and readable_on("#fcfdbf") == "black"


def _lines(loc, **kw):
    fig, ax = plt.subplots(figsize=(4, 3))
    x = np.linspace(0, 1, 20)
    ax.plot(x, np.full_like(x, 0.9), label="high")  # runs along the top of the axes
    ax.plot(x, np.full_like(x, 0.1), label="low")
    ax.set_ylim(0, 1)
    ax.legend(loc=loc, **kw)
    return fig


def test_a_legend_over_a_line_is_found_and_one_beside_the_axes_is_not():
    over = legend_overlaps(_lines("upper right"))
    assert len(over) == 1 and over[0]["points"] > 0
    assert legend_overlaps(_lines("upper left", bbox_to_anchor=(1.02, 1.0))) == []
    assert legend_overlaps(_lines("center")) == []  # between the two lines
    plt.close("all")


def test_a_legend_over_bars_is_found():
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.bar([0, 1, 2], [1.0, 1.0, 1.0], label="bars")
    ax.set_ylim(0, 1.05)
    ax.legend(loc="upper right")
    assert legend_overlaps(fig)[0]["bars"] >= 1
    plt.close(fig)


def _heatmap(color):
    fig, ax = plt.subplots(figsize=(3, 3))
    grid = np.array([[0.0, 0.5], [0.9, 1.0]])
    im = ax.imshow(grid, origin="lower", cmap="magma", vmin=0, vmax=1)
    for i in range(2):
        for j in range(2):
            ax.text(j, i, f"{grid[i, j]:.1f}", ha="center", va="center",
                    color=color if color else readable_on(im.to_rgba(grid[i, j])))
    return fig


def test_white_labels_on_pale_cells_fail_and_labels_chosen_by_readable_on_pass():
    bad = low_contrast_texts(_heatmap("white"))
    assert {b["text"] for b in bad} >= {"1.0", "0.9"} and "0.0" not in {b["text"] for b in bad}
    assert all(b["contrast"] < 4.5 for b in bad)
    probs = figure_problems(_heatmap(None))
    assert probs["legend_overlaps"] == [] and probs["low_contrast"] == [] and probs["phone"]["label_px_phone"] > 0
    plt.close("all")


def test_the_gamma_axis_spaces_high_discounts_apart():
    from fb_core.plots.style import gamma_axis

    fig, ax = plt.subplots()
    gammas = [0.9, 0.95, 0.99, 0.995, 0.999]
    ax.plot(gammas, range(5), "o-")
    gamma_axis(ax, gammas)
    fig.canvas.draw()
    x = ax.transData.transform(np.column_stack([gammas, np.zeros(5)]))[:, 0]
    gaps = np.diff(x)
    assert gaps.min() > 0.3 * gaps.max()  # 0.995 -> 0.999 is no longer crushed against 0.9 -> 0.95
    assert [t.get_text() for t in ax.get_xticklabels()] == ["0.9", "0.95", "0.99", "0.995", "0.999"]
    plt.close(fig)


@pytest.mark.parametrize("title", ["claim 11", ""])
def test_a_forest_plot_of_two_rows_is_tall_enough_for_its_legend(title):
    """A forest plot's legend never runs into its x label: with two rows and four legend entries
    (claim 11's) the legend beside the axes used to. The legend is now one row under the x label
    (a plot of few parts is no longer as tall as a legend beside it). Untitled (the claims page:
    its heading names the claim) it is shorter, and its x label and legend still fit inside it."""
    import matplotlib.pyplot as plt

    from fb_core.plots.claims import forest

    rows = [{"part": "(1)", "what": "d 50, horizon 975 vs 995", "rung": rung, "outcome": outcome,
             "s_lower": lo, "s_upper": hi, "s_effect": (lo + hi) / 2}
            for rung, outcome, lo, hi in (("reduced", "undecided", -0.5, 4.4), ("long", "for", 0.7, 2.6))]
    fig = forest(rows, title)
    fig.canvas.draw()
    ax = fig.axes[0]
    legend = fig.legends[0].get_window_extent()
    xlabel = ax.xaxis.label.get_window_extent()
    assert legend.y1 <= xlabel.y0, (legend, xlabel)  # under the x label, not over it
    assert legend.y0 >= 0 and xlabel.y1 <= fig.bbox.height, (xlabel, legend, fig.bbox)
    assert legend.x0 >= 0 and legend.x1 <= fig.bbox.width, (legend, fig.bbox)  # one row that fits the width
    plt.close(fig)


def test_forest_labels_tell_the_parts_of_a_rung_apart_and_keep_to_their_width():
    """Claim 13's parts share their words and differ in k and checkpoint: cut at 38 characters
    every label read "large-maze: coverage not much affected". Each part's label now names its
    groups where two parts of a rung would read the same, keeps the words' distinguishing end,
    never cuts "[5, 10]" in two, and fits its width."""
    import matplotlib.pyplot as plt

    from fb_core.plots.claims import LABEL_WIDTH, forest, part_label

    words = "large-maze: coverage not much affected at {:,} base steps (random k = 1: {} %)"
    rows = [{"part": f"({i + 1})", "what": words.format(b, share), "a": f"k={k}", "b": "k=1", "rung": "long",
             "outcome": "undecided", "s_lower": -1.0, "s_upper": 0.5, "s_effect": -0.2}
            for i, (k, (b, share)) in enumerate((k, c) for k in (3, 10) for c in ((6000, 25), (15000, 50)))]
    rows.append({"part": "(1)", "what": "gamma 0.95, d 50: k=10 beats k=1 (below)", "a": "k=10", "b": "k=1",
                 "rung": "reduced", "outcome": "for", "s_lower": 0.1, "s_upper": 0.9, "s_effect": 0.5})
    fig = forest(rows, "claim 13")
    labels = [t.get_text() for t in fig.axes[0].get_yticklabels()]
    plt.close(fig)
    assert labels[:4] == ["(1) k=3 vs k=1: \u2026 at 6,000 base steps, long", "(2) k=3 vs k=1: \u2026 at 15,000 base steps, long",
                          "(3) k=10 vs k=1: \u2026 at 6,000 base steps, long", "(4) k=10 vs k=1: \u2026 at 15,000 base steps, long"]
    assert labels[4] == "(1) gamma 0.95, d 50: k=10 beats k=1 (below), reduced"  # alone on its rung: its words whole
    long = "gamma 0.95, d 50: k=3 outside [5, 10] no better than k=10"
    assert part_label(long, "k=3", "k=10") == "gamma 0.95, d 50: \u2026 no better than k=10"
    assert part_label(long, "k=3", "k=10", named=True) == "k=3 vs k=10: \u2026 no better than k=10"
    for what in (long, words.format(6000, 25), "x" * 90):
        for named in (False, True):
            label = part_label(what, "k=20", "k=10", named)
            assert len(label) <= LABEL_WIDTH + 2 and label.strip("\u2026 ").rstrip(":"), label


def test_texts_that_run_into_each_other_are_found():
    """A tick label running into a cell's value (Fig. 7's "-0.092"), a checkpoint label into a
    title: two texts whose extents overlap. Texts apart are not reported."""
    from fb_core.plots.legibility import text_overlaps

    fig, ax = plt.subplots(figsize=(3, 2))
    ax.set_title("coverage at checkpoints")
    ax.text(0.5, 1.0, "6,000 steps", transform=ax.transAxes, ha="center", va="bottom")  # into the title
    ax.text(0.1, 0.1, "apart", transform=ax.transAxes)
    found = text_overlaps(fig)
    assert {frozenset((f["a"], f["b"])) for f in found} == {frozenset(("coverage at checkpoints", "6,000 steps"))}
    plt.close(fig)
