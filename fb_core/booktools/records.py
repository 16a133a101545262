"""Provenance: what built a page (the profile the book was built with, the rungs its figures
draw, runs and seeds, budget against the paper's, git commit, environment.lock hash, the CPU,
execution time, the results bundles its runs came from, the figures it showed), shown as the
footer every page ends with and saved as ``book/data/NAME.page.provenance.json`` for the
intro's list of pages (``page_records``). Each figure's own record, beside its CSV as
``book/data/FIGURE.provenance.json``: fb_core.booktools.origins."""

from __future__ import annotations

import html
import json
from pathlib import Path

from fb_core import validate
from fb_core.booktools import build
from fb_core.booktools.build import PROFILE_NAMES, notebook_names, page_title
from fb_core.booktools.origins import (
    bundle_order as _bundle_order,  # noqa: F401
    git_commit as _git_commit,  # noqa: F401
    lock_hash,
    tidy_records,
)

#: What the current page has shown so far (display.show_figure and the tables add to it); the
#: footer records it and starts the next page afresh.
PAGE: dict = {"figures": [], "tables": 0, "summaries": []}


def note_figure(entry: dict) -> None:
    PAGE["figures"].append(entry)


def note_summary(entry: dict) -> None:
    """A seed-summary table (display.show_summary): its grouping columns and, per group, the
    run ids and each metric's seeds and mean; ``after`` names the CSV of the figure shown last
    before it on the page (the figure the table sits under), None before any figure."""
    PAGE["summaries"].append({**entry, "after": PAGE["figures"][-1]["csv"] if PAGE["figures"] else None})


def summary_problems(record: dict, data_dir: Path | None = None) -> list[str]:
    """What is wrong with the tables under a page's figures (its provenance `record`): a table
    row whose runs are not all in the figure above it (its CSV in `data_dir`), whose runs are
    more than one training point of the figure (claims.POINT_KEY: a table that pools, say, two
    mazes into one row), or whose seeds or mean of a metric differ from the figure's rows of
    those runs. Tables shown before any figure are not a figure's table and are not checked."""
    import csv
    import math

    from fb_core.analysis.claims import POINT_KEY

    data_dir = Path(data_dir or build.DATA_DIR)
    problems = []
    for table in record.get("summaries", []):
        if not table.get("after"):
            continue
        with open(data_dir / table["after"], newline="") as fh:
            by_id = {r["run_id"]: r for r in csv.DictReader(fh) if r.get("run_id")}
        for group in table["groups"]:
            where = f"table under {table['after']}, row {group['key']}"
            runs = [by_id[i] for i in group["run_ids"] if i in by_id]
            if len(runs) < len(group["run_ids"]):
                problems.append(f"{where}: {len(group['run_ids']) - len(runs)} run(s) not in the figure's data")
            points = {tuple(r.get(c) for c in POINT_KEY if c in r) for r in runs}
            if len(points) > 1:
                problems.append(f"{where}: pools {len(points)} training points of the figure: {sorted(points)[:3]}")
            for metric, shown in group["metrics"].items():
                vals = []
                for r in runs:
                    try:
                        v = float(r.get(metric, ""))
                    except ValueError:
                        continue
                    if math.isfinite(v):
                        vals.append(v)
                mean = sum(vals) / len(vals) if vals else math.nan
                same_mean = (not vals and not math.isfinite(shown["mean"])) or math.isclose(
                    mean, shown["mean"], rel_tol=1e-9, abs_tol=1e-12
                )
                if len(vals) != shown["n"] or not same_mean:
                    problems.append(
                        f"{where}: {metric} shows {shown['n']} seeds, mean {shown['mean']:.6g}; "
                        f"the figure's runs give {len(vals)}, {mean:.6g}"
                    )
    return problems


def note_table() -> None:
    PAGE["tables"] += 1


def _e(text) -> str:
    return html.escape(str(text), quote=True)


#: The page record's file in book/data (a figure's is FIGURE.provenance.json: origins.SUFFIX).
PAGE_SUFFIX = ".page.provenance.json"


