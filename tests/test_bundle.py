"""Results bundles (fb_core/results/bundle.py) and `cli.py results`: a round trip gives the
same runs, a damaged or foreign bundle imports nothing, stale runs are reported, and the
extended profile is listed with a cost estimate."""

from __future__ import annotations

import gzip
import io
import json
import tarfile
from dataclasses import asdict
from types import SimpleNamespace

import pytest

import cli
from fb_core.experiments import SYNTHETIC_BACKEND, Backend, InlineExecutor, Profile, RunStore, Study, sweep
from fb_core.experiments import synthetic
from fb_core.results.bundle import (
    MANIFEST,
    PROVENANCE_FILE,
    BundleError,
    export_bundle,
    import_bundle,
    provenance,
    read_bundle,
)
from fb_core.experiments.figures import profile_runs
from fb_core.analysis.registry import CLAIM_NUMBERS, CONTINUOUS_CLAIMS


def tiny_profile() -> Profile:
    pts = lambda *ks, **kw: tuple({"k": k, "steps": 10, **kw} for k in ks)  # noqa: E731
    return Profile(
        name="tiny",
        train_profile="reduced",
        description="tiny",
        budget="tests",
        figure_defaults={
            "env": "four-rooms",
            "obs": "state",
            "k": 10,
            "gamma": 0.95,
            "d": 50,
            "low_rank_d": 25,
            "high_gamma": 0.999,
        },
        studies=(
            Study("k", pts(1, 10, gamma=0.95, d=50), (0, 1), (5,), "test"),
            Study("k_x_d", pts(1, gamma=0.95, d=25), (0,), (7,), "test"),
            Study("k_x_gamma", pts(1, 10, gamma=0.999, d=50), (0,), (8,), "test"),
            Study("pixels", (), (0,), (12,), "test"),
            Study("coverage", (), (0,), (13,), "test"),
            Study("lr_ratio", (), (0,), (), "test"),
        ),
        max_population=4,
    )


@pytest.fixture
def trained(tmp_path):
    store = RunStore(tmp_path / "src", backend=SYNTHETIC_BACKEND)
    prof = tiny_profile()
    sweep(prof, None, store, InlineExecutor(), progress=False, log=lambda m: None)
    return prof, store


def test_round_trip_gives_the_same_runs_without_checkpoints(trained, tmp_path):
    prof, src = trained
    ids = [r.run_id for r in profile_runs(prof, backend=SYNTHETIC_BACKEND)]
    assert set(src.complete_ids()) == set(ids)
    path = tmp_path / "b.tar.gz"
    rep = export_bundle(prof, src, path)
    assert sorted(rep.runs) == sorted(ids) and rep.missing == []
    manifest, members = read_bundle(path)
    assert manifest["profile"] == "tiny" and manifest["environment_lock_sha256"]
    assert "commit" in manifest["code"] and "regenerate" in manifest
    from fb_core.analysis.verdicts import rules_id

    assert manifest["claims_rules"] == rules_id()  # the claims' rules version and hash travel with the runs
    assert not any(name.endswith(("checkpoint.json", "checkpoint.pt", "train_calls.log")) for name in members)
    dst = RunStore(tmp_path / "dst", backend=SYNTHETIC_BACKEND)
    out = import_bundle(path, dst)
    assert sorted(out.imported) == sorted(ids) and out.stale == [] and out.present == []
    for rid in ids:
        assert dst.summary(rid) == src.summary(rid) and dst.metrics(rid) == src.metrics(rid)
        assert (dst.run_dir(rid) / PROVENANCE_FILE).is_file()
    prov = provenance(dst, ids)
    assert len(prov) == 1 and prov[0]["profile"] == "tiny" and prov[0]["bundle"] == "b.tar.gz"
    assert provenance(src, ids) == []  # trained here: no bundle provenance
    again = import_bundle(path, dst)  # idempotent
    assert again.imported == [] and sorted(again.present) == sorted(ids)
    # the same runs give the same bytes (no timestamps inside the archive but the manifest's)
    path2 = tmp_path / "b2.tar.gz"
    export_bundle(prof, src, path2)
    assert read_bundle(path2)[1] == members


def test_export_refuses_a_profile_with_missing_runs(tmp_path):
    store = RunStore(tmp_path / "empty", backend=SYNTHETIC_BACKEND)
    store.root.mkdir()
    with pytest.raises(Exception, match="not complete"):
        export_bundle(tiny_profile(), store, tmp_path / "b.tar.gz")
    assert not (tmp_path / "b.tar.gz").exists()


def _rewrite(path, out, edit):
    """Copy the bundle at `path` to `out`, passing each (name, bytes) through edit (None drops)."""
    with tarfile.open(path, "r:gz") as tar:
        items = [(m.name, tar.extractfile(m).read()) for m in tar]
    with tarfile.open(out, "w:gz") as tar:
        for name, data in items:
            r = edit(name, data)
            if r is not None:
                info = tarfile.TarInfo(r[0])
                info.size = len(r[1])
                tar.addfile(info, io.BytesIO(r[1]))


