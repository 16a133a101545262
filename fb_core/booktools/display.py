"""The display kit the notebooks call: a figure with a caption generated from the rows it was
drawn from and its data as CSV (``show_figure``), HTML tables (``show_table``,
``show_summary``), computed prose (``show_text``), the figure's run header (``show_header``),
the "Paper / Here" result under a figure (``show_paper_here``, ``show_landscape``), the
departures from the paper (``show_departures``) and the intro's overview. What a page shows is noted for its provenance
record (fb_core.booktools.records); nothing here prints a path of the build machine."""

from __future__ import annotations

from fb_core import validate
from fb_core.booktools import build
from fb_core.booktools.build import PROFILE_NAMES, notebook_names, page_title
from fb_core.booktools.records import note_figure, note_summary, note_table, page_records, tidy_records


def _html_escape(text) -> str:
    import html

    return html.escape(str(text), quote=True)


def _scalar_columns(records: list[dict]) -> list[str]:
    import numbers

    cols: list[str] = []
    for r in records:
        for k, v in r.items():
            if k not in cols and (v is None or isinstance(v, (numbers.Number, str))):
                cols.append(k)
    # drop columns that hold a list in any row (e.g. the per-run singular values)
    return [c for c in cols if not any(isinstance(r.get(c), (list, tuple, dict)) for r in records)]


def grid_records(columns, value_names=("sr", "q")) -> list[dict]:
    """The cells of the cover figures as tidy rows: one row per (column, grid cell) with the
    column's title and label, the cell's row/col index and each map's value (NaN: a wall)."""
    import numpy as np

    rows = []
    for col in columns:
        get = (lambda k: col[k]) if isinstance(col, dict) else (lambda k: getattr(col, k))
        grids = {v: np.asarray(get(v), float) for v in value_names}
        shape = next(iter(grids.values())).shape
        for i in range(shape[0]):
            for j in range(shape[1]):
                rows.append(
                    {
                        "column": get("title"),
                        "setting": get("label"),
                        "row": i,
                        "col": j,
                        **{v: float(g[i, j]) for v, g in grids.items()},
                    }
                )
    return rows


def _seed_text(records: list[dict], interval: str | None, drawn: list[dict] | None = None) -> str:
    """The caption's runs, seeds and interval part. `interval`: SEEDS (the figure's recorded
    seed intervals say how they were made), None (every run drawn on its own), "exact", or text."""
    from fb_core.analysis.intervals import describe_rule

    seeds = sorted({r["seed"] for r in records if r.get("seed") is not None})
    runs = len({r["run_id"] for r in records if r.get("run_id")})
    if interval == "exact":
        return "exact computation (no training, no seeds): no interval"
    if interval == SEEDS:
        interval = (
            "bars, points and lines: the mean over the seeds; intervals and bands: "
            + describe_rule(a["n"] for a in drawn)
            if drawn
            else "no interval drawn"
        )
    if not seeds:
        return interval or "no interval"
    n = len(seeds)
    where = f"{runs} runs, " if runs else ""
    if interval is None:
        text = "no interval: every run is drawn on its own" if n > 1 else "one seed: no interval"
    elif n < 2:
        text = "one seed per point: no interval"
    else:
        text = interval
    return f"{where}{n} seed{'s' if n != 1 else ''} ({', '.join(map(str, seeds))}); {text}"


#: show_figure's default interval: the seed intervals the plot function recorded on the figure
#: (``fig.fb_intervals``, fb_core.analysis.intervals) describe themselves in the caption.
SEEDS = "seeds"


def describe(what) -> str:
    """The 'what is plotted' part of a caption: text as given, or the first paragraph of a plot
    function's docstring (without its leading ``fig:label:``), whitespace collapsed."""
    import re

    if callable(what):
        from fb_core.plots import CAPTIONS

        if what.__name__ in CAPTIONS:
            return CAPTIONS[what.__name__]
        text = (what.__doc__ or what.__name__).strip().split("\n\n")[0]
        text = re.sub(r"^(fig:[\w-]+(\s*\([^)]*\))?(,?\s*(and\s*)?fig:[\w-]+(\s*\([^)]*\))?)*)\s*:\s*", "", text)
        what = re.sub(r"\s+", " ", text)
        what = what[0].upper() + what[1:]
    return what if what.endswith(".") else what + "."


