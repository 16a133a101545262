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
from fb_core.analysis.claims_report import (budget_html, claim_head_html, claim_numbers_html, complete_profiles, glance_html,
                                            ladder_verdicts, oc_curves, oc_summary, rules_html, strongest,
                                            summary_text, thresholds_html, vocabulary_html)
from fb_core.booktools import show_figure, show_table, show_text
from fb_core.plots.claims import forest, forest_rows, operating_characteristics

others = [n for n in complete_profiles(None) if n != profile]
by_profile = {profile: all_claims(None, profile), **ladder_verdicts(None, others)}  # None: the default store
for sentence in summary_text(by_profile):
    show_text(sentence)

# %% [markdown]
# ## At a glance
#
# One row per claim; one column per rung of the budget ladder whose runs are all in the store
# (the book imports the committed results bundles), with the seeds per group under each
# verdict. The numbers behind each verdict are in the claim's section below.

# %% tags=["full-width"]
display(HTML(glance_html(by_profile, CLAIMS)))

# %% [markdown]
# The budget of each rung against the paper's: updates per run, seeds, and the step-size budget
# (learning rate times updates) of F, B and the actor.

# %%
display(HTML(budget_html(profile, others)))

# %% [markdown]
# ## Slices of a rung still in training
#
# A longer rung is trained in slices, each committed as its own bundle; the rung gets a column
# above once every slice is in. Until then each committed slice is judged on its own runs
# alone (`python cli.py claims --profile long --slice NAME`): the comparisons whose two groups
# the slice holds are decided by the same rules, at the slice's budget; this is a partial
# reading, not the rung's verdict.

# %% tags=["full-width"]
from fb_core.analysis.claims_report import slice_readings, slices_html

display(HTML(slices_html(slice_readings(None), CLAIMS)))

# %% [markdown]
# The unit of analysis is the seed: every interval is over the seeds of a group, and the
# evaluation tasks are the same for every run, so they are not a source of replication:

# %%
from fb_core.train.config import make_config

cfg = make_config(profile)
show_text(f"Every run is evaluated on the same {cfg.eval_episodes} (start, goal) tasks, drawn once from the "
          f"evaluation seed {cfg.eval_seed}; a run's success rate over them has a binomial error, which sets the "
          "floor of every standard error of a success rate (the identical-seeds case is not certainty).")

# %% [markdown]
# ## What a verdict means

# %%
display(HTML(vocabulary_html()))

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
# observed.

# %%
for n in sorted(CLAIMS):
    display(HTML(claim_head_html(n, CLAIMS)))
    rows = forest_rows(by_profile, n)
    if rows:
        show_figure(forest(rows, f"claim {n}"), rows, "Each part's effect divided by the part's threshold, per rung "
                    "of the ladder; colour: the part's outcome.", name=f"claims_forest_{n}", profile=profile,
                    interval="lines: the 95 % interval over seeds of each part's effect")
    display(HTML(claim_numbers_html(n, by_profile)))

# %% [markdown]
# ## How the rules behave
#
# A rule that cannot fail is no test. The operating characteristic below is computed by
# simulating each claim's rule itself (the same code as the verdicts), with the spread of its
# first part observed on the strongest rung: the chance that the claim holds (solid) or does
# not hold (dashed) against the true effect in units of the part's threshold, with 3, 5 and 10
# seeds per group. Every part of a claim is given the same effect.

# %%
curves = oc_curves(by_profile[strongest(by_profile)])
show_figure(operating_characteristics(curves), curves, "P(holds) and P(does not hold) of each claim's rule against "
            "the true effect, by simulation of the rule (2,000 repetitions per point).", name="claims_oc",
            profile=profile, interval=None)
show_table(oc_summary(curves), caption="claims 5, 6 and 13: the chance of each verdict at no effect, at the "
           "threshold and at twice the threshold")

# %% [markdown]
# ## The rules
#
# The smallest effect of interest of each metric, used on both sides of every comparison:

# %%
display(HTML(thresholds_html()))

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
