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
# # Fig. 7: Return heatmaps
# <small>paper label: fig:k_z_gamma_heatmap</small>
#
# Heatmaps of the mean final episodic return over seeds: (a) $k \times d$ at the default
# $\gamma$; (b) $k \times \gamma$ at the default $d$. A blank cell was not trained in this
# profile (the reduced profile trains a sparse set of points; the hyperparameters page lists
# them); the table below gives every cell's seeds and interval.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import provenance, show_departures, show_figure, show_header, show_paper_here, show_summary
from fb_core.experiments import get_profile
from fb_core.plots.continuous import heatmaps

LABEL = "fig:k_z_gamma_heatmap"
prof = get_profile(profile)
rows = figure_table(LABEL, profile, train_missing=True)
show_header(LABEL, profile)
show_figure(heatmaps(rows, prof.figure_defaults), rows, heatmaps, name="continuous_heatmaps", profile=profile,
            interval="each cell is the mean over the seeds (intervals in the table below)")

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
state = [r for r in rows if r["obs"] == "state"]
show_summary(state, ["gamma", "d", "k"], ("episodic_return",))
provenance("continuous_heatmaps", profile, rows)
