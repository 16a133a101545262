"""Issue 40, items 2 and 5: the table checks of ``claims --results`` (fb_core.analysis.claims
check_table, judge_results; fb_core.analysis.tables read_results).

- Duplicates by content: a run copied under another seed (and run id) is refused, naming the
  row, the column and the other row; rates that coincide between honest seeds, metrics at their
  bounds and rows without metrics are not; one run id with different values in two claims' rows
  is refused; the committed bundles' decision tables pass.
- Malformed input gets one line and exit 2, nothing written: a column named twice, an absurd k
  (k = 1e17 ended in a ZeroDivisionError), a gamma whose gamma ** (1 / k) is 1, more than
  100,000 evaluation episodes. A header without rows is "not testable" for every claim; a NaN
  in a column no rule reads (``wall_s``) is ignored; a table of other rules is judged with a
  warning naming both.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

import cli
from fb_core.analysis import claims as C
from fb_core.analysis.tables import MAX_K, export_results, read_results
from fb_core.analysis.verdicts import NOT_TESTABLE, RULES_VERSION, rules_hash
from fb_core.errors import UsageError
from fb_core.analysis.registry import CONTINUOUS_CLAIMS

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
    "wall_s",
]


def _run(k, seed, **kw) -> dict:
    """One run of a crafted table: Four-Rooms, state inputs, gamma 0.95, d 50, 5,000 updates; its
    continuous diagnostics differ from seed to seed, as real runs' do."""
    ret = (0.06 if k == 1 else 0.6) + 0.02 * seed
    return {
        "env": "four-rooms",
        "obs": "state",
        "k": k,
        "gamma": 0.95,
        "d": 50,
        "seed": seed,
        "steps": 5000,
        "run_id": f"run-{k}-{seed}",
        "eval_episodes": 50,
        "episodic_return": ret,
        "success_rate": ret,
        "coverage": 0.7,
        "bellman_error": 8.25 + 0.37 * seed + 0.011 * k,
        "normalized_bellman_error": 0.12 + 0.013 * seed,
        "stable_rank": 6.6 + 0.41 * seed,
        "spectral_entropy": 0.63 + 0.017 * seed,
        "wall_s": 150.0 + seed,
        **kw,
    }


def _table(seeds=(0, 1, 2)) -> list[dict]:
    return [_run(k, s) for k in (1, 10) for s in seeds]


def _write(path: Path, rows: list[dict], columns=COLUMNS) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow(["" if r.get(c) is None else r[c] for c in columns])
    return path


def _refused(tmp_path, capsys, path: Path, message: str) -> None:
    """`claims --results path` exits 2 with exactly `message` on one line of stderr, nothing on
    stdout, and writes nothing."""
    before = sorted(tmp_path.rglob("*"))
    assert cli.main(["claims", "--results", str(path)]) == 2
    out, err = capsys.readouterr()
    assert err == f"cli.py: error: {message}\n" and out == "", err
    assert sorted(tmp_path.rglob("*")) == before


def _judged(capsys, path: Path) -> tuple[dict, str]:
    """(claim -> verdict record of `claims --results path --json`, its stderr); exit 0."""
    assert cli.main(["claims", "--results", str(path), "--json"]) == 0
    out, err = capsys.readouterr()
    return {c["claim"]: c for c in json.loads(out)}, err


def _key(records: dict) -> dict:
    """What a verdict says (the evidence names the file: the tables compared share one name)."""
    return {n: (c["verdict"], c["reason"], c["evidence"]) for n, c in records.items()}


