"""Figures of the discrete half of the paper: the top row of fig:spectral_analysis, the
discrete half of fig:cover_full, and the theory checks."""

from __future__ import annotations

import numpy as np

from fb_core.plots import style


def _select(rows, **where):
    return [r for r in rows if all(np.isclose(getattr(r, k), v) for k, v in where.items())]


def spectral_analysis_discrete(rows, *, gamma_for_k: float = 0.95, k_for_gamma: int = 1):
    """Top row of fig:spectral_analysis from a `spectra_table`: (a) normalised singular values
    sigma_i / sigma_1 for several k at nominal gamma = gamma_for_k; (b) for several nominal gamma
    at k = k_for_gamma; (c) stable rank and (d) normalised spectral entropy against k, one line
    per nominal gamma. The legends sit outside the panels (k above, gamma below), so that no
    curve is hidden; the index i runs over the |S| |A| singular values of the state-action SR."""
    ks = sorted({r.k for r in rows})
    gammas = sorted({r.gamma for r in rows})
    r0 = rows[0]
    pairs = f"index i of {r0.num_states} x {r0.num_actions} state-action pairs"
    fig, axes = style.panels(4, height=3.0)
    k_colours = dict(zip(ks, style.sequential(len(ks))))
    g_colours = dict(zip(gammas, style.sequential(len(gammas), "plasma")))
    ax = axes[0]
    for k in ks:
        (r,) = _select(rows, k=k, gamma=gamma_for_k)
        ax.semilogy(
            np.arange(1, r.singular_values.size + 1),
            r.singular_values / r.singular_values[0],
            color=k_colours[k],
            label=f"k={k}",
        )
    ax.set(title=f"(a) singular values, gamma {gamma_for_k:g}", xlabel=pairs, ylabel=r"$\sigma_i / \sigma_1$")
    ax = axes[1]
    for g in gammas:
        (r,) = _select(rows, k=k_for_gamma, gamma=g)
        ax.semilogy(
            np.arange(1, r.singular_values.size + 1),
            r.singular_values / r.singular_values[0],
            color=g_colours[g],
            label=f"gamma={g:g}",
        )
    ax.set(title=f"(b) singular values, k = {k_for_gamma}", xlabel=pairs, ylabel=r"$\sigma_i / \sigma_1$")
    for ax, attr, title, ylabel in (
        (axes[2], "stable_rank", "(c) stable rank", "stable rank"),
        (axes[3], "nse", "(d) normalised spectral entropy", "entropy (NSE)"),
    ):
        for g in gammas:
            sel = sorted(_select(rows, gamma=g), key=lambda r: r.k)
            ax.plot([r.k for r in sel], [getattr(r, attr) for r in sel], "o-", color=g_colours[g], ms=3)
        ax.set_xscale("log")
        ax.set(title=title, xlabel="k (action repeats)", ylabel=ylabel)
        ax.set_xticks(ks, [str(k) for k in ks])
    axes[2].set_yscale("log")
    fig.legend(
        *axes[0].get_legend_handles_labels(),
        loc="outside upper center",
        ncol=len(ks),
        fontsize=9,
        title=f"(a): action repeat k at gamma {gamma_for_k:g}",
        title_fontsize=9,
    )
    fig.legend(
        *axes[1].get_legend_handles_labels(),
        loc="outside lower center",
        ncol=len(gammas),
        fontsize=9,
        title="(b), (c), (d): nominal gamma",
        title_fontsize=9,
    )
    return fig


def cover_discrete(columns, start_xy, goal_xy, power: float = 0.35):
    """Discrete half of fig:cover_full: SR row of the start (top) and Q for the goal (bottom,
    mean over the four actions) for the four columns; stars mark start (SR) and goal (Q).

    Colours: each panel on its own scale with a power norm (value^power, negative values of the
    truncated SVD clipped to 0), because the immediate term of the SR (t = 0, value 1 at the
    start) would otherwise hide the spread of the future occupancy; walls are grey."""
    import dataclasses

    return style.cover_grid([dataclasses.asdict(c) for c in columns], start_xy, goal_xy, "discrete", power)


