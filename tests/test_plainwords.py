"""Verdicts in plain words (fb_core.analysis.plainwords) and the forest plots in effect units
(fb_core.plots.forest), issue 39: on crafted parts of every kind and outcome, each sentence says
what its interval rules in or out in the claim's own units; a comparison keeps its name across
rungs whatever letter the rule gives it; the findings sentence counts what the verdicts say; a
forest plot marks zero and the threshold on the claim's scale and reads at 9 px or more on a phone."""

from __future__ import annotations

import math

import pytest

from fb_core.analysis.decide import AGAINST, FOR, OVERLAP, UNDECIDED
from fb_core.analysis.verdicts import HOLM_WITHHELD
from fb_core.analysis.plainwords import (
    comparison_name,
    effect_words,
    findings_sentence,
    part_sentence,
    trend_sentence,
    verdict_sentence,
)
from fb_core.analysis.schema import Budget, PartResult, Statistic, Verdict
from fb_core.analysis.verdicts import FAILS, HOLDS, INCONCLUSIVE, NOT_TESTABLE
from fb_core.analysis.registry import CONTINUOUS_CLAIMS

G10 = {"env": "four-rooms", "obs": "state", "k": 10, "gamma": 0.95, "d": 50, "steps": 45000}
G50 = {**G10, "k": 50}


def part(
    diff,
    lower,
    upper,
    *,
    test="greater",
    outcome=FOR,
    reason=None,
    metric="episodic_return",
    margin=0.1,
    log=False,
    name="(a)",
    ga=G10,
    gb=G50,
):
    s = Statistic(
        n_a=5,
        n_b=5,
        mean_a=0.6,
        mean_b=0.6 - diff,
        diff=diff,
        se=0.05,
        df=8.0,
        t=diff / 0.05,
        lower=lower,
        upper=upper,
        paired=False,
        floored=False,
        at_bound=False,
        sd=0.1,
    )
    return PartResult(
        part=name,
        what="words",
        metric=metric,
        test=test,
        a="k=10",
        b="k=50",
        outcome=outcome,
        reason=reason,
        margin=margin,
        log_scale=log,
        level=0.95,
        p_for=0.01,
        p_against=0.5,
        seeds_needed=None,
        statistic=s,
        seeds_a="",
        seeds_b="",
        group_a=dict(ga),
        group_b=dict(gb),
    )


def test_a_comparison_is_named_by_its_groups_not_its_letter_nor_its_budget():
    a = part(0.1, 0.0, 0.2, name="(a)")
    b = part(0.1, 0.0, 0.2, name="(c)", ga={**G10, "steps": 3000}, gb={**G50, "steps": 3000})
    assert comparison_name(a) == comparison_name(b) == "return: k 10 vs k 50, Four-Rooms, gamma 0.95, d 50"
    other_map = part(0.1, 0.0, 0.2, ga={**G10, "env": "large-maze"}, gb={**G50, "env": "large-maze"})
    assert comparison_name(other_map) == "return: k 10 vs k 50, Large-Maze, gamma 0.95, d 50"
    assert comparison_name(a, shared=False) == "return: k 10 vs k 50, Four-Rooms"
    cov = part(0.0, -0.1, 0.1, metric="coverage_agent_at_6000", test="equivalent")
    assert comparison_name(cov).startswith("coverage at 6,000 agent steps: k 10 vs k 50")


@pytest.mark.parametrize(
    "test,outcome,lo,hi,expect",
    [
        # k = 10 against k = 50, "k = 10 exceeds k = 50 by 0.1": the issue's own example, read the other way round
        (
            "greater",
            AGAINST,
            -0.18,
            0.03,
            [
                "does not exceed k = 50 by 0.1 or more",
                "-0.07 [-0.18, +0.03]",
                "whether it is higher at all is not decided",
            ],
        ),
        ("greater", AGAINST, -0.27, -0.04, ["does not exceed", "k = 50 is higher"]),
        ("greater", FOR, 0.12, 0.33, ["k = 10 exceeds k = 50 by 0.1 or more"]),
        (
            "greater",
            UNDECIDED,
            0.05,
            0.33,
            ["whether k = 10 exceeds k = 50 by 0.1 or more is not decided", "reaches both sides of the threshold"],
        ),
        (
            "no_gain",
            FOR,
            -0.11,
            0.03,
            ["k = 10 is not above k = 50 by 0.1 or more", "whether k = 10 is lower is not decided"],
        ),
        ("no_gain", AGAINST, 0.12, 0.3, ["k = 10 is above k = 50 by 0.1 or more"]),
        ("equivalent", FOR, -0.05, 0.05, ["agree within 0.1 either way"]),
        ("equivalent", AGAINST, -0.5, -0.3, ["differ by 0.1 or more", "k = 50 is higher"]),
    ],
)
def test_each_kind_and_outcome_in_plain_words(test, outcome, lo, hi, expect):
    diff = (lo + hi) / 2 if test != "greater" or outcome != AGAINST or lo != -0.18 else -0.07
    text = part_sentence(
        part(diff, lo, hi, test=test, outcome=outcome, reason=OVERLAP if outcome == UNDECIDED else None)
    )
    assert text.startswith("return on Four-Rooms: ")
    for e in expect:
        assert e in text, (e, text)


