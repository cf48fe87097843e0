from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture
def data_dir() -> Path:
    return DATA


@pytest.fixture
def paper_path() -> Path:
    return ROOT / "instances" / "paper-4x4.json"


_SOLVER_THREADS = ("uavmilp-sortie", "uavmilp-highs", "uavmilp-scip")


def _wait_for_solver_threads(names: tuple[str, ...], timeout_s: float) -> None:
    """Let solver threads that outlive their run (a sortie racer that lost, an abandoned HiGHS)
    end before the next test starts: they would share its cores and skew its timings."""
    import threading
    import time

    deadline = time.perf_counter() + timeout_s
    for t in threading.enumerate():
        if t.name in names and t.is_alive():
            t.join(max(0.0, deadline - time.perf_counter()))


@pytest.fixture(autouse=True)
def _no_lingering_sortie_racer():
    yield
    _wait_for_solver_threads(("uavmilp-sortie",), 20.0)


def pytest_sessionfinish(session, exitstatus):
    # C++ solver threads still running when the interpreter exits can abort the process.
    _wait_for_solver_threads(_SOLVER_THREADS, 30.0)
