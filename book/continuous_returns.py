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
# # Fig. 4: Return against k, d and gamma
# <small>paper label: fig:abtations_k_vs_z_vs_gamma (the typo is the paper's)</small>
#
# Final episodic return on Four-Rooms, state inputs: (a) against the action repeat $k$ on
# the default slice of $\gamma$ and $d$; (b) against $k$ for several embedding dimensions
# $d$; (c) against $k$ for several nominal discounts $\gamma$. Bars: the mean over seeds;
# dots: the seeds; the dashed grey tick: the random-action baseline of that $k$ (uniform
# random actions held for $k$ steps, on the same evaluation episodes), which separates what
# the representation adds from what repetition reaches by exploring further. A profile
# trains only the points it lists, so panels (b) and (c) show the points that carry a
# claim, not the paper's full grids.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table, select
from fb_core.analysis.intervals import summarise
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import (provenance, show_departures, show_figure, show_header, show_paper_here, show_summary,
                               show_table)
from fb_core.experiments import get_profile
from fb_core.plots.continuous import return_ablations

LABEL = "fig:abtations_k_vs_z_vs_gamma"
fd = get_profile(profile).figure_defaults
rows = figure_table(LABEL, profile, train_missing=True)
show_header(LABEL, profile)
show_figure(return_ablations(rows, fd), rows, return_ablations, name="continuous_returns", profile=profile)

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
# Panel (a): return, success rate, the random-action baseline of each $k$ and the share of
# free cells the training data visited (coverage).

# %%
state = [r for r in rows if r["obs"] == "state" and r["env"] == fd["env"]]
default = select(state, gamma=float(fd["gamma"]), d=fd["d"])
show_summary(default, ["k"], ("episodic_return", "random_episodic_return", "success_rate", "random_success_rate", "coverage"),
             caption=f"gamma {fd['gamma']}, d {fd['d']}")

# %% [markdown]
# Every point of the figure (return):

# %%
show_table(summarise(state, ["gamma", "d", "k"], "episodic_return"), ["gamma", "d", "k"])
provenance("continuous_returns", profile, rows)
