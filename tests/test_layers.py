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


PY_PATHS = ("fb_core", "book", "tests", "benchmarks", "cli.py")


def _ruff(*args):
    import subprocess
    import sys

    return subprocess.run([sys.executable, "-m", "ruff", *args, *PY_PATHS], cwd=ROOT, capture_output=True, text=True)


def test_ruff_lint_is_clean():
    """pyproject.toml's [tool.ruff]: pyflakes, syntax errors and lines over 120 characters over the
    package, the notebooks' sources, the tests, the benchmarks and cli.py (issue 43). `ruff check
    --fix` mends most of what it finds."""
    r = _ruff("check", "--no-cache")
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-1000:]


def test_ruff_format_is_kept():
    """The same files as `ruff format` writes them (line length 120): `ruff format` mends it."""
    r = _ruff("format", "--check", "--no-cache")
    assert r.returncode == 0, "run `ruff format " + " ".join(PY_PATHS) + "`:\n" + r.stdout[-3000:] + r.stderr[-1000:]
