"""The rules of issue 38 (RULES_VERSION 5, fb_core.analysis.claims), each on crafted tables that
go for it, against it, say nothing (inconclusive) and, where it applies, are malformed:

- the excess over random (FLOOR_CLAIMS): a verdict that the raw returns and the excess over each
  group's random floor agree on stands; one they disagree on is "inconclusive" (FLOOR_SENSITIVE),
  both readings in the evidence; a group whose interval reaches its floor is named;
- every map (MAPPED_CLAIMS): one family over the maps, each map's verdict a reading; claim 10's
  "too few settings" counts the distinct (gamma, d) slices over the maps; a map of claim 13's
  equal-base-steps design is not a return map;
- claim 9 over every trained k, one Holm family;
- claims 14 (d and the normalised Bellman error), 15 (entropy along k and gamma at a matched
  stable rank) and 16 (the k x gamma interaction of the normalised Bellman error);
- claim 13's designs (equal updates, the paper's, first) and the ``design`` column's values;
- the random floor itself: its interval narrows with episodes, and the committed design file is
  what ``random_floor`` computes.
"""

from __future__ import annotations

import csv
import math

import pytest
import torch

import cli
from fb_core.analysis import claims as C
from fb_core.analysis import decide as D
from fb_core.analysis.tables import export_results, read_results
from fb_core.analysis.verdicts import (
    FAILS,
    FLOOR_SENSITIVE,
    HOLDS,
    HOLM_WITHHELD,
    INCONCLUSIVE,
    NOT_TESTABLE,
    OVERLAP,
    TOO_FEW_SETTINGS,
)
from fb_core.errors import UsageError
from fb_core.experiments import design
from fb_core.experiments.profiles import REDUCED

SEEDS = (0, 1, 2, 3, 4)
EXCESS = "excess over random"


def row(
    k,
    seed,
    *,
    env="four-rooms",
    gamma=0.95,
    d=50,
    steps=5000,
    ret=0.3,
    be=1.0,
    nbe=0.5,
    sr=5.0,
    ent=0.6,
    spread=0.01,
    **extra,
):
    """One run; the return moves by `spread` per seed around its mean, the positive metrics by
    the same share (a small, fixed spread: the verdicts below do not hang on a random draw)."""
    u = spread * (seed - 2)
    return {
        "env": env,
        "obs": "state",
        "k": k,
        "gamma": gamma,
        "d": d,
        "seed": seed,
        "steps": steps,
        "env_steps": (steps + 1000) * k,
        "eval_episodes": 50,
        "episodic_return": min(1.0, max(0.0, ret + u)),
        "success_rate": min(1.0, max(0.0, ret + u)),
        "coverage": 0.5,
        "bellman_error": be * (1 + u),
        "normalized_bellman_error": nbe * (1 + u),
        "stable_rank": max(1.0, sr * (1 + u)),
        "spectral_entropy": min(1.0, max(0.0, ent + u)),
        "effective_horizon": 1 / (1 - gamma ** (1 / k)),
        **extra,
    }


def group(k, seeds=SEEDS, **kw):
    return [row(k, s, **kw) for s in seeds]


def judge(rows, claims=None) -> dict:
    return {v.claim: v for v in C.judge_results(rows, REDUCED, claims=claims)}


def floor(p, episodes=2000, ci=None):
    """A random-floor record as design.random_floors gives it."""
    half = 1.96 * math.sqrt(p * (1 - p) / episodes)
    return {"success_rate": p, "episodes": episodes, "ci": list(ci or (max(0.0, p - half), min(1.0, p + half)))}


@pytest.fixture
def floors(monkeypatch):
    """Replace the committed floors by `floors.set({(env, k): record})` (claims read
    design.random_floors when they judge)."""

    class Set:
        def set(self, table):
            monkeypatch.setattr(design, "random_floors", lambda path=design.DESIGN_FILE: dict(table))

    return Set()


def six(r10, r50, **kw):
    """Claim 6's two groups on the default slice: k = 10 against k = 50."""
    return group(10, ret=r10, **kw) + group(50, ret=r50, **kw)


