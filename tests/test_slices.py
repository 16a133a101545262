"""Slices of a long rung (fb_core.experiments.slices) and the ladder the intro page shows
(fb_core.analysis.rungs): every run of the long rung is in exactly one slice, each slice fits
about 2 hours at the measured rate, `--slice` selects a slice's runs in status, sweep and
results export (and names the valid slices on bad input), a slice's bundle imports with the
rung's other bundles, and the budget lines give lr x updates against the paper's."""

from __future__ import annotations

import json
from pathlib import Path
from dataclasses import replace

import pytest

import cli
from fb_core.experiments import SYNTHETIC_BACKEND, InlineExecutor, RunStore, sweep
from fb_core.experiments import slices as S
from fb_core.experiments.figures import profile_runs
from fb_core.experiments.profiles import LONG, Slice
from fb_core.results.bundle import export_bundle, import_shipped, read_bundle
from fb_core.analysis.registry import CONTINUOUS_CLAIMS


def test_every_run_of_the_long_rung_is_in_exactly_one_slice():
    assert S.check_slices(LONG) == []
    runs = profile_runs(LONG)
    names = [S.slice_of(LONG, r) for r in runs]
    assert None not in names and set(names) == set(S.slice_names(LONG))
    assert sum(len(S.slice_runs(LONG, n)) for n in S.slice_names(LONG)) == len(runs)


def test_each_slice_fits_about_two_hours_at_the_measured_rate(tmp_path):
    rate = LONG.throughput("cpu")
    rows = S.slice_status(LONG, RunStore(tmp_path / "r"), rate)
    assert rows and all(r["hours"] is not None and r["hours"] <= 2.25 for r in rows), rows
    # the cost is the critical path over the rate's workers, never below perfect balance
    for r, sl in zip(rows, LONG.slices):
        own = sl.throughput or rate
        assert r["hours"] >= r["agent_updates"] / own.agent_updates_per_s / 3600 * (1 - 1e-9), r
    assert all(r["done"] == 0 for r in rows)  # an empty store
    assert [r["committed"] for r in rows] == [S.bundle_path(r["slice"]).is_file() for r in rows]


def test_a_crafted_profile_with_a_run_in_no_slice_is_reported():
    bad = replace(LONG, slices=(Slice("only-maze", {"env": ("large-maze",)}, "test"),))
    problems = S.check_slices(bad)
    assert any("no slice" in p for p in problems), problems


@pytest.mark.parametrize(
    "argv",
    [
        ["status", "--profile", "long", "--slice", "long-99"],
        ["sweep", "--profile", "long", "--slice", "nope"],
        ["status", "--profile", "extended", "--slice", "long-1"],
    ],
)
def test_a_bad_slice_is_one_line_naming_the_valid_ones_exit_2(argv, tmp_path, capsys):
    runs = tmp_path / "runs"
    assert cli.main(argv + ["--runs-dir", str(runs)]) == 2
    err = capsys.readouterr().err
    assert "invalid slice" in err and ("long-1" in err or "has no slices" in err) and len(err.strip().splitlines()) == 1
    assert not runs.exists()


def test_status_lists_the_slices_with_their_cost(tmp_path, capsys):
    assert cli.main(["status", "--profile", "long", "--runs-dir", str(tmp_path / "r")]) == 0
    out = capsys.readouterr().out
    for name in S.slice_names(LONG):
        assert f"  {name} " in out
    assert "measured:" in out
    assert (
        cli.main(["status", "--profile", "long", "--slice", "long-5", "--json", "--runs-dir", str(tmp_path / "r")]) == 0
    )
    js = json.loads(capsys.readouterr().out)
    assert js["slice"] == "long-5" and {r["d"] for r in js["runs"]} == {32, 64}
    assert len(js["runs"]) == len(S.slice_runs(LONG, "long-5"))
    assert [s["slice"] for s in js["slices"]] == S.slice_names(LONG)


