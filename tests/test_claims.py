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
from fb_core.analysis import operating as O
from fb_core.analysis.stats import proportion_ci, success_ci, welch
from fb_core.analysis.tables import export_results, read_results
from fb_core.errors import UsageError
from fb_core.analysis.decide import AT_BOUND
from fb_core.analysis.verdicts import (
    FAILS,
    HOLDS,
    INCONCLUSIVE,
    NOT_TESTABLE,
    OVERLAP,
    TOO_FEW_SEEDS,
    TOO_FEW_SETTINGS,
    VACUOUS,
    VERDICTS,
    rules_hash,
)
from fb_core.experiments.profiles import REDUCED
from fb_core.analysis.registry import CLAIM_NUMBERS, CONTINUOUS_CLAIMS

DATA = Path(__file__).parent / "data" / "reduced_results.csv"
PAPER = C.paper_updates()
ALPHA = D.ALPHA


# ------------------------------------------------------------------------------ statistics
def _rows(metric, values, seeds=None, **kw):
    return [
        {metric: v, "seed": s, "eval_episodes": 50, **kw}
        for v, s in zip(values, seeds if seeds is not None else range(len(values)))
    ]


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
    ref = stats.ttest_ind(np.log([2.0, 4.0, 3.0]), np.log([1.0, 1.5, 1.2]), equal_var=False).confidence_interval(
        D.LEVEL
    )
    assert s["log"] and math.isclose(s["lower"], ref.low, rel_tol=1e-9)


def test_identical_seeds_are_not_certainty_the_evaluation_error_floors_the_standard_error():
    s = D.compare(_rows("episodic_return", [0.22] * 3), _rows("episodic_return", [0.20] * 3), "episodic_return")
    assert s["floored"] and s["se"] > 0.03  # about the binomial error of 50-episode rates
    assert D.decide(s, "greater", 0.05)[0] == D.UNDECIDED
    # the crafted claim-6 table of the issue: k = 10 at 0.22 x 3 against k = 50 at 0.20 x 3 is not "holds"
    # (identical rates, each run's own diagnostics: identical ones too are one run copied, issue 40)
    rows = [
        _row(k, sd, ret={1: 0.05, 10: 0.22, 50: 0.20}[k], be=1.0 + 0.01 * sd) for k in (1, 10, 50) for sd in (0, 1, 2)
    ]
    assert judge(rows)[6].verdict != HOLDS
    # coverage at its ceiling everywhere is a ceiling effect: not informative, never "vacuous" nor "holds"
    cov = [_row(k, sd, env="large-maze", cov=1.0, be=1.0 + 0.01 * sd) for k in (1, 3, 10) for sd in (0, 1, 2)]
    res = judge(cov + rows)[13]
    assert res.verdict == INCONCLUSIVE and res.reason == AT_BOUND
    # a success rate of 0 everywhere says nothing about "k improves return"
    zero = [_row(k, sd, ret=0.0, be=1.0 + 0.01 * sd) for k in (1, 10) for sd in (0, 1, 2)]
    res = judge(zero)[5]
    assert res.verdict == INCONCLUSIVE and "not informative" in res.reason


@pytest.mark.parametrize(
    "kind, lower, upper, margin, expected",
    [
        ("greater", 0.2, 0.5, 0.1, "for"),
        ("greater", -0.3, 0.05, 0.1, "against"),
        ("greater", 0.0, 0.2, 0.1, "undecided"),
        ("no_gain", -0.3, 0.05, 0.1, "for"),
        ("no_gain", 0.2, 0.5, 0.1, "against"),
        ("no_gain", 0.0, 0.2, 0.1, "undecided"),
        ("equivalent", -0.05, 0.05, 0.1, "for"),
        ("equivalent", 0.15, 0.3, 0.1, "against"),
        ("equivalent", -0.3, -0.15, 0.1, "against"),
        ("equivalent", 0.05, 0.15, 0.1, "undecided"),
    ],
)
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
    for kind, effect, sd, m in (
        ("greater", 0.2, 0.1, 0.05),
        ("no_gain", 0.0, 0.1, 0.05),
        ("equivalent", 0.0, 0.1, 0.1),
        ("equivalent", 0.3, 0.1, 0.1),
    ):
        for n in (3, 5, 10):
            p = D.decision_probability(kind, effect, sd, m, n)
            oc = D.operating_characteristic(kind, m, sd, [effect], seeds=(n,), reps=20000)[0]
            assert abs(p - (1 - oc["inconclusive"])) < 0.02, (kind, effect, n, p, oc)
    need = D.seeds_for_decision("greater", 0.2, 0.1, 0.05)
    assert (
        D.decision_probability("greater", 0.2, 0.1, 0.05, need)
        >= 0.8
        > D.decision_probability("greater", 0.2, 0.1, 0.05, need - 1)
    )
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
    for edge in (1.0,) if kind != "equivalent" else (1.0, -1.0):
        row = D.operating_characteristic(kind, 1.0, 1.0, [edge], seeds=(3, 10, 40), reps=6000)
        assert all(r["holds"] <= ALPHA + 0.01 for r in row), row