# ---------------------------------------------------------------------- the excess over random
def test_raw_and_excess_that_agree_stand_with_both_readings():
    """The committed floors (four-rooms: k = 10 at 0.15, k = 50 at 0.20) move the claim-6
    effect by +0.04: a clear k = 10 lead holds on both readings, a clear k = 50 lead fails on
    both, and each verdict carries the excess reading beside it."""
    v = judge(six(0.9, 0.4), [6])[6]
    assert v.verdict == HOLDS and v.readings[EXCESS]["verdict"] == HOLDS, v.evidence
    raw, ex = v.parts[0].statistic, v.readings[EXCESS]["parts"][0].statistic
    fl = design.random_floors()
    shift = fl[("four-rooms", 10)]["success_rate"] - fl[("four-rooms", 50)]["success_rate"]
    assert math.isclose(ex.diff, raw.diff - shift, abs_tol=1e-9) and ex.upper - ex.lower >= raw.upper - raw.lower
    assert f"on the excess over random ({HOLDS})" in v.evidence and FLOOR_SENSITIVE not in v.evidence
    against = judge(six(0.2, 0.9), [6])[6]
    assert against.verdict == FAILS and against.readings[EXCESS]["verdict"] == FAILS, against.evidence
    # spread too wide on both readings: inconclusive for its own reason, not the floor's
    wide = judge(six(0.55, 0.4, spread=0.12, seeds=(0, 1, 2)), [6])[6]
    assert (wide.verdict, wide.reason) == (INCONCLUSIVE, OVERLAP), wide.evidence
    assert wide.readings[EXCESS]["verdict"] == INCONCLUSIVE


def test_raw_and_excess_that_disagree_are_inconclusive_sensitive_to_the_floor(floors):
    # k = 10 well ahead on raw returns, but its floor is 0.6 higher than k = 50's: no lead above random
    floors.set({("four-rooms", 10): floor(0.6), ("four-rooms", 50): floor(0.0, ci=(0.0, 0.002))})
    v = judge(six(0.9, 0.4), [6])[6]
    assert v.parts[0].outcome == "for"  # the raw reading alone would hold
    assert (v.verdict, v.reason) == (INCONCLUSIVE, FLOOR_SENSITIVE), v.evidence
    assert v.readings[EXCESS]["verdict"] == FAILS
    assert f"{FLOOR_SENSITIVE}: {HOLDS} on raw returns, {FAILS} on the excess over random" in v.evidence
    # the other way: k = 50 ahead on raw returns, k = 10 ahead of its (lower) floor by more
    floors.set({("four-rooms", 10): floor(0.0, ci=(0.0, 0.002)), ("four-rooms", 50): floor(0.45)})
    v = judge(six(0.5, 0.55), [6])[6]
    assert v.parts[0].outcome == "against" and v.readings[EXCESS]["verdict"] == HOLDS, v.evidence
    assert (v.verdict, v.reason) == (INCONCLUSIVE, FLOOR_SENSITIVE)
    # a non-return part is not shifted: claim 7's Bellman-error part reads the same on both
    floors.set({("four-rooms", 1): floor(0.3)})
    seven = group(1, d=25, ret=0.3, be=1.0) + group(1, d=100, ret=0.28, be=3.0)
    v = judge(seven, [7])[7]
    assert v.verdict == HOLDS and v.readings[EXCESS]["parts"][1] == v.parts[1], v.evidence


def test_a_group_without_a_committed_floor_leaves_the_excess_unread(floors):
    floors.set({("four-rooms", 10): floor(0.15)})  # no k = 50
    v = judge(six(0.9, 0.4), [6])[6]
    assert v.verdict == HOLDS and EXCESS not in v.readings
    assert "the excess over random is not read (no committed random floor for k=50)" in v.evidence
    parts, missing = C.excess_parts(
        [C._return_part("(a)", "x", "k=10", group(10), "k=50", group(50))], {("four-rooms", 10): floor(0.15)}
    )
    assert parts == [] and missing == ["k=50"]
    # a ratio metric has no floor to subtract
    s = D.compare(group(10), group(50), "bellman_error")
    with pytest.raises(ValueError):
        D.shift_by_floor(s, 0.1, 0.0, 0.2, 0.0)


