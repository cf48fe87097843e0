"""The run clock and progress lines."""

from __future__ import annotations

import io
import time

import pytest

from uavmilp.progress import Clock, OutOfTime, Progress


def test_clock_budget():
    assert Clock().left() == float("inf")
    c = Clock(1e-9)
    time.sleep(0.001)
    assert c.expired() and c.left() == 0.0
    with pytest.raises(OutOfTime):
        c.check()


def test_phase_lines_and_heartbeat(monkeypatch):
    out = io.StringIO()
    p = Progress(out, Clock())
    monkeypatch.setattr(Progress, "heartbeat_s", 0.05)
    with p.phase("network"):
        time.sleep(0.7)  # the heartbeat thread checks twice a second
    lines = out.getvalue().splitlines()
    assert lines[0].endswith("network: started") and lines[-1].split("network: ")[1].startswith("done in")
    assert any("still running" in line for line in lines)


def test_silent_progress_prints_nothing():
    p = Progress(None, Clock())
    with p.phase("x"):
        p.say("y")


def test_a_cancelled_clock_is_spent_for_itself_and_its_children_not_for_its_parent():
    parent = Clock(100.0)
    child = parent.limited(None)
    grandchild = child.sub(0.5)
    child.cancel()
    assert child.cancelled and grandchild.cancelled and not parent.cancelled
    assert child.left() == 0.0 and grandchild.expired() and child.overrun() == float("inf")
    assert not child.interrupted and not parent.interrupted  # a withdrawn budget, not a Ctrl-C
    assert parent.left() > 99.0 and not parent.expired()


@pytest.mark.parametrize("leave_thread", [True, False])
def test_exit_process_ends_with_its_code_and_waits_for_no_solver_thread(leave_thread):
    """With a solver thread still winding down (here a thread of that name, not a daemon, asleep
    for two minutes) the process ends at once with the code; with none it exits as usual, its
    exit handlers run."""
    import subprocess
    import sys
    import time

    code = (
        "import atexit, threading, time\n"
        "from uavmilp.progress import HIGHS_THREAD, exit_process\n"
        "atexit.register(lambda: print('exit handlers ran', flush=True))\n"
        f"if {leave_thread}:\n"
        "    threading.Thread(target=time.sleep, args=(120.0,), name=HIGHS_THREAD).start()\n"
        "print('answered', flush=True)\n"
        "exit_process(3)\n"
    )
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 3 and "answered" in proc.stdout and time.perf_counter() - t0 < 30
    assert ("exit handlers ran" in proc.stdout) is not leave_thread