# ----------------------------------------------------------------------- synthetic tables
def _row(
    k,
    seed,
    *,
    env="four-rooms",
    obs="state",
    gamma=0.95,
    d=50,
    steps=5000,
    ret=0.0,
    cov=0.5,
    be=1.0,
    nbe=0.5,
    sr=5.0,
    ent=0.6,
):
    return {
        "env": env,
        "obs": obs,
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


#: The reduced profile's points (slices of studies k, k_x_d, k_x_gamma, coverage).
POINTS = (
    [dict(k=k) for k in (1, 3, 10, 50)]
    + [dict(k=1, d=25), dict(k=1, d=100)]
    + [dict(k=1, gamma=0.999), dict(k=10, gamma=0.999), dict(k=10, gamma=0.99)]
)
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
                m = {
                    "ret": float(np.clip(m["ret"] + noise * rng.standard_normal(), 0, 1)),
                    "cov": float(np.clip(m["cov"] + noise * rng.standard_normal(), 0, 1)),
                    **{key: m[key] * float(np.exp(noise * rng.standard_normal())) for key in ("be", "nbe")},
                    "sr": max(1.0, m["sr"] * float(np.exp(noise * rng.standard_normal()))),
                    "ent": float(np.clip(m["ent"] + noise * rng.standard_normal(), 0, 1)),
                }
            rows.append(_row(seed=s, steps=steps, **p, **m))
    return rows


def judge(rows, profile=REDUCED, power=True) -> dict:
    return {c.claim: c for c in C.judge_results(rows, profile, power=power)}


def paper_world(p):
    """Every claim of the paper true, clearly (k = 10 best, k = 50 worse, gamma 0.999 poor ...)."""
    k, g, d = p["k"], p.get("gamma", 0.95), p.get("d", 50)
    ret = {1: 0.05, 3: 0.5, 10: 0.9, 50: 0.4}[k]
    if g == 0.999:
        ret = 0.05 if k == 1 else 0.3
    if g == 0.99:
        ret = 0.15  # k = 10 at 0.99 (horizon 995) below k = 50 at 0.95 (horizon 975)
    if p.get("env") == "large-maze":  # a second map (claims 5, 6 and 10 read every map): the same k effect
        return {"cov": 0.8, "ret": ret}
    # nbe: k's reduction grows with gamma (claim 16: k = 1 / k = 10 is 10 at 0.95, 31.6 at 0.999), no d in it
    # (claim 14); ent: gamma 0.999 at k = 1 (stable rank 4.0) keeps less entropy than k = 3 at 0.95 (stable
    # rank 4.33, a comparable compression: claim 15)
    return {
        "ret": ret,
        "be": (1 + d / 50) * (10.0 if g == 0.999 else 1.0) / (1 + 0.01 * k),
        "nbe": (0.5 / k ** (1.5 if g == 0.999 else 1.0)) * (0.2 if g == 0.999 else 1.0),
        "sr": 1.0 + 10.0 / k * (0.3 if g == 0.999 else 1.0),
        "ent": 0.8 - 0.05 * k**0.5 - (0.2 if g == 0.999 else 0.0),
    }


def anti_world(p):
    """Every claim clearly false (k = 1 best, d helps, gamma 0.999 good, coverage varies)."""
    k, g, d = p["k"], p.get("gamma", 0.95), p.get("d", 50)
    if p.get("env") == "large-maze":
        return {"cov": 0.2 + 0.01 * k, "ret": {1: 0.9, 3: 0.6, 10: 0.2, 50: 0.95}[k]}
    ret = {1: 0.9, 3: 0.6, 10: 0.2, 50: 0.95}[k] if d == 50 else 0.9 + 0.001 * d / 100
    if d == 25:
        ret = 0.2
    if g > 0.95:
        ret = 0.95
    # nbe doubles with d (claim 14) and k's effect on it is the same at both gamma (claim 16); at a matched stable
    # rank (k = 3 at 0.95 and k = 1 at 0.999: 3.0) the gamma point keeps more entropy (claim 15)
    return {
        "ret": ret,
        "be": 1.0 / (d / 50) * (0.1 if g == 0.999 else 1.0) * k,
        "nbe": 0.1 * k * (3 if g == 0.999 else 1) * (d / 50),
        "sr": 1.0 * k * (3 if g == 0.999 else 1),
        "ent": 0.2 + 0.01 * k + (0.3 if g == 0.999 else 0.0),
    }


def test_every_rule_can_hold():
    rows = table(paper_world, noise=0.01, extra_slices=True)
    res = judge(rows)
    for n in (4, 5, 6, 7, 8, 9, 10, 11, 13, 14, 15, 16):
        assert res[n].verdict == HOLDS, (n, res[n].evidence)
    assert res[12].verdict == NOT_TESTABLE  # no image runs
    img = rows + [
        _row(k, s, obs="pixels", ret=0.05 if k == 1 else 0.8 + 0.01 * s, be=1.0 + 0.01 * s)  # a run's own
        for k in (1, 10)
        for s in (0, 1, 2)
    ]  # diagnostics (identical ones: a copied run, issue 40)
    assert judge(img)[12].verdict == HOLDS


@pytest.mark.parametrize("steps", [3000, 15_000, PAPER])
def test_every_rule_can_fail_at_every_budget_and_says_its_budget(steps):
    res = judge(table(anti_world, noise=0.01, steps=steps, extra_slices=True))
    for n in (4, 5, 6, 7, 8, 9, 10, 11, 13, 14, 15, 16):
        assert res[n].verdict == FAILS, (n, res[n].evidence)
        assert "decided against" in res[n].evidence  # the failing part is named
        assert res[n].budget_text.startswith(f"at {steps:,} updates per run")
        assert f"at {steps:,} updates" in res[n].evidence


def test_a_flat_trend_fails_a_lowers_or_raises_part():
    res = judge(table(lambda p: {}, noise=0.01))  # no effect anywhere, tiny noise
    for n in (4, 8, 9, 15, 16):
        assert res[n].verdict == FAILS, (n, res[n].evidence)
    assert res[14].verdict == HOLDS, res[14].evidence  # an equivalence: no effect of d is what it says


def test_every_rule_can_be_inconclusive():
    one = judge(table(paper_world, seeds=(0,)))
    for n in (4, 5, 7, 9, 11, 14, 15, 16):
        assert one[n].verdict == INCONCLUSIVE and one[n].reason == TOO_FEW_SEEDS, (n, one[n].evidence)
    noisy = judge(table(paper_world, seeds=(0, 1), noise=0.5, rng=np.random.default_rng(3), steps=PAPER))
    assert any(noisy[n].verdict == INCONCLUSIVE and noisy[n].reason == OVERLAP for n in (4, 5, 7, 9, 11))
    for n in (14, 15, 16):  # an equivalence, a matched comparison and an interaction: each undecided
        assert noisy[n].verdict == INCONCLUSIVE and noisy[n].reason == OVERLAP, (n, noisy[n].evidence)
    one_slice = judge(table(paper_world, noise=0.01))  # claim 10 holds on one slice only
    assert one_slice[10].verdict == INCONCLUSIVE and one_slice[10].reason == TOO_FEW_SETTINGS
    # an undecided part says how many seeds a decision would need
    parts = [p for c in noisy.values() for p in c.parts if p.reason == OVERLAP]
    assert parts and all(p.seeds_needed is None or p.seeds_needed >= 2 for p in parts)
    assert any("seeds per group would give an 80 % chance" in p.text for p in parts)


def test_claim10_fails_when_a_k_outside_the_region_is_clearly_better():
    def k50_best(p):
        return {"ret": {1: 0.05, 3: 0.3, 10: 0.5, 50: 0.95}[p["k"]]} if p.get("gamma", 0.95) == 0.95 else {}

    res = judge(table(k50_best, noise=0.01, extra_slices=True))[10]
    assert res.verdict == FAILS and "k=50" in res.evidence


def test_claim5_is_the_prespecified_k10_against_k1_not_the_best_k():
    def k3_best(p):
        return {"ret": {1: 0.1, 3: 0.9, 10: 0.1, 50: 0.1}[p["k"]]} if p.get("gamma", 0.95) == 0.95 else {"ret": 0.0}

    res = judge(table(k3_best, noise=0.01))
    assert res[5].verdict != HOLDS and res[5].parts[0].a == "k=10"


def test_every_continuous_verdict_carries_its_budget():
    res = judge(table(paper_world, noise=0.01))
    for n in CONTINUOUS_CLAIMS:
        b = res[n].budget
        assert b.paper_seeds == 5 and b.statistic == C.STATISTIC and b.level == 0.95, n
        if res[n].verdict != NOT_TESTABLE:  # an untestable claim judged no runs: its budget has none
            assert b.updates and b.base_env_steps and b.seeds, n
        assert b.paper_updates == PAPER and res[n].verdict in VERDICTS
    assert res[5].budget.base_env_steps["10"] == 10 * 6000 and res[5].budget.seeds["k=1"] == 5


# --------------------------------------------------------------------- the committed bundles
@pytest.fixture(scope="module")
def bundles(tmp_path_factory):
    """{profile: (decision table, page verdicts)} of every committed bundle of a whole rung,
    each imported into its own temporary store (a slice of a long rung is judged with its rung,
    once every slice is committed; the golden file keeps each slice's verdicts on its own)."""
    from fb_core.results.golden import committed_bundles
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
    return [(v.claim, v.verdict, v.reason, [(p.part, p.outcome) for p in v.parts]) for v in vs]


def test_the_exported_decision_table_alone_gives_the_page_verdicts(bundles, tmp_path):
    for profile, (rows, page) in bundles.items():
        path = tmp_path / f"{profile}.csv"
        export_results(rows, path)
        back = read_results(path)
        assert {r["claim"] for r in back} == set(CONTINUOUS_CLAIMS) and {r["profile"] for r in back} == {profile}
        assert {r["rules_hash"] for r in back} == {rules_hash()}
        assert _key(C.judge_results(back)) == _key(page), profile  # no --profile: the table names it


def test_the_golden_file_holds_the_verdicts_of_every_committed_bundle():
    from fb_core.results.golden import golden_differences

    diffs = golden_differences()
    assert diffs == [], (
        "results/verdicts.json is out of date; if the rule change is meant, run "
        "`python cli.py claims --write-golden` and commit it with the reason: " + "; ".join(diffs)
    )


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
    13: lambda r: (
        r.update(
            {
                c: (0.3 if r["k"] == 1 else 0.9) + 0.01 * r["seed"]
                for c in r
                if c == "coverage" or c.startswith(("coverage_at_", "path_coverage_at_", "coverage_agent_at_"))
            }
        )
        if r["env"] != "four-rooms"
        else None
    ),
}  # claim 13: the final coverage and the coverage at each checkpoint, on every map it reads, in both designs


