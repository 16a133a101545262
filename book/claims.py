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
# Each verdict is a statistical decision computed here from the runs, at its budget: a column
# per rung (a rung in training: its committed slices), each cell the verdict and the effect that
# decided it (95 % interval over seeds; x: a ratio), under each row a computed line of why. How
# the rules decide: [the rules page](rules).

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
# Claims 1-3 are exact computations on the discrete mazes; claims 4-16 compare groups of
# training runs, one pre-specified comparison per *part*. Every forest plot below shows each
# part's effect as its distance from the part's threshold toward the claim, in thresholds, a
# marker per rung, a line for its 95 % interval over seeds, coloured by the part's outcome: for
# the claim when the whole line lies right of the dashed 0, against it when wholly left. A rung
# in training (long) is judged on its committed slices together; a comparison they do not hold
# is "not testable" there.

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
        show_text(f"Sensitivity ({lr['profile']} rung): {lr['text']}. The rungs train F, B and the actor at one "
                  "learning rate where the paper gives B and the actor a tenth of F's; the long rung's slice "
                  "long-9 retrains k = 10 and k = 50 with the paper's ratio.")

# %% [markdown]
# How each verdict is decided, each rung's budget against the paper's, the rules' operating
# characteristic and their version: [the rules page](rules). The same verdicts, with every statistic, come from
# `python cli.py claims --profile reduced --json`; `--export-results FILE.csv` writes the
# decision table, and `python cli.py claims --results FILE.csv` judges claims 4-16 from such a
# table alone, e.g. the runs of another FB implementation.

# %%
from fb_core.booktools import provenance

# the runs of every column (a rung in training: its committed slices'): the footer names each results bundle they
# were imported from
provenance("claims", profile, page_runs)
