"""The claims' rules on synthetic results tables: each rule can give holds, does not hold and
inconclusive; a null table (no effect anywhere, noisy seeds) never gives holds for claims
4-11; shuffled k labels on the reduced results give no holds for claims 5, 6, 9, 10, 11; a
clear k effect gives holds for claim 5; the results table round-trips through CSV; the CLI
judges a table and rejects a malformed one with exit code 2 naming row and column."""

from __future__ import annotations

import csv
import json
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import cli
from fb_core.analysis import claims as C
from fb_core.analysis.stats import equivalence, no_gain, proportion_ci, success_ci, superiority, welch
from fb_core.analysis.tables import export_results, read_results
from fb_core.analysis.verdicts import (BUDGET, FAILS, HOLDS, INCONCLUSIVE, NOT_TESTABLE, OVERLAP, TOO_FEW_SEEDS,
                                       TOO_FEW_SETTINGS, VERDICTS)
from fb_core.experiments.profiles import REDUCED

DATA = Path(__file__).parent / "data" / "reduced_results.csv"
PAPER = C.paper_updates()


# ------------------------------------------------------------------------------ statistics
def test_welch_matches_scipy_and_handles_degenerate_groups_without_warnings():
    a, b = [0.5, 0.7, 0.65], [0.1, 0.3]
    w = welch(a, b)
    ref = stats.ttest_ind(a, b, equal_var=False, alternative="greater")
    assert math.isclose(w["p_greater"], ref.pvalue, rel_tol=1e-9) and math.isclose(w["t"], ref.statistic)
    lo = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.90).low
    assert math.isclose(w["lower"], lo, rel_tol=1e-9)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert welch([0, 0], [0, 0])["upper"] == 0.0
        assert welch([1, 1], [0, 0])["lower"] == 1.0
        assert math.isnan(welch([1.0], [0.0, 0.1])["lower"])
        assert welch([1e-3, 2e-3], [1.0, 2.0], log=True)["p_less"] < 0.05
    assert superiority(welch([0.9, 0.92, 0.91], [0.1, 0.12, 0.11]))[0] == "for"
    assert superiority(welch([0.1, 0.12, 0.11], [0.1, 0.12, 0.11]), 0.1)[0] == "against"
    assert superiority(welch([0.5, 0.1], [0.3, 0.2]), 0.1) == ("undecided", OVERLAP)
    assert superiority(welch([0.5], [0.3, 0.2]), 0.1) == ("undecided", TOO_FEW_SEEDS)
    assert equivalence(welch([0.5, 0.51, 0.5], [0.5, 0.49, 0.5]), 0.1)[0] == "for"
    assert equivalence(welch([0.9, 0.91, 0.9], [0.5, 0.49, 0.5]), 0.1)[0] == "against"
    assert no_gain(welch([0.5, 0.51, 0.5], [0.5, 0.49, 0.5]), 0.1)[0] == "for"


def test_success_intervals_stay_inside_0_1():
    for s, n in ((0, 50), (1, 50), (50, 50), (3, 100)):
        lo, hi = proportion_ci(s, n)
        assert 0.0 <= lo <= s / n <= hi <= 1.0
    ci = success_ci([0.0, 0.02, 0.0], 50)
    assert ci["ci_low"] >= 0 and ci["episodes"] == 150


# ---------------------------------------------------------------------- synthetic tables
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


def table(fn, seeds=(0, 1, 2), steps=5000, noise=0.0, rng=None, extra_slices=False) -> list:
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


def judge(rows, profile=REDUCED) -> dict:
    return {c["claim"]: c for c in C.judge_results(rows, profile)}


def paper_world(p):
    """Every claim of the paper true, clearly (k = 10 best, k = 50 worse, gamma 0.999 poor ...)."""
    k, g, d = p["k"], p.get("gamma", 0.95), p.get("d", 50)
    ret = {1: 0.05, 3: 0.5, 10: 0.9, 50: 0.4}[k]
    if g == 0.999:
        ret = 0.05 if k == 1 else 0.3
    if g == 0.99:
        ret = 0.3  # k = 10 at 0.99 (horizon 995) below k = 50 at 0.95 (horizon 975)
    if p.get("env") == "large-maze":
        return {"cov": 0.8}
    return {"ret": ret, "be": (1 + d / 50) * (10.0 if g == 0.999 else 1.0) / (1 + 0.01 * k),
            "nbe": (0.5 / k) * (0.2 if g == 0.999 else 1.0), "sr": 10.0 / k * (0.3 if g == 0.999 else 1.0),
            "ent": 0.8 - 0.02 * k ** 0.5}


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


