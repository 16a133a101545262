"""Discrete MDPs: gridworlds from the shared maps, action repetition, the exact SR, its spectra
and the paper's theory bounds."""

from fb_core.discrete.gridworld import (
    ACTION_NAMES,
    ACTIONS,
    DEFAULT_RESOLUTION,
    DEFAULT_SLIP,
    GridMDP,
    make_grid_mdp,
    uniform_policy,
)
from fb_core.discrete.spectra import Spectrum, singular_values, spectral_entropy, spectrum, stable_rank, truncated_svd
from fb_core.discrete.sr import (
    effective_discount,
    effective_horizon,
    policy_transition,
    q_grid,
    repeat_transitions,
    sr_row_grid,
    state_occupancy,
    successor_representation,
)
from fb_core.discrete.analysis import SpectraRow, spectra_table, sr_spectrum
from fb_core.discrete.theory import BoundCheck, check_bounds, eigen

__all__ = [
    "ACTIONS",
    "ACTION_NAMES",
    "DEFAULT_RESOLUTION",
    "DEFAULT_SLIP",
    "GridMDP",
    "make_grid_mdp",
    "uniform_policy",
    "Spectrum",
    "singular_values",
    "spectral_entropy",
    "spectrum",
    "stable_rank",
    "truncated_svd",
    "effective_discount",
    "effective_horizon",
    "policy_transition",
    "q_grid",
    "repeat_transitions",
    "sr_row_grid",
    "state_occupancy",
    "successor_representation",
    "SpectraRow",
    "spectra_table",
    "sr_spectrum",
    "BoundCheck",
    "check_bounds",
    "eigen",
]
