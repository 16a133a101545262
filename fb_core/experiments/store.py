"""The run store: one folder per run under a root (default ``runs/`` at the repository root,
or ``$FB_RUNS_DIR``, or an explicit argument), named by the run id (a hash of the resolved
configuration, ``fb_core.experiments.backend.run_id``).

Layout::

    ROOT/
      .locks/RUN_ID.lock     a file lock (fcntl.flock through filelock) held while training
      RUN_ID/
        config.json, metrics.jsonl (or .csv), summary.json, checkpoints ...   (the trainer's)
        COMPLETE.json        the completion marker, written LAST, by the store

The marker holds the run id, the resolved configuration and the sha256 of every small result
file (summary, config, metrics). A run is *complete* only if the marker parses, names this
run, its configuration hashes to the folder name, and every listed file still has its
checksum: a partial run (no marker; the trainer resumes it from its checkpoint) or a
corrupted one (a marker that does not check out; the folder is wiped and the run retrained)
is never read. Every file the store writes goes through ``fb_core.io.atomic_write_*``.

Status of a run: ``done`` (complete, not diverged), ``diverged`` (complete, the trainer
flagged divergence: a result, not a failure), ``running`` (its lock is held by a live
process), ``missing`` (anything else; ``detail`` says absent, partial or corrupt).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping

import filelock

from fb_core.experiments.backend import DEFAULT_BACKEND, Backend, canonical_json, run_id as compute_run_id
from fb_core.io import atomic_write_json, read_json

RUNS_DIR_ENV = "FB_RUNS_DIR"
REPO_ROOT = Path(__file__).resolve().parents[2]
MARKER = "COMPLETE.json"
MARKER_VERSION = 1
STATUSES = ("done", "diverged", "running", "missing")
LOCK_WAIT_S = 2.0  # a worker waits this long for a lock before leaving the run to its holder


def default_runs_dir() -> Path:
    """``$FB_RUNS_DIR`` if set, else ``runs/`` at the repository root."""
    env = os.environ.get(RUNS_DIR_ENV)
    return Path(env) if env else REPO_ROOT / "runs"


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _manifest_files(run_dir: Path) -> list[str]:
    """The small result files whose checksums the marker records."""
    names = [
        p.name
        for p in run_dir.iterdir()
        if p.is_file() and (p.name in ("summary.json", "config.json") or p.name.startswith("metrics."))
    ]
    return sorted(names)


@dataclass(frozen=True)
class RunState:
    run_id: str
    status: str  # one of STATUSES
    detail: str  # absent | partial | corrupt: ... | complete | locked


class RunStore:
    """A folder of runs. The same API serves the CLI, the notebooks and the tests."""

    def __init__(self, root=None, backend: Backend | None = None):
        self.root = Path(root) if root is not None else default_runs_dir()
        #: The trainer whose configurations name this store's runs (run ids are hashes of its
        #: resolved configurations): what every function that reads or fills the store uses.
        self.backend = backend if backend is not None else DEFAULT_BACKEND

    @classmethod
    def of(cls, store=None, backend: Backend | None = None) -> "RunStore":
        """A RunStore from a RunStore (itself, or the same root with another backend), a folder
        or None (the default folder, ``default_runs_dir``)."""
        if isinstance(store, RunStore):
            return store if backend is None or backend == store.backend else cls(store.root, backend)
        return cls(store, backend)

    def __repr__(self) -> str:
        other = "" if self.backend == DEFAULT_BACKEND else f", backend={self.backend!r}"
        return f"RunStore({str(self.root)!r}{other})"

    # -- paths and locks -------------------------------------------------------------------
    def run_dir(self, rid: str) -> Path:
        return self.root / rid

    def lock(self, rid: str, timeout: float = LOCK_WAIT_S) -> filelock.FileLock:
        (self.root / ".locks").mkdir(parents=True, exist_ok=True)
        return filelock.FileLock(self.root / ".locks" / f"{rid}.lock", timeout=timeout)

    def is_locked(self, rid: str) -> bool:
        path = self.root / ".locks" / f"{rid}.lock"
        if not path.exists():
            return False
        lock = filelock.FileLock(path, timeout=0)
        try:
            lock.acquire()
        except filelock.Timeout:
            return True
        lock.release()
        return False

    # -- completeness ----------------------------------------------------------------------
    def check(self, rid: str) -> tuple[str, dict | None]:
        """('complete', marker) | ('absent', None) | ('partial', None) | ('corrupt: why', None)."""
        run_dir = self.run_dir(rid)
        if not run_dir.is_dir():
            return "absent", None
        marker_path = run_dir / MARKER
        if not marker_path.exists():
            return "partial", None
        try:
            marker = read_json(marker_path)
            if marker.get("run_id") != rid or compute_run_id(marker["config"]) != rid:
                return "corrupt: marker names another run", None
            files = marker["files"]
            if "summary.json" not in files:
                return "corrupt: no summary in the marker", None
            for name, digest in files.items():
                path = run_dir / name
                if not path.is_file():
                    return f"corrupt: {name} is missing", None
                if sha256_file(path) != digest:
                    return f"corrupt: {name} does not match its checksum", None
            json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            return f"corrupt: {type(exc).__name__}", None
        return "complete", marker

    def is_complete(self, rid: str) -> bool:
        return self.check(rid)[0] == "complete"

    def state(self, rid: str) -> RunState:
        detail, _ = self.check(rid)
        if detail == "complete":
            diverged = bool(self.summary(rid).get("diverged", False))
            return RunState(rid, "diverged" if diverged else "done", detail)
        if self.is_locked(rid):
            return RunState(rid, "running", detail)
        return RunState(rid, "missing", detail)

    # -- reading (complete runs only) ------------------------------------------------------
    def _require(self, rid: str) -> dict:
        detail, marker = self.check(rid)
        if marker is None:
            raise FileNotFoundError(f"run {rid} in {self.root} is not complete ({detail})")
        return marker

    def summary(self, rid: str) -> dict:
        self._require(rid)
        return read_json(self.run_dir(rid) / "summary.json")

    def config(self, rid: str) -> dict:
        return self._require(rid)["config"]

    def metrics(self, rid: str) -> list[dict]:
        """The trainer's metric rows (metrics.jsonl, else metrics.csv) of a complete run."""
        self._require(rid)
        run_dir = self.run_dir(rid)
        if (run_dir / "metrics.jsonl").exists():
            lines = (run_dir / "metrics.jsonl").read_text(encoding="utf-8").splitlines()
            return [json.loads(line) for line in lines if line.strip()]
        if (run_dir / "metrics.csv").exists():
            import csv

            with open(run_dir / "metrics.csv", encoding="utf-8", newline="") as fh:
                return [{k: _number(v) for k, v in row.items()} for row in csv.DictReader(fh)]
        return []

    def artifact(self, rid: str, name: str) -> Path:
        """The path of a file of a complete run (model.pt, replay.pt, ...); raises otherwise."""
        self._require(rid)
        path = self.run_dir(rid) / name
        if not path.is_file():
            raise FileNotFoundError(f"run {rid} has no {name}")
        return path

    def complete_ids(self) -> list[str]:
        if not self.root.is_dir():
            return []
        return sorted(
            p.name
            for p in self.root.iterdir()
            if p.is_dir() and not p.name.startswith(".") and self.is_complete(p.name)
        )

    # -- writing ---------------------------------------------------------------------------
    def prepare(self, rid: str) -> str:
        """Call with the run's lock held, before training. Wipes a corrupted run (it will be
        retrained from scratch); keeps a partial one (the trainer resumes its checkpoint).
        Returns the detail of ``check`` before the call."""
        detail, _ = self.check(rid)
        if detail.startswith("corrupt"):
            shutil.rmtree(self.run_dir(rid))
        self.run_dir(rid).mkdir(parents=True, exist_ok=True)
        return detail

    def mark_complete(self, rid: str, config: Mapping) -> dict:
        """Call with the lock held, after the trainer returned. Writes the marker last."""
        if compute_run_id(config) != rid:
            raise ValueError(f"config hashes to {compute_run_id(config)}, not to run {rid}")
        run_dir = self.run_dir(rid)
        summary_path = run_dir / "summary.json"
        json.loads(summary_path.read_text(encoding="utf-8"))  # the trainer wrote a valid summary
        marker = {
            "version": MARKER_VERSION,
            "run_id": rid,
            "config": json.loads(canonical_json(config)),
            "files": {name: sha256_file(run_dir / name) for name in _manifest_files(run_dir)},
        }
        atomic_write_json(run_dir / MARKER, marker)
        return marker

    def states(self, rids: Iterable[str]) -> list[RunState]:
        return [self.state(r) for r in rids]


def _number(text: str):
    try:
        value = float(text)
    except (TypeError, ValueError):
        return text
    return int(value) if value.is_integer() and "." not in text and "e" not in text.lower() else value