def test_every_rule_can_fail_at_the_papers_budget_and_is_inconclusive_below_it():
    res = judge(table(anti_world, noise=0.01, steps=PAPER, extra_slices=True))
    for n in (4, 5, 6, 7, 8, 9, 10, 11, 13):
        assert res[n]["verdict"] == FAILS, (n, res[n]["evidence"])
        assert "decided against" in res[n]["evidence"]  # the failing part is named
    short = judge(table(anti_world, noise=0.01, extra_slices=True))
    for n in C.LONG_TRAINING:
        assert short[n]["verdict"] == INCONCLUSIVE and short[n]["reason"] == BUDGET, n
    for n in (4, 5, 7, 9, 11):  # not tied to long training: the budget does not excuse them
        assert short[n]["verdict"] == FAILS, n


def test_every_rule_can_be_inconclusive():
    one = judge(table(paper_world, seeds=(0,)))
    for n in (4, 5, 7, 9, 11):
        assert one[n]["verdict"] == INCONCLUSIVE and one[n]["reason"] == TOO_FEW_SEEDS, (n, one[n]["evidence"])
    noisy = judge(table(paper_world, seeds=(0, 1), noise=0.5, rng=np.random.default_rng(3), steps=PAPER))
    assert any(noisy[n]["verdict"] == INCONCLUSIVE and noisy[n]["reason"] == OVERLAP for n in (4, 5, 7, 9, 11))
    one_slice = judge(table(paper_world, noise=0.01))  # claim 10 holds on one slice only
    assert one_slice[10]["verdict"] == INCONCLUSIVE and one_slice[10]["reason"] == TOO_FEW_SETTINGS


def test_a_null_table_never_holds_for_claims_4_to_11():
    """A single null table must not hold; since each claim is a level-5 % test, some null
    tables do hold by chance (e.g. default_rng(7) gives claim 11 at p < 0.05), so the rate over
    100 null tables is checked too: it must stay near the level."""
    def null(p):
        return {}

    rows = table(null, noise=0.15, rng=np.random.default_rng(0), extra_slices=True)
    res = judge(rows)
    assert all(res[n]["verdict"] != HOLDS for n in range(4, 12)), {n: res[n]["verdict"] for n in range(4, 12)}
    # and across many null tables "holds" stays at the test's level (5 %), with binomial slack
    counts = {n: 0 for n in range(4, 12)}
    reps = 100
    for i in range(reps):
        res = judge(table(null, noise=0.15, rng=np.random.default_rng(100 + i), extra_slices=True))
        for n in counts:
            counts[n] += res[n]["verdict"] == HOLDS
    assert all(c <= 0.12 * reps for c in counts.values()), counts


def test_every_continuous_verdict_carries_its_budget():
    res = judge(table(paper_world, noise=0.01))
    for n in range(4, 14):
        b = res[n]["budget"]
        assert {"updates", "paper_updates", "base_env_steps", "seeds", "statistic", "alpha"} <= set(b), n
        assert b["paper_updates"] == PAPER and res[n]["verdict"] in VERDICTS
    assert res[5]["budget"]["base_env_steps"]["10"] == 10 * 6000 and res[5]["budget"]["seeds"]["k=1"] == 3


def test_claim5_is_the_prespecified_k10_against_k1_not_the_best_k():
    def k3_best(p):
        return {"ret": {1: 0.1, 3: 0.9, 10: 0.1, 50: 0.1}[p["k"]]} if p.get("gamma", 0.95) == 0.95 else {"ret": 0.0}

    res = judge(table(k3_best, noise=0.01))
    assert res[5]["verdict"] != HOLDS and res[5]["parts"][0]["a"] == "k=10"


# --------------------------------------------------------------- the reduced results table
def _reduced_rows():
    return read_results(DATA)


def test_shuffled_k_labels_on_the_reduced_results_never_hold():
    rows = _reduced_rows()
    rng = np.random.default_rng(0)
    for rep in range(5):
        fr = [r for r in rows if r["env"] == "four-rooms"]
        ks = [r["k"] for r in fr]
        rng.shuffle(ks)
        shuffled = [dict(r) for r in rows]
        it = iter(ks)
        for r in shuffled:
            if r["env"] == "four-rooms":
                r["k"] = next(it)
                r["effective_horizon"] = 1 / (1 - r["gamma"] ** (1 / r["k"]))
        res = judge(shuffled)
        assert all(res[n]["verdict"] != HOLDS for n in (5, 6, 9, 10, 11)), (rep, {n: res[n]["verdict"] for n in res})


