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
# Each verdict is computed here from the runs: a column per rung, each cell the verdict and the
# effect that decided it (95 % interval over seeds; x: a ratio). The rules: [the rules page](rules).

# %% tags=["parameters"]
profile = "reduced"

# %% tags=["full-width"]
from IPython.display import HTML, display

from fb_core.analysis import runs_table
from fb_core.analysis.claims import all_claims, lr_sensitivity_reading
from fb_core.analysis.claims_discrete import CLAIMS
from fb_core.analysis.claims_report import complete_profiles, ladder_verdicts, rung_so_far, rung_so_far_rows
from fb_core.booktools.claims_html import claim_head_html, claim_numbers_html, scorecard_html
from fb_core.analysis.scorecard import scorecard
from fb_core.booktools import show_figure, show_text
from fb_core.booktools.origins import claim_runs
from fb_core.plots.claims import forest, forest_rows

others = [n for n in complete_profiles(None) if n != profile]
by_profile = {profile: all_claims(None, profile), **ladder_verdicts(None, others)}  # None: the default store
readings = rung_so_far(None)  # a rung still in training: its committed slices' runs, judged together
display(HTML(scorecard_html(scorecard(by_profile, readings))))

# %% [markdown]
# ## Claim by claim
#
# Claims 1-3 are exact; 4-16 compare groups of runs, one comparison per *part*. A forest plot shows
# each part's effect and 95 % interval per rung, in thresholds from its threshold (right of the
# dashed 0: for the claim), coloured by its outcome after Holm's correction.

# %%
columns = {**by_profile, **readings}  # every complete rung, then a rung in training so far: the scorecard's columns
# the runs of every column (a rung in training: its committed slices'), for each figure's provenance and the footer
page_runs = [r for n in [profile, *others] for r in runs_table(None, n)] + rung_so_far_rows(None)
for n in sorted(CLAIMS):
    display(HTML(claim_head_html(n, CLAIMS)))
    rows = forest_rows(columns, n)
    if rows:
        # untitled: the heading above names the claim
        show_figure(forest(rows), rows, f"Claim {n}'s parts, per rung.", name=f"claims_forest_{n}",
                    profile=profile, interval="lines: the 95 % interval over seeds of each part's effect", brief=True,
                    runs=claim_runs(page_runs, n))  # the runs that carry claim n: the figure's rungs and bundles
    display(HTML("<details><summary>The deciding numbers, rung by rung</summary>" + claim_numbers_html(n, columns)
                 + "</details>"))
    if n == 6:  # a sensitivity study under claim 6, not one of its parts (claims.lr_sensitivity)
        lr = lr_sensitivity_reading(None, "long")
        show_text(f"Sensitivity ({lr['profile']} rung, long-9: B and the actor at a tenth of F's learning rate, the "
                  f"paper's ratio, where the rungs use one rate): {lr['text']}.")

# %% [markdown]
# How the verdicts are decided: [the rules page](rules). Every statistic: `python cli.py claims
# --profile reduced --json`; another implementation's runs: `python cli.py claims --results FILE.csv`.

# %% tags=["remove-input"]
from fb_core.booktools import provenance

# the runs of every column (a rung in training: its committed slices'): the footer names each results bundle they
# were imported from
provenance("claims", profile, page_runs)
