"""The operating characteristic of the issue-38 rules (fb_core.analysis.operating).

- A claim of claims.FLOOR_CLAIMS (5, 6, 7, 10, 11) is also read on the excess over each group's
  random floor: its layout carries, per return part, the floors the real rule subtracted; the
  vectorised decision reads the parts twice (raw, and shifted as decide.shift_by_floor shifts
  them) and takes a verdict only where both agree, as claims._judge does.
- Claims 5, 6 and 10 are judged on every map, one family: the layout holds every map's parts.
- Claim 16 is an interaction part of four groups (decide.compare_interaction): its layout has
  the four groups, the simulation puts the part's effect on the interaction.

The tables are crafted (every claim's design on Four-Rooms, a second map with returns), and on
every simulated table the vectorised decision must equal claims.judge_results.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from fb_core.analysis import claims as C
from fb_core.analysis import decide as D
from fb_core.analysis import operating as O
from fb_core.analysis.schema import PartResult
from fb_core.analysis.verdicts import FAILS, HOLDS, INCONCLUSIVE
from fb_core.experiments.design import random_floors
from fb_core.experiments.profiles import REDUCED

ALPHA = D.ALPHA
FLOOR = (5, 6, 7, 10, 11)
CLAIMS = (*FLOOR, 16)


def _row(
    k, seed, *, env="four-rooms", gamma=0.95, d=50, steps=5000, ret=0.3, cov=0.5, be=1.0, nbe=0.5, sr=5.0, ent=0.6
):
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
        "episodic_return": ret,
        "success_rate": ret,
        "coverage": cov,
        "bellman_error": be,
        "normalized_bellman_error": nbe,
        "stable_rank": sr,
        "spectral_entropy": ent,
        "effective_horizon": 1 / (1 - gamma ** (1 / k)),
    }


#: The reduced rung's points on Four-Rooms (two (gamma, d) slices for claim 10, k = 1 and 10 at
#: gamma 0.999 for claim 16, k = 10 at 0.99 for claim 11) and a second map with returns.
POINTS = (
    [dict(k=k) for k in (1, 3, 10, 50)]
    + [dict(k=1, d=25), dict(k=1, d=100)]
    + [dict(k=k, d=100) for k in (3, 10, 50)]
    + [dict(k=1, gamma=0.999), dict(k=10, gamma=0.999), dict(k=10, gamma=0.99)]
    + [dict(k=k, env="large-maze") for k in (1, 3, 10, 50)]
)


def _world(p):
    """The paper's claims true (k = 10 best, k = 50 worse, the k effect on the normalised
    Bellman error larger at gamma 0.999)."""
    k, g, d = p["k"], p.get("gamma", 0.95), p.get("d", 50)
    ret = {1: 0.05, 3: 0.5, 10: 0.8, 50: 0.4}[k]
    if g == 0.999:
        ret = 0.05 if k == 1 else 0.3
    if g == 0.99:
        ret = 0.15
    return {
        "ret": ret,
        "be": (1 + d / 50) * (10.0 if g == 0.999 else 1.0) / (1 + 0.01 * k),
        "nbe": (0.5 / k) * (0.1 if g == 0.999 and k == 10 else 1.0),
        "sr": 1.0 + 10.0 / k,
        "ent": 0.8 - 0.05 * k**0.5,
    }


def crafted(seeds=range(5), noise=0.08, log_noise=0.15, seed=0) -> list:
    """One row per point and seed: returns with Gaussian spread `noise` (whole episodes), the
    ratio metrics with log spread `log_noise`."""
    rng = np.random.default_rng(seed)
    rows = []
    for p in POINTS:
        m = _world(p)
        for s in seeds:
            ret = round(float(np.clip(m["ret"] + noise * rng.standard_normal(), 0, 1)) * 50) / 50
            rows.append(
                _row(
                    seed=s,
                    **p,
                    ret=ret,
                    be=m["be"] * float(np.exp(log_noise * rng.standard_normal())),
                    nbe=m["nbe"] * float(np.exp(log_noise * rng.standard_normal())),
                    sr=m["sr"],
                    ent=float(np.clip(m["ent"] + 0.02 * rng.standard_normal(), 0, 1)),
                )
            )
    return rows


@pytest.fixture(scope="module")
def lays():
    rows = crafted()
    out = {n: O.claim_layout(rows, n, REDUCED, "crafted") for n in CLAIMS}
    assert all(lay is not None for lay in out.values()), out
    return out


def _floorless(lay):
    return replace(lay, parts=tuple(replace(p, floors=None) for p in lay.parts))


def test_each_layout_carries_the_floors_its_rule_subtracted_every_map_and_claim16s_four_groups(lays):
    floors = random_floors()
    for n in FLOOR:
        lay = lays[n]
        assert lay.excess, n
        for p in lay.parts:
            if p.metric != "episodic_return":
                assert p.floors is None, (n, p)
                continue
            want = []
            for g in (p.a, p.b):
                f = floors[(lay.groups[g]["env"], lay.groups[g]["k"])]
                want += [f["success_rate"], f["success_rate"] * (1 - f["success_rate"]) / f["episodes"]]
            assert p.floors == pytest.approx(want, rel=1e-12), (n, p.name)
    for n in (5, 6, 10):  # every map, one family
        assert any(p.name.startswith("large-maze ") for p in lays[n].parts), n
        assert {lays[n].groups[p.a]["env"] for p in lays[n].parts} == {"four-rooms", "large-maze"}, n
    sixteen = lays[16]
    assert not sixteen.excess and len(sixteen.parts) == 1
    p = sixteen.parts[0]
    assert p.interaction and p.metric == "normalized_bellman_error" and p.kind == "greater"
    got = [(sixteen.groups[g]["k"], sixteen.groups[g]["gamma"]) for g in (p.a, p.b, p.c, p.d)]
    assert got == [(1, 0.999), (10, 0.999), (1, 0.95), (10, 0.95)]
    assert sixteen.seeds() == [5, 5, 5, 5]


def test_the_true_effect_s_is_on_the_interaction_and_on_the_reading_less_favourable_to_the_claim(lays):
    s = np.array([-1.0, 0.0, 1.0])
    lay = lays[16]
    p = lay.parts[0]
    mu = O.means(lay, s)
    m = p.metric
    theta = p.margin * (1 + s)
    assert np.allclose(mu[(p.a, m)] - mu[(p.b, m)] - (mu[(p.c, m)] - mu[(p.d, m)]), theta)
    assert np.allclose(mu[(p.a, m)] - mu[(p.b, m)], theta / 2) and np.allclose(mu[(p.c, m)] - mu[(p.d, m)], -theta / 2)
    kinds = set()
    for n in FLOOR:
        lay = lays[n]
        th, raw = O.effects(lay, s), O.raw_effects(lay, s)
        mu = O.means(lay, s)
        for j, p in enumerate(lay.parts):
            assert np.allclose(mu[(p.a, p.metric)] - mu[(p.b, p.metric)], raw[:, j]), (n, p.name)
            if p.floors is None:
                assert np.allclose(raw[:, j], th[:, j])
                continue
            excess = raw[:, j] - (p.floors[0] - p.floors[2])
            kinds.add(p.kind)
            bind = np.minimum(raw[:, j], excess) if p.kind == "greater" else np.maximum(raw[:, j], excess)
            assert np.allclose(bind, th[:, j]), (n, p.name)
    assert kinds == {"greater", "no_gain"}


def test_the_vectorised_interaction_and_floor_shift_are_decides_arithmetic():
    rng = np.random.default_rng(5)
    for metric in ("normalized_bellman_error", "episodic_return"):
        for _ in range(40):
            ns = rng.integers(2, 7, 4)
            groups = []
            for n in ns:
                if metric == "episodic_return":
                    v = rng.binomial(50, rng.uniform(0.05, 0.95), n) / 50
                else:
                    v = np.exp(rng.normal(rng.normal(), rng.uniform(0.001, 0.5), n))
                groups.append([{metric: float(x), "seed": j, "eval_episodes": 50} for j, x in enumerate(v)])
            ref = D.compare_interaction(*groups, metric)
            xs = [np.array([[r[metric] for r in g]]) for g in groups]
            got = O._interaction_arrays(
                [O._tx(metric, x) for x in xs], [O._floors(metric, x, g) for x, g in zip(xs, groups)]
            )
            for key in ("diff", "se", "df", "lower", "upper"):
                assert math.isclose(float(got[key][0]), ref[key], rel_tol=1e-9, abs_tol=1e-12), (metric, key)
        if metric == "episodic_return":  # the excess over random: decide.shift_by_floor
            a, b = groups[0], groups[1]
            fl = (0.15, 6e-5, 0.03, 1e-5)
            ref = D.shift_by_floor(D.compare(a, b, metric), *fl)
            xa, xb = np.array([[r[metric] for r in a]]), np.array([[r[metric] for r in b]])
            st = D.compare_arrays(xa, xb, O._floors(metric, xa, a), O._floors(metric, xb, b), False)
            got = O._shift(st, fl)
            assert math.isclose(float(got["diff"][0]), ref["diff"], rel_tol=1e-9)
            assert math.isclose(float(got["se"][0]), ref["se"], rel_tol=1e-9)
            assert float(got["df"][0]) == pytest.approx(ref["df"], rel=1e-9)


def test_the_simulation_decides_each_table_as_the_claims_rule_does(lays):
    """On every simulated table of claims 5, 6, 7, 10, 11 (with their floors) and 16 (its
    interaction) the vectorised decision equals claims.judge_results, at the crafted seeds and
    at 3, from s = -1.5 to 1.5; the excess-over-random reading changes some tables' verdicts of every
    floor claim whose groups' floors differ (those the rule calls sensitive to the floor), so the
    agreement covers it."""
    for n, lay in lays.items():
        changed, seen = 0, set()
        for k in (None, 3):
            lk = O.with_seeds(lay, k)
            for s in (-1.5, -1.0, 0.0, 1.0, 1.5):
                seed = 100 * n + (k or 0)
                values = O.draw(lk, [s], 12, seed)
                h0, f0 = O.decide_draws(_floorless(lk), values)
                for i, (verdict, h, f) in enumerate(O.simulate_tables(lk, s, 12, seed=seed)):
                    assert verdict == O.verdict_of(h, f), (n, k, s, i)
                    seen.add(verdict)
                    changed += O.verdict_of(h, f) != O.verdict_of(bool(h0[0, i]), bool(f0[0, i]))
        assert len(seen) >= 2, (n, seen)
        if any(p.floors is not None and p.floors[0] != p.floors[2] for p in lay.parts):
            assert changed > 0, n  # claim 7 compares two groups at k = 1: one floor, the shift is nil
        if n not in FLOOR:
            assert changed == 0, n


def test_the_floor_rule_only_withholds_and_the_claims_hold_at_most_at_the_level_at_the_threshold(lays):
    reps = 2000
    slack = ALPHA + 3 * math.sqrt(ALPHA * (1 - ALPHA) / reps)
    for n, lay in lays.items():
        values = O.draw(lay, [-1.0, 0.0, 1.0], 500, seed=n)
        h, f = O.decide_draws(lay, values)
        h0, f0 = O.decide_draws(_floorless(lay), values)
        assert (h <= h0).all() and (f <= f0).all(), n  # a verdict of both readings is one of the raw reading
        for k in (None, 8):
            at0 = O.simulate(O.with_seeds(lay, k), [0.0, -1.0], reps, seed=n + 1)
            assert at0[0]["holds"] <= slack and at0[1]["holds"] <= slack, (n, k, at0)
        big = O.simulate(O.with_seeds(lay, 120), [1.5, -1.5], 300, seed=n)
        assert big[0]["holds"] > 0.8 or lay.cap, (n, big)
        assert big[1]["fails"] > 0.8, (n, big)


def test_claim16s_interaction_holds_at_most_at_the_level_at_its_threshold_and_gains_power_with_seeds(lays):
    lay = lays[16]
    reps = 4000
    slack = ALPHA + 3 * math.sqrt(ALPHA * (1 - ALPHA) / reps)
    for k in (None, 3, 8, 40):
        at0 = O.simulate(O.with_seeds(lay, k), [0.0], reps, seed=16 + (k or 0))[0]
        assert at0["holds"] <= slack, (k, at0)
    own = O.simulate(lay, [1.0], reps, seed=1)[0]
    many = O.simulate(O.with_seeds(lay, 40), [1.0, -1.0], reps, seed=2)
    assert many[0]["holds"] > 0.8 and many[0]["holds"] > own["holds"] + 0.2, (own, many)
    assert many[1]["fails"] > 0.8 and many[1]["holds"] == 0.0, many


def test_the_part_records_of_the_new_rules_read_back_from_json(lays):
    rows = crafted()
    v16 = C.judge_results(rows, REDUCED, [16], power=False)[0]
    p = v16.parts[0]
    lay = lays[16]
    assert p.interaction == (lay.groups[lay.parts[0].c], lay.groups[lay.parts[0].d])
    assert [g["k"] for g in p.interaction] == [1, 10] and {g["gamma"] for g in p.interaction} == {0.95}
    v5 = C.judge_results(rows, REDUCED, [5], power=False)[0]
    x = v5.readings["excess over random"]["parts"][0]
    assert x.floors is not None and v5.parts[0].floors is None
    for part in (p, x, v5.parts[0]):
        assert PartResult.from_json(part.to_json()) == part
    old = {k: val for k, val in x.to_json().items() if k not in ("floors", "interaction")}
    back = PartResult.from_json(old)  # JSON written before the fields existed
    assert back.floors is None and back.interaction is None and back.outcome == x.outcome
    assert {v5.verdict, v16.verdict} <= {HOLDS, FAILS, INCONCLUSIVE}
