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
from fb_core.booktools.claims_html import claim_head_html, claim_numbers_html, scorecard_html, verdict_words_html
from fb_core.analysis.scorecard import scorecard
from fb_core.booktools import show_figure, show_text
from fb_core.booktools.origins import claim_runs
from fb_core.analysis.plainwords import trend_sentence, verdict_sentence
from fb_core.analysis.scorecard import columns as card_columns
from fb_core.plots.forest import forest, forest_rows

others = [n for n in complete_profiles(None) if n != profile]
by_profile = {profile: all_claims(None, profile), **ladder_verdicts(None, others)}  # None: the default store
readings = rung_so_far(None)  # a rung still in training: its committed slices' runs, judged together
display(HTML(scorecard_html(scorecard(by_profile, readings))))

# %% [markdown]
# ## Claim by claim
#
# Claims 1-3 are exact; 4-16 compare groups of runs, one comparison per *part*. Under each claim:
# its verdict on the strongest rung in plain words, the deciding comparison's effect on every rung
# that makes the same comparison, and, folded, a forest plot of every part: the effect and its 95 %
# interval on the claim's own scale (a difference, or a ratio on a log axis), no effect drawn solid,
# the threshold dashed, the side for the claim shaded, coloured by the outcome after Holm's
# correction (the lines are the intervals before it).

# %%
columns = {**by_profile, **readings}  # every complete rung, then a rung in training so far: the scorecard's columns
# the runs of every column (a rung in training: its committed slices'), for each figure's provenance and the footer
page_runs = [r for n in [profile, *others] for r in runs_table(None, n)] + rung_so_far_rows(None)
ladder = card_columns(by_profile, readings)  # the scorecard's columns in ladder order, the strongest last
for n in sorted(CLAIMS):
    display(HTML(claim_head_html(n, CLAIMS)))
    judged = [(name, v) for name, vs in ladder for v in vs if v.claim == n and v.verdict != "not testable"]
    name, v = judged[-1] if judged else (ladder[-1][0], next(v for v in ladder[-1][1] if v.claim == n))
    trend = trend_sentence(ladder, n)
    display(HTML(verdict_words_html(name, verdict_sentence(v), trend)))
    rows = forest_rows(columns, n)
    if rows:
        # untitled: the heading above names the claim; folded under the sentence that says what it shows
        show_figure(
            forest(rows),
            rows,
            f"Claim {n}'s parts, per rung, on the claim's own scale.",
            name=f"claims_forest_{n}",
            profile=profile,
            brief=True,
            interval="lines: each part's 95 % interval over seeds before Holm's correction; colour: its "
            "outcome after it",
            runs=claim_runs(page_runs, n),  # the runs that carry claim n
            fold=f"Forest plot: claim {n}'s {len({r['comparison'] for r in rows})} comparisons, every rung",
        )
    display(
        HTML(
            "<details><summary>The deciding numbers, rung by rung</summary>"
            + claim_numbers_html(n, columns)
            + "</details>"
        )
    )
    if n == 6:  # a sensitivity study under claim 6, not one of its parts (claims.lr_sensitivity)
        lr = lr_sensitivity_reading(None, "long")
        show_text(
            f"Sensitivity ({lr['profile']} rung, long-9: B and the actor at a tenth of F's learning rate, the "
            f"paper's ratio, where the rungs use one rate): {lr['text']}."
        )

# %% [markdown]
# How the verdicts are decided: [the rules page](rules). Every statistic: `python cli.py claims
# --profile reduced --json`; another implementation's runs: `python cli.py claims --results FILE.csv`.

# %% tags=["remove-input"]
from fb_core.booktools import provenance

# the runs of every column (a rung in training: its committed slices'): the footer names each results bundle they
# were imported from
provenance("claims", profile, page_runs)
