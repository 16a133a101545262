"""Issue 40, items 1 and 3: one notion of "the same training point" (fb_core.analysis.points),
and every group one training point at one budget, claim 13 included.

- A near-equal gamma (0.95 and 0.95 + 1e-10, or a value written with six digits beside its full
  form) is refused as ambiguous with one line and exit 2, never pooled by one part and kept apart
  by another: the issue's two examples (claim 10's only slice copied to 0.95 + 1e-10; two budgets
  pooled through a gamma nudge) are refused; a table that writes gamma 0.95 + 1e-12 alone is that
  point everywhere; two gammas that print apart are two points.
- A setting of the run the table carries (``lr_b``, ...) is part of the point: one that differs
  between rows of one (env, obs, k, gamma, d, steps) is refused.
- Selection (stats.select), the table check and the rules read the same notion.
- Claim 13: a k = 10 group built from runs of different d, gamma and steps is never pooled (each
  (map, gamma, d) slice is judged on its own, its budget one); its design varies the updates by k
  at equal base steps and nothing else (equal updates: one budget; equal base steps: k x updates
  within 1 %); a group of any claim holding runs of two points is refused, naming them.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

import cli
from fb_core.analysis import claims as C
from fb_core.analysis import points as P
from fb_core.analysis.stats import select
from fb_core.analysis.tables import read_results
from fb_core.analysis.verdicts import INCONCLUSIVE, TOO_FEW_SETTINGS
from fb_core.errors import UsageError
from fb_core.experiments.profiles import REDUCED

COLUMNS = [
    "env",
    "obs",
    "k",
    "gamma",
    "d",
    "seed",
    "steps",
    "run_id",
    "eval_episodes",
    "episodic_return",
    "success_rate",
    "coverage",
    "bellman_error",
    "normalized_bellman_error",
    "stable_rank",
    "spectral_entropy",
]


def run(k, seed, *, env="four-rooms", gamma=0.95, d=50, steps=5000, ret=None, cov=0.7, **kw) -> dict:
    """One run of a crafted table; its continuous diagnostics differ from run to run, as real
    runs' do (identical ones are one run copied: issue 40 item 2)."""
    ret = ((0.06 if k == 1 else 0.6) + 0.02 * seed) if ret is None else ret + 0.01 * seed
    u = seed + 0.1 * k + 0.01 * d + 10 * (gamma - 0.95) + 1e-5 * steps
    return {
        "env": env,
        "obs": "state",
        "k": k,
        "gamma": gamma,
        "d": d,
        "seed": seed,
        "steps": steps,
        "run_id": f"{env}-{k}-{gamma!r}-{d}-{steps}-{seed}",
        "eval_episodes": 50,
        "episodic_return": ret,
        "success_rate": ret,
        "coverage": cov,
        "bellman_error": 8.25 + 0.37 * u,
        "normalized_bellman_error": 0.12 + 0.013 * u,
        "stable_rank": 6.6 + 0.41 * u,
        "spectral_entropy": 0.63 + 0.017 * u,
        **kw,
    }


def write(path: Path, rows: list[dict], columns=COLUMNS) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if r.get(c) is None else repr(r[c]) if isinstance(r[c], float) else r[c] for c in columns])
    return path


def refused(tmp_path, capsys, path: Path, message: str) -> None:
    """`claims --results path` exits 2 with exactly `message` on one line, nothing written."""
    before = sorted(tmp_path.rglob("*"))
    assert cli.main(["claims", "--results", str(path)]) == 2
    out, err = capsys.readouterr()
    assert err == f"cli.py: error: {message}\n" and out == "", err
    assert sorted(tmp_path.rglob("*")) == before


def slice10(gamma=0.95, d=50, seeds=(0, 1, 2)) -> list[dict]:
    """One claim-10 slice: k 1, 5, 10, 50 with the in-region k well ahead."""
    return [
        run(k, s, gamma=gamma, d=d, ret={1: 0.05, 5: 0.7, 10: 0.8, 50: 0.2}[k]) for k in (1, 5, 10, 50) for s in seeds
    ]


# ----------------------------------------------------------------------- item 1: one notion of a point
def test_the_one_notion_compares_floats_within_one_tolerance():
    assert P.TOLERANCE == 1e-5
    assert P.same_value("gamma", 0.95, 0.95 + 1e-10) and P.same_value("gamma", 0.7737809375, 0.773781)
    assert not P.same_value("gamma", 0.95, 0.950011) and not P.same_value("gamma", 0.995, 0.999)
    # two values that print alike in a verdict (six significant digits) are one value
    assert f"{0.1234564:g}" == f"{0.1234556:g}" and P.same_value("gamma", 0.1234564, 0.1234556)
    assert P.same_value("d", 50, 50.0) and not P.same_value("d", 50, 51) and not P.same_value("k", 10, 11)
    assert P.same_value("lr_b", 3e-5, 3e-5 * (1 + 1e-12)) and not P.same_value("lr_b", 3e-5, 3e-4)
    assert P.same_value("env", None, None) and not P.same_value("eval_episodes", None, 50)
    # row selection reads the same notion
    rows = [run(10, 0, gamma=0.95 + 1e-12), run(10, 1, gamma=0.99), run(10, 2, gamma=0.9901)]
    assert select(rows, gamma=0.95) == rows[:1] and select(rows, gamma=0.99) == rows[1:2]
    assert set(P.SETTINGS) >= {"lr_f", "lr_b", "lr_actor", "batch_size", "eval_episodes", "hidden"}
    assert not set(P.SETTINGS) & {*P.POINT_KEY, "seed"} and C.POINT_KEY is P.POINT_KEY


