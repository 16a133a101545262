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
            ax.text(
                j,
                i,
                f"{grid[i, j]:.1f}",
                ha="center",
                va="center",
                color=color if color else readable_on(im.to_rgba(grid[i, j])),
            )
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
