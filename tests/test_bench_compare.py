"""The before / after benchmark's reading (benchmarks/update_before_after.py `compare`): crafted
rounds where the default path is faster, slower and the same, so the rule can go every way."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _module():
    spec = importlib.util.spec_from_file_location("update_before_after", ROOT / "benchmarks" / "update_before_after.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _rows(before_s, slow_before_s, after_s):
    base = {"size": "reduced", "G": 14, "threads": 2, "rounds": len(after_s)}
    rows = [
        {**base, "code": "before", "path": "lean", "seconds": list(before_s)},
        {**base, "code": "before", "path": "v2", "seconds": list(slow_before_s)},
        {**base, "code": "after", "path": "fp32", "seconds": list(after_s)},
        {**base, "code": "after", "path": "bf16", "seconds": list(slow_before_s)},
    ]
    for r in rows:
        r["median_ms_per_update"] = 1e3 * float(np.median(r["seconds"]))
    return rows


@pytest.mark.parametrize("factor, reading", [(0.9, "faster"), (1.1, "slower"), (1.0, "no measurable difference")])
def test_compare_reads_each_way(factor, reading):
    rng = np.random.default_rng(1)
    drift = 0.14 * (1 + 0.05 * rng.standard_normal(30))  # a load that drifts: shared by the round's pair
    noise = lambda: 1 + 0.01 * rng.standard_normal(30)  # noqa: E731
    before = drift * noise()
    after = drift * noise() * factor
    c = _module().compare(_rows(before, before * 1.3, after))
    assert c["before_path"] == "lean"  # the fastest before path, by median
    assert c["reading"] == reading
    assert c["low"] <= c["ratio"] <= c["high"]
    assert c["rounds"] == 30
