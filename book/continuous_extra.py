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
from fb_core.analysis import figure_table
from fb_core.analysis.claims import continuous_claims
from fb_core.booktools import provenance, show_claims, show_figure, show_header, show_summary
from fb_core.experiments import FIGURES, get_profile
from fb_core.plots.continuous import ablations_extra

LABEL = "fig:ablations_extra"
prof = get_profile(profile)
rows = figure_table(LABEL, profile, train_missing=True)
show_header(LABEL, profile)
show_figure(ablations_extra(rows, prof.figure_defaults), rows, ablations_extra, name="continuous_extra", profile=profile)

# %%
state = [r for r in rows if r["obs"] == "state" and r["d"] == prof.figure_defaults["d"]]
for r in state:
    r["horizon"] = round(r["effective_horizon"])
n_img = sum(r["obs"] == "pixels" for r in rows)
show_summary(state, ["gamma", "k", "horizon"], ("episodic_return", "success_rate"),
             caption=f"state inputs at d {prof.figure_defaults['d']} (horizon: 1 / (1 - gamma^(1/k)) base steps); "
                     f"image runs in this profile: {n_img}")

# %% [markdown]
# ## Verdicts

# %%
show_claims(continuous_claims(None, profile, claims=FIGURES[LABEL].claims))
provenance("continuous_extra", profile, rows)
