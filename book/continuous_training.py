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
# Episodic return (the share of the 50 evaluation tasks reached: the success rate) during training:
# (a) $k = 1$ at the default $\gamma$
# with several $d$; (b) $k = 1$ at the default $d$ with several $\gamma$; (c) the default
# $\gamma$ and $d$ with several $k$. Lines: the mean over seeds at each evaluation (50
# episodes with random start and goal cells, the same for every run); bands: the seed
# interval (the caption says how it was made); the horizontal line over a light band: the
# random floor of the curves' $k$ (random actions held $k$ steps, 2,000 episodes, 95 % Wilson
# interval), grey where a panel's curves share one $k$, else dashed in the $k$'s colour; where
# a map and $k$ have no committed floor, a dashed line without a band: the runs' own random
# actions on their 50 evaluation episodes.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import curves_table, figure_table
from fb_core.analysis.panels import figure_rows, ladder_panels, training_panels
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import show_departures, show_figure, show_header, show_paper_here, show_text
from fb_core.booktools.pages import close_figure_page, open_figure_page
from fb_core.experiments import get_profile
from fb_core.plots.continuous import training_curves

LABEL = "fig:supplement-training"
page = open_figure_page(LABEL, profile)  # trains what the rung this book regenerates lacks; says which rung leads
built, rung = page.built, page.rung  # the regenerated rung's runs; the longest rung with every run in the store
prof = get_profile(rung)
rows = figure_table(LABEL, rung)
curves = curves_table(None, rung, [LABEL])
show_header(LABEL, rung)
RETURN = (
    "Episodic return during training: (a) k = 1 at the default gamma with several d, (b) k = 1 at the default "
    "d with several gamma, (c) the default gamma and d with several k; the horizontal line over a light "
    "band: the random floor of the curves' k, random actions held k steps, 2,000 episodes, 95 % Wilson "
    "interval (grey where a panel's curves share one k, else dashed in the k's colour; where a map and k have "
    "no committed floor, a dashed line without a band: the runs' own random actions on their 50 evaluation "
    "episodes)."
)
drawn = figure_rows(training_panels(curves, prof.figure_defaults))  # the curves' rows: every point column fixed
show_figure(training_curves(curves, prof.figure_defaults), drawn, RETURN, name="continuous_training", profile=rung)

# %%
# the return is the success rate: the reward is 1 at the goal and the episode ends there
evals = [r for r in curves if r.get("episodic_return") is not None and r.get("success_rate") is not None]
same = sum(abs(r["episodic_return"] - r["success_rate"]) < 1e-12 for r in evals)
show_text(
    f"An episode's return is 1 when the agent reaches its goal and 0 otherwise (the reward is sparse and the "
    f"episode ends at the goal), so the mean return over the 50 evaluation episodes is the share of the tasks "
    f"reached, the success rate: the two agree in {same} of the {len(evals)} evaluations drawn above"
    + (
        ", so one figure shows both."
        if same == len(evals)
        else f"; they differ in {len(evals) - same}, so read the return as its own metric."
    )
)

# %% [markdown]
# ## Paper / Here
# The claims this figure carries, judged on the values of its runs at the end of training
# (the curves' last evaluation):

# %%
show_paper_here(figure_verdicts(LABEL, rung))

# %% [markdown]
# ## Departures from the paper

# %%
show_departures(rung, LABEL, rows)

# %% [markdown]
# ## The same curves up the budget ladder
#
# Success during training at the default slice for every profile of the ladder (reduced,
# extended, long, full) whose runs are all in the store, one line style per profile: whether a
# longer budget continues the short curves, and whether the order of the $k$ changes with
# training.

# %%
from fb_core.analysis.rungs import complete_for
from fb_core.experiments.profiles import LADDER
from fb_core.plots.continuous import ladder_curves

present = [p for p in LADDER if complete_for(p, [LABEL])]  # every rung with all of this figure's runs
ladder = [{**r, "profile": p} for p in present for r in curves_table(None, p, [LABEL])]
show_figure(
    ladder_curves(ladder, prof.figure_defaults),
    figure_rows(ladder_panels(ladder, prof.figure_defaults)),
    "Success rate during training at the default gamma and d, every k, for each profile whose runs are "
    "complete (line style: reduced solid, extended dashed, long dash-dot, full dotted); the thin "
    "dash-dot-dot line over a light band in each k's colour: the random floor of that k, random actions "
    "held k steps, 2,000 episodes, 95 % Wilson interval.",
    name="continuous_training_ladder",
    profile=profile,
)

# %% [markdown]
# ## The rung this book regenerated


# %%
def built_figure(page):
    built_curves = curves_table(None, profile, [LABEL])
    show_figure(
        training_curves(built_curves, page.built_fd),
        figure_rows(training_panels(built_curves, page.built_fd)),
        RETURN,
        name=f"continuous_training_{profile}",
        profile=profile,
    )


close_figure_page(page, "continuous_training", rows, built_figure)
