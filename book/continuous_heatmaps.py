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
# $\gamma$; (b) $k \times \gamma$ at the default $d$, on one perceptually ordered colour
# scale (viridis: darker is lower), each cell's mean written in it. Each panel keeps only the
# rows and columns it trained; a hatched cell inside them was not trained in this rung (a rung
# trains a sparse set of points; the sentence under the figure says which, the hyperparameters
# page lists them); the table below gives every cell's seeds and interval. A cell's colour has
# no place for a random floor: the table gives the floor of each cell's $k$ (random actions
# held $k$ steps, 2,000 episodes, 95 % Wilson interval), as does the return figure.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.panels import figure_rows, heatmap_cells_text, heatmap_panels, panel_columns, panel_table
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.analysis.rungs import rungs_so_far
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
from fb_core.experiments import get_profile
from fb_core.experiments.figures import profile_runs
from fb_core.plots.continuous import heatmaps

LABEL = "fig:k_z_gamma_heatmap"
page = open_figure_page(LABEL, profile)  # trains what the rung this book regenerates lacks; says which rung leads
built, rung = page.built, page.rung  # the regenerated rung's runs; the longest rung with every run in the store
fd = page.fd  # the lead rung's default slice (gamma, d, map, inputs)
rows = figure_table(LABEL, rung)
panels = heatmap_panels(rows, fd)  # the runs of each panel: every point column fixed, the maze included
show_header(LABEL, rung)
show_figure(
    heatmaps(rows, fd),
    figure_rows(panels),
    heatmaps,
    name="continuous_heatmaps",
    profile=rung,
    interval="each cell is the mean over the seeds (intervals in the table below)",
)
show_text(heatmap_cells_text(panels))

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
# Every cell of the two panels, from the same runs as the figure: its seeds, the mean and the
# seed interval, and the random floor of its $k$ with the bounds of its 95 % Wilson interval.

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
    heatmaps,
    lambda rs, fd: figure_rows(heatmap_panels(rs, fd)),
    name="continuous_heatmaps",
    what=heatmaps,
    interval="each cell is the mean over the seeds",
)
for part in rungs_so_far(LABEL, rung):  # which cells of a rung in training are in, which are still to train
    part_fd = get_profile(part["rung"]).figure_defaults
    listed = [q.config for q in profile_runs(part["rung"], [LABEL])]
    show_text(heatmap_cells_text(heatmap_panels(part["rows"], part_fd), part["rung"], heatmap_panels(listed, part_fd)))

# %% [markdown]
# ## The rung this book regenerated


# %%
def built_figure(page):
    built_panels = heatmap_panels(page.built, page.built_fd)
    show_figure(
        heatmaps(page.built, page.built_fd),
        figure_rows(built_panels),
        heatmaps,
        name=f"continuous_heatmaps_{profile}",
        profile=profile,
        interval="each cell is the mean over the seeds",
    )
    show_text(heatmap_cells_text(built_panels))


close_figure_page(page, "continuous_heatmaps", rows + so_far, built_figure)
