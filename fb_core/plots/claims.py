"""Figures of the claims page: each claim's forest plot (every part's interval against its
threshold, one row per part and rung of the budget ladder) and the operating characteristic
of the rules (P(holds), P(does not hold) against the true effect, by simulation of the rule).

The forest plot puts every part on one axis by dividing the effect and its interval by the
part's threshold (the smallest effect of interest): a "greater" part holds when its interval
lies right of 1, a "no gain" part when it lies left of 1, an equivalence when it lies inside
(-1, 1)."""

from __future__ import annotations

import math

import numpy as np

from fb_core.analysis.claims_report import _stat_parts
from fb_core.analysis.decide import AGAINST, FOR, UNDECIDED
from matplotlib.lines import Line2D

from fb_core.plots import style

OUTCOME_COLOURS = {FOR: "#1a7f37", AGAINST: "#cf222e", UNDECIDED: "#9a6700"}
OUTCOME_TEXT = {FOR: "for the claim", AGAINST: "against the claim", UNDECIDED: "undecided"}
MARKERS = ("o", "s", "D", "^", "v")


def forest_rows(by_profile: dict, claim: int) -> list[dict]:
    """The rows of claim `claim`'s forest plot: one per part and rung with an interval (the
    effect, its 95 % interval and both divided by the part's threshold)."""
    rows = []
    for rung, verdicts in by_profile.items():
        for v in verdicts:
            if v["claim"] != claim:
                continue
            for p in _stat_parts(v):
                s = p["statistic"]
                if s.get("lower") is None or not math.isfinite(s["lower"]):
                    continue
                m = p["margin"]
                rows.append({"rung": rung, "claim": claim, "part": p["part"], "what": p["what"], "test": p["test"],
                             "metric": p["metric"], "log_scale": p["log_scale"], "threshold": m,
                             "effect": s["diff"], "lower": s["lower"], "upper": s["upper"],
                             "effect_over_threshold": s["diff"] / m, "lower_over_threshold": s["lower"] / m,
                             "upper_over_threshold": s["upper"] / m, "outcome": p["outcome"],
                             "n_a": s["n_a"], "n_b": s["n_b"], "paired": s.get("paired")})
    return rows


def forest(rows: list[dict], title: str = ""):
    """One claim's forest plot from ``forest_rows``: each part (rows, top to bottom) with one
    marker and interval per rung, coloured by its outcome, the threshold at 1 (and -1 for
    equivalences) and no effect at 0."""
    parts = list(dict.fromkeys((r["part"], r["what"]) for r in rows))
    rungs = list(dict.fromkeys(r["rung"] for r in rows))
    present = {((r["part"], r["what"]), r["rung"]) for r in rows}  # a row per part and rung that has it
    height = 0.8 + 0.24 * max(1, len(present))
    fig, axes = style.figure(1, 1, width=style.PAGE_WIDTH, height=height)
    ax = axes[0, 0]
    y, ticks, labels = 0.0, [], []
    for part in parts:
        first = True
        for j, rung in enumerate(rungs):
            r = next((x for x in rows if (x["part"], x["what"]) == part and x["rung"] == rung), None)
            if r is None:
                continue
            c = OUTCOME_COLOURS[r["outcome"]]
            ax.plot([r["lower_over_threshold"], r["upper_over_threshold"]], [y, y], color=c, lw=2)
            ax.plot(r["effect_over_threshold"], y, MARKERS[j % len(MARKERS)], color=c, ms=6)
            ticks.append(y)
            labels.append(f"{part[0]} {part[1][:38]}, {rung}" if first else rung)  # the part named once, on its first row
            first = False
            y -= 1.0
        y -= 0.5
    tests = {r["test"] for r in rows}
    ax.axvline(1.0, color="0.3", ls="--", lw=1)
    if "equivalent" in tests:
        ax.axvline(-1.0, color="0.3", ls="--", lw=1)
    ax.axvline(0.0, color="0.7", lw=1)
    ax.set_yticks(ticks, labels, fontsize=8.5)
    ax.set_xlabel("effect / threshold (dashed: the smallest effect of interest; 0: no effect)")
    handles = [ax.plot([], [], color=c, lw=2, label=OUTCOME_TEXT[o])[0] for o, c in OUTCOME_COLOURS.items()
               if any(r["outcome"] == o for r in rows)]
    handles += [ax.plot([], [], MARKERS[j % len(MARKERS)], color="0.3", label=rung)[0] for j, rung in enumerate(rungs)]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8.5, frameon=False)
    if title:
        ax.set_title(title, loc="left", fontsize=10)
    fig.tight_layout()
    return fig


def operating_characteristics(curves: list[dict]):
    """The rules' operating characteristic: one panel per claim, P(holds) (solid) and P(does
    not hold) (dashed) against s, the distance of every part's true effect from its threshold
    toward the claim (fb_core.analysis.operating), one colour per number of seeds (the rung's,
    then 5 and 8). `curves`: rows of fb_core.analysis.operating.curves."""
    claims = list(dict.fromkeys(c["claim"] for c in curves))
    fig, axes = style.panels(len(claims), ncols=2, height=2.3)
    keys = list(dict.fromkeys(c["seeds_key"] for c in curves))
    colours = dict(zip(keys, style.sequential(len(keys), "plasma")))
    for ax, n in zip(axes, claims):
        rows = [c for c in curves if c["claim"] == n]
        for key in keys:
            pts = sorted((c for c in rows if c["seeds_key"] == key), key=lambda c: c["s"])
            if not pts:
                continue
            x = [c["s"] for c in pts]
            ax.plot(x, [c["holds"] for c in pts], color=colours[key], lw=1.6)
            ax.plot(x, [c["fails"] for c in pts], color=colours[key], lw=1.2, ls="--")
        ax.axvline(0.0, color="0.5", lw=0.8, ls=":")
        ax.set_ylim(-0.02, 1.02)
        r0 = rows[0] if rows else {}
        own = next((c["seeds"] for c in rows if c["seeds_key"] == "own"), "?")
        ax.set_title(f"claim {n}: {r0.get('parts', '?')} part{'s' if r0.get('parts', 1) > 1 else ''} "
                     f"({r0.get('kinds', '')}); {r0.get('source', '')} layout, {own} seeds", fontsize=8.5, loc="left")
        ax.set_xlabel("s (thresholds toward the claim)", fontsize=8.5)
        ax.set_ylabel("probability", fontsize=9)
    handles = [Line2D([], [], color=colours[k], lw=1.6, label="the rung's seeds" if k == "own" else f"{k} seeds")
               for k in keys]
    handles += [Line2D([], [], color="0.3", lw=1.6, label="P(holds)"),
                Line2D([], [], color="0.3", lw=1.2, ls="--", label="P(does not hold)")]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8, frameon=False)
    return fig


def effect_grid(test: str, lo: float = -1.0, hi: float = 3.0, n: int = 33) -> np.ndarray:
    """The true effects (in units of the threshold) the operating characteristic is drawn at."""
    if test == "equivalent":  # steps of 1/8 of the threshold: 0, +-1 and +-2 are on the grid
        return np.linspace(-2.5, 2.5, 41)
    return np.linspace(lo, hi, n)
