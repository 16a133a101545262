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
# # Return over k x d and k x gamma, as heatmaps (fig:k_z_gamma_heatmap)
#
# **Claim 10**: the best $k$ lies around 5 to 10 across moderate $\gamma$ and $d$; once
# temporal abstraction is in, the return is less sensitive to $d$ (a) than to $\gamma$ (b),
# especially as $\gamma \to 1$. Each cell is the mean episodic return over seeds; a blank cell
# was not trained in this profile (the reduced profile trains a sparse set of points, see
# the hyperparameter page).

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis import figure_table
from fb_core.analysis.claims import continuous_claims
from fb_core.booktools import provenance, show_claims, show_figure, show_header, show_summary
from fb_core.experiments import FIGURES, get_profile
from fb_core.plots.continuous import heatmaps

LABEL = "fig:k_z_gamma_heatmap"
prof = get_profile(profile)
rows = figure_table(LABEL, profile, train_missing=True)
show_header(LABEL, profile)
show_figure(heatmaps(rows, prof.figure_defaults), rows, heatmaps, name="continuous_heatmaps", profile=profile,
            interval="each cell is the mean over the seeds (intervals in the table below)")

# %%
state = [r for r in rows if r["obs"] == "state"]
show_summary(state, ["gamma", "d", "k"], ("episodic_return",))

# %% [markdown]
# ## Verdict

# %%
show_claims(continuous_claims(None, profile, claims=FIGURES[LABEL].claims))
provenance("continuous_heatmaps", profile, rows)