def show_text(text: str) -> None:
    """A line of prose computed in a notebook, shown as a paragraph (not monospace output)."""
    from IPython.display import HTML, display

    display(HTML(f"<p class='fb-text'>{_html_escape(text)}</p>"))


def show_header(label: str, profile: str) -> None:
    """The figure's runs and their status in the store, and the profile's budget, as a note."""
    from IPython.display import HTML, display

    from fb_core.analysis.tables import page_header

    lines = page_header(label, profile).splitlines()
    display(HTML("<p class='fb-header'>" + "<br>".join(_html_escape(x) for x in lines) + "</p>"))


def show_rung(labels, rung: str, profile: str) -> None:
    """Which rung of the budget ladder the page leads with (fb_core.analysis.rungs.lead_rung),
    its budget, and where the rung the book regenerated is shown."""
    from IPython.display import HTML, display

    from fb_core.analysis.rungs import rung_text

    labels = [labels] if isinstance(labels, str) else list(labels)
    if rung == profile:
        text = (
            f"This page shows {rung_text(rung, labels)}: the rung this book built. No longer rung of the ladder "
            "has every run of this figure in the store."
        )
    else:
        text = (
            f"This page leads with {rung_text(rung, labels)}, the longest rung of the ladder whose runs of this "
            f"figure are all in the store (imported from its committed results bundle). The {profile} rung this "
            "book regenerated is at the bottom of the page."
        )
    display(HTML(f"<div class='admonition note'><p>{_html_escape(text)}</p></div>"))


def show_rung_so_far(labels, lead: str, draw, data=None, *, name: str, what, interval: str | None = SEEDS) -> list:
    """Beside a page's lead figure, each sliced rung in training that holds some of this
    figure's runs (fb_core.analysis.rungs.rungs_so_far): a line saying which of its runs and
    slices are in, then the figure drawn from them, `draw(rows, figure_defaults)` (`data(rows,
    figure_defaults)`: the rows written as its CSV, default the rows), under a heading of its own.
    Where no such rung has runs, one line says so (never an empty section). Returns the run rows
    it drew, for the page's provenance footer."""
    from IPython.display import HTML, display

    from fb_core.analysis.rungs import rungs_so_far
    from fb_core.experiments.profiles import get_profile

    shown = []
    for r in rungs_so_far(labels, lead):
        shown += r["rows"]
        fd = get_profile(r["rung"]).figure_defaults
        seeds = sorted({x["seed"] for x in r["rows"]})
        display(
            HTML(
                f"<h3>The {_html_escape(r['rung'])} rung so far</h3><p class='fb-text'>"
                f"{len(r['rows'])} of the {r['total']} runs of this figure in the {_html_escape(r['rung'])} rung "
                f"are in, from its committed slice(s) {_html_escape(', '.join(map(str, r['slices'])))} (seeds "
                f"{', '.join(map(str, seeds))}); the points the figure lacks are in slices still to train "
                f"(<code>python cli.py status --profile {_html_escape(r['rung'])}</code>).</p>"
            )
        )
        show_figure(
            draw(r["rows"], fd),
            data(r["rows"], fd) if data else r["rows"],
            what,
            name=f"{name}_{r['rung']}_so_far",
            profile=r["rung"],
            interval=interval,
        )
    if not shown:
        display(
            HTML(
                "<p class='fb-text'>No rung in training holds runs of this figure that the figure above "
                "lacks (a sliced rung's figure is shown here while some of its slices are still to train).</p>"
            )
        )
    return shown


