"""Claim 12's image study in the long rung (issue 41): its points are the design the go pilot
passed, its seeds are not the pilot's, each point's design check is written before it is
trained, the state runs at the image budget serve Fig. 6 (a) alone (never pooled into claim
11's groups at the rung's own budget), and the figure's panel (a) reads one budget."""

from __future__ import annotations

import math

import pytest

from fb_core.analysis import panels as P
from fb_core.analysis.tables import effective_horizon
from fb_core.experiments import design
from fb_core.experiments.pilots import pilots
from fb_core.experiments.profiles import (
    IMAGE_DESIGN,
    IMAGE_K,
    IMAGE_SEEDS,
    IMAGE_STATE_DESIGN,
    LONG,
    LONG_STEPS,
)
from fb_core.experiments.slices import slice_of, slice_runs

FD = dict(LONG.figure_defaults)


def test_the_image_points_are_the_go_pilots_design_at_fresh_seeds():
    go = [p for p in pilots() if p["decision"]["go"]]
    assert go, "the study is trained only at a design whose pilot passed its rule"
    pilot = go[-1]
    for field, value in IMAGE_DESIGN.items():
        assert pilot["design"][field] == value, field
    study = LONG.study("pixels")
    assert study.claims == (12,) and study.own_claims_only
    assert set(IMAGE_K) == {1, 10} and len(IMAGE_SEEDS) == 5
    # the pilot's seed decided the design: it stays out of the verdict
    assert pilot["run_id"].endswith("-s0") and 0 not in IMAGE_SEEDS and study.seeds == IMAGE_SEEDS
    images = [p for p in study.points if p["obs"] == "pixels"]
    state = [p for p in study.points if p["obs"] == "state"]
    assert sorted(p["k"] for p in images) == sorted(p["k"] for p in state) == sorted(IMAGE_K)
    for p in state:  # the same budget and batch as the image runs, state inputs
        assert {f: p[f] for f in IMAGE_STATE_DESIGN} == IMAGE_STATE_DESIGN
        assert p["steps"] == IMAGE_DESIGN["steps"] and p["batch_size"] == IMAGE_DESIGN["batch_size"]


def test_the_image_and_state_runs_of_the_study_fill_four_slices_of_two_hours_or_less():
    names = {"long-13": (1, 2), "long-14": (3, 4), "long-15": (5,)}
    for name, seeds in names.items():
        runs = slice_runs("long", name)
        assert {(r.config["obs"], r.config["k"], r.config["seed"]) for r in runs} == {
            ("pixels", k, s) for k in IMAGE_K for s in seeds
        }
        for r in runs:
            c = r.config
            assert (c["pixel_size"], c["batch_size"], c["aug_pad"], c["steps"]) == (32, 128, 2, 30_000)
    state = slice_runs("long", "long-16")
    assert {(r.config["obs"], r.config["k"], r.config["seed"]) for r in state} == {
        ("state", k, s) for k in IMAGE_K for s in IMAGE_SEEDS
    }
    assert {(r.config["steps"], r.config["batch_size"]) for r in state} == {(30_000, 128)}
    # the rung's own state runs at k 1 and 10 stay in long-1 (45,000 updates, batch 256)
    long1 = slice_runs("long", "long-1")
    assert {(r.config["obs"], r.config["steps"], r.config["batch_size"]) for r in long1} == {("state", LONG_STEPS, 256)}
    assert all(slice_of("long", r) == "long-16" for r in state)
    # the full profile keeps the paper's frames
    from fb_core.experiments.figures import profile_runs

    full = [r for r in profile_runs("full", ["fig:ablations_extra"]) if r.config["obs"] == "pixels"]
    assert full and {r.config["pixel_size"] for r in full} == {64}


def test_each_image_point_can_decide_claim_12_and_says_why():
    rec = design.image_point_checks()
    assert rec["pilot"] == [p for p in pilots() if p["decision"]["go"]][-1]["name"]
    assert [p["k"] for p in rec["points"]] == list(IMAGE_K)
    for p in rec["points"]:
        assert p["check"] == "can decide", p
        assert p["random_floor"]["ci"][1] < 0.9
        assert any("no rank cap" in r for r in p["reasons"])
    k10 = next(p for p in rec["points"] if p["k"] == 10)
    assert any("GO:" in r and "below the ceiling" in r for r in k10["reasons"])


@pytest.mark.parametrize(
    "change, why",
    [
        ({"pixel_size": 64}, "no pilot at this design passed its go rule"),
        ({"d": 128}, "above the width 64 caps rank(F B^T)"),
    ],
)
def test_a_design_no_pilot_passed_or_a_capped_d_cannot_decide(change, why):
    rec = design.image_point_checks(design={**IMAGE_DESIGN, **change})
    assert all(p["check"].startswith("cannot decide") and why in p["check"] for p in rec["points"])


