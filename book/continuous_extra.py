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
# # Input type and effective horizon (fig:ablations_extra)
#
# **Claims 11 and 12.** (a) The effect of $k$ with image observations (a DrQ-style CNN
# encoder) beside state observations (RBF features of $(x, y)$). (b) Every trained
# $(\gamma, k)$ pair at the default $d$, placed at its effective horizon
# $1 / (1 - \gamma^{1/k})$ in base environment steps, with a marker area proportional to its
# mean return: at a similar horizon, a lower nominal $\gamma$ with a larger $k$ should beat a
# high $\gamma$ with $k = 1$.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import aggregate, figure_table, page_header, table_text
from fb_core.analysis.claims import continuous_claims
from fb_core.experiments import FIGURES, get_profile
from fb_core.plots.continuous import ablations_extra

LABEL = "fig:ablations_extra"
prof = get_profile(profile)
rows = figure_table(LABEL, profile, train_missing=True)
print(page_header(LABEL, profile))
fig = ablations_extra(rows, prof.figure_defaults)

# %%
state = [r for r in rows if r["obs"] == "state" and r["d"] == prof.figure_defaults["d"]]
agg = aggregate(state, ["gamma", "k"], "episodic_return")
for a in agg:
    a["horizon"] = round(1.0 / (1.0 - a["gamma"] ** (1.0 / a["k"])))
print(table_text(agg, ["gamma", "k", "horizon"]))
print("image runs in this profile:", sum(r["obs"] == "pixels" for r in rows))

# %% [markdown]
# ## Verdicts

# %%
for c in continuous_claims(None, profile, claims=FIGURES[LABEL].claims):
    print(f"claim {c['claim']}: {c['verdict']}\n  {c['evidence']}\n")
