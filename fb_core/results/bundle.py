"""Results bundles: what the book reads of a profile's finished runs, packed into one file
that another machine can import into its run store without training.

A bundle is a gzip-compressed tar archive holding

    MANIFEST.json           bundle format version, profile, provenance (git commit of the code,
                            sha256 of environment.lock, trainer version, creation time, the
                            devices the runs were trained on, the machine and CPU (model and
                            AVX2 / AVX-512 / AMX flags) it was exported on, the command that
                            regenerates the runs) and, per run, the sha256 of every file packed
    runs/RUN_ID/NAME        per run: the store's completion marker (COMPLETE.json), config,
                            summary, metrics and, only for the runs of figures that load them
                            (``Figure.artifacts``), model.pt (the weights only), replay.pt
                            (the trainer's subsample of up to 20k visited transitions) or
                            spectrum.json (the spectral page's singular values, computed at
                            export from model.pt and replay.pt by the page's own function).
                            Never the resumable checkpoint (optimiser state, the whole replay).

Import never executes anything from the bundle: the manifest is JSON, members are read as
bytes, only regular files under ``runs/RUN_ID/`` with plain names are accepted (no links, no
absolute paths, no ``..``), every checksum is verified and every run must pass the store's own
completeness check in a staging folder before it is moved into the store. A run whose
configuration no longer hashes to its id under today's code (the trainer's defaults, fields
or version changed since the bundle was made) is *stale*: reported and not imported, never
silently mixed with today's runs. A corrupted or foreign archive raises ``BundleError`` and
imports nothing.

Imported runs carry a ``BUNDLE.json`` (outside the marker's checksums) with the bundle's
provenance, so that every page built from them can say where its numbers came from
(``provenance``).
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import platform
import re
import shutil
import subprocess
import tarfile
import tempfile
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

from fb_core.errors import UsageError
from fb_core.experiments.backend import Backend, run_id as compute_run_id
from fb_core.experiments.figures import profile_runs
from fb_core.experiments.profiles import get_profile
from fb_core.experiments.store import MARKER, REPO_ROOT, RunStore
from fb_core.io import atomic_write_json
from fb_core.machine import cpu_info

BUNDLE_VERSION = 1
MANIFEST = "MANIFEST.json"
PROVENANCE_FILE = "BUNDLE.json"  # written into each imported run folder
#: The files of every run that the book reads (besides the marker): the trainer's small outputs.
PACKED_FILES = ("config.json", "summary.json", "metrics.jsonl", "metrics.csv")
#: The larger files, packed only for the runs of figures that load them (``Figure.artifacts``):
#: the final weights (about 0.4 MB at the reduced sizes) and the replay subsample.
ARTIFACT_FILES = ("model.pt", "replay.pt")
#: Derived at export from model.pt and replay.pt (or carried over from an imported run):
#: the spectral page's singular values, a few kB instead of both files.
DERIVED_FILES = ("spectrum.json",)
_RID = re.compile(r"^[0-9a-f]{16}$")
_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")


class BundleError(UsageError):
    """A bundle that cannot be imported (corrupted, foreign, wrong version). The CLI prints it
    as one line and exits with code 2; nothing is imported."""


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def lock_hash(root: Path = REPO_ROOT) -> str | None:
    """sha256 of environment.lock (the pinned environment the code ran in), or None."""
    path = Path(root) / "environment.lock"
    return _sha256(path.read_bytes()) if path.is_file() else None


def code_version(root: Path = REPO_ROOT) -> dict:
    """The git commit of the checkout (and whether its tracked files were modified), as far as
    git can tell; {'commit': None} outside a git checkout."""
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        dirty = (
            subprocess.run(
                ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                capture_output=True,
                text=True,
                timeout=10,
                check=True,
            ).stdout.strip()
            != ""
        )
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    return {"commit": commit, "dirty": dirty}


def _rules_id() -> dict:
    from fb_core.analysis.verdicts import rules_id

    return rules_id()


def _trainer_version():
    try:
        from fb_core.train.config import CONFIG_VERSION
    except ImportError:  # pragma: no cover - a backend without the constant
        return None
    return CONFIG_VERSION


@dataclass
class ExportReport:
    path: Path
    runs: list  # run ids packed
    missing: list  # run ids of the profile that were not complete (not packed)
    bytes: int  # size of the archive


@dataclass
class ImportReport:
    imported: list = field(default_factory=list)  # run ids added to the store
    present: list = field(default_factory=list)  # already complete in the store (left alone)
    stale: list = field(default_factory=list)  # {run_id, why}: not imported
    manifest: dict = field(default_factory=dict)


def export_bundle(
    profile,
    store: RunStore,
    path,
    *,
    allow_missing: bool = False,
    log: Callable = lambda m: None,
    slice_name: str | None = None,
) -> ExportReport:
    """Pack the complete runs of `profile` (or of its slice `slice_name`,
    fb_core.experiments.slices) from `store` into the bundle file `path` (written atomically).
    Raises UsageError if some of those runs are not complete, unless allow_missing (then they
    are left out and listed)."""
    store = RunStore.of(store)
    backend = store.backend
    from fb_core.experiments.slices import select

    prof = get_profile(profile)
    requests = select(prof, profile_runs(prof, backend=backend), slice_name)
    what = f"slice {slice_name!r} of profile {prof.name!r}" if slice_name else f"profile {prof.name!r}"
    flag = f" --slice {slice_name}" if slice_name else ""
    complete, missing = [], []
    for req in requests:
        (complete if store.is_complete(req.run_id) else missing).append(req)
    if missing and not allow_missing:
        raise UsageError(
            f"invalid {what} for export: {len(missing)} of its {len(requests)} "
            f"runs are not complete in {store.root} (run `cli.py sweep --profile {prof.name}{flag}` "
            "first, or pass --allow-missing)"
        )
    if not complete:
        raise UsageError(f"invalid {what} for export: no complete run in {store.root}")
    runs, devices = {}, set()
    payload: list[tuple[str, bytes]] = []
    for req in complete:
        run_dir = store.run_dir(req.run_id)
        files = {}
        for name in (MARKER, *PACKED_FILES, *[a for a in ARTIFACT_FILES if a in req.artifacts]):
            p = run_dir / name
            if p.is_file():
                data = p.read_bytes()
                files[name] = _sha256(data)
                payload.append((f"runs/{req.run_id}/{name}", data))
        if "spectrum.json" in req.artifacts:
            data = _spectrum_bytes(run_dir)
            if data is not None:
                files["spectrum.json"] = _sha256(data)
                payload.append((f"runs/{req.run_id}/spectrum.json", data))
        summary = store.summary(req.run_id)
        devices.add(str(summary.get("device", "unrecorded")))
        runs[req.run_id] = {"files": files, "studies": list(req.studies)}
    manifest = {
        "bundle_version": BUNDLE_VERSION,
        "kind": "fb-core results bundle",
        "profile": prof.name,
        "slice": slice_name,  # None: the whole profile
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "code": code_version(),
        "trainer_version": _trainer_version(),
        "claims_rules": _rules_id(),  # the claims' rules the exporting code judged with (fb_core.analysis.verdicts)
        "environment_lock_sha256": lock_hash(),
        "devices": sorted(devices),
        # the CPU the bundle was exported on (its model and AVX2 / AVX-512 / AMX flags, fb_core.machine): the one
        # that trained its runs where `regenerate` ran on one machine (the summaries record the device, "cpu", only)
        "exported_on": {"machine": platform.machine(), "python": platform.python_version(), "cpu": cpu_info()},
        "regenerate": f"python cli.py sweep --profile {prof.name}{flag} && "
        f"python cli.py results export --profile {prof.name}{flag} FILE",
        "runs": runs,
        "missing": [r.run_id for r in missing],
    }
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        with tarfile.open(tmp, "w:gz", compresslevel=9) as tar:
            _add(tar, MANIFEST, json.dumps(manifest, indent=1, sort_keys=True).encode("utf-8"))
            for name, data in payload:
                _add(tar, name, data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    log(f"bundle {path}: {len(runs)} runs of {what} ({path.stat().st_size / 1e6:.2f} MB)")
    return ExportReport(path, list(runs), [r.run_id for r in missing], path.stat().st_size)


def _spectrum_bytes(run_dir: Path) -> bytes | None:
    """spectrum.json of a run: computed from its model.pt and replay.pt (the spectral page's
    function, fb_core.analysis.models.run_spectrum), or the one it was imported with; None
    if it has neither."""
    from fb_core.analysis.models import SPECTRUM_FILE, run_spectrum

    if (run_dir / "model.pt").is_file() and (run_dir / "replay.pt").is_file():
        return json.dumps(run_spectrum(run_dir), sort_keys=True).encode("utf-8")
    p = run_dir / SPECTRUM_FILE
    return p.read_bytes() if p.is_file() else None


def _add(tar: tarfile.TarFile, name: str, data: bytes) -> None:
    info = tarfile.TarInfo(name)
    info.size, info.mode, info.mtime = len(data), 0o644, 0  # no timestamps: same runs, same bytes
    tar.addfile(info, io.BytesIO(data))


def read_bundle(path) -> tuple[dict, dict]:
    """(manifest, {member name: bytes}) after checking the archive's structure and every
    checksum; BundleError on anything unexpected. Executes nothing."""
    path = Path(path)
    if not path.is_file():
        raise BundleError(f"invalid bundle {str(path)!r}: no such file")
    try:
        tar = tarfile.open(path, "r:gz")
    except (tarfile.TarError, OSError, EOFError) as exc:
        raise BundleError(f"invalid bundle {str(path)!r}: not a gzip tar archive ({exc})") from None
    members: dict[str, bytes] = {}
    try:
        with tar:
            for info in tar:
                name = info.name
                if not info.isfile():
                    raise BundleError(f"invalid bundle {str(path)!r}: member {name!r} is not a regular file")
                parts = name.split("/")
                ok = name == MANIFEST or (
                    len(parts) == 3
                    and parts[0] == "runs"
                    and _RID.match(parts[1])
                    and _NAME.match(parts[2])
                    and parts[2] not in (".", "..")
                )
                if not ok:
                    raise BundleError(f"invalid bundle {str(path)!r}: unexpected member {name!r}")
                if name in members:
                    raise BundleError(f"invalid bundle {str(path)!r}: member {name!r} appears twice")
                members[name] = tar.extractfile(info).read()
    except (tarfile.TarError, OSError, EOFError, zlib.error) as exc:
        raise BundleError(f"invalid bundle {str(path)!r}: damaged archive ({type(exc).__name__})") from None
    if MANIFEST not in members:
        raise BundleError(f"invalid bundle {str(path)!r}: no {MANIFEST} (not an fb-core results bundle)")
    try:
        manifest = json.loads(members.pop(MANIFEST).decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        raise BundleError(f"invalid bundle {str(path)!r}: {MANIFEST} is not JSON") from None
    if not isinstance(manifest, dict) or manifest.get("kind") != "fb-core results bundle":
        raise BundleError(f"invalid bundle {str(path)!r}: not an fb-core results bundle")
    if manifest.get("bundle_version") != BUNDLE_VERSION:
        raise BundleError(
            f"invalid bundle {str(path)!r}: bundle_version {manifest.get('bundle_version')!r}, "
            f"this code reads {BUNDLE_VERSION}"
        )
    runs = manifest.get("runs")
    if not isinstance(runs, dict):
        raise BundleError(f"invalid bundle {str(path)!r}: manifest has no runs")
    listed = set()
    for rid, entry in runs.items():
        files = entry.get("files") if isinstance(entry, dict) else None
        if not _RID.match(str(rid)) or not isinstance(files, dict) or MARKER not in files:
            raise BundleError(f"invalid bundle {str(path)!r}: manifest entry of run {rid!r} is malformed")
        for name, digest in files.items():
            member = f"runs/{rid}/{name}"
            listed.add(member)
            if member not in members:
                raise BundleError(f"invalid bundle {str(path)!r}: {member} is listed but missing")
            if _sha256(members[member]) != digest:
                raise BundleError(f"invalid bundle {str(path)!r}: {member} does not match its checksum")
    extra = sorted(set(members) - listed)
    if extra:
        raise BundleError(f"invalid bundle {str(path)!r}: {extra[0]} is not listed in the manifest")
    return manifest, members


def _stale_reason(config: dict, rid: str, backend: Backend) -> str | None:
    """None if `config` resolves, under today's code, to the same run id; else why not."""
    try:
        resolved = backend.resolve(config)
    except Exception as exc:  # noqa: BLE001 - any failure to resolve means: not today's config
        return f"its config does not resolve under today's code ({type(exc).__name__}: {exc})"
    now = compute_run_id(resolved)
    if now != rid:
        return f"its config hashes to {now} under today's code (defaults, fields or trainer version changed)"
    return None