# ----------------------------------------------------------------------- item 2: duplicates by content
def test_a_run_copied_under_another_seed_and_run_id_is_refused(tmp_path, capsys):
    rows = _table()
    copy = {**rows[1], "seed": 7, "run_id": "another-implementation-7"}  # k = 1, seed 1's metrics as seed 7
    path = _write(tmp_path / "t.csv", [*rows, copy])
    _refused(
        tmp_path,
        capsys,
        path,
        "invalid results 't.csv': row 7, column 'bellman_error': the metrics of seed 7 at (env=four-rooms, "
        "obs=state, k=1, gamma=0.95, d=50, steps=5000) equal those of row 2 (seed 1) to every digit, 7 values "
        f"with bellman_error {rows[1]['bellman_error']!r} among them: one run copied under another seed or run "
        "id, not another seed (seeds may share rates and coverage, never a continuous diagnostic such as the "
        "Bellman error or the stable rank as well)",
    )
    with pytest.raises(UsageError, match="one run copied"):
        C.judge_results(read_results(path))
    # doubling every row under new seed labels (the example) is refused at the first copy
    doubled = [*rows, *({**r, "seed": r["seed"] + 10, "run_id": r["run_id"] + "-b"} for r in rows)]
    with pytest.raises(UsageError, match=r"row 7, column 'bellman_error': .* equal those of row 1 \(seed 0\)"):
        C.judge_results(doubled)
    # within a claim: the decision table's scope (the same run in two claims is one run, not a copy)
    two_claims = [{**r, "claim": n} for n in (5, 6) for r in rows]
    C.check_table(two_claims)
    with pytest.raises(UsageError, match="to every digit within claim 5, 7 values"):
        C.check_table([*two_claims, {**two_claims[0], "seed": 9, "run_id": "x"}])


def test_coinciding_rates_bounds_and_missing_metrics_are_not_a_copied_run(tmp_path, capsys):
    """Two honest seeds may share every rate (0.0 success, the same coverage in whole cells) and
    sit at every bound (a collapsed stable rank of 1, an entropy of 0); only a continuous
    diagnostic strictly inside its range makes a metric vector a run's own."""
    rates = ("episodic_return", "success_rate", "coverage")
    zero = [{**_run(1, s), "episodic_return": 0.0, "success_rate": 0.0, "coverage": 0.42} for s in (0, 1, 2)]
    only_rates = [{c: v for c, v in r.items() if c not in C.CONTINUOUS_METRICS} for r in zero]
    at_bounds = [
        {**r, "stable_rank": 1.0, "spectral_entropy": 0.0, "bellman_error": None, "normalized_bellman_error": None}
        for r in zero
    ]
    no_metrics = [{c: v for c, v in r.items() if c not in (*rates, *C.CONTINUOUS_METRICS)} for r in zero]
    for rows in (only_rates, at_bounds, no_metrics):
        C.check_table(rows)
        C.check_table([{**r, "run_id": None} for r in rows])
    _judged(capsys, _write(tmp_path / "bounds.csv", at_bounds))
    # the same rates with distinct diagnostics: three seeds, as in a real table
    C.check_table(zero)
    # one diagnostic inside its range is enough to tell a copy (here the stable rank, the entropy at 0)
    copied = [{**r, "stable_rank": 4.5, "spectral_entropy": 0.0} for r in at_bounds]
    with pytest.raises(UsageError, match="row 2, column 'stable_rank': .* equal those of row 1"):
        C.check_table(copied)


def test_one_run_id_with_different_values_in_two_claims_is_refused(tmp_path, capsys):
    rows = [{**r, "claim": n} for n in (5, 6) for r in _table()]
    i = next(j for j, r in enumerate(rows) if r["claim"] == 6 and r["run_id"] == "run-10-2")
    rows[i] = {**rows[i], "episodic_return": 0.95}
    path = _write(tmp_path / "t.csv", rows, ["claim", *COLUMNS])
    _refused(
        tmp_path,
        capsys,
        path,
        f"invalid results 't.csv': row {i + 1}, column 'episodic_return': run 'run-10-2' has 0.95 here and "
        f"{_run(10, 2)['episodic_return']!r} in row 6: one run carries the same values in every row it appears "
        "in (its metrics do not depend on the claim it is judged for)",
    )
    # the row's labels (claim, claim 13's design) may differ; a missing cell equals a NaN one
    C.check_table(
        [{**r, "claim": 13, "design": "equal updates", "wall_s": float("nan")} for r in _table()]
        + [{**r, "claim": 5, "wall_s": None} for r in _table()]
    )


