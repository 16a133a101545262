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
# dots: the seeds; the black tick outlined in white (it reads on any bar's colour), with its
# light band: the random floor of that $k$ (uniform
# random actions held for $k$ steps, 2,000 episodes, 95 % Wilson interval; committed by
# `python cli.py design --write`), which separates what the representation adds from what
# repetition reaches by exploring further (where a map and $k$ have no committed floor, a
# dashed tick: the runs' own random actions on their 50 evaluation episodes). A profile
# trains only the points it lists, so panels (b) and (c) show the points that carry a
# claim, not the paper's full grids.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.panels import figure_rows, panel, panel_columns, panel_table, return_panels
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import (
    show_departures,
    show_figure,
    show_header,
    show_paper_here,
    show_rung_so_far,
    show_summary,
    show_text,
)
from fb_core.booktools.pages import close_figure_page, open_figure_page
from fb_core.plots.continuous import return_ablations
from fb_core.analysis.intervals import best_k_text

LABEL = "fig:abtations_k_vs_z_vs_gamma"
page = open_figure_page(LABEL, profile)  # trains what the rung this book regenerates lacks; says which rung leads
built, rung = page.built, page.rung  # the regenerated rung's runs; the longest rung with every run in the store
fd = page.fd  # the lead rung's default slice (gamma, d, map, inputs)
rows = figure_table(LABEL, rung)
panels = return_panels(rows, fd)  # the runs of each panel: every point column fixed, the maze included
show_header(LABEL, rung)
show_figure(return_ablations(rows, fd), figure_rows(panels), return_ablations, name="continuous_returns", profile=rung)
show_text(best_k_text(panel(panels, "(a)").rows) + " (panel (a): the default slice)")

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
# Panel (a): return, success rate, the random-action baseline of each $k$ (the runs' own, 50
# evaluation episodes each, and the committed random floor: random actions held $k$ steps,
# 2,000 episodes, with the bounds of its 95 % Wilson interval) and the share of free cells the
# training data visited (coverage).

# %%
show_summary(
    panel(panels, "(a)").rows,
    ["k"],
    (
        "episodic_return",
        "random_episodic_return",
        "success_rate",
        "random_success_rate",
        "random_floor",
        "random_floor_low",
        "random_floor_high",
        "coverage",
    ),
    caption=f"{fd['env']}, {fd['obs']} inputs, gamma {fd['gamma']}, d {fd['d']}",
)

# %% [markdown]
# Every bar of the three panels (return, and the random floor of its $k$ with its 95 % Wilson
# interval), from the same runs as the figure:

# %%
show_summary(
    panel_table(panels),
    panel_columns(panels),
    ("episodic_return", "random_floor", "random_floor_low", "random_floor_high"),
    caption=f"{fd['env']}, {fd['obs']} inputs",
)

# %%
# a rung still in training: its committed slices' runs of this figure under a heading of their own; none: one line
so_far = show_rung_so_far(
    LABEL,
    rung,
    return_ablations,
    lambda rs, fd: figure_rows(return_panels(rs, fd)),
    name="continuous_returns",
    what=return_ablations,
)

# %% [markdown]
# ## The rung this book regenerated


# %%
def built_figure(page):
    show_figure(
        return_ablations(page.built, page.built_fd),
        figure_rows(return_panels(page.built, page.built_fd)),
        return_ablations,
        name=f"continuous_returns_{profile}",
        profile=profile,
    )


close_figure_page(page, "continuous_returns", rows + so_far, built_figure)
