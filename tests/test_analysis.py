"""Tables from the store, statistics over seeds, the generated hyperparameter table."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy import stats

from fb_core.analysis import aggregate, curves_table, effective_horizon, mean_ci, runs_table, select
from fb_core.analysis.hyperparameters import hyperparameter_sections, hyperparameter_table
from fb_core.experiments import SYNTHETIC_BACKEND, RunStore, sweep
from fb_core.experiments.profiles import REDUCED

from test_store import tiny_profile
from fb_core.analysis.registry import CONTINUOUS_CLAIMS


def test_mean_ci_is_the_student_t_interval():
    x = [0.1, 0.4, 0.35]
    got = mean_ci(x)
    half = stats.t.ppf(0.975, 2) * np.std(x, ddof=1) / math.sqrt(3)
    assert got["n"] == 3 and got["mean"] == pytest.approx(np.mean(x))
    assert got["half_width"] == pytest.approx(half) and got["ci_low"] == pytest.approx(np.mean(x) - half)
    assert math.isnan(mean_ci([1.0])["half_width"]) and mean_ci([])["n"] == 0
    assert mean_ci([1.0, float("nan"), 3.0])["n"] == 2


def test_effective_horizon():
    assert effective_horizon(0.95, 1) == pytest.approx(20.0)
    assert effective_horizon(0.95, 10) == pytest.approx(1 / (1 - 0.95**0.1))


def test_tables_from_the_store(tmp_path):
    prof = tiny_profile()
    store = RunStore(tmp_path, backend=SYNTHETIC_BACKEND)
    assert runs_table(store, prof) == []  # nothing complete, nothing read
    sweep(prof, store=store, progress=False)
    rows = runs_table(store, prof)
    assert len(rows) == 9 and {"success_rate", "effective_horizon", "k", "seed"} <= set(rows[0])
    k_rows = runs_table(store, prof, studies=["k"])
    agg = aggregate(select(k_rows, gamma=0.95, d=50), by=["k"], value="success_rate")
    assert [a["k"] for a in agg] == [1, 10] and all(a["n"] == 2 for a in agg)
    assert agg[1]["mean"] > agg[0]["mean"]
    curves = curves_table(store, prof, figures=["fig:supplement-training"])
    assert curves and {"step", "success_rate", "k"} <= set(curves[0])


def test_hyperparameter_table_has_a_reason_for_every_deviation_and_only_those():
    rows = hyperparameter_table()
    by_field = {r["field"]: r for r in rows}
    assert by_field["lr_f"]["full"] == "1e-05" and by_field["lr_b"]["full"] == "1e-06"
    assert by_field["hidden"]["full"] == "[256, 256]" and by_field["batch_size"]["full"] == "512"
    assert by_field["batch_size_image"]["full"] == "128" and by_field["steps"]["full"] == "1000000"
    for r in rows:
        assert (r["full"] != r["reduced"]) == bool(r["reason"]), r
        assert r["reason"] != "(no reason recorded)", r
    used = {r["field"] for r in rows if r["reason"]}
    assert set(REDUCED.reasons) <= used | {"batch_size_image"}, set(REDUCED.reasons) - used
    sections = hyperparameter_sections("reduced")
    assert list(sections) == ["paper table", "other settings", "sweep"]
    lr = next(r for r in sections["paper table"] if r["parameter"] == "Learning rate (Forward)")
    assert lr["full (the paper)"] == "1e-05" and lr["reduced"] == "0.0003" and lr["why"].startswith("3e-4")
    ext = hyperparameter_sections("extended")["paper table"]
    assert next(r for r in ext if r["parameter"].startswith("Training steps"))["extended"] == "15000"


def test_continuous_claims_are_computed_from_the_store(tmp_path):
    from fb_core.analysis.claims import NOT_YET, continuous_claims

    prof = tiny_profile()
    store = RunStore(tmp_path, backend=SYNTHETIC_BACKEND)
    pending = continuous_claims(store, prof)
    assert [c.claim for c in pending] == list(CONTINUOUS_CLAIMS) and {c.verdict for c in pending} == {NOT_YET}
    assert [c.claim for c in continuous_claims(store, prof, claims=[5, 13])] == [5, 13]
    sweep(prof, store=store, progress=False)
    res = {c.claim: c for c in continuous_claims(store, prof)}
    from fb_core.analysis.verdicts import VERDICTS

    assert all(c.verdict in VERDICTS and c.evidence for c in res.values())
    assert res[12].verdict == "not testable"  # no image runs
    assert res[5].parts[0].outcome == "for"  # the synthetic target favours k = 10 over k = 1
    assert "k=10" in res[5].evidence


def test_conventions_table_lists_every_convention_with_its_source():
    """Every FB convention field of the trainer's config appears with all its choices, each with
    a source; the full profile uses Meta Motivo's (the first) choice; the effect table reads the
    committed measurement."""
    import dataclasses

    from fb_core.analysis.hyperparameters import (
        EFFECT_METRICS,
        conventions_display,
        conventions_effect,
        conventions_table,
        load_conventions_measurement,
    )
    from fb_core.train.config import CONVENTION_CHOICES, RETIRED_CONVENTIONS, TrainConfig

    rows = conventions_table()
    fields = [f.name for f in dataclasses.fields(TrainConfig) if "convention" in f.metadata]
    assert len(fields) >= 8 and {r["field"] for r in rows} == set(fields) == set(CONVENTION_CHOICES)
    for name in fields:
        mine = [r for r in rows if r["field"] == name]
        assert [r["choice"] for r in mine if not r["retired"]] == list(CONVENTION_CHOICES[name])
        assert [r["choice"] for r in mine if r["retired"]] == list(RETIRED_CONVENTIONS.get(name, ()))
        assert all(r["source"] and r["what"] for r in mine)
        assert [r["full"] for r in mine] == [True] + [False] * (len(mine) - 1)  # Meta Motivo's
        assert sum(r["reduced"] for r in mine) == 1 and not any(r["reduced"] and r["retired"] for r in mine)
    # the version-1 choices that no reference uses are retired; the references' alternatives stay
    assert set(RETIRED_CONVENTIONS) == {
        "actor_update",
        "conv_init_gain",
        "action_clamp",
        "acting_noise",
        "z_other_state",
    }
    assert CONVENTION_CHOICES["fb_target_agg"] == ("mean", "min") and CONVENTION_CHOICES["f_init_gain"] == (
        "relu",
        "linear",
    )
    shown, notes = conventions_display(rows)
    assert len(shown) == len(rows) and any("Meta Motivo" in n for n in notes)
    m = load_conventions_measurement()
    assert m is not None, "fb_core/experiments/data/fb_conventions.json (benchmarks/fb_conventions.py at its commit)"
    assert len(m["runs"]) == 2 * len(m["ks"]) * len(m["gammas"]) * len(m["seeds"])
    assert not re.search(r"(^|\s)/[\w.-]+/", m["command"]), m["command"]  # no path of the measuring machine
    effect, notes = conventions_effect(m)
    cells = {(c["arm"], c["k"], c["gamma"]): c for c in m["summary"]["cells"]}
    assert len(effect) == len(cells)
    for row in effect:  # the means the benchmark summarised, now with seed intervals inside [0, 1]
        cell = cells[(row["arm"], row["k"], row["gamma"])]
        for metric, column in EFFECT_METRICS.items():
            if cell[metric] is not None:
                assert row[column]["mean"] == pytest.approx(cell[metric])
        assert 0.0 <= row["success"]["ci_low"] <= row["success"]["ci_high"] <= 1.0
    assert any(m["commit"] in n for n in notes) and any("acceptance check" in n for n in notes)


def test_landscape_reading_says_where_the_maps_go_against_the_paper():
    from fb_core.analysis.landscape import landscape_reading

    def row(col, maxima, reach):
        return {"column": col, "local_maxima": maxima, "reach": reach}

    good = [row("Baseline", 6, 0.4), row("High gamma", 9, 0.3), row("Temp. Abs.", 2, 0.9)]
    bad = [row("Baseline", 2, 0.8), row("High gamma", 9, 0.3), row("Temp. Abs.", 7, 0.5)]
    assert "As the paper says" in landscape_reading(good, "continuous")
    text = landscape_reading(bad, "continuous")
    assert "Against the paper's reading" in text and "the baseline's" in text and "more local maxima" in text
    assert "7 local maxima, 50 %" in text
    assert "rougher than the baseline's (more local maxima and fewer cells" in landscape_reading(bad, "discrete")
    assert "at least as smooth" in landscape_reading(good, "discrete")
    assert "cannot be compared" in landscape_reading(good[:1], "discrete")