def test_shift_by_floor_moves_the_effect_and_adds_the_floors_variance():
    s = D.compare(group(10, ret=0.6), group(50, ret=0.4), "episodic_return")
    x = D.shift_by_floor(s, 0.15, 1e-4, 0.20, 4e-4)
    assert math.isclose(x["diff"], s["diff"] + 0.05) and math.isclose(x["se"], math.sqrt(s["se"] ** 2 + 5e-4))
    assert x["df"] == s["df"] and math.isclose(x["mean_a"], s["mean_a"] - 0.15)
    assert x["lower"] < x["diff"] < x["upper"] and x["upper"] - x["lower"] > s["upper"] - s["lower"]


def test_a_group_at_its_random_floor_is_named():
    """The committed four-rooms floor at k = 50 is 0.195 [0.178, 0.213]: a k = 50 group at 0.20
    reaches it, a k = 10 group at 0.9 does not."""
    v = judge(six(0.9, 0.20), [6])[6]
    assert len(v.within_floor) == 1 and v.within_floor[0].startswith("k=50 0.200"), v.within_floor
    assert "reaches random 0.195 [0.178, 0.213]" in v.within_floor[0]
    assert "within the random floor: k=50" in v.evidence
    assert judge(six(0.9, 0.5), [6])[6].within_floor == ()
    # by the function, with explicit floors: the group whose lower bound is at or below the floor's upper one
    parts = [C._return_part("(a)", "x", "k=10", group(10, ret=0.5), "k=50", group(50, ret=0.3))]
    assert C.within_floor(parts, {("four-rooms", 10): floor(0.2), ("four-rooms", 50): floor(0.3)})[0].startswith(
        "k=50 0.300"
    )
    assert C.within_floor(parts, {}) == ()


# ---------------------------------------------------------------------------------- every map
def five(env, r1, r10):
    return group(1, env=env, ret=r1) + group(10, env=env, ret=r10)


def test_every_map_is_one_family_each_map_a_reading():
    both = judge(five("four-rooms", 0.05, 0.9) + five("maze", 0.05, 0.9), [5])[5]
    assert both.verdict == HOLDS, both.evidence
    assert {both.readings["map four-rooms"]["verdict"], both.readings["map maze"]["verdict"]} == {HOLDS}
    assert [p.part for p in both.parts] == ["(a)", "maze (a)"]
    assert both.parts[1].a == "maze k=10" and both.parts[1].what.startswith("maze: ")
    assert EXCESS in both.readings and "per map: four-rooms holds, maze holds" in both.evidence
    # one map against: the claim does not hold, while the default map's own reading holds
    one = judge(five("four-rooms", 0.05, 0.9) + five("maze", 0.9, 0.1), [5])[5]
    assert one.verdict == FAILS, one.evidence
    assert one.readings["map four-rooms"]["verdict"] == HOLDS and one.readings["map maze"]["verdict"] == FAILS
    assert "decided against: maze (a)" in one.evidence
    # claim 6 the same way: k = 10 ahead of k = 50 on Four-Rooms, behind on Maze
    six_maps = judge(six(0.9, 0.4) + six(0.2, 0.9, env="maze"), [6])[6]
    assert six_maps.verdict == FAILS and six_maps.readings["map four-rooms"]["verdict"] == HOLDS


