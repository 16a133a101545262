"""The verdicts every committed results bundle gets under today's rules, kept in
results/verdicts.json (the golden file): a change of the rules (fb_core.analysis.verdicts
RULES_VERSION, rules_hash()) or of a bundle shows its effect on the verdicts as a diff of that
file in review, and a test fails while the file is out of date.

It holds two readings. ``bundles``: each committed bundle judged alone (a slice of a sliced
rung on its own runs). ``combined``: for each sliced rung (a profile of
fb_core.experiments.profiles.PROFILES whose ``slices`` is non-empty), its verdicts read across
every committed slice together: each of the rung's slice bundles imported once into one
temporary store and judged with claims.slices_claims, so that a comparison whose groups lie in
two slices (claim 11 on long-1 with long-6) is pinned too. Each combined entry names its slices
(in the profile's order), the sha256 of each bundle it read and the verdicts, compared like a
bundle's (``golden_differences``).

``python cli.py claims --write-golden`` rewrites it; ``--check-golden`` prints what differs
(and exits non-zero when anything does)."""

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
    """(profile, verdicts of claims 4-16) of one bundle, judged in a temporary store (a slice's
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


def _sha(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def sliced_bundles(bundles) -> dict:
    """{profile name: [(slice name, bundle path)]} of the bundles among `bundles` that hold a
    slice of a sliced rung (a profile of PROFILES with non-empty ``slices``), in the profile's
    slice order; a rung without such a bundle is left out."""
    from fb_core.experiments.profiles import PROFILES
    from fb_core.results.bundle import read_bundle

    sliced = {name: [s.name for s in prof.slices] for name, prof in PROFILES.items() if prof.slices}
    out = {}
    for path in bundles:
        manifest = read_bundle(path)[0]
        name, piece = manifest.get("profile"), manifest.get("slice")
        if piece and name in sliced:
            out.setdefault(name, []).append((piece, Path(path)))
    for name, found in out.items():
        order = sliced[name]
        found.sort(key=lambda x: (order.index(x[0]) if x[0] in order else len(order), x[0], x[1].name))
    return out


def combined_verdicts(profile: str, pieces: list) -> list:
    """The verdicts of claims 4-16 of a sliced rung read across the slices of `pieces`
    ([(slice name, bundle path)]) together: each bundle imported once into one temporary store,
    judged by claims.slices_claims on the union of those slices' runs."""
    from fb_core.analysis.claims import slices_claims
    from fb_core.experiments.store import RunStore
    from fb_core.results.bundle import import_bundle

    names = list(dict.fromkeys(piece for piece, _ in pieces))
    with tempfile.TemporaryDirectory() as tmp:
        store = RunStore(Path(tmp) / "runs")
        for _, path in pieces:
            import_bundle(path, store)
        return slices_claims(store, profile, names)


def golden_record(bundles=None) -> dict:
    """The golden file's content for `bundles` (default: every committed bundle): each bundle's
    verdicts judged alone, and each sliced rung's verdicts across its slices in `bundles`
    together (module doc)."""
    paths = [Path(p) for p in (bundles if bundles is not None else committed_bundles())]
    out = {**rules_id(), "bundles": {}, "combined": {}}
    for path in paths:
        profile, verdicts = bundle_verdicts(path)
        out["bundles"][path.name] = {
            "profile": profile,
            "sha256": _sha(path),
            "verdicts": [verdict_record(v) for v in verdicts],
        }
    for profile, pieces in sliced_bundles(paths).items():
        out["combined"][profile] = {
            "slices": list(dict.fromkeys(piece for piece, _ in pieces)),
            "bundles_sha256": {path.name: _sha(path) for _, path in pieces},
            "verdicts": [verdict_record(v) for v in combined_verdicts(profile, pieces)],
        }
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
        diffs += _verdict_differences(name, a.get("verdicts", []), b["verdicts"])
    old_c, new_c = old.get("combined", {}), new["combined"]
    for profile in sorted(set(old_c) | set(new_c)):
        a, b = old_c.get(profile), new_c.get(profile)
        label = f"combined {profile}"
        if a is None or b is None:
            diffs.append(f"{label}: {'added' if a is None else 'removed'}")
            continue
        if a.get("slices") != b["slices"]:
            diffs.append(f"{label}: slices changed ({', '.join(a.get('slices') or [])} -> {', '.join(b['slices'])})")
        if a.get("bundles_sha256") != b["bundles_sha256"]:
            changed = sorted(
                n
                for n in set(a.get("bundles_sha256") or {}) | set(b["bundles_sha256"])
                if (a.get("bundles_sha256") or {}).get(n) != b["bundles_sha256"].get(n)
            )
            diffs.append(f"{label}: bundles changed ({', '.join(changed)})")
        diffs += _verdict_differences(label, a.get("verdicts", []), b["verdicts"])
    return diffs


def _verdict_differences(label: str, old: list, new: list) -> list[str]:
    """What differs between two lists of verdict records: a claim's verdict or reason, else its
    deciding numbers (the budget and every part's outcome, reason and numbers), or a claim
    only one of them has."""
    diffs = []
    va = {v["claim"]: v for v in old}
    for v in new:
        w = va.get(v["claim"])
        if w is None or (w["verdict"], w["reason"]) != (v["verdict"], v["reason"]):
            diffs.append(
                f"{label} claim {v['claim']}: {w and (w['verdict'], w['reason'])} -> {(v['verdict'], v['reason'])}"
            )
        elif w != v:
            diffs.append(f"{label} claim {v['claim']}: deciding numbers changed")
    for n in sorted(set(va) - {v["claim"] for v in new}):
        diffs.append(f"{label} claim {n}: removed")
    return diffs