def _row(obs, k, seed, steps, ret, gamma=0.95, studies=("k",)):
    return {
        "run_id": f"{obs}-{k}-{gamma}-{seed}-{steps}",
        "env": "four-rooms",
        "obs": obs,
        "k": k,
        "gamma": gamma,
        "d": 50,
        "seed": seed,
        "steps": steps,
        "studies": list(studies),
        "effective_horizon": effective_horizon(gamma, k),
        "episodic_return": ret,
        "success_rate": ret,
    }


def _rows():
    rows = [_row("state", k, s, LONG_STEPS, 0.5 + 0.01 * k) for k in (1, 10, 50) for s in (0, 1, 2)]
    rows += [_row("state", k, s, LONG_STEPS, 0.3, gamma=0.99, studies=("k_x_gamma",)) for k in (1, 10) for s in (0, 1)]
    rows += [_row("state", k, s, 30_000, 0.2 + 0.01 * k, studies=("pixels",)) for k in (1, 10) for s in (1, 2, 3)]
    rows += [_row("pixels", k, s, 30_000, 0.05 * k, studies=("pixels",)) for k in (1, 10) for s in (1, 2, 3)]
    return rows


def test_panel_a_reads_the_image_budget_and_panel_b_the_rungs_own():
    panels = P.extra_panels(_rows(), FD)
    a, b = P.panel(panels, "(a)"), P.panel(panels, "(b)")
    assert a.fixed["steps"] == 30_000 and {r["steps"] for r in a.rows} == {30_000}
    assert {(r["obs"], r["k"]) for r in a.rows} == {(o, k) for o in ("state", "pixels") for k in (1, 10)}
    assert b.fixed["steps"] == LONG_STEPS and {r["steps"] for r in b.rows} == {LONG_STEPS}
    groups = P.panel_groups([b], "episodic_return")
    assert all(g["n"] in (2, 3) for g in groups)  # never the 30,000-update state runs pooled in
    k10 = next(g for g in groups if g["k"] == 10 and g["gamma"] == 0.95)
    assert k10["n"] == 3 and math.isclose(k10["mean"], 0.6)
    assert "steps" in P.panel_columns(panels)


def test_one_budget_throughout_keeps_the_panels_as_before():
    rows = [r for r in _rows() if r["steps"] == LONG_STEPS]
    rows += [dict(_row("pixels", k, s, LONG_STEPS, 0.1), run_id=f"img-{k}-{s}") for k in (1, 10) for s in (0, 1)]
    panels = P.extra_panels(rows, FD)
    assert "steps" not in P.panel(panels, "(a)").fixed and "steps" not in P.panel(panels, "(b)").fixed


def test_the_state_runs_of_the_image_budget_serve_claim_12_alone(monkeypatch, tmp_path):
    """results_rows gives claim 11 the rung's own state runs and claim 12 the image study's:
    a run that only an own_claims_only study holds serves that study's claims, and such a
    study's claims read its runs alone (claim 12 at 30,000 updates, never the figure's state
    runs at 45,000: the rules refuse one point at two budgets)."""
    from fb_core.analysis import claims as C

    rows = _rows()
    monkeypatch.setattr(C, "runs_table", lambda store, prof, figures: [dict(r) for r in rows])
    monkeypatch.setattr(C, "CLAIM_FUNCTIONS", {11: None, 12: None})
    table = C.results_rows(tmp_path / "runs", "long")
    c11 = [r for r in table if r["claim"] == 11]
    c12 = [r for r in table if r["claim"] == 12]
    assert {r["steps"] for r in c11} == {LONG_STEPS} and len(c11) == 9 + 4
    # claim 12 reads the image study's runs alone: one budget per point (the rules refuse two)
    assert {r["steps"] for r in c12} == {30_000} and len(c12) == 12
    assert {r["obs"] for r in c12} == {"state", "pixels"}


def test_the_fig6_page_says_the_image_design_against_the_papers_from_the_runs():
    from fb_core.analysis.images import image_design, image_runs_text

    long, full = image_design("long"), image_design("full")
    assert long == {
        "runs": 10,
        "ks": [1, 10],
        "seeds": list(IMAGE_SEEDS),
        "pixel_size": [32],
        "batch_size": [128],
        "aug_pad": [2],
        "steps": [30_000],
    }
    assert full["pixel_size"] == [64] and full["steps"] == [1_000_000] and image_design("extended") is None
    text = image_runs_text([], "extended")  # the lead rung has none: the longer rung that trains them, named
    assert "The long rung trains 10 (k 1, 10, seeds 1, 2, 3, 4, 5) at 32 x 32 x 3 frames, batch 128" in text
    assert "the paper's: 64 x 64 x 3 frames, batch 128, random-shift pad 4, 1,000,000 updates" in text
    img = [{"obs": "pixels", "k": k, "seed": s} for k in (1, 10) for s in (1, 2)]
    text = image_runs_text(img + [{"obs": "state", "k": 1, "seed": 1}], "long")
    assert text.startswith("Image runs in the long rung at the default gamma and d: 4 (k 1, 10; seeds 1, 2; 10 listed)")
    assert "the full profile trains them" in image_runs_text([], "full")