def import_bundle(path, store: RunStore, *, log: Callable = lambda m: None) -> ImportReport:
    """Check the bundle whole (BundleError before anything is written if it is damaged or
    foreign), then add its runs that are current under today's code and not yet complete in
    `store`. Stale runs are reported, never imported. Each run is staged and checked by the
    store's own completeness check, then moved into place (atomic rename)."""
    store = RunStore.of(store)
    backend = store.backend
    manifest, members = read_bundle(path)
    report = ImportReport(manifest={k: v for k, v in manifest.items() if k != "runs"})
    todo = []
    for rid, entry in sorted(manifest["runs"].items()):
        try:
            marker = json.loads(members[f"runs/{rid}/{MARKER}"].decode("utf-8"))
            config = marker["config"]
            if marker.get("run_id") != rid or compute_run_id(config) != rid:
                raise ValueError
            for name, digest in marker["files"].items():  # what the store will check, checked now
                if _sha256(members[f"runs/{rid}/{name}"]) != digest:
                    raise ValueError
        except (UnicodeDecodeError, ValueError, KeyError, TypeError):
            raise BundleError(f"invalid bundle {str(path)!r}: the marker of run {rid} does not name it") from None
        why = _stale_reason(config, rid, backend)
        if why:
            report.stale.append({"run_id": rid, "why": why})
        elif store.is_complete(rid):
            report.present.append(rid)
        else:
            todo.append((rid, entry))
    provenance = {"bundle": Path(path).name, **report.manifest}
    store.root.mkdir(parents=True, exist_ok=True)
    for rid, entry in todo:
        with store.lock(rid, timeout=30):
            if store.is_complete(rid):
                report.present.append(rid)
                continue
            parent = Path(tempfile.mkdtemp(prefix=f".import-{rid}.", dir=store.root))
            staging = parent / rid
            try:
                staging.mkdir()
                for name in entry["files"]:
                    (staging / name).write_bytes(members[f"runs/{rid}/{name}"])
                atomic_write_json(staging / PROVENANCE_FILE, provenance)
                detail, _ = RunStore(parent).check(rid)  # the store's own completeness check
                if detail != "complete":
                    raise BundleError(f"invalid bundle {str(path)!r}: run {rid} is not complete ({detail})")
                target = store.run_dir(rid)
                if target.exists():
                    shutil.rmtree(target)  # a partial or corrupted run of the same id
                os.replace(staging, target)
            finally:
                shutil.rmtree(parent, ignore_errors=True)
        report.imported.append(rid)
    log(
        f"bundle {Path(path).name}: {len(report.imported)} runs imported, {len(report.present)} already "
        f"present, {len(report.stale)} stale"
    )
    return report


