"""Execute the book's notebooks with papermill and build the HTML book with jupyter-book 1.

The sources are jupytext py:percent files ``book/NAME.py`` with a cell tagged ``parameters``;
papermill writes the executed notebook to ``book/NAME.ipynb`` (ignored by git) with the
injected parameters; the ``parameters`` and ``injected-parameters`` cells are then tagged
``remove-cell`` so that the book hides them. The book renders executed notebooks as they are
(``execute_notebooks: "off"`` in _config.yml).
"""

from __future__ import annotations

import contextlib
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


def page_title(name: str) -> str:
    """The title of book/NAME.py: its first markdown heading."""
    src = BOOK_DIR / f"{name}.py"
    for line in (src.read_text().splitlines() if src.exists() else []):
        if line.startswith("# # "):
            return line[4:].strip()
    return name


def execution_order(names: list[str]) -> list[str]:
    """The order the notebooks run in: the table of contents, the intro last (its overview
    reads what the other pages recorded)."""
    first = [n for n in names if n != "intro"]
    return first + [n for n in names if n == "intro"]


def notebook_names(root: Path = ROOT) -> list[str]:
    """The book's notebooks in table-of-contents order: toc entries with a ``book/NAME.py``."""
    names = []
    for f in _toc_files(root / "_toc.yml"):
        p = Path(f)
        if p.parent.name == "book" and (root / "book" / f"{p.stem}.py").exists():
            names.append(p.stem)
    return names


