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
# Each verdict below is a statistical decision computed in this notebook from the data of the
# profile that built the book (`fb_core.analysis.claims`); none is typed by hand. The rules
# were written before the numbers were looked at and are one click away at the bottom. First,
# the budget these verdicts rest on, against the paper's:

# %% tags=["parameters"]
profile = "reduced"

# %%
from IPython.display import HTML, display

from fb_core.analysis.claims import all_claims
from fb_core.analysis.claims_discrete import CLAIMS
from fb_core.analysis.claims_report import budget_html, claims_table_html, rules_html, vocabulary_html

display(HTML(budget_html(profile)))

# %% [markdown]
# ## What a verdict means

# %%
display(HTML(vocabulary_html()))

# %% [markdown]
# ## The verdicts
#
# Claims 1-3 are exact computations on the discrete mazes (no seeds, no training). Claims
# 4-13 compare groups of training runs: each row lists the pre-specified comparisons (the
# *parts* of the claim), each with the group means, their number of seeds *n*, the
# difference and its interval; the budget column gives the gradient updates per run against
# the paper's, the seeds per group and the base environment steps per k.

# %%
verdicts = all_claims(None, profile)  # None: the default run store ($FB_RUNS_DIR)
display(HTML(claims_table_html(verdicts, CLAIMS)))

# %% [markdown]
# The same verdicts, with every statistic, come from `python cli.py claims --profile reduced
# --json`; `--export-results FILE.csv` writes the per-run table they are computed from, and
# `python cli.py claims --results FILE.csv` judges claims 4-13 from such a table alone, e.g.
# the runs of another FB implementation.

# %% [markdown]
# ## Verdicts across budgets
#
# One column per profile of the budget ladder (reduced, extended, full) whose runs are all in
# the run store: which claims hold at every budget, which appear only with longer training,
# and which vanish. A profile appears once its sweep is complete (`python cli.py sweep
# --profile extended`, or `python cli.py results import FILE` of a results bundle); the book
# of a profile imports the committed bundles of the cheaper rungs (results/reduced.tar.gz for
# the extended book), so their columns need no training.

# %%
from fb_core.analysis.claims_report import complete_profiles, ladder_html, ladder_verdicts

others = [n for n in complete_profiles(None) if n != profile]
by_profile = {profile: verdicts, **ladder_verdicts(None, others)}
display(HTML(ladder_html(by_profile, CLAIMS)))

# %%
display(HTML(rules_html()))

# %%
from fb_core.analysis import runs_table
from fb_core.booktools import provenance

# the runs of every column: the footer names each results bundle they were imported from
provenance("claims", profile, [r for n in [profile, *others] for r in runs_table(None, n)])
