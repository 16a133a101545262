"""The scorecard (fb_core.analysis.scorecard): one row per claim, one column per rung and
committed slice, each cell the verdict with its deciding effect, and a computed line of why."""

from __future__ import annotations

import math

from fb_core.analysis import claims as C
from fb_core.booktools.claims_html import scorecard_html
from fb_core.analysis.scorecard import deciding_part, effect_text, scorecard, scorecard_text
from fb_core.analysis.verdicts import FAILS, HOLDS
from fb_core.experiments.profiles import REDUCED

from test_claims import anti_world, paper_world, table
from fb_core.analysis.registry import CLAIM_NUMBERS


def _worlds():
    good = C.judge_results(table(paper_world, noise=0.01, extra_slices=True), REDUCED)
    bad = C.judge_results(table(anti_world, noise=0.01, steps=15_000, extra_slices=True), REDUCED)
    return {"reduced": good, "extended": bad}


def test_every_claim_has_a_row_and_every_column_a_cell_with_the_deciding_effect():
    by = _worlds()
    card = scorecard(by, {"long-1": by["reduced"]})
    assert card["columns"] == ["reduced", "extended", "long-1"]
    rows = {r["claim"]: r for r in card["rows"]}
    assert sorted(rows) == list(CLAIM_NUMBERS)
    six = rows[6]
    assert six["cells"]["reduced"]["verdict"] == HOLDS and six["cells"]["extended"]["verdict"] == FAILS
    v = next(x for x in by["extended"] if x.claim == 6)
    p = deciding_part(v)
    assert p.outcome == "against" and six["cells"]["extended"]["effect"] == effect_text(p)
    s = p.statistic
    assert effect_text(p) == f"{s.diff:+.2f} [{s.lower:+.2f}, {s.upper:+.2f}]"
    # the why line reads the strongest column that judges the claim, and lists each column's verdict
    assert six["why"].startswith("On long-1 (") and "at every budget" not in six["why"]  # the columns disagree
    same = {r["claim"]: r for r in scorecard({"reduced": by["reduced"], "extended": by["reduced"]})["rows"]}
    assert same[6]["why"].endswith("holds at every budget trained (reduced, extended).")
    # a ratio metric's effect is shown as a ratio
    q = next(p for x in by["reduced"] for p in x.parts if p.log_scale)
    assert effect_text(q).startswith(f"x{math.exp(q.statistic.diff):.2g} [")


def test_a_holds_cell_shows_its_weakest_part():
    v = next(x for x in _worlds()["reduced"] if x.claim == 5)
    p = deciding_part(v)
    rooms = [(q.statistic.lower - q.margin) for q in v.parts]
    assert p.statistic.lower - p.margin == min(rooms)


def test_the_html_and_text_forms():
    card = scorecard(_worlds())
    html = scorecard_html(card)
    assert html.count("<tr class='why'>") == 16 and "href='claims.html#claim-6'" in html
    assert "overflow-x:auto" in html  # on a phone the table scrolls rather than cut a column off
    text = scorecard_text(card)
    assert text.count("why:") == 16 and "claim 6:" in text


def test_an_exact_claims_why_quotes_its_deciding_series():
    from fb_core.analysis.schema import Verdict

    v = Verdict(
        claim=1,
        verdict=HOLDS,
        reason=None,
        evidence="gamma=0.9: stable rank 17.1 (k=1) -> 3.89 (k=50); entropy 0.796 -> 0.811: does not hold | "
        "gamma=0.95 (the paper's, deciding): stable rank 7.85 (k=1) -> 1.69 (k=50); entropy falls: holds",
    )
    row = scorecard({"reduced": [v]})["rows"][0]
    assert (
        row["why"].startswith("Holds: gamma=0.95 (the paper's, deciding): stable rank 7.85")
        and "0.9:" not in row["why"]
    )