@pytest.mark.parametrize("claim", sorted(AGAINST_TABLES))
def test_tables_crafted_against_the_claim_do_not_hold_at_the_bundles_budgets(bundles, claim):
    for profile, (rows, _) in bundles.items():
        res = judge(_edit(rows, AGAINST_TABLES[claim]), None)[claim]
        assert res.verdict == FAILS, (profile, claim, res.evidence)
        assert res.budget_text and "updates per run" in res.budget_text


def _shuffled(rows, rng):
    """k labels (with their budgets) permuted within strata (claim, env, obs, gamma, d): no effect
    of k by construction."""
    strata = {}
    for i, r in enumerate(rows):
        strata.setdefault((r["claim"], r["env"], r["obs"], r["gamma"], r["d"]), []).append(i)
    out = [dict(r) for r in rows]
    for idx in strata.values():  # a run's label is its k with its budget (claim 13's updates vary with k)
        ks = [(rows[i]["k"], rows[i]["steps"], rows[i].get("env_steps")) for i in idx]
        rng.shuffle(ks)
        for i, (k, steps, env_steps) in zip(idx, ks):
            out[i].update(k=k, steps=steps, env_steps=env_steps)
            out[i]["effective_horizon"] = 1 / (1 - out[i]["gamma"] ** (1 / k))
    seeds = {}  # each new group numbers its seeds 0, 1, ... (one run per point and seed, as the rules require)
    for r in out:
        key = (r["claim"], *(r[c] for c in C.POINT_KEY))
        r["seed"] = seeds[key] = seeds.get(key, -1) + 1
        r["run_id"] = f"{r['run_id']}/claim {r['claim']}"  # relabelled within its claim: no longer the run (issue 40)
    return out


def test_null_tables_hold_at_most_at_the_stated_level(bundles):
    """Shuffled k labels: for every claim whose parts say "greater" and compare k (4-12 and 16,
    the k x gamma interaction) "holds" stays at or under the level (one-sided 2.5 % per part)
    with binomial slack. Claims 13 and 14 are equivalences, which a table without any k (or d)
    effect satisfies; 13's null is an effect AT the threshold: the k = 1 coverage moved by the
    threshold, where "holds" must stay at the level too. Claim 15 compares k > 1 at one gamma
    with k = 1 at another, a contrast across the strata the shuffle keeps: no null here."""
    reps = 150
    slack = lambda n: ALPHA * n + 3 * math.sqrt(ALPHA * (1 - ALPHA) * n) + 1  # noqa: E731
    for profile, (rows, _) in bundles.items():
        rng = np.random.default_rng(0)
        counts = {n: 0 for n in CONTINUOUS_CLAIMS}
        for _ in range(reps):
            res = judge(_shuffled(rows, rng), None, power=False)
            for n in counts:
                counts[n] += res[n].verdict == HOLDS
        assert all(counts[n] <= slack(reps) for n in (*range(4, 13), 16)), (profile, counts)
        # claim 13 at its threshold: each seed's k != 10 coverage 0.10 above the same map's and design's k = 10 seed,
        # in every row of that run (a run carries one set of values in every claim it serves)
        c13 = [r for r in rows if r["claim"] == 13]
        ref = {(r["env"], r.get("design"), r["seed"]): r["coverage"] for r in c13 if r["k"] == 10}
        held = 0
        for i in range(reps):
            r2 = np.random.default_rng(1000 + i)
            new = {
                r["run_id"]: min(1.0, ref[(r["env"], r.get("design"), r["seed"])] + 0.10 + 0.03 * r2.standard_normal())
                for r in c13
                if r["k"] != 10 and (r["env"], r.get("design"), r["seed"]) in ref
            }
            edited = _edit(rows, lambda r: r.update(coverage=new[r["run_id"]]) if r.get("run_id") in new else None)
            held += judge(edited, None, power=False)[13].verdict == HOLDS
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
    _write(
        path,
        header,
        [
            ["four-rooms", "state", k, 0.95, 50, s, 5000, v, v]
            for k, vals in ((1, (0.04, 0.06, 0.1)), (10, (0.5, 0.62, 0.55)))
            for s, v in enumerate(vals)
        ],
    )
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
    store = RunStore(tmp_path / "runs", backend=SYNTHETIC_BACKEND)
    sweep(prof, store=store, progress=False)
    from_store = C.continuous_claims(store, prof)
    path = tmp_path / "r.csv"
    export_results(C.results_rows(store, prof), path)
    from_csv = C.judge_results(read_results(path), prof)
    assert _key(from_store) == _key(from_csv)
    rows = read_results(DATA)  # a table without the optional columns reads back to itself
    export_results(rows, tmp_path / "again.csv")
    assert read_results(tmp_path / "again.csv") == rows