def show_ladder(profile: str) -> None:
    """The budget ladder as a table (fb_core.analysis.rungs.ladder_rows): each rung's runs,
    updates per run, seeds, its share of the paper's updates and lr x updates, its committed
    bundles, how many of its runs this book has, and what training it costs on this CPU."""
    from IPython.display import HTML, display

    from fb_core.analysis.rungs import ladder_rows
    from fb_core.experiments.profiles import get_profile

    from fb_core.analysis.rungs import paper_budget, step_budget

    rows = ladder_rows()
    pb = paper_budget()
    paper_lr = " / ".join(f"{pb[k] * pb['updates']:.2g}" for k in ("lr_f", "lr_b", "lr_actor"))
    head = (
        "<tr><th>rung</th><th>runs</th><th>updates per run</th><th>seeds</th><th>of the paper's updates</th>"
        f"<th>lr x updates, F / B / actor (paper {paper_lr})</th><th>committed bundles</th><th>in this book</th>"
        "<th>cost, 2 CPU cores</th></tr>"
    )
    body, words = [], []
    for r in rows:
        prof = get_profile(r["rung"])
        sb = step_budget(r["rung"])
        ups = ", ".join(f"{int(u):,}" for u in r["updates"][:2]) + (" ..." if len(r["updates"]) > 2 else "")
        lr = " / ".join(f"{sb[k][0]:.3g}" for k in ("lr_f", "lr_b", "lr_actor")) if sb else ""
        pct = (f"{sb['percent']:.2g} %" if sb["percent"] < 10 else f"{sb['percent']:.0f} %") if sb else ""
        com = (", ".join(r["committed"]) or "none") + (
            f" (of {len(r['bundles'])} slices)" if len(r["bundles"]) > 1 else ""
        )
        if r["rung"] == profile:
            com += "; regenerated here"
        cost = (
            "unmeasured"
            if r["cpu_hours"] is None
            else (f"{r['cpu_hours'] * 60:.0f} min" if r["cpu_hours"] < 2 else f"{r['cpu_hours']:,.1f} h")
        )
        body.append(
            f"<tr><td>{r['rung']}</td><td>{r['runs']}</td><td>{ups}</td><td>{'/'.join(map(str, r['seeds']))}"
            f"</td><td>{pct}</td><td>{lr}</td><td>{_html_escape(com)}</td><td>{r['complete']} of {r['runs']}</td>"
            f"<td>{cost}</td></tr>"
        )
        desc = prof.description.removeprefix(f"{r['rung']}: ")
        words.append(f"<li><b>{r['rung']}</b>: {_html_escape(desc)}</li>")
    note_table()
    from fb_core.booktools.tables_html import stack_on_phone

    table = stack_on_phone(
        "<table class='fb-ladder'>" + head + "".join(body) + "</table>", "fb-stack"
    )  # a phone: stacked
    display(
        HTML(
            table + "<ul>" + "".join(words) + "</ul>"
            "<p>The cost is the wall time of the rung's populations handed to the measured plan's workers at "
            "its measured sweep rate on this project's 2-core CPU (a slice at its own rate where it has one) "
            "(<code>python cli.py status --profile RUNG</code> names the measurement; the full rung's rate is "
            "the paper-size update probe, and it is meant for a GPU or a Slurm cluster).</p>"
        )
    )


def _csv_link(path, frame, kind: str, brief: bool = False) -> str:
    cols = [str(c) for c in frame.columns]
    link = (
        f"<a class='fb-csv' data-kind='{kind}' href='data/{path.name}' download "
        f"data-columns='{_html_escape(','.join(cols))}'>{path.name}</a>"
    )
    if brief:
        return link
    return link + (
        f" ({len(frame)} rows, {len(cols)} columns: "
        f"{_html_escape(', '.join(cols[:10]) + (', ...' if len(cols) > 10 else ''))})"
    )