def test_a_ratio_metric_is_said_as_a_factor_and_a_withheld_part_says_holm():
    p = part(
        math.log(1.24),
        math.log(0.99),
        math.log(1.55),
        test="no_gain",
        outcome=UNDECIDED,
        reason=HOLM_WITHHELD,
        metric="bellman_error",
        margin=math.log(1.25),
        log=True,
    )
    text = part_sentence(p)
    assert "within a factor of 1.25 above" in text and "x1.24 [x0.99, x1.55]" in text
    assert "withheld by Holm's correction" in text


def verdict(claim, v, parts, reason=None, steps=45000):
    return Verdict(
        claim=claim,
        verdict=v,
        reason=reason,
        evidence="e",
        parts=tuple(parts),
        budget=Budget(updates=(steps,), paper_updates=1_000_000, paper_seeds=5, seeds={"a": 5, "b": 5}),
    )


def test_the_verdict_sentence_names_its_deciding_parts():
    against = part(-0.07, -0.18, 0.03, outcome=AGAINST)
    ok = part(0.5, 0.4, 0.6, name="(b)", ga={**G10, "k": 10}, gb={**G10, "k": 1})
    text = verdict_sentence(verdict(6, FAILS, [ok, against]))
    assert text.startswith("Does not hold: the part decided against the claim") and effect_words(against) in text
    assert effect_words(ok) not in text
    holds = verdict_sentence(verdict(5, HOLDS, [ok, part(0.3, 0.15, 0.45, name="(c)", ga=G10, gb={**G10, "k": 3})]))
    assert holds.startswith("Holds: all 2 parts") and "+0.30 [+0.15, +0.45]" in holds  # the weakest link
    two = verdict_sentence(
        verdict(
            10,
            FAILS,
            [against, part(-0.07, -0.17, 0.03, outcome=AGAINST, name="(4)", ga={**G10, "d": 25}, gb={**G50, "d": 25})],
        )
    )
    assert "at gamma 0.95, d 50" in two and "at gamma 0.95, d 25" in two  # alike groups: their settings said
    nt = Verdict(claim=12, verdict=NOT_TESTABLE, reason="no image runs", evidence="x")
    assert verdict_sentence(nt) == "Not testable: no image runs."


def test_the_trend_follows_one_comparison_up_the_ladder():
    cols = [
        (
            rung,
            [
                verdict(
                    6,
                    FAILS,
                    [
                        part(
                            d,
                            d - 0.1,
                            d + 0.1,
                            outcome=AGAINST,
                            name=letter,
                            ga={**G10, "steps": s},
                            gb={**G50, "steps": s},
                        )
                    ],
                    steps=s,
                )
            ],
        )
        for rung, d, letter, s in (
            ("reduced", -0.23, "(a)", 3000),
            ("extended", -0.09, "(c)", 15000),
            ("long", -0.07, "(a)", 45000),
        )
    ]
    text = trend_sentence(cols, 6)
    assert text == (
        "return: k 10 vs k 50, Four-Rooms, gamma 0.95, d 50: -0.23 (reduced) -> -0.09 (extended) -> "
        "-0.07 (long); its size shrinks as the budget grows."
    )
    cols[1] = (
        "extended",
        [
            verdict(
                6,
                INCONCLUSIVE,
                [part(0.1, 0.0, 0.2, outcome=UNDECIDED, reason=OVERLAP, ga={**G10, "d": 25}, gb={**G50, "d": 25})],
            )
        ],
    )
    assert "not compared on extended" in trend_sentence(cols, 6)
    assert trend_sentence(cols[:1], 6) is None


def test_the_findings_sentence_counts_the_verdicts_of_the_strongest_column():
    exact = Verdict(claim=1, verdict=HOLDS, reason=None, evidence="e")
    cols = [
        ("reduced", [exact, verdict(6, INCONCLUSIVE, [part(0, -0.1, 0.1, outcome=UNDECIDED)])]),
        (
            "long",
            [
                verdict(6, FAILS, [part(-0.07, -0.18, 0.03, outcome=AGAINST)]),
                verdict(5, HOLDS, [part(0.5, 0.4, 0.6)]),
                Verdict(12, NOT_TESTABLE, "none", "e"),
            ],
        ),
    ]
    text = findings_sentence(cols)
    assert text.startswith(
        "On the long rung (45,000 updates per run, 4.5 % of the paper's 1,000,000; 5 seeds per group"
    )
    assert text.endswith(
        "of the paper's 4 claims 2 (1, 5) hold, 1 (6) do not hold, none is inconclusive and 1 (12) "
        "is not testable; claim 1 is an exact computation on the gridworld."
    )