def _sliced_tiny():
    from tests.test_bundle import tiny_profile

    return replace(
        tiny_profile(),
        slices=(Slice("tiny-1", {"gamma": (0.95,)}, "gamma 0.95"), Slice("tiny-2", {"gamma": (0.999,)}, "gamma 0.999")),
    )


def test_a_slice_sweeps_exports_and_imports_on_its_own(tmp_path, monkeypatch):
    prof = _sliced_tiny()
    store = RunStore(tmp_path / "src", backend=SYNTHETIC_BACKEND)
    rep = sweep(prof, None, store, InlineExecutor(), progress=False, log=lambda m: None, slice_name="tiny-1")
    one = {r.run_id for r in S.select(prof, profile_runs(prof, backend=SYNTHETIC_BACKEND), "tiny-1")}
    assert rep.missing == len(one) and set(store.complete_ids()) == one
    with pytest.raises(Exception, match="slice 'tiny-2'.*not complete"):
        export_bundle(prof, store, tmp_path / "x.tar.gz", slice_name="tiny-2")
    path = tmp_path / "results" / "tiny-1.tar.gz"
    export_bundle(prof, store, path, slice_name="tiny-1")
    manifest, _ = read_bundle(path)
    assert manifest["slice"] == "tiny-1" and set(manifest["runs"]) == one and "--slice tiny-1" in manifest["regenerate"]
    # the shipped bundles of a sliced profile are its committed slices
    import fb_core.experiments.profiles as P
    import fb_core.results.bundle as B

    monkeypatch.setitem(P.PROFILES, "tiny", prof)
    monkeypatch.setattr(B, "SHIPPED_DIR", tmp_path / "results")
    assert S.shipped_bundles("tiny", tmp_path / "results") == [path]
    dst = RunStore(tmp_path / "dst", backend=SYNTHETIC_BACKEND)
    out = import_shipped("tiny", dst)
    assert set(out.imported) == one and set(dst.complete_ids()) == one


def test_budget_lines_give_lr_times_updates_against_the_papers():
    from fb_core.analysis.rungs import ladder_rows, paper_budget, rung_text, step_budget

    paper = paper_budget()
    assert (
        paper["updates"] == 1_000_000 and paper["lr_f"] == pytest.approx(1e-5) and paper["lr_b"] == pytest.approx(1e-6)
    )
    ext = step_budget("extended")
    assert ext["updates"] == 15_000 and ext["percent"] == pytest.approx(1.5)
    assert ext["lr_f"] == pytest.approx((4.5, 10.0)) and ext["lr_b"] == pytest.approx((4.5, 1.0))
    text = rung_text("extended")
    assert "1.5 % of the paper's updates" in text and "F 4.5 (paper 10)" in text and "B 4.5 (paper 1)" in text
    rows = {r["rung"]: r for r in ladder_rows(RunStore("/nonexistent-store"))}
    assert list(rows) == ["reduced", "extended", "long", "full"]
    assert rows["long"]["bundles"] == S.slice_names(LONG) and rows["full"]["budget"].startswith("100 %")
    # a sliced rung costs the sum of its slices, each at its own rate on its critical path
    hours = sum(r["hours"] for r in S.slice_status(LONG, RunStore("/nonexistent-store"), LONG.throughput("cpu")))
    assert rows["long"]["cpu_hours"] == pytest.approx(hours)
    from fb_core.experiments import get_profile

    ext_rate = get_profile("extended").throughput("cpu").agent_updates_per_s
    assert rows["extended"]["cpu_hours"] >= rows["extended"]["agent_updates"] / ext_rate / 3600 * (1 - 1e-9)