def _ipc_kernel_manager():
    """A local kernel manager on IPC sockets (files in Jupyter's runtime folder) instead of
    TCP ports on 127.0.0.1: the kernel then starts without ipykernel's warning about
    unencrypted TCP, which would otherwise land in the `figures` log."""
    from jupyter_client.manager import KernelManager

    class IPCKernelManager(KernelManager):
        def __init__(self, **kwargs):
            kwargs.setdefault("transport", "ipc")
            super().__init__(**kwargs)

        async def _async_interrupt_kernel(self) -> None:
            # jupyter_client sends SIGINT before every shutdown; papermill shuts the kernel down
            # idle, after the last cell, and the signal only makes the kernel log a
            # "KeyboardInterrupt caught" error line when it lands in a message handler
            if self.shutting_down:
                return
            await super()._async_interrupt_kernel()

    return IPCKernelManager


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
    # ipykernel's debugger warns at start-up that frozen modules may break breakpoints: the book
    # does not debug, and the warning would land in the `figures` log
    os.environ.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    t0 = time.perf_counter()
    try:
        pm.execute_notebook(
            jupytext.read(src), str(out), parameters={"profile": profile, **(extra_parameters or {})},
            kernel_name="python3", language="python", cwd=str(cwd or BOOK_DIR), progress_bar=False, log_output=False,
            kernel_manager_class=_ipc_kernel_manager(),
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
        # code is folded by default (a toggle shows it); a cell tagged show-input teaches the API
        if cell.cell_type == "code" and not {"show-input", "remove-cell", "remove-input", "hide-input"} & set(tags):
            tags.append("hide-input")
    nbformat.write(nb, out)
    return NotebookResult(name, time.perf_counter() - t0, out)


def train_runs_for_book(profile: str, workers: int | None = None, log=print):
    """Train what the profile's figures need and the run store lacks (the sweep of
    fb_core.experiments, a local pool of `workers` processes, one torch thread each by default
    on 2 cores), so that the notebooks only read the store. A no-op when all runs are done.
    First the repository's results bundles are imported: those of the ladder's rungs below the
    profile (the claims page's columns for the cheaper budgets) and, unless the profile
    regenerates its runs (``Profile.book_uses_bundle``, False for reduced), its own."""
    from fb_core.experiments import LocalExecutor, RunStore, get_profile, sweep
    from fb_core.experiments.bundle import import_shipped
    from fb_core.experiments.profiles import rungs_below

    # committed results bundles (results/NAME.tar.gz) fill the store first: the book of a
    # shipped profile builds without training (stale runs in a bundle are retrained, never used)
    prof = get_profile(profile)
    for name in rungs_below(prof) + ((prof.name,) if prof.book_uses_bundle else ()):
        import_shipped(name, RunStore(), log=log)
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
    for i, name in enumerate(execution_order(selected), 1):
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
    data = root / "book" / "data"
    if data.is_dir():  # the figures' CSVs and the intro's thumbnails, linked as book/data/NAME
        shutil.copytree(data, out / "book" / "data", dirs_exist_ok=True)
    log(f"book built in {time.perf_counter() - t0:.1f} s: {(out / 'index.html').relative_to(root)}")
    return out


CHROMIUM = "/usr/bin/chromium"
SCREENSHOT_PAGES = ("book/intro.html", "book/continuous_returns.html", "book/claims.html")

# Evaluated in each page: what a reader would see wrong. Output cells (.cell_output) and their
# tables/pre blocks wider than their box, text matching Warning/Traceback in outputs, the CSV
# links with the columns the page names, images that did not load, code inputs shown unfolded.
_PAGE_CHECK_JS = r"""() => {
  const outs = Array.from(document.querySelectorAll('.cell_output'));
  const overflow = [];
  for (const o of outs) {
    for (const el of [o, ...o.querySelectorAll('pre, table, img, .output')]) {
      if (el.scrollWidth > el.clientWidth + 1 && getComputedStyle(el).overflowX !== 'visible' || el.getBoundingClientRect().right > o.getBoundingClientRect().right + 1) {
        overflow.push((el.tagName + ': ' + (el.innerText || el.src || '').slice(0, 60)).trim()); break; }
    }
  }
  const noisy = outs.map(o => o.innerText).filter(t => /Warning|Traceback/.test(t)).map(t => t.slice(0, 200));
  const csv = Array.from(document.querySelectorAll('a.fb-csv')).map(a => ({href: a.href, columns: (a.dataset.columns || '').split(',')}));
  const inputs = Array.from(document.querySelectorAll('.cell .cell_input'));
  const shown = inputs.filter(i => i.checkVisibility ? i.checkVisibility() : i.offsetParent !== null).map(i => i.innerText.slice(0, 80));
  const docWide = document.documentElement.scrollWidth > document.documentElement.clientWidth + 1;
  return {overflow, noisy, csv, code_cells: inputs.length, code_shown: shown, page_scrolls_sideways: docWide,
          provenance: document.querySelectorAll('.fb-provenance').length,
          captions: document.querySelectorAll('.fb-caption').length,
          figures: Array.from(document.querySelectorAll('.cell_output img')).length};
}"""


def _serve(html_dir: Path):
    import functools
    import http.server
    import threading

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, *a):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(Quiet, directory=str(html_dir)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}/"


_BROWSER_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]


@contextlib.contextmanager
def _book_browser(html_dir: Path, chromium: str, width: int):
    """The built book served on 127.0.0.1 and one headless Chromium page at `width` px:
    yields (page, base URL); closes both."""
    from playwright.sync_api import sync_playwright

    server, base = _serve(html_dir)
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=chromium, headless=True, args=_BROWSER_ARGS)
            try:
                yield browser.new_page(viewport={"width": width, "height": 900}), base
            finally:
                browser.close()
    finally:
        server.shutdown()


def _open(page, url: str, timeout_ms: int):
    """Load `url`, wait for the network to go quiet (softly: on a loaded machine it may not)
    and for MathJax to finish. Returns (response, number of math elements)."""
    resp = page.goto(url, wait_until="load", timeout=timeout_ms)
    try:  # index.html redirects to the root page
        page.wait_for_load_state("networkidle", timeout=15000)
    except Exception:  # noqa: BLE001 - playwright's TimeoutError: the load event has fired
        page.wait_for_load_state("load", timeout=timeout_ms)
    n_math = page.evaluate("document.querySelectorAll('.math').length")
    if n_math:  # MathJax 3: wait for its startup promise
        page.wait_for_function("() => window.MathJax && MathJax.startup && MathJax.startup.promise", timeout=timeout_ms)
        page.evaluate("MathJax.startup.promise")
    return resp, n_math


