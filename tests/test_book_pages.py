"""The book's pages as sources: no fixed sentence says what the data show (the markdown is
grepped for the claims' trigger words; what the data show is computed output), every figure
page carries a computed "Paper / Here" result and its departures from the paper, and the
titles are the paper's figure numbers with the label in small type."""

import re

import jupytext
import pytest

from fb_core.booktools import build
from fb_core.experiments.figures import PAPER_NUMBERS

NOTEBOOKS = build.notebook_names()

#: Words that state a result ("k helps", "the error falls", "the best k"): allowed in computed
#: output (the Paper / Here lines quote the paper there), never in a page's fixed prose.
TRIGGERS = re.compile(
    r"\b(helps?|hurts?|falls?|rises?|best|does not|improves?|degrades?|beats?|boosts?|raises?)\b", re.IGNORECASE
)


def _cells(name):
    return jupytext.read(build.BOOK_DIR / f"{name}.py").cells


def _prose(text: str) -> str:
    """Markdown without code (fenced blocks, inline code) and math, where words are names."""
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    text = re.sub(r"`[^`]*`", " ", text)
    return re.sub(r"\$[^$]*\$", " ", text)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_no_fixed_sentence_describes_the_data(name):
    hits = []
    for cell in _cells(name):
        if cell.cell_type == "markdown":
            prose = _prose(cell.source)
            hits += [prose[max(0, m.start() - 50) : m.end() + 30].replace("\n", " ") for m in TRIGGERS.finditer(prose)]
    assert hits == [], f"{name}: fixed prose that states a result: {hits}"


def _code(name) -> str:
    return "\n".join(c.source for c in _cells(name) if c.cell_type == "code")


def _title(name):
    md = [c.source for c in _cells(name) if c.cell_type == "markdown"][0]
    heading = re.search(r"^# (.+)$", md, re.M).group(1)
    labels = re.findall(
        r"(?:fig|tab):[\w-]+", (re.search(r"<small>(.*?)</small>", md) or [""])[0] if "<small>" in md else ""
    )
    return heading, labels


FIGURE_PAGES = [n for n in NOTEBOOKS if _title(n)[0].startswith(("Fig.", "Figs."))]


def test_figure_pages_are_the_paper_figures():
    assert len(FIGURE_PAGES) >= 12


@pytest.mark.parametrize("name", FIGURE_PAGES)
def test_every_figure_page_carries_a_computed_paper_here_result(name):
    code = _code(name)
    if name == "environments":  # the mazes: no result to reproduce
        return
    assert "show_paper_here(" in code or "show_landscape(" in code, name
    md = "\n".join(c.source for c in _cells(name) if c.cell_type == "markdown")
    assert "## Paper / Here" in md, name
    if "figure_table(" in code:  # a page of training runs names its departures from the paper
        assert "show_departures(" in code and "## Departures from the paper" in md, name


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_titles_are_short_and_use_the_paper_numbers(name):
    heading, labels = _title(name)
    assert len(heading) <= 40 and "fig:" not in heading and "$" not in heading, heading
    number = re.match(r"(Figs?\.|Table) ([\d]+)(?:(?:,| and) ([\d]+))?", heading)
    if number:
        assert labels, f"{name}: a numbered title needs its paper label in <small> type"
        wanted = {f"{'Table' if number.group(1) == 'Table' else 'Fig.'} {n}" for n in number.groups()[1:] if n}
        assert {PAPER_NUMBERS[label] for label in labels} == wanted, (heading, labels)


def test_the_intro_names_the_paper_and_lists_the_departures():
    md = " ".join(" ".join(c.source for c in _cells("intro") if c.cell_type == "markdown").split())
    assert "Spectral Alignment in Forward–Backward Representations via Temporal Abstraction" in md
    assert "top=5" in _code("intro") and "show_departures(" in _code("intro")


def test_the_check_catches_the_sentences_the_issue_found():
    for sentence in (
        "Without abstraction neither $d$ nor $\\gamma$ helps; $k = 3$ already helps; $k = 50$ starts to hurt.",
        "a larger $k$ (c) does not",
        "fall as $k$ grows",
        "the best $k$ lies around 5",
    ):
        assert TRIGGERS.search(_prose(sentence)), sentence
    assert not TRIGGERS.search(_prose("```\npython cli.py --help\n```\nrun `cli.py --help`"))


@pytest.mark.parametrize(
    "name", [n for n in NOTEBOOKS if n.startswith("continuous_") and n != "continuous_hyperparameters"]
)
def test_every_continuous_figure_page_opens_and_closes_with_the_page_helpers(name):
    """One call opens a figure page (train what the regenerated rung lacks, pick the lead rung) and one closes it (the
    regenerated rung, the provenance footer): fb_core.booktools.pages (issue 43). Analysis never trains."""
    code = _code(name)
    assert code.count("open_figure_page(") == 1 and code.count("close_figure_page(") == 1, name
    assert "train_missing" not in code and "lead_rung(" not in code and "provenance(" not in code, name
