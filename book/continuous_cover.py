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
from fb_core.analysis.landscape import ascent_against_success, cover_landscapes
from fb_core.analysis.models import cover_grids
from fb_core.booktools import (
    grid_records,
    show_departures,
    show_figure,
    show_header,
    show_landscape,
    show_table,
    show_text,
)
from fb_core.booktools.pages import close_figure_page, open_figure_page
from fb_core.experiments.profiles import FULL
from fb_core.plots.continuous import cover_continuous

LABEL = "fig:cover_full"
page = open_figure_page(LABEL, profile)  # trains what the rung this book regenerates lacks; says which rung leads
built, rung = page.built, page.rung  # the regenerated rung's runs; the longest rung with every run in the store
rows = figure_table(LABEL, rung)
show_header(LABEL, rung)
cover = cover_grids(None, rung)
base = cover["columns"][0]["config"]
show_text(
    f"Baseline here: k = {base['k']}, gamma = {base['gamma']:g}, d = {base['d']}; the paper's baseline: "
    f"k = 1, gamma = {FULL.figure_defaults['gamma']:g}, d = {FULL.figure_defaults['d']}. Low-Rank here: "
    f"d = {cover['columns'][1]['config']['d']} (the paper: d = {FULL.figure_defaults['low_rank_d']})."
)
used = []
for c in cover["columns"]:
    r = next(x for x in rows if x["run_id"] == c["run_id"])
    used.append(
        {
            "column": c["title"],
            "setting": c["label"],
            "seed": r["seed"],
            "run_id": r["run_id"],
            "episodic_return": r["episodic_return"],
            "success_rate": r["success_rate"],
            "random_success_rate": r["random_success_rate"],
            **{c: r.get(c) for c in ("random_floor", "random_floor_low", "random_floor_high")},
        }
    )
data = [
    {**g, "seed": u["seed"], "run_id": u["run_id"]}
    for u in used
    for g in grid_records([c for c in cover["columns"] if c["title"] == u["column"]])
]
show_figure(cover_continuous(cover), data, cover_continuous, name="continuous_cover", profile=rung, interval=None)

# %% [markdown]
# ## Paper / Here

# %%
landscapes = cover_landscapes(cover["columns"], cover["goal"], cover["extent"])
show_landscape(
    "continuous",
    landscapes,
    f"the {rung} rung's four runs, first seed, on a grid of "
    + " x ".join(map(str, cover["columns"][0]["q"].shape))
    + " points",
)
show_text(ascent_against_success(landscapes, used))

# %% [markdown]
# ## Departures from the paper

# %%
show_departures(rung, LABEL, rows)

# %% [markdown]
# ## The runs behind the columns

# %%
show_table(
    used,
    [
        "column",
        "setting",
        "seed",
        "episodic_return",
        "success_rate",
        "random_success_rate",
        "random_floor",
        "random_floor_low",
        "random_floor_high",
    ],
    caption="the run behind each column (random success rate: uniform random actions held k steps on the "
    "run's 50 evaluation episodes; random floor: random actions held k steps, 2,000 episodes, with "
    "the bounds of its 95 % Wilson interval)",
)

# %% [markdown]
# ## The rung this book regenerated


# %%
def built_figure(page):
    built_cover = cover_grids(None, page.profile)
    show_figure(
        cover_continuous(built_cover),
        grid_records(built_cover["columns"]),
        cover_continuous,
        name=f"continuous_cover_{profile}",
        profile=profile,
        interval=None,
    )


close_figure_page(page, "continuous_cover", rows, built_figure, paper_here=False)
