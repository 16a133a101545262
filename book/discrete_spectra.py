# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Spectra of the exact SR, discrete (fig:spectral_analysis, top row)
#
# The exact SR of the Four-Rooms gridworld under the uniform random policy, in the $k$-repeat
# MDP: $M = (I - \gamma \tilde P^\pi)^{-1}$ with
# $\tilde P^\pi((s,a),(s',a')) = P_a^k(s, s')\,\pi(a' \mid s')$ and $\gamma$ the **nominal**
# discount (of the $k$-repeat MDP). We compute all singular values of the
# $|S||A| \times |S||A|$ matrix and the two effective-rank metrics of the paper's appendix
# "Spectral Metrics": the stable rank $\sum_i \sigma_i^2 / \sigma_1^2$ and the normalised
# spectral entropy $-\sum_i p_i \log p_i / \log \beta$, $p_i = \sigma_i^2 / \sum_j \sigma_j^2$,
# $\beta$ the number of singular values.
#
# **Choices the paper leaves open.** The map is the 9 x 9 Four-Rooms of `fb_core.maps` (a
# 7 x 7 interior, four 3 x 3 rooms, one door per wall); each maze cell is split into
# `resolution` x `resolution` grid cells; four cardinal actions; a move into a wall stays put;
# with probability `slip` a uniformly random action replaces the chosen one. Without slip a
# deterministic move repeated more times than a room is wide always ends at the same wall, so
# every large $k$ gives the same SR (checked below); the slip keeps the $k$ sweep up to 50
# meaningful.

# %% tags=["parameters"]
profile = "reduced"

# %%
import numpy as np

from fb_core.booktools import provenance, show_figure, show_table
from fb_core.discrete import spectra_table
from fb_core.discrete.settings import discrete_settings
from fb_core.plots.discrete import spectral_analysis_discrete, spectra_records

s = discrete_settings(profile)
rows = spectra_table(s.env, s.ks, s.gammas, s.resolution, s.slip)
show_figure(spectral_analysis_discrete(rows, gamma_for_k=s.gamma_default, k_for_gamma=1), spectra_records(rows),
            spectral_analysis_discrete, name="discrete_spectra", profile=profile, interval="exact")

# %% [markdown]
# The table: stable rank and normalised spectral entropy (NSE) for every $k$ and nominal
# $\gamma$, with the effective discount $\gamma_\text{eff} = \gamma^{1/k}$ and horizon.

# %%
show_table([{"k": r.k, "gamma": r.gamma, "gamma_eff": r.gamma_eff, "horizon": r.horizon_eff,
             "stable rank": r.stable_rank, "NSE": r.nse} for r in rows], digits=5,
           caption=f"{s.env}, resolution {s.resolution}, slip {s.slip}, {rows[0].num_states} states x "
                   f"{rows[0].num_actions} actions")

# %% [markdown]
# **Why the slip.** Without it the SR stops changing once $k$ exceeds the room width:

# %%
sat = {slip: spectra_table(s.env, (20, 50), (s.gamma_default,), s.resolution, slip) for slip in (0.0, s.slip)}
show_table([{"slip": slip, "stable rank at k = 20": v[0].stable_rank, "stable rank at k = 50": v[1].stable_rank}
            for slip, v in sat.items()], digits=5)
provenance("discrete_spectra", profile)
