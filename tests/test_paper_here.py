"""The "Paper / Here" lines under the figures (fb_core.analysis.paper_here), from crafted
verdict objects (fb_core.analysis.schema: Verdict, PartResult, Statistic, Budget)."""

import math
from dataclasses import replace

from fb_core.analysis.claims_report import PAPER_WORDS
from fb_core.analysis.paper_here import figure_verdicts, paper_here, paper_here_text
from fb_core.analysis.schema import Budget, PartResult, Statistic, Verdict
from fb_core.booktools.claims_html import paper_here_html


def _part(name, what, a, b, ma, mb, na, nb, lo, hi, outcome, metric="episodic_return", log_scale=False, diff=None):
    diff = ma - mb if diff is None else diff
    stat = Statistic(
        n_a=na,
        n_b=nb,
        mean_a=ma,
        mean_b=mb,
        diff=diff,
        se=math.nan,
        df=math.nan,
        t=math.nan,
        lower=lo,
        upper=hi,
        paired=False,
        floored=False,
        at_bound=False,
        sd=math.nan,
    )
    return PartResult(
        part=name,
        what=what,
        metric=metric,
        test="greater",
        a=a,
        b=b,
        outcome=outcome,
        reason=None if outcome == "for" else "intervals overlap",
        margin=0.1,
        log_scale=log_scale,
        level=0.95,
        p_for=math.nan,
        p_against=math.nan,
        seeds_needed=None,
        statistic=stat,
        seeds_a="-",
        seeds_b="-",
    )


CONTINUOUS = Verdict(
    claim=5,
    verdict="inconclusive",
    reason="intervals overlap",
    evidence="(long text)",
    parts=(
        _part("(a)", "k > 1 improves return", "k=10", "k=1", 0.247, 0.0533, 3, 3, 0.14, 0.247, "for"),
        _part("(b)", "k=1 poor at d 25", "k=10", "k=1 d=25", 0.247, 0.08, 3, 2, -0.00734, 0.341, "undecided"),
    ),
    budget=Budget(updates=(3000,), paper_updates=1_000_000, seeds={"k=10": 3, "k=1": 3, "k=1 d=25": 2}),
)
DISCRETE = Verdict(claim=1, verdict="holds", reason=None, evidence="stable rank 7.85 (k=1) -> 1.7 (k=50)")


def test_the_line_gives_the_paper_then_the_budget_verdict_and_deciding_numbers():
    (e,) = paper_here([CONTINUOUS], seeds_paper=5)
    assert e["paper"] == PAPER_WORDS[5]
    assert e["budget"] == "3,000 updates per run, 2-3 seeds; the paper: 1e6 updates, 5 seeds"
    assert e["verdict"] == "inconclusive" and e["reason"] == "intervals overlap" and e["note"] == ""
    a, b = e["numbers"]
    # each part in the rules' own words (verdicts.part_text), as the CLI and the claims page write it
    assert a.startswith("(a) k > 1 improves return: k=10 0.247 (seeds -, n=3) vs k=1 0.0533 (seeds -, n=3)")
    assert "difference 0.194, 95 % interval [0.14, 0.247]" in a and a.endswith(": for")
    assert "k=1 d=25 0.08 (seeds -, n=2)" in b and "[-0.00734, 0.341]" in b and ": undecided (intervals overlap)" in b
    text = paper_here_text(e)
    assert text.startswith(f"Paper (claim 5): \u201c{PAPER_WORDS[5]}\u201d Here (3,000 updates per run, 2-3 seeds;")
    assert "inconclusive (intervals overlap)" in text
    # the page shows the deciding comparison (the scorecard's: the first undecided part with an interval)
    assert e["deciding"] == b
    html = paper_here_html([e])
    assert "fb-paper-here" in html and "(long text)" not in html and "<li>" not in html
    assert "Deciding: (b) k=1 poor at d 25" in html and "href='claims.html#claim-5'" in html


def test_discrete_not_yet_and_untestable_claims():
    untestable = Verdict(
        claim=12,
        verdict="not testable",
        reason=None,
        evidence="no image runs at k = 1",
        budget=Budget(paper_updates=1_000_000),
    )
    not_yet = Verdict(
        claim=6,
        verdict="not yet reproduced",
        reason=None,
        budget=Budget(paper_updates=1_000_000),
        evidence="[reduced] 4 runs of fig:x are not in the store /somewhere/on/this/machine",
    )
    d, u, n = paper_here([DISCRETE, untestable, not_yet], seeds_paper=5)
    assert d["budget"] == "exact computation, no training and no seeds" and d["note"] == DISCRETE.evidence
    assert d["numbers"] == []
    assert u["budget"] == "no runs judged" and u["note"] == "no image runs at k = 1"
    assert "/somewhere" not in n["note"] and "sweep" in n["note"]  # a store's path never reaches a page
    log_part = _part(
        "(b)",
        "larger d raises the Bellman error",
        "d=100",
        "d=25",
        7.58,
        3.9,
        2,
        2,
        0.209,
        1.11,
        "for",
        "bellman_error",
        log_scale=True,
        diff=math.log(7.58 / 3.9),
    )
    (e,) = paper_here([replace(CONTINUOUS, parts=(log_part,))], seeds_paper=5)
    assert "log difference 0.665" in e["numbers"][0]


def test_figure_verdicts_are_the_claims_of_the_figure(tmp_path):
    from fb_core.experiments.figures import FIGURES

    got = figure_verdicts("fig:coverage", "reduced", store=tmp_path)  # an empty store: not yet reproduced
    assert [v.claim for v in got] == list(FIGURES["fig:coverage"].claims)
    assert figure_verdicts("fig:cover_full", "reduced", store=tmp_path) == []  # carries none of the 16 claims