@pytest.fixture(scope="module")
def committed_tables():
    """{bundle: its decision table} of every committed bundle (a slice's on its own runs), each
    imported into a temporary store."""
    import tempfile

    from fb_core.experiments.store import RunStore
    from fb_core.results.bundle import import_bundle, read_bundle
    from fb_core.results.golden import committed_bundles

    out = {}
    for path in committed_bundles():
        manifest = read_bundle(path)[0]
        with tempfile.TemporaryDirectory() as tmp:
            store = RunStore(Path(tmp) / "runs")
            import_bundle(path, store)
            out[path.name] = (
                C.slice_rows(store, manifest["profile"], manifest["slice"])
                if manifest.get("slice")
                else C.results_rows(store, manifest["profile"])
            )
    assert {"reduced.tar.gz", "extended.tar.gz"} <= set(out)
    return out


def test_the_committed_bundles_decision_tables_are_not_refused(committed_tables, tmp_path, capsys):
    """No committed run is a copy of another and no run id carries two sets of values: each
    bundle's decision table (in memory and exported), and the long rung's slices together."""
    for name, rows in committed_tables.items():
        C.check_table(rows, name)
        path = tmp_path / f"{name}.csv"
        export_results(rows, path)
        back = read_results(path)
        C.check_table(back, name)
        assert C.rules_warning(back, name) is None  # exported today, under today's rules
    C.check_table([r for name, rows in committed_tables.items() if name.startswith("long-") for r in rows])
    export_results(committed_tables["reduced.tar.gz"], tmp_path / "reduced.csv")
    _, err = _judged(capsys, tmp_path / "reduced.csv")
    assert err == ""


# ----------------------------------------------------------------------- item 5: malformed input
def test_a_column_named_twice_is_refused(tmp_path, capsys):
    cols = [*COLUMNS, "episodic_return"]
    path = tmp_path / "t.csv"
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in _table():
            w.writerow([r[c] for c in COLUMNS] + [0.99])
    _refused(
        tmp_path,
        capsys,
        path,
        f"invalid results {str(path)!r}: column 'episodic_return' appears twice in the header (columns 10 and "
        "18): a table has one column per name (which of the two a rule reads would be a guess)",
    )


def test_an_absurd_k_is_refused_not_a_traceback(tmp_path, capsys):
    from fb_core.envs.pointmaze import MAX_STEPS

    assert MAX_K == MAX_STEPS  # the bound is the episode length
    for cell, shown in (("1e17", "100000000000000000"), (str(MAX_K + 1), f"{MAX_K + 1}")):
        rows = _table()
        rows[3] = {**rows[3], "k": cell}
        path = _write(tmp_path / f"k{shown}.csv", rows)
        _refused(
            tmp_path,
            capsys,
            path,
            f"invalid results {str(path)!r}: row 4, column 'k': {shown} is above 1,000, the episode length in "
            "base steps (a longer action repeat holds one action for more than a whole episode)",
        )
    with pytest.raises(UsageError, match="row 1, column 'k': 100000000000000000 is above 1,000"):
        C.judge_results([_run(10**17, 0)])  # an in-memory table is checked the same
    # at the bound it is read; a gamma whose gamma ** (1 / k) rounds to 1 has no finite horizon
    rows = [_run(MAX_K, s) for s in (0, 1)]
    assert read_results(_write(tmp_path / "edge.csv", rows))[0]["k"] == MAX_K
    rows[1] = {**rows[1], "gamma": 0.9999999999999999}
    path = _write(tmp_path / "gamma.csv", rows)
    _refused(
        tmp_path,
        capsys,
        path,
        f"invalid results {str(path)!r}: row 2, column 'gamma': 0.9999999999999999 at k = 1000 has gamma ** "
        "(1 / k) equal to 1 in floating point: no finite effective horizon",
    )
    with pytest.raises(UsageError, match="row 2, column 'gamma': 0.9999999999999999 at k = 1000"):
        C.check_table(rows)


def test_more_evaluation_episodes_than_plausible_are_refused(tmp_path, capsys):
    assert C.MAX_EVAL_EPISODES == 100_000
    rows = [{**r, "eval_episodes": 1_000_000} for r in _table()]  # the 10^6 on every seed
    path = _write(tmp_path / "t.csv", rows)
    _refused(
        tmp_path,
        capsys,
        path,
        "invalid results 't.csv': row 1, column 'eval_episodes': 1000000 is more than 100,000 evaluation "
        "episodes (10^8 base steps at the 1,000-step time limit, a hundred times the paper's training; no run "
        "evaluates that many, and the success rate's measurement floor would vanish)",
    )
    C.check_table([{**r, "eval_episodes": 100_000} for r in _table()])  # the bound itself is read


