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
# per run (each seed its own line), coloured by the return (the colour bar on the right). The
# $k$, $\gamma$ and $d$ axes show the values this rung trained, evenly spaced, each in a box
# the lines enter and leave; the return axis is numeric. Beside it, on the same scale, a grey
# tick per $k$ with a light band: the random floor of that $k$ (random actions held $k$ steps,
# 2,000 episodes, 95 % Wilson interval).

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.panels import default_rows
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import show_departures, show_figure, show_header, show_paper_here
from fb_core.booktools.pages import close_figure_page, open_figure_page
from fb_core.experiments import get_profile
from fb_core.plots.continuous import parallel_plot

LABEL = "fig:supplement-parallel_plot"
page = open_figure_page(LABEL, profile)  # trains what the rung this book regenerates lacks; says which rung leads
built, rung = page.built, page.rung  # the regenerated rung's runs; the longest rung with every run in the store
prof = get_profile(rung)
rows = figure_table(LABEL, rung)
show_header(LABEL, rung)
show_figure(
    parallel_plot(rows, prof.figure_defaults),
    default_rows(rows, prof.figure_defaults),
    parallel_plot,
    name="continuous_parallel",
    profile=rung,
    interval=None,
)

# %% [markdown]
# ## Paper / Here

# %%
show_paper_here(figure_verdicts(LABEL, rung))

# %% [markdown]
# ## Departures from the paper

# %%
show_departures(rung, LABEL, rows)

# %% [markdown]
# ## The rung this book regenerated


# %%
def built_figure(page):
    show_figure(
        parallel_plot(page.built, page.built_fd),
        default_rows(page.built, page.built_fd),
        parallel_plot,
        name=f"continuous_parallel_{profile}",
        profile=profile,
        interval=None,
    )


close_figure_page(page, "continuous_parallel", rows, built_figure)
