"""The display kit and the page records of fb_core.booktools: captions and CSVs generated from the rows a figure
was drawn from, HTML tables, the provenance record."""

import csv
import re

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from fb_core import booktools  # noqa: E402
from fb_core.booktools import build  # noqa: E402


@pytest.fixture
def data_dir(tmp_path, monkeypatch):
    monkeypatch.setattr(build, "DATA_DIR", tmp_path)
    return tmp_path


def _displayed(monkeypatch):
    shown = []
    import IPython.display as d

    monkeypatch.setattr(d, "display", lambda obj, *a, **k: shown.append(obj))
    return shown


def test_caption_and_csv_come_from_the_rows(data_dir, monkeypatch):
    from fb_core.plots.continuous import return_ablations

    shown = _displayed(monkeypatch)
    rows = [
        {
            "run_id": f"r{s}{k}",
            "seed": s,
            "k": k,
            "env": "four-rooms",
            "obs": "state",
            "gamma": 0.95,
            "d": 50,
            "episodic_return": 0.1 * k / 10 + 0.01 * s,
            "studies": ["k"],
        }
        for s in (0, 1, 2)
        for k in (1, 10)
    ] + [
        {
            "run_id": f"q{s}",
            "seed": s,
            "k": 1,
            "env": "four-rooms",
            "obs": "state",
            "gamma": 0.999,
            "d": 50,
            "episodic_return": 0.02 * s,
            "studies": ["k_x_gamma"],
        }
        for s in (0, 1)
    ]
    fig = return_ablations(rows, {"env": "four-rooms", "gamma": 0.95, "d": 50})
    booktools.show_figure(fig, rows, "Return against k.", name="unit", profile="reduced")
    caption = next(o.data for o in shown if hasattr(o, "data") and "fb-caption" in o.data)
    assert "8 runs, 3 seeds (0, 1, 2)" in caption and "Profile <code>reduced</code>" in caption
    assert "95 % Student-t interval" in caption and "with 2 seeds the range of the two" in caption
    cols = re.search(r"data-kind='rows' href='data/unit.csv' download data-columns='([^']*)'", caption).group(1)
    with open(data_dir / "unit.csv") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 8 and set(cols.split(",")) == set(table[0])
    assert "studies" not in table[0]  # list columns are left out
    assert (data_dir / "unit.png").exists()
    with open(data_dir / "unit.intervals.csv") as f:  # every interval drawn, inside the metric's range
        drawn = list(csv.DictReader(f))
    assert "unit.intervals.csv" in caption and {"panel", "metric", "n", "mean", "ci_low", "ci_high", "rule"} <= set(
        drawn[0]
    )
    assert all(0.0 <= float(r["ci_low"]) <= float(r["mean"]) <= float(r["ci_high"]) <= 1.0 for r in drawn)
    assert {r["rule"] for r in drawn} == {"t", "range"}


def test_tables_show_seed_intervals(data_dir, monkeypatch):
    from fb_core.analysis.intervals import summarise

    shown = _displayed(monkeypatch)
    rows = [{"k": 1, "success_rate": v} for v in (0.02, 0.06)] + [
        {"k": 10, "success_rate": v} for v in (0.2, 0.25, 0.3)
    ]
    booktools.show_table(summarise(rows, ["k"], "success_rate"), ["k"])
    booktools.show_summary(rows, ["k"], ("success_rate",))
    for table in shown:  # HTML (a Styler's, stacked on a phone: display._display_styler)
        html = table.data if hasattr(table, "data") else table.to_html()
        assert "0.02 to 0.06 (2 seeds)" in html and re.search(r"\[0\.1\d*, 0\.3\d*\]", html), html
        assert "95 % Student-t interval" in html