def test_a_map_of_the_equal_base_steps_design_is_not_a_return_map():
    cov = [
        {**row(k, s, env="large-maze", steps=59_000 // k, ret=0.9 if k == 1 else 0.1), "design": "equal base steps"}
        for k in (1, 10)
        for s in SEEDS
    ]
    v = judge(five("four-rooms", 0.05, 0.9) + cov, [5])[5]
    assert v.verdict == HOLDS and not any(name.startswith("map ") for name in v.readings), v.readings
    assert all(not p.part.startswith("large-maze") for p in v.parts)
    # without the design column the same runs are never guessed to be a design: a comparison across budgets
    with pytest.raises(UsageError, match="compares k=10 at 5,900 updates with k=1 at 59,000"):
        judge(five("four-rooms", 0.05, 0.9) + [{k: v for k, v in r.items() if k != "design"} for r in cov], [5])


def test_a_map_without_the_claims_groups_is_said_not_judged():
    v = judge(five("four-rooms", 0.05, 0.9) + group(1, env="maze", ret=0.05), [5])[5]
    assert v.verdict == HOLDS and "maze not judged: the default slice lacks k = 1 or k = 10" in v.evidence
    only_maze = judge(five("maze", 0.05, 0.9), [5])[5]  # the default map has no runs: the other map's verdict
    assert only_maze.verdict == HOLDS and only_maze.parts[0].part == "maze (a)"
    assert "four-rooms not judged" in only_maze.evidence


def ten(env, d=50, gamma=0.95):
    return [r for k, m in ((1, 0.05), (10, 0.9), (50, 0.3)) for r in group(k, env=env, d=d, gamma=gamma, ret=m)]


def test_claim10_counts_the_distinct_slices_over_the_maps():
    """One qualifying (gamma, d) slice on each of two maps is still one setting: "too few
    settings"; a second slice on another map makes two; a map against refutes it."""
    same = judge(ten("four-rooms") + ten("maze"), [10])[10]
    assert (same.verdict, same.reason) == (INCONCLUSIVE, TOO_FEW_SETTINGS), same.evidence
    assert same.readings["map maze"]["reason"] == TOO_FEW_SETTINGS
    two = judge(ten("four-rooms") + ten("maze", d=25), [10])[10]
    assert two.verdict == HOLDS, two.evidence
    assert {r["reason"] for name, r in two.readings.items() if name.startswith("map ")} == {TOO_FEW_SETTINGS}
    bad = [dict(r, episodic_return={10: 0.5, 50: 0.95}.get(r["k"], r["episodic_return"])) for r in ten("maze", d=25)]
    bad = [dict(r, success_rate=r["episodic_return"]) for r in bad]  # k = 50 ahead of k = 10 on Maze
    refuted = judge(ten("four-rooms") + bad, [10])[10]
    assert refuted.verdict == FAILS and "maze (2)" in refuted.evidence


# --------------------------------------------------------------------- claim 9 over every k
def nine(nbe3=0.5 / 3, be3=1.0):
    return [r for k in (1, 3, 10, 50) for r in group(k, be=be3 if k == 3 else 1.0, nbe=nbe3 if k == 3 else 0.5 / k)]


def test_claim9_judges_every_k_the_default_k_first():
    v = judge(nine(), [9])[9]
    assert v.verdict == HOLDS, v.evidence
    assert [(p.part, p.a, p.b, p.metric) for p in v.parts] == [
        ("(a)", "k=10", "k=1", "bellman_error"),
        ("(b)", "k=1", "k=10", "normalized_bellman_error"),
        ("(k3 a)", "k=3", "k=1", "bellman_error"),
        ("(k3 b)", "k=1", "k=3", "normalized_bellman_error"),
        ("(k50 a)", "k=50", "k=1", "bellman_error"),
        ("(k50 b)", "k=1", "k=50", "normalized_bellman_error"),
    ]
    # k = 3 raises the normalised error: against, though k = 10 and k = 50 are for
    v = judge(nine(nbe3=0.8), [9])[9]
    assert v.verdict == FAILS and "decided against: (k3 b)" in v.evidence, v.evidence
    assert [p.outcome for p in v.parts] == ["for", "for", "for", "against", "for", "for"]
    # only k = 1 and k = 10: the two parts of the paper's default
    assert len(judge([r for r in nine() if r["k"] in (1, 10)], [9])[9].parts) == 2
    assert judge([r for r in nine() if r["k"] != 10], [9])[9].verdict == NOT_TESTABLE


def test_claim9s_holm_family_is_every_part():
    """k = 3's Bellman error 1.285 times k = 1's (the threshold ratio 1.25): against it at 2.5 %
    on its own, not after Holm's correction over the six parts (it would need p < 2.5 % / 6)."""
    v = judge(nine(be3=1.285), [9])[9]
    (c,) = [p for p in v.parts if p.part == "(k3 a)"]
    assert D.ALPHA / 6 < c.p_against < D.ALPHA, c.p_against
    assert v.verdict == INCONCLUSIVE and HOLM_WITHHELD in v.reason, (v.reason, v.evidence)


# ---------------------------------------------------------------------- claims 14, 15 and 16
def fourteen(nbe_big=0.5, spread=0.01, seeds=SEEDS):
    """d 25 and 100 at k = 1 and k = 10, gamma 0.95: the normalised error at d = 100 is `nbe_big`
    (at d = 25: 0.5)."""
    return [
        r
        for k in (1, 10)
        for d, m in ((25, 0.5), (100, nbe_big))
        for r in group(k, d=d, nbe=m / k, spread=spread, seeds=seeds)
    ]


def test_claim14_for_against_inconclusive_and_not_testable():
    v = judge(fourteen(), [14])[14]
    assert v.verdict == HOLDS and [p.part for p in v.parts] == ["(a)", "(b)"], v.evidence
    assert [(p.a, p.b) for p in v.parts] == [("k=1 d=100", "k=1 d=25"), ("k=10 d=100", "k=10 d=25")]
    assert all(p.test == "equivalent" for p in v.parts)
    assert judge(fourteen(nbe_big=1.0), [14])[14].verdict == FAILS  # twice the error at d = 100
    v = judge(fourteen(nbe_big=0.6, spread=0.2, seeds=(0, 2, 4)), [14])[14]
    assert (v.verdict, v.reason) == (INCONCLUSIVE, OVERLAP), v.evidence
    v = judge([r for r in fourteen() if r["d"] == 25], [14])[14]
    assert v.verdict == NOT_TESTABLE and "no k with two or more d at the default gamma" in v.evidence
    # another gamma's d does not count: claim 14 is read at the default gamma
    off = [dict(r, gamma=0.99) if r["d"] == 100 else r for r in fourteen()]
    assert judge(off, [14])[14].verdict == NOT_TESTABLE


def fifteen(ent_k=0.7, ent_g=0.5, sr_k=4.0, sr_g=4.2, spread=0.01, seeds=SEEDS):
    """k = 3 at gamma 0.95 against k = 1 at gamma 0.999 (and a far k = 1 point at 0.99), d 50."""
    return (
        group(3, sr=sr_k, ent=ent_k, spread=spread, seeds=seeds)
        + group(1, gamma=0.999, sr=sr_g, ent=ent_g, spread=spread, seeds=seeds)
        + group(1, gamma=0.99, sr=20.0, ent=0.1, spread=spread, seeds=seeds)
    )


def test_claim15_for_against_inconclusive_and_not_testable():
    v = judge(fifteen(), [15])[15]
    assert v.verdict == HOLDS, v.evidence
    (p,) = v.parts
    assert (p.a, p.b, p.metric) == ("k=3 gamma=0.95", "k=1 gamma=0.999", "spectral_entropy")
    assert judge(fifteen(ent_k=0.5, ent_g=0.7), [15])[15].verdict == FAILS
    assert judge(fifteen(ent_k=0.52, ent_g=0.5), [15])[15].verdict == FAILS  # a gain below the threshold 0.05
    v = judge(fifteen(ent_k=0.6, ent_g=0.5, spread=0.1, seeds=(0, 2, 4)), [15])[15]
    assert (v.verdict, v.reason) == (INCONCLUSIVE, OVERLAP), v.evidence
    # the match reads the stable rank only: k = 3 at 4.0 has no k = 1 point within 1.25x when 0.999's is 5.5
    v = judge(fifteen(sr_g=5.5), [15])[15]
    assert v.verdict == NOT_TESTABLE and "within a stable-rank ratio of 1.25" in v.evidence
    assert "k=3 (stable rank 4; nearest k=1 gamma=0.999 5.5)" in v.evidence
    v = judge([r for r in fifteen() if r["k"] == 3], [15])[15]
    assert v.verdict == NOT_TESTABLE and "no k = 1 runs at a gamma other than 0.95 (d 50)" in v.evidence


def sixteen(nbe_hi10=0.1 / 30, spread=0.01, seeds=SEEDS):
    """k = 1 and k = 10 at gamma 0.95 (a ratio of 10) and 0.999 (k = 1 at 0.1, k = 10 at `nbe_hi10`)."""
    return (
        group(1, nbe=0.5, spread=spread, seeds=seeds)
        + group(10, nbe=0.05, spread=spread, seeds=seeds)
        + group(1, gamma=0.999, nbe=0.1, spread=spread, seeds=seeds)
        + group(10, gamma=0.999, nbe=nbe_hi10, spread=spread, seeds=seeds)
    )


def test_claim16_for_against_inconclusive_and_not_testable():
    v = judge(sixteen(), [16])[16]  # the ratio grows from 10 to 30
    assert v.verdict == HOLDS, v.evidence
    (p,) = v.parts
    assert math.isclose(p.statistic.diff, math.log(3), rel_tol=1e-3) and p.log_scale
    assert judge(sixteen(nbe_hi10=0.01), [16])[16].verdict == FAILS  # the same ratio at both gamma
    assert judge(sixteen(nbe_hi10=0.1 / 11), [16])[16].verdict == FAILS  # grows by 1.1x: below the threshold
    v = judge(sixteen(nbe_hi10=0.1 / 13, spread=0.2, seeds=(0, 2, 4)), [16])[16]
    assert (v.verdict, v.reason) == (INCONCLUSIVE, OVERLAP), v.evidence
    v = judge([r for r in sixteen() if not (r["gamma"] == 0.999 and r["k"] == 10)], [16])[16]
    assert v.verdict == NOT_TESTABLE
    assert "needs k = 1 and k = 10 at both gamma 0.95 and 0.999 (d 50)" in v.evidence


def test_claims_14_to_16_without_their_metric_are_not_testable_naming_it():
    for n, rows, col in (
        (14, fourteen(), "normalized_bellman_error"),
        (15, fifteen(), "spectral_entropy"),
        (16, sixteen(), "normalized_bellman_error"),
    ):
        bare = [{k: x for k, x in r.items() if k != col} for r in rows]
        v = judge(bare, [n])[n]
        assert v.verdict == NOT_TESTABLE and f"no values of column {col!r}" in v.evidence, v.evidence


# ---------------------------------------------------------------------------- claim 13's designs
def coverage(design, steps_of, prefix, at_10=0.50, seeds=SEEDS):
    """Large-Maze coverage runs of one design at k 1 and 10, the checkpoint columns `prefix`B."""
    out = []
    for k in (1, 10):
        for s in seeds:
            r = row(k, s, env="large-maze", steps=steps_of[k], design=design, coverage=0.9)
            for b in (6_000, 15_000, 25_000):
                r[f"{prefix}{b}"] = r[f"coverage_at_{b}"] = (at_10 if k == 10 else 0.50) + 0.002 * (s - 2)
            out.append(r)
    return out


EQUAL_UPDATES = coverage("equal updates", {1: 5000, 10: 5000}, "coverage_agent_at_")
EQUAL_BASE_STEPS = coverage("equal base steps", {1: 59_000, 10: 5_900}, "path_coverage_at_", at_10=0.75)


def test_claim13_judges_each_design_the_papers_first():
    """Both designs at the same (env, k): not refused (a run counts once within its design), the
    paper's reading (equal updates, agent steps) decides and the two equal-base-steps readings
    stand beside it."""
    rows = EQUAL_UPDATES + EQUAL_BASE_STEPS
    C.check_table(rows)
    v = judge(rows, [13])[13]
    assert v.verdict == HOLDS and "[reading: equal updates, agent steps (the paper's)]" in v.evidence, v.evidence
    assert all(p.metric.startswith("coverage_agent_at_") for p in v.parts)
    assert list(v.readings) == ["equal base steps, path metric", "equal base steps, endpoint metric"]
    assert {r["verdict"] for r in v.readings.values()} == {FAILS}  # k = 10 a quarter ahead at base steps
    assert all(p.metric.startswith("path_coverage_at_") for p in v.readings["equal base steps, path metric"]["parts"])
    # the equal-base-steps runs alone: the path metric decides
    alone = judge(EQUAL_BASE_STEPS, [13])[13]
    assert alone.verdict == FAILS and "[reading: equal base steps, path metric]" in alone.evidence
    # without a design column each map's runs are one design, inferred from their updates
    bare = [{k: x for k, x in r.items() if k != "design"} for r in EQUAL_BASE_STEPS]
    assert C.coverage_design(bare) == C.EQUAL_BASE_STEPS and C.coverage_design(EQUAL_UPDATES) == C.EQUAL_UPDATES
    assert judge(bare, [13])[13].verdict == FAILS


def test_claim13_designs_within_one_design_a_run_still_counts_once():
    twice = EQUAL_UPDATES + [dict(EQUAL_UPDATES[0], run_id="again")]
    with pytest.raises(UsageError, match=r"repeats row 1 \(equal updates\)"):
        C.check_table(twice)


def test_a_design_that_is_not_valid_is_refused_with_exit_2(tmp_path, capsys):
    path = tmp_path / "t.csv"
    export_results(EQUAL_UPDATES + EQUAL_BASE_STEPS, path)
    assert [r["design"] for r in read_results(path)][:1] == ["equal updates"]
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    col = rows[0].index("design")
    rows[3][col] = "equal agent steps"
    with open(path, "w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    assert cli.main(["claims", "--results", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "row 3, column 'design'" in err, err
    assert "'equal agent steps' is not a design (valid: 'equal updates', 'equal base steps', or empty)" in err


def test_both_designs_on_one_map_do_not_stop_the_other_claims():
    """A table without a claim column (another implementation's) with Large-Maze return runs at
    equal updates beside its equal-base-steps coverage runs: claims 5, 6 and 10 should read the
    equal-updates runs of Large-Maze whichever rows come first (the design is read row by row,
    claims._return_rows: a map's first row once decided it for the whole map)."""
    base = five("four-rooms", 0.05, 0.9)
    for rows in (base + EQUAL_UPDATES + EQUAL_BASE_STEPS, base + EQUAL_BASE_STEPS + EQUAL_UPDATES):
        v = judge(rows)[5]
        assert "map large-maze" in v.readings, v.evidence


# --------------------------------------------------------------------------------- the floor itself
@pytest.fixture
def one_thread():
    """The floor's episodes at one thread (fast; the result does not depend on it), restored after."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def test_the_random_floors_interval_narrows_with_episodes(one_thread):
    from fb_core.train.random_floor import random_floor

    few, many = random_floor("four-rooms", 10, episodes=200), random_floor("four-rooms", 10, episodes=2000)
    assert few["episodes"] == 200 and many["episodes"] == 2000
    for f in (few, many):
        assert f["ci"][0] <= f["success_rate"] <= f["ci"][1] and f["success_rate"] == f["successes"] / f["episodes"]
    width = lambda f: f["ci"][1] - f["ci"][0]  # noqa: E731
    assert width(many) < 0.5 * width(few), (few, many)  # about 1 / sqrt(10)
    with pytest.raises(ValueError):
        random_floor("four-rooms", 10, episodes=0)


def test_the_committed_design_file_is_what_random_floor_computes(one_thread):
    from fb_core.train.random_floor import FLOOR_EPISODES, random_floor

    committed = design.random_floors()[("four-rooms", 50)]
    assert committed["episodes"] == FLOOR_EPISODES == 2000
    assert random_floor("four-rooms", 50) == committed
    assert set(design.random_floors()) >= {
        (env, k) for env in ("four-rooms", "maze", "large-maze") for k in (1, 3, 5, 10, 20, 50)
    }
    assert design.random_floors(design.DESIGN_FILE.parent / "no-such-file.json") == {}
