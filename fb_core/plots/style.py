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
