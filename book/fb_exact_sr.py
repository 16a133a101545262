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
# # FB against the exact SR
#
# A correctness check of the FB losses used by the continuous agent (the book's FB losses),
# on a finite MDP where the SR is known exactly: the Four-Rooms gridworld
# (the discrete gridworlds of the book, resolution 1, slip 0.1, four actions), the uniform random policy, the
# $k$-repeat chain $\tilde P^\pi$ over state-action pairs and $M = (I - \gamma \tilde P^\pi)^{-1}$.
#
# **Setting.** One-hot inputs, so $F$ and $B$ are tables in $\mathbb{R}^{|S||A| \times d}$; no
# actor and no $z$ (the policy is fixed). Transitions are *sampled*: $x_i \sim \rho$ (uniform
# over pairs), $x'_i \sim \tilde P^\pi(x_i, \cdot)$. The loss is the agent's FB loss plus the
# orthonormality loss (coefficient 1), with target networks (Polyak 0.05) and Adam; the columns
# of the measure matrix are the sampled pairs themselves, so that its fixed point is
# $M = I + \gamma \tilde P^\pi M$.
#
# **Data-distribution normalisation.** FB learns a density with respect to the data
# distribution, $F(x)^\top B(y) \approx M(x, y) / \rho(y)$, so the model's SR matrix is
# $\hat M = F B^\top \operatorname{diag}(\rho)$. The **realisation error** (paper, Definition
# "FB Realization Error") is
# $\epsilon_{\text{real}} = \|\hat M - M\|_2 - \sigma_{d+1}(M) \ge 0$:
# how far FB is from the closest rank-$d$ approximation (Eckart-Young-Mirsky: the truncated SVD
# has spectral error exactly $\sigma_{d+1}$). With $\rho$ uniform the FB loss is a
# (bootstrapped) Frobenius regression, whose direct optimum is that truncated SVD.
#
# A unit test bounds $\epsilon_{\text{real}}$ relative to $\|M\|_2$ at $d = 16$, $\gamma = 0.9$.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.booktools import provenance, show_figure, show_table, show_text
from fb_core.fb.tabular import realisation_sweep
from fb_core.plots.discrete import realisation_errors

from fb_core.discrete.settings import discrete_settings

ds_ = discrete_settings(profile)  # the profile's sweep
settings = dict(ds=ds_.realisation_ds, ks=ds_.realisation_ks, steps=ds_.realisation_steps)
GAMMA = 0.9
rows = realisation_sweep(gamma=GAMMA, **settings)
# what the page computes, for the figure's provenance and the footer (it trains, but no run of the run store)
COMPUTED = (
    f"tabular FB trained on this page against the exact SR of {rows[0]['env']} (gamma {GAMMA:g}): {len(rows)} "
    f"trainings, one per (k, d) for k in {list(settings['ks'])} and d in {list(settings['ds'])}, "
    f"{settings['steps']} Adam steps of 512 sampled transitions each, seed 0 (no run of the run store)"
)
show_table(
    rows,
    ["k", "d", "error_2", "sigma_d1", "realisation_error", "relative"],
    caption=f"gamma = {GAMMA:g}, {rows[0]['pairs']} state-action pairs, {settings['steps']} Adam steps of 512 "
    "transitions (error_2 = ||M^ - M||_2, sigma_d1 = sigma_d+1(M), relative = realisation error / ||M||_2)",
)

# %%
show_figure(
    realisation_errors(rows, profile),
    rows,
    realisation_errors,
    name="fb_exact_sr",
    profile=profile,
    interval="one tabular FB training per point (the sweep's seed): no interval",
    computed=COMPUTED,
)

# %% [markdown]
# The realisation error is to be read against $\|M\|_2 = 1/(1-\gamma)$:

# %%
lo, hi = min(rows, key=lambda r: r["relative"]), max(rows, key=lambda r: r["relative"])
show_text(
    f"Realisation error / ||M||_2 over the sweep: from {lo['relative']:.3f} (k = {lo['k']}, d = {lo['d']}) to "
    f"{hi['relative']:.3f} (k = {hi['k']}, d = {hi['d']}); ||M||_2 = {1 / (1 - GAMMA):.0f} at gamma {GAMMA:g}."
)

# %% [markdown]
# ## Definitions used by the continuous FB runs
#
# The continuous trainer logs these at every evaluation; the code is the reference (the
# trainer's diagnostics and the FB losses). On a batch of $N$
# replay transitions $(s_i, a_i, s'_i)$ of the member (its training exploration protocol):
#
# - **FB loss terms**: $\tfrac12 \operatorname{mean}_{i \ne j} (M_{ij} - \gamma T_{ij})^2$
#   (off-diagonal) and $\operatorname{mean}_i M_{ii}$ (diagonal), with
#   $M_{ij} = F(s_i, a_i, z_i)^\top B(s'_j)$ and the target
#   $T_{ij} = \min_e \bar F_e(s'_i, a'_i, z_i)^\top \bar B(s'_j)$, the minimum over the two
#   members $e$ of the target forward ensemble.
# - **Orthonormality error**: $\operatorname{mean}_{i \ne j} (B_i^\top B_j)^2 - 2 \operatorname{mean}_i \|B_i\|^2 + d$,
#   an unbiased estimate of $\|\mathbb{E}[B B^\top] - I\|_F^2$.
# - **Bellman errors** for the evaluation goals: row $i$ gets $z_i = \operatorname{proj}(B(g_{i \bmod 50}))$,
#   $Q(s, a) = \min_e F_e(s, a, z_i)^\top z_i$, FB's implicit reward
#   $r_z(s') = B(s')^\top \Sigma^+ z$ with $\Sigma = \operatorname{mean}_j B(s'_j) B(s'_j)^\top$
#   (the reward whose $\mathbb{E}_\rho[B r]$ is $z$), and
#   $\delta_i = Q(s_i, a_i) - r_{z_i}(s'_i) - \gamma\, Q(s'_i, \mu(s'_i, z_i))$ with $\gamma$
#   the nominal discount and $\mu$ the deterministic actor.
#   *Absolute* Bellman error $= \operatorname{mean}_i |\delta_i|$;
#   *normalised* $= \operatorname{mean}_i |\delta_i| / \operatorname{mean}_i |Q(s_i, a_i)|$.
# - **Effective rank of $F B^\top$** (paper, appendix "Spectral Metrics"): one
#   $z \sim \operatorname{proj}(\mathcal N(0, I))$ shared by all rows,
#   $\hat M_{ij} = \operatorname{mean}_e F_e(s_i, a_i, z)^\top B(s'_j)$, each row
#   softmax-normalised and scaled to sum to $1/(1-\gamma)$; stable rank
#   $\sum_i \sigma_i^2 / \sigma_1^2$ and normalised spectral entropy
#   $-\sum_i p_i \log p_i / \log \beta$ of its singular values ($\beta = N = 512$).
# - **Coverage**: the share of free maze cells that contain a position of the member's
#   replay buffer (states and next states, episode starts included).
# - **Success rate / return**: 50 evaluation episodes with distinct random start and goal cells,
#   the same for every run, deterministic actor with $z = \operatorname{proj}(B(\text{goal}))$,
#   time limit 1000 base steps for every $k$; the **random baseline** of each $k$ plays uniform
#   random actions (each held $k$ base steps) on the same episodes.
# - **Divergence**: a member whose loss is non-finite, or whose batch mean $|Q|$ exceeds
#   the divergence bound ($10^5$), stops training at that step (its parameters are frozen) and
#   is reported as diverged with that step; what was logged is kept.

# %%
provenance("fb_exact_sr", profile, computed=COMPUTED)
