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
# # Table 1: Hyperparameters
# <small>paper label: tab:hyperparameters</small>
#
# Generated from the code: the full profile's resolved training configuration (the paper's
# appendix table, with where each value comes from in the trainer's configuration) beside
# a rung of the budget ladder, with the reason for every departure, recorded in the profile
# data. A test fails if a value differs without a reason. The page leads with the strongest
# rung a figure page leads with (the longest rung with every run of some figure in the
# store), as those pages do; the departures of the other rungs the pages lead with, and of the
# rung this book regenerated, are folded under it. The first table lists the departures that
# matter most to a reader of the figures; the last ones describe the sweeps: which runs each
# profile trains.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis.departures import departures
from fb_core.analysis.hyperparameters import (
    conventions_display,
    conventions_effect,
    hyperparameter_sections,
    EFFECT_METRICS,
)
from fb_core.analysis.rungs import page_leads, rung_text
from fb_core.booktools import provenance, show_departures, show_table, show_text
from fb_core.experiments import get_profile
from fb_core.experiments.profiles import PROFILES

leads = page_leads(profile)  # the rungs the figure pages lead with, strongest first; the built rung last
rung = leads[0]["rung"]
led = "; ".join(f"{e['rung']}: {', '.join(e['figures'])}" for e in leads if e["figures"])
show_text(
    f"This book was built with the profile {get_profile(profile).description}. The figure pages lead with "
    f"the longest rung whose runs of their figure are all in the store ({led}); this page leads with "
    f"{rung_text(rung)}" + (f", the {profile} rung's departures folded below it." if rung != profile else ".")
)
show_departures(rung)
for other in leads[1:]:  # the other rungs a page leads with, and the rung this book regenerated
    deps = departures(other["rung"])
    why = f"the rung of {', '.join(other['figures'])}" if other["figures"] else "the rung this book regenerated"
    show_table(
        [{"setting": d["what"], "the paper": d["paper"], other["rung"]: d["here"], "why": d["why"]} for d in deps],
        ["setting", "the paper", other["rung"], "why"],
        caption=f"where the {other['rung']} profile departs from the paper ({why})",
        folded=f"The {other['rung']} rung ({why}): {len(deps)} departures from the paper (click to open)",
    )

# %% [markdown]
# ## Every setting against the paper's
# One table per part of the configuration, folded (click a line to open it): every field's
# value in the paper's setting and in the rung this page leads with, with the reason for each
# departure.

# %%
for section, rows in hyperparameter_sections(rung).items():
    show_table(rows, caption=section, folded=f"{section}: {len(rows)} settings (click to open)")

# %% [markdown]
# ## FB conventions: where the reference code bases differ
# The FB agent follows Meta Motivo (facebookresearch/metamotivo), the paper's code base,
# where it and controllable_agent (facebookresearch/controllable_agent) differ, and where
# our first version differed from both; each such choice is a named field of the training
# configuration, documented with its source. The table is generated from those fields:
# every choice, where it comes from, and which one each profile uses (the last choice of
# each field is our first version's).

# %%
rows, notes = conventions_display()
show_table(
    rows,
    ["field", "choice", "source", "full", "reduced"],
    folded=f"{len({r['field'] for r in rows})} conventions, {len(rows)} choices with their sources (click to open)",
)
for note in notes:
    show_text(note)

# %% [markdown]
# ### What the conventions change, measured
# All of the first version's conventions together against the new defaults, on the reduced
# profile (Four-Rooms, two $k$ and two nominal $\gamma$), with the random-action baseline held
# $k$ steps, the share of maze cells visited (coverage) and the stable rank of $F B^\top$.
# The numbers are read from the committed measurement, which its benchmark script
# regenerates; the effect of each convention alone was not measured.

# %%
effect, notes = conventions_effect()
if effect:
    show_table(
        effect,
        ["arm", "k", "gamma", "diverged", *EFFECT_METRICS.values()],
        digits=2,
        caption="legacy: version 1's conventions, new: the defaults; mean over the seeds with the seed "
        "interval (random: actions held k steps)",
    )
for note in notes:
    show_text(note)

# %% [markdown]
# ## The runs of each profile, study by study
# A *study* is a group of points each trained once per seed; the figures name the studies
# they read, and a run several figures use is trained once.

# %%
for name in PROFILES:
    p = get_profile(name)
    show_table(
        [
            {
                "study": s.name,
                "points": len(s.points),
                "seeds": len(s.seeds),
                "claims": ", ".join(map(str, s.claims)),
                "why": s.why,
            }
            for s in p.studies
        ],
        caption=f"{name}: {p.budget}",
        folded=f"{name}: {len(p.studies)} studies (click to open)",
    )
provenance("continuous_hyperparameters", profile)
