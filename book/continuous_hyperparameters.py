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
# # Hyperparameters (tab:hyperparameters)
#
# Generated from the code: the full profile's resolved training configuration (the paper's
# appendix table; `fb_core.train.config` marks where each value comes from) beside the reduced
# profile's, with the reason for every deviation, recorded in the profile data
# (`fb_core/experiments/profiles.py`). A test fails if a value differs without a reason.
# The last rows describe the sweeps: which runs each profile trains.

# %% tags=["parameters"]
profile = "reduced"

# %%
from IPython.display import Markdown, display

from fb_core.analysis.hyperparameters import hyperparameter_markdown
from fb_core.experiments import get_profile

display(Markdown(f"This book was built with the profile: {get_profile(profile).description}\n\n"
                 + hyperparameter_markdown()))

# %% [markdown]
# ## The runs of each profile, study by study
# A *study* is a group of points each trained once per seed; the figures name the studies they
# read, and a run several figures use is trained once.

# %%
from fb_core.booktools import provenance, show_table

for name in ("reduced", "full"):
    p = get_profile(name)
    show_table([{"study": s.name, "points": len(s.points), "seeds": len(s.seeds), "claims": ", ".join(map(str, s.claims)),
                 "why": s.why} for s in p.studies], caption=f"{name}: {p.budget}")
provenance("continuous_hyperparameters", profile)
