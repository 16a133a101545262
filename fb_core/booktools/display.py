"""The display kit the notebooks call: a figure with a caption generated from the rows it was
drawn from and its data as CSV (``show_figure``), HTML tables (``show_table``,
``show_summary``, ``show_claims``), computed prose (``show_text``), the figure's run header
(``show_header``) and the intro's overview. What a page shows is noted for its provenance
record (fb_core.booktools.records); nothing here prints a path of the build machine."""

from __future__ import annotations

from fb_core import validate
from fb_core.booktools import build
from fb_core.booktools.build import PROFILE_NAMES, notebook_names, page_title
from fb_core.booktools.records import note_figure, note_table, page_records, tidy_records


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
                rows.append({"column": get("title"), "setting": get("label"), "row": i, "col": j,
                             **{v: float(g[i, j]) for v, g in grids.items()}})
    return rows


def _seed_text(records: list[dict], interval: str | None) -> tuple[str, int | None]:
    seeds = sorted({r["seed"] for r in records if r.get("seed") is not None})
    runs = len({r["run_id"] for r in records if r.get("run_id")})
    if interval == "exact":
        return "exact computation (no training, no seeds): no interval", None
    if not seeds:
        return (interval or "no interval"), None
    n = len(seeds)
    where = f"{runs} runs, " if runs else ""
    if interval is None:
        text = "no interval: every run is drawn on its own" if n > 1 else "one seed: no interval"
    elif n < 2:
        text = "one seed per point: no interval"
    else:
        text = interval
    return f"{where}{n} seed{'s' if n != 1 else ''} ({', '.join(map(str, seeds))}); {text}", n


T95 = "bars, lines and bands: the mean over the seeds with its 95 % Student-t interval"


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


def show_figure(fig, data, what, *, name: str, profile: str, interval: str | None = T95) -> None:
    """Show `fig` with a caption under it and offer the tidy table it was drawn from as CSV.

    `data`: the rows the figure was drawn from (one per run, or per point for the exact
    discrete figures); written to ``book/data/NAME.csv`` (copied into the HTML by the build)
    and linked from the caption, which says what is plotted (`what`), the profile, the number
    of runs and seeds found in the data and what the interval is (`interval`: text for
    seed-averaged figures, None when every run is drawn on its own, "exact" for exact
    computations). Returns None (a notebook's last expression would otherwise print it)."""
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
    png = build.DATA_DIR / f"{name}.png"  # the intro page's thumbnail
    fig.savefig(png, dpi=40, bbox_inches="tight")
    display(fig)
    plt.close(fig)
    seeds, _ = _seed_text(records, interval)
    what = describe(what)
    caption = (f"<p class='fb-caption'><b>Figure.</b> {_html_escape(what)} Profile <code>{profile}</code>; "
               f"{_html_escape(seeds)}. Data: <a class='fb-csv' href='data/{csv.name}' download "
               f"data-columns='{_html_escape(','.join(cols))}'>{csv.name}</a> ({len(frame)} rows, {len(cols)} columns: "
               f"{_html_escape(', '.join(cols[:10]) + (', ...' if len(cols) > 10 else ''))}).</p>")
    display(HTML(caption))
    note_figure({"csv": csv.name, "columns": cols, "png": png.name, "what": what})


def _fmt(v, digits: int = 3):
    import math

    if isinstance(v, bool) or v is None:
        return "" if v is None else str(v)
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.{digits}g}"
    return str(v)


def _styled(frame):
    """A DataFrame as a theme-styled HTML table without index; column names with spaces for
    underscores, so that headers can wrap inside the page width."""
    frame = frame.rename(columns=lambda c: str(c).replace("_", " "))
    return frame.style.hide(axis="index").set_table_attributes("class='fb-table table'")


def show_table(rows, columns: list[str] | None = None, *, caption: str | None = None, digits: int = 3):
    """Display rows as a rendered HTML table (pandas Styler, no index). ``aggregate`` rows (with
    mean, ci_low, ci_high, n) show their grouping columns, n, the mean and the 95 % interval;
    other rows show `columns` (default: every scalar column)."""
    import math

    import pandas as pd
    from IPython.display import display

    records = tidy_records(rows)
    if records and {"mean", "ci_low", "ci_high", "n"} <= set(records[0]):
        by = columns or [c for c in records[0] if c not in ("metric", "n", "mean", "std", "sem", "half_width",
                                                            "ci_low", "ci_high", "values")]
        out = []
        for a in records:
            ci = (f"[{_fmt(a['ci_low'], digits)}, {_fmt(a['ci_high'], digits)}]"
                  if isinstance(a.get("half_width"), float) and math.isfinite(a["half_width"]) else "–")
            out.append({**{b: _fmt(a[b], digits) for b in by}, "seeds": a["n"], "mean": _fmt(a["mean"], digits),
                        "95 % interval": ci})
        frame = pd.DataFrame(out)
    else:
        cols = columns or _scalar_columns(records)
        frame = pd.DataFrame([{c: _fmt(r.get(c), digits) for c in cols} for r in records], columns=cols)
    styler = _styled(frame)
    if caption:
        styler = styler.set_caption(caption)
    note_table()
    display(styler)


