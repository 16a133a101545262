"""The layers of fb_core (pyproject.toml, [tool.importlinter]) hold: no module imports from a
layer above its own, and no two sibling modules import each other in a circle. A new import
that climbs or circles fails here, naming the import chain."""

from pathlib import Path

from importlinter.cli import lint_imports

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_are_kept(monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    code = lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True, no_logo=True)
    out = capsys.readouterr().out
    assert code == 0, out
    assert "2 kept, 0 broken" in out, out


def test_ruff_lint_is_clean():
    """pyproject.toml's [tool.ruff]: pyflakes and syntax errors over the package, the notebooks' sources,
    the tests, the benchmarks and cli.py (issue 43). `ruff check --fix` mends most of what it finds."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "fb_core", "book", "tests", "benchmarks",
                        "cli.py"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-1000:]
