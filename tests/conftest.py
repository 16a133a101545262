import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
os.environ.setdefault("FB_PROGRESS", "0")
import fb_core  # noqa: E402,F401 (pins ATen's CPU kernels for plan-independent numbers before any test runs torch)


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
