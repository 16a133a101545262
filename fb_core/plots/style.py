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
