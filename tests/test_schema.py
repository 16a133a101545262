"""The verdict objects (fb_core.analysis.schema): one schema for every claim's result and one
JSON form of it, which the CLI, the pages and the golden file share."""

from __future__ import annotations

import functools
import json
import math

import pytest

from fb_core.analysis import claims as C
from fb_core.analysis.claims_discrete import discrete_claims
from fb_core.analysis.schema import SCHEMA_VERSION, Budget, PartResult, Statistic, Verdict, verdicts_json
from fb_core.discrete.settings import discrete_settings
from fb_core.experiments.profiles import REDUCED

from test_claims import anti_world, paper_world, table
from fb_core.analysis.registry import CLAIM_NUMBERS


@functools.lru_cache(maxsize=1)
def _verdicts():
    return tuple(
        list(discrete_claims(discrete_settings("reduced")))
        + C.judge_results(table(paper_world, noise=0.01), REDUCED)
        + C.judge_results(table(anti_world, noise=0.3, seeds=(0, 1)), REDUCED)
    )  # computed once


def test_every_claim_returns_the_one_typed_schema():
    vs = _verdicts()
    assert all(isinstance(v, Verdict) for v in vs) and sorted({v.claim for v in vs}) == list(CLAIM_NUMBERS)
    for v in vs:
        assert all(isinstance(p, PartResult) and isinstance(p.statistic, Statistic) for p in v.parts)
        if v.claim >= 4:
            assert isinstance(v.budget, Budget)
        else:  # an exact computation: no budget, its checks by name instead of parts
            assert v.budget is None and v.parts == () and v.checks


def test_the_json_form_is_strict_json_and_reads_back_to_the_same_object():
    vs = _verdicts()
    text = json.dumps(verdicts_json(vs), allow_nan=False)  # NaN and infinities as null
    back = [Verdict.from_json(d) for d in json.loads(text)]
    assert [b.to_json() for b in back] == verdicts_json(vs)
    assert all(d["schema"] == SCHEMA_VERSION for d in json.loads(text))
    # an object without NaN reads back equal, field by field
    clean = [
        v
        for v in vs
        if v.claim >= 4
        and v.parts
        and all(math.isfinite(p.statistic.lower) and math.isfinite(p.p_for) for p in v.parts)
    ]
    assert clean
    for v, b in zip(vs, back):
        if v in clean:
            assert b == v


def test_the_golden_record_is_a_subset_of_the_json_form():
    for v in _verdicts():
        rec, full = v.record(), v.to_json()
        assert {k: full[k] for k in ("claim", "verdict", "reason")} == {
            k: rec[k] for k in ("claim", "verdict", "reason")
        }
        assert rec["budget"] == full["budget_text"] and len(rec["parts"]) == len(full["parts"])
        for r, p in zip(rec["parts"], full["parts"]):
            assert (r["part"], r["outcome"], r["n_a"]) == (p["part"], p["outcome"], p["statistic"]["n_a"])


def test_an_unknown_schema_is_refused_with_its_version():
    d = _verdicts()[5].to_json()
    with pytest.raises(ValueError, match=r"unknown verdict schema 99: this code reads version 1"):
        Verdict.from_json({**d, "schema": 99})


def test_a_part_holm_withheld_says_so_with_the_seeds_at_holms_level():
    """A part decided against at level alpha alone but not after Holm's correction is undecided
    by the correction, not by its spread: its reason says so (not "intervals overlap"), its note
    gives the parts, and its power line the seeds at the level Holm sets it (tests/test_holm_label.py
    crafts one). A record in the older form (reason "intervals overlap" with such a note, from a
    verdict JSON written before) still prints no power line."""
    from dataclasses import replace

    from fb_core.analysis.verdicts import HOLM_WITHHELD, part_text

    p = next(p for v in _verdicts() for p in v.parts if p.statistic.has_interval)
    held = replace(
        p,
        outcome="undecided",
        reason=HOLM_WITHHELD,
        seeds_needed=7,
        note="against at level 0.025 alone (p = 0.004), withheld by Holm's correction over 9 parts: at "
        "rank 1 of 9 its p-value must fall below 0.025/9 = 0.00278",
    )
    text = part_text(held)
    assert "withheld by Holm's correction over 9 parts" in text and "intervals overlap" not in text
    assert "about 7 seeds per group" in text and "Holm's procedure sets it" in text
    old = replace(
        p,
        outcome="undecided",
        reason="intervals overlap",
        seeds_needed=None,
        note="against at level 0.025 alone, not after Holm's correction over 9 parts",
    )
    text = part_text(old)
    assert "not after Holm's correction over 9 parts" in text
    assert "seeds per group" not in text and "sits at the threshold" not in text
    plain = part_text(replace(old, note=None))
    assert "sits at the threshold" in plain  # an undecided part without a decision at any seeds says so
