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
# # Fig. 9: Training curves
# <small>paper label: fig:supplement-training</small>
#
# Episodic return and success rate during training: (a) $k = 1$ at the default $\gamma$
# with several $d$; (b) $k = 1$ at the default $d$ with several $\gamma$; (c) the default
# $\gamma$ and $d$ with several $k$. Lines: the mean over seeds at each evaluation (50
# episodes with random start and goal cells, the same for every run); bands: the seed
# interval (the caption says how it was made); dashed: the random-action baseline of the
# same $k$.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import curves_table, figure_table
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import provenance, show_departures, show_figure, show_header, show_paper_here
from fb_core.experiments import get_profile
from fb_core.plots.continuous import training_curves

LABEL = "fig:supplement-training"
prof = get_profile(profile)
rows = figure_table(LABEL, profile, train_missing=True)
curves = curves_table(None, profile, [LABEL])
show_header(LABEL, profile)
show_figure(training_curves(curves, prof.figure_defaults), curves,
            "Episodic return during training: (a) k = 1 at the default gamma with several d, (b) k = 1 at the default "
            "d with several gamma, (c) the default gamma and d with several k; dashed: the random-action baseline of "
            "the same k.", name="continuous_training", profile=profile)

# %%
show_figure(training_curves(curves, prof.figure_defaults, "success_rate"), curves,
            "Success rate during training: (a) k = 1 at the default gamma with several d, (b) k = 1 at the default d "
            "with several gamma, (c) the default gamma and d with several k; dashed: the random-action baseline of "
            "the same k.", name="continuous_training_success", profile=profile)

# %% [markdown]
# ## Paper / Here
# The claims this figure carries, judged on the values of its runs at the end of training
# (the curves' last evaluation):

# %%
show_paper_here(figure_verdicts(LABEL, profile))

# %% [markdown]
# ## Departures from the paper

# %%
show_departures(profile, LABEL, rows)

# %% [markdown]
# ## The same curves up the budget ladder
#
# Success during training at the default slice for every profile of the ladder (reduced,
# extended, full) whose runs are all in the store, one line style per profile: whether a
# longer budget continues the short curves, and whether the order of the $k$ changes with
# training.

# %%
from fb_core.analysis.claims_report import complete_profiles
from fb_core.plots.continuous import ladder_curves

present = [p for p in complete_profiles(None) if p != profile] + [profile]
ladder = [{**r, "profile": p} for p in present for r in curves_table(None, p, [LABEL])]
show_figure(ladder_curves(ladder, prof.figure_defaults), ladder,
            "Success rate during training at the default gamma and d, every k, for each profile whose runs are "
            "complete (line style: reduced solid, extended dashed, full dotted).", name="continuous_training_ladder",
            profile=profile)
provenance("continuous_training", profile, rows)
