"""The display kit and the page records of fb_core.booktools: captions and CSVs generated from the rows a figure
was drawn from, HTML tables, the provenance record."""

import csv
import re

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from fb_core import booktools  # noqa: E402
from fb_core.booktools import build  # noqa: E402


@pytest.fixture
def data_dir(tmp_path, monkeypatch):
    monkeypatch.setattr(build, "DATA_DIR", tmp_path)
    return tmp_path



def _displayed(monkeypatch):
    shown = []
    import IPython.display as d

    monkeypatch.setattr(d, "display", lambda obj, *a, **k: shown.append(obj))
    return shown


def test_caption_and_csv_come_from_the_rows(data_dir, monkeypatch):
    shown = _displayed(monkeypatch)
    rows = [{"run_id": f"r{s}{k}", "seed": s, "k": k, "episodic_return": 0.1 * k + s, "studies": ["k"]}
            for s in (0, 1, 2) for k in (1, 10)]
    fig, ax = plt.subplots()
    booktools.show_figure(fig, rows, "Return against k.", name="unit", profile="reduced")
    caption = next(o.data for o in shown if hasattr(o, "data") and "fb-caption" in o.data)
    assert "6 runs, 3 seeds (0, 1, 2)" in caption and "95 % Student-t interval" in caption
    assert "Profile <code>reduced</code>" in caption
    cols = re.search(r"data-columns='([^']*)'", caption).group(1).split(",")
    with open(data_dir / "unit.csv") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 6 and set(cols) == set(table[0]) == {"run_id", "seed", "k", "episodic_return"}
    assert (data_dir / "unit.png").exists()


def test_one_seed_and_exact_figures_say_there_is_no_interval(data_dir, monkeypatch):
    shown = _displayed(monkeypatch)
    booktools.show_figure(plt.subplots()[0], [{"run_id": "a", "seed": 3, "k": 1}], "x", name="one", profile="full")
    booktools.show_figure(plt.subplots()[0], [{"k": 1, "stable_rank": 2.0}], "y", name="exact", profile="full",
                          interval="exact")
    caps = [o.data for o in shown if hasattr(o, "data") and "fb-caption" in o.data]
    assert "one seed per point: no interval" in caps[0]
    assert "exact computation" in caps[1]


def test_provenance_record(data_dir, monkeypatch):
    _displayed(monkeypatch)
    booktools.provenance("unitpage", "reduced", [{"run_id": "a", "seed": 0, "steps": 5000},
                                                 {"run_id": "b", "seed": 1, "steps": 5000}])
    (rec,) = booktools.page_records(["unitpage"])
    assert rec["profile"] == "reduced" and rec["runs"] == 2 and rec["seeds"] == [0, 1]
    assert rec["steps"] == [5000] and rec["paper_steps"] == 1_000_000
    assert re.fullmatch(r"[0-9a-f]{12}", rec["environment_lock"])
    assert rec["commit"] and rec["executed"].endswith("UTC")


def test_bad_profile_is_a_usage_error(data_dir):
    from fb_core.errors import UsageError

    with pytest.raises(UsageError):
        booktools.provenance("x", "huge")