def show_summary(rows, by: list[str], metrics, *, caption: str | None = None, digits: int = 3):
    """One HTML table of several metrics over seeds: a row per group of `by`, the number of
    seeds, and for each metric present in `rows` its mean with the 95 % Student-t interval."""
    import math

    import pandas as pd
    from IPython.display import display

    from fb_core.analysis.stats import aggregate

    records = tidy_records(rows)
    present = [m for m in metrics if any(isinstance(r.get(m), (int, float)) for r in records)]
    out: dict[tuple, dict] = {}
    for m in present:
        for a in aggregate(records, by, m):
            row = out.setdefault(tuple(a[b] for b in by), {**{b: _fmt(a[b], digits) for b in by}, "seeds": a["n"]})
            ci = (f" [{_fmt(a['ci_low'], digits)}, {_fmt(a['ci_high'], digits)}]"
                  if isinstance(a.get("half_width"), float) and math.isfinite(a["half_width"]) else "")
            row[m] = _fmt(a["mean"], digits) + ci
    frame = pd.DataFrame(list(out.values()))
    styler = _styled(frame)
    styler = styler.set_caption(caption or "mean over the seeds [95 % Student-t interval]")
    note_table()
    display(styler)


def show_claims(claims) -> None:
    """The verdicts of `claims` (dicts with claim, verdict, evidence) as an HTML table."""
    show_table([{"claim": c["claim"], "verdict": c["verdict"], "evidence": c["evidence"]} for c in claims],
               ["claim", "verdict", "evidence"])


def show_overview(profile: str) -> None:
    """The intro page's overview: a thumbnail grid of the figures (each linking to its page),
    the list of pages with the profile each was executed with, and the claims table's counts
    per verdict (``fb_core.analysis.claims.all_claims``, whatever verdicts it returns)."""
    from collections import Counter

    from IPython.display import HTML, display

    from fb_core.analysis.claims import all_claims

    names = [n for n in notebook_names() if n != "intro"]
    recs = {r["page"]: r for r in page_records(names)}
    thumbs = []
    for n in names:
        for f in recs.get(n, {}).get("figures", []):
            if (build.DATA_DIR / f["png"]).exists():
                thumbs.append(f"<a href='{n}.html' title='{_html_escape(page_title(n))}'>"
                              f"<img src='data/{f['png']}' alt='{_html_escape(page_title(n))}'></a>")
    style = ("<style>.fb-thumbs{display:grid;grid-template-columns:repeat(4,1fr);gap:8px;margin:0.5em 0}"
             ".fb-thumbs img{width:100%;height:120px;object-fit:contain;border:1px solid #ddd;background:#fff}</style>")
    display(HTML(style + "<div class='fb-thumbs'>" + "".join(thumbs) + "</div>" if thumbs else
                 "<p>No figure page has been executed yet (<code>python cli.py figures</code>).</p>"))
    rows = []
    for n in names:
        r = recs.get(n)
        rows.append({"page": f"<a href='{n}.html'>{_html_escape(page_title(n))}</a>",
                     "profile": r["profile"] if r else "not executed",
                     "runs": r["runs"] if r else "", "figures": len(r["figures"]) if r else "",
                     "executed": r["executed"] if r else ""})
    import pandas as pd

    display(pd.DataFrame(rows).style.hide(axis="index").set_table_attributes("class='fb-table table'")
            .set_caption("the pages of this book and the profile each was executed with"))
    counts = Counter(c["verdict"] for c in all_claims(None, profile))
    display(pd.DataFrame([{"verdict": v, "claims": n} for v, n in counts.most_common()]).style.hide(axis="index")
            .set_table_attributes("class='fb-table table'")
            .set_caption(f"the claims page's verdicts on profile {profile}: number of claims per verdict"))
