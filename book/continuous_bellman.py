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

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import provenance, show_departures, show_figure, show_header, show_paper_here, show_summary
from fb_core.experiments import get_profile
from fb_core.plots.continuous import bellman_ablations

fd = get_profile(profile).figure_defaults
rows = figure_table("fig:bellman_ablations", profile, train_missing=True)
show_header("fig:bellman_ablations", profile)
show_figure(bellman_ablations(rows, fd, "bellman_error"), rows, "Absolute Bellman error mean |delta| at the end of "
            "training (Fig. 5): (a) against d at k = 1, (b) against gamma at k = 1, (c) against k on the default "
            "slice; dots are the seeds.", name="continuous_bellman", profile=profile)

# %%
show_figure(bellman_ablations(rows, fd, "normalized_bellman_error"), rows, "Normalised Bellman error mean |delta| / "
            "mean |Q| at the end of training (Fig. 11): (a) against d at k = 1, (b) against gamma at k = 1, (c) against "
            "k on the default slice; dots are the seeds.", name="continuous_bellman_normalized", profile=profile)

# %% [markdown]
# ## Paper / Here

# %%
verdicts = figure_verdicts("fig:bellman_ablations", profile)
show_paper_here(verdicts)

# %% [markdown]
# ## Departures from the paper

# %%
show_departures(profile, "fig:bellman_ablations", rows)

# %% [markdown]
# ## The numbers

# %%
state = [r for r in rows if r["obs"] == "state" and r["env"] == fd["env"]]
show_summary(state, ["gamma", "d", "k"], ("bellman_error", "normalized_bellman_error", "mean_abs_q"))
provenance("continuous_bellman", profile, rows)
