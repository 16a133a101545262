"""Figures of the continuous half of the paper, from the tidy tables of
``fb_core.analysis.tables`` (one dict per run, or per run and step for curves). Every bar or
point is the mean over seeds with its seed interval (``fb_core.analysis.intervals``: a 95 %
t-interval on the metric's unbounded scale with 3 or more seeds, the seeds' range with 2),
inside the metric's range; every interval drawn is also recorded on the figure as
``fig.fb_intervals`` (rows: panel, the group, metric, n, mean, ci_low, ci_high, rule), which
the book writes beside the figure's data. Return figures (episodic_return, success_rate: the
same number here, reward 1 at the goal and the episode ends) draw each k's random floor:
random actions held k steps, 2,000 episodes, 95 % Wilson interval (the committed design file,
``runs_table``'s FLOOR_COLUMNS), a tick (black outlined in white on a bar) or grey line with its
interval as a light band; a group whose rows have no floor falls back to the runs' own
50-episode baseline (``random_<metric>``, a dashed tick without a band). Drawn floors are
recorded as ``fig.fb_floors`` (panel, k, env, random_floor, random_floor_low,
random_floor_high, random_floor_episodes). Bars with no runs in the profile are left out and
heatmap cells hatched: a reduced profile draws only the points it trained.

``defaults`` is the profile's ``figure_defaults`` (env, obs, k, gamma, d of the default slice).
Which runs each panel draws is chosen by ``fb_core.analysis.panels`` (one function per figure,
every point column fixed, the maze included), which the tables under the figures use too."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from fb_core.analysis import panels as P
from fb_core.analysis.intervals import error_bar, summarise
from fb_core.analysis.stats import select
from fb_core.analysis.tables import effective_horizon
from fb_core.plots import style
from fb_core.plots.legibility import readable_on

METRIC_LABELS = {
    "episodic_return": "return (share of tasks reached)",
    "success_rate": "success rate",
    "bellman_error": "absolute Bellman error",
    "normalized_bellman_error": "normalised Bellman error",
    "stable_rank": "stable rank of F B^T",
    "spectral_entropy": "normalised spectral entropy",
    "coverage": "share of free cells visited",
}


def _label(metric):
    return METRIC_LABELS.get(metric, metric)


#: The metrics a random floor is drawn for: the return is the success rate here.
FLOOR_METRICS = ("episodic_return", "success_rate")
#: What the floor is, for titles, captions and docstrings.
FLOOR_TEXT = "random actions held k steps, 2,000 episodes, 95 % Wilson interval"
FLOOR_COLOUR = "0.35"
BAND_COLOUR = "0.55"


def _floor_of(rows, metric):
    """(floor, low, high, episodes) of the committed random floor the rows share (their env and
    k: ``runs_table``'s random_floor columns), for a return metric; None where the rows carry no
    floor, or several (a group of more than one (env, k))."""
    if metric not in FLOOR_METRICS:
        return None
    seen = set()
    for r in rows:
        f = r.get("random_floor")
        lo, hi = r.get("random_floor_low"), r.get("random_floor_high")
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in (f, lo, hi)):
            continue
        e = r.get("random_floor_episodes")
        seen.add((float(f), float(lo), float(hi), int(e) if isinstance(e, (int, float)) and math.isfinite(e) else None))
    return seen.pop() if len(seen) == 1 else None


def _note_floor(ax, panel: str, floor, rows) -> None:
    """Note a floor drawn on `ax` (its figure's ``fb_floors``), with the env and k of its rows."""
    fig = ax.figure
    if not hasattr(fig, "fb_floors"):
        fig.fb_floors = []
    envs, ks = {r.get("env") for r in rows}, {r.get("k") for r in rows}
    rec = {
        "panel": panel,
        "env": envs.pop() if len(envs) == 1 else None,
        "k": ks.pop() if len(ks) == 1 else None,
        "random_floor": floor[0],
        "random_floor_low": floor[1],
        "random_floor_high": floor[2],
        "random_floor_episodes": floor[3],
    }
    if rec not in fig.fb_floors:
        fig.fb_floors.append(rec)


def _baseline_at(rows, metric, ax=None, panel: str = "", **where):
    """The baseline of the group of rows matching `where`: ("floor", mean, low, high) of its
    committed random floor where the rows carry one (noted on `ax`'s figure), else ("runs",
    mean, None, None) of the runs' own ``random_<metric>`` over seeds, else None."""
    sel = select(rows, **where)
    fl = _floor_of(sel, metric)
    if fl is not None:
        if ax is not None:
            _note_floor(ax, panel, fl, sel)
        return ("floor", fl[0], fl[1], fl[2])
    key = f"random_{metric}"
    vals = [r for r in sel if isinstance(r.get(key), (int, float))]
    if not vals:
        return None
    agg = summarise(vals, [], key)[0]
    return ("runs", agg["mean"], None, None) if agg["n"] else None


def _draw_baseline(ax, base, x0, x1, colour=None, ls="-", bar=None):
    """One group's baseline from x0 to x1: the floor as a tick or line (grey, or `colour`, line
    style `ls`) over its 95 % interval as a light band; the runs' own baseline as a dashed tick
    without a band. `bar`: (face colour, top) of the bar the tick is drawn on (None: no bar): the
    floor is then a black tick outlined in white, which reads on any bar colour and on the axes
    (one of black and white has a WCAG contrast of at least 4.5 with any colour), over a band
    in black or white, whichever reads on the bar (grey above the bar's top)."""
    if base is None:
        return
    kind, y, lo, hi = base
    if kind == "floor" and bar is not None and colour is None:
        from matplotlib import patheffects

        band = readable_on(bar[0]) if hi <= bar[1] else BAND_COLOUR
        ax.fill_between([x0, x1], [lo, lo], [hi, hi], color=band, alpha=0.3, lw=0, zorder=2.4, gid="random_floor_band")
        tick = ax.hlines(y, x0, x1, colors="black", lw=1.4, zorder=2.5, gid="random_floor")
        tick.set_path_effects([patheffects.Stroke(linewidth=3.4, foreground="white"), patheffects.Normal()])
    elif kind == "floor":
        ax.fill_between(
            [x0, x1],
            [lo, lo],
            [hi, hi],
            color=colour or BAND_COLOUR,
            alpha=0.3 if colour is None else 0.15,
            lw=0,
            zorder=2.4,
            gid="random_floor_band",
        )
        ax.hlines(
            y,
            x0,
            x1,
            colors=colour or FLOOR_COLOUR,
            linestyles=ls,
            lw=1.2 if colour is None else 0.9,
            zorder=2.5,
            gid="random_floor",
        )
    else:
        ax.hlines(y, x0, x1, colors=colour or "0.4", linestyles="--", lw=1, zorder=2.5, gid="random_baseline")


def _bars(ax, groups, metric, *, labels=None, colors=None, baseline=None, width=0.8):
    """groups: list of (x-label, [series aggregates...]) drawn as grouped bars with CI."""
    n_series = max((len(s) for _, s in groups), default=1)
    w = width / max(n_series, 1)
    labelled = set()
    for i, (xl, series) in enumerate(groups):
        for j, agg in enumerate(series):
            if agg is None or agg["n"] == 0:
                continue
            x = i - width / 2 + w * (j + 0.5)
            err = np.array(error_bar(agg)).reshape(2, 1)
            color = colors[j] if colors else "C0"
            label = labels[j] if labels and j not in labelled else None
            labelled.add(j)
            ax.bar(x, agg["mean"], w * 0.9, yerr=err, color=color, capsize=2, label=label)
            ax.plot(np.full(len(agg["values"]), x), agg["values"], ".", color="k", ms=2)
            if baseline is not None:  # drawn on the bar: outlined, readable on its colour
                _draw_baseline(ax, baseline[i][j], x - w * 0.45, x + w * 0.45, bar=(color, agg["mean"]))
    ax.set_xticks(range(len(groups)), [g for g, _ in groups])
    ax.set_ylabel(_label(metric))


def _record(ax, panel: str, agg: dict, **where) -> None:
    """Note an interval drawn on `ax` (its figure's ``fb_intervals``)."""
    if agg is None or not agg["n"]:
        return
    fig = ax.figure
    if not hasattr(fig, "fb_intervals"):
        fig.fb_intervals = []
    fig.fb_intervals.append(
        {"panel": panel, **where, **{k: agg[k] for k in ("metric", "n", "mean", "ci_low", "ci_high", "rule")}}
    )


def _agg_at(rows, metric, ax=None, panel: str = "", **where):
    """The seed interval of `metric` over the rows matching `where` (None without rows),
    recorded on `ax`'s figure when given."""
    sel = select(rows, **where)
    if not sel:
        return None
    agg = summarise(sel, [], metric)[0]
    if ax is not None:
        _record(ax, panel, agg, **where)
    return agg


def _baseline_title(rows, metric) -> str:
    """What the panel's baseline ticks are, for its title: the committed floor, or the runs' own."""
    if metric in FLOOR_METRICS and any(_floor_of([r], metric) for r in rows):
        return "outlined black: random floor of k"
    return "dashed: random actions held k steps" if any(f"random_{metric}" in r for r in rows) else ""


def return_ablations(rows, defaults, metric: str = "episodic_return"):
    """fig:abtations_k_vs_z_vs_gamma: (a) return vs k on the default slice; (b) vs k and d at
    the default gamma; (c) vs k and gamma at the default d. A black tick outlined in white on
    each bar (readable on any bar colour), its light band the interval: the random floor of the
    bar's map and k (random actions held k steps, 2,000 episodes, 95 % Wilson interval);
    where the rows carry no floor, a dashed tick: the runs' own
    random-action baseline (50 evaluation episodes)."""
    a, b, c = P.return_panels(rows, defaults)
    g0, d0 = float(defaults["gamma"]), defaults["d"]
    fig, axes = style.panels(3, first_wide=True, height=3.0)
    ks = sorted({r["k"] for p in (a, b, c) for r in p.rows})
    # (a)
    groups = [(str(k), [_agg_at(a.rows, metric, axes[0], a.name, k=k, gamma=g0, d=d0)]) for k in ks]
    bl = [[_baseline_at(a.rows, metric, axes[0], a.name, k=k, gamma=g0, d=d0)] for k in ks]
    _bars(axes[0], groups, metric, baseline=bl)
    note = _baseline_title(a.rows, metric)
    axes[0].set(title=f"(a) vs k (gamma {g0:g}, d {d0})" + (f"; {note}" if note else ""), xlabel="k")
    # (b) and (c)
    for ax, p, axis, fixed, title in (
        (axes[1], b, "d", {"gamma": g0}, f"(b) vs k and d (gamma {g0:g})"),
        (axes[2], c, "gamma", {"d": d0}, f"(c) vs k and gamma (d {d0})"),
    ):
        vals = p.values(axis)
        colors = style.sequential(len(vals), "viridis" if axis == "d" else "plasma")
        groups = [(str(k), [_agg_at(p.rows, metric, ax, p.name, k=k, **fixed, **{axis: v}) for v in vals]) for k in ks]
        bl = [[_baseline_at(p.rows, metric, ax, p.name, k=k, **fixed, **{axis: v}) for v in vals] for k in ks]
        _bars(ax, groups, metric, labels=[f"{axis}={v:g}" for v in vals], colors=colors, baseline=bl)
        ax.set(title=title, xlabel="k")
        lo, hi = ax.get_ylim()  # headroom for the legend's rows above the bars, never over them
        ax.set_ylim(lo, hi + (0.12 + 0.14 * -(-len(vals) // 2)) * (hi - lo))
        ax.legend(fontsize=8.5, loc="upper left", ncol=2)
    return fig


def bellman_ablations(rows, defaults, metric: str = "bellman_error"):
    """fig:bellman_ablations (metric='bellman_error') and fig:normalized_bellman_ablations
    (metric='normalized_bellman_error'): (a) vs d at k = 1; (b) vs gamma at k = 1; (c) vs k on
    the default slice."""
    g0, d0 = float(defaults["gamma"]), defaults["d"]
    fig, axes = style.panels(3, height=2.9, last_wide=True)
    titles = (f"(a) vs d (k=1, gamma {g0:g})", f"(b) vs gamma (k=1, d {d0})", f"(c) vs k (gamma {g0:g}, d {d0})")
    for ax, p, title in zip(axes, P.bellman_panels(rows, defaults), titles):
        (axis,) = p.by
        fixed = {c: v for c, v in p.fixed.items() if c not in ("env", "obs")}
        groups = [(f"{v:g}", [_agg_at(p.rows, metric, ax, p.name, **fixed, **{axis: v})]) for v in p.values(axis)]
        _bars(ax, groups, metric)
        ax.set(title=title, xlabel=axis)
    return fig


def spectral_continuous(rows, defaults):
    """Continuous row of fig:spectral_analysis: stable rank and normalised spectral entropy of
    F B^T (a, b) against k on the default slice, (c, d) against gamma at k = 1; and, where
    the summaries carry them (``singular_values``), the normalised spectra for several k."""
    vs_k, vs_gamma = P.spectral_panels(rows, defaults)
    g0, d0 = float(defaults["gamma"]), defaults["d"]
    has_sv = any("singular_values" in r for r in P.figure_rows([vs_k, vs_gamma]))
    fig, axes = style.panels(5 if has_sv else 4, first_wide=has_sv, height=2.9)
    if has_sv:
        ax = axes.pop(0)
        for c, k in zip(style.sequential(len(vs_k.values("k"))), vs_k.values("k")):
            svs = [np.asarray(r["singular_values"], float) for r in vs_k.where(k=k) if "singular_values" in r]
            if svs:
                sv = np.mean([s / s[0] for s in svs], axis=0)
                ax.semilogy(np.arange(1, sv.size + 1), sv, color=c, label=f"k={k}")
        ax.set(title=f"(a) singular values, gamma {g0:g}", xlabel="index i", ylabel="sigma_i / sigma_1 (seed mean)")
        ax.set_ylim(bottom=1e-12)  # below: float64 round-off of an SVD of a rank-<=d matrix
        ax.legend(ncol=2)
    letters = "bcde" if has_sv else "abcd"
    for i, (ax, p, fixed, metric) in enumerate(
        (
            (axes[0], vs_k, dict(gamma=g0, d=d0), "stable_rank"),
            (axes[1], vs_k, dict(gamma=g0, d=d0), "spectral_entropy"),
            (axes[2], vs_gamma, dict(k=1, d=d0), "stable_rank"),
            (axes[3], vs_gamma, dict(k=1, d=d0), "spectral_entropy"),
        )
    ):
        (axis,) = p.by
        agg = [a for a in summarise(p.rows, [axis], metric) if a["n"]]
        x = [a[axis] for a in agg]
        y = [a["mean"] for a in agg]
        e = np.array([error_bar(a) for a in agg]).T.reshape(2, -1)
        ax.errorbar(x, y, yerr=e, fmt="o-", ms=3, capsize=2)
        for a in agg:
            _record(ax, f"({letters[i]})", a, **fixed, **{axis: a[axis]})
        if axis == "k":
            ax.set_xscale("log")
        elif axis == "gamma":  # spaced by horizon: 0.995 and 0.999 apart
            style.gamma_axis(ax, x)
        short = "stable rank" if metric == "stable_rank" else "entropy (NSE)"
        ax.set(
            xlabel=axis,
            ylabel=_label(metric),
            title=f"({letters[i]}) {short} vs {axis}" + (f", gamma {g0:g}" if axis == "k" else ", k=1"),
        )
    return fig


HEATMAP_CMAP = "viridis"  # perceptually ordered: lightness rises with the return, no mid-range hue stands out
UNTRAINED_HATCH = "////"


def heatmaps(rows, defaults, metric: str = "episodic_return"):
    """fig:k_z_gamma_heatmap: mean return over (a) k x d at the default gamma, (b) k x gamma at
    the default d, on a perceptually ordered colour map (viridis; each cell's value written in
    black or white, whichever reads on its colour). Each panel has only the rows and columns it
    trained (its d or gamma, its k); a hatched cell inside them was not trained in this profile
    (``heatmap_cells_text`` says which cells are). No tick marks: the labels sit clear of the
    cells' values. No random floor is drawn: a cell's colour has no place for a second value and
    its interval. The floor of each k (random actions held k steps, 2,000 episodes, 95 % Wilson
    interval) is in the figure's data table (the rows' random_floor columns) and on the return
    figure."""
    from matplotlib.patches import Rectangle

    panels = P.heatmap_panels(rows, defaults)
    g0, d0 = float(defaults["gamma"]), defaults["d"]
    fig, axes = style.panels(2, height=3.6)
    all_vals = [a["mean"] for a in P.panel_groups(panels, metric)]
    vmin, vmax = (min(all_vals), max(all_vals)) if all_vals else (0, 1)
    cmap = plt.get_cmap(HEATMAP_CMAP)
    for ax, p, title in zip(axes, panels, (f"(a) k x d (gamma {g0:g})", f"(b) k x gamma (d {d0})")):
        axis = p.by[0]  # the rows of the grid; its columns are k
        vals, ks = p.values(axis), p.values("k")  # the panel's own trained rows and columns
        grid = np.full((len(vals), len(ks)), np.nan)
        cells = []
        for a in P.panel_groups([p], metric):
            i, j = vals.index(a[axis]), ks.index(a["k"])
            grid[i, j] = a["mean"]
            cells.append((i, j, a["mean"]))
        im = ax.imshow(grid, origin="lower", cmap=cmap, vmin=vmin, vmax=vmax, aspect="auto", interpolation="nearest")
        for i, j in zip(*np.nonzero(np.isnan(grid))):  # not trained: hatched, never a colour of the scale
            ax.add_patch(
                Rectangle(
                    (j - 0.5, i - 0.5), 1, 1, fill=False, hatch=UNTRAINED_HATCH, ec="0.7", lw=0, gid="untrained_cell"
                )
            )
        for i, j, v in cells:  # each label in black or white, whichever reads on its cell's colour
            ax.text(
                j,
                i,
                f"{v:.2f}",
                ha="center",
                va="center",
                fontsize=10,
                color=readable_on(im.to_rgba(v)),
                gid="cell_value",
            )
        ax.set_xticks(range(len(ks)), [str(k) for k in ks])
        ax.set_yticks(range(len(vals)), [f"{v:g}" for v in vals])
        ax.set_xticks(np.arange(len(ks) + 1) - 0.5, minor=True)  # white lines between the cells
        ax.set_yticks(np.arange(len(vals) + 1) - 0.5, minor=True)
        ax.grid(which="minor", color="white", lw=1.5)
        ax.tick_params(which="both", length=0, pad=4)  # no tick marks: a mark beside a value read as its minus sign
        for side in ("left", "bottom"):
            ax.spines[side].set_visible(False)
        ax.set(title=title, xlabel="k", ylabel=axis)
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    # one colour bar: both panels share the scale
    fig.colorbar(ScalarMappable(Normalize(vmin, vmax), cmap), ax=axes, label=_label(metric), aspect=25, pad=0.02)
    return fig


def ablations_extra(rows, defaults, metric: str = "episodic_return"):
    """fig:ablations_extra: (a) return for image (CNN) and state (RBF) inputs per k, default
    gamma and d, a black tick outlined in white with a light band on each bar: the random floor
    of its map and k (random actions held k steps, 2,000 episodes, 95 % Wilson interval; where
    the rows carry none, a dashed tick: the runs' own 50-episode baseline); (b) every (gamma, k) pair at the
    default d: effective horizon 1 / (1 - gamma^(1/k)) against k, marker area proportional to
    the mean return (no floor: an area has no place for it; the rows' random_floor columns
    carry it). Without image runs panel (a) is left out (it would repeat the return figure's
    state bars)."""
    d0 = defaults["d"]
    panels = P.extra_panels(rows, defaults)
    inputs, horizon = P.panel(panels, "(a)"), P.panel(panels, "(b)")
    fig, axes = style.panels(2 if inputs else 1, ncols=2 if inputs else 1, height=3.6)
    if inputs:
        ax = axes.pop(0)
        ks = sorted({r["k"] for r in inputs.where(obs="pixels")})
        groups = [
            (
                str(k),
                [
                    _agg_at(inputs.rows, metric, ax, inputs.name, k=k, obs="state"),
                    _agg_at(inputs.rows, metric, ax, inputs.name, k=k, obs="pixels"),
                ],
            )
            for k in ks
        ]
        bl = [[_baseline_at(inputs.rows, metric, ax, inputs.name, k=k, obs=o) for o in ("state", "pixels")] for k in ks]
        _bars(ax, groups, metric, labels=["state (RBF)", "image (CNN)"], colors=["C0", "C1"], baseline=bl)
        ax.set(title="(a) input type", xlabel="k")  # the ticks are named in the caption (no room here)
        # below the axes: over a panel of bars a legend covers one (the long rung's k = 10 state bar)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, frameon=False)
    ax = axes[0]
    agg = P.panel_groups([horizon], metric)
    if agg:
        means = np.array([a["mean"] for a in agg])
        lo, hi = float(np.nanmin(means)), float(np.nanmax(means))
        gammas = sorted({a["gamma"] for a in agg})
        colors = dict(zip(gammas, style.sequential(len(gammas), "plasma")))
        for a in agg:
            size = 20 + 300 * ((a["mean"] - lo) / (hi - lo) if hi > lo else 0.5)
            ax.scatter(
                a["k"],
                effective_horizon(a["gamma"], a["k"]),
                s=size,
                color=colors[a["gamma"]],
                alpha=0.7,
                edgecolor="k",
                lw=0.5,
            )
        for g in gammas:
            ax.scatter([], [], color=colors[g], label=f"gamma={g:g}")
        # beside the axes, never over a marker (on the long rung's pairs it sat on one)
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="k",
        ylabel="effective horizon (base steps)",
        title=f"(b) area ~ {_label(metric)} (d {d0})",
    )
    return fig


def parallel_plot(rows, defaults, metric: str = "episodic_return"):
    """fig:supplement-parallel_plot: one line per run through k, gamma, d (the values trained,
    evenly spaced) to the final return, coloured by the return (the colour bar on the right).
    Each value of k, gamma and d is a boxed label on its axis that the lines enter and leave at
    its edges (never drawn over); the return axis is a numeric axis, its ticks outside the
    lines. Beside it, sharing its scale, a panel of each k's random floor on the runs' map: a
    grey tick per k with its interval as a light band (random actions held k steps, 2,000
    episodes, 95 % Wilson interval); where the rows carry no floor, no panel (the runs' own
    50-episode baseline is one value per run, not per k)."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize
    from matplotlib.ticker import MaxNLocator

    rows = [r for r in P.default_rows(rows, defaults) if isinstance(r.get(metric), (int, float))]
    axes_names = ["k", "gamma", "d"]
    floors = {}
    for k in sorted({r["k"] for r in rows}):
        fl = _floor_of(select(rows, k=k), metric)
        if fl is not None:
            floors[k] = fl
    style.apply()
    fig = plt.figure(figsize=(style.PAGE_WIDTH, 3.9), layout="constrained")
    gs = fig.add_gridspec(1, 2 if floors else 1, width_ratios=[3.9, 1.5] if floors else [1.0])
    ax = fig.add_subplot(gs[0, 0])
    fax = fig.add_subplot(gs[0, 1], sharey=ax) if floors else None
    for k, fl in floors.items():
        _note_floor(ax, "", fl, select(rows, k=k))
    m = np.array([r[metric] for r in rows], float)
    lo = min(([float(m.min())] if len(m) else [0.0]) + [f[1] for f in floors.values()])
    hi = max(([float(m.max())] if len(m) else [1.0]) + [f[2] for f in floors.values()])
    y0 = min(0.0, lo)  # a share: the axis starts at 0
    y1 = hi + 0.05 * (hi - y0) if hi > y0 else y0 + 1.0
    ax.set_ylim(y0, y1)
    ax.set_xlim(-0.22, 3.0)
    norm = Normalize(vmin=float(m.min()) if len(m) else 0.0, vmax=float(m.max()) if len(m) else 1.0)
    cmap = plt.get_cmap("viridis")
    # the return axis: the right spine at x = 3, its ticks and labels outside the lines
    ax.spines["left"].set_visible(False)
    ax.spines["bottom"].set_visible(False)
    ax.spines["right"].set_visible(True)
    ax.yaxis.tick_right()
    ax.yaxis.set_major_locator(MaxNLocator(6, steps=[1, 2, 2.5, 5, 10]))
    ax.set_xticks(range(4), ["k", "gamma", "d", "return"])
    ax.tick_params(axis="x", length=0, pad=6)
    ax.set_title(f"every run: k, gamma, d -> {_label(metric)}", loc="left", pad=10)  # clear of the top tick
    # each value of k, gamma and d: a boxed label on its axis, evenly spaced over the return axis's span
    pos, labels = {}, {}
    for i, a in enumerate(axes_names):
        ax.vlines(i, y0, y1, colors="0.75", lw=0.8, zorder=1, gid="parallel_axis")
        vals = sorted({r[a] for r in rows})
        for j, v in enumerate(vals):
            t = j / (len(vals) - 1) if len(vals) > 1 else 0.5
            pos[a, v] = y0 + (0.05 + 0.9 * t) * (y1 - y0)
            labels[a, v] = ax.text(
                i,
                pos[a, v],
                f"{v:g}",
                ha="center",
                va="center",
                fontsize=10,
                zorder=4,
                gid="parallel_value",
                bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.55", "lw": 0.7},
            )
    if fax is not None:
        ks = sorted(floors)
        for x, k in enumerate(ks):
            fl = floors[k]
            fax.fill_between(
                [x - 0.32, x + 0.32],
                [fl[1]] * 2,
                [fl[2]] * 2,
                color=BAND_COLOUR,
                alpha=0.35,
                lw=0,
                zorder=2,
                gid="random_floor_band",
            )
            fax.hlines(fl[0], x - 0.32, x + 0.32, colors=FLOOR_COLOUR, lw=1.6, zorder=3, gid="random_floor")
        fax.set_xlim(-0.6, len(ks) - 0.4)
        fax.set_xticks(range(len(ks)), [str(k) for k in ks])
        fax.tick_params(axis="y", labelleft=False)
        fax.spines["left"].set_visible(True)
        fax.set(xlabel="k", title="random floor")
    fig.colorbar(
        ScalarMappable(norm=norm, cmap=cmap),
        ax=[ax] + ([fax] if fax is not None else []),
        label="line colour: return",
        pad=0.02,
        aspect=30,
    )
    # the lines enter and leave each value's box at its edges: measured once the layout is set
    fig.canvas.draw()
    fig.set_layout_engine("none")  # keep the measured layout (the lines are drawn in it)
    per_unit = ax.transData.transform((1.0, 0.0))[0] - ax.transData.transform((0.0, 0.0))[0]  # px per x unit
    half = {key: (t.get_bbox_patch().get_window_extent().width / 2 + 1.0) / per_unit for key, t in labels.items()}
    segments, colours = [], []
    for r in rows:
        pts = [(i, pos[a, r[a]], half[a, r[a]]) for i, a in enumerate(axes_names)] + [(3, r[metric], 0.0)]
        for (xa, ya, ha), (xb, yb, hb) in zip(pts[:-1], pts[1:]):
            segments.append([(xa + ha, ya), (xb - hb, yb)])
            colours.append(cmap(norm(r[metric])))
    ax.add_collection(LineCollection(segments, colors=colours, alpha=0.7, lw=1, zorder=2, gid="parallel_runs"))
    return fig


def _band(agg):
    """x, mean, lower and upper edge of a curve's band from its per-step seed intervals (the
    mean itself where a step has no interval)."""
    x = np.array([a["step"] for a in agg])
    y = np.array([a["mean"] for a in agg])
    lo = np.array([a["ci_low"] if math.isfinite(a["ci_low"]) else a["mean"] for a in agg])
    hi = np.array([a["ci_high"] if math.isfinite(a["ci_high"]) else a["mean"] for a in agg])
    return x, y, lo, hi


def training_curves(curves, defaults, metric: str = "episodic_return"):
    """fig:supplement-training: mean (band: the seed interval) over seeds of the return during
    training: (a) k = 1, default gamma, varying d; (b) k = 1, default d, varying gamma; (c)
    default gamma and d, varying k. Horizontal line over a light band: the random floor of the
    curves' k (random actions held k steps, 2,000 episodes, 95 % Wilson interval: the rows'
    random_floor columns), grey where the panel's curves share one k, else dashed in each k's
    colour;
    where the rows carry no floor, dashed: the runs' own random-action baseline at each
    evaluation (``random_<metric>``, 50 episodes)."""
    g0, d0 = float(defaults["gamma"]), defaults["d"]
    fig, axes = style.panels(3, height=2.9, last_wide=True)
    titles = (f"(a) k=1, gamma {g0:g}, vary d", f"(b) k=1, d {d0}, vary gamma", f"(c) gamma {g0:g}, d {d0}, vary k")
    for ax, p, title in zip(axes, P.training_panels(curves, defaults), titles):
        (axis,) = p.by
        fixed = {c: v for c, v in p.fixed.items() if c not in ("env", "obs")}
        sel = [r for r in p.rows if metric in r]
        vals = sorted({r[axis] for r in sel})
        steps = [r["step"] for r in sel]
        drawn = set()
        for c, v in zip(style.sequential(len(vals), "viridis" if axis != "gamma" else "plasma"), vals):
            agg = summarise(select(sel, **{axis: v}), ["step"], metric)
            x, y, lo, hi = _band(agg)
            ax.plot(x, y, color=c, label=f"{axis}={v:g}")
            ax.fill_between(x, lo, hi, color=c, alpha=0.2)
            for a in agg:
                _record(ax, p.name, a, **fixed, **{axis: v, "step": a["step"]})
            mine = select(sel, **{axis: v})
            fl = _floor_of(mine, metric)
            if fl is not None:  # the committed floor of the curve's k, once per panel and floor
                if fl not in drawn:
                    drawn.add(fl)
                    _note_floor(ax, p.name, fl, mine)
                    _draw_baseline(
                        ax, ("floor", *fl[:3]), min(steps), max(steps), *((c, (0, (4, 2))) if axis == "k" else ())
                    )
                continue
            base = f"random_{metric}"
            if any(base in r for r in mine):  # the runs' own baseline: random actions held k steps
                b = summarise([r for r in mine if base in r], ["step"], base)
                ax.plot([a["step"] for a in b], [a["mean"] for a in b], color=c, ls="--", lw=0.8)
        ax.set(title=title, xlabel="gradient step", ylabel=_label(metric))
        if vals:  # beside the axes, never over the curves
            ax.legend(fontsize=8.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return fig


def coverage(rows, positions, env: str | None = None):
    """fig:coverage: states visited during training (replay positions, one panel per run),
    the share of free cells visited in each title. `positions`: run_id -> (N, 2) array of
    (x, y); `env`: the maze, drawn as on the environments page (walls grey, floor light)."""
    from fb_core.plots.envs import draw_map

    rows = sorted(rows, key=lambda r: (r["k"], r["seed"]))
    rows = [r for r in rows if r["run_id"] in positions]
    n = max(len(rows), 1)
    ncols = min(n, 4)
    fig, axes = style.panels(n, ncols=ncols, height=style.PAGE_WIDTH / ncols + 0.3)
    for ax, r in zip(axes, rows):
        cov = r.get("coverage")
        title = f"k={r['k']}, seed {r['seed']}" + (f": {100 * cov:.0f} %" if isinstance(cov, float) else "")
        if env:
            draw_map(ax, env, title=title)
        else:
            ax.set(title=title, xticks=[], yticks=[], aspect="equal")
        xy = np.asarray(positions[r["run_id"]], float)
        ax.scatter(xy[:, 0], xy[:, 1], s=1, alpha=0.3, color="C0", zorder=2)
    return fig


def coverage_curves(curve_rows, env: str):
    """Claim 13's view of coverage: the share of the maze's free cells reached by a move
    against base environment steps (log scale), the mean over seeds per k with its seed
    interval as a band; dotted verticals at the rule's checkpoints, where random actions at
    k = 1 cover 25, 50 and 75 % of the maze (fixed before any FB run was seen)."""
    from fb_core.experiments.profiles import COVERAGE_CHECKPOINTS

    sel = select(curve_rows, env=env)
    ks = sorted({r["k"] for r in sel})
    fig, axes = style.panels(1, ncols=1, height=3.4)
    ax = axes[0]
    colours = dict(zip(ks, style.sequential(len(ks), "viridis")))
    for k in ks:
        agg = summarise(select(sel, k=k), ["base_steps"], "coverage")
        x = [a["base_steps"] for a in agg]
        ax.plot(x, [a["mean"] for a in agg], color=colours[k], lw=1.4, label=f"k={k}")
        ax.fill_between(x, [a["ci_low"] for a in agg], [a["ci_high"] for a in agg], color=colours[k], alpha=0.18, lw=0)
    top = max((r["base_steps"] for r in sel), default=0)
    marks = []
    for share, b in sorted(COVERAGE_CHECKPOINTS.get(env, {}).items()):
        if b > top:
            continue
        ax.axvline(b, color="0.35", ls=":", lw=0.9, zorder=1)
        marks.append((b, f"{100 * share:.0f} %"))
        for k in ks:
            _agg_at(sel, "coverage", ax, "coverage_curves", k=k, base_steps=b)
    ax.set_xscale("log")
    ax.set(xlabel="base environment steps (log scale)", ylabel="share of free cells reached", ylim=(0, 1.02))
    if marks:  # the checkpoints as ticks of a top axis: the layout keeps the title above them
        top_axis = ax.secondary_xaxis("top")
        top_axis.set_xticks([b for b, _ in marks], [t for _, t in marks], minor=False)
        top_axis.set_xticks([], minor=True)
        top_axis.tick_params(labelsize=9.5, colors="0.25", length=3)
        top_axis.set_xlabel("checkpoints: random actions at k = 1 cover", fontsize=9.5, color="0.25")
    ax.set_title(f"{env}: coverage against base steps")
    if ks:  # beside the axes, never over the curves
        ax.legend(fontsize=8.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return fig


def cover_continuous(cover: dict, power: float = 0.35):
    """Continuous half of fig:cover_full from ``fb_core.analysis.models.cover_grids``: the SR
    slice F(s0, a, z)^T B(s') (top, star: the start s0) and Q for the goal (bottom, star: the
    goal) for Baseline, Low-Rank, High gamma and Temp. Abs. Each panel on its own colour
    scale (values clipped at 0, power norm, as the discrete half); walls are blank."""

    return style.cover_grid(
        cover["columns"], cover["start"], cover["goal"], "continuous", power, extent=cover["extent"]
    )


LADDER_STYLES = {"reduced": "-", "extended": "--", "long": "-.", "full": ":"}
FLOOR_LADDER_STYLE = (0, (7, 2, 1, 2, 1, 2))  # dash-dot-dot: the random floor, apart from every profile's style


def ladder_curves(curves, defaults, metric: str = "success_rate"):
    """Training curves up the budget ladder: mean (band: the seed interval) over seeds of `metric`
    against gradient steps at the default slice (env, state inputs, gamma, d), one colour per
    k and one line style per profile (`profile` column of the rows: reduced solid, extended
    dashed, long dash-dot, full dotted), so that a reader sees whether a longer budget continues the same
    curve and whether the order of the k changes. Thin dash-dot-dot line (no profile's style) in
    each k's colour over a light band: that k's random floor (random actions held k steps, 2,000 episodes, 95 % Wilson
    interval: the rows' random_floor columns), the same for every profile; none where the rows
    carry no floor."""
    g0, d0 = float(defaults["gamma"]), defaults["d"]
    (ladder,) = P.ladder_panels(curves, defaults)
    sel = [r for r in ladder.rows if metric in r]
    profiles = [p for p in LADDER_STYLES if any(r.get("profile") == p for r in sel)]
    ks = sorted({r["k"] for r in sel})
    fig, axes = style.panels(1, ncols=1, height=3.6)
    ax = axes[0]
    colours = dict(zip(ks, style.sequential(len(ks), "viridis")))
    for p in profiles:
        for k in ks:
            rows = select([r for r in sel if r.get("profile") == p], k=k)
            if not rows:
                continue
            agg = summarise(rows, ["step"], metric)
            x, y, lo, hi = _band(agg)
            ax.plot(x, y, color=colours[k], ls=LADDER_STYLES[p], label=f"k={k} ({p})")
            ax.fill_between(x, lo, hi, color=colours[k], alpha=0.12)
            for a in agg:
                _record(ax, "", a, profile=p, k=k, gamma=g0, d=d0, step=a["step"])
    xs = [r["step"] for r in sel]
    for k in ks:  # each k's committed floor, once for every profile
        mine = select(sel, k=k)
        fl = _floor_of(mine, metric)
        if fl is not None and xs:
            _note_floor(ax, "", fl, mine)
            _draw_baseline(ax, ("floor", *fl[:3]), min(xs), max(xs), colours[k], FLOOR_LADDER_STYLE)
    ax.set(
        title=f"gamma {g0:g}, d {d0}: {', '.join(profiles) or 'no profile'}",
        xlabel="gradient step",
        ylabel=_label(metric),
    )
    if profiles:  # one entry per k (colour) and one per profile (line style), beside the axes: never over a curve
        from matplotlib.lines import Line2D

        handles = [Line2D([], [], color=colours[k], label=f"k={k}") for k in ks]
        handles += [Line2D([], [], color="0.3", ls=LADDER_STYLES[p], label=p) for p in profiles]
        ax.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    return fig
