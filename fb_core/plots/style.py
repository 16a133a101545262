"""The shared look of every figure."""

from __future__ import annotations

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np

RC = {
    "figure.dpi": 100,
    "savefig.dpi": 150,
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 7,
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


def heatmap_panel(ax, grid, star, power: float = 0.35, extent=None) -> None:
    """An SR or Q map of the cover figures: values clipped at 0 (a truncated SVD can go
    negative), a power norm on the panel's own scale (so the immediate term of the SR does not
    hide the spread of the future occupancy), walls (NaN) grey, a red star at `star` (x, y)."""
    from matplotlib import colors

    vals = np.clip(np.asarray(grid, float), 0, None)
    top = float(np.nanmax(vals)) if np.isfinite(vals).any() else 1.0
    cmap = plt.get_cmap("viridis").with_extremes(bad="0.6")  # walls grey
    ax.imshow(np.ma.masked_invalid(vals), origin="lower", cmap=cmap, interpolation="nearest", extent=extent,
              norm=colors.PowerNorm(power, vmin=0.0, vmax=max(top, 1e-12)))
    ax.plot(*star, marker="*", color="red", ms=12, mec="white")
    ax.set_xticks([])
    ax.set_yticks([])


def cover_grid(columns, start, goal, kind: str, power: float = 0.35, extent=None):
    """The 2 x n grid of the cover figures (fig:cover_full): for each column (a mapping with
    title, label, sr, q) the SR map with a star at `start` (top) and the Q map with a star at
    `goal` (bottom); `kind` ('discrete' | 'continuous') labels the rows."""
    fig, axes = figure(2, len(columns), width=2.5, height=2.5)
    for j, col in enumerate(columns):
        for i, (grid, star, name) in enumerate(((col["sr"], start, "SR"), (col["q"], goal, "Q"))):
            ax = axes[i, j]
            heatmap_panel(ax, grid, star, power, extent=extent)
            if i == 0:
                ax.set_title(f"{col['title']}\n{col['label']}", fontsize=7)
            if j == 0:
                ax.set_ylabel(f"{kind} {name}")
    fig.tight_layout()
    return fig