def show_figure(
    fig,
    data,
    what,
    *,
    name: str,
    profile: str,
    interval: str | None = SEEDS,
    brief: bool = False,
    runs=None,
    computed: str | None = None,
    fold: str | None = None,
) -> None:
    """Show `fig` with a caption under it and offer the tidy table it was drawn from as CSV.

    `data`: the rows the figure was drawn from (one per run, or per point for the exact
    discrete figures); written to ``book/data/NAME.csv`` (copied into the HTML by the build)
    and linked from the caption, which says what is plotted (`what`), the profile, the number
    of runs and seeds found in the data and what the interval is (`interval`: SEEDS, the
    default, for seed-averaged figures, whose plot function records every interval it draws
    as ``fig.fb_intervals``: they are written to ``book/data/NAME.intervals.csv``, linked too,
    and the caption says how they were made; None when every run is drawn on its own,
    "exact" for exact computations, or text). Returns None (a notebook's last expression would
    otherwise print it). `brief`: a one-line caption (what is plotted and the CSV link only), for a
    page of many figures of one kind whose shared caption the page gives once.

    Its provenance (fb_core.booktools.origins) is written beside the CSV as
    ``book/data/NAME.provenance.json``, linked next to the CSV link and shown folded under the
    caption: the rung of the runs it draws (the caption names it, not `profile`, where the runs
    name one), their results bundles and commits, the CPUs, the command that regenerates it.
    `runs`: the run rows behind a figure whose rows name no run (default: the rows' run ids);
    `computed`: what a figure drawn without runs of the store computes; `fold`: the figure, its
    caption and provenance folded under a summary line of these words (the claims page's forest
    plots, under each claim's verdict in plain words), shown at its own size (at most the column's
    width)."""
    import matplotlib.pyplot as plt
    import pandas as pd
    from IPython.display import HTML, display

    validate.choice("profile", profile, PROFILE_NAMES)
    records = tidy_records(data)
    cols = _scalar_columns(records)
    build.DATA_DIR.mkdir(parents=True, exist_ok=True)
    csv = build.DATA_DIR / f"{name}.csv"
    frame = pd.DataFrame([{c: r.get(c) for c in cols} for r in records], columns=cols)
    frame.to_csv(csv, index=False)
    links = [_csv_link(csv, frame, "rows", brief)]
    drawn = list(getattr(fig, "fb_intervals", []))
    if drawn:
        icsv = build.DATA_DIR / f"{name}.intervals.csv"
        icols = _scalar_columns(drawn)
        iframe = pd.DataFrame([{c: r.get(c) for c in icols} for r in drawn], columns=icols)
        iframe.to_csv(icsv, index=False)
        links.append("the intervals drawn: " + _csv_link(icsv, iframe, "intervals"))
    from fb_core.plots.legibility import PHONE_COLUMN_PX, PHONE_FIGURE_MAX_PX, figure_problems

    # legends over data, texts below WCAG AA contrast, labels under 9 px on a phone (a folded figure fits the column,
    # a page's figure is shown on a phone at its own size in a box that scrolls sideways): the tests fail a page on them
    legibility = figure_problems(fig, PHONE_COLUMN_PX if fold is not None else PHONE_FIGURE_MAX_PX)
    png = build.DATA_DIR / f"{name}.png"  # the intro page's thumbnail
    fig.savefig(png, dpi=40, bbox_inches="tight")
    folded_img = None
    if fold is None:
        display(fig)
    else:  # the figure as an image inside the folded block: its own size at figure.dpi, at most the column's width
        import base64
        import io

        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=2 * fig.dpi, bbox_inches="tight")
        from PIL import Image

        buf.seek(0)
        w_px = Image.open(buf).size[0] / 2
        folded_img = (
            f"<img src='data:image/png;base64,{base64.b64encode(buf.getvalue()).decode()}' "
            f"width='{w_px:.0f}' style='max-width:100%;height:auto' alt='{_html_escape(what)}'>"
        )
    plt.close(fig)
    seeds = _seed_text(records, interval, drawn)
    what = describe(what)
    from fb_core.booktools import origins

    if computed is None and interval == "exact":
        computed = "an exact computation on the page (no training, no seeds; no run of the run store)"
    prov = origins.figure_provenance(
        name,
        profile,
        records,
        runs=runs,
        computed=computed,
        files=[p.name for p in (build.DATA_DIR / f"{name}.intervals.csv",) if drawn],
    )
    prov_file = origins.write(prov)
    prov_link = "provenance: " + origins.link(name)
    # the caption names the rung of the runs drawn (the page's `profile` where they name none)
    rungs = [e["rung"] for e in prov["rungs"]] or [profile]
    rung = (
        f"Profile <code>{_html_escape(rungs[0])}</code>"
        if len(rungs) == 1
        else "Rungs " + ", ".join(f"<code>{_html_escape(r)}</code>" for r in rungs)
    )
    if brief:
        # a brief caption (the claims page's forest plots): its provenance file is linked once, on the folded
        # record's line right under it
        caption = f"<p class='fb-caption'><b>Figure.</b> {_html_escape(what)} Data: {links[0]}.</p>"
    else:
        caption = (
            f"<p class='fb-caption'><b>Figure.</b> {_html_escape(what)} {rung}; "
            f"{_html_escape(seeds)}. Data: {'; '.join(links)}; {prov_link}.</p>"
        )
    if folded_img is None:
        display(HTML(caption + origins.figure_html(prov)))
    else:
        display(
            HTML(
                f"<details class='fb-fold'><summary>{_html_escape(fold)}</summary>{folded_img}{caption}"
                f"{origins.figure_html(prov)}</details>"
            )
        )
    note_figure(
        {
            "csv": csv.name,
            "columns": cols,
            "png": png.name,
            "what": what,
            "provenance": prov_file,
            "rung": prov["rung"],
            "rungs": [e["rung"] for e in prov["rungs"]],
            **legibility,
        }
    )


