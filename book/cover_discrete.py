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
# # Fig. 10 (top): SR, Q, discrete
# <small>paper label: fig:cover_full (discrete rows)</small>
#
# The four columns of the paper's cover figure on the exact SR of the Four-Rooms gridworld
# (uniform policy): **Baseline** ($k = 1$, $\gamma = 0.95$), **Low-Rank** (the baseline SR
# truncated to rank 4 by SVD), **High $\gamma$** ($k = 1$, $\gamma = 0.999$) and **Temp.
# Abs.** ($k = 10$, nominal $\gamma = 0.95$). Top: the SR row of the start state (the
# occupancy of every state, mean over the start action). Bottom: $Q = M r$ for the reward 1
# at the goal, mean over the four actions. The star marks the start (SR) and the goal (Q).
# The continuous half of the figure, from trained FB models, is on its own page.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis.landscape import cover_landscapes
from fb_core.booktools import grid_records, provenance, show_figure, show_landscape, show_table
from fb_core.discrete.analysis import cover_columns
from fb_core.discrete.settings import discrete_settings
from fb_core.plots.discrete import cover_discrete

s = discrete_settings(profile)
columns, start, goal = cover_columns(s)
show_figure(
    cover_discrete(columns, start, goal),
    grid_records(columns),
    cover_discrete,
    name="cover_discrete",
    profile=profile,
    interval="exact",
)
show_table(
    [{"column": c.title, "setting": c.label} for c in columns],
    caption=f"{s.env}, resolution {s.resolution}, slip {s.slip}; start maze cell {s.start_cell}, "
    f"goal maze cell {s.goal_cell}",
)

# %% [markdown]
# ## Paper / Here

# %%
show_landscape("discrete", cover_landscapes(columns, goal), f"exact SR, resolution {s.resolution}")
provenance("cover_discrete", profile)
