"""The repository documents itself: what it ships cites only what it ships.

A user clones the repository and nothing else, so no tracked text file may send the reader to
a folder outside it (``shared/...``, ``../shared``, "the shared folder": the developers' notes
and the paper's source lived there); the paper is cited by its title and the design knowledge
lives in ``docs/``. Every ``docs/...md`` a docstring, comment or page cites must exist, and
so must a section it names in quotes (``docs/fb-algorithm.md, "Losses"``) and the target of
every relative link in the Markdown files.
"""

from __future__ import annotations

import re
import subprocess
import warnings
from pathlib import Path

import pytest

from fb_core.booktools.browser import CLUSTER_EXAMPLE_REF, OUTSIDE_REF

ROOT = Path(__file__).resolve().parents[1]
TEXT_SUFFIXES = (".py", ".md", ".yml", ".toml", ".txt")

#: A reference to a place outside the repository, and the cluster example paths left out of it:
#: the patterns the book's browser check applies to every built page (fb_core/booktools/browser.py).
OUTSIDE = re.compile(OUTSIDE_REF, re.IGNORECASE)
CLUSTER_EXAMPLE = re.compile(CLUSTER_EXAMPLE_REF)

#: Files owned by others that still cite a path outside the repository, with what they cite.
#: Their owners fix them, then remove the entry; empty this once every owner has.
#: (Checked and clean when this test was written: fb_core/analysis/claims.py,
#: claims_discrete.py, claims_report.py, decide.py, verdicts.py, operating.py,
#: fb_core/plots/claims.py, book/claims.py, tests/test_claims.py, fb_core/commands/experiments.py,
#: fb_core/experiments/executors.py, sweep.py, .ci/*, tests/test_slurm.py,
#: tests/slurm_cluster.py; docs/running-at-scale.md holds only CLUSTER_EXAMPLE paths.)
ALLOWED_OUTSIDE: dict[str, str] = {}

#: A citation of a file of docs/, optionally with a #anchor and a quoted section name after it.
DOC_CITE = re.compile(
    r"(?<![\w/.-])(docs/[\w./-]+?\.md)(?:#([\w-]+))?`{0,2}"
    r"(?:(?:,\s*|\s*\(\s*)\"([^\"]+)\")?"
)
#: A Markdown link to a relative target: [text](target) with no scheme.
MD_LINK = re.compile(r"\[[^\]]*\]\((?![a-z][\w+.-]*:)([^)\s]*)\)")


def tracked_text_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    names = [n for n in out.decode().split("\0") if n.endswith(TEXT_SUFFIXES)]
    return [ROOT / n for n in names if (ROOT / n).is_file()]


def outside_references(text: str) -> list[tuple[int, str]]:
    """(line, text) of every reference to a place outside the repository, cluster examples left out."""
    hits = []
    for no, line in enumerate(text.splitlines(), start=1):
        masked = CLUSTER_EXAMPLE.sub("", line)
        if OUTSIDE.search(masked):
            hits.append((no, line.strip()))
    return hits


def slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\s-]", "", heading.strip().lower().replace("`", ""))
    return re.sub(r"\s", "-", text)


def headings(path: Path) -> list[str]:
    lines = path.read_text().splitlines()
    out, fence = [], False
    for line in lines:
        if line.startswith("```"):
            fence = not fence
        elif not fence and re.match(r"#{1,6} ", line):
            out.append(line.lstrip("#").strip())
    return out


def _norm(text: str) -> str:
    """A section name as cited across lines of a docstring or comment: comment markers and
    runs of white space collapsed."""
    return re.sub(r"\s+", " ", re.sub(r"\n\s*#", " ", text)).strip().lower()


FILES = tracked_text_files()
SELF = Path(__file__).resolve()


def test_the_cluster_examples_are_the_only_outside_paths_of_running_at_scale():
    """The exemption is for example paths only: a real reference in the same file is caught."""
    assert outside_references("export RUNS=/shared/fb-runs LOGS=/shared/fb-logs") == []
    assert outside_references("see /shared/fb-runs and shared/reference/x.md")
    assert outside_references("the paper in `shared/paper/`") and outside_references("../shared/notes.md")
    assert outside_references("its source is in the project's shared folder")
    assert not outside_references("one z shared by all rows; the shared maze maps")