def provenance_record(
    name: str, profile: str, rows=None, *, title: str | None = None, computed: str | None = None
) -> dict:
    """What built a page: the profile the book was built with (`profile`, the notebook's
    parameter), the rungs its figures draw (each figure's own record: ``figures``), runs and
    seeds behind it (from `rows`, the tidy run rows the page read; None for a page without runs
    of the store, then `computed` says what it computes), gradient steps per run against the
    paper's, git commit, environment.lock hash, the CPU that drew it, execution time (UTC)."""
    from datetime import datetime, timezone

    from fb_core.booktools import origins
    from fb_core.train.config import make_config

    validate.choice("profile", profile, PROFILE_NAMES)
    records = tidy_records(rows) if rows is not None else []
    runs = sorted({r["run_id"] for r in records if r.get("run_id")})
    seeds = sorted({r["seed"] for r in records if r.get("seed") is not None})
    steps = sorted({int(r["steps"]) for r in records if r.get("steps") is not None})
    figures = list(PAGE["figures"])
    rungs = sorted({r for f in figures for r in f.get("rungs", [])}, key=origins.rung_order)
    from fb_core.machine import cpu_info

    return {
        "page": name,
        "title": title or name,
        "profile": profile,
        "rungs": rungs,
        "runs": len(runs),
        "seeds": seeds,
        "steps": steps,
        "computed": computed,
        "paper_steps": int(make_config("full").steps),
        "commit": _git_commit(),
        "environment_lock": lock_hash(),
        "cpu": cpu_info(),
        "executed": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "figures": figures,
        "summaries": list(PAGE["summaries"]),
        "bundles": _bundles(runs),
    }


def _bundles(run_ids) -> list[dict]:
    """Where the page's runs came from when they were imported from a results bundle: the
    bundle's file, commit, creation date, devices, the CPU its runs were trained on, how many
    of the page's runs it holds and the command that regenerates it (origins.bundle_entries)."""
    from fb_core.booktools.origins import bundle_entries, run_origins

    return bundle_entries(run_origins(run_ids))


def provenance(name: str, profile: str, rows=None, *, title: str | None = None, computed: str | None = None) -> None:
    """The provenance footer every page ends with (`provenance_record`), shown as a note and
    saved as ``book/data/NAME.page.provenance.json`` for the intro page's list of pages.
    `computed`: what a page without runs of the store computes (it replaces "no training runs")."""
    from IPython.display import HTML, display

    from fb_core.booktools import origins
    from fb_core.io import atomic_write_text
    from fb_core.machine import cpu_text

    rec = provenance_record(name, profile, rows, title=title or page_title(name), computed=computed)
    if rec["steps"]:
        budget = (
            f"{' / '.join(f'{s:,}' for s in rec['steps'])} gradient steps per run (the paper: {rec['paper_steps']:,})"
        )
        runs = f"{rec['runs']} training runs, seeds {', '.join(map(str, rec['seeds']))}"
    elif computed:
        budget = computed
        runs = "no runs of the run store: computed on this page"
    else:
        budget = "no training runs on this page"
        runs = "exact or closed-form computations only (no seeds)"
    by_rung: dict = {}
    for f in rec["figures"]:
        fig = f.get("provenance", "").removesuffix(origins.SUFFIX)
        for r in f.get("rungs") or ["computed on the page"]:
            by_rung.setdefault(r, []).append(origins.link(fig) if fig else _e(f["csv"]))
    drawn = "; ".join(f"<b>{_e(r)}</b>: {', '.join(links)}" for r, links in by_rung.items())
    items = [
        (
            "built with",
            f"<code>--profile {rec['profile']}</code>, the rung this book regenerates"
            + (" (the rung each figure draws: under it, and here)" if rec["figures"] else ""),
        )
    ]
    if drawn:  # folded: a line per rung of file links would fill a screen on the claims page
        items.append(
            (
                "rungs drawn, figure by figure",
                f"<details class='fb-drawn'><summary>{_e(', '.join(by_rung))} (the figures' files)</summary>"
                f"{drawn}</details>",
            )
        )
    items += [
        ("runs", _e(runs)),
        ("budget", _e(budget)),
        ("code", f"git commit <code>{_e(rec['commit'])}</code>"),
        ("environment", f"environment.lock sha256 <code>{rec['environment_lock']}</code>"),
        ("drawn on", _e(cpu_text(rec["cpu"]))),
        ("executed", _e(rec["executed"])),
        (
            "this page's record",
            f"<a class='fb-prov' data-kind='provenance' href='data/{_e(name)}{PAGE_SUFFIX}'>"
            f"{_e(name)}{PAGE_SUFFIX}</a>",
        ),
    ]
    lines = [origins.bundle_line(b) for b in rec["bundles"]]
    if len(lines) == 1:
        items.append(("runs from a results bundle", lines[0]))
    elif lines:  # several: their names in a line, each one's making folded under it
        names = ", ".join(f"<code>{_e(b['bundle'])}</code>" for b in rec["bundles"])
        items.append(
            (
                f"runs from {len(lines)} results bundles",
                f"<details class='fb-bundles'><summary>{names}</summary><ul>"
                + "".join(f"<li>{x}</li>" for x in lines)
                + "</ul></details>",
            )
        )
    body = "".join(f"<li><b>{k}</b>: {v}</li>" for k, v in items)
    display(
        HTML(
            f"<div class='admonition note fb-provenance'><p class='admonition-title'>Provenance</p>"
            f"<ul>{body}</ul></div>"
        )
    )
    build.DATA_DIR.mkdir(parents=True, exist_ok=True)
    atomic_write_text(build.DATA_DIR / f"{name}{PAGE_SUFFIX}", json.dumps(rec, indent=1))
    PAGE["figures"] = []
    PAGE["tables"] = 0
    PAGE["summaries"] = []


