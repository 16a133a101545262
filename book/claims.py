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
# # The paper's claims, checked one by one
#
# Each verdict below is a statistical decision computed in this notebook from the runs in the
# store (`fb_core.analysis.claims`); none is typed by hand. A verdict is always a verdict *at
# its budget*: the updates per run and the seeds per group stand beside it, for every outcome.
# The rules, with their version and a hash of their definitions, are at the bottom.

# %% tags=["parameters"]
profile = "reduced"

# %%
from IPython.display import HTML, display

from fb_core.analysis import runs_table
from fb_core.analysis.claims import all_claims
from fb_core.analysis.claims_discrete import CLAIMS
from fb_core.analysis.claims_report import (budget_html, claim_head_html, claim_numbers_html, complete_profiles,
                                            ladder_verdicts, oc_inputs, rules_html, summary_text, thresholds_html,
                                            vocabulary_html)
from fb_core.booktools import show_figure, show_table, show_text
from fb_core.plots.claims import forest, forest_rows, operating_characteristics

from fb_core.analysis.claims_report import scorecard_html, slice_readings
from fb_core.analysis.scorecard import scorecard

others = [n for n in complete_profiles(None) if n != profile]
by_profile = {profile: all_claims(None, profile), **ladder_verdicts(None, others)}  # None: the default store
readings = slice_readings(None)  # the committed slices of a rung still in training, each on its own runs

# %% [markdown]
# ## Scorecard
#
# One row per claim; one column per complete rung of the budget ladder and per committed slice
# of a rung still in training. Each cell: the verdict, and the effect that decided it with its
# 95 % interval over seeds (a difference, or x a ratio). Under each row, one computed line of
# why, from the strongest column that judges the claim.

# %% tags=["full-width"]
display(HTML(scorecard_html(scorecard(by_profile, readings))))

# %%
for sentence in summary_text(by_profile):
    show_text(sentence)

# %% [markdown]
# The budget of each rung against the paper's: updates per run, seeds, and the step-size budget
# (learning rate times updates) of F, B and the actor.

# %%
display(HTML(budget_html(profile, others)))

# %% [markdown]
# A longer rung is trained in slices, each committed as its own bundle; the rung gets a
# column once every slice is in. Until then each committed slice has a column of its own in the
# scorecard, judged on its own runs alone (`python cli.py claims --profile long --slice
# NAME`): the comparisons whose two groups the slice holds are decided by the same rules, at
# the slice's budget; a partial reading, not the rung's verdict.

# %% [markdown]
# The unit of analysis is the seed: every interval is over the seeds of a group, and the
# evaluation tasks are the same for every run, so they are not a source of replication:

# %%
from fb_core.train.config import make_config

cfg = make_config(profile)
show_text(f"Every run is evaluated on the same {cfg.eval_episodes} (start, goal) tasks, drawn once from the "
          f"evaluation seed {cfg.eval_seed}; a run's success rate over them has a binomial error, which sets the "
          "floor of every standard error of a success rate (the identical-seeds case is not certainty).")

# %%
display(HTML("<details><summary><b>What a verdict means</b> (click to open)</summary>" + vocabulary_html()
             + "</details>"))

# %% [markdown]
# ## Claim by claim
#
# Claims 1-3 are exact computations on the discrete mazes (no seeds, no training). Claims
# 4-13 compare groups of training runs: each *part* of a claim is one pre-specified comparison
# of two groups of seeds. Its forest plot shows every part's effect and 95 % interval divided
# by the part's threshold (the smallest effect of interest), one marker per rung: a part that
# says "greater" is for the claim when its interval lies right of the dashed line at 1, a "no
# gain" part when it lies left of it, an equivalence when it lies between -1 and 1. Under each
# plot: the group means with their seeds, the effect, its interval and, for an undecided part,
# how many seeds per group would give an 80 % chance of a decision at the effect and spread
# observed (folded under each plot).

