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
# # Figs. 5, 11: Bellman errors
# <small>paper labels: fig:bellman_ablations, fig:normalized_bellman_ablations</small>
#
# The absolute Bellman error (Fig. 5) and the error normalised by the magnitude of $Q$
# (Fig. 11) at the end of training: (a) against $d$ at $k = 1$; (b) against $\gamma$ at
# $k = 1$; (c) against $k$ on the default slice. Bars: the mean over seeds; dots: the seeds.
#
# Definitions (the trainer's diagnostics): on a batch of replay transitions, row $i$ gets an
# evaluation goal $g$ and $z_i = \mathrm{proj}(B(g))$,
# $Q(s, a) = \min_{e} F_e(s, a, z_i)^\top z_i$ (the minimum over the two members $e$ of the
# forward ensemble), and FB's implicit reward for $z_i$ is
# $r_{z}(s') = B(s')^\top \Sigma^{+} z$ with $\Sigma$ the batch mean of $B B^\top$. The
# residual is $\delta_i = Q(s_i, a_i) - r_{z_i}(s'_i) - \gamma\, Q(s'_i, \mu(s'_i, z_i))$;
# the absolute Bellman error is the mean of $|\delta_i|$ and the normalised one divides it
# by the mean of $|Q(s_i, a_i)|$.
#
# State inputs only, as in the paper, which shows its image runs by their return alone (Fig. 6
# (a)). The image runs' stable rank and Bellman errors, beside the state runs of the same budget
# and batch, are on the [Fig. 6 page](continuous_extra) (our reading, not a paper figure).

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.panels import bellman_panels, figure_rows, panel_columns, panel_table
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import show_departures, show_figure, show_header, show_paper_here, show_rung_so_far, show_summary
from fb_core.booktools.pages import close_figure_page, open_figure_page
from fb_core.plots.continuous import bellman_ablations

LABEL = "fig:bellman_ablations"
page = open_figure_page(LABEL, profile)  # trains what the rung this book regenerates lacks; says which rung leads
built, rung = page.built, page.rung  # the regenerated rung's runs; the longest rung with every run in the store
fd = page.fd  # the lead rung's default slice (gamma, d, map, inputs)
rows = figure_table(LABEL, rung)
panels = bellman_panels(rows, fd)  # the runs of each panel: every point column fixed, the maze included
show_header(LABEL, rung)
ABSOLUTE = (
    "Absolute Bellman error mean |delta| at the end of training (Fig. 5): (a) against d at k = 1, (b) against "
    "gamma at k = 1, (c) against k on the default slice; dots are the seeds."
)
show_figure(
    bellman_ablations(rows, fd, "bellman_error"), figure_rows(panels), ABSOLUTE, name="continuous_bellman", profile=rung
)

# %%
NORMALISED = (
    "Normalised Bellman error mean |delta| / mean |Q| at the end of training (Fig. 11): (a) against d at "
    "k = 1, (b) against gamma at k = 1, (c) against k on the default slice; dots are the seeds."
)
show_figure(
    bellman_ablations(rows, fd, "normalized_bellman_error"),
    figure_rows(panels),
    NORMALISED,
    name="continuous_bellman_normalized",
    profile=rung,
)

# %% [markdown]
# ## Paper / Here

# %%
verdicts = figure_verdicts(LABEL, rung)
show_paper_here(verdicts)

# %% [markdown]
# ## Departures from the paper

# %%
show_departures(rung, LABEL, rows)

# %% [markdown]
# ## The numbers
# Every bar of the three panels, from the same runs as the figures, with the mean $|Q|$ that
# normalises the error.

# %%
show_summary(
    panel_table(panels),
    panel_columns(panels),
    ("bellman_error", "normalized_bellman_error", "mean_abs_q"),
    caption=f"{fd['env']}, {fd['obs']} inputs",
)

# %%
# a rung still in training: its committed slices' runs of this figure under a heading of their own; none: one line
so_far = show_rung_so_far(
    LABEL,
    rung,
    lambda rs, fd: bellman_ablations(rs, fd, "bellman_error"),
    lambda rs, fd: figure_rows(bellman_panels(rs, fd)),
    name="continuous_bellman",
    what=ABSOLUTE,
)

# %% [markdown]
# ## The rung this book regenerated


# %%
def built_figure(page):
    show_figure(
        bellman_ablations(page.built, page.built_fd, "bellman_error"),
        figure_rows(bellman_panels(page.built, page.built_fd)),
        ABSOLUTE,
        name=f"continuous_bellman_{profile}",
        profile=profile,
    )


close_figure_page(page, "continuous_bellman", rows + so_far, built_figure, plural=True)
