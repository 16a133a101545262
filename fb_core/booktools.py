"""Execute the book's notebooks with papermill and build the HTML book with jupyter-book 1.

The sources are jupytext py:percent files ``book/NAME.py`` with a cell tagged ``parameters``;
papermill writes the executed notebook to ``book/NAME.ipynb`` (ignored by git) with the
injected parameters; the ``parameters`` and ``injected-parameters`` cells are then tagged
``remove-cell`` so that the book hides them. The book renders executed notebooks as they are
(``execute_notebooks: "off"`` in _config.yml).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from fb_core import validate

ROOT = Path(__file__).resolve().parent.parent
BOOK_DIR = ROOT / "book"
PROFILE_NAMES = ("reduced", "extended", "full")
HIDDEN_TAGS = ("parameters", "injected-parameters")


def _toc_files(toc_path: Path) -> list[str]:
    toc = yaml.safe_load(toc_path.read_text())
    files = [toc["root"]]

    def walk(node):
        for key in ("chapters", "sections", "parts"):
            for child in node.get(key, []) or []:
                if "file" in child:
                    files.append(child["file"])
                walk(child)

    walk(toc)
    return files


def notebook_names(root: Path = ROOT) -> list[str]:
    """The book's notebooks in table-of-contents order: toc entries with a ``book/NAME.py``."""
    names = []
    for f in _toc_files(root / "_toc.yml"):
        p = Path(f)
        if p.parent.name == "book" and (root / "book" / f"{p.stem}.py").exists():
            names.append(p.stem)
    return names


@dataclass(frozen=True)
class NotebookResult:
    name: str
    seconds: float
    output: Path


def execute_notebook(name: str, profile: str, *, out_dir: Path | None = None, cwd: Path | None = None,
                     extra_parameters: dict | None = None) -> NotebookResult:
    """Execute ``book/NAME.py`` with papermill (parameters: profile, plus extra_parameters) into
    ``out_dir/NAME.ipynb``; a failing cell raises papermill's PapermillExecutionError with its traceback."""
    import jupytext
    import nbformat
    import papermill as pm

    src = BOOK_DIR / f"{name}.py"
    out_dir = BOOK_DIR if out_dir is None else Path(out_dir)
    out = out_dir / f"{name}.ipynb"
    env_before = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = str(ROOT) + (os.pathsep + env_before if env_before else "")
    os.environ.setdefault("FB_PROGRESS", "0")  # no progress bars inside the book
    os.environ.pop("MPLBACKEND", None)  # keep the inline backend: Agg would drop every image
    t0 = time.perf_counter()
    try:
        pm.execute_notebook(
            jupytext.read(src), str(out), parameters={"profile": profile, **(extra_parameters or {})},
            kernel_name="python3", language="python", cwd=str(cwd or BOOK_DIR), progress_bar=False, log_output=False,
        )
    finally:
        if env_before is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = env_before
    nb = nbformat.read(out, as_version=4)
    for cell in nb.cells:
        tags = cell.metadata.setdefault("tags", [])
        if any(t in tags for t in HIDDEN_TAGS) and "remove-cell" not in tags:
            tags.append("remove-cell")
    nbformat.write(nb, out)
    return NotebookResult(name, time.perf_counter() - t0, out)


def train_runs_for_book(profile: str, workers: int | None = None, log=print):
    """Train what the profile's figures need and the run store lacks (the sweep of
    fb_core.experiments, a local pool of `workers` processes, one torch thread each by default
    on 2 cores), so that the notebooks only read the store. A no-op when all runs are done."""
    from fb_core.experiments import LocalExecutor, sweep

    workers = workers or max(1, min(2, os.cpu_count() or 1))
    report = sweep(profile, executor=LocalExecutor(workers=workers), log=log)
    if report.failed:
        raise RuntimeError(f"{len(report.failed)} run(s) failed to train: {report.failed[:3]}")
    return report