def test_the_forest_is_on_the_claims_scale_and_reads_on_a_phone():
    from fb_core.plots.forest import forest, forest_rows
    from fb_core.plots.legibility import PHONE_MIN_LABEL_PX, figure_problems

    ratio = part(
        math.log(6.0),
        math.log(5.2),
        math.log(7.0),
        test="equivalent",
        outcome=AGAINST,
        metric="normalized_bellman_error",
        margin=math.log(1.25),
        log=True,
        name="(a)",
    )
    ret = part(-0.07, -0.18, 0.03, outcome=AGAINST)
    cols = {
        "reduced": [verdict(14, FAILS, [ratio]), verdict(6, FAILS, [ret])],
        "long": [verdict(14, FAILS, [ratio]), verdict(6, FAILS, [ret])],
    }
    rows = forest_rows(cols, 14)
    assert len(rows) == 2 and {r["comparison"] for r in rows} == {comparison_name(ratio)}
    fig = forest(rows)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log"
    vlines = sorted(
        round(ln.get_xdata()[0], 6)
        for ln in ax.lines
        if len(set(ln.get_xdata())) == 1 and len(ln.get_xdata()) == 2 and tuple(ln.get_ydata()) == (0, 1)
    )
    assert vlines == sorted(round(x, 6) for x in (1 / 1.25, 1.0, 1.25))  # no effect, and the two thresholds
    probs = figure_problems(fig)
    assert probs["phone"]["label_px_phone"] >= PHONE_MIN_LABEL_PX and not probs["legend_overlaps"]
    fig6 = forest(forest_rows(cols, 6))
    xs = sorted(round(ln.get_xdata()[0], 6) for ln in fig6.axes[0].lines if tuple(ln.get_ydata()) == (0, 1))
    assert xs == [0.0, 0.1]  # zero and the threshold on the return's own scale


def test_a_wide_table_is_stacked_on_a_phone():
    """The budget ladder (intro) and the budget table (rules page) were 646 px wide in a 358 px
    column: on a phone each row becomes a block of "header: value" lines."""
    from fb_core.booktools.claims_html import budget_html
    from fb_core.booktools.tables_html import stack_on_phone

    out = stack_on_phone(
        "<table class='x'><tr><th>rung</th><th>runs <small>all</small></th></tr>"
        "<tr><td>long</td><td>135</td></tr></table>",
        "fb-stack",
    )
    assert "<table class='x fb-stack'>" in out and "<td data-label='rung'>long</td>" in out
    assert "<td data-label='runs all'>135</td>" in out and "@media (max-width:600px)" in out
    page = budget_html("reduced")
    assert "fb-stack" in page and "data-label='gradient updates per run'" in page


def test_a_pandas_table_of_four_or_more_columns_is_stacked_on_a_phone():
    """The tables under figures (show_summary, show_table: pandas Stylers) of 4 to 11 columns were
    squeezed into the 358 px column, their headers broken a letter a line ("e pi s o di c"): on a
    phone each row is a block of "header: value" lines, the header row hidden; a table of 3
    columns fits as it is. The browser test refuses any cell under 44 px wide at 390 px."""
    import pandas as pd

    from fb_core.booktools.tables_html import STYLER_STACK_CLASS, stack_styler_on_phone

    def styled(cols):
        return (
            pd.DataFrame({c: [i, i + 1] for i, c in enumerate(cols)})
            .style.hide(axis="index")
            .set_table_attributes("class='fb-table table'")
            .set_caption("cap")
            .to_html()
        )

    out = stack_styler_on_phone(styled(["k", "seeds", "episodic return", "random floor"]))
    assert f"class='fb-table table {STYLER_STACK_CLASS}'" in out
    assert out.count("data-label='episodic return'") == 2 and out.count("data-label='k'") == 2
    assert f"table.{STYLER_STACK_CLASS} thead{{display:none}}" in out and "@media (max-width:600px)" in out
    assert "<caption>cap</caption>" in out  # the caption stays, shown above the stacked rows
    narrow = styled(["k", "seeds", "mean"])
    assert stack_styler_on_phone(narrow) == narrow


def test_every_forest_of_crafted_verdicts_is_legible():
    """Contrast (texts over the shaded side of the threshold), legends, overlapping texts: none, on the
    claims page's forest of crafted verdicts of every claim."""
    from test_claims import anti_world, paper_world, table

    from fb_core.analysis import claims as C
    from fb_core.experiments.profiles import REDUCED
    from fb_core.plots.forest import forest, forest_rows
    from fb_core.plots.legibility import figure_problems

    by = {
        "reduced": C.judge_results(table(paper_world, noise=0.01, extra_slices=True), REDUCED),
        "extended": C.judge_results(table(anti_world, noise=0.01, steps=15_000, extra_slices=True), REDUCED),
    }
    for n in CONTINUOUS_CLAIMS:
        rows = forest_rows(by, n)
        if rows:
            p = figure_problems(forest(rows))
            assert not p["low_contrast"] and not p["legend_overlaps"] and not p["text_overlaps"], (n, p)
            assert p["phone"]["label_px_phone"] >= 9, (n, p["phone"])