def _flip_summary(name, data):
    if name.endswith("summary.json"):
        s = json.loads(data)
        s["success_rate"] = 1.0
        return name, json.dumps(s).encode()
    return name, data


@pytest.mark.parametrize(
    "damage", ["truncated", "not_gzip", "checksum", "traversal", "unlisted", "no_manifest", "foreign"]
)
def test_a_damaged_or_foreign_bundle_imports_nothing(trained, tmp_path, damage):
    prof, src = trained
    good = tmp_path / "good.tar.gz"
    export_bundle(prof, src, good)
    bad = tmp_path / "bad.tar.gz"
    if damage == "truncated":
        bad.write_bytes(good.read_bytes()[:-200])
    elif damage == "not_gzip":
        bad.write_text("hello")
    elif damage == "checksum":
        _rewrite(good, bad, _flip_summary)
    elif damage == "traversal":
        _rewrite(good, bad, lambda n, d: (n.replace("runs/", "runs/../../", 1) if n.endswith("summary.json") else n, d))
    elif damage == "unlisted":
        _rewrite(
            good, bad, lambda n, d: (n.replace("config.json", "extra.json"), d) if n.endswith("config.json") else (n, d)
        )
    elif damage == "no_manifest":
        _rewrite(good, bad, lambda n, d: None if n == MANIFEST else (n, d))
    elif damage == "foreign":
        _rewrite(
            good, bad, lambda n, d: (n, json.dumps({"kind": "something else"}).encode()) if n == MANIFEST else (n, d)
        )
    dst = RunStore(tmp_path / "dst", backend=SYNTHETIC_BACKEND)
    with pytest.raises(BundleError):
        import_bundle(bad, dst)
    assert not dst.root.exists() or dst.complete_ids() == []


# A "newer code" backend: the synthetic trainer whose resolved configs carry one more field, so
# every config of an old bundle hashes to another id (as after a trainer-version bump).
def config_to_dict_v2(cfg) -> dict:
    return {**asdict(cfg), "trainer_version": 2}


def config_from_dict_v2(d: dict):
    d = {k: v for k, v in d.items() if k != "trainer_version"}
    return synthetic.config_from_dict(d)


NEWER = Backend(
    train_runs=SYNTHETIC_BACKEND.train_runs,
    config_to_dict=f"{__name__}:config_to_dict_v2",
    config_from_dict=f"{__name__}:config_from_dict_v2",
    shape_key=SYNTHETIC_BACKEND.shape_key,
    make_config=SYNTHETIC_BACKEND.make_config,
)


def test_runs_stale_under_todays_code_are_reported_not_imported(trained, tmp_path):
    prof, src = trained
    path = tmp_path / "b.tar.gz"
    export_bundle(prof, src, path)
    dst = RunStore(tmp_path / "dst", backend=NEWER)
    out = import_bundle(path, dst)
    assert out.imported == [] and len(out.stale) == len(src.complete_ids())
    assert "hashes to" in out.stale[0]["why"]
    assert not dst.root.exists() or dst.complete_ids() == []


