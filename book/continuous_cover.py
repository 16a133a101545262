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
# # Fig. 10 (bottom): SR, Q of FB
# <small>paper label: fig:cover_full (continuous rows)</small>
#
# The continuous half of the paper's cover figure, from trained FB models on the continuous
# Four-Rooms (the discrete half is on its own page; both use the same start and goal
# cells). Columns: **Baseline** ($k = 1$, $\gamma = 0.95$, the profile's default $d$, named
# below against the paper's), **Low-Rank** (a small $d$), **High $\gamma$**
# ($\gamma = 0.999$) and **Temp. Abs.** ($k = 10$). Top: the SR slice
# $F(s_0, a, z)^\top B(s')$ over a grid of $s'$ from the start $s_0$ (star), with
# $z = \mathrm{proj}(B(\text{goal}))$; bottom: $Q(s, a) = \min_{e} F_e(s, a, z)^\top z$ (the
# minimum over the two members $e$ of the forward ensemble) for the goal (star). Both are
# means over the four cardinal action directions, from the first seed's final model.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.landscape import cover_landscapes
from fb_core.analysis.models import cover_grids
from fb_core.booktools import (grid_records, provenance, show_departures, show_figure, show_header, show_landscape,
                               show_table, show_text)
from fb_core.experiments.profiles import FULL
from fb_core.plots.continuous import cover_continuous

LABEL = "fig:cover_full"
rows = figure_table(LABEL, profile, train_missing=True)
show_header(LABEL, profile)
cover = cover_grids(None, profile)
base = cover["columns"][0]["config"]
show_text(f"Baseline here: k = {base['k']}, gamma = {base['gamma']:g}, d = {base['d']}; the paper's baseline: "
          f"k = 1, gamma = {FULL.figure_defaults['gamma']:g}, d = {FULL.figure_defaults['d']}. Low-Rank here: "
          f"d = {cover['columns'][1]['config']['d']} (the paper: d = {FULL.figure_defaults['low_rank_d']}).")
used = []
for c in cover["columns"]:
    r = next(x for x in rows if x["run_id"] == c["run_id"])
    used.append({"column": c["title"], "setting": c["label"], "seed": r["seed"], "run_id": r["run_id"],
                 "episodic_return": r["episodic_return"], "success_rate": r["success_rate"],
                 "random_success_rate": r["random_success_rate"]})
data = [{**g, "seed": u["seed"], "run_id": u["run_id"]} for u in used for g in grid_records([c for c in cover["columns"] if c["title"] == u["column"]])]
show_figure(cover_continuous(cover), data, cover_continuous, name="continuous_cover", profile=profile, interval=None)

# %% [markdown]
# ## Paper / Here

# %%
show_landscape("continuous", cover_landscapes(cover["columns"], cover["goal"], cover["extent"]),
               f"the {profile} profile's four runs, first seed, on a grid of "
               + " x ".join(map(str, cover["columns"][0]["q"].shape)) + " points")

# %% [markdown]
# ## Departures from the paper

# %%
show_departures(profile, LABEL, rows)

# %% [markdown]
# ## The runs behind the columns

# %%
show_table(used, ["column", "setting", "seed", "episodic_return", "success_rate", "random_success_rate"],
           caption="the run behind each column (random success rate: uniform random actions held k steps)")
provenance("continuous_cover", profile, rows)
