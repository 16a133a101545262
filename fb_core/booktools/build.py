"""The book's pages, executed and built: the table of contents, papermill runs of the
notebooks, the training a book needs first, and the strict jupyter-book 1 build.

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
import uuid
from dataclasses import dataclass
from pathlib import Path

import yaml

from fb_core import validate

ROOT = Path(__file__).resolve().parents[2]
BOOK_DIR = ROOT / "book"
#: What the pages write: each figure's CSV and thumbnail, each page's provenance record; the
#: build copies it into _build/html/book/data (display and records read it at call time, so
#: that a test can point it elsewhere).
DATA_DIR = BOOK_DIR / "data"
PROFILE_NAMES = ("reduced", "extended", "long", "full")
HIDDEN_TAGS = ("parameters", "injected-parameters")
#: how long a notebook's kernel may take to start (papermill's default, 60 s, is too short for two
#: kernels importing torch side by side on a loaded 2-core machine)
KERNEL_START_S = 600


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
    for line in src.read_text().splitlines() if src.exists() else []:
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


def _runtime_dir() -> str:
    from jupyter_core.paths import jupyter_runtime_dir

    path = jupyter_runtime_dir()
    os.makedirs(path, exist_ok=True)
    return path


def _ipc_kernel_manager(env: dict | None = None):
    """A local kernel manager on IPC sockets (files in Jupyter's runtime folder) instead of
    TCP ports on 127.0.0.1: the kernel then starts without ipykernel's warning about
    unencrypted TCP, which would otherwise land in the `figures` log. `env`: variables added to
    this kernel's environment alone (the page it executes and the book's profile, for each
    figure's provenance: origins.BOOK_PAGE_ENV; kernels started side by side share os.environ)."""
    from jupyter_client.manager import KernelManager

    class IPCKernelManager(KernelManager):
        async def _async_pre_start_kernel(self, **kw):
            if env:
                kw["env"] = {**(kw.get("env") or os.environ), **env}
            return await super()._async_pre_start_kernel(**kw)

        def __init__(self, **kwargs):
            kwargs.setdefault("transport", "ipc")
            # a socket path of its own: jupyter_client's default ("kernel-ipc" in the current folder,
            # the first free numbers after it) lets two kernels started at once pick the same
            # sockets, and one notebook then waits forever on the other's kernel
            kwargs.setdefault("ip", os.path.join(_runtime_dir(), f"fb-kernel-{uuid.uuid4().hex[:12]}"))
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


@contextlib.contextmanager
def _kernel_environment():
    """The environment every notebook kernel starts in: the repository on PYTHONPATH, no
    progress bars, the inline backend, no debugger warning. Set once around a batch of
    executions (not per notebook), so that kernels started side by side see the same one."""
    saved = {
        k: os.environ.get(k) for k in ("PYTHONPATH", "FB_PROGRESS", "MPLBACKEND", "PYDEVD_DISABLE_FILE_VALIDATION")
    }
    before = saved["PYTHONPATH"]
    os.environ["PYTHONPATH"] = str(ROOT) + (os.pathsep + before if before else "")
    os.environ.setdefault("FB_PROGRESS", "0")  # no progress bars inside the book
    os.environ.pop("MPLBACKEND", None)  # keep the inline backend: Agg would drop every image
    # ipykernel's debugger warns at start-up that frozen modules may break breakpoints: the book
    # does not debug, and the warning would land in the `figures` log
    os.environ.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _papermill(
    name: str, profile: str, out_dir: Path | None, cwd: Path | None, extra_parameters: dict | None
) -> NotebookResult:
    import jupytext
    import nbformat
    import papermill as pm

    src = BOOK_DIR / f"{name}.py"
    out_dir = BOOK_DIR if out_dir is None else Path(out_dir)
    out = out_dir / f"{name}.ipynb"
    t0 = time.perf_counter()
    pm.execute_notebook(
        jupytext.read(src),
        str(out),
        parameters={"profile": profile, **(extra_parameters or {})},
        kernel_name="python3",
        language="python",
        cwd=str(cwd or BOOK_DIR),
        progress_bar=False,
        log_output=False,
        kernel_manager_class=_ipc_kernel_manager({"FB_BOOK_PAGE": name, "FB_BOOK_PROFILE": profile}),
        start_timeout=KERNEL_START_S,
    )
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


def execute_notebook(
    name: str,
    profile: str,
    *,
    out_dir: Path | None = None,
    cwd: Path | None = None,
    extra_parameters: dict | None = None,
) -> NotebookResult:
    """Execute ``book/NAME.py`` with papermill (parameters: profile, plus extra_parameters) into
    ``out_dir/NAME.ipynb``; a failing cell raises papermill's PapermillExecutionError with its traceback."""
    with _kernel_environment():
        return _papermill(name, profile, out_dir, cwd, extra_parameters)


def default_jobs() -> int:
    """Notebooks executed side by side by default: two kernels where the machine has two cores
    (each page reads the run store and writes its own files; each kernel has IPC sockets of its
    own, see ``_kernel_environment``), else one. FB_BOOK_JOBS=N overrides it. Measured on the
    2-core EPYC: six pages in 57 s with two kernels against 182 s one after another."""
    env = os.environ.get("FB_BOOK_JOBS")
    if env is not None:
        return validate.positive_int("FB_BOOK_JOBS", env)
    return max(1, min(2, os.cpu_count() or 1))


def execute_notebooks(names: list[str], profile: str, *, jobs: int | None = None, cwd_for=None, log=None) -> dict:
    """Execute the notebooks `names` in `execution_order`, `jobs` kernels side by side; the intro
    (which reads what the other pages recorded) starts after all the others have finished.
    ``cwd_for(name)`` gives each notebook's working folder (default book/). Returns
    {name: NotebookResult or the exception its execution raised}, so that one failing page does
    not hide the others. Each page writes only its own files (book/NAME.ipynb, book/data/NAME.*),
    so the order of the others does not change what they show."""
    from concurrent.futures import ThreadPoolExecutor

    jobs = jobs or default_jobs()
    order = execution_order(list(names))
    first, last = [n for n in order if n != "intro"], [n for n in order if n == "intro"]
    done: dict = {}

    def one(name):
        try:
            r = _papermill(name, profile, None, cwd_for(name) if cwd_for else None, None)
        except Exception as e:  # noqa: BLE001 (returned to the caller, which raises it)
            r = e
        done[name] = r
        if log:
            what = (
                f"done in {r.seconds:.1f} s -> {r.output.relative_to(ROOT)}"
                if isinstance(r, NotebookResult)
                else f"FAILED: {type(r).__name__}"
            )
            log(f"[{len(done)}/{len(order)}] {name} {what}")
        return r

    with _kernel_environment():
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            list(pool.map(one, first))
        for name in last:
            one(name)
    return {n: done[n] for n in order}


def train_runs_for_book(profile: str, workers: int | None = None, log=print):
    """Train what the profile's figures need and the run store lacks (the sweep of
    fb_core.experiments, a local pool of `workers` processes, one torch thread each by default
    on 2 cores), so that the notebooks only read the store. A no-op when all runs are done.
    First every results bundle the repository commits is imported (results/NAME.tar.gz, one
    per rung or per slice of a sliced rung): the pages lead with the longest rung whose runs are
    all in the store and show the others beside it. The profile's own bundle is left out when
    the profile regenerates its runs (``Profile.book_uses_bundle``, False for reduced: CI
    checks that the reduced runs train from nothing)."""
    from fb_core.experiments import LocalExecutor, RunStore, get_profile, sweep
    from fb_core.results.bundle import import_shipped
    from fb_core.experiments.profiles import LADDER

    # committed results bundles (results/NAME.tar.gz) fill the store first: the book of a
    # shipped profile builds without training (stale runs in a bundle are retrained, never used)
    prof = get_profile(profile)
    for name in LADDER:
        if name != prof.name or prof.book_uses_bundle:
            import_shipped(name, RunStore(), log=log)
    workers = workers or max(1, min(2, os.cpu_count() or 1))
    report = sweep(profile, executor=LocalExecutor(workers=workers), log=log)
    if report.failed:
        raise RuntimeError(f"{len(report.failed)} run(s) failed to train: {report.failed[:3]}")
    return report


def run_figures(
    profile: str, only: list[str] | None = None, log=print, workers: int | None = None, train: bool = True
) -> list[NotebookResult]:
    """Train the missing runs of the profile (unless train=False), then execute the book's
    notebooks (all, or those named in ``only``)."""
    profile = validate.choice("profile", profile, PROFILE_NAMES)
    names = notebook_names()
    selected = validate.names("notebook", only, names) if only else names
    if train:
        t_train = time.perf_counter()
        train_runs_for_book(profile, workers, log=log)
        log(f"run store ready in {time.perf_counter() - t_train:.1f} s")
    t0 = time.perf_counter()
    jobs = default_jobs()
    log(f"executing {len(selected)} notebook(s), {jobs} side by side (profile {profile}) ...")
    done = execute_notebooks(selected, profile, jobs=jobs, log=log)
    failed = [r for r in done.values() if not isinstance(r, NotebookResult)]
    if failed:
        raise failed[0]
    results = list(done.values())
    log(f"{len(results)} notebook(s) executed in {time.perf_counter() - t0:.1f} s (profile {profile})")
    return results


def build_book(root: Path = ROOT, log=print) -> Path:
    """``jupyter-book build . --all -W -n --keep-going``: strict, any Sphinx warning fails the build."""
    exe = Path(sys.executable).parent / "jupyter-book"
    # --all: every page is rewritten, so that a changed title reaches every page's sidebar
    cmd = [str(exe), "build", str(root), "--all", "-W", "-n", "--keep-going"]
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