def provenance(store: RunStore, run_ids: Iterable[str]) -> list[dict]:
    """The distinct bundle provenances (BUNDLE.json) of the given runs; empty if every run
    was trained into this store."""
    seen, out = set(), []
    for rid in run_ids:
        p = store.run_dir(rid) / PROVENANCE_FILE
        if p.is_file():
            try:
                prov = json.loads(p.read_text(encoding="utf-8"))
            except ValueError:
                continue
            key = json.dumps(prov, sort_keys=True)
            if key not in seen:
                seen.add(key)
                out.append(prov)
    return out


#: Where the repository ships results bundles: results/PROFILE.tar.gz (committed).
SHIPPED_DIR = REPO_ROOT / "results"


def shipped_bundle(profile: str) -> Path | None:
    """The committed bundle of a profile (results/PROFILE.tar.gz), or None."""
    path = SHIPPED_DIR / f"{profile}.tar.gz"
    return path if path.is_file() else None


def import_shipped(profile: str, store: RunStore, *, log: Callable = lambda m: None) -> ImportReport | None:
    """Import the profile's committed bundles into `store` (results/PROFILE.tar.gz, or one
    results/SLICE.tar.gz per committed slice of a sliced profile; runs already there are left
    alone, stale ones reported): `make book PROFILE=extended` builds from it without training.
    None when the repository ships no bundle for the profile; else the last bundle's report,
    its ``imported`` and ``stale`` lists holding those of every bundle."""
    store = RunStore.of(store)
    from fb_core.experiments.slices import shipped_bundles

    last = None
    imported, stale = [], []
    for path in shipped_bundles(profile, SHIPPED_DIR):
        report = import_bundle(path, store, log=log)
        for s in report.stale:
            log(f"shipped bundle {path.name}: run {s['run_id']} is stale ({s['why']}); it will be retrained")
        imported += list(report.imported)
        stale += list(report.stale)
        last = report
    if last is not None:
        last.imported, last.stale = imported, stale
    return last