def run_figures(profile: str, only: list[str] | None = None, log=print, workers: int | None = None,
                train: bool = True) -> list[NotebookResult]:
    """Train the missing runs of the profile (unless train=False), then execute the book's
    notebooks (all, or those named in ``only``)."""
    profile = validate.choice("profile", profile, PROFILE_NAMES)
    names = notebook_names()
    selected = validate.names("notebook", only, names) if only else names
    if train:
        t_train = time.perf_counter()
        train_runs_for_book(profile, workers, log=log)
        log(f"run store ready in {time.perf_counter() - t_train:.1f} s")
    results = []
    t0 = time.perf_counter()
    for i, name in enumerate(selected, 1):
        log(f"[{i}/{len(selected)}] {name} (profile {profile}) ...")
        r = execute_notebook(name, profile)
        log(f"[{i}/{len(selected)}] {name} done in {r.seconds:.1f} s -> {r.output.relative_to(ROOT)}")
        results.append(r)
    log(f"{len(results)} notebook(s) executed in {time.perf_counter() - t0:.1f} s (profile {profile})")
    return results


def build_book(root: Path = ROOT, log=print) -> Path:
    """``jupyter-book build . -W -n --keep-going``: strict, any Sphinx warning fails the build."""
    exe = Path(sys.executable).parent / "jupyter-book"
    cmd = [str(exe), "build", str(root), "-W", "-n", "--keep-going"]
    log("building the HTML book: " + " ".join(cmd[1:]))
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=root, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.stderr.write(proc.stdout[-20000:] + proc.stderr[-20000:])
        raise RuntimeError(f"jupyter-book build failed (exit {proc.returncode})")
    out = root / "_build" / "html"
    log(f"book built in {time.perf_counter() - t0:.1f} s: {out / 'index.html'}")
    return out


def check_book_in_browser(html_dir: Path | None = None, chromium: str = "/usr/bin/chromium", timeout_ms: int = 30000) -> list[dict]:
    """Open every page of the built book in headless Chromium (served on 127.0.0.1) and report,
    per page: whether it loaded, the images that did not load (naturalWidth == 0), the number
    of math elements and how many of them MathJax typeset. Uses Debian's chromium through
    playwright; nothing leaves the machine."""
    import functools
    import http.server
    import threading

    from playwright.sync_api import sync_playwright

    html_dir = Path(html_dir or ROOT / "_build" / "html")
    pages = sorted(p.relative_to(html_dir).as_posix() for p in html_dir.glob("**/*.html")
                   if p.name not in ("genindex.html", "search.html") and "_static" not in p.parts)
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(html_dir))

    class Quiet(handler.func):  # type: ignore[misc,valid-type]
        def log_message(self, *a):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=str(html_dir)))
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    base = f"http://127.0.0.1:{server.server_address[1]}/"
    report = []
    args = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
            "--disable-component-update", "--disable-sync"]
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=chromium, headless=True, args=args)
            page = browser.new_page()
            external = []
            page.on("request", lambda r: external.append(r.url) if not r.url.startswith(base) and not r.url.startswith("data:") else None)
            for rel in pages:
                external.clear()
                resp = page.goto(base + rel, wait_until="load", timeout=timeout_ms)
                page.wait_for_load_state("networkidle", timeout=timeout_ms)  # index.html redirects to the root page
                n_math = page.evaluate("document.querySelectorAll('.math').length")
                if n_math:  # MathJax 3: wait for its startup promise, then count typeset elements
                    page.wait_for_function("() => window.MathJax && MathJax.startup && MathJax.startup.promise", timeout=timeout_ms)
                    page.evaluate("MathJax.startup.promise")
                typeset = page.evaluate("document.querySelectorAll('.math mjx-container, mjx-container').length")
                broken = page.evaluate("Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)")
                n_img = page.evaluate("document.images.length")
                report.append({"page": rel, "final_url": page.url[len(base):], "status": resp.status if resp else None, "images": n_img, "broken_images": broken,
                               "math": n_math, "typeset": typeset, "external_requests": list(external)})
            browser.close()
    finally:
        server.shutdown()
    return report
