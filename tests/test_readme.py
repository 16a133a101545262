"""The README (issue 42): a newcomer's page whose table of what reproduces is generated from the
golden file (fb_core/results/readme.py, `python cli.py readme --write | --check`) and checked
against it here; the quick start fits one screen, the timing history lives in docs/timings.md."""

import copy
import json
import re
from pathlib import Path

import pytest

import cli
from fb_core.results import readme as R
from fb_core.results.golden import GOLDEN

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
SCREEN_LINES = 30  # one screen of a terminal or an editor


def golden() -> dict:
    return json.loads(GOLDEN.read_text())


def test_the_readmes_table_equals_the_golden_files_longest_rung():
    """Fails when results/verdicts.json moved and the README was not regenerated (run
    `python cli.py readme --write`), or when someone edited the table by hand."""
    text = README.read_text()
    diff = R.differences(text, golden())
    assert diff == [], (
        "README.md's scorecard differs from results/verdicts.json: run `python cli.py readme "
        "--write`\n" + "\n".join(diff)
    )
    rung = R.longest_reading(golden())
    shown = R.table_verdicts(text)  # read as a reader reads the table, claim by claim
    assert sorted(shown) == [v["claim"] for v in rung.verdicts]
    for v in rung.verdicts:
        assert shown[v["claim"]] == v["verdict"] + (f" ({v['reason']})" if v.get("reason") else ""), v["claim"]
    assert f"The **{rung.profile}** rung" in text


def test_the_longest_rung_is_the_combined_reading_of_a_sliced_rung():
    g = golden()
    r = R.longest_reading(g)
    from fb_core.experiments.profiles import LADDER

    judged = [x.profile for x in R.rung_readings(g)]
    assert r.profile == judged[-1] and LADDER.index(r.profile) == max(LADDER.index(p) for p in judged)
    if r.profile in g.get("combined", {}):
        assert r.source == "combined" and list(r.slices) == g["combined"][r.profile]["slices"]
        assert [v["claim"] for v in r.verdicts] == sorted(v["claim"] for v in g["combined"][r.profile]["verdicts"])
    without = copy.deepcopy(g)
    without["combined"] = {}  # no combined reading: the longest unsliced rung's own bundle
    assert R.longest_reading(without).source == "extended.tar.gz"


def test_the_block_is_deterministic_and_a_function_of_the_golden_file_alone():
    g = golden()
    again = json.loads(json.dumps(g, sort_keys=False))
    for entry in again["combined"].values():
        entry["verdicts"].reverse()  # the order the file lists them in does not matter
    again = dict(reversed(list(again.items())))
    assert R.render(g) == R.render(again) == R.render(golden())
    assert "\n" + R.BEGIN not in R.render(g) and R.render(g).startswith(R.BEGIN) and R.render(g).endswith(R.END)


def test_a_moved_verdict_fails_the_check_and_write_fixes_it(tmp_path, capsys):
    g = golden()
    moved = copy.deepcopy(g)
    rung = R.longest_reading(g)
    target = moved["combined"][rung.profile] if rung.source == "combined" else moved["bundles"][rung.source]
    first = min(target["verdicts"], key=lambda v: v["claim"])
    first["verdict"], first["reason"] = "inconclusive", "intervals overlap"
    if target["verdicts"] == rung.verdicts:
        pytest.fail("the edit did not change the golden file")
    path, gold = tmp_path / "README.md", tmp_path / "verdicts.json"
    path.write_text(README.read_text())
    gold.write_text(json.dumps(moved))
    assert cli.main(["readme", "--check", "--readme", str(path), "--golden", str(gold)]) == 1
    out = capsys.readouterr().out
    assert "differs from" in out and "python cli.py readme --write" in out
    assert f"| {first['claim']} |" in out and "inconclusive (intervals overlap)" in out  # the diff names the row
    before = path.read_text()
    assert cli.main(["readme", "--write", "--readme", str(path), "--golden", str(gold)]) == 0
    after = path.read_text()
    assert after != before and R.table_verdicts(after)[first["claim"]] == "inconclusive (intervals overlap)"
    for t in (before, after):  # the rest of the README untouched
        assert (
            t[: t.index(R.BEGIN)] == before[: before.index(R.BEGIN)]
            and t[t.index(R.END) :] == before[before.index(R.END) :]
        )
    assert cli.main(["readme", "--check", "--readme", str(path), "--golden", str(gold)]) == 0
    capsys.readouterr()
    assert cli.main(["readme", "--write", "--readme", str(path), "--golden", str(gold)]) == 0
    assert "already up to date" in capsys.readouterr().out and path.read_text() == after
    assert cli.main(["readme", "--golden", str(gold)]) == 0  # printed, not written
    assert capsys.readouterr().out.strip() == R.render(moved)


