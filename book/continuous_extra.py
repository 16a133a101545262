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
# # Fig. 6: Input type and horizon
# <small>paper label: fig:ablations_extra</small>
#
# (a) The return against $k$ with image observations (a DrQ-style CNN encoder) beside
# state observations (RBF features of $(x, y)$), where the profile trains image runs.
# (b) Every trained $(\gamma, k)$ pair at the default $d$, placed at its effective horizon
# $1 / (1 - \gamma^{1/k})$ in base environment steps, with a marker area proportional to
# its mean return.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.paper_here import figure_verdicts
from fb_core.booktools import (provenance, show_departures, show_figure, show_header, show_paper_here, show_summary,
                               show_text)
from fb_core.experiments import get_profile
from fb_core.plots.continuous import ablations_extra

LABEL = "fig:ablations_extra"
prof = get_profile(profile)
rows = figure_table(LABEL, profile, train_missing=True)
n_img = sum(r["obs"] == "pixels" for r in rows)
show_header(LABEL, profile)
show_text(f"Image runs in this profile: {n_img}" + ("" if n_img else "; panel (a), input type, needs them and is "
                                                      "left out (the full profile trains them)") + ".")
show_figure(ablations_extra(rows, prof.figure_defaults), rows,
            ablations_extra if n_img else "(b) Every trained (gamma, k) pair at the default d placed at its effective "
            "horizon 1 / (1 - gamma^(1/k)), marker area proportional to its mean return.",
            name="continuous_extra", profile=profile,
            interval="seeds" if n_img else "each marker is the mean over the seeds, without an interval")

# %% [markdown]
# ## Paper / Here

# %%
show_paper_here(figure_verdicts(LABEL, profile))

# %% [markdown]
# ## Departures from the paper

# %%
show_departures(profile, LABEL, rows)

# %% [markdown]
# ## The numbers
# State inputs at the default $d$; the horizon is $1 / (1 - \gamma^{1/k})$ base steps.

# %%
state = [dict(r, horizon=round(r["effective_horizon"])) for r in rows
         if r["obs"] == "state" and r["d"] == prof.figure_defaults["d"]]
show_summary(state, ["gamma", "k", "horizon"], ("episodic_return", "success_rate"),
             caption=f"state inputs at d {prof.figure_defaults['d']}")
provenance("continuous_extra", profile, rows)
