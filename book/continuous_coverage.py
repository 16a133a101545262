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
# cells the training data reached by a move. Coverage is logged for every run (it is also in the
# tables of the return page), so the exploration share of the $k$ effect can be read beside
# the return. A run of $N$ agent steps covers $N k$ base steps of the maze: at a small
# budget, $k$ changes how far the data reaches.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import coverage_data
from fb_core.analysis.panels import coverage_panels, panel_columns, panel_table
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.analysis.tables import coverage_curve_table, coverage_curve_text
from fb_core.booktools import show_departures, show_figure, show_header, show_paper_here, show_summary, show_text
from fb_core.booktools.pages import close_figure_page, open_figure_page
from fb_core.plots.continuous import coverage, coverage_curves

LABEL = "fig:coverage"
page = open_figure_page(LABEL, profile)  # trains what the rung this book regenerates lacks; says which rung leads
built, rung = page.built, page.rung  # the regenerated rung's runs; the longest rung with every run in the store
rows, positions, _ = coverage_data(None, rung)
panels = coverage_panels(rows)  # one per maze: the runs of each figure, and the groups of the table
show_header(LABEL, rung)
for p in panels:
    env = p.fixed["env"]
    fig = coverage(list(p.rows), positions, env)
    fig.suptitle(env)
    show_figure(fig, list(p.rows), coverage, name=f"continuous_coverage_{env}", profile=rung, interval=None)

# %% [markdown]
# ## Paper / Here

# %%
show_paper_here(figure_verdicts(LABEL, rung))

# %% [markdown]
# ## Departures from the paper

# %%
show_departures(rung, LABEL, rows)

# %% [markdown]
# ## The numbers
# Per maze (the panel) and $k$, from the same runs as the figures above.

# %%
show_summary(panel_table(panels), panel_columns(panels), ("coverage",))

# %% [markdown]
# ## Coverage against experience
# Claim 13's rule reads this view: the share of free cells reached by a move (reset starts not
# counted) against base environment steps, so every $k$ is compared at the same experience.
# The dotted lines are the rule's checkpoints, fixed before any FB run was seen: where uniform
# random actions at $k = 1$ cover a quarter, a half and three quarters of the maze. Late in a
# run every $k$ has reached every cell, so only the early checkpoints can tell the $k$ apart.

# %%
curves = coverage_curve_table(rows)
for env in sorted({r["env"] for r in curves}):
    fig = coverage_curves(curves, env)
    show_figure(
        fig, coverage_curve_table(rows, env), coverage_curves, name=f"continuous_coverage_curves_{env}", profile=rung
    )
    show_text(coverage_curve_text(curves, env))
if not curves:
    show_text("The runs of this rung carry no coverage curve, so the rule compares their final coverage.")

# %% [markdown]
# ## The rung this book regenerated


# %%
def built_figure(page):
    built, positions, _ = coverage_data(None, page.profile)
    for p in coverage_panels(built):
        env = p.fixed["env"]
        fig = coverage(list(p.rows), positions, env)
        fig.suptitle(env)
        show_figure(
            fig, list(p.rows), coverage, name=f"continuous_coverage_{env}_{profile}", profile=profile, interval=None
        )
    return built


close_figure_page(page, "continuous_coverage", rows, built_figure)
