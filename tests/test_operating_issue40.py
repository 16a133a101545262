"""Issue 40, item 6: the rules page's operating characteristic as the data are
(fb_core.analysis.operating).

- Each group is drawn with its own spread (its seeds' standard deviation on the rung) around the
  rung's means (the means nearest the groups' own that give every part its true effect); the
  pooled model of the page until issue 40 is kept and reproduces its numbers.
- The worst case over part positions (one part at its threshold, the others clearly true) is at
  least P(holds) at s = 0, at most about the level, names its part, is 0 for a capped claim.
- The simulated decisions equal claims.judge_results on the same tables under the page's model,
  at the worst case's positions too (the check of the existing OC tests, which stays); the page's
  table carries the worst case for every claim.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fb_core.analysis import decide as D
from fb_core.analysis import operating as O
from fb_core.experiments.profiles import REDUCED
from fb_core.analysis.registry import CONTINUOUS_CLAIMS


def _run(k, seed, ret, be, d=50):
    return {
        "env": "four-rooms",
        "obs": "state",
        "k": k,
        "gamma": 0.95,
        "d": d,
        "seed": seed,
        "steps": 5000,
        "run_id": f"r-{k}-{seed}",
        "eval_episodes": 50,
        "episodic_return": ret,
        "success_rate": ret,
        "bellman_error": be,
        "normalized_bellman_error": 0.3 + 0.01 * seed + 0.001 * k,
        "stable_rank": 5.0 + 0.1 * seed + 0.01 * k,
        "spectral_entropy": 0.6 + 0.01 * seed,
        "claim": 6,
        "profile": "reduced",
    }


def six_table():
    """Claim 6's two groups: k = 10 spread wide around 0.62, k = 50 tight around 0.30."""
    a = [_run(10, s, r, 2.0 + 0.1 * s) for s, r in enumerate((0.40, 0.84, 0.52, 0.72, 0.62))]
    b = [_run(50, s, r, 3.0 + 0.1 * s) for s, r in enumerate((0.28, 0.30, 0.32, 0.30, 0.30))]
    return a + b


def test_each_group_is_drawn_with_its_own_spread_around_the_rungs_means():
    lay = O.claim_layout(six_table(), 6, REDUCED, "crafted")
    assert lay.model == "own" and len(lay.groups) == 2
    (part,) = lay.parts
    own = O.spreads(lay)
    sa, sb = own[(part.a, "episodic_return")], own[(part.b, "episodic_return")]
    assert math.isclose(sa, np.std([0.40, 0.84, 0.52, 0.72, 0.62], ddof=1))
    assert math.isclose(sb, np.std([0.28, 0.30, 0.32, 0.30, 0.30], ddof=1)) and sa > 5 * sb
    pooled = O.spreads(O.with_model(lay, "pooled"))
    assert pooled[(part.a, "episodic_return")] == pooled[(part.b, "episodic_return")] == dict(lay.sd)["episodic_return"]
    # the means: the part's true effect apart, their average the groups' own (0.62 and 0.30)
    for s in (-1.0, 0.0, 1.0):
        mu = O.means(lay, [s])
        ma, mb = mu[(part.a, "episodic_return")][0], mu[(part.b, "episodic_return")][0]
        theta = O.raw_effects(lay, [s])[0, 0]
        assert math.isclose(ma - mb, theta) and math.isclose((ma + mb) / 2, (0.62 + 0.30) / 2)
        pm = O.means(O.with_model(lay, "pooled"), [s])  # the old model: centred on the range's middle
        assert math.isclose((pm[(part.a, "episodic_return")][0] + pm[(part.b, "episodic_return")][0]) / 2, 0.5)
    # the draws have each group's spread (before rounding to whole episodes)
    x = O.draw(O.with_seeds(lay, 40), [0.0], 400, seed=3)
    ra = x[(part.a, "episodic_return")][0]
    rb = x[(part.b, "episodic_return")][0]
    assert abs(ra.std(axis=-1, ddof=1).mean() - sa) < 0.2 * sa and rb.std(axis=-1, ddof=1).mean() < 2 * sb + 0.02


def test_a_group_with_fewer_than_two_seeds_takes_the_pooled_spread():
    rows = six_table()
    rows = [r for r in rows if not (r["k"] == 50 and r["seed"] > 0)]  # k = 50: one seed
    lay = O.claim_layout(rows, 6, REDUCED)
    (part,) = lay.parts
    assert O.spreads(lay)[(part.b, "episodic_return")] == dict(lay.sd)["episodic_return"]


def test_a_group_at_a_bound_takes_the_pooled_spread_and_every_mean_stays_in_range():
    """k = 10 at a success rate of 1 in every seed (no spread seen: the bound hides it) and k = 50
    near 0.9: the rung's means would put k = 10 above 1 at twice the threshold; they move the least
    that keeps both inside [0, 1], the effect kept, and k = 10 is drawn with the pooled spread."""
    rows = [
        {**r, "episodic_return": 1.0, "success_rate": 1.0}
        if r["k"] == 10
        else {**r, "episodic_return": r["episodic_return"] + 0.6, "success_rate": r["episodic_return"] + 0.6}
        for r in six_table()
    ]
    lay = O.claim_layout(rows, 6, REDUCED)
    (part,) = lay.parts
    assert dict(lay.group_sd[part.a])["episodic_return"] == 0.0
    assert O.spreads(lay)[(part.a, "episodic_return")] == dict(lay.sd)["episodic_return"] > 0
    for s in (-1.0, 0.0, 1.0, 1.5):
        mu = O.means(lay, [s])
        ma, mb = mu[(part.a, "episodic_return")][0], mu[(part.b, "episodic_return")][0]
        assert 0.0 <= mb <= ma <= 1.0 and math.isclose(ma - mb, O.raw_effects(lay, [s])[0, 0]), (s, ma, mb)
    assert math.isclose(O.means(lay, [1.5])[(part.a, "episodic_return")][0], 1.0)  # moved down to the bound


