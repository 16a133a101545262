"""Figures of the claims page: each claim's forest plot (every part's interval against its
threshold, one row per part and rung of the budget ladder) and the operating characteristic
of the rules (P(holds), P(does not hold) against the true effect, by simulation of the rule).

The forest plot puts every part on one axis turned to the claim's direction (``toward_claim``):
the distance of its effect and interval from its threshold toward the claim, in thresholds,
the same s as the operating characteristic's. A part is for the claim when its whole interval
lies right of 0, whatever its kind ("greater", "no gain" or an equivalence)."""

from __future__ import annotations

import math
import re

import numpy as np

from fb_core.analysis.decide import AGAINST, FOR, UNDECIDED
from matplotlib.lines import Line2D

from fb_core.plots import style

OUTCOME_COLOURS = {FOR: "#1a7f37", AGAINST: "#cf222e", UNDECIDED: "#9a6700"}
OUTCOME_TEXT = {FOR: "for the claim", AGAINST: "against the claim", UNDECIDED: "undecided"}
MARKERS = ("o", "s", "D", "^", "v")


def toward_claim(test: str, lower: float, effect: float, upper: float, margin: float) -> tuple:
    """(lower, effect, upper) of a part's interval as distances from its threshold toward the
    claim, in thresholds (the operating characteristic's s): greater theta / Delta - 1, no gain
    1 - theta / Delta, equivalence 1 - |theta| / Delta. The part is for the claim exactly when
    the whole interval lies right of 0, against when it lies left of 0 (an equivalence: when
    the interval lies beyond one threshold on either side, i.e. its nearest end is left of 0)."""
    lo, e, hi = lower / margin, effect / margin, upper / margin
    if test == "greater":
        return lo - 1.0, e - 1.0, hi - 1.0
    if test == "no_gain":
        return 1.0 - hi, 1.0 - e, 1.0 - lo
    near = 0.0 if lo <= 0.0 <= hi else min(abs(lo), abs(hi))  # the interval's end nearest no effect
    return 1.0 - max(abs(lo), abs(hi)), 1.0 - abs(e), 1.0 - near


LABEL_WIDTH = 40  # characters of a part's words beside its first row (8.5 pt): the axes keep most of the page


