"""The claims page's forest plots in effect units (issue 39): each part's effect and 95 % interval on
the claim's own scale (a difference of returns, coverage or entropy; a ratio, on a log axis, for
the Bellman errors and the stable rank), with no effect (0, or a ratio of 1) drawn solid and the
threshold dashed, and the side of the threshold that is for the claim shaded.

One panel per metric family of the claim, stacked (claim 7 compares returns and Bellman errors);
in a panel one block per comparison, named by what it compares (plainwords.comparison_name, the
same at every rung whatever letter the rung's rule gives the part) on a line of its own above its
rows, one row per rung that has it. The colour is the part's outcome as the verdict decided it,
after Holm's correction; the line is the part's own 95 % interval before the correction (a part
whose line lies wholly on one side can still be undecided: Holm withholds it).

Sized for a phone: the figure is FOREST_WIDTH inches wide with FOREST_FONT pt labels, so that a
390 px screen (a 358 px column) shows them at about 11 px (``label_px``)."""

from __future__ import annotations

import math
import textwrap

from fb_core.analysis.decide import AGAINST, FOR, UNDECIDED, is_coverage
from fb_core.analysis.plainwords import comparison_name, metric_words
from fb_core.plots import style

OUTCOME_COLOURS = {FOR: "#1a7f37", AGAINST: "#cf222e", UNDECIDED: "#9a6700"}
OUTCOME_TEXT = {FOR: "for the claim", AGAINST: "against", UNDECIDED: "undecided"}
MARKERS = ("o", "s", "D", "^", "v")
FOR_SHADE = "#eef5f0"  # the claim's side of the threshold: the outcome's green at 7 % on white, opaque (texts over it
# keep their contrast, fb_core.plots.legibility reads it as drawn)
FOREST_WIDTH = 4.6  # inches: at figure.dpi 100, 460 px; a phone's 358 px column shows it at 0.78 of its size
FOREST_FONT = 10.5  # pt: 14.6 px at its own size, 11.4 px on a phone
ROW = 0.2  # inches per rung row
HEAD = 0.24  # inches per comparison's name line
LABEL_CHARS = 50  # an axis label wraps at this many characters (about FOREST_WIDTH at FOREST_FONT)


def label_px(font_pt: float, fig_width_in: float, column_px: float = 358.0, dpi: float = 100.0) -> float:
    """How many px high a `font_pt` label of a figure `fig_width_in` wide is shown in a column of
    `column_px` (a figure is shown at its own size, scaled down to fit the column)."""
    natural = fig_width_in * dpi
    return font_pt * dpi / 72.0 * min(1.0, column_px / natural)


def family(metric: str) -> str:
    """The panel a metric is drawn in: its words without a checkpoint ("coverage at 6,000 base
    steps" -> "coverage"; the checkpoint is then part of the comparison's name)."""
    if is_coverage(metric):
        return metric_words(metric).split(" at ")[0]
    return metric_words(metric)


def _short_rung(name: str) -> str:
    return name.split(" (")[0]


def forest_rows(by_profile: dict, claim: int) -> list[dict]:
    """The rows of claim `claim`'s forest plot: one per part and rung with an interval, on the
    part's own scale (effect, lower, upper: differences, or log ratios where `log_scale`), named
    by what it compares (`comparison`), with its outcome after Holm's correction."""
    rows = []
    for rung, verdicts in by_profile.items():
        for v in verdicts:
            if v.claim != claim:
                continue
            for p in v.parts:
                s = p.statistic
                if not s.has_interval:
                    continue
                name = comparison_name(p)
                head = family(p.metric)
                rows.append(
                    {
                        "rung": rung,
                        "claim": claim,
                        "part": p.part,
                        "comparison": name,
                        "family": head,
                        "what": p.what,
                        "test": p.test,
                        "a": p.a,
                        "b": p.b,
                        "metric": p.metric,
                        "log_scale": p.log_scale,
                        "threshold": p.margin,
                        "effect": s.diff,
                        "lower": s.lower,
                        "upper": s.upper,
                        "outcome": p.outcome,
                        "n_a": s.n_a,
                        "n_b": s.n_b,
                        "paired": s.paired,
                    }
                )
    return rows


def _block_name(row: dict) -> str:
    """The comparison's name within its panel: without the panel's metric words."""
    name, head = row["comparison"], row["family"]
    if name.startswith(head + ": "):
        return name[len(head) + 2 :]
    if name.startswith(head + " at "):  # a coverage checkpoint: "at 6,000 base steps: k 1 vs k 10, ..."
        return name[len(head) + 1 :]
    return name


def _for_region(test: str, m: float) -> tuple:
    """(low, high) of the effects that are for the claim, on the compared scale."""
    if test == "greater":
        return m, math.inf
    if test == "no_gain":
        return -math.inf, m
    return -m, m


