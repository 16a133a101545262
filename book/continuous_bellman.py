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
from fb_core.analysis import aggregate, figure_table, page_header, select, table_text
from fb_core.analysis.claims import continuous_claims
from fb_core.experiments import FIGURES, get_profile
from fb_core.plots.continuous import bellman_ablations

prof = get_profile(profile)
fd = prof.figure_defaults
rows = figure_table("fig:bellman_ablations", profile, train_missing=True)
print(page_header("fig:bellman_ablations", profile))
fig = bellman_ablations(rows, fd, "bellman_error")

# %%
fig = bellman_ablations(rows, fd, "normalized_bellman_error")

# %%
state = [r for r in rows if r["obs"] == "state" and r["env"] == fd["env"]]
for metric in ("bellman_error", "normalized_bellman_error", "mean_abs_q"):
    if any(metric in r for r in state):
        print(f"{metric}:")
        print(table_text(aggregate(state, ["gamma", "d", "k"], metric), ["gamma", "d", "k"]), "\n")

# %% [markdown]
# ## Verdicts

# %%
claims = sorted(set(FIGURES["fig:bellman_ablations"].claims) | set(FIGURES["fig:normalized_bellman_ablations"].claims))
for c in continuous_claims(None, profile, claims=claims):
    print(f"claim {c['claim']}: {c['verdict']}\n  {c['evidence']}\n")