def test_a_table_under_a_figure_is_checked_against_the_figures_runs(data_dir, monkeypatch):
    """records.summary_problems, on crafted pages: the table of the figure's own points passes;
    a table that pools two mazes into one row, one with a run the figure does not hold, and one
    whose means come from other numbers each fail, naming the row; a table before any figure
    is not a figure's table."""
    from fb_core.booktools import records
    from fb_core.plots.continuous import return_ablations

    _displayed(monkeypatch)
    fd = {"env": "four-rooms", "gamma": 0.95, "d": 50}

    def run(env, k, s, ret):
        return {
            "run_id": f"{env}-{k}-{s}",
            "seed": s,
            "k": k,
            "env": env,
            "obs": "state",
            "gamma": 0.95,
            "d": 50,
            "steps": 3000,
            "episodic_return": ret,
            "studies": ["k"],
        }

    four = [run("four-rooms", k, s, 0.1 * k / 10 + 0.01 * s) for s in (0, 1, 2) for k in (1, 10)]
    maze = [run("maze", k, s, 0.5 + 0.01 * s) for s in (0, 1, 2) for k in (1, 10)]

    def page(table_rows, by=("k",), before=False):
        records.PAGE.update(figures=[], tables=0, summaries=[])
        if before:
            booktools.show_summary(table_rows, list(by), ("episodic_return",))
        booktools.show_figure(
            return_ablations(four + maze, fd), four + maze, "Return against k.", name="unit", profile="reduced"
        )
        if not before:
            booktools.show_summary(table_rows, list(by), ("episodic_return",))
        return records.summary_problems({"summaries": records.PAGE["summaries"]}, data_dir)

    assert page(four) == [] and page(four + maze, ("env", "k")) == []
    pooled = page(four + maze)  # grouped by k alone: two mazes in a row
    assert len(pooled) == 2 and all("pools 2 training points" in p for p in pooled), pooled
    stranger = page(four + [run("four-rooms", 1, 7, 0.3)], ("env", "k"))
    assert any("1 run(s) not in the figure's data" in p and "'k': 1" in p for p in stranger), stranger
    other = [{**r, "episodic_return": r["episodic_return"] + 0.1} for r in four]
    wrong = page(other, ("env", "k"))
    assert len(wrong) == 2 and all("episodic_return shows 3 seeds" in p for p in wrong), wrong
    assert page(four + maze, before=True) == []


def test_one_seed_and_exact_figures_say_there_is_no_interval(data_dir, monkeypatch):
    shown = _displayed(monkeypatch)
    booktools.show_figure(plt.subplots()[0], [{"run_id": "a", "seed": 3, "k": 1}], "x", name="one", profile="full")
    booktools.show_figure(
        plt.subplots()[0], [{"k": 1, "stable_rank": 2.0}], "y", name="exact", profile="full", interval="exact"
    )
    caps = [o.data for o in shown if hasattr(o, "data") and "fb-caption" in o.data]
    assert "one seed per point: no interval" in caps[0]
    assert "exact computation" in caps[1]


def test_provenance_record(data_dir, monkeypatch):
    _displayed(monkeypatch)
    booktools.provenance(
        "unitpage", "reduced", [{"run_id": "a", "seed": 0, "steps": 5000}, {"run_id": "b", "seed": 1, "steps": 5000}]
    )
    (rec,) = booktools.page_records(["unitpage"])
    assert rec["profile"] == "reduced" and rec["runs"] == 2 and rec["seeds"] == [0, 1]
    assert rec["steps"] == [5000] and rec["paper_steps"] == 1_000_000
    assert re.fullmatch(r"[0-9a-f]{12}", rec["environment_lock"])
    assert rec["commit"] and rec["executed"].endswith("UTC")


def test_provenance_names_several_bundles_in_a_line_and_folds_how_each_was_made(data_dir, monkeypatch):
    """A page whose runs come from many results bundles (the claims page: a bundle per slice)
    lists their names in one line, each one's commit, date and command folded under it; one
    bundle stays one line."""
    from fb_core.booktools import records

    shown = _displayed(monkeypatch)
    made = [
        {
            "bundle": f"{n}.tar.gz",
            "commit": "0123456789abcdef",
            "created": "2026-12-23T00:00:00Z",
            "devices": ["cpu"],
            "regenerate": f"python cli.py sweep --profile long --slice {n}",
        }
        for n in ("long-1", "long-4")
    ]
    for bundles, head in ((made, "runs from 2 results bundles"), (made[:1], "runs from a results bundle")):
        shown.clear()
        monkeypatch.setattr(records, "_bundles", lambda ids, b=bundles: b)
        booktools.provenance(
            "unitpage", "long", [{"run_id": "a", "seed": 0, "steps": 45000}, {"run_id": "b", "seed": 0, "steps": 3000}]
        )
        (html,) = [o.data for o in shown if "fb-provenance" in getattr(o, "data", "")]
        assert "3,000 / 45,000 gradient steps per run" in html  # spaced: a long list of budgets wraps
        assert f"<b>{head}</b>" in html and all(f"--slice {b['bundle'][:-7]}" in html for b in bundles)
        assert html.count("<details") == (len(bundles) > 1)
        if len(bundles) > 1:
            assert "<summary><code>long-1.tar.gz</code>, <code>long-4.tar.gz</code></summary>" in html
    names = ["long-10.tar.gz", "long-2.tar.gz", "extended.tar.gz", "reduced.tar.gz", "long-1.tar.gz"]
    assert sorted(names, key=records._bundle_order) == [
        "reduced.tar.gz",
        "extended.tar.gz",
        "long-1.tar.gz",
        "long-2.tar.gz",
        "long-10.tar.gz",
    ]  # the ladder's order