def theory_bounds(checks):
    """The two bounds across k, one line per d: (a) measured |lambda_{d+1}(P~^pi)| (solid) beside
    the decay rate |lambda_{d+1}(P_A)|^k of the lemma without its constant (dashed); (b) how loose
    the lemma is, C_rep |lambda_{d+1}(P_A)|^k / |lambda_{d+1}(P~^pi)|; (c) sigma_{d+1}(M~) (solid)
    and the step-1 bound kappa(S) / (1 - gamma^k |lambda_{d+1}(P~^pi)|) (dashed). Panel (a) takes
    the first row; one legend for d below the panels."""
    ds = sorted({c.d for c in checks})
    fig, axes = style.panels(3, first_wide=True, height=2.8)
    for color, d in zip(style.sequential(len(ds)), ds):
        sel = sorted((c for c in checks if c.d == d), key=lambda c: c.k)
        k = [c.k for c in sel]
        tag = f"d={d}" + (" (d < |A|)" if sel[0].d_below_actions else "")
        axes[0].plot(k, [c.lambda_pt for c in sel], "o-", color=color, ms=3, label=tag)
        axes[0].plot(k, [c.lambda_pa**c.k for c in sel], "--", color=color)
        axes[1].plot(k, [c.contraction_slack for c in sel], "o-", color=color, ms=3)
        axes[2].plot(k, [c.sigma_m for c in sel], "o-", color=color, ms=3)
        axes[2].plot(k, [c.sigma_rhs for c in sel], "--", color=color)
    axes[0].set(
        title=r"(a) measured $|\lambda_{d+1}(\tilde P^\pi)|$ (solid), rate $|\lambda_{d+1}(P_A)|^k$ (dashed)",
        ylabel="eigenvalue modulus",
    )
    axes[1].set(title="(b) lemma: bound / measured", ylabel="slack (ratio)")
    axes[2].set(title=r"(c) $\sigma_{d+1}(\tilde M)$ (solid), step-1 bound (dashed)", ylabel="singular value")
    for ax in axes:
        ax.set(xlabel="k", xscale="log", yscale="log")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=len(ds), fontsize=9)
    return fig


def spectra_records(rows) -> list[dict]:
    """The tidy data of ``spectral_analysis_discrete``: one row per (k, nominal gamma, index i)
    with sigma_i / sigma_1, and the point's stable rank and normalised spectral entropy."""
    out = []
    for r in rows:
        sv = np.asarray(r.singular_values, float)
        for i, s in enumerate(sv, 1):
            out.append(
                {
                    "env": r.env,
                    "k": r.k,
                    "gamma": r.gamma,
                    "index": i,
                    "sigma": float(s),
                    "sigma_over_sigma1": float(s / sv[0]),
                    "stable_rank": r.stable_rank,
                    "nse": r.nse,
                }
            )
    return out


def realisation_errors(rows, profile: str):
    """Tabular FB against the exact SR (``fb_core.fb.tabular.realisation_sweep`` rows): the
    spectral-norm error of FB's SR against d, beside sigma_{d+1}(M), the error of the best
    rank-d approximation, one pair of lines per k."""
    fig, (ax,) = style.panels(1, ncols=1, height=4.0)
    fig.set_size_inches(6.0, 4.0)
    for k in sorted({r["k"] for r in rows}):
        sel = [r for r in rows if r["k"] == k]
        ds = [r["d"] for r in sel]
        ax.plot(ds, [r["error_2"] for r in sel], "o-", label=f"FB ||M^ - M||_2, k={k}")
        ax.plot(ds, [r["sigma_d1"] for r in sel], "k--" if k == 1 else "k:", label=f"sigma_d+1(M) (best rank d), k={k}")
    ax.set_xscale("log", base=2)
    ax.set(
        xlabel="embedding dimension d",
        ylabel="spectral-norm error",
        title=f"tabular FB vs exact SR ({profile} profile)",
    )
    ax.legend()
    return fig
