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
from fb_core.analysis.claims_discrete import CLAIMS, NOT_YET, discrete_claims
from fb_core.discrete.settings import discrete_settings

verdicts = {c["claim"]: c for c in discrete_claims(discrete_settings(profile))}
try:  # the continuous claims, from the run store (fb_core.analysis.claims)
    from fb_core.analysis.claims import continuous_claims
except ImportError:
    continuous_claims = None
if continuous_claims is not None:
    for c in continuous_claims(None, profile):
        verdicts[c["claim"]] = c
for n in CLAIMS:
    verdicts.setdefault(n, {"claim": n, "verdict": NOT_YET, "evidence": "the continuous experiments are not part of the book yet"})

print(f"profile: {profile}\n")
for n, text in CLAIMS.items():
    v = verdicts[n]
    print(f"{n:>2}. [{v['verdict']}] {text}\n    evidence: {v['evidence']}\n")