def test_the_worst_case_over_part_positions():
    lay = O.claim_layout(six_table(), 6, REDUCED)
    w = O.worst_case(O.with_seeds(lay, 5), 3000, seed=1)
    at0 = O.simulate(O.with_seeds(lay, 5), [0.0], 3000, seed=1)[0]["holds"]
    assert set(w["by_part"]) == {"(a)"} and w["part"] == "(a)"
    assert abs(w["holds"] - at0) < 0.015  # one part: its chance at the threshold
    # one part against the others clearly true (s = S_TRUE) is the least favourable position
    s = np.full((1, 1), 0.0)
    assert O._per_part(lay, s).shape == (1, 1) and O._per_part(lay, [0.0, 1.0]).shape == (2, 1)
    with pytest.raises(ValueError, match="2 columns for 1 parts"):
        O._per_part(lay, np.zeros((1, 2)))


@pytest.fixture(scope="module")
def layouts():
    """{rung: {claim: Layout}} of the reduced and extended bundles' decision tables."""
    import tempfile

    from fb_core.analysis.claims import results_rows
    from fb_core.experiments.store import RunStore
    from fb_core.results.bundle import import_bundle
    from fb_core.results.golden import BUNDLE_DIR

    tables = {}
    for rung in ("reduced", "extended"):
        with tempfile.TemporaryDirectory() as tmp:
            store = RunStore(Path(tmp) / "runs")
            import_bundle(BUNDLE_DIR / f"{rung}.tar.gz", store)
            tables[rung] = results_rows(store, rung)
    return O.layouts_by_rung(tables)


def test_the_pooled_model_reproduces_the_pages_earlier_numbers(layouts):
    """Under "pooled" the draws are those of the page until issue 40 (recorded at 5 seeds from that
    code, 2,000 tables per point, the page's seeds)."""
    strong = O.strongest_layouts(layouts)
    before = {
        4: ((0.000, 0.084), (0.001, 0.021), (0.003, 0.003)),
        11: ((0.000, 0.117), (0.013, 0.004), (0.280, 0.000)),
        16: ((0.001, 0.182), (0.021, 0.025), (0.174, 0.001)),
    }
    for n, want in before.items():
        got = O.simulate(
            O.with_model(O.with_seeds(strong[n], 5), "pooled"), [-1.0, 0.0, 1.0], O.REPS, seed=1000 * n + 5
        )
        assert [(round(r["holds"], 3), round(r["fails"], 3)) for r in got] == list(want), n


def test_the_worst_case_is_at_least_the_all_parts_null_and_at_most_about_the_level(layouts):
    strong = O.strongest_layouts(layouts)
    reps = 1500
    slack = D.ALPHA + 3 * math.sqrt(D.ALPHA * (1 - D.ALPHA) / reps) + 0.01  # the largest of several parts
    for n in (4, 8, 9, 14):  # multi-part claims of 2 to 10 parts
        lay = O.with_seeds(strong[n], 5)
        w = O.worst_case(lay, reps, seed=n)
        at0 = O.simulate(lay, [0.0], reps, seed=n)[0]["holds"]
        assert len(lay.parts) > 1 and set(w["by_part"]) == {p.name for p in lay.parts}
        assert at0 <= w["holds"] + 0.005 and w["holds"] <= slack, (n, at0, w)
        assert w["holds"] == max(w["by_part"].values()) and w["part"] in w["by_part"]
    capped = next(lay for lays in layouts.values() for lay in lays.values() if lay.cap)
    assert O.worst_case(capped, 200)["holds"] == 0.0


def test_the_simulation_decides_as_the_rule_under_the_pages_model_at_the_worst_cases_positions(layouts):
    """The vectorised decision equals claims.judge_results on the same simulated tables, with each
    group's own spread and the rung's means, at s = 0 and with one part at its threshold and the
    others clearly true."""
    strong = O.strongest_layouts(layouts)
    for n, lay in strong.items():
        lay = O.with_seeds(lay, 5)
        P = len(lay.parts)
        positions = [0.0] + ([[O.S_TRUE if i else 0.0 for i in range(P)]] if P > 1 else [])
        for s in positions:
            for verdict, h, f in O.simulate_tables(lay, s, 6, seed=n):
                assert verdict == O.verdict_of(h, f), (n, s)


def test_the_pages_table_has_the_worst_case_for_every_claim(layouts):
    rows = O.oc_table(layouts, reps=150, extra_seeds=(5,))
    assert {r["claim"] for r in rows} == set(CONTINUOUS_CLAIMS)
    for r in rows:
        cell = r[O.WORST].split()
        assert 0.0 <= float(cell[0]) <= 1.0 and set(r) == {
            "claim",
            "layout",
            "seeds",
            "s = -1: holds / not",
            "s = 0: holds / not",
            "s = +1: holds / not",
            O.WORST,
        }
    assert "own spread" in O.MODEL_TEXT["own"] and set(O.MODEL_TEXT) == set(O.MODELS)
