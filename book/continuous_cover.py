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
# # The SR and its Q-function, continuous (fig:cover_full, bottom rows)
#
# The continuous half of the paper's cover figure, from trained FB models on the continuous
# Four-Rooms (the discrete half is on its own page; both use the same start and goal cells).
# Columns: **Baseline** ($k = 1$, $\gamma = 0.95$, the profile's default $d$), **Low-Rank**
# ($d = 25$), **High $\gamma$** ($\gamma = 0.999$) and **Temp. Abs.** ($k = 10$). Top: the SR
# slice $F(s_0, a, z)^\top B(s')$ over a grid of $s'$ from the start $s_0$ (star), with
# $z = \mathrm{proj}(B(\text{goal}))$; bottom: $Q(s, a) = \min_k F_k(s, a, z)^\top z$ for the
# goal (star). Both are means over the four cardinal action directions, from the first seed's
# final model. The paper's reading (claim 4's picture): only temporal abstraction spreads $Q$
# smoothly towards the goal; a high $\gamma$ leaves local maxima.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table, page_header
from fb_core.analysis.models import cover_grids
from fb_core.plots.continuous import cover_continuous

LABEL = "fig:cover_full"
rows = figure_table(LABEL, profile, train_missing=True)
print(page_header(LABEL, profile))
cover = cover_grids(None, profile)
for c in cover["columns"]:
    r = next(x for x in rows if x["run_id"] == c["run_id"])
    print(f"{c['title']:>10}: {c['label']}, seed {r['seed']}: return {r['episodic_return']:.3g}, "
          f"success {r['success_rate']:.2f} (random actions held k steps: {r['random_success_rate']:.2f})")
fig = cover_continuous(cover)
