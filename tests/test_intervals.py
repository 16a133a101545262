"""Seed intervals (fb_core.analysis.intervals): inside the metric's range, the seeds' range with
two seeds, one confidence level; and the departures from the paper and the Q landscape of the
cover figures, from crafted inputs."""

import math

import numpy as np
import pytest

from fb_core.analysis.intervals import (
    LEVEL,
    RANGE_RULE,
    T_RULE,
    describe_rule,
    error_bar,
    out_of_range,
    seed_interval,
    summarise,
)


def test_rates_stay_in_the_unit_interval_where_a_plain_t_interval_leaves_it():
    from fb_core.analysis.stats import mean_ci

    seeds = [0.0, 0.02, 0.3]  # a plain 95 % t-interval goes below 0
    assert mean_ci(seeds)["ci_low"] < 0
    a = seed_interval(seeds, "success_rate")
    assert a["rule"] == T_RULE and 0.0 <= a["ci_low"] <= a["mean"] <= a["ci_high"] <= 1.0
    b = seed_interval([0.9, 0.95, 1.0], "coverage")
    assert 0.0 <= b["ci_low"] <= b["mean"] <= b["ci_high"] <= 1.0


def test_positive_metrics_stay_above_their_lowest_value():
    a = seed_interval([14.9, 3.0, 20.0], "stable_rank")  # stable rank >= 1
    assert a["rule"] == T_RULE and 1.0 <= a["ci_low"] <= a["mean"] <= a["ci_high"]
    b = seed_interval([0.5, 7.0, 9.0], "bellman_error")
    assert 0.0 < b["ci_low"] <= b["mean"] <= b["ci_high"]


def test_two_seeds_give_their_range_one_seed_no_interval_equal_seeds_their_value():
    a = seed_interval([0.04, 0.08], "success_rate")
    assert a["rule"] == RANGE_RULE and (a["ci_low"], a["ci_high"]) == (0.04, 0.08)
    one = seed_interval([0.3], "success_rate")
    assert one["n"] == 1 and math.isnan(one["ci_low"]) and error_bar(one) == (0.0, 0.0)
    same = seed_interval([0.0, 0.0, 0.0], "success_rate")
    assert same["ci_low"] == same["ci_high"] == 0.0
    assert seed_interval([1.0, None, float("nan"), 3.0], "stable_rank")["n"] == 2


def test_the_t_interval_is_at_the_one_level_on_the_transformed_scale():
    from scipy import stats

    x = np.array([0.2, 0.3, 0.4])
    y = np.log(x / (1 - x))
    half = stats.t.ppf(0.5 + LEVEL / 2, 2) * y.std(ddof=1) / np.sqrt(3)
    a = seed_interval(x, "success_rate")
    assert a["ci_low"] == pytest.approx(1 / (1 + np.exp(-(y.mean() - half))))
    assert a["ci_high"] == pytest.approx(1 / (1 + np.exp(-(y.mean() + half))))
    assert seed_interval([1.0, 2.0, 3.0], "unbounded metric")["ci_low"] < 0  # no range: a plain t-interval


def test_summarise_groups_and_describes_and_out_of_range_finds_bad_bounds():
    rows = [
        {"k": k, "seed": s, "success_rate": v}
        for k, vals in ((1, (0.0, 0.02)), (10, (0.2, 0.25, 0.3)))
        for s, v in enumerate(vals)
    ]
    aggs = summarise(rows, ["k"], "success_rate")
    assert [(a["k"], a["n"], a["rule"]) for a in aggs] == [(1, 2, RANGE_RULE), (10, 3, T_RULE)]
    text = describe_rule(a["n"] for a in aggs)
    assert "95 %" in text and "2 seeds the range" in text
    assert out_of_range(aggs) == []
    bad = [
        {"metric": "success_rate", "ci_low": -0.43, "ci_high": 0.59},
        {"metric": "stable_rank", "ci_low": -2.5, "ci_high": 7.8},
        {"metric": "coverage", "ci_low": 0.1, "ci_high": 2.12},
    ]
    assert out_of_range(bad) == bad
    assert out_of_range([{"metric": "whatever", "ci_low": -5.0, "ci_high": 5.0}]) == []


def test_departures_name_the_settings_that_differ_from_the_paper():
    from fb_core.analysis.departures import TOP, departures

    rows = [
        {
            "env": "four-rooms",
            "obs": "state",
            "gamma": 0.95,
            "d": 50,
            "k": k,
            "seed": s,
            "success_rate": fb,
            "random_success_rate": rnd,
        }
        for k, fb, rnd in ((1, 0.05, 0.06), (10, 0.25, 0.06))
        for s in (0, 1)
    ]
    deps = departures("reduced", "fig:abtations_k_vs_z_vs_gamma", rows)
    by = {d["key"]: d for d in deps}
    assert by["steps"]["paper"] == "1,000,000" and by["hidden"]["paper"] == "256" and by["hidden"]["here"] == "64"
    assert by["d"]["paper"] == "100" and by["d"]["here"] == "50" and by["lr"]["why"]
    assert "k=1: 0.05 vs 0.06 (-0.01)" in by["random"]["here"] and "k=10: 0.25 vs 0.06 (+0.19)" in by["random"]["here"]
    assert [d["key"] for d in deps][:TOP] == ["steps", "seeds", "lr", "hidden", "random"]
    assert departures("full", "fig:abtations_k_vs_z_vs_gamma", rows) == []
    assert "random" not in {d["key"] for d in departures("reduced")}  # no rows: no random level


def test_q_landscape_counts_local_maxima_and_where_ascent_ends():
    from fb_core.analysis.landscape import goal_cell, q_landscape

    smooth = -np.abs(np.arange(5)[:, None] - 2.0) - np.abs(np.arange(5)[None, :] - 2.0)  # one peak at (2, 2)
    assert q_landscape(smooth, (2, 2)) == {"free_cells": 25, "local_maxima": 1, "reach": 1.0, "max_at_goal": True}
    bumpy = smooth.copy()
    bumpy[0, 0] = 5.0  # a false maximum in a corner, larger than the goal's
    bumpy[1, 1] = np.nan  # a wall
    got = q_landscape(bumpy, (2, 2))
    assert got["free_cells"] == 24 and got["local_maxima"] == 2 and not got["max_at_goal"] and got["reach"] < 1.0
    assert goal_cell((10, 10), (3.2, 7.0)) == (7, 3)
    assert goal_cell((10, 10), (0.5, 9.9), extent=(0.0, 10.0, 0.0, 10.0)) == (9, 0)


def test_best_k_text_names_the_best_k_against_the_papers_optimum():
    from fb_core.analysis.intervals import best_k_text

    rows = [
        {"k": k, "episodic_return": v + 0.01 * s, "seed": s}
        for s in range(3)
        for k, v in ((1, 0.1), (10, 0.5), (20, 0.7))
    ]
    text = best_k_text(rows)
    assert text.startswith("The best k here is 20: 0.71") and "at k = 10, the paper's optimum" in text
    assert "do not overlap" in text
    assert "the paper's optimum." in best_k_text([r for r in rows if r["k"] != 20])
    assert "was not trained" in best_k_text([r for r in rows if r["k"] != 10])
    assert best_k_text([]) == "No runs on this slice: no best k."