def check_book_in_browser(html_dir: Path | None = None, chromium: str = CHROMIUM, timeout_ms: int = 120000,
                          width: int = 1280) -> list[dict]:
    """Open every page of the built book in headless Chromium at `width` px (served on
    127.0.0.1) and report, per page: whether it loaded, the images that did not load
    (naturalWidth == 0), the number of math elements and how many of them MathJax typeset, the
    requests that left the machine, and what `_PAGE_CHECK_JS` finds (overflowing outputs,
    Warning/Traceback text, CSV links and their named columns, code inputs not folded).
    Uses Debian's chromium through playwright; nothing leaves the machine."""
    html_dir = Path(html_dir or ROOT / "_build" / "html")
    pages = sorted(p.relative_to(html_dir).as_posix() for p in html_dir.glob("**/*.html")
                   if p.name not in ("genindex.html", "search.html") and "_static" not in p.parts)
    report = []
    with _book_browser(html_dir, chromium, width) as (page, base):
        external = []
        page.on("request", lambda r: external.append(r.url) if not r.url.startswith(base) and not r.url.startswith("data:") else None)
        for rel in pages:
            external.clear()
            resp, n_math = _open(page, base + rel, timeout_ms)
            typeset = page.evaluate("document.querySelectorAll('.math mjx-container, mjx-container').length")
            broken = page.evaluate("Array.from(document.images).filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.src)")
            n_img = page.evaluate("document.images.length")
            checks = page.evaluate(_PAGE_CHECK_JS)
            for link in checks["csv"]:  # fetch each CSV as the reader's browser would
                r = page.request.get(link["href"])
                link["status"] = r.status
                link["text"] = r.text() if r.ok else ""
            report.append({"page": rel, "final_url": page.url[len(base):], "status": resp.status if resp else None,
                           "images": n_img, "broken_images": broken, "math": n_math, "typeset": typeset,
                           "external_requests": list(external), **checks})
    return report


def screenshots(html_dir: Path | None = None, out_dir: Path | None = None, pages=SCREENSHOT_PAGES,
                chromium: str = CHROMIUM, width: int = 1280, log=print) -> list[Path]:
    """Full-page PNG screenshots of `pages` at `width` px into _build/screenshots/ (for a
    reviewer without a browser). Returns the files written; none when chromium is missing."""
    html_dir = Path(html_dir or ROOT / "_build" / "html")
    out_dir = Path(out_dir or ROOT / "_build" / "screenshots")
    if not Path(chromium).exists():
        log(f"no screenshots: {chromium} is missing (`make sysdeps` installs it)")
        return []
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    with _book_browser(html_dir, chromium, width) as (page, base):
        for rel in pages:
            if not (html_dir / rel).exists():
                continue
            _open(page, base + rel, 120000)
            path = out_dir / (Path(rel).stem + ".png")
            page.screenshot(path=str(path), full_page=True)
            written.append(path)
    log(f"{len(written)} screenshots at {width} px in {out_dir.relative_to(ROOT) if out_dir.is_relative_to(ROOT) else out_dir}")
    return written


# ---------------------------------------------------------------------------------------------
# What a page shows: figures with generated captions and their data as CSV, HTML tables, and
# the provenance footer. Notebooks call these; nothing here prints paths of the build machine.

DATA_DIR = BOOK_DIR / "data"  # CSVs, thumbnails and page records; copied into _build/html/book/data
PAPER_STEPS = None  # filled lazily: the full profile's gradient steps per run (the paper's 1e6)
_PAGE: dict = {"figures": [], "tables": 0}


def _html_escape(text) -> str:
    import html

    return html.escape(str(text), quote=True)


def _scalar_columns(records: list[dict]) -> list[str]:
    import numbers

    cols: list[str] = []
    for r in records:
        for k, v in r.items():
            if k not in cols and (v is None or isinstance(v, (numbers.Number, str))):
                cols.append(k)
    # drop columns that hold a list in any row (e.g. the per-run singular values)
    return [c for c in cols if not any(isinstance(r.get(c), (list, tuple, dict)) for r in records)]


