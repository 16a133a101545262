"""The claims' rules (fb_core.analysis.decide, verdicts, claims).

- The statistics: paired and Welch intervals against scipy, the error floor (identical seeds
  are not certainty), the decision regions, Holm against a direct step-down, the power
  formula against a simulation of the rule.
- The operating characteristic: a true effect beyond the threshold in the claim's direction
  converges to "holds" as seeds grow, one against it to "does not hold", and no effect size
  flips between the two; at the threshold "holds" stays at the level.
- The committed bundles: their exported decision table alone gives the page's verdicts; the
  golden file (results/verdicts.json) is up to date; tables crafted so the data clearly go
  against claims 6, 8, 10 and 13 give "does not hold" at the bundles' budgets; null tables (k
  labels shuffled within strata) give "holds" at most at the stated level for every claim.
- Synthetic tables: every rule can hold, fail (at any budget) and be inconclusive; partial
  tables make the claims that need a missing metric "not testable", naming it; CSV and CLI.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import cli
from fb_core.analysis import claims as C
from fb_core.analysis import decide as D
from fb_core.analysis.stats import proportion_ci, success_ci, welch
from fb_core.analysis.tables import export_results, read_results
from fb_core.analysis.verdicts import (FAILS, HOLDS, INCONCLUSIVE, NOT_TESTABLE, OVERLAP, TOO_FEW_SEEDS,
                                       TOO_FEW_SETTINGS, VACUOUS, VERDICTS, rules_hash)
from fb_core.experiments.profiles import REDUCED

DATA = Path(__file__).parent / "data" / "reduced_results.csv"
PAPER = C.paper_updates()
ALPHA = D.ALPHA


# ------------------------------------------------------------------------------ statistics
def _rows(metric, values, seeds=None, **kw):
    return [{metric: v, "seed": s, "eval_episodes": 50, **kw}
            for v, s in zip(values, seeds if seeds is not None else range(len(values)))]


def test_paired_and_welch_intervals_match_scipy_when_the_floor_does_not_bind():
    a, b = [0.31, 0.52, 0.74, 0.41], [0.12, 0.45, 0.33, 0.05]
    s = D.compare(_rows("spectral_entropy", a), _rows("spectral_entropy", b), "spectral_entropy", paired=True)
    ref = stats.ttest_rel(a, b).confidence_interval(D.LEVEL)
    assert s["paired"] and not s["floored"]
    assert math.isclose(s["lower"], ref.low, rel_tol=1e-9) and math.isclose(s["upper"], ref.high, rel_tol=1e-9)
    ref = stats.ttest_ind(a, b, equal_var=False).confidence_interval(D.LEVEL)
    for seeds_b in ([5, 6, 7, 8], None):  # different seeds, or the rules' default (unpaired: PAIRED is False)
        s = D.compare(_rows("spectral_entropy", a), _rows("spectral_entropy", b, seeds=seeds_b), "spectral_entropy")
        assert not s["paired"] and math.isclose(s["lower"], ref.low, rel_tol=1e-9)
    w = welch(a, b)  # the descriptive Welch of stats, at the same level
    assert math.isclose(w["lower"], ref.low, rel_tol=1e-9)
    # log metrics are compared as ratios
    s = D.compare(_rows("bellman_error", [2.0, 4.0, 3.0]), _rows("bellman_error", [1.0, 1.5, 1.2]), "bellman_error")
    ref = stats.ttest_ind(np.log([2.0, 4.0, 3.0]), np.log([1.0, 1.5, 1.2]), equal_var=False).confidence_interval(D.LEVEL)
    assert s["log"] and math.isclose(s["lower"], ref.low, rel_tol=1e-9)


def test_identical_seeds_are_not_certainty_the_evaluation_error_floors_the_standard_error():
    s = D.compare(_rows("episodic_return", [0.22] * 3), _rows("episodic_return", [0.20] * 3), "episodic_return")
    assert s["floored"] and s["se"] > 0.03  # about the binomial error of 50-episode rates
    assert D.decide(s, "greater", 0.05)[0] == D.UNDECIDED
    # the crafted claim-6 table of the issue: k = 10 at 0.22 x 3 against k = 50 at 0.20 x 3 is not "holds"
    rows = [_row(k, sd, ret={1: 0.05, 10: 0.22, 50: 0.20}[k]) for k in (1, 10, 50) for sd in (0, 1, 2)]
    assert judge(rows)[6]["verdict"] != HOLDS
    # coverage at its ceiling everywhere cannot fail: vacuous, not "holds"
    cov = [_row(k, sd, env="large-maze", cov=1.0) for k in (1, 3, 10) for sd in (0, 1, 2)]
    assert judge(cov + rows)[13]["verdict"] == VACUOUS
    # a success rate of 0 everywhere says nothing about "k improves return"
    zero = [_row(k, sd, ret=0.0) for k in (1, 10) for sd in (0, 1, 2)]
    res = judge(zero)[5]
    assert res["verdict"] == INCONCLUSIVE and "not informative" in res["reason"]


@pytest.mark.parametrize("kind, lower, upper, margin, expected", [
    ("greater", 0.2, 0.5, 0.1, "for"), ("greater", -0.3, 0.05, 0.1, "against"), ("greater", 0.0, 0.2, 0.1, "undecided"),
    ("no_gain", -0.3, 0.05, 0.1, "for"), ("no_gain", 0.2, 0.5, 0.1, "against"), ("no_gain", 0.0, 0.2, 0.1, "undecided"),
    ("equivalent", -0.05, 0.05, 0.1, "for"), ("equivalent", 0.15, 0.3, 0.1, "against"),
    ("equivalent", -0.3, -0.15, 0.1, "against"), ("equivalent", 0.05, 0.15, 0.1, "undecided"),
])
def test_decision_regions(kind, lower, upper, margin, expected):
    assert str(D.region(kind, lower, upper, margin)) == expected


def test_p_values_agree_with_the_interval_rule():
    rng = np.random.default_rng(1)
    for kind in D.KINDS:
        for _ in range(200):
            diff, se, df, m = rng.normal(0, 1), rng.uniform(0.1, 1), rng.integers(1, 8), rng.uniform(0.1, 1)
            q = stats.t.ppf(1 - ALPHA, df)
            out = str(D.region(kind, diff - q * se, diff + q * se, m))
            pf, pa = D.p_values(kind, diff, se, df, m)
            assert (out == "for") == (pf < ALPHA) and (out == "against") == (pa < ALPHA), (kind, diff, se, df, m)


def test_holm_matches_a_direct_step_down():
    rng = np.random.default_rng(2)
    for _ in range(300):
        p = rng.uniform(0, 0.06, size=rng.integers(1, 6))
        order = np.argsort(p)
        expect = np.zeros(p.size, bool)
        for i, j in enumerate(order):
            if p[j] < ALPHA / (p.size - i):
                expect[j] = True
            else:
                break
        assert (D.holm(p) == expect).all()


def test_the_power_formula_agrees_with_a_simulation_of_the_rule():
    for kind, effect, sd, m in (("greater", 0.2, 0.1, 0.05), ("no_gain", 0.0, 0.1, 0.05),
                                ("equivalent", 0.0, 0.1, 0.1), ("equivalent", 0.3, 0.1, 0.1)):
        for n in (3, 5, 10):
            p = D.decision_probability(kind, effect, sd, m, n)
            oc = D.operating_characteristic(kind, m, sd, [effect], seeds=(n,), reps=20000)[0]
            assert abs(p - (1 - oc["inconclusive"])) < 0.02, (kind, effect, n, p, oc)
    need = D.seeds_for_decision("greater", 0.2, 0.1, 0.05)
    assert D.decision_probability("greater", 0.2, 0.1, 0.05, need) >= 0.8 > \
        D.decision_probability("greater", 0.2, 0.1, 0.05, need - 1)
    assert D.seeds_for_decision("greater", 0.05, 0.1, 0.05) is None  # at the threshold: never


# ------------------------------------------------------------------ operating characteristic
@pytest.mark.parametrize("kind", D.KINDS)
def test_a_true_effect_converges_to_one_decision_and_none_flips(kind):
    """Margin 1, spread 1 per seed: effects on the claim's side of the threshold go to holds as
    seeds grow, effects on the other side to does not hold; no effect has P(holds) > 1/2 at one
    number of seeds and P(does not hold) > 1/2 at another; at the threshold "holds" stays at
    the level whatever the seeds."""
    effects = np.linspace(-3, 3, 25)
    oc = D.operating_characteristic(kind, 1.0, 1.0, effects, seeds=(3, 10, 40), reps=3000)
    near = {"equivalent": lambda e: abs(abs(e) - 1) < 0.6}.get(kind, lambda e: abs(e - 1) < 0.6)
    at = lambda e, n: next(r for r in oc if r["seeds"] == n and abs(r["effect"] - e) < 1e-9)  # noqa: E731
    holds_side = {"greater": lambda e: e > 1, "no_gain": lambda e: e < 1, "equivalent": lambda e: abs(e) < 1}[kind]
    for e in effects:
        if near(e):
            continue  # near the threshold convergence is slow (the effect is small against the spread)
        win = "holds" if holds_side(e) else "fails"
        ps = [at(e, n)[win] for n in (3, 10, 40)]
        assert ps[-1] > 0.9 and ps[0] <= ps[1] + 0.02 <= ps[2] + 0.04, (kind, e, ps)
    for e in effects:
        h = max(at(e, n)["holds"] for n in (3, 10, 40))
        f = max(at(e, n)["fails"] for n in (3, 10, 40))
        assert not (h > 0.5 and f > 0.5), (kind, e, h, f)
    for edge in ((1.0,) if kind != "equivalent" else (1.0, -1.0)):
        row = D.operating_characteristic(kind, 1.0, 1.0, [edge], seeds=(3, 10, 40), reps=6000)
        assert all(r["holds"] <= ALPHA + 0.01 for r in row), row


# ----------------------------------------------------------------------- synthetic tables
def _row(k, seed, *, env="four-rooms", obs="state", gamma=0.95, d=50, steps=5000, ret=0.0, cov=0.5, be=1.0,
         nbe=0.5, sr=5.0, ent=0.6):
    return {"env": env, "obs": obs, "k": k, "gamma": gamma, "d": d, "seed": seed, "steps": steps,
            "env_steps": (steps + 1000) * k, "eval_episodes": 50, "episodic_return": ret, "success_rate": ret,
            "coverage": cov, "bellman_error": be, "normalized_bellman_error": nbe, "stable_rank": sr,
            "spectral_entropy": ent, "effective_horizon": 1 / (1 - gamma ** (1 / k))}


#: The reduced profile's points (slices of studies k, k_x_d, k_x_gamma, coverage).
POINTS = ([dict(k=k) for k in (1, 3, 10, 50)] + [dict(k=1, d=25), dict(k=1, d=100)]
          + [dict(k=1, gamma=0.999), dict(k=10, gamma=0.999), dict(k=10, gamma=0.99)])
COVER = [dict(k=k, env="large-maze") for k in (1, 3, 10, 50)]


def table(fn, seeds=(0, 1, 2, 3, 4), steps=5000, noise=0.0, rng=None, extra_slices=False) -> list:
    """One row per point and seed; fn(point) -> metric overrides (means); Gaussian noise of sd
    `noise` (relative for the positive metrics) added per run."""
    rng = rng or np.random.default_rng(0)
    pts = list(POINTS)
    if extra_slices:  # a second slice with k = 1, 3, 10, 50 (d = 100) for claim 10
        pts += [dict(k=k, d=100) for k in (3, 10, 50)]
    rows = []
    for p in pts + COVER:
        for s in seeds:
            m = {"ret": 0.3, "cov": 0.5, "be": 1.0, "nbe": 0.5, "sr": 5.0, "ent": 0.6, **fn(p)}
            if noise:
                m = {"ret": float(np.clip(m["ret"] + noise * rng.standard_normal(), 0, 1)),
                     "cov": float(np.clip(m["cov"] + noise * rng.standard_normal(), 0, 1)),
                     **{key: m[key] * float(np.exp(noise * rng.standard_normal())) for key in ("be", "nbe", "sr")},
                     "ent": float(np.clip(m["ent"] + noise * rng.standard_normal(), 0, 1))}
            rows.append(_row(seed=s, steps=steps, **p, **m))
    return rows


def judge(rows, profile=REDUCED, power=True) -> dict:
    return {c["claim"]: c for c in C.judge_results(rows, profile, power=power)}


def paper_world(p):
    """Every claim of the paper true, clearly (k = 10 best, k = 50 worse, gamma 0.999 poor ...)."""
    k, g, d = p["k"], p.get("gamma", 0.95), p.get("d", 50)
    ret = {1: 0.05, 3: 0.5, 10: 0.9, 50: 0.4}[k]
    if g == 0.999:
        ret = 0.05 if k == 1 else 0.3
    if g == 0.99:
        ret = 0.15  # k = 10 at 0.99 (horizon 995) below k = 50 at 0.95 (horizon 975)
    if p.get("env") == "large-maze":
        return {"cov": 0.8}
    return {"ret": ret, "be": (1 + d / 50) * (10.0 if g == 0.999 else 1.0) / (1 + 0.01 * k),
            "nbe": (0.5 / k) * (0.2 if g == 0.999 else 1.0), "sr": 10.0 / k * (0.3 if g == 0.999 else 1.0),
            "ent": 0.8 - 0.05 * k ** 0.5}


def anti_world(p):
    """Every claim clearly false (k = 1 best, d helps, gamma 0.999 good, coverage varies)."""
    k, g, d = p["k"], p.get("gamma", 0.95), p.get("d", 50)
    if p.get("env") == "large-maze":
        return {"cov": 0.2 + 0.01 * k}
    ret = {1: 0.9, 3: 0.6, 10: 0.2, 50: 0.95}[k] if d == 50 else 0.9 + 0.001 * d / 100
    if d == 25:
        ret = 0.2
    if g > 0.95:
        ret = 0.95
    return {"ret": ret, "be": 1.0 / (d / 50) * (0.1 if g == 0.999 else 1.0) * k, "nbe": 0.1 * k * (3 if g == 0.999 else 1),
            "sr": 1.0 * k * (3 if g == 0.999 else 1), "ent": 0.2 + 0.01 * k}


def test_every_rule_can_hold():
    rows = table(paper_world, noise=0.01, extra_slices=True)
    res = judge(rows)
    for n in (4, 5, 6, 7, 8, 9, 10, 11, 13):
        assert res[n]["verdict"] == HOLDS, (n, res[n]["evidence"])
    assert res[12]["verdict"] == NOT_TESTABLE  # no image runs
    img = rows + [_row(k, s, obs="pixels", ret=0.05 if k == 1 else 0.8 + 0.01 * s) for k in (1, 10) for s in (0, 1, 2)]
    assert judge(img)[12]["verdict"] == HOLDS


@pytest.mark.parametrize("steps", [3000, 15_000, PAPER])
def test_every_rule_can_fail_at_every_budget_and_says_its_budget(steps):
    res = judge(table(anti_world, noise=0.01, steps=steps, extra_slices=True))
    for n in (4, 5, 6, 7, 8, 9, 10, 11, 13):
        assert res[n]["verdict"] == FAILS, (n, res[n]["evidence"])
        assert "decided against" in res[n]["evidence"]  # the failing part is named
        assert res[n]["budget_text"].startswith(f"at {steps:,} updates per run")
        assert f"at {steps:,} updates" in res[n]["evidence"]


def test_a_flat_trend_fails_a_lowers_or_raises_part():
    res = judge(table(lambda p: {}, noise=0.01))  # no effect anywhere, tiny noise
    for n in (4, 8, 9):
        assert res[n]["verdict"] == FAILS, (n, res[n]["evidence"])


def test_every_rule_can_be_inconclusive():
    one = judge(table(paper_world, seeds=(0,)))
    for n in (4, 5, 7, 9, 11):
        assert one[n]["verdict"] == INCONCLUSIVE and one[n]["reason"] == TOO_FEW_SEEDS, (n, one[n]["evidence"])
    noisy = judge(table(paper_world, seeds=(0, 1), noise=0.5, rng=np.random.default_rng(3), steps=PAPER))
    assert any(noisy[n]["verdict"] == INCONCLUSIVE and noisy[n]["reason"] == OVERLAP for n in (4, 5, 7, 9, 11))
    one_slice = judge(table(paper_world, noise=0.01))  # claim 10 holds on one slice only
    assert one_slice[10]["verdict"] == INCONCLUSIVE and one_slice[10]["reason"] == TOO_FEW_SETTINGS
    # an undecided part says how many seeds a decision would need
    parts = [p for c in noisy.values() for p in c["parts"] if p["reason"] == OVERLAP]
    assert parts and all(p["seeds_needed"] is None or p["seeds_needed"] >= 2 for p in parts)
    assert any("seeds per group would give an 80 % chance" in p["text"] for p in parts)


def test_claim10_fails_when_a_k_outside_the_region_is_clearly_better():
    def k50_best(p):
        return {"ret": {1: 0.05, 3: 0.3, 10: 0.5, 50: 0.95}[p["k"]]} if p.get("gamma", 0.95) == 0.95 else {}

    res = judge(table(k50_best, noise=0.01, extra_slices=True))[10]
    assert res["verdict"] == FAILS and "k=50" in res["evidence"]


def test_claim5_is_the_prespecified_k10_against_k1_not_the_best_k():
    def k3_best(p):
        return {"ret": {1: 0.1, 3: 0.9, 10: 0.1, 50: 0.1}[p["k"]]} if p.get("gamma", 0.95) == 0.95 else {"ret": 0.0}

    res = judge(table(k3_best, noise=0.01))
    assert res[5]["verdict"] != HOLDS and res[5]["parts"][0]["a"] == "k=10"


def test_every_continuous_verdict_carries_its_budget():
    res = judge(table(paper_world, noise=0.01))
    for n in range(4, 14):
        b = res[n]["budget"]
        assert {"updates", "paper_updates", "paper_seeds", "base_env_steps", "seeds", "statistic", "level"} <= set(b), n
        assert b["paper_updates"] == PAPER and res[n]["verdict"] in VERDICTS
    assert res[5]["budget"]["base_env_steps"]["10"] == 10 * 6000 and res[5]["budget"]["seeds"]["k=1"] == 5


# --------------------------------------------------------------------- the committed bundles
@pytest.fixture(scope="module")
def bundles(tmp_path_factory):
    """{profile: (decision table, page verdicts)} of every committed bundle of a whole rung,
    each imported into its own temporary store (a slice of a long rung is judged with its rung,
    once every slice is committed; the golden file keeps each slice's verdicts on its own)."""
    from fb_core.analysis.golden import committed_bundles
    from fb_core.results.bundle import import_bundle, read_bundle
    from fb_core.experiments.store import RunStore

    out = {}
    for path in committed_bundles():
        manifest = read_bundle(path)[0]
        if manifest.get("slice"):
            continue
        profile = manifest["profile"]
        store = RunStore(tmp_path_factory.mktemp(profile) / "runs")
        report = import_bundle(path, store)
        assert not report.stale, report.stale
        out[profile] = (C.results_rows(store, profile), C.continuous_claims(store, profile))
    assert {"reduced", "extended"} <= set(out)
    return out


def _key(vs):
    return [(v["claim"], v["verdict"], v["reason"], [(p["part"], p["outcome"]) for p in v["parts"]]) for v in vs]


def test_the_exported_decision_table_alone_gives_the_page_verdicts(bundles, tmp_path):
    for profile, (rows, page) in bundles.items():
        path = tmp_path / f"{profile}.csv"
        export_results(rows, path)
        back = read_results(path)
        assert {r["claim"] for r in back} == set(range(4, 14)) and {r["profile"] for r in back} == {profile}
        assert {r["rules_hash"] for r in back} == {rules_hash()}
        assert _key(C.judge_results(back)) == _key(page), profile  # no --profile: the table names it


def test_the_golden_file_holds_the_verdicts_of_every_committed_bundle():
    from fb_core.analysis.golden import golden_differences

    diffs = golden_differences()
    assert diffs == [], ("results/verdicts.json is out of date; if the rule change is meant, run "
                         "`python cli.py claims --write-golden` and commit it with the reason: " + "; ".join(diffs))


def _edit(rows, fn):
    out = []
    for r in rows:
        r = dict(r)
        fn(r)
        out.append(r)
    return out


def _ret(r, value):
    r["episodic_return"] = r["success_rate"] = float(np.clip(value + 0.01 * r["seed"], 0, 1))


AGAINST_TABLES = {
    6: lambda r: _ret(r, 0.9 if r["k"] == 50 else 0.2) if r["env"] == "four-rooms" and r["k"] in (10, 50) else None,
    8: lambda r: _ret(r, 0.9 if r["gamma"] == 0.999 else 0.1) if r["env"] == "four-rooms" and r["k"] == 10 else None,
    10: lambda r: _ret(r, 0.05 + 0.018 * r["k"]) if r["env"] == "four-rooms" else None,
    13: lambda r: r.update(coverage=(0.3 if r["k"] == 1 else 0.9) + 0.01 * r["seed"]) if r["env"] == "large-maze" else None,
}


@pytest.mark.parametrize("claim", sorted(AGAINST_TABLES))
def test_tables_crafted_against_the_claim_do_not_hold_at_the_bundles_budgets(bundles, claim):
    for profile, (rows, _) in bundles.items():
        res = judge(_edit(rows, AGAINST_TABLES[claim]), None)[claim]
        assert res["verdict"] == FAILS, (profile, claim, res["evidence"])
        assert res["budget_text"] and "updates per run" in res["budget_text"]


def _shuffled(rows, rng):
    """k labels permuted within strata (claim, env, obs, gamma, d): no effect of k by construction."""
    strata = {}
    for i, r in enumerate(rows):
        strata.setdefault((r["claim"], r["env"], r["obs"], r["gamma"], r["d"]), []).append(i)
    out = [dict(r) for r in rows]
    for idx in strata.values():
        ks = [rows[i]["k"] for i in idx]
        rng.shuffle(ks)
        for i, k in zip(idx, ks):
            out[i]["k"] = k
            out[i]["effective_horizon"] = 1 / (1 - out[i]["gamma"] ** (1 / k))
    return out


def test_null_tables_hold_at_most_at_the_stated_level(bundles):
    """Shuffled k labels: for every claim whose parts say "greater" (all but 13) "holds" stays
    at or under the level (one-sided 2.5 % per part) with binomial slack. Claim 13 is an
    equivalence, which a table without any k effect satisfies; its null is an effect AT the
    threshold: the k = 1 coverage moved by the threshold, where "holds" must stay at the level
    too."""
    reps = 150
    slack = lambda n: ALPHA * n + 3 * math.sqrt(ALPHA * (1 - ALPHA) * n) + 1  # noqa: E731
    for profile, (rows, _) in bundles.items():
        rng = np.random.default_rng(0)
        counts = {n: 0 for n in range(4, 14)}
        for _ in range(reps):
            res = judge(_shuffled(rows, rng), None, power=False)
            for n in counts:
                counts[n] += res[n]["verdict"] == HOLDS
        assert all(counts[n] <= slack(reps) for n in range(4, 13)), (profile, counts)
        # claim 13 at its threshold: each seed's k = 1 coverage 0.10 above the seed's k = 10 coverage
        ref = {(r["seed"]): r["coverage"] for r in rows if r["claim"] == 13 and r["k"] == 10}
        held = 0
        for i in range(reps):
            r2 = np.random.default_rng(1000 + i)
            edited = _edit(rows, lambda r: r.update(coverage=min(1.0, ref[r["seed"]] + 0.10 + 0.03 * r2.standard_normal()))
                           if r["claim"] == 13 and r["k"] != 10 else None)
            held += judge(edited, None, power=False)[13]["verdict"] == HOLDS
        assert held <= slack(reps), (profile, held)


# -------------------------------------------------------------------- partial tables, CSV, CLI
def _write(path, header, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def test_a_partial_table_makes_the_claims_that_need_a_missing_metric_not_testable(tmp_path, capsys):
    """As another FB implementation's table: success rates at k 1 and 10, three seeds, no
    diagnostics and no coverage."""
    path = tmp_path / "mm.csv"
    header = ["env", "obs", "k", "gamma", "d", "seed", "steps", "episodic_return", "success_rate"]
    _write(path, header, [["four-rooms", "state", k, 0.95, 50, s, 5000, v, v]
                          for k, vals in ((1, (0.04, 0.06, 0.1)), (10, (0.5, 0.62, 0.55))) for s, v in enumerate(vals)])
    assert cli.main(["claims", "--results", str(path), "--json"]) == 0
    out = {c["claim"]: c for c in json.loads(capsys.readouterr().out)}
    assert out[5]["verdict"] == HOLDS
    for n, col in ((4, "stable_rank"), (9, "bellman_error"), (13, "coverage"), (8, "bellman_error")):
        assert out[n]["verdict"] == NOT_TESTABLE and repr(col) in out[n]["evidence"], (n, out[n])


def test_success_intervals_stay_inside_0_1():
    for s, n in ((0, 50), (1, 50), (50, 50), (3, 100)):
        lo, hi = proportion_ci(s, n)
        assert 0.0 <= lo <= s / n <= hi <= 1.0
    ci = success_ci([0.0, 0.02, 0.0], 50)
    assert ci["ci_low"] >= 0 and ci["episodes"] == 150


def test_export_then_judge_gives_the_store_verdicts(tmp_path):
    from fb_core.experiments import SYNTHETIC_BACKEND, RunStore, sweep

    from test_store import tiny_profile

    prof = tiny_profile()
    store = RunStore(tmp_path / "runs")
    sweep(prof, store=store, backend=SYNTHETIC_BACKEND, progress=False)
    from_store = C.continuous_claims(store, prof, backend=SYNTHETIC_BACKEND)
    path = tmp_path / "r.csv"
    export_results(C.results_rows(store, prof, backend=SYNTHETIC_BACKEND), path)
    from_csv = C.judge_results(read_results(path), prof)
    assert _key(from_store) == _key(from_csv)
    rows = read_results(DATA)  # a table without the optional columns reads back to itself
    export_results(rows, tmp_path / "again.csv")
    assert read_results(tmp_path / "again.csv") == rows


def test_cli_judges_a_results_table(capsys):
    assert cli.main(["claims", "--results", str(DATA), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [c["claim"] for c in out] == list(range(4, 14))
    assert all({"claim", "verdict", "evidence", "budget"} <= set(c) and c["verdict"] in VERDICTS for c in out)


@pytest.mark.parametrize("edit, needle", [
    (lambda h, r: (h[1:], [x[1:] for x in r]), "missing column 'env'"),
    (lambda h, r: (h, [r[0], [*r[1][:2], "three", *r[1][3:]]]), "row 2, column 'k'"),
    (lambda h, r: (h, [["moon", *r[0][1:]], r[1]]), "row 1, column 'env': unknown env 'moon'"),
    (lambda h, r: (h, [r[0], [*r[1][:-1], "nan?"]]), "row 2, column"),
])
def test_a_malformed_table_exits_2_naming_row_and_column(tmp_path, capsys, edit, needle):
    with open(DATA, newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = edit(rows[0], rows[1:3])
    bad = tmp_path / "bad.csv"
    _write(bad, header, body)
    assert cli.main(["claims", "--results", str(bad)]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1, err


def test_cli_exports_the_decision_table_and_refuses_an_unwritable_path(tmp_path, capsys, monkeypatch):
    import fb_core.analysis.claims_discrete as cd

    monkeypatch.setattr(cd, "discrete_claims", lambda settings: [
        {"claim": n, "verdict": "holds", "evidence": "exact"} for n in (1, 2, 3)])
    out = tmp_path / "sub" / "r.csv"
    assert cli.main(["claims", "--profile", "reduced", "--runs-dir", str(tmp_path / "runs"),
                     "--export-results", str(out)]) == 2  # an output file's folder must exist
    assert not out.parent.exists()
    out.parent.mkdir()
    assert cli.main(["claims", "--profile", "reduced", "--runs-dir", str(tmp_path / "runs"),
                     "--export-results", str(out)]) == 0
    assert out.read_text().splitlines()[0].startswith("env,obs,k,gamma,d,seed,steps")
    assert cli.main(["claims", "--results", str(out)]) == 2  # an empty store: no data rows
    assert "no data rows" in capsys.readouterr().err
    assert cli.main(["claims", "--profile", "reduced", "--runs-dir", str(tmp_path / "runs"),
                     "--export-results", "/proc/none/r.csv"]) == 2
    assert cli.main(["claims"]) == 2


# ------------------------------------------------------------------------------- the page
def test_the_claims_page_pieces_from_crafted_verdicts():
    from fb_core.analysis.claims_discrete import CLAIMS
    from fb_core.analysis.claims_report import (COLOURS, budget_html, claim_numbers_html, glance_html, oc_curves,
                                                oc_summary, rules_html, summary_text, vocabulary_html)
    from fb_core.plots.claims import forest, forest_rows, operating_characteristics

    good = C.judge_results(table(paper_world, noise=0.01, extra_slices=True), REDUCED)
    bad = C.judge_results(table(anti_world, noise=0.01, steps=15_000, extra_slices=True), REDUCED)
    by = {"reduced": good, "extended": bad}
    page = glance_html(by, CLAIMS)
    assert page.count("<tr>") == 1 + len(good) and COLOURS[HOLDS] in page and COLOURS[FAILS] in page
    assert "href='#claim-5'" in page and "15,000 updates per run" in page
    text = summary_text(by)
    assert text[0].startswith("On the extended rung (15,000 updates per run)") and "does not hold" in text[0] \
        or "do not hold" in text[0]
    assert "holds" in claim_numbers_html(5, by) and "does not hold" in claim_numbers_html(5, by)
    rows = forest_rows(by, 5)
    assert {r["rung"] for r in rows} == {"reduced", "extended"} and all(
        math.isclose(r["effect_over_threshold"] * r["threshold"], r["effect"]) for r in rows)
    assert forest(rows).axes
    curves = oc_curves(good, seeds=(3, 5), reps=300)
    assert {c["claim"] for c in curves} >= {5, 6, 13} and operating_characteristics(curves).axes
    summ = oc_summary(curves)
    assert {(s["claim"], s["seeds"]) for s in summ} == {(n, s) for n in (5, 6, 13) for s in (3, 5)}
    rules = rules_html()
    assert rules.startswith("<details>") and all(f"<b>Claim {n}.</b>" in rules for n in range(1, 14))
    assert rules_hash() in rules
    assert all(v in vocabulary_html() for v in VERDICTS)
    assert "full (the paper)" in budget_html("reduced") and "10 / 1 / 1" in budget_html("reduced")


def test_every_claim_is_judged_on_the_extended_profiles_points(tmp_path):
    """The extended profile's points reach each claim's rule: on a synthetic store, no
    continuous claim but 12 (no image runs) is 'not testable', and claim 10 has the two
    qualifying slices its rule needs."""
    from dataclasses import replace

    from fb_core.experiments import SYNTHETIC_BACKEND, RunStore, sweep
    from fb_core.experiments.profiles import EXTENDED

    prof = replace(EXTENDED, overrides={"eval_every": 1000, "checkpoint_every": 5000})  # few synthetic rows
    store = RunStore(tmp_path / "runs")
    sweep(prof, store=store, backend=SYNTHETIC_BACKEND, progress=False)
    out = {c["claim"]: c for c in C.continuous_claims(store, prof, backend=SYNTHETIC_BACKEND)}
    assert sorted(out) == list(range(4, 14))
    assert [n for n, c in out.items() if c["verdict"] == NOT_TESTABLE] == [12]
    assert "2 qualifying slice(s)" in out[10]["evidence"]
    # claim 13 on the coverage study only: Large-Maze k 1, 3, 50 against 10 (Maze's study-k runs are not in it)
    assert len(out[13]["parts"]) == 3 and all(p["what"].startswith("large-maze") for p in out[13]["parts"])
