import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
os.environ.setdefault("FB_PROGRESS", "0")
import fb_core  # noqa: E402,F401 (pins ATen's CPU kernels for plan-independent numbers before any test runs torch)

if os.environ.get("PYTEST_XDIST_WORKER"):
    # one torch thread per test worker: the workers already fill the cores, and two threads each
    # on a loaded 2-core machine make small ops many times slower (tests that vary the threads set them)
    import torch

    torch.set_num_threads(1)


def pytest_collection_modifyitems(config, items):
    """The longest work first, so that `make test`'s workers (pytest-xdist, --dist loadgroup)
    start it at once and the rest fills the other cores beside it: the book's module (its
    notebook tests, one xdist group: it trains the reduced profile, executes every notebook and
    builds the book), then the tests marked slow, then the others in their usual order."""
    def rank(item):
        return 0 if item.get_closest_marker("notebook") else 1 if item.get_closest_marker("slow") else 2

    items[:] = sorted(items, key=rank)  # stable: each module's own order is kept


@pytest.fixture
def root() -> Path:
    return ROOT


@pytest.fixture
def torch_one_thread():
    """One torch thread for the test: on a loaded 2-core machine, 2 threads make tiny ops
    10-30x slower."""
    import torch

    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)
