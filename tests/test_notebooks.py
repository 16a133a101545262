"""Every notebook of the book executed through papermill on the reduced profile (the same code
path as `cli.py figures`), then the book built strictly (-W) and checked in a real browser at
1280 px as a reader sees it: no raw markdown table text, no absolute path of any machine, and
every interval in the figures' CSVs inside its metric's range."""

import csv
import io
import os
import re
import sys
import tempfile
from pathlib import Path

import pytest

from fb_core.analysis.intervals import out_of_range
from fb_core.booktools import browser, build
from fb_core.plots.legibility import PHONE_FIGURE_MAX_PX
from fb_core.results import verify as V

NOTEBOOKS = build.notebook_names()
FIRST_SCREEN_PX = 900  # the browser's viewport height (fb_core.booktools.browser._book_browser)
# the claims page at 1280 px before the findings-first book (73d5a2f, docs/screenshots/claims_before_desktop.jpg):
# 23,530 px high; it is to be at most a third of that
CLAIMS_BEFORE_PX = 23_530
# it carried 13 claims then: a third of that page per claim it carries (issue 38 added claims 14-16), not counting the
# folded provenance line that issue 39 put under every figure (measured in the browser, figure by figure)
CLAIMS_BEFORE_N = 13
# one worker of `make test` (pytest-xdist) runs the whole module: its fixtures train and execute once
pytestmark = pytest.mark.xdist_group("book")


@pytest.fixture(scope="module")
def reduced_store(reduced_bundle_check, tmp_path_factory):
    """The book's run store: a scratch folder of this module (FB_RUNS_DIR, which the notebooks'
    kernels inherit; never the repository's runs/, which holds anything on a developer's
    machine and nothing on a fresh clone). Issue 42: CI checks reproduction, not only training:
    results/reduced.tar.gz is imported, and its covering sample is retrained and compared bit
    for bit meanwhile (conftest's reduced_bundle_check, in worker processes beside the
    notebooks; test_the_committed_reduced_runs_the_book_reads_are_reproduced waits for it). Then
    what `cli.py figures` does runs (every other committed bundle imported, the sweep), which
    must train nothing: the figures are read from the committed reduced runs. `make book` on a
    store without the reduced runs still trains them (Profile.book_uses_bundle)."""
    from fb_core.experiments import RunStore, profile_runs
    from fb_core.results.bundle import import_bundle

    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("FB_RUNS_DIR", str(tmp_path_factory.mktemp("book-runs")))
        imported = import_bundle(reduced_bundle_check.path, RunStore(), log=lambda m: print(m, flush=True))
        assert imported.stale == [] and set(imported.imported) == {r.run_id for r in profile_runs("reduced")}
        report = build.train_runs_for_book("reduced", log=lambda m: print(m, flush=True))
        assert not report.failed and report.missing == 0, "the sweep trained runs the bundle holds"
        yield report


@pytest.fixture(scope="module")
def executed(reduced_store, tmp_path_factory):
    """Every notebook executed once (build.execute_notebooks, as `cli.py figures` runs them:
    build.default_jobs() kernels side by side, the intro after the others), each in a scratch working folder
    of its own so that a notebook writing a stray file is caught. Output into book/ (what the
    book renders). {name: (NotebookResult or the exception raised, its working folder)}."""
    cwd = {n: tmp_path_factory.mktemp(f"cwd-{n}") for n in NOTEBOOKS}
    done = build.execute_notebooks(NOTEBOOKS, "reduced", cwd_for=cwd.get, log=lambda m: print(m, flush=True))
    return {n: (done[n], cwd[n]) for n in NOTEBOOKS}


@pytest.mark.notebook
@pytest.mark.parametrize("name", build.execution_order(NOTEBOOKS))  # the intro last: it shows the others
def test_notebook_executes(name, executed):
    result, cwd = executed[name]
    if isinstance(result, BaseException):
        raise result
    assert result.output.exists()
    assert list(cwd.iterdir()) == [], f"{name} wrote files into its working folder"


def _executed_all():
    for name in build.execution_order(NOTEBOOKS):
        if not (build.BOOK_DIR / f"{name}.ipynb").exists():
            build.execute_notebook(name, "reduced")


def _machine_paths() -> list[str]:
    """Absolute paths of the machine that built the book, which no page may show."""
    from fb_core.experiments import default_runs_dir

    paths = {
        str(build.ROOT),
        sys.prefix,
        str(Path(sys.executable).parent),
        str(default_runs_dir()),
        tempfile.gettempdir() + os.sep,
    }
    home = str(Path.home())
    if home not in ("/", ""):
        paths.add(home + os.sep)
    return sorted(p for p in paths if len(p) > 1)