def test_a_header_without_rows_is_not_testable_for_every_claim(tmp_path, capsys):
    """As long-9's exported table (a slice whose runs other slices hold): the golden file's
    "not testable" for every claim, not an error."""
    path = _write(tmp_path / "empty.csv", [])
    assert read_results(path) == []
    out, err = _judged(capsys, path)
    assert sorted(out) == list(CONTINUOUS_CLAIMS) and err == ""
    assert all(c["verdict"] == NOT_TESTABLE and "no data rows" in c["evidence"] for c in out.values()), out
    assert all(v.verdict == NOT_TESTABLE and not v.parts for v in C.judge_results([]))
    export_results([], tmp_path / "exported.csv")  # the export of an empty decision table reads the same
    assert _judged(capsys, tmp_path / "exported.csv")[0] == out
    (tmp_path / "nothing.csv").write_text("")  # a file without a header is still refused
    assert cli.main(["claims", "--results", str(tmp_path / "nothing.csv")]) == 2
    assert "missing column 'env'" in capsys.readouterr().err


def test_a_nan_in_a_column_no_rule_reads_is_ignored(tmp_path, capsys):
    rows = _table()
    ref = _key(_judged(capsys, _write(tmp_path / "ref" / "t.csv", rows, [c for c in COLUMNS if c != "wall_s"]))[0])
    for cell in ("nan", "inf", "-inf"):
        nan = [{**r, "wall_s": cell if i == 2 else r["wall_s"]} for i, r in enumerate(rows)]
        path = _write(tmp_path / cell / "t.csv", nan)
        assert read_results(path)[2]["wall_s"] is None
        assert _key(_judged(capsys, path)[0]) == ref
    # a column a rule reads is still refused: the return, and claim 13's coverage at a checkpoint
    bad = [{**r, "episodic_return": "nan" if i == 2 else r["episodic_return"]} for i, r in enumerate(rows)]
    path = _write(tmp_path / "ret.csv", bad)
    _refused(
        tmp_path,
        capsys,
        path,
        f"invalid results {str(path)!r}: row 3, column 'episodic_return': 'nan' is not "
        "finite (leave the cell empty for a missing value)",
    )
    cov = [{**r, "coverage_at_6000": "nan" if i == 0 else 0.5} for i, r in enumerate(rows)]
    path = _write(tmp_path / "cov.csv", cov, [*COLUMNS, "coverage_at_6000"])
    _refused(
        tmp_path,
        capsys,
        path,
        f"invalid results {str(path)!r}: row 1, column 'coverage_at_6000': 'nan' is not "
        "finite (leave the cell empty for a missing value)",
    )


def test_a_table_of_other_rules_is_judged_with_a_warning_naming_both(tmp_path, capsys):
    rows = _table()
    ref = _key(_judged(capsys, _write(tmp_path / "ref" / "old.csv", rows))[0])
    cols = [*COLUMNS, "rules_version", "rules_hash"]
    today = [{**r, "rules_version": RULES_VERSION, "rules_hash": rules_hash()} for r in rows]
    out, err = _judged(capsys, _write(tmp_path / "today" / "old.csv", today, cols))
    assert err == "" and _key(out) == ref
    for version, digest, made in (
        (RULES_VERSION - 1, "0123456789abcdef", f"rules version {RULES_VERSION - 1} (hash 0123456789abcdef)"),
        (RULES_VERSION, "0123456789abcdef", f"rules version {RULES_VERSION} (hash 0123456789abcdef)"),
        (RULES_VERSION - 1, None, f"rules version {RULES_VERSION - 1} (hash ?)"),
    ):
        old = [{**r, "rules_version": version, "rules_hash": digest} for r in rows]
        out, err = _judged(capsys, _write(tmp_path / "old.csv", old, cols))
        assert err == (
            f"warning: results 'old.csv' were exported under {made}; judged under today's rules version "
            f"{RULES_VERSION} (hash {rules_hash()}), its verdicts may differ from those it was exported "
            "with\n"
        ), err
        assert _key(out) == ref  # judged all the same, under today's rules