def test_a_near_equal_gamma_is_refused_as_ambiguous_with_one_line(tmp_path, capsys):
    """The issue's example: claim 10's only slice copied to gamma 0.95 + 1e-10 lifted its "too
    few settings" cap ("gamma 0.95, d 50" listed twice). Refused, naming both rows; the slice
    alone stays capped."""
    one = slice10()
    alone = {v.claim: v for v in C.judge_results(one, REDUCED, claims=[10])}[10]
    assert (alone.verdict, alone.reason) == (INCONCLUSIVE, TOO_FEW_SETTINGS), alone.evidence
    nudged = 0.95 + 1e-10
    copy = [
        {**r, "gamma": nudged, "run_id": r["run_id"] + "-copy", "bellman_error": r["bellman_error"] + 1e-3} for r in one
    ]
    path = write(tmp_path / "t.csv", one + copy)
    refused(
        tmp_path,
        capsys,
        path,
        f"invalid results 't.csv': row 13, column 'gamma': {nudged!r} and 0.95 (row 1) are within the relative "
        "tolerance 1e-05 that makes two values one training point: one value written two ways, or two points the "
        "rules cannot tell apart (write each point's value once)",
    )
    with pytest.raises(UsageError, match="within the relative tolerance 1e-05"):
        C.judge_results(read_results(path))
    # the same, as the second example: two budgets pooled through a gamma nudge
    far = [{**r, "gamma": nudged, "steps": 1_000_000, "run_id": r["run_id"] + "-1e6"} for r in one]
    with pytest.raises(UsageError, match=r"row 13, column 'gamma': .* and 0\.95 \(row 1\) are within"):
        C.check_table(one + far)


def test_a_gamma_written_once_within_the_tolerance_of_the_default_is_that_point_everywhere():
    """gamma 0.95 + 1e-12 throughout (another implementation's rounding): no two values of the
    table are near-equal, so it is judged, and every rule reads it as the default gamma: claim 10
    counts one slice, claim 5 designs its default parts on it."""
    g = 0.95 + 1e-12
    rows = [{**r, "gamma": g} for r in slice10()]
    out = {v.claim: v for v in C.judge_results(rows, REDUCED, claims=[5, 10])}
    assert out[10].reason == TOO_FEW_SETTINGS and "1 qualifying slice(s): gamma 0.95, d 50" in out[10].evidence
    assert [p.part for p in out[5].parts] == ["(a)"] and out[5].parts[0].group_a["gamma"] == g


def test_gammas_that_print_apart_are_two_points_and_a_value_written_two_ways_is_refused():
    rows = [run(k, s, gamma=g) for g in (0.95, 0.950011) for k in (1, 10) for s in (0, 1)]
    C.check_table(rows)  # two points (they print 0.95 and 0.950011), not one written two ways
    assert len({P.point_of(r) for r in rows}) == 4
    six = [run(k, s, gamma=g) for g in (0.7737809375, 0.773781) for k in (1, 10) for s in (0, 1)]
    with pytest.raises(UsageError, match=r"row 5, column 'gamma': 0\.773781 and 0\.7737809375 \(row 1\)"):
        C.check_table(six)


def test_a_setting_the_table_carries_is_part_of_the_point(tmp_path, capsys):
    """Two learning rates at one (k, gamma, d, steps) would be pooled as seeds of one group:
    refused, naming the setting and both rows; a setting constant within each point is read (and
    kept apart across points), and a setting written in words is kept as text."""
    rows = [run(k, s, lr_b=3e-4) for k in (1, 10) for s in (0, 1, 2)]
    rows[4] = {**rows[4], "lr_b": 3e-5}  # k = 10, seed 1 at a tenth of the rate
    path = write(tmp_path / "t.csv", rows, [*COLUMNS, "lr_b"])
    refused(
        tmp_path,
        capsys,
        path,
        "invalid results 't.csv': row 5, column 'lr_b': 3e-05 where row 4 has 0.0003 at the same (env=four-rooms, "
        "obs=state, k=10, gamma=0.95, d=50, steps=5000): runs that differ in a setting are different training "
        "points, and the rules' groups are chosen by env, obs, k, gamma, d and steps (judge each setting's table "
        "on its own)",
    )
    missing = [{**r, "lr_b": None} if i == 4 else r for i, r in enumerate(rows)]
    with pytest.raises(UsageError, match="row 5, column 'lr_b': None where row 4 has 0.0003"):
        C.check_table(missing)
    ok = [run(k, s, lr_b=3e-4 if k == 1 else 3e-5, precision="fp32") for k in (1, 10) for s in (0, 1, 2)]
    back = read_results(write(tmp_path / "ok.csv", ok, [*COLUMNS, "lr_b", "precision"]))
    assert back[0]["precision"] == "fp32" and back[0]["lr_b"] == 3e-4
    C.check_table(back)
    assert P.point_columns(back) == (
        *P.POINT_KEY,
        *(c for c in P.SETTINGS if c in ("lr_b", "precision", "eval_episodes")),
    )
    nan = write(tmp_path / "nan.csv", [{**r, "lr_b": "nan"} for r in ok], [*COLUMNS, "lr_b"])
    refused(
        tmp_path,
        capsys,
        nan,
        f"invalid results {str(nan)!r}: row 1, column 'lr_b': 'nan' is not finite (leave "
        "the cell empty for a missing value)",
    )


