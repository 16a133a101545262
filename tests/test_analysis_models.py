"""fig:cover_full's continuous grids and the F B^T spectra from real (toy-sized) trained runs."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from fb_core.analysis import runs_table  # noqa: E402
from fb_core.analysis.models import add_spectra, cover_grids  # noqa: E402
from fb_core.experiments import RunStore, sweep  # noqa: E402
from fb_core.plots.continuous import cover_continuous, spectral_continuous  # noqa: E402

from test_store_e2e import real_tiny_profile  # noqa: E402


@pytest.mark.slow
def test_cover_grids_and_spectra_from_trained_models(tmp_path):
    prof = real_tiny_profile()
    store = RunStore(tmp_path)
    rep = sweep(prof, ["fig:cover_full"], store, progress=False)
    assert rep.counts() == {"trained": 4}, rep.outcomes
    cover = cover_grids(store, prof, n=12)
    assert [c["title"] for c in cover["columns"]] == ["Baseline", "Low-Rank", "High gamma", "Temp. Abs."]
    for c in cover["columns"]:
        assert c["sr"].shape == (12, 12) and np.isfinite(c["q"]).any() and np.isnan(c["q"]).any()
    assert cover["columns"][1]["config"]["d"] == 2 and cover["columns"][3]["config"]["k"] == 5
    plt.close(cover_continuous(cover))
    rows = add_spectra(store, runs_table(store, prof, ["fig:cover_full"]), n=16)
    assert all(len(r["singular_values"]) == 16 for r in rows)
    plt.close(spectral_continuous(rows, dict(prof.figure_defaults)))


@pytest.mark.slow
def test_a_bundles_spectrum_json_gives_the_spectra_of_the_models(tmp_path):
    """The spectral page reads a bundle's spectrum.json (computed at export) where an imported
    run has no model: the same singular values as computed from the model and replay."""
    from fb_core.analysis.models import SPECTRUM_FILE, SPECTRUM_N
    from fb_core.results.bundle import export_bundle, import_bundle, read_bundle

    prof = real_tiny_profile()
    src = RunStore(tmp_path / "src")
    sweep(prof, ["fig:cover_full"], src, progress=False)
    path = tmp_path / "b.tar.gz"
    export_bundle(prof, src, path, allow_missing=True)
    manifest, _ = read_bundle(path)
    with_spectrum = [rid for rid, e in manifest["runs"].items() if SPECTRUM_FILE in e["files"]]
    assert with_spectrum  # the k = 1 and k = 10 cover runs are in study k, read by the spectral page
    dst = RunStore(tmp_path / "dst")
    import_bundle(path, dst)
    for rid in with_spectrum:
        (dst.run_dir(rid) / "model.pt").unlink(missing_ok=True)  # as for a run that carries no weights
    rows = [r for r in runs_table(src, prof, ["fig:cover_full"]) if r["run_id"] in with_spectrum]
    ref = add_spectra(src, rows, n=SPECTRUM_N)
    got = add_spectra(dst, rows, n=SPECTRUM_N)
    assert [r["singular_values"] for r in got] == [r["singular_values"] for r in ref]
