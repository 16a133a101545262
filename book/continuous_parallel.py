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
# # Fig. 8: Parallel coordinates
# <small>paper label: fig:supplement-parallel_plot</small>
#
# Parallel coordinates from $k$, $\gamma$ and $d$ to the final episodic return, one line
# per run (each seed its own line), coloured by the return. The axes show the values this
# profile trained, evenly spaced.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import provenance, show_departures, show_figure, show_header, show_paper_here
from fb_core.experiments import get_profile
from fb_core.plots.continuous import parallel_plot

LABEL = "fig:supplement-parallel_plot"
prof = get_profile(profile)
rows = figure_table(LABEL, profile, train_missing=True)
show_header(LABEL, profile)
show_figure(parallel_plot(rows, prof.figure_defaults), rows, parallel_plot, name="continuous_parallel",
            profile=profile, interval=None)

# %% [markdown]
# ## Paper / Here

# %%
show_paper_here(figure_verdicts(LABEL, profile))

# %% [markdown]
# ## Departures from the paper

# %%
show_departures(profile, LABEL, rows)
provenance("continuous_parallel", profile, rows)
