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
    notebook tests, one xdist group: it retrains the reduced bundle's covering sample, executes every notebook and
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


REDUCED_BUNDLE = ROOT / "results" / "reduced.tar.gz"


class ReducedBundleCheck:
    """The covering sample of results/reduced.tar.gz retrained and compared bit for bit
    (fb_core.results.verify, as `python cli.py results verify results/reduced.tar.gz`), in a
    background thread whose populations train in worker processes: the book's module executes
    its notebooks meanwhile on the other core. `report` waits for it."""

    def __init__(self, scratch: Path):
        import threading

        from fb_core.results import verify as V

        self.path = REDUCED_BUNDLE
        self.manifest, self.runs, _ = V.bundle_runs(self.path)
        self.chosen, self.sample = V.select_runs(self.runs)
        self.lines: list[str] = []  # one outcome line per run
        self.progress: list[str] = []  # the populations' progress (printed by a test that reads the report)
        self._report, self._error = None, None
        self._thread = threading.Thread(target=self._run, args=(scratch,), name="verify-reduced", daemon=True)
        self._thread.start()

    def _run(self, scratch: Path) -> None:
        from fb_core.results import verify as V

        try:
            self._report = V.verify_runs(
                self.path,
                self.chosen,
                bundle_size=len(self.runs),
                scratch=scratch,
                workers=max(1, min(2, os.cpu_count() or 1)),
                log=self.lines.append,
                progress=self.progress.append,
            )
        except BaseException as exc:  # noqa: BLE001 (raised where the report is read)
            self._error = exc

    @property
    def report(self):
        self._thread.join()
        if self._error is not None:
            raise self._error
        return self._report


@pytest.fixture(scope="session")
def reduced_bundle_check(tmp_path_factory):
    """Issue 42: the committed results/reduced.tar.gz reproduced, once per session. Its default
    covering sample (every k, env, observation type, precision and kind of recorded file, the
    weights included, at the least recorded cost, fb_core/results/verify.py: 4 runs, every one
    trained below 8 environments a population) is retrained into a scratch store, two
    populations side by side, and compared with the bundle bit for bit. The book's module
    imports the bundle instead of training it and executes its notebooks meanwhile
    (tests/test_notebooks.py); it and tests/test_results_verify.py read the same report, so no
    run is trained twice."""
    check = ReducedBundleCheck(tmp_path_factory.mktemp("verify-reduced"))
    yield check
    check._thread.join()  # never leave its workers behind
