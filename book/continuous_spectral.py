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
# # Fig. 2 (bottom): Spectra of FB
# <small>paper label: fig:spectral_analysis (continuous row)</small>
#
# The spectral metrics of the exact successor representation (discrete page), computed on
# the learned one, $F B^\top$, at the end of training: against $k$ on the default slice and
# against $\gamma$ at $k = 1$.
#
# The metric (paper, appendix "Spectral Metrics"; the trainer's diagnostics): on replay
# transitions collected by the training exploration protocol and one random $z$ shared by
# all rows, $\hat M_{ij} = F(s_i, a_i, z)^\top B(s'_j)$; each row is softmax-normalised to
# sum to $1 / (1 - \gamma)$; from its singular values $\sigma$, the stable rank
# $\sum_i \sigma_i^2 / \sigma_1^2$ and the entropy of $p_i = \sigma_i^2 / \sum_j \sigma_j^2$
# divided by its maximum. The first panel shows the normalised singular values
# $\sigma_i / \sigma_1$ for each $k$ (mean over seeds), recomputed from each final model on
# its saved replay transitions (for runs imported from a results bundle: the singular values
# the exporter computed from that model and replay with the same function).
#
# State inputs only, as in the paper, which shows its image runs by their return alone (Fig. 6
# (a)). The image runs' stable rank and Bellman errors, beside the state runs of the same budget
# and batch, are on the [Fig. 6 page](continuous_extra) (our reading, not a paper figure).

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.models import add_spectra
from fb_core.analysis.panels import figure_rows, spectral_panels
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import show_departures, show_figure, show_header, show_paper_here, show_rung_so_far, show_summary
from fb_core.booktools.pages import close_figure_page, open_figure_page
from fb_core.plots.continuous import spectral_continuous

LABEL = "fig:spectral_analysis"
page = open_figure_page(LABEL, profile)  # trains what the rung this book regenerates lacks; says which rung leads
built, rung = page.built, page.rung  # the regenerated rung's runs; the longest rung with every run in the store
fd = page.fd  # the lead rung's default slice (gamma, d, map, inputs)
rows = add_spectra(None, figure_table(LABEL, rung))  # singular values of F B^T from each saved model (or a bundle's)
panels = spectral_panels(rows, fd)  # the runs of each panel: every point column fixed, the maze included
show_header(LABEL, rung)
show_figure(
    spectral_continuous(rows, fd), figure_rows(panels), spectral_continuous, name="continuous_spectral", profile=rung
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

# %%
vs_k, vs_gamma = panels  # the same runs as the figure's panels
show_summary(
    vs_k.rows,
    list(vs_k.by),
    ("stable_rank", "spectral_entropy"),
    caption=f"against k ({fd['env']}, {fd['obs']} inputs, gamma {fd['gamma']}, d {fd['d']})",
)
show_summary(
    vs_gamma.rows,
    list(vs_gamma.by),
    ("stable_rank", "spectral_entropy"),
    caption=f"against gamma ({fd['env']}, {fd['obs']} inputs, k = 1, d {fd['d']})",
)

# %%
# a rung still in training: its committed slices' runs of this figure under a heading of their own; none: one line
so_far = show_rung_so_far(
    LABEL,
    rung,
    lambda rs, fd: spectral_continuous(add_spectra(None, rs), fd),
    lambda rs, fd: figure_rows(spectral_panels(add_spectra(None, rs), fd)),
    name="continuous_spectral",
    what=spectral_continuous,
)

# %% [markdown]
# ## The rung this book regenerated


# %%
def built_figure(page):
    built = add_spectra(None, page.built)  # singular values of F B^T of each saved model
    show_figure(
        spectral_continuous(built, page.built_fd),
        figure_rows(spectral_panels(built, page.built_fd)),
        spectral_continuous,
        name=f"continuous_spectral_{profile}",
        profile=profile,
    )
    return built


close_figure_page(page, "continuous_spectral", rows + so_far, built_figure)
