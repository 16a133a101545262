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
# # Fig. 6: Input type and horizon
# <small>paper label: fig:ablations_extra</small>
#
# (a) The return against $k$ with image observations (a DrQ-style CNN encoder) beside
# state observations (RBF features of $(x, y)$), where the profile trains image runs; the black
# tick outlined in white, with its light band: the random floor of that $k$ (random actions held $k$ steps, 2,000
# episodes, 95 % Wilson interval).
# (b) Every trained $(\gamma, k)$ pair at the default $d$, placed at its effective horizon
# $1 / (1 - \gamma^{1/k})$ in base environment steps, with a marker area proportional to
# its mean return (a marker's area has no place for the floor: the table below gives it).

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.images import image_runs_text
from fb_core.analysis.panels import extra_panels, figure_rows, panel, panel_columns, panel_table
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
from fb_core.experiments.design import image_point_checks
from fb_core.plots.continuous import ablations_extra

LABEL = "fig:ablations_extra"
page = open_figure_page(LABEL, profile)  # trains what the rung this book regenerates lacks; says which rung leads
built, rung = page.built, page.rung  # the regenerated rung's runs; the longest rung with every run in the store
fd = page.fd  # the lead rung's default slice (gamma, d, map, inputs)
rows = figure_table(LABEL, rung)
panels = extra_panels(rows, fd)  # the runs of each panel: every point column fixed, the maze included
inputs = panel(panels, "(a)")  # None without image runs at the default slice
n_img = len(inputs.where(obs="pixels")) if inputs else 0
show_header(LABEL, rung)
show_text(image_runs_text(rows, rung))  # how many image runs, their frames, batch and updates against the paper's
HORIZON = (
    "(b) Every trained (gamma, k) pair at the default d placed at its effective horizon 1 / (1 - gamma^(1/k)), "
    "marker area proportional to its mean return."
)
show_figure(
    ablations_extra(rows, fd),
    figure_rows(panels),
    ablations_extra if n_img else HORIZON,
    name="continuous_extra",
    profile=rung,
    interval="seeds" if n_img else "each marker is the mean over the seeds, without an interval",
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
# ## The numbers
# Every group of the figure, from the same runs: panel (a) per input type and $k$ (where the
# profile trains image runs), panel (b) per $(\gamma, k)$ pair with its horizon
# $1 / (1 - \gamma^{1/k})$ in base steps; beside each, the random floor of its $k$ (random
# actions held $k$ steps, 2,000 episodes) and the bounds of its 95 % Wilson interval.

# %%
table = [dict(r, horizon=round(r["effective_horizon"])) for r in panel_table(panels)]
show_summary(
    table,
    panel_columns(panels, extra=("horizon",)),
    ("episodic_return", "success_rate", "random_floor", "random_floor_low", "random_floor_high"),
    caption=f"{fd['env']}, d {fd['d']}",
)

# %% [markdown]
# ## Image runs beside state runs of the same budget
# The paper shows its image runs in panel (a) only, by their return. Here (our reading, not the
# paper's) their stable rank of $F B^\top$ and Bellman errors sit beside the state runs of the same
# budget and batch: does an image run learn a representation of the rank a state run learns, or
# one collapsed towards rank 1 (at initialisation the encoder gives every position nearly the same
# embedding: the hyperparameters page's image-runs line gives the numbers)? Then each image
# point's design check, written before it was trained: why its point can decide claim 12.


# %%
def image_beside_state(rows, fd, caption):
    inputs = panel(extra_panels(rows, fd), "(a)")
    if inputs is None:
        show_text("No image runs at the default gamma and d in these runs: nothing to set beside the state runs.")
        return
    show_summary(
        panel_table([inputs]),
        panel_columns([inputs]),
        ("episodic_return", "stable_rank", "spectral_entropy", "bellman_error", "normalized_bellman_error"),
        caption=caption,
    )


image_beside_state(rows, fd, f"{rung} rung, {fd['env']}, gamma {fd['gamma']:g}, d {fd['d']}")
checks = image_point_checks()
show_text(
    f"Design checks of the long rung's image points (fb_core.experiments.design.image_point_checks, from the "
    f"committed random floors and the go pilot {checks['pilot']}): "
    + "; ".join(f"k = {p['k']}: {p['check']} ({', '.join(p['reasons'])})" for p in checks["points"])
    + "."
)

# %%
# a rung still in training: its committed slices' runs of this figure under a heading of their own; none: one line
so_far = show_rung_so_far(
    LABEL,
    rung,
    ablations_extra,
    lambda rs, fd: figure_rows(extra_panels(rs, fd)),
    name="continuous_extra",
    what=ablations_extra,
)
if so_far:
    image_beside_state(so_far, page.fd, "the rung in training so far, at the image runs' budget")

# %% [markdown]
# ## The rung this book regenerated


# %%
def built_figure(page):
    built_panels = extra_panels(page.built, page.built_fd)
    img = panel(built_panels, "(a)") is not None
    show_figure(
        ablations_extra(page.built, page.built_fd),
        figure_rows(built_panels),
        ablations_extra if img else HORIZON,
        name=f"continuous_extra_{profile}",
        profile=profile,
        interval="seeds" if img else "each marker is the mean over the seeds, without an interval",
    )


close_figure_page(page, "continuous_extra", rows + so_far, built_figure)
