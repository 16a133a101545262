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
# # Theory: two spectral bounds
#
# The paper's theory uses a base discount $\gamma$ and gives the $k$-repeat MDP the discount
# $\gamma^k$, with $\tilde M = (I - \gamma^k \tilde P^\pi)^{-1}$. We check, on a discrete
# Four-Rooms, across $k$ and $d$:
#
# 1. Lemma "Eigenvalue Contraction":
#    $|\lambda_{d+1}(\tilde P^\pi)| \le C_\text{rep} |\lambda_{d+1}(\mathbf P_\mathcal A)|^k$ with
#    $C_\text{rep} = (2|S||A| - 1)\,\kappa(S)\,\kappa(U)\,\sqrt{|A|}$, where
#    $\mathbf P_\mathcal A = \mathrm{diag}(P_{a_1}, \dots, P_{a_{|A|}})$, $S$ the eigenvector
#    matrix of $\tilde P^\pi$ and $U$ that of $\mathbf P_\mathcal A$;
# 2. step 1 of the proof of the optimality-gap lemma:
#    $\sigma_{d+1}(\tilde M) \le \kappa(S) / (1 - \gamma^k |\lambda_{d+1}(\tilde P^\pi)|)$.
#
# Eigenvalues are ordered by modulus; $\kappa$ is the condition number of LAPACK's
# eigenvector matrix (unit-norm columns). Where an assumption fails we say so: a defective
# matrix (no invertible eigenvector matrix: $\kappa > 10^{12}$), or $d < |A|$, where
# $\mathbf P_\mathcal A$ has $|A|$ unit eigenvalues and the lemma cannot decay with $k$.

# %% tags=["parameters"]
profile = "reduced"

# %%
from fb_core.analysis.claims_discrete import claim3
from fb_core.booktools import provenance, show_figure, show_paper_here, show_table, show_text
from fb_core.discrete import check_bounds, make_grid_mdp
from fb_core.discrete.settings import discrete_settings
from fb_core.plots.discrete import theory_bounds

s = discrete_settings(profile)
mdp = make_grid_mdp(s.env, s.theory_resolution, s.slip)
checks = check_bounds(mdp, s.theory_ks, s.theory_ds, s.theory_gamma)
show_text(
    f"{s.env}, resolution {s.theory_resolution}, slip {s.slip}, {mdp.num_states} states x {mdp.num_actions} "
    f"actions; base gamma {s.theory_gamma} (the k-repeat MDP uses gamma^k); k in {list(s.theory_ks)}, "
    f"d in {list(s.theory_ds)}."
)
show_figure(theory_bounds(checks), checks, theory_bounds, name="theory", profile=profile, interval="exact")

# %% [markdown]
# **Reading.** Solid lines are measured, dashed lines the bounds (in (a), the lemma's rate
# $|\lambda_{d+1}(\mathbf P_\mathcal A)|^k$ without its constant). An eigenvalue of a
# stochastic matrix has modulus at most 1, so the lemma says something only where its
# right-hand side is below 1; $C_\text{rep}$ multiplies $2|S||A|-1$ by two eigenvector
# condition numbers. The paper expects the measured decay to be faster than the worst-case
# bound; the result below compares the measured decay per unit $k$ with the bound's rate.
#
# ## Paper / Here

# %%
show_paper_here([claim3(checks)])

# %% [markdown]
# ## Both sides of both inequalities

# %%
show_table(
    [
        {
            "k": c.k,
            "d": c.d,
            "|λ_d+1(P~)|": c.lambda_pt,
            "|λ_d+1(P_A)|": c.lambda_pa,
            "κ(S)": c.kappa_S,
            "C_rep": c.c_rep,
            "lemma rhs": c.contraction_rhs,
            "holds": c.contraction_holds,
            "note": ("d<|A|; " if c.d_below_actions else "")
            + ("S defective; " if c.defective_S else "")
            + ("U defective" if c.defective_U else ""),
        }
        for c in checks
    ],
    digits=3,
    caption="Lemma 'Eigenvalue Contraction': |λ_d+1(P~)| <= C_rep |λ_d+1(P_A)|^k",
)
show_table(
    [
        {
            "k": c.k,
            "d": c.d,
            "σ_d+1(M~)": c.sigma_m,
            "κ(S)": c.kappa_S,
            "step-1 rhs": c.sigma_rhs,
            "holds": c.sigma_holds,
        }
        for c in checks
    ],
    digits=4,
    caption="Step 1 of the optimality-gap lemma: σ_d+1(M~) <= κ(S) / (1 - γ^k |λ_d+1(P~)|)",
)
provenance("theory", profile)
