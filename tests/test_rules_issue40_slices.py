"""Issue 40, item 4: the slice a claim reads is stated, and never depends on rows it does not read.

On the committed bundles' decision tables (reduced, extended, and the long rung across its
committed slices), with their ``profile`` column and without it (another implementation's table):

- every claim names its slice (``Verdict.slice``); with no profile column each claim that reads a
  default slice chose its d on its own rows (claims.choose_d: among the d holding what it reads
  there, the paper's d or the nearest to it), says which and why in its evidence, and gives the
  same verdict as with the profile's defaults;
- groups added for one claim leave every other claim's verdict, reason and parts unchanged: a
  d = 25 slice at gamma 0.95 (the issue's example, which turned claims 8 and 9 on the long table
  and claims 6, 8 and 9 on the reduced one while the d with the most k was the default: here read
  by claims 10 and 14), a gamma 0.98 slice (claim 10), image runs (claim 12) and a k = 1 point at
  another gamma (claims 5, 11 and 15).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest

from fb_core.analysis import claims as C

TABLES = {"reduced.tar.gz": "reduced", "extended.tar.gz": "extended", "long": "long"}
LABELS = ("profile", "rules_version", "rules_hash")


@pytest.fixture(scope="module")
def tables():
    """{name: (profile, decision table)} of the reduced and extended bundles and of the long rung
    read across its committed slices, each imported into one temporary store."""
    from fb_core.experiments.store import RunStore
    from fb_core.results.bundle import import_bundle, read_bundle
    from fb_core.results.golden import committed_bundles

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        store = RunStore(Path(tmp) / "runs")
        slices = []
        for path in committed_bundles():
            manifest = read_bundle(path)[0]
            import_bundle(path, store)
            if manifest.get("slice"):
                slices.append(manifest["slice"])
            elif path.name in TABLES:
                out[path.name] = (manifest["profile"], C.results_rows(store, manifest["profile"]))
        out["long"] = ("long", C.slice_rows(store, "long", slices))
    assert set(out) == set(TABLES)
    return out


@pytest.fixture(scope="module")
def judged(tables):
    """{(name, 'profile column' | 'no profile column'): (table, its verdict records)}."""
    out = {}
    for name, (_, rows) in tables.items():
        for label, table in (("profile column", rows), ("no profile column", _unlabelled(rows))):
            out[(name, label)] = (table, _key(C.judge_results(table)))
    return out


def _key(verdicts) -> dict:
    return {v.claim: v.record() for v in verdicts}


def _unlabelled(rows):
    return [{k: v for k, v in r.items() if k not in LABELS} for r in rows]


def _run(table, k, seed, *, gamma=0.95, d=50, obs="state", tag="", rank=4.2):
    """A run of the table's budget at (k, gamma, d, obs) on Four-Rooms, with its own diagnostics:
    the budget of the table's runs of that input type where it has some (the long rung's image
    runs train 30,000 updates, its state runs 45,000; the rules refuse one point at two)."""
    same = [r["steps"] for r in table if r["env"] == "four-rooms" and r["obs"] == obs]
    steps = same[0] if same else next(r["steps"] for r in table if r["env"] == "four-rooms" and r["k"] == 10)
    u = 0.013 * seed + 0.002 * k + 0.001 * d
    ret = min(1.0, 0.05 + 0.04 * k**0.5 + 0.03 * seed)
    return {
        "env": "four-rooms",
        "obs": obs,
        "k": k,
        "gamma": gamma,
        "d": d,
        "seed": seed,
        "steps": steps,
        "run_id": f"added-{tag}-{obs}-{k}-{gamma}-{d}-{seed}",
        "status": "done",
        "eval_episodes": 50,
        "env_steps": (steps + 1000) * k,
        "episodic_return": ret,
        "success_rate": ret,
        "coverage": 0.61 + u,
        "bellman_error": 3.1 * (1 + u),
        "normalized_bellman_error": 0.41 * (1 + u),
        "stable_rank": rank * (1 + u),
        "spectral_entropy": 0.55 + u,
    }


#: name -> (the added groups' (k, gamma, d, obs), the claims whose rules read them)
ADDED = {
    "d 25 slice at gamma 0.95": ([(k, 0.95, 25, "state") for k in (3, 5, 20, 30)], {10, 14}),
    "gamma 0.98 slice": ([(k, 0.98, 50, "state") for k in (3, 5, 15)], {10}),
    "image runs": ([(k, 0.95, 50, "pixels") for k in (1, 10)], {12}),
    "k = 1 at gamma 0.98": ([(1, 0.98, 50, "state")], {5, 11, 15}),
}


def _with(table, name):
    """The table with the named groups added to every claim's rows. A k = 1 point carries the
    stable rank of the table's k = 10 group (claim 15 pairs k > 1 points with the k = 1 point of
    another gamma whose stable rank is nearest)."""
    import math

    groups, _ = ADDED[name]
    ten = [r["stable_rank"] for r in C.select(table, env="four-rooms", obs="state", k=10, gamma=0.95, d=50)]
    rank = math.exp(sum(math.log(x) for x in ten) / len(ten))
    runs = [  # seeds the table's own runs of that point do not use (the long rung's image runs: seeds 1 and 2)
        _run(table, k, s, gamma=g, d=d, obs=obs, tag=name[:3], rank=rank if k == 1 else 4.2)
        for k, g, d, obs in groups
        for s in (range(10, 13) if obs == "pixels" else range(3))
    ]
    claims = sorted({r["claim"] for r in table})
    return table + [
        {**r, "claim": n, **{c: table[0][c] for c in LABELS if c in table[0]}} for n in claims for r in runs
    ]


def test_without_a_profile_column_each_claim_states_the_slice_it_chose_and_judges_as_the_profile_does(tables, judged):
    for name, (profile, rows) in tables.items():
        named = C.judge_results(rows)  # the table's profile column names its defaults
        bare = C.judge_results(_unlabelled(rows))
        assert _key(bare) == _key(named) == judged[(name, "profile column")][1], name
        for v in bare:
            assert v.slice and f"; slice: {v.slice}" in v.evidence, (name, v.claim)
            if v.claim == 12 and not any(r["obs"] == "pixels" for r in rows):  # no image runs: no d holds them
                assert v.slice.startswith(
                    "four-rooms, image inputs, gamma 0.95, d 100 (no d on four-rooms has k = 1 "
                    "and k = 10 at gamma 0.95 with image inputs"
                ), v.slice
            elif v.claim in C.SLICE_NEEDS:
                assert "the table names no profile" in v.slice and "nearest the paper's d 100" in v.slice, v.slice
                assert "d 50 (" in v.slice, (name, v.claim, v.slice)
            else:
                assert v.slice.endswith("(its rule reads no default d, so none is chosen)"), v.slice
        for v in named:
            assert v.slice and "slice:" not in v.evidence  # the page's evidence is unchanged
            assert f"profile {profile}" in v.slice, (name, v.claim, v.slice)
    # the reason names the candidates: extended's d 25 also holds k = 1 and k = 10, the paper's d 100 is nearer 50
    v9 = {v.claim: v for v in C.judge_results(_unlabelled(tables["extended.tar.gz"][1]))}[9]
    assert "four-rooms with state inputs (25, 50), the one nearest the paper's d 100" in v9.slice


@pytest.mark.parametrize("added", sorted(ADDED))
def test_groups_added_for_one_claim_leave_every_other_claim_unchanged(judged, added):
    _, readers = ADDED[added]
    for (name, label), (table, before) in judged.items():
        after = _key(C.judge_results(_with(table, added)))
        moved = {n for n in before if before[n] != after[n]}
        assert moved <= readers, (
            name,
            label,
            added,
            sorted(moved - readers),
            [(before[n]["verdict"], after[n]["verdict"]) for n in sorted(moved - readers)],
        )
        if name == "long" and label == "no profile column":  # the added groups reach their readers (teeth)
            assert moved == readers - {11}, (added, moved)  # claim 11 lists a pair against k = 1, deciding nothing
