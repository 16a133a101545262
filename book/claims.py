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
# Each verdict below is computed in this notebook from the data of the profile that built the
# book (`fb_core.analysis`); none is typed by hand. Verdicts: *holds*, *does not hold*,
# *not testable at this budget* (with the reason), or *not yet reproduced* (the code for that
# part of the paper is not in the book yet).

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis.claims import all_claims
from fb_core.analysis.claims_discrete import CLAIMS

verdicts = {c["claim"]: c for c in all_claims(None, profile)}  # None: the default run store
print(f"profile: {profile}\n")
for n, text in CLAIMS.items():
    v = verdicts[n]
    print(f"{n:>2}. [{v['verdict']}] {text}\n    evidence: {v['evidence']}\n")

# %% [markdown]
# The rules behind each verdict are the docstrings of `fb_core.analysis.claims_discrete`
# (claims 1 to 3) and `fb_core.analysis.claims` (claims 4 to 13). The same table is printed
# in a terminal by `python cli.py claims --profile reduced` (`--json` for a list of objects).

# %%
from fb_core.analysis import runs_table
from fb_core.booktools import provenance

provenance("claims", profile, runs_table(None, profile))
