"""Issue 39, "true provenance on every figure" (fb_core.booktools.origins): a figure's provenance
names the rung of the runs it draws (not the page's profile parameter), the results bundles
they came from with their commits and the CPU that trained them, the CPU model and its AVX2 /
AVX-512 / AMX flags of the machine that drew it, a command of the CLI that regenerates it, and
the page links its provenance file (book/data/NAME.provenance.json) beside its CSV."""

from __future__ import annotations

import json
import re
import shlex

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from fb_core import booktools  # noqa: E402
from fb_core.booktools import build, origins, records  # noqa: E402

LONG_1 = {
    "bundle": "long-1.tar.gz",
    "profile": "long",
    "slice": "long-1",
    "bundle_version": 1,
    "code": {"commit": "060c6ff97667" + "0" * 28, "dirty": False},
    "created": "2026-12-22T10:00:00Z",
    "devices": ["cpu"],
    "exported_on": {"machine": "x86_64", "python": "3.11.7"},
    "regenerate": "python cli.py sweep --profile long --slice long-1 && "
    "python cli.py results export --profile long --slice long-1 FILE",
}


@pytest.fixture
def book(tmp_path, monkeypatch):
    """A data folder and a run store of their own; the kernel's environment as the build sets it
    for the returns page of a reduced book."""
    monkeypatch.setattr(build, "DATA_DIR", tmp_path / "data")
    monkeypatch.setenv("FB_RUNS_DIR", str(tmp_path / "store"))
    monkeypatch.setenv(origins.BOOK_PAGE_ENV, "continuous_returns")
    monkeypatch.setenv(origins.BOOK_PROFILE_ENV, "reduced")
    records.PAGE.update(figures=[], tables=0, summaries=[])
    shown = []
    import IPython.display as d

    monkeypatch.setattr(d, "display", lambda obj, *a, **k: shown.append(obj))
    return tmp_path, shown


def _long_runs(n_bundled: int, n_here: int, store_root) -> list[dict]:
    """Rows of real long-rung runs (today's run ids): the first `n_bundled` imported from
    long-1.tar.gz (a BUNDLE.json in their folder), the next `n_here` trained into the store."""
    from fb_core.experiments.figures import profile_runs
    from fb_core.experiments.slices import slice_of

    reqs = [r for r in profile_runs("long") if slice_of("long", r) == "long-1"][: n_bundled + n_here]
    rows = []
    for i, r in enumerate(reqs):
        d = store_root / r.run_id
        d.mkdir(parents=True)
        if i < n_bundled:
            (d / "BUNDLE.json").write_text(json.dumps(LONG_1))
        c = r.config
        rows.append(
            {
                "run_id": r.run_id,
                "seed": c["seed"],
                "k": c["k"],
                "env": c["env"],
                "obs": c["obs"],
                "gamma": c["gamma"],
                "d": c["d"],
                "steps": c["steps"],
                "episodic_return": 0.1 * i,
            }
        )
    return rows


def _html(shown) -> str:
    return "".join(getattr(o, "data", "") for o in shown if isinstance(getattr(o, "data", None), str))


def test_a_figure_of_long_runs_names_long_not_the_pages_reduced(book):
    tmp, shown = book
    rows = _long_runs(3, 1, tmp / "store")
    # the page passes its notebook parameter, as a page of the default book did before the fix
    booktools.show_figure(plt.subplots()[0], rows, "Return against k.", name="continuous_returns", profile="reduced")
    html = _html(shown)
    rec = json.loads((build.DATA_DIR / "continuous_returns.provenance.json").read_text())
    assert rec["rung"] == "long" and rec["rungs"] == [{"rung": "long", "runs": 4, "slices": ["long-1"]}]
    assert rec["runs"] == 4 and rec["trained_in_this_store"] == 1
    assert "Profile <code>long</code>" in html and "Profile <code>reduced</code>" not in html
    summary = re.search(r"<summary><b>Provenance</b>: (.*?)</summary>", html).group(1)
    assert summary.startswith("the long rung") and "data-rungs='long'" in html
    cmd = rec["regenerate"]["figure"]
    told = html[: html.index("<li><b>regenerate</b>")].replace(
        f"<code>{cmd}</code>", ""
    )  # the command names the book's
    assert "reduced" not in told, "the provenance names a rung other than the figure's"
    # the bundle and its commit, the run trained into the store and how to retrain it
    (b,) = rec["bundles"]
    assert b["bundle"] == "long-1.tar.gz" and b["commit"].startswith("060c6ff97667") and b["runs"] == 3
    assert "<code>long-1.tar.gz</code>: 3 of these runs" in html and "<code>060c6ff97667</code>" in html
    assert "python cli.py sweep --profile long --slice long-1" in rec["regenerate"]["runs"]
    # the page's footer: built with the reduced profile, the figure drawn from the long rung
    booktools.provenance("continuous_returns", "reduced", rows)
    footer = next(o.data for o in shown if "fb-provenance" in getattr(o, "data", ""))
    assert "<b>built with</b>: <code>--profile reduced</code>" in footer
    assert "<b>long</b>: <a class='fb-prov'" in footer and "long-1.tar.gz" in footer
    (page,) = booktools.page_records(["continuous_returns"])
    assert page["profile"] == "reduced" and page["rungs"] == ["long"]
    assert page["figures"][0]["provenance"] == "continuous_returns.provenance.json"
    assert (build.DATA_DIR / "continuous_returns.page.provenance.json").is_file()  # beside, not over, the figure's