def test_a_page_leads_with_a_sliced_rung_once_its_figures_runs_are_in(tmp_path, monkeypatch):
    """A page leads with the long rung once every run of its figures is in the store (the
    coverage figure's runs are exactly one slice, long-8), whatever the rung's other slices;
    never with some of its figure's runs missing."""
    from fb_core.analysis import rungs

    cov = {r.run_id for r in profile_runs(LONG, ["fig:coverage"])}
    every = {r.run_id for r in profile_runs(LONG)}
    assert cov and cov < every and cov == {r.run_id for r in S.slice_runs(LONG, "long-8")}
    import fb_core.analysis.tables as T

    # every coverage run in, the other slices missing: the coverage page leads with long
    monkeypatch.setattr(T, "missing_runs", lambda store, rung, labels=None: [] if labels else sorted(every - cov))
    assert rungs.complete_for("long", ["fig:coverage"])
    # one coverage run missing: not
    one = sorted(cov)[:1]
    monkeypatch.setattr(T, "missing_runs", lambda store, rung, labels=None: one)
    assert not rungs.complete_for("long", ["fig:coverage"])


def test_every_committed_slice_bundle_holds_exactly_its_slice(tmp_path):
    """results/SLICE.tar.gz of a long rung: its manifest names the slice, its runs are the
    slice's runs under today's code (none stale)."""
    from fb_core.results.bundle import import_bundle

    for name in S.slice_names(LONG):
        path = S.bundle_path(name)
        if not path.is_file():
            continue
        manifest, _ = read_bundle(path)
        assert manifest["profile"] == "long" and manifest["slice"] == name
        rep = import_bundle(path, RunStore(tmp_path / name))
        assert rep.stale == [], rep.stale[:3]
        assert set(rep.imported) == {r.run_id for r in S.slice_runs(LONG, name)}


def _synthetic_long(root, names):
    """A store holding the long rung's slices `names`, trained by the synthetic stand-in."""
    prof = replace(LONG, overrides={"steps": LONG.overrides["steps"], "eval_every": 5000, "checkpoint_every": 45000})
    store = RunStore(root, backend=SYNTHETIC_BACKEND)
    for name in names:
        sweep(prof, None, store, InlineExecutor(), progress=False, log=lambda m: None, slice_name=name)
    return prof, store


def test_a_slice_is_judged_on_its_own_runs(tmp_path):
    """`claims --profile long --slice S`'s reading: the parts whose groups the slice holds are
    decided on its runs alone, the others are not testable; the whole rung's verdicts still wait
    for every slice ("not yet reproduced"). On the long-1 slice, synthetic runs."""
    from fb_core.analysis.claims import continuous_claims, slice_claims

    name = "long-1"
    prof, store = _synthetic_long(tmp_path / "runs", [name])
    by = {v.claim: v for v in slice_claims(store, prof, name)}
    assert set(by) == set(CONTINUOUS_CLAIMS)
    held = {n for n, v in by.items() if v.verdict not in ("not testable", "not yet reproduced")}
    assert held, by  # the slice decides something or is inconclusive on some claim
    for n, v in by.items():  # a claim is judged only where the slice holds runs of it
        assert v.verdict != "not yet reproduced", (n, v)
        if n in held:
            assert any(n in r.claims for r in S.slice_runs(LONG, name)), n
    whole = {v.claim: v.verdict for v in continuous_claims(store, prof)}
    assert set(whole.values()) <= {"not yet reproduced", "not testable"}, whole


