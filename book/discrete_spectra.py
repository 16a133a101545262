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
# # Fig. 2 (top): Exact SR spectra
# <small>paper label: fig:spectral_analysis (discrete row)</small>
#
# The exact SR of the Four-Rooms gridworld under the uniform random policy, in the
# $k$-repeat MDP: $M = (I - \gamma \tilde P^\pi)^{-1}$ with
# $\tilde P^\pi((s,a),(s',a')) = P_a^k(s, s')\,\pi(a' \mid s')$ and $\gamma$ the **nominal**
# discount (of the $k$-repeat MDP). We compute all singular values of the
# $|S||A| \times |S||A|$ matrix over state-action pairs and the two effective-rank metrics
# of the paper's appendix "Spectral Metrics": the stable rank
# $\sum_i \sigma_i^2 / \sigma_1^2$ and the normalised spectral entropy
# $-\sum_i p_i \log p_i / \log \beta$, $p_i = \sigma_i^2 / \sum_j \sigma_j^2$, $\beta$ the
# number of singular values.
#
# **Choices the paper leaves open.** The map is the 9 x 9 Four-Rooms of the book's maps (a
# 7 x 7 interior, four 3 x 3 rooms, one door per wall); each maze cell is split into a
# square of grid cells (the resolution); four cardinal actions; a move into a wall stays
# put; with a probability (the slip) a uniformly random action replaces the chosen one.
# Without slip a deterministic move repeated more times than a room is wide always ends at
# the same wall, so that every large $k$ gives the same SR; the last table compares the two.
# The paper's $\gamma$ is 0.95; the other nominal discounts are the book's additions.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis.claims_discrete import claim1, claim2
from fb_core.booktools import provenance, show_figure, show_paper_here, show_table, show_text
from fb_core.discrete import spectra_table
from fb_core.discrete.analysis import entropy_trend_text
from fb_core.discrete.settings import discrete_settings
from fb_core.plots.discrete import spectral_analysis_discrete, spectra_records

s = discrete_settings(profile)
rows = spectra_table(s.env, s.ks, s.gammas, s.resolution, s.slip)
show_text(
    f"{s.env}, resolution {s.resolution}, slip {s.slip}: {rows[0].num_states} states x {rows[0].num_actions} "
    f"actions = {rows[0].num_states * rows[0].num_actions} state-action pairs, the size of the SR's side."
)
show_figure(
    spectral_analysis_discrete(rows, gamma_for_k=s.gamma_default, k_for_gamma=1),
    spectra_records(rows),
    spectral_analysis_discrete,
    name="discrete_spectra",
    profile=profile,
    interval="exact",
)

# %% [markdown]
# ## Paper / Here
# Claim 1 is judged at the paper's $\gamma$; the other series are reported in its numbers,
# not judged.

# %%
show_paper_here([claim1(rows, s.gamma_default), claim2(rows, s.gamma_default)])
show_text(entropy_trend_text(rows))
show_text(
    "Normalised spectral entropy from the smallest to the largest k, per nominal gamma: "
    + "; ".join(
        f"gamma {g:g}: "
        + ", ".join(f"{r.nse:.3f} (k={r.k})" for r in sorted((r for r in rows if r.gamma == g), key=lambda r: r.k))
        for g in sorted({r.gamma for r in rows})
    )
    + "."
)

# %% [markdown]
# ## The numbers
# Stable rank and normalised spectral entropy (NSE) for every $k$ and nominal $\gamma$, with
# the effective discount $\gamma_\text{eff} = \gamma^{1/k}$ and horizon.

# %%
show_table(
    [
        {
            "k": r.k,
            "gamma": r.gamma,
            "gamma_eff": r.gamma_eff,
            "horizon": r.horizon_eff,
            "stable rank": r.stable_rank,
            "NSE": r.nse,
        }
        for r in rows
    ],
    digits=5,
    caption=f"{s.env}, resolution {s.resolution}, slip {s.slip}, {rows[0].num_states} states x "
    f"{rows[0].num_actions} actions",
)

# %% [markdown]
# **Why the slip.** The stable rank at the two largest $k$, without slip and with the
# profile's slip:

# %%
sat = {slip: spectra_table(s.env, (20, 50), (s.gamma_default,), s.resolution, slip) for slip in (0.0, s.slip)}
show_table(
    [
        {"slip": slip, "stable rank at k = 20": v[0].stable_rank, "stable rank at k = 50": v[1].stable_rank}
        for slip, v in sat.items()
    ],
    digits=5,
)
provenance("discrete_spectra", profile)