def _fmt(v, digits: int = 3):
    import math

    if isinstance(v, dict) and "rule" in v:  # a seed interval (fb_core.analysis.intervals)
        ci = _interval_text(v, digits)
        return _fmt(v["mean"], digits) + (f" ({ci})" if "seeds" in ci else f" {ci}" if ci else "")
    if isinstance(v, bool) or v is None:
        return "" if v is None else str(v)
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.{digits}g}"
    return str(v)


def _display_styler(styler, folded: str | None = None) -> None:
    """Display a Styler table as HTML, stacked on a phone (a row a block of "header: value" lines,
    tables_html.stack_styler_on_phone: a table of 4 or more columns squeezed into a 358 px column
    broke its headers a letter a line), optionally folded under the summary line `folded`."""
    from IPython.display import HTML, display

    from fb_core.booktools.tables_html import stack_styler_on_phone

    table = stack_styler_on_phone(styler.to_html())
    display(HTML(f"<details><summary>{_html_escape(folded)}</summary>{table}</details>" if folded else table))


def _styled(frame):
    """A DataFrame as a theme-styled HTML table without index; column names with spaces for
    underscores, so that headers can wrap inside the page width."""
    frame = frame.rename(columns=lambda c: str(c).replace("_", " "))
    return frame.style.hide(axis="index").set_table_attributes("class='fb-table table'")


def _interval_text(a: dict, digits: int) -> str:
    """A seed interval as a table cell: [low, high] (t), the two seeds' range, or nothing (one
    seed, or seeds without spread: the mean is every seed's value)."""
    import math

    from fb_core.analysis.intervals import EQUAL_RULE, RANGE_RULE

    if not math.isfinite(a.get("ci_low", math.nan)) or a.get("rule") == EQUAL_RULE:  # no spread: the value
        return ""
    if a.get("rule") == RANGE_RULE:
        return f"{_fmt(a['ci_low'], digits)} to {_fmt(a['ci_high'], digits)} (2 seeds)"
    return f"[{_fmt(a['ci_low'], digits)}, {_fmt(a['ci_high'], digits)}]"


def _interval_caption(ns) -> str:
    from fb_core.analysis.intervals import describe_rule

    return "mean over the seeds; interval: " + describe_rule(ns)


def show_table(
    rows, columns: list[str] | None = None, *, caption: str | None = None, digits: int = 3, folded: str | None = None
):
    """Display rows as a rendered HTML table (pandas Styler, no index). Seed-interval rows
    (``fb_core.analysis.intervals.summarise``: n, mean, ci_low, ci_high, rule) show their
    grouping columns (`columns`, default: the others), the seeds, the mean and the interval,
    with a caption saying how the intervals were made; other rows show `columns` (default:
    every scalar column). `folded`: the table is folded under this summary line (a long
    table the reader opens on demand)."""
    import pandas as pd

    records = tidy_records(rows)
    if records and {"mean", "ci_low", "ci_high", "n", "rule"} <= set(records[0]):
        by = columns or [
            c for c in records[0] if c not in ("metric", "n", "mean", "ci_low", "ci_high", "rule", "values")
        ]
        frame = pd.DataFrame(
            [
                {
                    **{b: _fmt(a[b], digits) for b in by},
                    "seeds": a["n"],
                    "mean": _fmt(a["mean"], digits),
                    "interval": _interval_text(a, digits),
                }
                for a in records
            ]
        )
        rule = _interval_caption(a["n"] for a in records)
        caption = f"{caption}; {rule}" if caption else rule
    else:
        cols = columns or _scalar_columns(records)
        frame = pd.DataFrame([{c: _fmt(r.get(c), digits) for c in cols} for r in records], columns=cols)
    styler = _styled(frame)
    if caption:
        styler = styler.set_caption(caption)
    note_table()
    _display_styler(styler, folded)


