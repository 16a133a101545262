"""The shared look of every figure."""

from __future__ import annotations

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np

#: Figure width in inches that fills the book's content column at 1280 px (about 690 px,
#: measured in headless Chromium, at figure.dpi 100): a figure is shown at its own size, so a
#: font of 10 to 11 pt is 14 to 15 px, the size of the page's small print.
PAGE_WIDTH = 6.9

RC = {
    "figure.dpi": 100,
    "savefig.dpi": 150,
    "font.size": 11,
    "axes.titlesize": 11,
    "axes.labelsize": 11,
    "xtick.labelsize": 10,
    "ytick.labelsize": 10,
    "legend.fontsize": 9.5,
    "figure.titlesize": 12,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "svg.hashsalt": "fb-core",
}


def apply() -> None:
    mpl.rcParams.update(RC)


def sequential(n: int, name: str = "viridis") -> list:
    """n colours along a sequential colormap (k, gamma and d sweeps)."""
    cmap = plt.get_cmap(name)
    return [cmap(x) for x in np.linspace(0.05, 0.9, max(n, 1))]


def figure(nrows: int = 1, ncols: int = 1, *, width: float = 3.0, height: float = 2.6, **kw):
    apply()
    return plt.subplots(nrows, ncols, figsize=(width * ncols, height * nrows), squeeze=False, **kw)


def panels(n: int, *, ncols: int = 2, height: float = 3.0, first_wide: bool = False, last_wide: bool = False):
    """A page-wide figure with `n` panels in rows of `ncols` (2 x 2 for four); with
    first_wide, panel 0 takes the whole first row; with last_wide, the last panel takes the
    whole last row (three panels in two columns without an empty slot). Returns
    (fig, [ax0, ax1, ...])."""
    apply()
    wide = int(first_wide) + int(last_wide and n > 1)
    rest = n - wide
    rows = wide + -(-rest // ncols)
    fig = plt.figure(figsize=(PAGE_WIDTH, height * rows), layout="constrained")
    gs = fig.add_gridspec(rows, ncols)
    axes = []
    if first_wide:
        axes.append(fig.add_subplot(gs[0, :]))
    for i in range(rest):
        r, c = divmod(i, ncols)
        axes.append(fig.add_subplot(gs[r + (1 if first_wide else 0), c]))
    if last_wide and n > 1:
        axes.append(fig.add_subplot(gs[rows - 1, :]))
    return fig, axes


def heatmap_panel(ax, grid, star, power: float = 0.35, extent=None) -> None:
    """An SR or Q map of the cover figures: values clipped at 0 (a truncated SVD can go
    negative), a power norm on the panel's own scale (so the immediate term of the SR does not
    hide the spread of the future occupancy), walls (NaN) grey, a red star at `star` (x, y)."""
    from matplotlib import colors

    vals = np.clip(np.asarray(grid, float), 0, None)
    top = float(np.nanmax(vals)) if np.isfinite(vals).any() else 1.0
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.6")  # walls grey
    ax.imshow(
        np.ma.masked_invalid(vals),
        origin="lower",
        cmap=cmap,
        interpolation="nearest",
        extent=extent,
        norm=colors.PowerNorm(power, vmin=0.0, vmax=max(top, 1e-12)),
    )
    ax.plot(*star, marker="*", color="red", ms=12, mec="white")
    ax.set_xticks([])
    ax.set_yticks([])


def _wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(str(text), width))


def cover_grid(columns, start, goal, kind: str, power: float = 0.35, extent=None):
    """The 2 x n grid of the cover figures (fig:cover_full): for each column (a mapping with
    title, label, sr, q) the SR map with a star at `start` (top) and the Q map with a star at
    `goal` (bottom); `kind` ('discrete' | 'continuous') labels the rows."""
    fig, axes = figure(
        2, len(columns), width=PAGE_WIDTH / max(len(columns), 1), height=PAGE_WIDTH / max(len(columns), 1) + 0.2
    )
    for j, col in enumerate(columns):
        for i, (grid, star, name) in enumerate(((col["sr"], start, "SR"), (col["q"], goal, "Q"))):
            ax = axes[i, j]
            heatmap_panel(ax, grid, star, power, extent=extent)
            if i == 0:
                ax.set_title(f"{col['title']}\n{_wrap(col['label'], 15)}", fontsize=9.5)
            if j == 0:
                ax.set_ylabel(f"{kind} {name}")
    fig.tight_layout()
    return fig


def gamma_axis(ax, gammas) -> None:
    """A discount on the x axis spaced by its horizon, -log10(1 - gamma), so that 0.99, 0.995 and
    0.999 stand apart as 0.9 and 0.95 do (on a linear axis the last three crowd together), with a
    tick at each of `gammas`."""
    import numpy as np

    def fwd(g):
        return -np.log10(np.clip(1.0 - np.asarray(g, dtype=float), 1e-12, None))

    def inv(y):
        return 1.0 - 10.0 ** (-np.asarray(y, dtype=float))

    ax.set_xscale("function", functions=(fwd, inv))
    gammas = sorted({float(g) for g in gammas})
    if gammas:
        ax.set_xticks(gammas, [f"{g:g}" for g in gammas])
        lo, hi = fwd(gammas[0]), fwd(gammas[-1])
        pad = 0.08 * max(hi - lo, 0.5)
        ax.set_xlim(inv(lo - pad), inv(hi + pad))