@pytest.mark.parametrize(
    "case", ["no-readme", "no-markers", "two-markers", "no-golden", "not-json", "foreign", "no-rung", "bad-verdicts"]
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(case, tmp_path, capsys):
    path, gold = tmp_path / "README.md", tmp_path / "verdicts.json"
    path.write_text(README.read_text())
    gold.write_text(GOLDEN.read_text())
    if case == "no-readme":
        path.unlink()
    elif case == "no-markers":
        path.write_text("# a README\n")
    elif case == "two-markers":
        path.write_text(README.read_text() + R.BEGIN + "\n")
    elif case == "no-golden":
        gold.unlink()
    elif case == "not-json":
        gold.write_text("{not json")
    elif case == "foreign":
        gold.write_text(json.dumps([1, 2]))
    elif case == "no-rung":
        gold.write_text(json.dumps({"bundles": {}, "combined": {}}))
    elif case == "bad-verdicts":
        g = golden()
        for entry in g["combined"].values():
            entry["verdicts"] = [{"verdict": "holds"}]
        gold.write_text(json.dumps(g))
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    for flag in ("--write", "--check") + (
        (None,) if case in ("no-golden", "not-json", "foreign", "no-rung", "bad-verdicts") else ()
    ):  # printing reads no README
        code = cli.main(["readme", *([flag] if flag else []), "--readme", str(path), "--golden", str(gold)])
        out, err = capsys.readouterr()
        assert code == 2, (case, flag, out, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("cli.py: error: invalid"), (case, err)
        assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before


def _section(text: str, title: str) -> list[str]:
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("## ") and title in line)
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines))
    return lines[start:end]


def test_the_quick_start_fits_one_screen_and_names_the_two_commands_measured_on_a_named_cpu():
    text = README.read_text()
    quick = _section(text, "Quick start")
    assert len(quick) <= SCREEN_LINES and max(map(len, quick)) <= 100, (len(quick), max(map(len, quick)))
    body = "\n".join(quick)
    assert "make book" in body and "make test" in body
    measured = [line for line in quick if line.startswith("- `make ")]
    assert sorted(line.split("`")[1] for line in measured) == ["make book", "make test"]  # one line each
    assert all(re.search(r"\d+ (min|s)\b", line) for line in measured), measured
    assert "AVX-512" in body and "avx512f" in body and "no AMX" in body  # the CPU named
    assert "[docs/timings.md](docs/timings.md)" in body and (ROOT / "docs" / "timings.md").is_file()
    headings = [line for line in text.splitlines() if line.startswith("## ")]
    assert headings[:2] == ["## Quick start", "## What reproduces"]  # the findings right after the commands
    assert "docs/usage.md" in text and (ROOT / "docs" / "usage.md").is_file()


def test_the_timing_history_lives_in_docs_not_in_the_readme():
    text = README.read_text()
    assert "19 min 16 s" not in text and "19 min 16 s" in (ROOT / "docs" / "timings.md").read_text()
    assert len(text.split()) < 1800, len(text.split())  # about two minutes of reading, the table included
