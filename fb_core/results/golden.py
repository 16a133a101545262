"""The verdicts every committed results bundle gets under today's rules, kept in
results/verdicts.json (the golden file): a change of the rules (fb_core.analysis.verdicts
RULES_VERSION, rules_hash()) or of a bundle shows its effect on the verdicts as a diff of that
file in review, and a test fails while the file is out of date.

``python cli.py claims --write-golden`` rewrites it; ``--check-golden`` prints what differs."""

from __future__ import annotations

import hashlib
import json
import tempfile
from pathlib import Path

from fb_core.analysis.verdicts import rules_id

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "results" / "verdicts.json"
BUNDLE_DIR = ROOT / "results"


def verdict_record(v) -> dict:
    """What the golden file keeps of a verdict (fb_core.analysis.schema.Verdict.record): the
    verdict, its reason, the budget and every part's outcome with its deciding numbers (6
    significant digits)."""
    return v.record()


def committed_bundles(root: Path = BUNDLE_DIR) -> list[Path]:
    """The committed bundles of the budget ladder (results/*.tar.gz), sorted by name."""
    return sorted(root.glob("*.tar.gz"))


def bundle_verdicts(path) -> tuple[str, list[dict]]:
    """(profile, verdicts of claims 4-13) of one bundle, judged in a temporary store (a slice's
    bundle on its own runs: claims.slice_claims)."""
    from fb_core.analysis.claims import continuous_claims, slice_claims
    from fb_core.results.bundle import import_bundle, read_bundle
    from fb_core.experiments.store import RunStore

    manifest, _ = read_bundle(path)
    profile = manifest["profile"]
    with tempfile.TemporaryDirectory() as tmp:
        store = RunStore(Path(tmp) / "runs")
        import_bundle(path, store)
        if manifest.get("slice"):
            return profile, slice_claims(store, profile, manifest["slice"])
        return profile, continuous_claims(store, profile)


def golden_record(bundles=None) -> dict:
    """The golden file's content for `bundles` (default: every committed bundle)."""
    out = {**rules_id(), "bundles": {}}
    for path in bundles if bundles is not None else committed_bundles():
        path = Path(path)
        profile, verdicts = bundle_verdicts(path)
        out["bundles"][path.name] = {"profile": profile, "sha256": hashlib.sha256(path.read_bytes()).hexdigest()[:16],
                                     "verdicts": [verdict_record(v) for v in verdicts]}
    return out


def write_golden(path: Path = GOLDEN, bundles=None) -> dict:
    from fb_core.io import atomic_write_text

    rec = golden_record(bundles)
    atomic_write_text(path, json.dumps(rec, indent=1, sort_keys=True) + "\n")
    return rec


def golden_differences(path: Path = GOLDEN, bundles=None) -> list[str]:
    """What differs between the golden file and today's verdicts (empty: up to date)."""
    if not Path(path).exists():
        return [f"{path} is missing: run `python cli.py claims --write-golden`"]
    old = json.loads(Path(path).read_text())
    new = golden_record(bundles)
    diffs = []
    for key in ("rules_version", "rules_hash"):
        if old.get(key) != new[key]:
            diffs.append(f"{key}: {old.get(key)} -> {new[key]}")
    for name in sorted(set(old.get("bundles", {})) | set(new["bundles"])):
        a, b = old.get("bundles", {}).get(name), new["bundles"].get(name)
        if a is None or b is None:
            diffs.append(f"{name}: {'added' if a is None else 'removed'}")
            continue
        if a.get("sha256") != b["sha256"]:
            diffs.append(f"{name}: bundle changed ({a.get('sha256')} -> {b['sha256']})")
        va = {v["claim"]: v for v in a["verdicts"]}
        for v in b["verdicts"]:
            w = va.get(v["claim"])
            if w is None or (w["verdict"], w["reason"]) != (v["verdict"], v["reason"]):
                diffs.append(f"{name} claim {v['claim']}: {w and (w['verdict'], w['reason'])} -> "
                             f"{(v['verdict'], v['reason'])}")
            elif w != v:
                diffs.append(f"{name} claim {v['claim']}: deciding numbers changed")
    return diffs
