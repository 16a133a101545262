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
from fb_core.analysis import figure_table
from fb_core.analysis.models import cover_grids
from fb_core.booktools import grid_records, provenance, show_figure, show_header, show_table
from fb_core.plots.continuous import cover_continuous

LABEL = "fig:cover_full"
rows = figure_table(LABEL, profile, train_missing=True)
show_header(LABEL, profile)
cover = cover_grids(None, profile)
used = []
for c in cover["columns"]:
    r = next(x for x in rows if x["run_id"] == c["run_id"])
    used.append({"column": c["title"], "setting": c["label"], "seed": r["seed"], "run_id": r["run_id"],
                 "episodic_return": r["episodic_return"], "success_rate": r["success_rate"],
                 "random_success_rate": r["random_success_rate"]})
data = [{**g, "seed": u["seed"], "run_id": u["run_id"]} for u in used for g in grid_records([c for c in cover["columns"] if c["title"] == u["column"]])]
show_figure(cover_continuous(cover), data, cover_continuous, name="continuous_cover", profile=profile, interval=None)
show_table(used, ["column", "setting", "seed", "episodic_return", "success_rate", "random_success_rate"],
           caption="the run behind each column (random_success_rate: uniform random actions held k steps)")
provenance("continuous_cover", profile, rows)