def page_records(names: list[str] | None = None) -> list[dict]:
    """The saved provenance records of the book's pages (table-of-contents order), for the pages
    executed so far."""
    out = []
    for n in names or notebook_names():
        p = build.DATA_DIR / f"{n}{PAGE_SUFFIX}"
        if p.exists():
            out.append(json.loads(p.read_text()))
    return out


#: Figures allowed to read worse on a phone than legibility asks (issue 39): per page, (figures whose smallest label
#: is below legibility.PHONE_MIN_LABEL_PX, 9 px, as shown on a 390 px phone; figures with texts that run into each
#: other, legibility.text_overlaps). None: measured on 2026-12-25 on every page executed on a store with every
#: committed bundle (45 figures: 0 and 0; they were 32 and 11 in the 358 px column before a page's figure was shown
#: at its own size in a box that scrolls sideways, _static/fb.css, and before the operating characteristic's panel
#: titles took two lines) and on the reduced book the tests build (0 and 0). ``phone_problems`` fails a page that
#: gets worse than this; a page that needs an exception is listed here with its reason.
PHONE_PENDING: dict[str, tuple[int, int]] = {}


def phone_counts(record: dict) -> tuple[int, int]:
    """(figures whose smallest label is under 9 px on a phone, figures with texts that overlap) of a page record."""
    from fb_core.plots.legibility import PHONE_MIN_LABEL_PX

    figs = record.get("figures", [])
    small = sum(
        1
        for f in figs
        if (f.get("phone") or {}).get("label_px_phone") is not None
        and f["phone"]["label_px_phone"] < PHONE_MIN_LABEL_PX
    )
    return small, sum(1 for f in figs if f.get("text_overlaps"))


def phone_problems(record: dict) -> list[str]:
    """A page's figures that read worse on a phone than PHONE_PENDING allows it (none listed: 0, 0)."""
    small, overlap = phone_counts(record)
    allowed = PHONE_PENDING.get(record.get("page"), (0, 0))
    out = []
    if small > allowed[0]:
        low = [
            f"{f['png']} {f['phone']['label_px_phone']:.1f} px"
            for f in record.get("figures", [])
            if (f.get("phone") or {}).get("label_px_phone") is not None and f["phone"]["label_px_phone"] < 9
        ]
        out.append(f"{small} figures with labels under 9 px on a 390 px phone (at most {allowed[0]}): {low}")
    if overlap > allowed[1]:
        out.append(
            f"{overlap} figures with texts running into each other (at most {allowed[1]}): "
            f"{[(f['png'], f['text_overlaps'][:2]) for f in record.get('figures', []) if f.get('text_overlaps')]}"
        )
    return out