def tidy_records(data) -> list[dict]:
    """Rows of a figure's data as plain dicts: a list of dicts, of dataclasses, or a DataFrame."""
    import dataclasses

    if hasattr(data, "to_dict") and hasattr(data, "columns"):  # pandas DataFrame
        return data.to_dict("records")
    out = []
    for r in data:
        if dataclasses.is_dataclass(r):
            r = dataclasses.asdict(r)
        out.append(dict(r))
    return out


def grid_records(columns, value_names=("sr", "q")) -> list[dict]:
    """The cells of the cover figures as tidy rows: one row per (column, grid cell) with the
    column's title and label, the cell's row/col index and each map's value (NaN: a wall)."""
    import numpy as np

    rows = []
    for col in columns:
        get = (lambda k: col[k]) if isinstance(col, dict) else (lambda k: getattr(col, k))
        grids = {v: np.asarray(get(v), float) for v in value_names}
        shape = next(iter(grids.values())).shape
        for i in range(shape[0]):
            for j in range(shape[1]):
                rows.append({"column": get("title"), "setting": get("label"), "row": i, "col": j,
                             **{v: float(g[i, j]) for v, g in grids.items()}})
    return rows


def _seed_text(records: list[dict], interval: str | None) -> tuple[str, int | None]:
    seeds = sorted({r["seed"] for r in records if r.get("seed") is not None})
    runs = len({r["run_id"] for r in records if r.get("run_id")})
    if interval == "exact":
        return "exact computation (no training, no seeds): no interval", None
    if not seeds:
        return (interval or "no interval"), None
    n = len(seeds)
    where = f"{runs} runs, " if runs else ""
    if interval is None:
        text = "no interval: every run is drawn on its own" if n > 1 else "one seed: no interval"
    elif n < 2:
        text = "one seed per point: no interval"
    else:
        text = interval
    return f"{where}{n} seed{'s' if n != 1 else ''} ({', '.join(map(str, seeds))}); {text}", n


T95 = "bars, lines and bands: the mean over the seeds with its 95 % Student-t interval"


def describe(what) -> str:
    """The 'what is plotted' part of a caption: text as given, or the first paragraph of a plot
    function's docstring (without its leading ``fig:label:``), whitespace collapsed."""
    import re

    if callable(what):
        from fb_core.plots import CAPTIONS

        if what.__name__ in CAPTIONS:
            return CAPTIONS[what.__name__]
        text = (what.__doc__ or what.__name__).strip().split("\n\n")[0]
        text = re.sub(r"^(fig:[\w-]+(\s*\([^)]*\))?(,?\s*(and\s*)?fig:[\w-]+(\s*\([^)]*\))?)*)\s*:\s*", "", text)
        what = re.sub(r"\s+", " ", text)
        what = what[0].upper() + what[1:]
    return what if what.endswith(".") else what + "."


def show_text(text: str) -> None:
    """A line of prose computed in a notebook, shown as a paragraph (not monospace output)."""
    from IPython.display import HTML, display

    display(HTML(f"<p class='fb-text'>{_html_escape(text)}</p>"))


def show_header(label: str, profile: str) -> None:
    """The figure's runs and their status in the store, and the profile's budget, as a note."""
    from IPython.display import HTML, display

    from fb_core.analysis.tables import page_header

    lines = page_header(label, profile).splitlines()
    display(HTML("<p class='fb-header'>" + "<br>".join(_html_escape(x) for x in lines) + "</p>"))