# --- the command line ----------------------------------------------------------------------
@pytest.mark.parametrize(
    "argv",
    [
        ["results", "export", "--profile", "medium", "X.tar.gz"],
        ["results", "export", "--profile", "reduced", "/proc/nope/x.tar.gz"],
        ["results", "export", "--profile", "reduced", "X.zip"],
        ["results", "export", "--profile", "reduced", "X.tar.gz"],  # the store has no runs
        ["results", "import", "nope.tar.gz"],
    ],
)
def test_results_cli_bad_input_is_one_line_exit_2(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runs = tmp_path / "runs"
    runs.mkdir()
    assert cli.main([*argv, "--runs-dir", str(runs)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("cli.py: error: invalid") and "\n" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs"] and list(runs.iterdir()) == []


def test_results_cli_import_of_a_damaged_bundle_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.tar.gz"
    bad.write_bytes(gzip.compress(b"not a tar archive"))
    runs = tmp_path / "runs"
    assert cli.main(["results", "import", str(bad), "--runs-dir", str(runs)]) == 2
    assert "invalid bundle" in capsys.readouterr().err
    assert not runs.exists()


def test_extended_profile_is_listed_with_a_cost(tmp_path, capsys):
    assert cli.main(["status", "--profile", "extended", "--json", "--runs-dir", str(tmp_path / "r")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["profile"] == "extended" and out["counts"]["missing"] == len(out["runs"]) > 0
    assert out["estimate"]["missing_agent_updates"] > 0 and out["estimate"]["estimated_seconds"] > 0
    ks = {r["k"] for r in out["runs"] if r["env"] == "four-rooms" and r["gamma"] == 0.95 and r["d"] == 50}
    assert ks == {1, 3, 5, 10, 20, 50}
    from fb_core.experiments.profiles import EXTENDED, EXTENDED_COVERAGE_BASE_STEPS

    cov = EXTENDED.study("coverage").points
    assert {p["k"] for p in cov} == {1, 3, 10, 50} and len(EXTENDED.study("coverage").seeds) == 3
    for p in cov:  # equal base environment steps, warm-up included
        assert abs(p["k"] * (p["warmup_steps"] + p["steps"]) - EXTENDED_COVERAGE_BASE_STEPS) <= p["k"]


def test_export_packs_the_large_files_only_for_the_figures_that_load_them(trained, tmp_path, monkeypatch):
    """model.pt / replay.pt travel only for runs of figures that declare them
    (Figure.artifacts): fig:cover_full (model), fig:coverage (replay); the spectral page's
    runs carry spectrum.json (derived at export; its equality with the page's own computation
    is tested on a real run in test_analysis_models.py)."""
    prof, src = trained
    reqs = profile_runs(prof, backend=SYNTHETIC_BACKEND)
    for r in reqs:  # the synthetic trainer writes neither: give every run both, and a spectrum
        for name in ("model.pt", "replay.pt"):
            (src.run_dir(r.run_id) / name).write_bytes(b"weights of " + r.run_id.encode())
    path = tmp_path / "b.tar.gz"
    import fb_core.results.bundle as bundle

    monkeypatch.setattr(bundle, "_spectrum_bytes", lambda run_dir: b'{"n": 256, "singular_values": [1.0]}')  # no model
    export_bundle(prof, src, path)
    manifest, _ = read_bundle(path)
    cover_only = [r for r in reqs if r.figures == ("fig:cover_full",)]
    assert cover_only and all(r.artifacts == ("model.pt",) for r in cover_only)
    assert any(r.artifacts == () for r in reqs)  # e.g. the d = 25 run of the return figures
    assert any(r.artifacts == ("spectrum.json",) for r in reqs)  # the spectral page's runs
    for r in reqs:
        packed = set(manifest["runs"][r.run_id]["files"]) & {"model.pt", "replay.pt", "spectrum.json"}
        assert packed == set(r.artifacts), r.config


@pytest.mark.parametrize(
    "profile, imported",
    [
        ("reduced", ["extended", "long", "full"]),
        ("extended", ["reduced", "extended", "long", "full"]),
        ("full", ["reduced", "extended", "long", "full"]),
    ],
)
def test_a_book_imports_every_committed_bundle(profile, imported, monkeypatch):
    """The pages lead with the longest complete rung: every book imports the committed bundles
    of every rung (import_shipped of a rung without one is a no-op); the reduced book
    regenerates its own runs instead of importing them (what CI checks)."""
    import fb_core.experiments as experiments
    import fb_core.results.bundle as bundle
    from fb_core.booktools import build

    calls = []
    monkeypatch.setattr(bundle, "import_shipped", lambda name, store, log=None: calls.append(name))
    monkeypatch.setattr(experiments, "sweep", lambda *a, **k: SimpleNamespace(failed=[]))  # no training
    build.train_runs_for_book(profile, workers=1, log=lambda m: None)
    assert calls == imported


@pytest.mark.parametrize("profile", ["reduced", "extended"])
def test_the_committed_bundles_import_cleanly_into_an_empty_store(profile, tmp_path):
    """results/PROFILE.tar.gz holds every run of the profile and none is stale under today's
    code (a trainer change that alters the numbers must come with new bundles)."""
    from fb_core.results.bundle import shipped_bundle

    path = shipped_bundle(profile)
    assert path is not None, f"results/{profile}.tar.gz is not committed"
    store = RunStore(tmp_path / "runs")
    rep = import_bundle(path, store)
    assert rep.stale == [], rep.stale[:3]
    want = {r.run_id for r in profile_runs(profile)}
    assert set(rep.imported) == want


def test_the_extended_books_claims_page_has_every_committed_rung_from_the_bundles(tmp_path, monkeypatch):
    """`make book PROFILE=extended` from a fresh clone: the bundles fill the store (no training)
    and the claims page's ladder has a reduced, an extended and a long column when every slice
    of the long rung is committed (complete from its bundles alone); while some slice is not
    (issue 38's long-10 to long-12 train in later sessions), long is a rung in training, read
    on its committed slices together."""
    from fb_core.booktools import build
    from fb_core.analysis.claims_report import complete_profiles, ladder_verdicts, rung_so_far
    from fb_core.experiments.profiles import LONG
    from fb_core.results.golden import BUNDLE_DIR

    monkeypatch.setenv("FB_RUNS_DIR", str(tmp_path / "runs"))
    rep = build.train_runs_for_book("extended", workers=1, log=lambda m: None)
    assert rep.missing == 0  # nothing trained
    every_slice = all((BUNDLE_DIR / f"{s.name}.tar.gz").exists() for s in LONG.slices)
    store = RunStore(tmp_path / "runs")
    assert complete_profiles(store) == ["reduced", "extended"] + (["long"] if every_slice else [])
    by = ladder_verdicts(store)
    assert [c.claim for c in by["extended"]] == list(CLAIM_NUMBERS)
    if every_slice:
        assert [c.claim for c in by["long"]] == list(CLAIM_NUMBERS)
    else:
        (so_far,) = rung_so_far(store).values()  # "long (k of n slices)"
        assert [c.claim for c in so_far] == list(CONTINUOUS_CLAIMS)