def test_cli_judges_a_results_table(capsys):
    assert cli.main(["claims", "--results", str(DATA), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [c["claim"] for c in out] == list(CONTINUOUS_CLAIMS)
    assert all({"claim", "verdict", "evidence", "budget"} <= set(c) and c["verdict"] in VERDICTS for c in out)


@pytest.mark.parametrize(
    "edit, needle",
    [
        (lambda h, r: (h[1:], [x[1:] for x in r]), "missing column 'env'"),
        (lambda h, r: (h, [r[0], [*r[1][:2], "three", *r[1][3:]]]), "row 2, column 'k'"),
        (lambda h, r: (h, [["moon", *r[0][1:]], r[1]]), "row 1, column 'env': unknown env 'moon'"),
        (lambda h, r: (h, [r[0], [*r[1][:14], "nan?", *r[1][15:]]]), "row 2, column 'coverage'"),
    ],
)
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

    from fb_core.analysis.schema import Verdict

    monkeypatch.setattr(
        cd,
        "discrete_claims",
        lambda settings: [Verdict(claim=n, verdict="holds", reason=None, evidence="exact") for n in (1, 2, 3)],
    )
    out = tmp_path / "sub" / "r.csv"
    assert (
        cli.main(["claims", "--profile", "reduced", "--runs-dir", str(tmp_path / "runs"), "--export-results", str(out)])
        == 2
    )  # an output file's folder must exist
    assert not out.parent.exists()
    out.parent.mkdir()
    assert (
        cli.main(["claims", "--profile", "reduced", "--runs-dir", str(tmp_path / "runs"), "--export-results", str(out)])
        == 0
    )
    assert out.read_text().splitlines()[0].startswith("env,obs,k,gamma,d,seed,steps")
    capsys.readouterr()
    assert cli.main(["claims", "--results", str(out)]) == 0  # an empty store: no data rows, nothing testable (issue 40)
    assert capsys.readouterr().out.count("not testable") == len(CONTINUOUS_CLAIMS)
    assert (
        cli.main(
            [
                "claims",
                "--profile",
                "reduced",
                "--runs-dir",
                str(tmp_path / "runs"),
                "--export-results",
                "/proc/none/r.csv",
            ]
        )
        == 2
    )
    assert cli.main(["claims"]) == 2


# ------------------------------------------------------------------------------- the page
def test_the_claims_page_pieces_from_crafted_verdicts():
    from fb_core.analysis.claims_discrete import CLAIMS
    from fb_core.booktools.claims_html import (
        COLOURS,
        budget_html,
        claim_numbers_html,
        rules_html,
        scorecard_html,
        vocabulary_html,
    )
    from fb_core.analysis.scorecard import scorecard
    from fb_core.plots.claims import operating_characteristics
    from fb_core.plots.forest import forest, forest_rows

    good = C.judge_results(table(paper_world, noise=0.01, extra_slices=True), REDUCED)
    bad = C.judge_results(table(anti_world, noise=0.01, steps=15_000, extra_slices=True), REDUCED)
    by = {"reduced": good, "extended": bad}
    page = scorecard_html(scorecard(by))
    assert page.count("<tr class='why'>") == len(CLAIMS) and COLOURS[HOLDS] in page and COLOURS[FAILS] in page
    assert "href='claims.html#claim-5'" in page and "15,000 updates" in page
    assert "holds" in claim_numbers_html(5, by) and "does not hold" in claim_numbers_html(5, by)
    rows = forest_rows(by, 5)
    assert {r["rung"] for r in rows} == {"reduced", "extended"} and all(
        r["lower"] <= r["effect"] <= r["upper"] for r in rows
    )  # on the claim's own scale
    assert forest(rows).axes
    lays = O.layouts_by_rung(
        {"reduced": [dict(r, profile="reduced") for r in table(paper_world, noise=0.05, extra_slices=True)]}
    )
    curves = O.curves(O.strongest_layouts(lays), seeds=(None, 5), reps=200)
    assert {c["claim"] for c in curves} == set(CONTINUOUS_CLAIMS) and operating_characteristics(curves).axes
    assert {(r["claim"], r["s"]) for r in O.summary(curves)} == {(n, s) for n in CONTINUOUS_CLAIMS for s in (-1, 0, 1)}
    rules = rules_html()
    assert rules.startswith("<details>") and all(f"<b>Claim {n}.</b>" in rules for n in CLAIM_NUMBERS)
    assert rules_hash() in rules
    assert all(v in vocabulary_html() for v in VERDICTS)
    assert "full (the paper)" in budget_html("reduced") and "10 / 1 / 1" in budget_html("reduced")


def test_every_claim_is_judged_on_the_extended_profiles_points(tmp_path):
    """The extended profile's points reach each claim's rule: on a synthetic store, no
    continuous claim but 11 (no horizon-matched pair), 12 (no image runs) and 15 (the synthetic
    stand-in's stable ranks give no match) is 'not testable', and claim 10 has the two
    qualifying slices its rule needs."""
    from dataclasses import replace

    from fb_core.experiments import SYNTHETIC_BACKEND, RunStore, sweep
    from fb_core.experiments.profiles import EXTENDED

    prof = replace(EXTENDED, overrides={"eval_every": 1000, "checkpoint_every": 5000})  # few synthetic rows
    store = RunStore(tmp_path / "runs", backend=SYNTHETIC_BACKEND)
    sweep(prof, store=store, progress=False)
    out = {c.claim: c for c in C.continuous_claims(store, prof)}
    assert sorted(out) == list(CONTINUOUS_CLAIMS)
    # 12: no image runs; 11: the rung has no horizon-matched pair without k = 1 (pairs against k = 1 never decide);
    # 15: the points reach its matching (k = 1 at gamma 0.995 and 0.999 beside k > 1), but the synthetic
    # stand-in's stable rank does not move with gamma (1 + 10 / k), so no k > 1 point has a k = 1 match
    assert [n for n, c in out.items() if c.verdict == NOT_TESTABLE] == [11, 12, 15]
    assert "within a stable-rank ratio of 1.25" in out[15].evidence and "k=1 gamma=0.995" in out[15].evidence
    assert "2 qualifying slice(s)" in out[10].evidence
    # claim 13 as the paper measures it first: Maze's study-k runs at equal updates, k 1 and 50 against 10; the
    # coverage study (Large-Maze k 1, 3, 50 against 10 at equal base steps) a reading beside it
    assert len(out[13].parts) == 2 and all(p.what.startswith("maze") for p in out[13].parts)
    (base,) = [r for name, r in out[13].readings.items() if name.startswith("equal base steps")]
    assert len(base["parts"]) == 3 and all(p.what.startswith("large-maze") for p in base["parts"])


# --------------------------------------------------- tables the rules refuse, and labels that say what happened
@pytest.fixture(scope="module")
def slices(tmp_path_factory):
    """{slice: decision table} of the long rung's slices long-1 (k 1, 10, 50 at 45,000 updates)
    and long-8 (the coverage study), each its runs alone, trained by the synthetic stand-in (the
    mechanics of a slice's reading do not depend on which slices are committed)."""
    from dataclasses import replace

    from fb_core.experiments import SYNTHETIC_BACKEND, InlineExecutor, RunStore, sweep
    from fb_core.experiments.profiles import LONG

    prof = replace(LONG, overrides={"steps": LONG.overrides["steps"], "eval_every": 5000, "checkpoint_every": 45000})
    store = RunStore(tmp_path_factory.mktemp("slices") / "runs", backend=SYNTHETIC_BACKEND)
    out = {}
    for name in ("long-1", "long-8"):
        sweep(prof, None, store, InlineExecutor(), progress=False, log=lambda m: None, slice_name=name)
        out[name] = C.slice_rows(store, prof, name)
    assert all(out.values())
    return out


def _refused(tmp_path, capsys, rows, needle):
    """The CLI refuses the table with exit 2 and one line naming the problem, writing nothing."""
    path = tmp_path / "t.csv"
    export_results(rows, path)
    before = sorted(tmp_path.rglob("*"))
    assert cli.main(["claims", "--results", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and len(err.splitlines()) == 1, err
    assert sorted(tmp_path.rglob("*")) == before
    with pytest.raises(UsageError):
        C.judge_results(rows)
    return err


def test_a_repeated_run_is_refused_not_counted_as_more_seeds(bundles, tmp_path, capsys):
    rows = bundles["reduced"][0]
    five = [r for r in rows if r["claim"] == 5]
    err = _refused(tmp_path, capsys, five * 3, "repeats row 1 within claim 5")
    assert f"run {five[0]['run_id']!r}" in err
    # the decision table without its claim column lists each run once per claim: refused at the first repeat
    _refused(tmp_path, capsys, [{k: v for k, v in r.items() if k != "claim"} for r in rows], "a run counts once")
    # the same point and seed under another run id is the same run counted twice
    twin = [*five, {**five[0], "run_id": "another-implementation-0"}]
    err = _refused(tmp_path, capsys, twin, f"seed {five[0]['seed']} at (env=four-rooms")
    assert f"row {len(twin)}" in err


@pytest.mark.parametrize(
    "column, value, needle",
    [
        ("episodic_return", 1.5, "outside its range [0, 1]"),
        ("success_rate", -0.1, "outside its range [0, 1]"),
        ("coverage", -0.3, "outside its range [0, 1]"),
        ("stable_rank", 0.5, "outside its range [1, inf)"),
        ("spectral_entropy", 1.3, "outside its range [0, 1]"),
        ("bellman_error", 0.0, "outside its range (0, inf)"),
        ("normalized_bellman_error", -2.0, "outside its range (0, inf)"),
    ],
)
def test_a_value_outside_its_metrics_range_is_refused_naming_row_column_and_range(
    bundles, tmp_path, capsys, column, value, needle
):
    rows = [dict(r) for r in bundles["reduced"][0] if r["claim"] in (4, 5, 9, 13)]
    i = next(j for j, r in enumerate(rows) if r.get(column) is not None)
    rows[i][column] = value
    _refused(tmp_path, capsys, rows, f"row {i + 1}, column {column!r}: {value!r} is {needle}")


def test_runs_at_different_budgets_are_never_pooled_nor_compared(bundles, slices, tmp_path, capsys):
    ext, long1 = bundles["extended"][0], slices["long-1"]
    _refused(tmp_path, capsys, ext + long1, "a group is one budget; judge each budget's table on its own")
    # k = 10 at 45,000 updates against k = 50 at 15,000: a comparison across budgets
    six = [r for r in long1 if r["claim"] == 6 and r["k"] != 50] + [r for r in ext if r["claim"] == 6 and r["k"] == 50]
    _refused(tmp_path, capsys, six, "compares k=10 at 45,000 updates with k=50 at 15,000")
    # claim 13's coverage study varies the updates by k (equal base steps): stated per group, not refused (its
    # reading beside the paper's, equal updates on Maze's study-k runs)
    v = {c.claim: c for c in C.judge_results(ext)}[13]
    base = v.evidence.split("reading equal base steps, endpoint metric: ", 1)[1]
    assert "19,000 (k=1)" in base and "380 (k=50)" in base


@pytest.mark.parametrize(
    "cell, needle",
    [
        ("-4", "'eval_episodes': -4 is not a whole number of at least 10"),
        ("0", "'eval_episodes': 0 is not a whole number"),
        ("1", "'eval_episodes': 1 is not a whole number"),
        ("many", "'eval_episodes': 'many' is not a number"),
    ],
)
def test_a_bad_eval_episodes_exits_2(tmp_path, capsys, cell, needle):
    with open(DATA, newline="") as fh:
        rows = list(csv.reader(fh))
    col = rows[0].index("eval_episodes")
    rows[2][col] = cell
    _write(tmp_path / "bad.csv", rows[0], rows[1:])
    assert cli.main(["claims", "--results", str(tmp_path / "bad.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "row 2" in err and len(err.splitlines()) == 1, err


def test_a_file_that_is_not_utf8_text_exits_2_with_one_line(tmp_path, capsys):
    from fb_core.results.golden import committed_bundles

    gz = tmp_path / "bundle.csv"
    gz.write_bytes(committed_bundles()[0].read_bytes())  # a gzip bundle named .csv
    latin = tmp_path / "latin.csv"
    latin.write_bytes(DATA.read_bytes().replace(b"four-rooms", "four-r\xf6oms".encode("latin-1"), 1))
    for path, needle in ((gz, "not UTF-8 text"), (latin, "not UTF-8 text (byte 0xf6")):
        assert cli.main(["claims", "--results", str(path)]) == 2
        err = capsys.readouterr().err.strip()
        assert needle in err and len(err.splitlines()) == 1, err


def test_another_implementations_table_with_its_own_labels_and_only_success_rates(tmp_path, capsys):
    """Unknown text columns are kept, never read; success_rate stands in for episodic_return."""
    path = tmp_path / "jax.csv"
    header = ["env", "obs", "k", "gamma", "d", "seed", "steps", "implementation", "success_rate"]
    _write(
        path,
        header,
        [
            ["four-rooms", "state", k, 0.95, 50, s, 5000, "fb-jax", v]
            for k, vals in ((1, (0.04, 0.06, 0.02)), (10, (0.62, 0.7, 0.66)))
            for s, v in enumerate(vals)
        ],
    )
    out = {c.claim: c for c in C.judge_results(read_results(path))}
    assert out[5].verdict == HOLDS and "read from its alias 'success_rate'" in out[5].evidence
    assert out[5].reason == "on (a); (b) not in this table"
    assert cli.main(["claims", "--results", str(path)]) == 0
    assert "claim  5: holds (on (a); (b) not in this table)" in capsys.readouterr().out
    # with neither column the message names what the rule reads and the alias it accepts
    _write(path, header[:-1] + ["coverage"], [["four-rooms", "state", 1, 0.95, 50, 0, 5000, "fb-jax", 0.5]])
    msg = {c.claim: c for c in C.judge_results(read_results(path))}[6].evidence
    assert "no values of column 'episodic_return' (nor of its alias 'success_rate')" in msg, msg


def _cov_edit(rows, fn):
    return [dict(r, coverage=fn(r)) if r["claim"] == 13 else dict(r) for r in rows]


def test_a_comparison_at_or_near_a_bound_is_not_informative_never_vacuous(slices):
    from fb_core.maps import free_cells

    long8 = _cov_edit(slices["long-8"], lambda r: 1.0)  # every run covered every cell
    exact = C.judge_results(long8, claims=[13])[0]
    assert exact.verdict == INCONCLUSIVE and exact.reason == AT_BOUND == "not informative at this budget"
    # one cell short in one run of each k group: the same verdict (within the measurement floor of the bound)
    cells = len(free_cells("large-maze"))
    first = {}
    for r in long8:
        first.setdefault(r["k"], r["run_id"])
    near = C.judge_results(
        _cov_edit(long8, lambda r: 1 - 1 / cells if r["run_id"] in first.values() else 1.0), claims=[13]
    )[0]
    assert (near.verdict, near.reason) == (exact.verdict, exact.reason)
    # every k = 1 run at 0.93: that part is undecided for another reason, and the claim's reason says both
    mixed = C.judge_results(_cov_edit(long8, lambda r: 0.93 if r["k"] == 1 else 1.0), claims=[13])[0]
    assert mixed.verdict == INCONCLUSIVE
    assert mixed.reason == f"{AT_BOUND} on (2), (3); {OVERLAP} on (1)", mixed.reason
    # return: 0 of 150 episodes against 0 of 150, and 1 of 150 against 0: the same verdict
    zero = [_row(k, s, ret=0.0, be=1.0 + 0.01 * s) for k in (1, 10, 50) for s in (0, 1, 2)]  # each run's own be
    one = [dict(r, episodic_return=0.02, success_rate=0.02) if (r["k"], r["seed"]) == (10, 0) else r for r in zero]
    for rows in (zero, one):
        v = judge(rows)[6]
        assert (v.verdict, v.reason) == (INCONCLUSIVE, AT_BOUND), v.evidence
    # claim 3 (an exact bound that cannot fail by logic) keeps "vacuous"
    from fb_core.analysis.claims_discrete import discrete_claims
    from fb_core.discrete.settings import discrete_settings

    assert discrete_claims(discrete_settings("reduced"))[2].verdict == VACUOUS


def test_claim11_is_never_decided_by_a_pair_against_k1(bundles):
    ext = {c.claim: c for c in C.judge_results(bundles["extended"][0])}[11]
    assert ext.verdict == NOT_TESTABLE and ext.parts == ()
    assert "k = 50 at gamma 0.95" in ext.evidence and "k = 10 at gamma 0.99" in ext.evidence
    assert "pairs against k = 1 (not deciding" in ext.evidence
    red = {c.claim: c for c in C.judge_results(bundles["reduced"][0])}[11]
    assert [(p.a, p.b) for p in red.parts] == [("k=50 gamma=0.95", "k=10 gamma=0.99")]


def test_a_claim_judged_on_some_of_its_parts_says_which(slices, capsys, tmp_path):
    long1 = {c.claim: c for c in C.judge_results(slices["long-1"])}
    assert (long1[4].verdict, long1[4].reason) == (HOLDS, "on (a), (b); (c) not in this table")
    assert (long1[5].verdict, long1[5].reason) == (HOLDS, "on (a); (b) not in this table")
    assert long1[5].absent_parts == ("(b)",) and "not in this table: (b) k=1 poor" in long1[5].evidence
    from fb_core.booktools.claims_html import badge

    assert "on (a); (b) not in this table" in badge(long1[5].verdict, long1[5].reason)
    path = tmp_path / "long1.csv"
    export_results(slices["long-1"], path)
    assert cli.main(["claims", "--results", str(path)]) == 0
    assert "claim  4: holds (on (a), (b); (c) not in this table)" in capsys.readouterr().out


def test_the_statistic_sentence_is_written_from_the_rules_settings():
    assert not D.PAIRED and "unpaired" in C.STATISTIC and "paired by seed where" not in C.STATISTIC
    v = judge(table(paper_world, noise=0.01))[5]
    assert v.budget.statistic == C.STATISTIC and "(Welch" in v.parts[0].text


# ------------------------------------------------------------ the operating characteristic of the real rules
@pytest.fixture(scope="module")
def layouts(bundles):
    return O.layouts_by_rung({n: bundles[n][0] for n in ("reduced", "extended")})


def test_every_claims_layout_is_read_from_its_own_rule(layouts):
    strong = O.strongest_layouts(layouts)
    assert sorted(strong) == list(CONTINUOUS_CLAIMS)
    assert strong[11].source == "reduced" and "as images" in strong[12].source  # extended has no claim-11 pair
    five = strong[5]
    by_map = {}
    for p in five.parts:  # "(a)" on the default map, "maze (a)" on another (claims 5, 6, 10 read every map)
        by_map.setdefault(p.name.rsplit(" ", 1)[0] if " " in p.name else "", set()).add(p.a)
    assert all(len(a) == 1 for a in by_map.values()) and len(five.parts) >= 2  # each map's k = 10 group in its parts
    assert {p.kind for p in strong[7].parts} == {"greater", "no_gain"}
    assert len({p.b for p in strong[13].parts}) == 1  # every k against k = 10


def test_the_simulation_decides_each_table_as_the_claims_rule_does(layouts):
    """The vectorised decision equals claims.judge_results on the same simulated table, for
    every claim, at every s where all three verdicts occur."""
    for rung, lays in layouts.items():
        for n, lay in lays.items():
            for s in (-1.0, 0.0, 1.0):
                for verdict, h, f in O.simulate_tables(
                    O.with_seeds(lay, 5 if rung == "extended" else None), s, 12, seed=n
                ):
                    assert verdict == O.verdict_of(h, f), (rung, n, s)


def test_the_real_rules_hold_at_most_at_the_level_at_the_threshold_and_gain_power_away_from_it(layouts):
    strong = O.strongest_layouts(layouts)
    reps = 1500
    slack = ALPHA + 3 * math.sqrt(ALPHA * (1 - ALPHA) / reps)
    for n, lay in strong.items():
        for k in (None, 5, 8):
            at0 = O.simulate(O.with_seeds(lay, k), [0.0, -1.0], reps, seed=n)
            assert at0[0]["holds"] <= slack and at0[1]["holds"] <= slack, (n, k, at0)
        big = O.simulate(O.with_seeds(lay, 150), [1.5, -1.5], 300, seed=n)
        assert big[0]["holds"] > 0.8 or lay.cap, (n, big)
        assert big[1]["fails"] > 0.8, (n, big)


def test_a_shared_group_makes_claim5s_parts_correlated(layouts):
    """The rule's own layout (one k = 10 group in every part) against independent parts of the
    same kind, seeds and spread: at twice the threshold the shared group holds more often."""
    lay = O.with_model(O.strongest_layouts(layouts)[5], "pooled")  # one spread, as the independent parts'
    own = O.simulate(O.with_seeds(lay, 5), [1.0], 4000, seed=1)[0]["holds"]
    sd = dict(lay.sd)["episodic_return"]
    floor = D.METRICS["episodic_return"].floor_var(0.5, {"eval_episodes": 50})  # the floor at the simulation's centre
    indep = D.operating_characteristic(
        "greater",
        lay.parts[0].margin,
        sd,
        [2 * lay.parts[0].margin],
        seeds=(5,),
        parts=len(lay.parts),
        floor_var=floor,
        reps=4000,
    )[0]["holds"]
    assert own > indep + 0.03, (own, indep)


def test_the_forest_axis_turns_every_part_to_its_claims_direction():
    """For every kind, a part is for the claim exactly when its turned interval lies right of
    0 and against it exactly when it lies left of 0 (the decision regions of decide.region)."""
    from fb_core.plots.claims import toward_claim

    rng = np.random.default_rng(0)
    for kind in D.KINDS:
        for _ in range(2000):
            lo, hi = np.sort(rng.normal(0, 2, 2))
            out = str(D.region(kind, lo, hi, 1.0))
            s_lo, s_e, s_hi = toward_claim(kind, lo, (lo + hi) / 2, hi, 1.0)
            assert s_lo <= s_e <= s_hi + 1e-12
            assert (out == D.FOR) == (s_lo > 0) and (out == D.AGAINST) == (s_hi < 0), (kind, lo, hi, out)


# ------------------------------------------------------------------ claim 13 at its checkpoints
def _coverage_rows(at: dict, final: float = 1.0, seeds=(0, 1, 2, 3, 4)):
    """Large-Maze coverage rows at equal base steps: at {k: (c@6k, c@15k, c@25k)}; every
    run's final coverage `final` (1: the ceiling that made the old rule uninformative)."""
    rows = []
    for k, covs in at.items():
        for s in seeds:
            r = _row(k, s, env="large-maze", cov=final, steps=60_000 // k - -(-1000 // k), be=1.0 + 0.01 * s)  # own be
            for b, c in zip((6_000, 15_000, 25_000), covs):
                r[f"coverage_at_{b}"] = c + 0.004 * (s - 2)  # a small spread over seeds
            rows.append(r)
    return rows


def test_claim13_compares_at_its_prestated_checkpoints_not_at_the_ceiling():
    """With coverage curves, claim 13 compares each k with k = 10 at the checkpoints where
    random actions at k = 1 cover 25, 50 and 75 % of Large-Maze (fixed in the profile before
    any FB run): k = 50 ahead by 0.22 at 6k base steps goes against 'not much affected' even
    though every run ends at coverage 1; equal curves hold; and a table without the columns
    falls back to the final coverage, where the ceiling decides nothing."""
    from fb_core.experiments.profiles import COVERAGE_CHECKPOINTS

    assert COVERAGE_CHECKPOINTS["large-maze"] == {0.25: 6_000, 0.50: 15_000, 0.75: 25_000}
    ahead = _coverage_rows({1: (0.50, 0.80, 0.95), 10: (0.54, 0.85, 0.97), 50: (0.76, 0.90, 0.98)})
    v = C.judge_results(ahead, REDUCED, claims=[13])[0]
    assert v.claim == 13 and v.verdict == FAILS, v.evidence
    assert len(v.parts) == 6
    assert "affected at 6,000 base steps (random k = 1 covers 25 % by 6,000 base steps)" in v.parts[3].what
    assert [p.outcome for p in v.parts][3] == "against"
    assert "59,000 (k=1) / 5,900 (k=10) / 1,180 (k=50) updates per run" in v.budget_text
    same = _coverage_rows({1: (0.55, 0.85, 0.97), 10: (0.54, 0.85, 0.97), 50: (0.56, 0.86, 0.98)})
    assert C.judge_results(same, REDUCED, claims=[13])[0].verdict == HOLDS
    bare = [{k: x for k, x in r.items() if not k.startswith("coverage_at_")} for r in ahead]
    v = C.judge_results(bare, REDUCED, claims=[13])[0]
    assert len(v.parts) == 2 and all(p.reason == AT_BOUND for p in v.parts)


def test_claim13s_checkpoints_are_where_random_actions_cover_a_quarter_half_and_three_quarters():
    """COVERAGE_CHECKPOINTS recomputed from uniform random actions at k = 1 under the trainer's
    protocol (fb_core.envs.exploration), Large-Maze the study's maze."""
    from fb_core.envs.exploration import checkpoints_at_shares
    from fb_core.experiments.profiles import COVERAGE_CHECKPOINTS

    assert checkpoints_at_shares("large-maze", 100_000) == COVERAGE_CHECKPOINTS["large-maze"]


# ------------------------------------------------------------- claim 6's learning-rate sensitivity
def _lr_rows(m10, m50, seeds=(0, 1, 2, 3, 4), spread=0.02):
    return [
        _row(k, s, ret=float(np.clip(m + spread * (s - 2), 0, 1))) for k, m in ((10, m10), (50, m50)) for s in seeds
    ]


def test_lr_sensitivity_reads_for_against_null_and_malformed_tables():
    """Claim 6's sign at the rung's learning rates against B and the actor at a tenth of F's:
    a flip decided on both sides 'depends'; one sign decided on both sides 'does not depend';
    a difference near zero or wide spreads are inconclusive; a missing group is 'not trained'."""
    fd = REDUCED.figure_defaults
    same = C.lr_sensitivity(_lr_rows(0.50, 0.70), _lr_rows(0.45, 0.62), fd)
    assert same["reading"] == C.LR_SAME, same["text"]
    near = C.lr_sensitivity(_lr_rows(0.60, 0.65), _lr_rows(0.58, 0.63), fd)
    assert near["reading"] == C.LR_UNDECIDED, near["text"]
    flip = C.lr_sensitivity(_lr_rows(0.45, 0.70), _lr_rows(0.75, 0.45), fd)
    assert flip["reading"] == C.LR_DEPENDS and flip["change"]["lower"] > 0, flip["text"]
    assert "k = 10 0.45 vs k = 50 0.70" in flip["text"] and "change +0.55" in flip["text"]
    noisy = C.lr_sensitivity(_lr_rows(0.5, 0.55, spread=0.15), _lr_rows(0.6, 0.5, spread=0.15), fd)
    assert noisy["reading"] == C.LR_UNDECIDED, noisy["text"]
    missing = C.lr_sensitivity(_lr_rows(0.5, 0.6), [r for r in _lr_rows(0.6, 0.5) if r["k"] == 10], fd)
    assert missing["reading"] == C.LR_NOT_TRAINED and "not trained" in missing["text"]


def test_lr_sensitivity_operating_characteristic():
    """Simulated at five seeds a group (each run's return a binomial rate over 50 episodes
    around its seed's mean, seed spread 0.05): with no change in the difference 'depends'
    comes at most at the level of the two one-sided 2.5 % tests, and a flip of 0.4 is found
    'depends' about three times in four (the power at five seeds)."""
    rng = np.random.default_rng(7)
    fd = REDUCED.figure_defaults

    def rows(m10, m50):
        out = []
        for k, m in ((10, m10), (50, m50)):
            for s in range(5):
                p = float(np.clip(m + 0.05 * rng.standard_normal(), 0.01, 0.99))
                out.append(_row(k, s, ret=rng.binomial(50, p) / 50))
        return out

    null = [C.lr_sensitivity(rows(0.60, 0.63), rows(0.60, 0.63), fd)["reading"] for _ in range(150)]
    flips = [C.lr_sensitivity(rows(0.45, 0.65), rows(0.65, 0.45), fd)["reading"] for _ in range(150)]
    kept = [C.lr_sensitivity(rows(0.45, 0.65), rows(0.45, 0.65), fd)["reading"] for _ in range(150)]
    assert null.count(C.LR_DEPENDS) / len(null) <= 0.03
    assert kept.count(C.LR_SAME) / len(kept) >= 0.5 and kept.count(C.LR_DEPENDS) == 0
    assert flips.count(C.LR_DEPENDS) / len(flips) >= 0.7  # 115 of 150 (77 %) with this generator


def test_every_claim_is_defined_once_in_the_registry():
    """The registry holds each claim's statement, the paper's words and its metrics; its rule
    is the named function, its figures those that list it; the page's, the CLI's and the rules'
    dictionaries are read from it."""
    import importlib

    from fb_core.analysis import claims_discrete, claims_report
    from fb_core.analysis.registry import REGISTRY, claim_figures

    assert sorted(REGISTRY) == list(range(1, len(REGISTRY) + 1))  # numbered 1, 2, ... without gaps
    for n, c in REGISTRY.items():
        mod, fn = c.rule.rsplit(".", 1)
        assert callable(getattr(importlib.import_module(mod), fn)), c.rule
        assert claims_discrete.CLAIMS[n] == c.statement and claims_report.PAPER_WORDS[n] == c.paper
        assert (C.NEEDS.get(n, ()) == c.needs) and (bool(c.needs) == (n >= 4))
        assert n <= 3 or C.CLAIM_FUNCTIONS[n] is getattr(C, f"claim{n}")
        if n >= 4:
            assert claim_figures(n), n
    # the rules' hash starts from every registry claim's rule (it was a hand-written range(4, 17): a claim 17 would
    # have been left out of the hash, and no test noticed; issue 43)
    from fb_core.analysis.verdicts import RULE_ROOTS

    assert {":".join(c.rule.rsplit(".", 1)) for c in REGISTRY.values()} <= set(RULE_ROOTS)


def test_rules_hash_moves_with_a_rule_and_not_with_plumbing():
    """rules_hash covers the rules' code only: a docstring, a comment, the formatting or a
    function no rule reaches leave it; a threshold a rule reads, a rule's code or a metric a
    claim needs move it."""
    import importlib
    import pathlib

    from fb_core.analysis.verdicts import RULE_MODULES, rules_hash

    src = {m: pathlib.Path(importlib.import_module(m).__file__).read_text(encoding="utf-8") for m in RULE_MODULES}
    base = rules_hash(src)
    assert base == rules_hash()

    def edited(mod, old, new):
        assert src[mod].count(old) == 1, old
        return rules_hash({**src, mod: src[mod].replace(old, new)})

    claims, decide = "fb_core.analysis.claims", "fb_core.analysis.decide"
    assert (
        edited(claims, "def claim6(c: Ctx) -> Verdict:\n", "def claim6(c: Ctx) -> Verdict:\n    # a comment\n") == base
    )
    assert edited(claims, "def claim6(c: Ctx) -> Verdict:\n", "def claim6(c: Ctx) -> Verdict:  # formatting\n") == base
    plumbing = "\n\ndef slice_claims("
    assert edited(claims, plumbing, "\n\ndef _unused_helper():\n    return 1\n" + plumbing) == base
    doc = src[claims].split("def claim6(c: Ctx) -> Verdict:\n", 1)[1].split('"""', 2)[1]
    assert edited(claims, doc, doc + " (reworded)") == base
    assert edited(decide, "ALPHA = (1.0 - LEVEL) / 2.0", "ALPHA = (1.0 - LEVEL) / 4.0") != base
    assert edited(claims, "def claim6(c: Ctx) -> Verdict:\n", "def claim6(c: Ctx) -> Verdict:\n    c = c\n") != base
