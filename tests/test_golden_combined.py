"""Issue 38, item 6: the golden file pins each sliced rung's verdicts read across its committed
slices together (``combined``), and ``golden_differences`` compares them like a bundle's, so
that ``claims --check-golden`` fails when one moves. Two long slices keep it quick: long-1 and
the small long-6, whose claim 11 (k = 50 at gamma 0.95 in long-1 against k = 10 at gamma 0.99
in long-6) only the two together decide; the golden file is a temporary one."""

import copy
import json

import pytest

from fb_core.results import golden as G
from fb_core.analysis.registry import CONTINUOUS_CLAIMS

BUNDLES = [G.BUNDLE_DIR / "long-1.tar.gz", G.BUNDLE_DIR / "long-6.tar.gz"]


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    path = tmp_path_factory.mktemp("golden") / "verdicts.json"
    rec = G.write_golden(path, bundles=BUNDLES)
    return path, rec


def test_the_record_holds_the_long_rung_across_its_slices(written):
    path, rec = written
    on_disk = json.loads(path.read_text())
    assert on_disk == json.loads(json.dumps(rec))
    assert set(rec["bundles"]) == {"long-1.tar.gz", "long-6.tar.gz"}
    c = rec["combined"]["long"]
    assert c["slices"] == ["long-1", "long-6"]
    assert set(c["bundles_sha256"]) == {"long-1.tar.gz", "long-6.tar.gz"}
    assert c["bundles_sha256"]["long-6.tar.gz"] == rec["bundles"]["long-6.tar.gz"]["sha256"]
    assert [v["claim"] for v in c["verdicts"]] == list(CONTINUOUS_CLAIMS)
    by = {v["claim"]: v for v in c["verdicts"]}
    for name in c["bundles_sha256"]:  # what a slice alone can judge, the two together judge too
        for w in rec["bundles"][name]["verdicts"]:
            if w["verdict"] != "not testable":
                assert by[w["claim"]]["verdict"] != "not testable", (name, w["claim"])
    alone = {n: {v["claim"]: v["verdict"] for v in rec["bundles"][n]["verdicts"]} for n in c["bundles_sha256"]}
    assert by[11]["verdict"] != "not testable" and {a[11] for a in alone.values()} == {"not testable"}


def test_writing_then_checking_gives_no_differences(written):
    path, _ = written
    assert G.golden_differences(path, bundles=BUNDLES) == []


def test_a_moved_combined_verdict_reason_or_number_is_reported(written, tmp_path, monkeypatch):
    path, rec = written
    monkeypatch.setattr(G, "golden_record", lambda bundles=None: copy.deepcopy(rec))  # today's record, once
    old = json.loads(path.read_text())
    verdicts = old["combined"]["long"]["verdicts"]
    first = verdicts[0]
    first["verdict"] = "holds" if first["verdict"] != "holds" else "does not hold"
    numbered = next(v for v in verdicts[1:] if v["parts"] and isinstance(v["parts"][0].get("diff"), float))
    numbered["parts"][0]["diff"] += 0.01
    edited = tmp_path / "verdicts.json"
    edited.write_text(json.dumps(old))
    diffs = G.golden_differences(edited, bundles=BUNDLES)
    assert any(d.startswith(f"combined long claim {first['claim']}: (") for d in diffs), diffs
    assert f"combined long claim {numbered['claim']}: deciding numbers changed" in diffs
    assert len(diffs) == 2 and not any(d.startswith("long-") for d in diffs)  # the per-bundle readings agree

    old = json.loads(path.read_text())  # a reason moved
    old["combined"]["long"]["verdicts"][1]["reason"] = "too few seeds"
    edited.write_text(json.dumps(old))
    assert G.golden_differences(edited, bundles=BUNDLES) == [
        f"combined long claim {old['combined']['long']['verdicts'][1]['claim']}: "
        f"{(rec['combined']['long']['verdicts'][1]['verdict'], 'too few seeds')} -> "
        f"{(rec['combined']['long']['verdicts'][1]['verdict'], rec['combined']['long']['verdicts'][1]['reason'])}"
    ]

    old = json.loads(path.read_text())  # a golden file from before the combined entry: it is missing
    del old["combined"]
    edited.write_text(json.dumps(old))
    assert G.golden_differences(edited, bundles=BUNDLES) == ["combined long: added"]

    old = json.loads(path.read_text())  # a slice bundle changed under the combined reading
    old["combined"]["long"]["bundles_sha256"]["long-9.tar.gz"] = "0" * 16
    edited.write_text(json.dumps(old))
    assert G.golden_differences(edited, bundles=BUNDLES) == ["combined long: bundles changed (long-9.tar.gz)"]


def test_check_golden_exits_non_zero_when_a_combined_verdict_moved(written, tmp_path, monkeypatch, capsys):
    import cli

    path, rec = written
    old = json.loads(path.read_text())
    old["combined"]["long"]["verdicts"][0]["budget"] = "another budget"
    edited = tmp_path / "verdicts.json"
    edited.write_text(json.dumps(old))
    monkeypatch.setattr(G, "GOLDEN", edited)
    monkeypatch.setattr(G, "golden_record", lambda bundles=None: copy.deepcopy(rec))
    real = G.golden_differences
    monkeypatch.setattr(G, "golden_differences", lambda path=edited, bundles=None: real(path, BUNDLES))
    assert cli.main(["claims", "--check-golden"]) == 1
    out = capsys.readouterr().out
    assert f"combined long claim {old['combined']['long']['verdicts'][0]['claim']}: deciding numbers changed" in out


def test_only_slices_of_a_sliced_rung_are_combined():
    pieces = G.sliced_bundles(
        [G.BUNDLE_DIR / "long-9.tar.gz", G.BUNDLE_DIR / "reduced.tar.gz", G.BUNDLE_DIR / "long-6.tar.gz"]
    )
    assert list(pieces) == ["long"] and [s for s, _ in pieces["long"]] == ["long-6", "long-9"]  # the profile's order
