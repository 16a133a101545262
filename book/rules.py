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
# # How the verdicts are decided
#
# The rules behind every verdict of the [claims page](claims): what a verdict means, how each
# rule behaves against the true effect, the thresholds, and the rules' text with its version
# and hash.

# %% tags=["parameters"]
profile = "reduced"

# %%
from IPython.display import HTML, display

from fb_core.analysis import runs_table
from fb_core.analysis.claims_report import judged_profiles, oc_inputs
from fb_core.booktools.claims_html import budget_html, rules_html, thresholds_html, vocabulary_html
from fb_core.booktools import show_figure, show_table, show_text
from fb_core.plots.claims import operating_characteristics

others = [n for n in judged_profiles(None) if n != profile]  # complete rungs, and a rung in training so far
display(HTML("<p><b>What a verdict means</b></p>" + vocabulary_html()))

# %% [markdown]
# Every verdict is a verdict at its budget. Each rung's budget against the paper's: updates
# per run, seeds, and the step-size budget (learning rate times updates) of F, B and the actor.

# %%
display(HTML(budget_html(profile, others)))

# %% [markdown]
# The unit of analysis is the seed: every interval is over the seeds of a group, and the
# evaluation tasks are the same for every run, so they are not a source of replication:

# %%
from fb_core.train.config import make_config

cfg = make_config(profile)
show_text(
    f"Every run is evaluated on the same {cfg.eval_episodes} (start, goal) tasks, drawn once from the "
    f"evaluation seed {cfg.eval_seed}; a run's success rate over them has a binomial error, which sets the "
    "floor of every standard error of a success rate (the identical-seeds case is not certainty)."
)

# %% [markdown]
# ## How the rules behave
#
# A rule that cannot fail is no test. Each claim's operating characteristic below is computed
# by running *that claim's own rule* (the same code as its verdict) on simulated tables of its
# own layout: the groups it compares, the groups its parts share (claim 5's k = 10 group is in
# every part; claim 13 compares every k with k = 10), the kinds of its parts, the seeds of each
# group, and each group's spread and mean on the rung (`fb_core.analysis.operating`; a test
# checks, table by table, that the simulation's decision is the rule's). The x-axis is s, the
# distance of every part's true effect from its threshold toward the claim, in thresholds: at
# s = 0 every part sits on its threshold (there "holds" must stay at or under 2.5 %), at s = +1
# every "greater" part is at twice its threshold and every "no gain" or equivalence part at no
# effect, at s = -1 the reverse. Curves: the layout's own seeds, then 5 and 8 seeds per group.
# The table adds the worst case for "holds" over the parts' positions: one part at its
# threshold, every other part clearly true. The model of the simulated runs:

# %% tags=["full-width"]
from fb_core.analysis.operating import (
    MODEL_TEXT,
    REPS,
    WORST,
    layouts_by_rung,
    oc_table,
    power_table,
    strongest_layouts,
)
from fb_core.analysis.operating import S_TRUE, curves as oc_curves

show_text(
    "The simulated runs: " + MODEL_TEXT["own"] + f". The worst case over part positions puts one part at "
    f"its threshold and every other part {S_TRUE:g} thresholds beyond it toward the claim, and gives the "
    "chance that this part is decided for (what P(holds) approaches as the other parts become certain), "
    "the largest over the parts, with the part named."
)
layouts = layouts_by_rung(oc_inputs(None, [profile, *others]))
strong = strongest_layouts(layouts)
curves = oc_curves(strong)
show_figure(
    operating_characteristics(curves),
    curves,
    "P(holds) (solid) and P(does not hold) (dashed) of each "
    f"claim's own rule against s, on its strongest rung's layout ({REPS:,} simulated tables per point).",
    name="claims_oc",
    profile=profile,
    interval=None,
    computed=f"simulated decision tables ({REPS:,} per point) on each claim's strongest rung's layout: no training",
)
show_table(
    oc_table(layouts),
    caption="every claim at s = -1, 0 and +1, and the worst case over part positions "
    f"('{WORST}'): on each rung's layout at its own seeds, and on the strongest layout at 5 and 8 seeds per group",
    folded="P(holds) and P(does not hold) of every claim at s = -1, 0, +1 and the worst case, rung by rung "
    "(click to open)",
)

# %% [markdown]
# How many seeds per group would give a claim an 80 % chance of "holds" at s = +1, on its
# strongest layout. What sets it: the spread of one run and the rule's per-run error floor
# (for a success rate, the binomial error of its evaluation episodes), both in thresholds.

# %% tags=["full-width"]
show_table(
    power_table(strong),
    caption="seeds per group for an 80 % chance of 'holds' at s = +1; spread and floor of one run in thresholds",
)

# %% [markdown]
# ## The rules
#
# The smallest effect of interest of each metric, used on both sides of every comparison:

# %%
display(
    HTML(
        "<details><summary>The thresholds, metric by metric (click to open)</summary>"
        + thresholds_html()
        + "</details>"
    )
)

# %% [markdown]
# The comparisons are unpaired (Welch's t), although runs of one seed share their random
# streams: pairing by seed gains precision only if a seed's effect carries over from one
# training point to another. The within-seed correlation between two training points, pooled
# over every pair of points that share their seeds, measured on the runs of the claims page:

# %%
from fb_core.analysis.decide import seed_pairing_correlation

show_table(
    [{"rung": n, **c} for n in [profile, *others] for c in seed_pairing_correlation(runs_table(None, n))],
    caption="pooled within-seed correlation between training points (0: pairing by seed gains nothing)",
    folded="The within-seed correlation, rung by rung (click to open)",
)
display(HTML(rules_html()))

# %% [markdown]
# The same verdicts, with every statistic, come from `python cli.py claims --profile reduced
# --json`; `--export-results FILE.csv` writes the decision table (one row per run and claim
# it is judged for), and `python cli.py claims --results FILE.csv` judges claims 4-16 from such
# a table alone, e.g. the runs of another FB implementation (a table with only some metrics
# makes the claims that need the others "not testable").


# %%
from fb_core.booktools import provenance

provenance("rules", profile, [r for n in [profile, *others] for r in runs_table(None, n)])