def test_rows_without_runs_take_the_rungs_they_name_and_computed_figures_say_what_they_compute(book):
    _, shown = book
    forest = [{"rung": r, "claim": 6, "part": "a", "effect": 0.1} for r in ("long", "reduced", "extended")]
    booktools.show_figure(
        plt.subplots()[0], forest, "Claim 6.", name="claims_forest_6", profile="reduced", interval=None, brief=True
    )
    rec = json.loads((build.DATA_DIR / "claims_forest_6.provenance.json").read_text())
    assert [e["rung"] for e in rec["rungs"]] == ["reduced", "extended", "long"]  # the ladder's order
    what = "tabular FB trained on this page against the exact SR of four-rooms (no run of the run store)"
    booktools.show_figure(
        plt.subplots()[0],
        [{"k": 1, "d": 4, "relative": 0.1}],
        "Realisation error.",
        name="fb_exact_sr",
        profile="reduced",
        interval="no interval",
        computed=what,
    )
    rec = json.loads((build.DATA_DIR / "fb_exact_sr.provenance.json").read_text())
    assert rec["rungs"] == [] and rec["rung"] == what and rec["computed"] == what
    booktools.provenance("fb_exact_sr", "reduced", computed=what)
    footer = next(o.data for o in shown if "fb-provenance" in getattr(o, "data", ""))
    assert what in footer and "no training runs" not in footer
    exact = build.BOOK_DIR / "fb_exact_sr.py"  # the page passes what it computes to its figure and its footer
    assert exact.read_text().count("computed=COMPUTED") == 2


def test_cpu_model_and_flags_of_the_drawing_and_the_training_machines(book, tmp_path):
    from fb_core.machine import cpu_info, cpu_text

    fake = tmp_path / "cpuinfo"
    fake.write_text(
        "processor\t: 0\nmodel name\t: Intel(R) Xeon(R) Platinum 8480+\n"
        "flags\t\t: fpu sse2 avx avx2 avx512f avx512bw avx512_bf16 amx_tile amx_bf16\n\n"
        "processor\t: 1\nmodel name\t: Intel(R) Xeon(R) Platinum 8480+\nflags\t\t: fpu\n"
    )
    info = cpu_info(fake)
    assert info["model"] == "Intel(R) Xeon(R) Platinum 8480+"
    assert info["flags"] == ["avx2", "avx512f", "avx512_bf16", "amx_tile", "amx_bf16"]
    assert info["isa"] == "AVX2, AVX-512 (avx512f, avx512_bf16), AMX (amx_tile, amx_bf16)"
    assert cpu_info(tmp_path / "absent")["isa"] == "instruction-set flags not read"
    _, shown = book
    rows = _long_runs(1, 0, tmp_path / "store")
    booktools.show_figure(plt.subplots()[0], rows, "x", name="continuous_returns", profile="long")
    rec = json.loads((build.DATA_DIR / "continuous_returns.provenance.json").read_text())
    here = rec["drawn_on"]["cpu"]
    assert here["model"] and here["flags_read"] and re.search(r"(no )?AVX2, (no )?AVX-512.*, (no )?AMX", here["isa"])
    assert cpu_text(here) in _html(shown)
    # long-1 was exported before manifests recorded the CPU: its measured sweep names it
    t = rec["bundles"][0]["trained_on"]
    assert t["text"] == "2-core AMD EPYC with AVX2 and no AVX-512" and "profiles.py" in t["source"]
    assert '"cpu"' in t["source"] and '"x86_64"' in t["source"]  # what the bundle itself records, said as such
    no_sweep = origins.trained_on({**LONG_1, "bundle": "long-6.tar.gz"})  # borrows long-1's rate: not its CPU
    assert no_sweep["text"] == origins.UNRECORDED


