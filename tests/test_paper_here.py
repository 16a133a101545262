"""The "Paper / Here" lines under the figures (fb_core.analysis.paper_here), from crafted
verdict objects with only the keys the claims code keeps: claim, verdict, reason, evidence,
parts (part, what, metric, a, b, outcome, statistic) and budget (updates, paper_updates, seeds)."""

import math

from fb_core.analysis.claims_report import PAPER_WORDS
from fb_core.analysis.paper_here import figure_verdicts, paper_here, paper_here_text
from fb_core.booktools.claims_html import paper_here_html


def _part(name, what, a, b, ma, mb, na, nb, lo, hi, outcome, metric="episodic_return"):
    return {"part": name, "what": what, "metric": metric, "a": a, "b": b, "outcome": outcome,
            "statistic": {"n_a": na, "n_b": nb, "mean_a": ma, "mean_b": mb, "diff": ma - mb, "lower": lo, "upper": hi}}


CONTINUOUS = {
    "claim": 5, "verdict": "inconclusive", "reason": "intervals overlap", "evidence": "(long text)",
    "parts": [_part("(a)", "k > 1 improves return", "k=10", "k=1", 0.247, 0.0533, 3, 3, 0.14, 0.247, "for"),
              _part("(b)", "k=1 poor at d 25", "k=10", "k=1 d=25", 0.247, 0.08, 3, 2, -0.00734, 0.341, "undecided")],
    "budget": {"updates": [3000], "paper_updates": 1_000_000, "seeds": {"k=10": 3, "k=1": 3, "k=1 d=25": 2}},
}
DISCRETE = {"claim": 1, "verdict": "holds", "reason": None, "evidence": "stable rank 7.85 (k=1) -> 1.7 (k=50)"}


def test_the_line_gives_the_paper_then_the_budget_verdict_and_deciding_numbers():
    (e,) = paper_here([CONTINUOUS], seeds_paper=5)
    assert e["paper"] == PAPER_WORDS[5]
    assert e["budget"] == "3,000 updates per run, 2-3 seeds; the paper: 1e6 updates, 5 seeds"
    assert e["verdict"] == "inconclusive" and e["reason"] == "intervals overlap" and e["note"] == ""
    a, b = e["numbers"]
    assert a.startswith("(a) k > 1 improves return (episodic return): k=10 0.247 (n=3) vs k=1 0.0533 (n=3)")
    assert "difference 0.194, interval [0.14, 0.247]: for" in a
    assert "k=1 d=25 0.08 (n=2)" in b and "[-0.00734, 0.341]: undecided" in b
    text = paper_here_text(e)
    assert text.startswith(f"Paper (claim 5): \u201c{PAPER_WORDS[5]}\u201d Here (3,000 updates per run, 2-3 seeds;")
    assert "inconclusive (intervals overlap)" in text
    # the page shows the deciding comparison (the scorecard's: the first undecided part with an interval)
    assert e["deciding"] == b
    html = paper_here_html([e])
    assert "fb-paper-here" in html and "(long text)" not in html and "<li>" not in html
    assert "Deciding: (b) k=1 poor at d 25" in html and "href='claims.html#claim-5'" in html


def test_discrete_not_yet_and_untestable_claims():
    untestable = {"claim": 12, "verdict": "not testable", "reason": None, "evidence": "no image runs at k = 1",
                  "parts": [], "budget": {"updates": [], "paper_updates": 1_000_000, "seeds": {}}}
    not_yet = {"claim": 6, "verdict": "not yet reproduced", "reason": None, "parts": [],
               "evidence": "[reduced] 4 runs of fig:x are not in the store /somewhere/on/this/machine",
               "budget": {"updates": [], "paper_updates": 1_000_000, "seeds": {}}}
    d, u, n = paper_here([DISCRETE, untestable, not_yet], seeds_paper=5)
    assert d["budget"] == "exact computation, no training and no seeds" and d["note"] == DISCRETE["evidence"]
    assert d["numbers"] == []
    assert u["budget"] == "no runs judged" and u["note"] == "no image runs at k = 1"
    assert "/somewhere" not in n["note"] and "sweep" in n["note"]  # a store's path never reaches a page
    log_part = dict(_part("(b)", "larger d raises the Bellman error", "d=100", "d=25", 7.58, 3.9, 2, 2, 0.209, 1.11,
                          "for", "bellman_error"), log_scale=True)
    log_part["statistic"]["diff"] = math.log(7.58 / 3.9)
    (e,) = paper_here([{**CONTINUOUS, "parts": [log_part]}], seeds_paper=5)
    assert "log difference 0.665" in e["numbers"][0]


def test_figure_verdicts_are_the_claims_of_the_figure(tmp_path):
    from fb_core.experiments.figures import FIGURES

    got = figure_verdicts("fig:coverage", "reduced", store=tmp_path)  # an empty store: not yet reproduced
    assert [v["claim"] for v in got] == list(FIGURES["fig:coverage"].claims)
    assert figure_verdicts("fig:cover_full", "reduced", store=tmp_path) == []  # carries none of the 13 claims