@pytest.mark.notebook
def test_book_builds_strictly_and_works_in_a_browser(reduced_store, tmp_path):
    if not Path(browser.CHROMIUM).exists():
        pytest.fail(
            "chromium is missing: `make test` installs it when it runs as root with apt-get; "
            "otherwise `sudo make sysdeps`"
        )
    _executed_all()
    html = build.build_book(log=lambda m: None)
    report = browser.check_book_in_browser(html, width=1280)
    pages = {r["page"] for r in report}
    assert {f"book/{n}.html" for n in NOTEBOOKS} <= pages
    machine = _machine_paths()
    problems = []  # every problem of every page, so that one run lists them all

    def check(ok, page, what):
        if not ok:
            problems.append((page, what))

    for r in report:
        p = r["page"]
        check(r["status"] == 200, p, f"status {r['status']}")
        check(r["broken_images"] == [], p, f"images that did not load: {r['broken_images']}")
        check(r["typeset"] >= r["math"], p, "math not typeset by the local MathJax")
        check(r["external_requests"] == [], p, f"requests leaving the machine: {r['external_requests']}")
        check(
            r["overflow"] == [] and not r["page_scrolls_sideways"],
            p,
            f"wider than the page at 1280 px: {r['overflow']}",
        )
        check(r["noisy"] == [], p, f"Warning/Traceback in outputs: {[n[:120] for n in r['noisy']]}")
        text = (html / p).read_text()
        check(
            not [m for m in machine if m in text], p, f"paths of the build machine: {[m for m in machine if m in text]}"
        )
        check(r["raw_markdown_tables"] == [], p, f"markdown table text not rendered: {r['raw_markdown_tables']}")
        check(r["absolute_paths"] == [], p, f"absolute paths on the page: {r['absolute_paths']}")
        check(r["outside_refs"] == [], p, f"references to places outside the repository: {r['outside_refs']}")
        check(r["file_links"] == [] and "file://" not in text, p, f"links into the file system: {r['file_links']}")
        for link in r["csv"]:  # every data link resolves and has the columns the page names
            rows = list(csv.reader(io.StringIO(link["text"]))) if link["status"] == 200 else []
            check(len(rows) >= 2 and set(link["columns"]) <= set(rows[0]), p, f"CSV {link['href']}: {link['status']}")
            if rows and {"metric", "ci_low", "ci_high"} <= set(rows[0]):
                bad = out_of_range(csv.DictReader(io.StringIO(link["text"])))
                check(bad == [], p, f"intervals outside their metric's range in {link['href']}: {bad[:3]}")
        if Path(p).stem in NOTEBOOKS:
            check(r["provenance"] == 1, p, "no provenance footer")
            if r["captions"] or r["figures"]:  # a figure page: code folded, a caption and a CSV under every figure
                check(r["code_shown"] == [], p, f"code inputs not folded: {r['code_shown']}")
                if p != "book/intro.html":  # the intro's images are thumbnails of the others
                    rows_links = [c for c in r["csv"] if c["kind"] == "rows"]
                    check(
                        r["captions"] >= r["figures"] and len(rows_links) == r["captions"],
                        p,
                        f"{r['figures']} figures, {r['captions']} captions, {len(rows_links)} data links",
                    )
                # issue 39: every figure's provenance names the rung of the runs it draws and no other, its
                # caption the same rungs, and links its provenance file
                check(
                    len(r["figure_provenance"]) == r["captions"],
                    p,
                    f"{r['captions']} captions, {len(r['figure_provenance'])} figure provenance records",
                )
                for f in r["figure_provenance"]:
                    told = f["summary"].split("; regenerate:")[0]
                    others = [x for x in build.PROFILE_NAMES if x not in f["rungs"] and re.search(rf"\b{x}\b", told)]
                    check(not others and f["link"], p, f"figure provenance naming {others or 'no file'}: {told}")
                    check(
                        not f["rungs"] or not f["caption_rungs"] or set(f["caption_rungs"]) == set(f["rungs"]),
                        p,
                        f"a caption naming {f['caption_rungs']} over a figure of the rungs {f['rungs']}",
                    )
        if p == "book/claims.html":
            from fb_core.analysis.registry import REGISTRY

            bound = CLAIMS_BEFORE_PX / 3 * len(REGISTRY) / CLAIMS_BEFORE_N
            prov = sum(f["height"] for f in r["figure_provenance"])
            check(
                r["page_height"] - prov <= bound,
                p,
                f"{r['page_height']} px high at 1280 px ({prov:,.0f} px of them the figures' provenance lines), more "
                f"than a third of the {CLAIMS_BEFORE_PX:,} px before per claim ({len(REGISTRY)} claims against "
                f"{CLAIMS_BEFORE_N}: {bound:,.0f} px)",
            )
        if p == "book/intro.html":  # findings first: the scorecard starts on the first screen (900 px high)
            check(
                r["scorecard_top"] is not None and r["scorecard_top"] < FIRST_SCREEN_PX,
                p,
                f"the scorecard starts at {r['scorecard_top']} px at 1280 px, below the first screen",
            )
    for r in browser.check_book_in_browser(html, width=390):  # a phone: no page scrolls sideways
        check(not r["page_scrolls_sideways"], r["page"], "wider than a 390 px phone screen")
        # issue 39: no table wider than the text column (one that scrolls sideways inside it), no section left empty
        check(r["wide_tables"] == [], r["page"], f"tables wider than the 390 px phone's column: {r['wide_tables']}")
        check(
            r["empty_sections"] == [], r["page"], f"sections with a heading and nothing under it: {r['empty_sections']}"
        )
        # no table squeezed into the column so that its cells break words a few letters a line (stacked instead)
        check(r["squeezed_cells"] == [], r["page"], f"table cells under 44 px wide at 390 px: {r['squeezed_cells']}")
        # a page's figure is shown at its own size (at most PHONE_FIGURE_MAX_PX) in a box that scrolls sideways, as
        # the labels' phone sizes in the page records assume (fb_core.plots.legibility)
        small = [
            f for f in r["figure_widths"] if f["natural"] and f["shown"] < min(f["natural"], PHONE_FIGURE_MAX_PX) - 2
        ]
        check(small == [], r["page"], f"figures shown below their own size on a phone: {small[:3]}")
        check(all(f["box"] <= 390 for f in r["figure_widths"]), r["page"], "a figure's box wider than the phone")
        if r["page"] in ("book/intro.html", "book/claims.html"):  # the scorecard on a phone's first screen too
            check(
                r["scorecard_top"] is not None and r["scorecard_top"] < FIRST_SCREEN_PX,
                r["page"],
                f"the scorecard starts at {r['scorecard_top']} px at 390 px, below the first screen",
            )
    from fb_core.booktools.records import page_records, phone_problems, summary_problems

    for rec in page_records():  # issue 39: labels of 9 px or more on a phone, no texts running into each other
        for what in phone_problems(rec):  # a page may not read worse than records.PHONE_PENDING measured it
            check(False, f"book/{rec['page']}.html", what)

    for rec in page_records():  # every table under a figure holds the figure's runs, points and means
        for what in summary_problems(rec):
            check(False, f"book/{rec['page']}.html", what)
    for rec in page_records():  # every figure as matplotlib drew it (fb_core.plots.legibility)
        for f in rec["figures"]:
            check(
                not f.get("legend_overlaps"),
                f"book/{rec['page']}.html",
                f"{f['png']}: a legend over the data: {f.get('legend_overlaps')}",
            )
            check(
                not f.get("low_contrast"),
                f"book/{rec['page']}.html",
                f"{f['png']}: text below WCAG AA contrast: {f.get('low_contrast')}",
            )
    for path in sorted((html / "book" / "data").glob("*.csv")):  # every figure CSV, linked or not
        with open(path, newline="") as fh:
            table = list(csv.DictReader(fh))
        if table and {"metric", "ci_low", "ci_high"} <= set(table[0]):
            bad = out_of_range(table)
            check(bad == [], path.name, f"intervals outside their metric's range: {bad[:3]}")
    assert problems == [], "\n".join(f"{p}: {w}" for p, w in problems)
    assert sum(r["images"] for r in report) >= 3
    assert sum(r["math"] for r in report) > 0
    assert sum(len(r["csv"]) for r in report) >= 10
    shots = browser.screenshots(html, tmp_path, log=lambda m: None)
    assert len(shots) == len(browser.SCREENSHOT_PAGES)
    from PIL import Image

    assert all(Image.open(p).size[0] == 1280 for p in shots)


@pytest.mark.notebook
def test_the_committed_reduced_runs_the_book_reads_are_reproduced(reduced_store, reduced_bundle_check):
    """The runs the pages above were drawn from are today's code's: the covering sample of
    results/reduced.tar.gz, retrained while the notebooks executed, equals the bundle bit for
    bit (a trainer change that moves a number without a CONFIG_VERSION bump fails here;
    tests/test_results_verify.py checks what the sample covers)."""
    check = reduced_bundle_check
    report = check.report
    by_id = {r.run_id: r for r in check.runs}
    bad = [V.outcome_line(c, by_id[c.run_id].config) for c in report.checks if c.outcome != "equal"]
    assert report.ok and not bad, (
        "results/reduced.tar.gz is not reproduced by today's code:\n"
        + "\n".join(bad)
        + "\n"
        + "\n".join(check.progress[-20:])
    )
    assert len(report.checks) == len(check.chosen)