def test_a_new_bundle_records_the_cpu_it_was_exported_on(tmp_path):
    from fb_core.experiments import SYNTHETIC_BACKEND, InlineExecutor, RunStore, sweep
    from fb_core.results.bundle import export_bundle, import_bundle, read_bundle
    from tests.test_bundle import tiny_profile

    src = RunStore(tmp_path / "src", backend=SYNTHETIC_BACKEND)
    prof = tiny_profile()
    sweep(prof, None, src, InlineExecutor(), progress=False, log=lambda m: None)
    path = tmp_path / "tiny.tar.gz"
    export_bundle(prof, src, path)
    cpu = read_bundle(path)[0]["exported_on"]["cpu"]
    assert cpu["model"] and "flags" in cpu and cpu["isa"]
    dst = RunStore(tmp_path / "dst", backend=SYNTHETIC_BACKEND)
    ids = import_bundle(path, dst).imported
    got = origins.run_origins(ids, dst)
    assert {o["rung"] for o in got.values()} == {"tiny"}  # the bundle's profile
    (b,) = origins.bundle_entries(got)
    assert b["trained_on"]["cpu"] == cpu and "manifest" in b["trained_on"]["source"]


def test_the_regenerating_command_is_a_real_cli_command(book):
    import cli
    from fb_core.booktools.build import PROFILE_NAMES, notebook_names

    tmp, shown = book
    booktools.show_figure(
        plt.subplots()[0], _long_runs(2, 1, tmp / "store"), "x", name="continuous_returns_long_so_far", profile="long"
    )
    rec = json.loads((build.DATA_DIR / "continuous_returns_long_so_far.provenance.json").read_text())
    cmd = rec["regenerate"]["figure"]
    assert f"<code>{cmd}</code>" in _html(shown)
    argv = shlex.split(cmd)
    assert argv[:2] == ["python", "cli.py"]
    args = cli.build_parser().parse_args(argv[2:])
    assert args.command == "figures" and args.profile == "reduced" and args.only == ["continuous_returns"]
    assert args.profile in PROFILE_NAMES and set(args.only) <= set(notebook_names())
    for full in rec["regenerate"]["runs"]:  # retraining its runs: each a command of the CLI too
        for part in full.split("&&"):
            argv = shlex.split(part)
            assert argv[:2] == ["python", "cli.py"] and cli.build_parser().parse_args(argv[2:]).command in (
                "sweep",
                "results",
            )
    # outside the build (no page in the kernel's environment): the page whose name starts the figure's
    import os

    os.environ.pop(origins.BOOK_PAGE_ENV)
    assert origins.page_of("continuous_coverage_curves_maze") == "continuous_coverage"
    assert origins.page_of("nothing_like_a_page") is None
    assert origins.figure_command(None, "reduced") == "python cli.py figures --profile reduced"


def test_the_page_links_the_figures_provenance_beside_its_csv(book):
    tmp, shown = book
    booktools.show_figure(
        plt.subplots()[0], _long_runs(1, 0, tmp / "store"), "x", name="continuous_returns", profile="long"
    )
    caption = next(o.data for o in shown if "fb-caption" in getattr(o, "data", ""))
    csv_at = caption.index("href='data/continuous_returns.csv'")
    prov_at = caption.index("href='data/continuous_returns.provenance.json'")
    assert csv_at < prov_at < caption.index("</p>")  # in the caption's data line, after the CSV link
    assert caption.count("href='data/continuous_returns.provenance.json'") == 2  # and in the folded record's line
    assert "class='fb-csv'" not in caption[prov_at - 80 : prov_at]  # not counted as a CSV by the browser check
    linked = json.loads((build.DATA_DIR / "continuous_returns.provenance.json").read_text())
    assert linked["files"][0] == "continuous_returns.csv" and linked["figure"] == "continuous_returns"
    (fig,) = records.PAGE["figures"]
    assert fig["provenance"] == "continuous_returns.provenance.json" and fig["rungs"] == ["long"]