# ----------------------------------------------------------------------- item 3: one point per group
def _coverage(k, seed, **kw):
    return run(k, seed, env="large-maze", cov=0.5 + 0.01 * seed + 0.002 * k, **kw)


def test_claim13_never_pools_a_k10_group_from_runs_of_different_d_gamma_and_steps():
    """The issue's example: a k = 10 group built from runs of three points (d, gamma and steps
    apart) was judged as 9 seeds with one budget named. Each (map, gamma, d) slice is its own
    group now: k = 1 against the three k = 10 runs of its own point only."""
    base = [_coverage(k, s, steps=2000) for k in (1, 10) for s in (0, 1, 2)]
    other = [
        _coverage(10, s, gamma=g, d=d, steps=st) for g, d, st in ((0.99, 50, 2000), (0.95, 25, 5000)) for s in (0, 1, 2)
    ]
    v = C.judge_results(base + other, REDUCED, claims=[13])[0]
    assert v.parts, v.evidence
    for p in v.parts:
        assert p.statistic.n_a == 3 and p.statistic.n_b == 3, p.text
        assert (p.group_b["gamma"], p.group_b["d"], p.group_b["steps"]) == (0.95, 50, 2000)
    assert v.budget.updates == (2000,) and "2,000 updates" in v.budget_text and "5,000" not in v.budget_text
    # two slices of the map that both train k = 1 and k = 10: each judged, named by its slice
    two = base + [_coverage(k, s, gamma=0.99, steps=2000) for k in (1, 10) for s in (0, 1, 2)]
    v = C.judge_results(two, REDUCED, claims=[13])[0]
    assert {p.what.split(":")[0] for p in v.parts} == {"large-maze gamma 0.95 d 50", "large-maze gamma 0.99 d 50"}
    assert all(p.statistic.n_a == 3 == p.statistic.n_b for p in v.parts)


def test_claim13s_design_varies_the_updates_by_k_at_equal_base_steps_and_nothing_else():
    def table(design, steps_of):
        return [{**_coverage(k, s, steps=steps_of[k]), "design": design} for k in (1, 10) for s in (0, 1, 2)]

    C.judge_results(table("equal updates", {1: 2000, 10: 2000}), REDUCED, claims=[13])
    C.judge_results(table("equal base steps", {1: 59_000, 10: 5_900}), REDUCED, claims=[13])
    C.judge_results(table("equal base steps", {1: 18_996, 10: 1_900}), REDUCED, claims=[13])  # within 1 %
    with pytest.raises(UsageError) as e:
        C.judge_results(table("equal updates", {1: 2000, 10: 45_000}), REDUCED, claims=[13])
    assert str(e.value) == (
        "invalid results: claim 13 (equal updates) part (1) compares k=1 at 2,000 updates with k=10 "
        "at 45,000: that design needs the same updates; a comparison at another budget is not this "
        "design (judge each budget's table on its own)"
    )
    with pytest.raises(UsageError) as e:
        C.judge_results(table("equal base steps", {1: 59_000, 10: 2_000}), REDUCED, claims=[13])
    assert "that design needs k x updates within 1 % (59,000 and 20,000 here)" in str(e.value)


def test_a_group_of_two_points_is_refused_naming_them():
    """A table without a claim column whose default slice holds one point in two of claim 13's
    designs at two budgets (the table check keeps the designs apart): every rule that reads the
    slice would pool them; refused, naming the group and both points."""
    rows = [run(k, s) for k in (1, 10) for s in (0, 1, 2)]
    rows += [{**run(1, s, steps=1900), "design": "equal base steps"} for s in (3, 4)]
    C.check_table(rows)
    with pytest.raises(UsageError) as e:
        C.judge_results(rows, REDUCED, claims=[4])
    assert str(e.value) == (
        "invalid results: claim 4 part (a): group k=1 holds runs of 2 training points (env=four-rooms, "
        "obs=state, k=1, gamma=0.95, d=50, steps=1900; env=four-rooms, obs=state, k=1, gamma=0.95, "
        "d=50, steps=5000): a group is one training point at one budget, its runs differing in the "
        "seed alone"
    )