# %%
for n in sorted(CLAIMS):
    display(HTML(claim_head_html(n, CLAIMS)))
    rows = forest_rows(by_profile, n)
    if rows:
        show_figure(forest(rows, f"claim {n}"), rows, "Each part's effect divided by the part's threshold, per rung "
                    "of the ladder; colour: the part's outcome.", name=f"claims_forest_{n}", profile=profile,
                    interval="lines: the 95 % interval over seeds of each part's effect")
    display(HTML("<details><summary>The deciding numbers, rung by rung</summary>" + claim_numbers_html(n, by_profile)
                 + "</details>"))

# %% [markdown]
# ## How the rules behave
#
# A rule that cannot fail is no test. Each claim's operating characteristic below is computed
# by running *that claim's own rule* (the same code as its verdict) on simulated tables of its
# own layout: the groups it compares, the groups its parts share (claim 5's k = 10 group is in
# every part; claim 13 compares every k with k = 10), the kinds of its parts, the seeds of each
# group, the spread of each metric on the rung, and each run's value rounded to whole episodes
# or cells as a run reports it (`fb_core.analysis.operating`; a test checks, table by table,
# that the simulation's decision is the rule's). The x-axis is s, the distance of every part's
# true effect from its threshold toward the claim, in thresholds: at s = 0 every part sits on
# its threshold (there "holds" must stay at or under 2.5 %), at s = +1 every "greater" part is
# at twice its threshold and every "no gain" or equivalence part at no effect, at s = -1 the
# reverse. Curves: the layout's own seeds, then 5 and 8 seeds per group.

# %%
from fb_core.analysis.operating import REPS, curves as oc_curves, layouts_by_rung, oc_table, power_table, strongest_layouts

layouts = layouts_by_rung(oc_inputs(None, [profile, *others]))
strong = strongest_layouts(layouts)
curves = oc_curves(strong)
show_figure(operating_characteristics(curves), curves, "P(holds) (solid) and P(does not hold) (dashed) of each "
            f"claim's own rule against s, on its strongest rung's layout ({REPS:,} simulated tables per point).",
            name="claims_oc", profile=profile, interval=None)
show_table(oc_table(layouts), caption="every claim at s = -1, 0 and +1: on each rung's layout at its own seeds, and "
           "on the strongest layout at 5 and 8 seeds per group",
           folded="P(holds) and P(does not hold) of every claim at s = -1, 0, +1, rung by rung (click to open)")

# %% [markdown]
# How many seeds per group would give a claim an 80 % chance of "holds" at s = +1, on its
# strongest layout; the spread of one run, in thresholds, is what sets it.

# %%
show_table(power_table(strong), caption="seeds per group for an 80 % chance of 'holds' at s = +1")

# %% [markdown]
# ## The rules
#
# The smallest effect of interest of each metric, used on both sides of every comparison:

# %%
display(HTML("<details><summary>The thresholds, metric by metric (click to open)</summary>" + thresholds_html()
             + "</details>"))

# %% [markdown]
# The comparisons are unpaired (Welch's t), although runs of one seed share their random
# streams: pairing by seed gains precision only if a seed's effect carries over from one
# training point to another. The within-seed correlation between two training points, pooled
# over every pair of points that share their seeds, measured on the runs of this page:

# %%
from fb_core.analysis.decide import seed_pairing_correlation

show_table([{"rung": n, **c} for n in [profile, *others] for c in seed_pairing_correlation(runs_table(None, n))],
           caption="pooled within-seed correlation between training points (0: pairing by seed gains nothing)")
display(HTML(rules_html()))

# %% [markdown]
# The same verdicts, with every statistic, come from `python cli.py claims --profile reduced
# --json`; `--export-results FILE.csv` writes the decision table (one row per run and claim
# it is judged for), and `python cli.py claims --results FILE.csv` judges claims 4-13 from such
# a table alone, e.g. the runs of another FB implementation (a table with only some metrics
# makes the claims that need the others "not testable").

# %%
from fb_core.booktools import provenance

# the runs of every column: the footer names each results bundle they were imported from
provenance("claims", profile, [r for n in [profile, *others] for r in runs_table(None, n)])
