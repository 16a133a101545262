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
# # Fig. 12: Exploration coverage
# <small>paper label: fig:coverage</small>
#
# Each panel scatters the positions in a subsample of one run's replay buffer on
# Large-Maze (walls grey, as on the environments page); the title gives the share of free
# cells the training data visited. Coverage is logged for every run (it is also in the
# tables of the return page), so the exploration share of the $k$ effect can be read beside
# the return. A run of $N$ agent steps covers $N k$ base steps of the maze: at a small
# budget, $k$ changes how far the data reaches.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import coverage_data, figure_table
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import provenance, show_departures, show_figure, show_header, show_paper_here, show_summary
from fb_core.plots.continuous import coverage

LABEL = "fig:coverage"
figure_table(LABEL, profile, train_missing=True)
rows, positions, cells = coverage_data(None, profile)
show_header(LABEL, profile)
for env in sorted(cells):
    env_rows = [r for r in rows if r["env"] == env]
    fig = coverage(env_rows, positions, env)
    fig.suptitle(env)
    show_figure(fig, env_rows, coverage, name=f"continuous_coverage_{env}", profile=profile, interval=None)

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
show_summary(rows, ["env", "k"], ("coverage",))
provenance("continuous_coverage", profile, rows)