def test_claims_slice_prints_a_partial_reading(tmp_path, capsys):
    """The CLI's slice reading on an empty store: it says what it is and that none of the
    slice's runs are in, and judges nothing."""
    assert cli.main(["claims", "--profile", "long", "--slice", "long-1", "--runs-dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("slice long-1 of long, judged on its own runs (0 of 15 complete") and "partial reading" in out
    assert "claim  4: not testable" in out and "holds" not in out


@pytest.mark.parametrize(
    "argv",
    [
        ["claims", "--profile", "long", "--slice", "long-99"],
        ["claims", "--profile", "extended", "--slice", "long-1"],
        ["claims", "--results", "x.csv", "--slice", "long-1"],
    ],
)
def test_claims_slice_bad_input_exits_2(argv, tmp_path, capsys):
    assert cli.main(argv + (["--runs-dir", str(tmp_path)] if "--results" not in argv else [])) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "slice" in err, err


def test_the_claims_page_shows_each_complete_slice_of_a_rung_in_training(tmp_path, monkeypatch):
    import fb_core.experiments.profiles as P
    from fb_core.analysis.claims_report import rung_so_far, rung_so_far_rows, slice_readings
    from fb_core.booktools.claims_html import scorecard_html
    from fb_core.analysis.scorecard import scorecard
    from fb_core.experiments.profiles import LONG_STEPS

    committed = ["long-1", "long-6"]  # claim 11's pair lies across the two
    prof, store = _synthetic_long(tmp_path / "runs", committed)
    monkeypatch.setitem(P.PROFILES, "long", prof)  # the rung's synthetic run ids
    empty = RunStore(tmp_path / "empty", backend=SYNTHETIC_BACKEND)
    assert slice_readings(empty) == {} and scorecard({}, {})["columns"] == []
    readings = slice_readings(store)
    assert list(readings) == committed
    card = scorecard({}, readings)
    assert card["columns"] == committed  # each committed slice as a column
    page = scorecard_html(card)
    assert all(f"<th>{n}" in page for n in committed) and f"{LONG_STEPS:,} updates" in page
    # the rung so far: its committed slices judged together, one column
    so_far = rung_so_far(store)
    label = f"long ({len(committed)} of {len(S.slice_names(LONG))} slices)"
    assert list(so_far) == [label]
    together = {v.claim: v for v in so_far[label]}
    for n in committed:  # every claim a slice decides alone is judged on the union too, with at least its parts
        for v in readings[n]:
            if v.verdict != "not testable":
                assert len(together[v.claim].parts) >= len(v.parts), (n, v.claim)
    assert together[11].parts and all(
        v.verdict == "not testable" for v in (readings["long-1"][7], readings["long-6"][7])
    )
    # the runs behind that column, for the page's provenance footer: every run of the committed slices, no other
    ids = {r.run_id for n in committed for r in S.slice_runs(prof, n, store.backend)}
    assert {r["run_id"] for r in rung_so_far_rows(store)} == ids and rung_so_far_rows(empty) == []


def test_no_long_run_has_d_above_its_width_and_status_says_so(capsys):
    """Claim 7's points are uncapped: rank(F B^T) <= min(d, hidden), so the long rung trains no d
    above its width (64); the paper's own grid (full: d 400 at width 256) is reported as capped."""
    import cli
    from fb_core.experiments.figures import profile_runs, width_check

    assert width_check(profile_runs("long"))["above"] == []
    assert width_check(profile_runs("long"))["largest"] == (64, 64)
    full = width_check(profile_runs("full"))["above"]
    assert full and {(d, h) for _, d, h in full} == {(400, 256)}
    assert cli.main(["status", "--profile", "long", "--runs-dir", str(Path(__file__).parent / "no-such-store")]) == 0
    assert "every run's d is within its networks' width" in capsys.readouterr().out


def test_the_image_pilot_decides_the_long_rungs_image_study():
    """Claim 12's design reads its pilots (data/pixel_pilot.json, then issue 41's
    data/pixel_pilots.json): while a k = 10 image run is still at the floor, k = 1 has nothing to
    trail, so the long rung trains no image study and says why, with the pilots' own numbers;
    once the latest pilot passes its rule, the rung's pixels study is its design."""
    from fb_core.experiments.profiles import LONG, PIXEL_COST, pixel_pilot

    pilot = pixel_pilot()
    assert pilot["config"]["obs"] == "pixels" and pilot["config"]["k"] == 10 and pilot["config"]["batch_size"] == 32
    last = pilot["evaluations"][-1]
    assert last["step"] == pilot["config"]["steps"]
    assert f"ended at return {last['episodic_return']:.2f}" in PIXEL_COST
    learned = max(e["episodic_return"] for e in pilot["evaluations"]) > last["random_success_rate"]
    from fb_core.experiments.pilots import pilots

    later = pilots()  # issue 41's pilots, each judged by its rule: the latest one decides what follows
    if later:
        for p in later:
            assert p["decision"]["reading"] in PIXEL_COST, p["name"]
            if p.get("spread"):  # how far each left the collapsed start, and the start itself (the latest's)
                assert f"after its last update {p['spread']['final']['b_mean_cosine']:.3f}" in PIXEL_COST
        if later[-1].get("spread"):
            assert f"(mean cosine {later[-1]['spread']['init']['b_mean_cosine']:.4f};" in PIXEL_COST
        learned = later[-1]["decision"]["go"]
    assert ("not testable" in PIXEL_COST) == (not learned) and ("this rung's study pixels" in PIXEL_COST) == learned
    # the rung trains an image study exactly when the latest pilot passed (its design: tests/test_image_study.py)
    assert bool(LONG.study("pixels").points) == learned


def test_a_page_draws_a_rung_in_training_from_the_slices_it_has(monkeypatch):
    """rungs_so_far: with only long-1's runs of the return figure in the store, the page leads
    with extended and draws the long rung's 15 runs beside it, naming the slice they come from;
    with none, or with all of them, nothing extra."""
    from fb_core.analysis import rungs
    import fb_core.analysis.tables as T

    label = "fig:abtations_k_vs_z_vs_gamma"
    long1 = {r.run_id for r in S.slice_runs(LONG, "long-1")}
    fig_runs = [r for r in profile_runs(LONG, [label])]
    have = [r for r in fig_runs if r.run_id in long1]
    assert have and len(have) < len(fig_runs)
    rows = [
        {"run_id": r.run_id, **{k: r.config[k] for k in ("env", "obs", "k", "gamma", "d", "seed", "steps")}}
        for r in have
    ]
    monkeypatch.setattr(T, "figure_table", lambda lab, rung, store=None: rows if rung == "long" else [])
    (got,) = rungs.rungs_so_far(label, "extended")
    assert got["rung"] == "long" and got["slices"] == ["long-1"] and got["total"] == len(fig_runs)
    assert len(got["rows"]) == len(have)
    assert rungs.rungs_so_far(label, "long") == []  # a page that leads with long draws nothing more
    monkeypatch.setattr(T, "figure_table", lambda lab, rung, store=None: [])
    assert rungs.rungs_so_far(label, "extended") == []


def test_a_slice_measured_on_itself_names_its_own_updates():
    """A slice whose rate is its own sweep's (profiles._sweep_rate: the rate computed from the
    updates and seconds it names) names the agent-updates its runs really take: steps x runs (a sweep
    that resumed its runs from checkpoints: the updates it trained, fewer)."""
    import re

    from fb_core.experiments.profiles import LONG

    own = [sl for sl in LONG.slices if sl.throughput and f"the {sl.name} slice's sweep" in sl.throughput.measured]
    assert {sl.name for sl in own} >= {"long-1", "long-2", "long-3", "long-4", "long-5", "long-7"}
    for sl in own:
        m = re.search(r"([\d.]+)e5 agent-updates in (\d+) s", sl.throughput.measured)
        updates, seconds = float(m.group(1)) * 1e5, int(m.group(2))
        total = sum(r.config["steps"] for r in S.slice_runs(LONG, sl.name))
        if "resumed from checkpoints" in sl.throughput.measured:  # a sweep that resumed: the updates it trained
            assert 0 < updates < total, sl.name
        else:
            assert updates == total, sl.name
        assert sl.throughput.agent_updates_per_s == round(updates / seconds, 1), sl.name


def test_a_rung_in_training_stays_in_the_rules_page_with_its_committed_slices(tmp_path, monkeypatch):
    """The rules page's budgets, operating characteristic and seed pairing read every complete
    rung and every rung in training with a complete slice (claims_report.judged_profiles): a new
    slice in training does not take the rung's layouts off the page."""
    import fb_core.experiments.profiles as P
    from fb_core.analysis.claims_report import complete_profiles, judged_profiles

    prof, store = _synthetic_long(tmp_path / "runs", ["long-6"])
    monkeypatch.setitem(P.PROFILES, "long", prof)
    empty = RunStore(tmp_path / "empty", backend=SYNTHETIC_BACKEND)
    assert judged_profiles(empty) == [] and complete_profiles(store) == []
    assert judged_profiles(store) == ["long"]
