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
# # Every run at once: parallel coordinates (fig:supplement-parallel_plot)
#
# **Claims 5 and 8**: parallel coordinates from $k$, $\gamma$ and $d$ to the final episodic
# return, one line per run (each seed its own line), coloured by the return: $k = 1$ or
# $\gamma = 0.999$ gives a poor return in most combinations. The axes show the values this
# profile trained, evenly spaced.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.claims import continuous_claims
from fb_core.booktools import provenance, show_claims, show_figure, show_header
from fb_core.experiments import FIGURES, get_profile
from fb_core.plots.continuous import parallel_plot

LABEL = "fig:supplement-parallel_plot"
prof = get_profile(profile)
rows = figure_table(LABEL, profile, train_missing=True)
show_header(LABEL, profile)
show_figure(parallel_plot(rows, prof.figure_defaults), rows, parallel_plot, name="continuous_parallel",
            profile=profile, interval=None)

# %% [markdown]
# ## Verdicts

# %%
show_claims(continuous_claims(None, profile, claims=FIGURES[LABEL].claims))
provenance("continuous_parallel", profile, rows)
