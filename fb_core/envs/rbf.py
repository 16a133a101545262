"""Radial-basis-function encoding of a position (x, y) (docs/pointmaze.md, "State
observations: RBF features"; after Touati & Ollivier 2021): a grid of n x n Gaussian centres laid over the arena
rescaled to the unit
square (spacing 1 / (n - 1), 0.05 for n = 21), bandwidth equal to the spacing, features
exp(-||u - mu_k||^2 / (2 sigma^2)) normalised to sum to 1. Features below 1e-6 are set to 0
(then renormalised): the far-away centres would otherwise underflow to subnormal floats,
which made the matrix products downstream 2.6x slower in a probe on this machine."""

from __future__ import annotations

import torch
from torch import nn

from fb_core.errors import UsageError


class RBFEncoder(nn.Module):
    """(..., 2) positions -> (..., n_per_axis ** 2) features summing to 1.

    Args:
        bounds: (xmin, xmax, ymin, ymax) of the arena (``PointMaze.bounds``).
        n_per_axis: centres per axis (21 gives the reference's 441 features).
        sigma: bandwidth on the unit square (default: the grid spacing).
        threshold: features below it are zeroed.
    """

    def __init__(self, bounds, n_per_axis: int = 21, sigma: float | None = None, threshold: float = 1e-6):
        super().__init__()
        xmin, xmax, ymin, ymax = (float(b) for b in bounds)
        if not (xmax > xmin and ymax > ymin):
            raise UsageError(f"invalid bounds {tuple(bounds)!r}: need xmin < xmax and ymin < ymax")
        if int(n_per_axis) < 2:
            raise UsageError(f"invalid n_per_axis {n_per_axis!r}: must be an integer >= 2")
        self.n_per_axis = int(n_per_axis)
        self.sigma = float(sigma) if sigma is not None else 1.0 / (self.n_per_axis - 1)
        self.threshold = float(threshold)
        self.out_dim = self.n_per_axis**2
        self.register_buffer("low", torch.tensor([xmin, ymin]), persistent=False)  # (2,)
        self.register_buffer("span", torch.tensor([xmax - xmin, ymax - ymin]), persistent=False)  # (2,)
        self.register_buffer("centres", torch.linspace(0.0, 1.0, self.n_per_axis), persistent=False)  # (n,)

    def forward(self, xy: torch.Tensor) -> torch.Tensor:
        u = (xy - self.low.to(xy.dtype)) / self.span.to(xy.dtype)  # (..., 2) on the unit square
        d = u[..., None] - self.centres.to(xy.dtype)  # (..., 2, n)
        e = torch.exp(-(d * d) / (2 * self.sigma**2))  # (..., 2, n): the Gaussian is separable
        e = e / e.sum(dim=-1, keepdim=True)
        e = torch.where(e < self.threshold, torch.zeros_like(e), e)
        f = e[..., 0, :, None] * e[..., 1, None, :]  # (..., n, n): x index first
        f = torch.where(f < self.threshold, torch.zeros_like(f), f)
        f = f / f.sum(dim=(-2, -1), keepdim=True)
        return f.flatten(-2)  # (..., n * n)

    def extra_repr(self) -> str:
        return f"n_per_axis={self.n_per_axis}, sigma={self.sigma:.4g}, out_dim={self.out_dim}"