def _plain(v):
    """A table key's value as JSON keeps it (NumPy scalars as Python numbers)."""
    return v.item() if hasattr(v, "item") else v


def show_summary(rows, by: list[str], metrics, *, caption: str | None = None, digits: int = 3):
    """One HTML table of several metrics over seeds: a row per group of `by`, the number of
    seeds, and for each metric present in `rows` its mean with its seed interval
    (``fb_core.analysis.intervals``: inside the metric's range; the two seeds' range with 2)."""
    import pandas as pd

    from fb_core.analysis.intervals import summarise

    records = tidy_records(rows)
    present = [m for m in metrics if any(isinstance(r.get(m), (int, float)) for r in records)]
    out: dict[tuple, dict] = {}
    ns = []
    groups: dict[tuple, dict] = {}  # what the book's test compares with the figure above (records.summary_problems)
    for r in records:
        key = tuple(r.get(b) for b in by)
        groups.setdefault(key, {"key": {b: _plain(v) for b, v in zip(by, key)}, "run_ids": [], "metrics": {}})
        if r.get("run_id"):
            groups[key]["run_ids"].append(str(r["run_id"]))
    for m in present:
        for a in summarise(records, by, m):
            key = tuple(a[b] for b in by)
            row = out.setdefault(key, {**{b: _fmt(a[b], digits) for b in by}, "seeds": a["n"]})
            row[m] = _fmt(a, digits)
            ns.append(a["n"])
            groups[key]["metrics"][m] = {"n": int(a["n"]), "mean": float(a["mean"])}
    note_summary({"by": list(by), "groups": list(groups.values())})
    frame = pd.DataFrame(list(out.values()))
    styler = _styled(frame)
    rule = _interval_caption(ns)
    styler = styler.set_caption(f"{caption}; {rule}" if caption else rule)
    note_table()
    _display_styler(styler)


def show_paper_here(verdicts) -> None:
    """The "Paper / Here" result of the claims a figure carries, from their verdict objects
    (fb_core.analysis.paper_here): the paper's sentence, then this profile's verdict with the
    budget and the deciding numbers; a link to the claims page, where every rule is written."""
    from IPython.display import HTML, display

    from fb_core.analysis.paper_here import paper_here
    from fb_core.booktools.claims_html import paper_here_html

    entries = paper_here(verdicts)
    if not entries:
        display(HTML("<p class='fb-text'>This figure carries none of the paper's claims that the book checks.</p>"))
        return
    display(
        HTML(
            paper_here_html(entries)
            + "<p class='fb-text'><small>The rule of each verdict, with its version and a hash of "
            "its definition, is on the <a href='claims.html'>claims page</a>.</small></p>"
        )
    )


def show_landscape(kind: str, landscapes: list[dict], what: str) -> None:
    """The cover figures' "Paper / Here": the paper's sentence on the `kind` ('discrete' |
    'continuous') half of its cover figure, then the Q landscape of each column
    (fb_core.analysis.landscape.cover_landscapes rows) as a table."""
    from IPython.display import HTML, display

    from fb_core.analysis.landscape import PAPER_COVER
    from fb_core.booktools.claims_html import STYLE

    display(
        HTML(
            STYLE + f"<div class='fb-paper-here'><p><b>Paper</b> (appendix, the cover figure's {kind} rows): "
            f"<i>\u201c{_html_escape(PAPER_COVER[kind])}\u201d</i></p><p><b>Here</b> ({_html_escape(what)}): the Q map "
            "of each column, counted as a policy climbing it meets it (none of the claims is judged on this "
            "figure).</p></div>"
        )
    )
    show_table(
        [
            {
                "column": r["column"],
                "setting": r["setting"],
                "free grid cells": r["free_cells"],
                "local maxima of Q": r["local_maxima"],
                "cells whose ascent ends at the goal": f"{100 * r['reach']:.0f} %",
                "largest Q at the goal": "yes" if r["max_at_goal"] else "no",
            }
            for r in landscapes
        ],
        caption="local maxima: free cells above every free 4-neighbour; ascent: steepest ascent over free "
        "4-neighbours, ending within the goal's radius",
    )
    from fb_core.analysis.landscape import landscape_reading

    show_text(landscape_reading(landscapes, kind))


