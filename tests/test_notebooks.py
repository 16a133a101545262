"""Every notebook of the book executed through papermill on the reduced profile (the same code
path as `cli.py figures`), then the book built strictly (-W) and checked in a real browser."""

import shutil

import pytest

from fb_core import booktools

NOTEBOOKS = booktools.notebook_names()


@pytest.fixture(scope="module")
def reduced_store():
    """Train the reduced profile's missing runs first (as `cli.py figures` does), in a local
    pool, so that the notebooks only read the store. A no-op when the store is complete."""
    report = booktools.train_runs_for_book("reduced", log=lambda m: print(m, flush=True))
    assert not report.failed
    return report


@pytest.mark.notebook
@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_executes(name, tmp_path, reduced_store):
    # Output into book/ (what the book renders); cwd is a scratch folder so that a notebook
    # writing a stray file is caught by the check below.
    result = booktools.execute_notebook(name, "reduced", cwd=tmp_path)
    assert result.output.exists()
    assert list(tmp_path.iterdir()) == [], f"{name} wrote files into its working folder"


def _executed_all():
    for name in NOTEBOOKS:
        if not (booktools.BOOK_DIR / f"{name}.ipynb").exists():
            booktools.execute_notebook(name, "reduced")


@pytest.mark.notebook
def test_book_builds_strictly_and_works_in_a_browser(reduced_store):
    if shutil.which("chromium") is None and not __import__("os").path.exists("/usr/bin/chromium"):
        pytest.fail("chromium is missing: `make sysdeps` (or .ci/run) installs it from Debian's packages")
    _executed_all()
    html = booktools.build_book(log=lambda m: None)
    report = booktools.check_book_in_browser(html)
    pages = {r["page"] for r in report}
    assert {f"book/{n}.html" for n in NOTEBOOKS} <= pages
    for r in report:
        assert r["status"] == 200, r
        assert r["broken_images"] == [], r
        assert r["typeset"] >= r["math"], r  # every math element typeset by the local MathJax
        assert r["external_requests"] == [], r  # works offline
    assert sum(r["images"] for r in report) >= 3
    assert sum(r["math"] for r in report) > 0
