"""Issue 38, item 5: a part that Holm's correction withholds says so. A part decided against at
level alpha alone but not after Holm's correction over the claim's parts has its interval wholly
on the against side: it gets the reason "withheld by Holm's correction" (not "intervals
overlap"), and its text names the number of parts, the level it faces and the seeds per group
that would decide it there; a part whose interval contains the threshold keeps "intervals
overlap"."""

import math

import numpy as np

from fb_core.analysis.decide import ALPHA, OVERLAP, UNDECIDED, seeds_for_decision
from fb_core.analysis.verdicts import (
    HOLM_WITHHELD,
    INCONCLUSIVE,
    REASONS,
    VOCABULARY,
    Part,
    combine,
    holm_position,
    part_text,
)

_Z = np.array([-1.2649, -0.6325, 0.0, 0.6325, 1.2649])  # five seeds, sample standard deviation 1


def _rows(mean, sd):
    return [{"spectral_entropy": float(mean + sd * z), "seed": i} for i, z in enumerate(_Z)]


def _claim():
    """Three parts "k exceeds k = 1 by at least 0.05": (1) no gain with a small spread, against at
    2.5 % alone (p about 0.02) but above Holm's 0.025/3; (2) and (3) intervals that contain 0.05."""
    return [
        Part(
            "(1)",
            "k=10 exceeds k=1",
            "spectral_entropy",
            "greater",
            "k=10",
            "k=1",
            _rows(0.5, 0.032),
            _rows(0.5, 0.032),
        ),
        Part(
            "(2)", "k=20 exceeds k=1", "spectral_entropy", "greater", "k=20", "k=1", _rows(0.55, 0.03), _rows(0.5, 0.03)
        ),
        Part(
            "(3)", "k=50 exceeds k=1", "spectral_entropy", "greater", "k=50", "k=1", _rows(0.56, 0.03), _rows(0.5, 0.03)
        ),
    ]


def test_a_part_withheld_by_holm_says_so_with_the_parts_and_the_seeds():
    verdict, reason, parts = combine(_claim())
    held, overlap = parts[0], parts[1:]
    assert ALPHA / 3 < held.p_against < ALPHA  # against alone, not after Holm over 3 parts
    assert held.statistic.upper < held.margin  # the interval lies wholly on the against side
    assert held.outcome == UNDECIDED and held.reason == HOLM_WITHHELD
    text = held.text
    assert text == part_text(held)
    assert "intervals overlap" not in text
    assert "withheld by Holm's correction over 3 parts" in text and "against at level 0.025 alone" in text
    assert "at rank 1 of 3" in text and "0.025/3" in text
    need = held.seeds_needed
    assert isinstance(need, int) and need > 5 and f"about {need} seeds per group" in text
    s = held.statistic  # the seeds at the level Holm sets its rank: alpha / 3, more than at alpha alone
    assert need == seeds_for_decision("greater", s.diff, s.sd, held.margin, s.paired, alpha=ALPHA / 3)
    assert need >= seeds_for_decision("greater", s.diff, s.sd, held.margin, s.paired)
    for p in overlap:  # the 95 % interval contains the threshold: intervals overlap
        assert p.statistic.lower <= p.margin <= p.statistic.upper
        assert p.outcome == UNDECIDED and p.reason == OVERLAP and "intervals overlap" in p.text
        assert "Holm" not in p.text
    assert verdict == INCONCLUSIVE
    assert reason == f"{OVERLAP} on (2), (3); {HOLM_WITHHELD} on (1)"


def test_a_withheld_part_alone_is_the_claims_reason_and_the_vocabulary_defines_it():
    parts = _claim()
    parts[1] = Part(
        "(2)", "k=20 exceeds k=1", "spectral_entropy", "greater", "k=20", "k=1", _rows(0.7, 0.03), _rows(0.5, 0.03)
    )  # for
    parts[2] = Part(
        "(3)", "k=50 exceeds k=1", "spectral_entropy", "greater", "k=50", "k=1", _rows(0.72, 0.03), _rows(0.5, 0.03)
    )  # for
    verdict, reason, decided = combine(parts)
    assert [d.outcome for d in decided] == [UNDECIDED, "for", "for"]
    assert (verdict, reason) == (INCONCLUSIVE, HOLM_WITHHELD)
    assert HOLM_WITHHELD in REASONS and HOLM_WITHHELD in VOCABULARY[INCONCLUSIVE]


def test_the_withheld_part_names_the_part_at_which_holm_stopped():
    """Two parts against alone at p about 0.02: the smaller p faces 0.025/2 and is not rejected,
    so the procedure stops there; the other part's text names it."""
    parts = [
        Part("(1)", "a", "spectral_entropy", "greater", "k=10", "k=1", _rows(0.5, 0.032), _rows(0.5, 0.032)),
        Part("(2)", "b", "spectral_entropy", "greater", "k=20", "k=1", _rows(0.501, 0.0325), _rows(0.5, 0.0325)),
    ]
    _, _, decided = combine(parts)
    assert all(d.reason == HOLM_WITHHELD for d in decided)
    pa = [d.p_against for d in decided]
    first, second = (0, 1) if pa[0] < pa[1] else (1, 0)
    assert holm_position(pa, first) == (1, ALPHA / 2, None)
    rank, level, stop = holm_position(pa, second)
    assert (rank, stop) == (2, first) and math.isclose(level, ALPHA)
    assert f"at part {decided[first].part}" in decided[second].text
    assert "stopped" not in decided[first].text


def test_without_power_no_seeds_are_computed():
    _, _, decided = combine(_claim(), power=False)
    assert decided[0].reason == HOLM_WITHHELD and decided[0].seeds_needed is None
