"""Tidy tables of discrete spectra over k and gamma (nominal gamma: the k-repeat MDP's discount)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from fb_core import validate
from fb_core.discrete.gridworld import DEFAULT_RESOLUTION, DEFAULT_SLIP, make_grid_mdp, uniform_policy
from fb_core.discrete.spectra import spectrum
from fb_core.discrete.sr import (
    effective_discount,
    effective_horizon,
    policy_transition,
    repeat_transitions,
    successor_representation,
)


@dataclass(frozen=True)
class SpectraRow:
    """The spectrum of the SR of one (k, nominal gamma) on one gridworld."""

    env: str
    resolution: int
    slip: float
    k: int
    gamma: float  # nominal discount (of the k-repeat MDP)
    gamma_eff: float  # gamma^(1/k), per base step
    horizon_eff: float  # 1 / (1 - gamma_eff), base steps
    num_states: int
    num_actions: int
    stable_rank: float
    nse: float  # normalised spectral entropy
    singular_values: np.ndarray  # all, descending

    def as_json(self) -> dict:
        out = {f: getattr(self, f) for f in self.__dataclass_fields__}
        out["singular_values"] = self.singular_values.tolist()
        return out


def sr_spectrum(env="four-rooms", k=1, gamma=0.95, resolution=DEFAULT_RESOLUTION, slip=DEFAULT_SLIP) -> SpectraRow:
    return spectra_table(env, [k], [gamma], resolution, slip)[0]


def spectra_table(
    env="four-rooms", ks=(1,), gammas=(0.95,), resolution=DEFAULT_RESOLUTION, slip=DEFAULT_SLIP
) -> list[SpectraRow]:
    """Spectra of M = (I - gamma P~^pi)^-1 (uniform policy) for every k in ks and gamma in gammas.
    P_a^k and P~^pi are computed once per k. Exact linear algebra, so each table is computed
    once per process (a book page judges every rung, and the rungs share their discrete
    settings); each call gets rows of its own (their arrays copied)."""
    ks = [validate.positive_int("k", k) for k in ks]
    gammas = [validate.discount(g) for g in gammas]
    key = (env, tuple(ks), tuple(gammas), resolution, slip)
    if key not in _SPECTRA:
        _SPECTRA[key] = _spectra_table(env, ks, gammas, resolution, slip)
    return [dataclasses.replace(r, singular_values=r.singular_values.copy()) for r in _SPECTRA[key]]


_SPECTRA: dict[tuple, list[SpectraRow]] = {}  # spectra_table's rows by its arguments


def _spectra_table(env, ks, gammas, resolution, slip) -> list[SpectraRow]:
    mdp = make_grid_mdp(env, resolution, slip)
    pi = uniform_policy(mdp)
    rows = []
    for k in ks:
        Pt = policy_transition(repeat_transitions(mdp.P, k), pi)
        for g in gammas:
            sp = spectrum(successor_representation(Pt, g))
            rows.append(
                SpectraRow(
                    env=env,
                    resolution=mdp.resolution,
                    slip=mdp.slip,
                    k=k,
                    gamma=g,
                    gamma_eff=effective_discount(g, k),
                    horizon_eff=effective_horizon(g, k),
                    num_states=mdp.num_states,
                    num_actions=mdp.num_actions,
                    stable_rank=sp.stable_rank,
                    nse=sp.nse,
                    singular_values=sp.singular_values,
                )
            )
    return rows


@dataclass(frozen=True)
class CoverColumn:
    """One column of the discrete half of fig:cover_full."""

    title: str  # column title as in the paper
    label: str  # the settings in words, including which gamma
    sr: np.ndarray  # (rows, cols) SR row of the start state (NaN on walls)
    q: np.ndarray  # (rows, cols) Q for the goal, mean over actions (NaN on walls)


def cover_columns(settings) -> tuple[list[CoverColumn], tuple[float, float], tuple[float, float]]:
    """The four columns (Baseline, Low-Rank, High gamma, Temp. Abs.) and the start and goal
    positions on the fine grid (col, row) for the star markers."""
    from fb_core.discrete.spectra import truncated_svd
    from fb_core.discrete.sr import q_grid, sr_row_grid

    mdp = make_grid_mdp(settings.env, settings.resolution, settings.slip)
    pi = uniform_policy(mdp)
    start = mdp.state_of_maze_cell(*settings.start_cell)
    goal = mdp.state_of_maze_cell(*settings.goal_cell)
    g = settings.gamma_default
    P1 = policy_transition(repeat_transitions(mdp.P, 1), pi)
    Pk = policy_transition(repeat_transitions(mdp.P, settings.k_default), pi)
    M_base = successor_representation(P1, g)
    variants = [
        ("Baseline", f"k = 1, gamma = {g}", M_base),
        ("Low-Rank", f"k = 1, gamma = {g}, SVD rank {settings.low_rank}", truncated_svd(M_base, settings.low_rank)),
        ("High gamma", f"k = 1, gamma = {settings.gamma_high}", successor_representation(P1, settings.gamma_high)),
        (
            "Temp. Abs.",
            f"k = {settings.k_default}, gamma = {g} "
            f"(nominal; gamma_eff = {effective_discount(g, settings.k_default):.4f})",
            successor_representation(Pk, g),
        ),
    ]
    cols = [CoverColumn(t, lab, sr_row_grid(M, mdp, start), q_grid(M, mdp, goal)) for t, lab, M in variants]
    pos = lambda s: (float(mdp.cells[s, 1]), float(mdp.cells[s, 0]))  # noqa: E731 (x = col, y = row)
    return cols, pos(start), pos(goal)


def entropy_trend_text(rows: list[SpectraRow]) -> str:
    """One sentence on how the normalised spectral entropy moves from the smallest to the largest
    k at each nominal gamma of `rows`: falls at every step of k, falls overall with a rise at
    some step, or rises overall (against claim 1, which says it falls with k)."""
    by_gamma: dict[float, list[SpectraRow]] = {}
    for r in rows:
        by_gamma.setdefault(r.gamma, []).append(r)
    falls, bumpy, rises = [], [], []
    for g in sorted(by_gamma):
        series = [r.nse for r in sorted(by_gamma[g], key=lambda r: r.k)]
        if len(series) < 2:
            continue
        span = f"gamma {g:g} ({series[0]:.3f} at the smallest k, {series[-1]:.3f} at the largest)"
        if all(b < a for a, b in zip(series, series[1:])):
            falls.append(f"{g:g}")
        elif series[-1] < series[0]:
            bumpy.append(span)
        else:
            rises.append(span)
    bits = [f"falls with every step of k at gamma {', '.join(falls)}"] if falls else []
    if bumpy:
        bits.append(f"falls overall but rises at some step of k at {'; '.join(bumpy)}")
    if rises:
        bits.append(f"rises overall, against claim 1's direction, at {'; '.join(rises)}")
    return "The normalised spectral entropy " + "; it ".join(bits) + "." if bits else "No gamma has two k values."