def test_a_clear_k10_effect_on_the_reduced_results_holds_for_claim5():
    rows = [dict(r) for r in _reduced_rows()]
    for r in rows:
        if r["env"] == "four-rooms":
            r["episodic_return"] = (0.9 + 0.01 * r["seed"]) if r["k"] == 10 and r["gamma"] == 0.95 else \
                (0.05 + 0.01 * r["seed"] if r["k"] == 1 else r["episodic_return"])
    assert judge(rows)[5]["verdict"] == HOLDS


# --------------------------------------------------------------------------- CSV and CLI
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
    assert [(c["claim"], c["verdict"], c["reason"]) for c in from_store] == \
           [(c["claim"], c["verdict"], c["reason"]) for c in from_csv]
    # and the reduced table exported from the real store reads back to itself
    rows = _reduced_rows()
    export_results(rows, tmp_path / "again.csv")
    assert read_results(tmp_path / "again.csv") == rows


def test_cli_judges_a_results_table(capsys):
    assert cli.main(["claims", "--results", str(DATA), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [c["claim"] for c in out] == list(range(4, 14))
    assert all({"claim", "verdict", "evidence", "budget"} <= set(c) and c["verdict"] in VERDICTS for c in out)


def _write(path, header, rows):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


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


def test_the_claims_page_table_has_a_coloured_row_per_claim_and_the_rules_folded():
    from fb_core.analysis.claims_discrete import CLAIMS
    from fb_core.analysis.claims_report import COLOURS, budget_html, claims_table_html, rules_html, vocabulary_html

    verdicts = C.judge_results(table(paper_world, noise=0.01), REDUCED)
    page = claims_table_html(verdicts, CLAIMS)
    assert page.count("<tr>") == 1 + len(verdicts) and COLOURS[HOLDS] in page and "n=3" in page
    assert "paper 1e+06" in page
    rules = rules_html()
    assert rules.startswith("<details>") and all(f"<b>Claim {n}.</b>" in rules for n in range(1, 14))
    assert all(v in vocabulary_html() for v in VERDICTS)
    assert "full (the paper)" in budget_html("reduced")


def test_cli_exports_the_store_table_and_refuses_an_unwritable_path(tmp_path, capsys, monkeypatch):
    import fb_core.analysis.claims_discrete as cd

    monkeypatch.setattr(cd, "discrete_claims", lambda settings: [
        {"claim": n, "verdict": "holds", "evidence": "stub"} for n in (1, 2, 3)])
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


def test_verdicts_across_budgets_table_has_one_column_per_profile(tmp_path):
    """The claims page's ladder: one row per claim, one column per complete profile, each cell
    a verdict of the vocabulary; an empty store has no complete profile."""
    from fb_core.analysis.claims_discrete import CLAIMS
    from fb_core.analysis.claims_report import complete_profiles, ladder_html
    from fb_core.analysis.verdicts import VERDICTS

    rows = read_results(DATA)
    by = {"reduced": C.judge_results(rows, REDUCED), "extended": C.judge_results(rows, REDUCED)}
    html = ladder_html(by, CLAIMS)
    assert html.count("<tr>") == 1 + len(by["reduced"])
    assert "reduced" in html and "extended" in html and "updates per run" in html
    assert all(v["verdict"] in VERDICTS for v in by["reduced"])
    assert complete_profiles(tmp_path / "empty") == []


def test_every_claim_is_judged_on_the_extended_profiles_points(tmp_path):
    """The extended profile's points (every paper k, Maze, the horizon-matched pair with k = 10
    on the low-gamma side, coverage at equal base steps) reach each claim's rule: on a synthetic
    store, no continuous claim but 7 (the extended profile trains d 50 only: the d points did not
    fit its budget) and 12 (no image runs) is 'not testable'."""
    from fb_core.experiments import SYNTHETIC_BACKEND, RunStore, sweep
    from fb_core.experiments.profiles import EXTENDED

    from dataclasses import replace

    prof = replace(EXTENDED, overrides={"eval_every": 1000, "checkpoint_every": 5000})  # few synthetic rows
    store = RunStore(tmp_path / "runs")
    sweep(prof, store=store, backend=SYNTHETIC_BACKEND, progress=False)
    out = {c["claim"]: c for c in C.continuous_claims(store, prof, backend=SYNTHETIC_BACKEND)}
    assert sorted(out) == list(range(4, 14))
    assert [n for n, c in out.items() if c["verdict"] == NOT_TESTABLE] == [7, 12]
    # claim 13 on the coverage study only: Large-Maze k 1, 3, 50 against 10 (Maze's study-k runs are not in it)
    assert len(out[13]["parts"]) == 3 and all(p["what"].startswith("large-maze") for p in out[13]["parts"])