def show_figure(fig, data, what, *, name: str, profile: str, interval: str | None = T95) -> None:
    """Show `fig` with a caption under it and offer the tidy table it was drawn from as CSV.

    `data`: the rows the figure was drawn from (one per run, or per point for the exact
    discrete figures); written to ``book/data/NAME.csv`` (copied into the HTML by the build)
    and linked from the caption, which says what is plotted (`what`), the profile, the number
    of runs and seeds found in the data and what the interval is (`interval`: text for
    seed-averaged figures, None when every run is drawn on its own, "exact" for exact
    computations). Returns None (a notebook's last expression would otherwise print it)."""
    import matplotlib.pyplot as plt
    import pandas as pd
    from IPython.display import HTML, display

    validate.choice("profile", profile, PROFILE_NAMES)
    records = tidy_records(data)
    cols = _scalar_columns(records)
    DATA_DIR.mkdir(parents=True, exist_ok=True)
    csv = DATA_DIR / f"{name}.csv"
    frame = pd.DataFrame([{c: r.get(c) for c in cols} for r in records], columns=cols)
    frame.to_csv(csv, index=False)
    png = DATA_DIR / f"{name}.png"  # the intro page's thumbnail
    fig.savefig(png, dpi=40, bbox_inches="tight")
    display(fig)
    plt.close(fig)
    seeds, _ = _seed_text(records, interval)
    what = describe(what)
    caption = (f"<p class='fb-caption'><b>Figure.</b> {_html_escape(what)} Profile <code>{profile}</code>; "
               f"{_html_escape(seeds)}. Data: <a class='fb-csv' href='data/{csv.name}' download "
               f"data-columns='{_html_escape(','.join(cols))}'>{csv.name}</a> ({len(frame)} rows, {len(cols)} columns: "
               f"{_html_escape(', '.join(cols[:10]) + (', ...' if len(cols) > 10 else ''))}).</p>")
    display(HTML(caption))
    _PAGE["figures"].append({"csv": csv.name, "columns": cols, "png": png.name, "what": what})


def _fmt(v, digits: int = 3):
    import math

    if isinstance(v, bool) or v is None:
        return "" if v is None else str(v)
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.{digits}g}"
    return str(v)


def _styled(frame):
    """A DataFrame as a theme-styled HTML table without index; column names with spaces for
    underscores, so that headers can wrap inside the page width."""
    frame = frame.rename(columns=lambda c: str(c).replace("_", " "))
    return frame.style.hide(axis="index").set_table_attributes("class='fb-table table'")


def show_table(rows, columns: list[str] | None = None, *, caption: str | None = None, digits: int = 3):
    """Display rows as a rendered HTML table (pandas Styler, no index). ``aggregate`` rows (with
    mean, ci_low, ci_high, n) show their grouping columns, n, the mean and the 95 % interval;
    other rows show `columns` (default: every scalar column)."""
    import math

    import pandas as pd
    from IPython.display import display

    records = tidy_records(rows)
    if records and {"mean", "ci_low", "ci_high", "n"} <= set(records[0]):
        by = columns or [c for c in records[0] if c not in ("metric", "n", "mean", "std", "sem", "half_width",
                                                            "ci_low", "ci_high", "values")]
        out = []
        for a in records:
            ci = (f"[{_fmt(a['ci_low'], digits)}, {_fmt(a['ci_high'], digits)}]"
                  if isinstance(a.get("half_width"), float) and math.isfinite(a["half_width"]) else "–")
            out.append({**{b: _fmt(a[b], digits) for b in by}, "seeds": a["n"], "mean": _fmt(a["mean"], digits),
                        "95 % interval": ci})
        frame = pd.DataFrame(out)
    else:
        cols = columns or _scalar_columns(records)
        frame = pd.DataFrame([{c: _fmt(r.get(c), digits) for c in cols} for r in records], columns=cols)
    styler = _styled(frame)
    if caption:
        styler = styler.set_caption(caption)
    _PAGE["tables"] += 1
    display(styler)