def show_departures(profile: str, label: str | None = None, rows=None, *, top: int | None = None) -> None:
    """Where this profile's runs of figure `label` (every figure with None) depart from the
    paper's (fb_core.analysis.departures), as an HTML table: the setting, the paper's value,
    this profile's, and the recorded reason; `top` keeps the first ones (the intro's five). With
    a `label` (a figure page) the table is folded under one line naming the settings."""
    from fb_core.analysis.departures import departures

    validate.choice("profile", profile, PROFILE_NAMES)
    deps = departures(profile, label, rows)[:top]
    if not deps:
        show_text(f"The {profile} profile uses the paper's settings: no departures.")
        return
    # a figure page folds its table under one line that names the settings (the same table sat
    # open on nine pages); the hyperparameters page and the intro show theirs open
    folded = None
    if label:
        names = ", ".join(d["what"] for d in deps)
        folded = (
            f"The {profile} runs of this figure depart from the paper in {len(deps)} setting"
            f"{'s' if len(deps) != 1 else ''}: {names} (click for the paper's values, ours and why)"
        )
    show_table(
        [{"setting": d["what"], "the paper": d["paper"], profile: d["here"], "why": d["why"]} for d in deps],
        ["setting", "the paper", profile, "why"],
        caption=f"where the {profile} profile departs from the paper"
        + (f" in the runs of {label}" if label else "")
        + " (every setting: the hyperparameters page)",
        folded=folded,
    )


def show_overview(profile: str, columns: list | None = None) -> None:
    """The intro page's overview: a thumbnail grid of the figures (each linking to its page),
    the list of pages with the profile each was executed with, and the claims' counts per
    verdict on every column of the scorecard (`columns`: [(name, verdicts)], in ladder order;
    default: the profile's own, ``fb_core.analysis.claims.all_claims``)."""
    from collections import Counter

    from IPython.display import HTML, display

    from fb_core.analysis.claims import all_claims

    names = [n for n in notebook_names() if n != "intro"]
    recs = {r["page"]: r for r in page_records(names)}
    thumbs = []
    for n in names:
        for f in recs.get(n, {}).get("figures", []):
            if (build.DATA_DIR / f["png"]).exists():
                thumbs.append(
                    f"<a href='{n}.html' title='{_html_escape(page_title(n))}'>"
                    f"<img src='data/{f['png']}' alt='{_html_escape(page_title(n))}'></a>"
                )
    style = (
        "<style>.fb-thumbs{display:grid;grid-template-columns:repeat(4,1fr);gap:8px;margin:0.5em 0}"
        ".fb-thumbs img{width:100%;height:120px;object-fit:contain;border:1px solid #ddd;background:#fff}</style>"
    )
    display(
        HTML(
            style + "<div class='fb-thumbs'>" + "".join(thumbs) + "</div>"
            if thumbs
            else "<p>No figure page has been executed yet (<code>python cli.py figures</code>).</p>"
        )
    )
    rows = []
    for n in names:
        r = recs.get(n)
        rows.append(
            {
                "page": f"<a href='{n}.html'>{_html_escape(page_title(n))}</a>",
                "profile": r["profile"] if r else "not executed",
                "runs": r["runs"] if r else "",
                "figures": len(r["figures"]) if r else "",
                "executed": r["executed"] if r else "",
            }
        )
    import pandas as pd

    _display_styler(
        pd.DataFrame(rows)
        .style.hide(axis="index")
        .set_table_attributes("class='fb-table table'")
        .set_caption("the pages of this book and the profile each was executed with")
    )
    columns = columns or [(profile, all_claims(None, profile))]
    counts = {name: Counter(c.verdict for c in vs) for name, vs in columns}
    verdicts = list(dict.fromkeys(v for c in counts.values() for v, _ in c.most_common()))
    _display_styler(
        pd.DataFrame([{"verdict": v, **{name: counts[name].get(v, 0) for name, _ in columns}} for v in verdicts])
        .style.hide(axis="index")
        .set_table_attributes("class='fb-table table'")
        .set_caption(
            "the claims page's verdicts on every rung (a rung in training: its committed slices "
            "together): number of claims per verdict"
        )
    )
