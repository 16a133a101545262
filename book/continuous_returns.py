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
# # Return against k, d and gamma (fig:abtations_k_vs_z_vs_gamma)
#
# **Claims 5 and 6** (and the return side of 7 and 8): adding temporal abstraction (action
# repetition, $k > 1$) raises the episodic return on Four-Rooms, while raising the embedding
# dimension $d$ or the nominal discount $\gamma$ alone does not, and the return falls again past
# an optimal $k$. Panels: (a) return against $k$ on the default slice; (b) against $k$ and $d$;
# (c) against $k$ and $\gamma$. Bars are the mean over seeds with the 95 % Student-t interval;
# dots are the seeds; the dashed grey tick is the random-action baseline of that $k$ (uniform
# random actions held for $k$ steps, on the same evaluation episodes), which separates what the
# representation adds from what repetition alone gives by exploring further.
#
# The runs come from the run store (`fb_core.experiments`); missing ones are trained first,
# through the same sweep as `python cli.py sweep`. A reduced profile trains only the points it
# lists, so panels (b) and (c) show the points that carry a claim, not the full grids.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import aggregate, figure_table, select
from fb_core.analysis.claims import continuous_claims
from fb_core.booktools import provenance, show_claims, show_figure, show_header, show_summary, show_table
from fb_core.experiments import FIGURES, get_profile
from fb_core.plots.continuous import return_ablations

LABEL = "fig:abtations_k_vs_z_vs_gamma"
prof = get_profile(profile)
fd = prof.figure_defaults
rows = figure_table(LABEL, profile, train_missing=True)
show_header(LABEL, profile)
show_figure(return_ablations(rows, fd), rows, return_ablations, name="continuous_returns", profile=profile)

# %% [markdown]
# The numbers behind panel (a): return, success rate, the random-action baseline of each $k$
# and the share of free cells the training data visited (coverage), mean and 95 % interval
# over seeds.

# %%
state = [r for r in rows if r["obs"] == "state" and r["env"] == fd["env"]]
default = select(state, gamma=float(fd["gamma"]), d=fd["d"])
show_summary(default, ["k"], ("episodic_return", "random_episodic_return", "success_rate", "random_success_rate", "coverage"),
             caption=f"gamma {fd['gamma']}, d {fd['d']}: mean over the seeds [95 % Student-t interval]")

# %% [markdown]
# Every point of this figure (return):

# %%
show_table(aggregate(state, ["gamma", "d", "k"], "episodic_return"), ["gamma", "d", "k"])

# %% [markdown]
# ## Verdicts
# Computed from the store by `fb_core.analysis.claims` (the rule of each claim is the docstring
# of its function there); a claim judged on runs of other figures too waits for them.

# %%
show_claims(continuous_claims(None, profile, claims=FIGURES[LABEL].claims))
provenance("continuous_returns", profile, rows)