def show_summary(rows, by: list[str], metrics, *, caption: str | None = None, digits: int = 3):
    """One HTML table of several metrics over seeds: a row per group of `by`, the number of
    seeds, and for each metric present in `rows` its mean with the 95 % Student-t interval."""
    import math

    import pandas as pd
    from IPython.display import display

    from fb_core.analysis.stats import aggregate

    records = tidy_records(rows)
    present = [m for m in metrics if any(isinstance(r.get(m), (int, float)) for r in records)]
    out: dict[tuple, dict] = {}
    for m in present:
        for a in aggregate(records, by, m):
            row = out.setdefault(tuple(a[b] for b in by), {**{b: _fmt(a[b], digits) for b in by}, "seeds": a["n"]})
            ci = (f" [{_fmt(a['ci_low'], digits)}, {_fmt(a['ci_high'], digits)}]"
                  if isinstance(a.get("half_width"), float) and math.isfinite(a["half_width"]) else "")
            row[m] = _fmt(a["mean"], digits) + ci
    frame = pd.DataFrame(list(out.values()))
    styler = _styled(frame)
    styler = styler.set_caption(caption or "mean over the seeds [95 % Student-t interval]")
    _PAGE["tables"] += 1
    display(styler)


def show_claims(claims) -> None:
    """The verdicts of `claims` (dicts with claim, verdict, evidence) as an HTML table."""
    show_table([{"claim": c["claim"], "verdict": c["verdict"], "evidence": c["evidence"]} for c in claims],
               ["claim", "verdict", "evidence"])


def _git_commit(root: Path = ROOT) -> str:
    """The checkout's commit (12 hex digits), marked when tracked files were modified."""
    from fb_core.experiments.bundle import code_version

    v = code_version(root)
    if v["commit"] is None:
        return "unknown (not a git checkout, or git unavailable)"
    return v["commit"][:12] + (" (with uncommitted changes)" if v["dirty"] else "")


def lock_hash(root: Path = ROOT) -> str:
    """The first 12 hex digits of the SHA-256 of environment.lock."""
    from fb_core.experiments.bundle import lock_hash as full_lock_hash

    return (full_lock_hash(root) or "none")[:12]


def provenance_record(name: str, profile: str, rows=None, *, title: str | None = None) -> dict:
    """What built a page: profile, runs and seeds behind it (from `rows`, the tidy run rows the
    page read; None for a page without training runs), gradient steps per run against the
    paper's, git commit, environment.lock hash, execution time (UTC) and the figures shown."""
    from datetime import datetime, timezone

    from fb_core.train.config import make_config

    validate.choice("profile", profile, PROFILE_NAMES)
    records = tidy_records(rows) if rows is not None else []
    runs = sorted({r["run_id"] for r in records if r.get("run_id")})
    seeds = sorted({r["seed"] for r in records if r.get("seed") is not None})
    steps = sorted({int(r["steps"]) for r in records if r.get("steps") is not None})
    return {"page": name, "title": title or name, "profile": profile, "runs": len(runs), "seeds": seeds,
            "steps": steps, "paper_steps": int(make_config("full").steps), "commit": _git_commit(),
            "environment_lock": lock_hash(),
            "executed": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "figures": list(_PAGE["figures"]), "bundles": _bundles(runs)}


def _bundles(run_ids) -> list[dict]:
    """Where the page's runs came from when they were imported from a results bundle: the
    bundle's file, commit, creation date, devices and the command that regenerates it."""
    from fb_core.experiments import RunStore
    from fb_core.experiments.bundle import provenance as bundle_provenance

    return [{"bundle": b.get("bundle"), "commit": (b.get("code") or {}).get("commit"), "created": b.get("created"),
             "devices": b.get("devices"), "regenerate": b.get("regenerate")}
            for b in bundle_provenance(RunStore(), run_ids)]


