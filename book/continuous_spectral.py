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
# # Fig. 2 (bottom): Spectra of FB
# <small>paper label: fig:spectral_analysis (continuous row)</small>
#
# The spectral metrics of the exact successor representation (discrete page), computed on
# the learned one, $F B^\top$, at the end of training: against $k$ on the default slice and
# against $\gamma$ at $k = 1$.
#
# The metric (paper, appendix "Spectral Metrics"; the trainer's diagnostics): on replay
# transitions collected by the training exploration protocol and one random $z$ shared by
# all rows, $\hat M_{ij} = F(s_i, a_i, z)^\top B(s'_j)$; each row is softmax-normalised to
# sum to $1 / (1 - \gamma)$; from its singular values $\sigma$, the stable rank
# $\sum_i \sigma_i^2 / \sigma_1^2$ and the entropy of $p_i = \sigma_i^2 / \sum_j \sigma_j^2$
# divided by its maximum. The first panel shows the normalised singular values
# $\sigma_i / \sigma_1$ for each $k$ (mean over seeds), recomputed from each final model on
# its saved replay transitions (for runs imported from a results bundle: the singular values
# the exporter computed from that model and replay with the same function).

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table, select
from fb_core.analysis.models import add_spectra
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import provenance, show_departures, show_figure, show_header, show_paper_here, show_summary
from fb_core.experiments import get_profile
from fb_core.plots.continuous import spectral_continuous

LABEL = "fig:spectral_analysis"
fd = get_profile(profile).figure_defaults
rows = figure_table(LABEL, profile, train_missing=True)
rows = add_spectra(None, rows)  # singular values of F B^T from each saved model (a bundle's spectrum.json)
show_header(LABEL, profile)
show_figure(spectral_continuous(rows, fd), rows, spectral_continuous, name="continuous_spectral", profile=profile)

# %% [markdown]
# ## Paper / Here

# %%
show_paper_here(figure_verdicts(LABEL, profile))

# %% [markdown]
# ## Departures from the paper

# %%
show_departures(profile, LABEL, rows)

# %% [markdown]
# ## The numbers

# %%
state = [r for r in rows if r["obs"] == "state" and r["env"] == fd["env"]]
show_summary(select(state, gamma=float(fd["gamma"]), d=fd["d"]), ["k"], ("stable_rank", "spectral_entropy"),
             caption=f"against k (gamma {fd['gamma']}, d {fd['d']})")
show_summary(select(state, k=1, d=fd["d"]), ["gamma"], ("stable_rank", "spectral_entropy"),
             caption=f"against gamma (k = 1, d {fd['d']})")
provenance("continuous_spectral", profile, rows)