def part_label(what: str, a: str, b: str, named: bool = False, width: int = LABEL_WIDTH) -> str:
    """A part's row label in at most about `width` characters: its words, with its groups put
    first when `named` (the forest plot names them where two parts' labels would read the same,
    as claim 13's, which differ in k).
    Too long, it drops a closing parenthesis, then keeps the words' start and end around
    "...", where the parts of one claim differ ("k=3 ... no better than k=10"); with its groups
    first, the end alone ("k=3 vs k=1: ... at 6,000 base steps"). The part's whole text is in
    the deciding numbers under the plot."""
    head = f"{a} vs {b}: " if named else ""
    text = what
    if len(head + text) > width and text.endswith(")") and " (" in text:
        text = text[:text.rindex(" (")]
    if len(head + text) <= width:
        return head + text
    words, room = re.findall(r"\[[^\]]*\]|\([^)]*\)|\S+", text), width - len(head) - 2  # "[5, 10]" one word
    start, end = [], []
    while words and len(" ".join(end + words[-1:])) <= (room if head else room // 2):
        end = words[-1:] + end
        words = words[:-1]
    while not head and words and len(" ".join(start + words[:1])) <= room - len(" ".join(end)):
        start.append(words.pop(0))
    if not start and not end:  # one word longer than the room: cut it
        return head + text[:room] + "\u2026"
    return head + " ".join(start + ["\u2026"] + end)


def forest_rows(by_profile: dict, claim: int) -> list[dict]:
    """The rows of claim `claim`'s forest plot: one per part and rung with an interval (the
    effect, its 95 % interval, both divided by the part's threshold, and both as distances from
    the threshold toward the claim: ``toward_claim``)."""
    rows = []
    for rung, verdicts in by_profile.items():
        for v in verdicts:
            if v.claim != claim:
                continue
            for p in v.parts:
                s = p.statistic
                if not s.has_interval:
                    continue
                m = p.margin
                s_lo, s_eff, s_hi = toward_claim(p.test, s.lower, s.diff, s.upper, m)
                rows.append({"rung": rung, "claim": claim, "part": p.part, "what": p.what, "test": p.test,
                             "a": p.a, "b": p.b,
                             "s_lower": s_lo, "s_effect": s_eff, "s_upper": s_hi,
                             "metric": p.metric, "log_scale": p.log_scale, "threshold": m,
                             "effect": s.diff, "lower": s.lower, "upper": s.upper,
                             "effect_over_threshold": s.diff / m, "lower_over_threshold": s.lower / m,
                             "upper_over_threshold": s.upper / m, "outcome": p.outcome,
                             "n_a": s.n_a, "n_b": s.n_b, "paired": s.paired})
    return rows


def forest(rows: list[dict], title: str = ""):
    """One claim's forest plot from ``forest_rows``: each part (rows, top to bottom) with one
    marker and interval per rung, coloured by its outcome, the threshold at 1 (and -1 for
    equivalences) and no effect at 0."""
    parts = list(dict.fromkeys((r["part"], r["what"]) for r in rows))
    groups = {(r["part"], r["what"]): (r.get("a", ""), r.get("b", "")) for r in rows}
    label = {p: part_label(p[1], *groups[p]) for p in parts}
    on = {p: {r["rung"] for r in rows if (r["part"], r["what"]) == p} for p in parts}
    label.update({p: part_label(p[1], *groups[p], named=True) for p in parts  # two parts of a rung alike: groups first
                  if any(q != p and label[q] == label[p] and on[q] & on[p] for q in parts)})
    rungs = list(dict.fromkeys(r["rung"] for r in rows))
    present = {((r["part"], r["what"]), r["rung"]) for r in rows}  # a row per part and rung that has it
    gap = 0.3  # between parts, in rows
    n_legend = len({r["outcome"] for r in rows}) + len(rungs)  # the legend's entries: outcomes, then rungs
    # 0.17 in a row (a 8.5 pt label and its leading) and the x axis (0.15 in more for a title), never shorter than
    # the legend beside the axes (it would run into the x label)
    base = 0.8 if title else 0.45
    # the legend in one row under the axes (0.3 in): beside them it set the least height of a plot of few parts and
    # took the axes' width
    legend_h = 0.3
    height = base + legend_h + 0.17 * (max(1, len(present)) + gap * (len(parts) - 1))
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
            ax.plot([r["s_lower"], r["s_upper"]], [y, y], color=c, lw=2)
            ax.plot(r["s_effect"], y, MARKERS[j % len(MARKERS)], color=c, ms=6)
            ticks.append(y)
            labels.append(f"{part[0]} {label[part]}, {rung}" if first else rung)  # the part named once, on its first row
            first = False
            y -= 1.0
        y -= gap
    ax.axvline(0.0, color="0.3", ls="--", lw=1)  # the threshold: right of it, toward the claim
    ax.set_yticks(ticks, labels, fontsize=8.5)
    ax.set_xlabel("distance from the threshold toward the claim, in thresholds (for the claim: the whole line right of "
                  "the dashed 0)", fontsize=8.5)
    handles = [ax.plot([], [], color=c, lw=2, label=OUTCOME_TEXT[o])[0] for o, c in OUTCOME_COLOURS.items()
               if any(r["outcome"] == o for r in rows)]
    handles += [ax.plot([], [], MARKERS[j % len(MARKERS)], color="0.3", label=rung)[0] for j, rung in enumerate(rungs)]
    fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 0.0), ncol=n_legend, fontsize=8.5,
               frameon=False, columnspacing=1.2, handlelength=1.6)
    if title:
        ax.set_title(title, loc="left", fontsize=10)
    fig.tight_layout(rect=(0.0, legend_h / height, 1.0, 1.0))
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
