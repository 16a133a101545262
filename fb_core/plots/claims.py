"""The rules page's figure: the operating characteristic of the rules (P(holds), P(does not
hold) against the true effect, by simulation of the rule), against s, the distance of every
part's true effect from its threshold toward the claim, in thresholds (``toward_claim``): a
part is for the claim when its whole interval lies right of 0, whatever its kind ("greater",
"no gain" or an equivalence). The claims page's forest plots, on each claim's own scale, are
fb_core.plots.forest."""

from __future__ import annotations

import numpy as np
from matplotlib.lines import Line2D

from fb_core.plots import style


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
        ax.set_title(
            f"claim {n}: {r0.get('parts', '?')} part{'s' if r0.get('parts', 1) > 1 else ''} "
            f"({r0.get('kinds', '')})\n{r0.get('source', '')} layout, {own} seeds",
            fontsize=8.5,
            loc="left",
        )  # two lines: one
        # ran into the next panel's title
        ax.set_xlabel("s (thresholds toward the claim)", fontsize=8.5)
        ax.set_ylabel("probability", fontsize=9)
    handles = [
        Line2D([], [], color=colours[k], lw=1.6, label="the rung's seeds" if k == "own" else f"{k} seeds") for k in keys
    ]
    handles += [
        Line2D([], [], color="0.3", lw=1.6, label="P(holds)"),
        Line2D([], [], color="0.3", lw=1.2, ls="--", label="P(does not hold)"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), fontsize=8, frameon=False)
    return fig


def effect_grid(test: str, lo: float = -1.0, hi: float = 3.0, n: int = 33) -> np.ndarray:
    """The true effects (in units of the threshold) the operating characteristic is drawn at."""
    if test == "equivalent":  # steps of 1/8 of the threshold: 0, +-1 and +-2 are on the grid
        return np.linspace(-2.5, 2.5, 41)
    return np.linspace(lo, hi, n)