def test_no_tracked_file_cites_a_place_outside_the_repository():
    found, stale = {}, []
    for path in FILES:
        if path.resolve() == SELF:
            continue
        rel = path.relative_to(ROOT).as_posix()
        hits = outside_references(path.read_text(errors="replace"))
        if hits and rel not in ALLOWED_OUTSIDE:
            found[rel] = hits
        if not hits and rel in ALLOWED_OUTSIDE:
            stale.append(rel)
    if stale:
        warnings.warn(f"ALLOWED_OUTSIDE lists files that no longer need it: {stale}", stacklevel=1)
    assert found == {}, "references to paths outside the repository (cite docs/ or the paper's title):\n" + "\n".join(
        f"{f}:{no}: {line}" for f, hits in found.items() for no, line in hits
    )


def citation_problems(rel: str, text: str) -> list[str]:
    """Every docs/ citation of `text` whose file, #anchor or quoted section does not exist."""
    missing = []
    for m in DOC_CITE.finditer(text):
        doc, anchor, section = m.group(1), m.group(2), m.group(3)
        line = text[: m.start()].count("\n") + 1
        target = ROOT / doc
        if not target.is_file():
            missing.append(f"{rel}:{line}: {doc} does not exist")
            continue
        heads = headings(target)
        if anchor and anchor not in {slug(h) for h in heads}:
            missing.append(f"{rel}:{line}: {doc} has no section #{anchor}")
        if section and _norm(section) not in {_norm(h) for h in heads}:
            missing.append(f"{rel}:{line}: {doc} has no section {section!r}")
    return missing


def test_a_citation_of_a_missing_doc_or_section_is_caught():
    assert citation_problems("x", "see docs/nowhere.md") == ["x:1: docs/nowhere.md does not exist"]
    assert citation_problems("x", '(docs/fb-algorithm.md, "No such\n    # section")')
    assert citation_problems("x", "docs/fb-algorithm.md#no-such-anchor")
    assert citation_problems("x", '(docs/fb-algorithm.md, "The task\n    vector z")') == []


def test_every_cited_doc_and_section_exists():
    missing = []
    for path in FILES:
        if path.resolve() != SELF:
            missing += citation_problems(path.relative_to(ROOT).as_posix(), path.read_text(errors="replace"))
    assert missing == [], "\n".join(missing)


@pytest.mark.parametrize("path", [p for p in FILES if p.suffix == ".md"], ids=lambda p: p.relative_to(ROOT).as_posix())
def test_relative_links_of_markdown_files_resolve(path):
    text = re.sub(r"```.*?```", "", path.read_text(), flags=re.S)  # links inside code blocks are examples
    bad = []
    for m in MD_LINK.finditer(text):
        target, _, anchor = m.group(1).partition("#")
        dest = (path.parent / target).resolve() if target else path
        if not dest.exists():
            bad.append(f"{m.group(1)}: no such file")
        elif anchor and dest.is_file() and dest.suffix == ".md" and anchor not in {slug(h) for h in headings(dest)}:
            bad.append(f"{m.group(1)}: no such section")
    assert bad == [], bad


def test_the_docs_the_code_relies_on_exist_and_name_the_paper():
    for name in ("fb-algorithm.md", "pointmaze.md", "claims.md"):
        assert (ROOT / "docs" / name).is_file(), name
    title = "Spectral Alignment in Forward–Backward Representations via Temporal Abstraction"
    for name in ("docs/fb-algorithm.md", "docs/claims.md", "README.md"):
        assert title in re.sub(r"\s+", " ", (ROOT / name).read_text()), name


def test_claims_doc_numbers_the_claims_as_the_code_does():
    from fb_core.analysis.claims_discrete import CLAIMS

    text = (ROOT / "docs" / "claims.md").read_text()
    rows = dict(re.findall(r"^\| (\d+) \| (.+?) \|", text, flags=re.M))
    assert sorted(map(int, rows)) == sorted(CLAIMS)
    for n, claim in CLAIMS.items():
        if n != 3:  # claim 3's formulas are spelled out under the table
            assert rows[str(n)] == claim, n
