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
