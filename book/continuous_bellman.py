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
# # Bellman errors (fig:bellman_ablations, fig:normalized_bellman_ablations)
#
# **Claims 7, 8 and 9.** Without temporal abstraction ($k = 1$), a larger embedding dimension
# $d$ (a) or a larger discount $\gamma$ (b) raises the absolute Bellman error; a larger $k$ (c)
# does not. Normalised by the magnitude of $Q$, the error barely changes with $d$, falls with
# $k$, and falls sharply with $\gamma$ while the return falls too: the optimisation is
# governed by the absolute residual.
#
# Definitions (the trainer's, written down in `fb_core/train/diagnostics.py`): on a batch of
# replay transitions, row $i$ gets an evaluation goal $g$ and $z_i = \mathrm{proj}(B(g))$,
# $Q(s, a) = \min_k F_k(s, a, z_i)^\top z_i$, and FB's implicit reward for $z_i$ is
# $r_{z}(s') = B(s')^\top \Sigma^{+} z$ with $\Sigma$ the batch mean of $B B^\top$. The residual is
# $\delta_i = Q(s_i, a_i) - r_{z_i}(s'_i) - \gamma\, Q(s'_i, \mu(s'_i, z_i))$; the absolute Bellman
# error is the mean of $|\delta_i|$ and the normalised one divides it by the mean of $|Q(s_i, a_i)|$.
# Both are the values at the end of training, mean over seeds with the 95 % Student-t interval.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.claims import continuous_claims
from fb_core.booktools import provenance, show_claims, show_figure, show_header, show_summary
from fb_core.experiments import FIGURES, get_profile
from fb_core.plots.continuous import bellman_ablations

prof = get_profile(profile)
fd = prof.figure_defaults
rows = figure_table("fig:bellman_ablations", profile, train_missing=True)
show_header("fig:bellman_ablations", profile)
show_figure(bellman_ablations(rows, fd, "bellman_error"), rows, "Absolute Bellman error mean |delta| at the end of "
            "training (fig:bellman_ablations): (a) against d at k = 1, (b) against gamma at k = 1, (c) against k on "
            "the default slice; dots are the seeds.", name="continuous_bellman", profile=profile)

# %%
show_figure(bellman_ablations(rows, fd, "normalized_bellman_error"), rows, "Normalised Bellman error mean |delta| / "
            "mean |Q| at the end of training (fig:normalized_bellman_ablations): (a) against d at k = 1, (b) against "
            "gamma at k = 1, (c) against k on the default slice; dots are the seeds.",
            name="continuous_bellman_normalized", profile=profile)

# %%
state = [r for r in rows if r["obs"] == "state" and r["env"] == fd["env"]]
show_summary(state, ["gamma", "d", "k"], ("bellman_error", "normalized_bellman_error", "mean_abs_q"))

# %% [markdown]
# ## Verdicts

# %%
claims = sorted(set(FIGURES["fig:bellman_ablations"].claims) | set(FIGURES["fig:normalized_bellman_ablations"].claims))
show_claims(continuous_claims(None, profile, claims=claims))
provenance("continuous_bellman", profile, rows)