def provenance(name: str, profile: str, rows=None, *, title: str | None = None) -> None:
    """The provenance footer every page ends with (`provenance_record`), shown as a note and
    saved as ``book/data/NAME.provenance.json`` for the intro page's list of pages."""
    from IPython.display import HTML, display

    from fb_core.io import atomic_write_text

    rec = provenance_record(name, profile, rows, title=title or page_title(name))
    if rec["steps"]:
        budget = (f"{'/'.join(f'{s:,}' for s in rec['steps'])} gradient steps per run "
                  f"(the paper: {rec['paper_steps']:,})")
        runs = f"{rec['runs']} training runs, seeds {', '.join(map(str, rec['seeds']))}"
    else:
        budget = "no training runs on this page"
        runs = "exact or closed-form computations only (no seeds)"
    items = [("profile", f"<code>{rec['profile']}</code>"), ("runs", _html_escape(runs)), ("budget", _html_escape(budget)),
             ("code", f"git commit <code>{_html_escape(rec['commit'])}</code>"),
             ("environment", f"environment.lock sha256 <code>{rec['environment_lock']}</code>"),
             ("executed", _html_escape(rec["executed"]))]
    for b in rec["bundles"]:
        items.append(("runs from a results bundle",
                      f"<code>{_html_escape(b['bundle'])}</code>, made {_html_escape(b['created'])} by commit "
                      f"<code>{_html_escape(str(b['commit'])[:12])}</code> on {_html_escape(', '.join(b['devices'] or []))}; "
                      f"regenerate: <code>{_html_escape(b['regenerate'])}</code>"))
    body = "".join(f"<li><b>{k}</b>: {v}</li>" for k, v in items)
    display(HTML(f"<div class='admonition note fb-provenance'><p class='admonition-title'>Provenance</p>"
                 f"<ul>{body}</ul></div>"))
    DATA_DIR.mkdir(parents=True, exist_ok=True)
    import json

    atomic_write_text(DATA_DIR / f"{name}.provenance.json", json.dumps(rec, indent=1))
    _PAGE["figures"] = []
    _PAGE["tables"] = 0


def show_overview(profile: str) -> None:
    """The intro page's overview: a thumbnail grid of the figures (each linking to its page),
    the list of pages with the profile each was executed with, and the claims table's counts
    per verdict (``fb_core.analysis.claims.all_claims``, whatever verdicts it returns)."""
    from collections import Counter

    from IPython.display import HTML, display

    from fb_core.analysis.claims import all_claims

    names = [n for n in notebook_names() if n != "intro"]
    recs = {r["page"]: r for r in page_records(names)}
    thumbs = []
    for n in names:
        for f in recs.get(n, {}).get("figures", []):
            if (DATA_DIR / f["png"]).exists():
                thumbs.append(f"<a href='{n}.html' title='{_html_escape(page_title(n))}'>"
                              f"<img src='data/{f['png']}' alt='{_html_escape(page_title(n))}'></a>")
    style = ("<style>.fb-thumbs{display:grid;grid-template-columns:repeat(4,1fr);gap:8px;margin:0.5em 0}"
             ".fb-thumbs img{width:100%;height:120px;object-fit:contain;border:1px solid #ddd;background:#fff}</style>")
    display(HTML(style + "<div class='fb-thumbs'>" + "".join(thumbs) + "</div>" if thumbs else
                 "<p>No figure page has been executed yet (<code>python cli.py figures</code>).</p>"))
    rows = []
    for n in names:
        r = recs.get(n)
        rows.append({"page": f"<a href='{n}.html'>{_html_escape(page_title(n))}</a>",
                     "profile": r["profile"] if r else "not executed",
                     "runs": r["runs"] if r else "", "figures": len(r["figures"]) if r else "",
                     "executed": r["executed"] if r else ""})
    import pandas as pd

    display(pd.DataFrame(rows).style.hide(axis="index").set_table_attributes("class='fb-table table'")
            .set_caption("the pages of this book and the profile each was executed with"))
    counts = Counter(c["verdict"] for c in all_claims(None, profile))
    display(pd.DataFrame([{"verdict": v, "claims": n} for v, n in counts.most_common()]).style.hide(axis="index")
            .set_table_attributes("class='fb-table table'")
            .set_caption(f"the claims page's verdicts on profile {profile}: number of claims per verdict"))


def page_records(names: list[str] | None = None) -> list[dict]:
    """The saved provenance records of the book's pages (table-of-contents order), for the pages
    executed so far."""
    import json

    out = []
    for n in names or notebook_names():
        p = DATA_DIR / f"{n}.provenance.json"
        if p.exists():
            out.append(json.loads(p.read_text()))
    return out
