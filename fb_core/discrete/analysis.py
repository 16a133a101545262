"""Tidy tables of discrete spectra over k and gamma (nominal gamma: the k-repeat MDP's discount)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fb_core import validate
from fb_core.discrete.gridworld import DEFAULT_RESOLUTION, DEFAULT_SLIP, make_grid_mdp, uniform_policy
from fb_core.discrete.spectra import spectrum
from fb_core.discrete.sr import effective_discount, effective_horizon, policy_transition, repeat_transitions, successor_representation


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


def spectra_table(env="four-rooms", ks=(1,), gammas=(0.95,), resolution=DEFAULT_RESOLUTION, slip=DEFAULT_SLIP) -> list[SpectraRow]:
    """Spectra of M = (I - gamma P~^pi)^-1 (uniform policy) for every k in ks and gamma in gammas.
    P_a^k and P~^pi are computed once per k."""
    ks = [validate.positive_int("k", k) for k in ks]
    gammas = [validate.discount(g) for g in gammas]
    mdp = make_grid_mdp(env, resolution, slip)
    pi = uniform_policy(mdp)
    rows = []
    for k in ks:
        Pt = policy_transition(repeat_transitions(mdp.P, k), pi)
        for g in gammas:
            sp = spectrum(successor_representation(Pt, g))
            rows.append(
                SpectraRow(
                    env=env, resolution=mdp.resolution, slip=mdp.slip, k=k, gamma=g,
                    gamma_eff=effective_discount(g, k), horizon_eff=effective_horizon(g, k),
                    num_states=mdp.num_states, num_actions=mdp.num_actions,
                    stable_rank=sp.stable_rank, nse=sp.nse, singular_values=sp.singular_values,
                )
            )
    return rows
