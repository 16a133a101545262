"""Issue 41: the image pilot's go / no-go rule (fb_core/experiments/pilots.py), written before
any pilot ran, on crafted evaluation curves: for (a run that learns), against (a run at the
random floor), borderline (at the threshold), a best-evaluation spike (the rule reads the last
evaluations, not the best), and malformed curves."""

import pytest

from fb_core.errors import UsageError
from fb_core.experiments.pilots import LAST_EVALS, PILOT_MARGIN, floor_high, pilot_decision


def curve(*rates):
    return [{"step": 1000 * (i + 1), "success_rate": r} for i, r in enumerate(rates)]


FLOOR = 0.170  # Four-Rooms, k = 10: the upper end of its random floor's interval


def test_a_run_that_learns_is_go_and_one_at_the_floor_is_not():
    up = pilot_decision(curve(0.10, 0.22, 0.34, 0.40), FLOOR)
    assert up["go"] and up["statistic"] == pytest.approx(0.37) and up["needed"] == pytest.approx(FLOOR + PILOT_MARGIN)
    flat = pilot_decision(curve(0.14, 0.16, 0.12, 0.18), FLOOR)
    assert not flat["go"] and flat["reading"].startswith("NO-GO")
    assert "0.150" in flat["reading"] and "0.270" in flat["reading"]


def test_the_threshold_itself_is_go_and_just_below_is_not():
    at = FLOOR + PILOT_MARGIN
    assert pilot_decision(curve(0.0, at, at), FLOOR)["go"]
    assert not pilot_decision(curve(0.0, at - 0.01, at - 0.01), FLOOR)["go"]


def test_a_spike_in_an_early_evaluation_does_not_make_a_go():
    """The best evaluation (0.5) clears the bar; the last ones do not: the rule reads the last."""
    assert LAST_EVALS == 2
    assert not pilot_decision(curve(0.5, 0.1, 0.12), FLOOR)["go"]


@pytest.mark.parametrize(
    "evals, floor, what",
    [
        (curve(0.4), FLOOR, "1 evaluation"),
        ([], FLOOR, "0 evaluation"),
        (curve(0.2, 1.2), FLOOR, "success_rate in [0, 1]"),
        (curve(0.2, float("nan")), FLOOR, "success_rate in [0, 1]"),
        ([{"step": 1}, {"step": 2}], FLOOR, "needs a success_rate"),
        (curve(0.2, 0.3), 1.5, "invalid random floor"),
    ],
)
def test_malformed_curves_are_refused_by_name(evals, floor, what):
    with pytest.raises(UsageError, match="invalid"):
        try:
            pilot_decision(evals, floor)
        except UsageError as e:
            assert what in str(e), str(e)
            raise


def test_the_floor_is_the_committed_one_and_an_unknown_point_is_refused():
    assert floor_high("four-rooms", 10) == pytest.approx(0.169961)
    with pytest.raises(UsageError, match="no committed random floor"):
        floor_high("four-rooms", 7)