def forest(rows: list[dict], title: str = ""):
    """One claim's forest plot from ``forest_rows`` (module doc)."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    style.apply()
    fams = list(dict.fromkeys(r["family"] for r in rows))
    rungs = list(dict.fromkeys(r["rung"] for r in rows))
    blocks = {f: list(dict.fromkeys(r["comparison"] for r in rows if r["family"] == f)) for f in fams}
    n_rows = {
        f: sum(len({r["rung"] for r in rows if r["comparison"] == c and r["family"] == f}) for c in blocks[f])
        for f in fams
    }
    heights = [
        0.9 + HEAD * len(blocks[f]) + ROW * n_rows[f] for f in fams
    ]  # 0.9 in: the x axis and its label of up to three lines
    legend_h = 0.32
    fig = plt.figure(figsize=(FOREST_WIDTH, sum(heights) + legend_h + (0.3 if title else 0.0)), layout="constrained")
    axes = fig.subplots(len(fams), 1, squeeze=False, gridspec_kw={"height_ratios": heights})[:, 0]
    for ax, fam in zip(axes, fams):
        mine = [r for r in rows if r["family"] == fam]
        log = mine[0]["log_scale"]
        conv = (lambda x: math.exp(x)) if log else (lambda x: x)  # noqa: E731
        y, ticks, labels = 0.0, [], []
        names = {comp: _block_name(next(r for r in mine if r["comparison"] == comp)) for comp in blocks[fam]}
        # the settings every comparison of the panel shares are said once, in its axis label
        tails = [n.split(", ")[1:] for n in names.values()]
        common = [t for t in tails[0] if all(t in x for x in tails)] if tails else []
        names = {
            c: ", ".join([n.split(", ")[0], *[t for t in n.split(", ")[1:] if t not in common]])
            for c, n in names.items()
        }
        for comp in blocks[fam]:
            # the comparison's name on a line of its own, from the axes' left edge
            ax.annotate(
                names[comp],
                xy=(0.01, y),
                xycoords=("figure fraction", "data"),
                ha="left",
                va="center",
                fontsize=FOREST_FONT,
                color="0.1",
                annotation_clip=False,
                bbox={"boxstyle": "square,pad=0.05", "fc": "white", "ec": "none", "alpha": 0.85},
            )
            y -= HEAD / ROW
            for j, rung in enumerate(rungs):
                r = next((x for x in mine if x["comparison"] == comp and x["rung"] == rung), None)
                if r is None:
                    continue
                c = OUTCOME_COLOURS[r["outcome"]]
                ax.plot([conv(r["lower"]), conv(r["upper"])], [y, y], color=c, lw=2.2, solid_capstyle="butt")
                ax.plot(conv(r["effect"]), y, MARKERS[j % len(MARKERS)], color=c, ms=6.5)
                ticks.append(y)
                labels.append(_short_rung(rung))
                y -= 1.0
            y -= 0.25
        m = mine[0]["threshold"]
        tests = {r["test"] for r in mine}
        ax.axvline(conv(0.0), color="0.25", lw=1.1)  # no effect
        for t in tests:
            lo, hi = _for_region(t, m)
            for edge in (lo, hi):
                if math.isfinite(edge):
                    ax.axvline(conv(edge), color="0.25", lw=1.1, ls="--")  # the threshold
        if len(tests) == 1:  # the side (or band) of the threshold that is for the claim, lightly
            lo, hi = _for_region(tests.pop(), m)
            ax.axvspan(
                conv(lo) if math.isfinite(lo) else (1e-9 if log else -1e9),
                conv(hi) if math.isfinite(hi) else 1e9,
                color=FOR_SHADE,
                lw=0,
                zorder=0,
            )
        xs = [conv(v) for r in mine for v in (r["lower"], r["upper"])] + [conv(0.0), conv(m)]
        if any(r["test"] == "equivalent" for r in mine):
            xs.append(conv(-m))
        lo_x, hi_x = min(xs), max(xs)
        if log:
            ax.set_xscale("log")
            pad = (hi_x / lo_x) ** 0.06
            ax.set_xlim(lo_x / pad, hi_x * pad)
            from matplotlib.ticker import FuncFormatter

            from matplotlib.ticker import LogLocator

            span = hi_x / lo_x
            ax.xaxis.set_major_locator(
                LogLocator(
                    base=10,
                    subs=(1.0,) if span > 200 else (1.0, 2.0, 5.0) if span > 6 else (1.0, 1.5, 2.0, 3.0, 5.0, 7.0),
                )
            )
            ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"x{v:.3g}"))
            ax.xaxis.set_minor_formatter(FuncFormatter(lambda v, _: ""))
        else:
            pad = 0.06 * (hi_x - lo_x or 1.0)
            ax.set_xlim(lo_x - pad, hi_x + pad)
            from matplotlib.ticker import MaxNLocator

            ax.xaxis.set_major_locator(MaxNLocator(nbins=5))  # tick labels at 10.5 pt apart on a 4.6 in axis
        ax.set_ylim(y + 0.25 + 0.5, 0.6)
        ax.set_yticks(ticks, labels, fontsize=FOREST_FONT)
        ax.tick_params(axis="x", labelsize=FOREST_FONT)
        scale = "ratio a / b (log axis)" if log else "difference a - b"
        thr = f"x{math.exp(m):.3g}" if log else f"{m:.3g}"
        every = f"; every comparison at {', '.join(common)}" if common else ""
        ax.set_xlabel(
            textwrap.fill(f"{fam}: {scale}; threshold {thr} (dashed){every}", LABEL_CHARS), fontsize=FOREST_FONT
        )
        ax.spines["left"].set_visible(False)
        ax.tick_params(axis="y", length=0)
    handles = [
        Line2D([], [], color=c, lw=2.2, label=OUTCOME_TEXT[o])
        for o, c in OUTCOME_COLOURS.items()
        if any(r["outcome"] == o for r in rows)
    ]
    handles += [
        Line2D([], [], ls="", marker=MARKERS[j % len(MARKERS)], color="0.3", label=_short_rung(rung))
        for j, rung in enumerate(rungs)
    ]
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=min(len(handles), 3),
        fontsize=FOREST_FONT - 0.5,
        frameon=False,
        columnspacing=1.0,
        handlelength=1.4,
    )
    if title:
        fig.suptitle(title, x=0.02, ha="left", fontsize=FOREST_FONT + 0.5)
    return fig