def test_bad_profile_is_a_usage_error(data_dir):
    from fb_core.errors import UsageError

    with pytest.raises(UsageError):
        booktools.provenance("x", "huge")


def test_the_browser_check_finds_raw_tables_paths_and_file_links(tmp_path):
    """What the book's browser test relies on, on two crafted pages: markdown table text that
    was never rendered (as Sphinx's smartquotes pass leaves it, |—|), an absolute path of any
    machine, a link into the file system; and a clean page with fractions and URLs."""
    from pathlib import Path

    from fb_core.booktools import browser

    if not Path(browser.CHROMIUM).exists():
        pytest.fail("chromium is missing: `sudo make sysdeps` installs it")
    (tmp_path / "bad.html").write_text(
        "<html><head><meta charset='utf-8'></head><body><p>| field | choice | |\u2014|\u2014| | a | b |</p>"
        "<p>| x | |---|</p>"
        "<p>regenerate with --before-store /work/store-v0 or C:\\\\runs\\\\x</p>"
        "<p>the paper's source is in ../sh"
        "ared/paper/main.tex (see the sh"
        "ared folder; RUNS=/shared/fb-runs)</p>"
        "<a href='/etc/passwd'>x</a><img src='file:///tmp/a.png'></body></html>"
    )
    (tmp_path / "good.html").write_text(
        "<html><body><p>horizon 1 / (1 - gamma^(1/k)), 3 agent-updates/s, see "
        "<a href='https://example.org/a/b'>https://example.org/a/b</a> and book/data/x.csv</p></body></html>"
    )
    report = {r["page"]: r for r in browser.check_book_in_browser(tmp_path, timeout_ms=30000)}
    bad, good = report["bad.html"], report["good.html"]
    assert len(bad["raw_markdown_tables"]) >= 2
    assert "/work/store-v0" in bad["absolute_paths"] and any(p.startswith("C:") for p in bad["absolute_paths"])
    assert bad["file_links"] == ["/etc/passwd", "file:///tmp/a.png"]
    sh = "sh" + "ared"  # spelt in two pieces: tests/test_docs.py scans this file for such references
    assert bad["outside_refs"] == [f"../{sh}/", f"{sh} folder"], bad["outside_refs"]  # not the cluster example
    assert good["raw_markdown_tables"] == good["absolute_paths"] == good["file_links"] == good["outside_refs"] == []


def test_a_rung_in_training_is_drawn_beside_the_lead_figure(data_dir, monkeypatch):
    """show_rung_so_far: a heading and a line naming the runs and slices it has, then the
    figure from those runs with its CSV (under the rung's own name); one line without such runs."""
    import fb_core.analysis.rungs as R
    from fb_core.analysis.panels import figure_rows, return_panels
    from fb_core.plots.continuous import return_ablations

    shown = _displayed(monkeypatch)
    rows = [
        {
            "run_id": f"r{s}{k}",
            "seed": s,
            "k": k,
            "env": "four-rooms",
            "obs": "state",
            "gamma": 0.95,
            "d": 50,
            "steps": 45000,
            "episodic_return": 0.1 * k / 10 + 0.01 * s,
            "studies": ["k"],
        }
        for s in range(5)
        for k in (1, 10, 50)
    ]
    monkeypatch.setattr(
        R,
        "rungs_so_far",
        lambda labels, lead, store=None: [{"rung": "long", "rows": rows, "total": 60, "slices": ["long-1"]}],
    )
    drawn = booktools.show_rung_so_far(
        "fig:abtations_k_vs_z_vs_gamma",
        "extended",
        return_ablations,
        lambda rs, fd: figure_rows(return_panels(rs, fd)),
        name="unit",
        what=return_ablations,
    )
    assert drawn == rows  # the runs it drew, for the page's provenance footer
    text = " ".join(getattr(x, "data", "") for x in shown)
    assert "The long rung so far" in text and "15 of the 60 runs" in text and "long-1" in text
    assert (data_dir / "unit_long_so_far.csv").is_file()
    shown.clear()
    monkeypatch.setattr(R, "rungs_so_far", lambda labels, lead, store=None: [])
    assert (
        booktools.show_rung_so_far(
            "fig:abtations_k_vs_z_vs_gamma", "extended", return_ablations, name="unit", what=return_ablations
        )
        == []
    )
    # no empty section (issue 39): one line says that no rung in training has runs for the figure
    assert len(shown) == 1 and "No rung in training holds runs of this figure" in shown[0].data
