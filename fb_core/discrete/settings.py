"""The discrete pages' settings per profile (data, not code paths).

The discrete SR is exact, so the profiles differ only in grid resolution: `reduced` uses the
default resolution, `full` a finer grid (the book's spectra page prints the number of states
of each)."""

from __future__ import annotations

from dataclasses import dataclass

from fb_core import validate
from fb_core.discrete.gridworld import DEFAULT_RESOLUTION, DEFAULT_SLIP


@dataclass(frozen=True)
class DiscreteSettings:
    env: str = "four-rooms"  # the paper's discrete figures use Four-Rooms
    resolution: int = DEFAULT_RESOLUTION  # grid cells per maze cell
    slip: float = DEFAULT_SLIP  # probability of a uniformly random action
    ks: tuple[int, ...] = (1, 3, 5, 10, 20, 50)  # the k values named in the paper's text
    gammas: tuple[float, ...] = (0.9, 0.95, 0.99, 0.999)  # nominal discounts; the paper names 0.95 and 0.999
    k_default: int = 10  # the paper's default k
    gamma_default: float = 0.95  # the paper's default gamma
    low_rank: int = 4  # rank of the truncated SVD of the cover figure's Low-Rank column
    gamma_high: float = 0.999  # the cover figure's High-gamma column
    start_cell: tuple[int, int] = (1, 1)  # maze cell of the SR row's start (bottom-left room)
    goal_cell: tuple[int, int] = (7, 7)  # maze cell of the Q row's goal (top-right room)
    theory_resolution: int = 1  # the theory page's grid (eigen-decompositions of S|A| x S|A| matrices)
    theory_gamma: float = 0.95  # base discount of the theory page (the k-repeat MDP uses gamma^k)
    theory_ks: tuple[int, ...] = (1, 2, 3, 5, 10, 20, 50)
    theory_ds: tuple[int, ...] = (2, 4, 8, 16, 32)  # d = 2 < |A| shows where the lemma is vacuous
    realisation_ds: tuple[int, ...] = (8, 16, 32)  # the exact-SR page's tabular FB: embedding sizes d
    realisation_ks: tuple[int, ...] = (1,)  # ... and action repeats k
    realisation_steps: int = 2000  # ... Adam steps of 512 transitions per point


PROFILES: dict[str, DiscreteSettings] = {
    "reduced": DiscreteSettings(),
    "extended": DiscreteSettings(),  # the exact SR costs seconds: the extended rung changes only training
    "long": DiscreteSettings(),  # likewise the long rung
    "full": DiscreteSettings(
        resolution=3,
        theory_resolution=2,
        realisation_ds=(4, 8, 16, 32, 64),
        realisation_ks=(1, 5),
        realisation_steps=6000,
    ),
}

PROFILE_NAMES = tuple(PROFILES)


def discrete_settings(profile: str) -> DiscreteSettings:
    return PROFILES[validate.choice("profile", profile, PROFILE_NAMES)]
