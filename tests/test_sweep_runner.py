"""Running a sweep: a worker that dies costs one run; Ctrl-C and SIGTERM stop at once, keeping whole rows."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.sweep_helpers import kill_own_worker_on_cle
from uavmilp.sweep import death, load_config, run_sweep

from .sweep_helpers import SMALL

ROOT = Path(__file__).resolve().parent.parent


# Six MILP runs of about two seconds each (the LP bound does not meet the warm start at once).
SLOW_MILP = """
name = "slow"
output = "out.csv"
methods = ["milp"]
seeds = [0, 1, 2, 3, 4, 5]

[[instances]]
family = "random"
n = 8
horizon = 48
battery = 12
"""


def rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_how_a_worker_died_in_words():
    assert death(-9) == "the worker process died (signal 9, SIGKILL)"
    assert death(3) == "the worker process exited with status 3 before the run ended"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SIGKILL of the worker itself")
def test_a_killed_worker_costs_its_run_only_and_a_resume_retries_it(tmp_path, capsys):
    (tmp_path / "sweep.toml").write_text(SMALL)
    sweep = load_config(tmp_path / "sweep.toml")
    assert run_sweep(sweep, workers=2, progress=False, run=kill_own_worker_on_cle) == 4
    first = rows(sweep.output)
    assert {r["method"]: r["status"] for r in first if r["method"] == "sm"} == {"sm": "feasible"}
    crashed = [r for r in first if r["method"] == "cle"]
    assert len(crashed) == 2 and {r["status"] for r in crashed} == {"error"}
    assert {r["message"] for r in crashed} == {"the worker process died (signal 9, SIGKILL)"}
    assert all(r["verified"] == "False" and r["certified"] == "False" for r in crashed)
    assert capsys.readouterr().err.count("a resume retries it") == 2
    assert run_sweep(sweep, workers=2, progress=False) == 2  # the error rows are made again
    final = rows(sweep.output)
    latest = {r["run_id"]: r for r in final}
    assert len(final) == 6 and len(latest) == 4 and {r["status"] for r in latest.values()} <= {"feasible", "optimal"}


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # a background job starts with SIGINT ignored


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupting_a_pooled_milp_sweep(tmp_path, sig):
    """Ctrl-C (or SIGTERM) on a sweep with two workers: exit 130 at once, whole rows, no leaked semaphore."""
    (tmp_path / "sweep.toml").write_text(SLOW_MILP)
    out = tmp_path / "out.csv"
    cfg = str(tmp_path / "sweep.toml")
    cmd = [sys.executable, "-m", "uavmilp.cli", "sweep", cfg, "--workers", "2", "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint)
    try:
        deadline = time.time() + 240
        while time.time() < deadline and proc.poll() is None and (not out.exists() or out.read_text().count("\n") < 2):
            time.sleep(0.05)
        assert proc.poll() is None, "the sweep should still be running"
        sent = time.monotonic()
        os.kill(proc.pid, sig)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 130 and time.monotonic() - sent < 30
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=30)
    assert "leaked semaphore" not in err and "Traceback" not in err and "interrupted" in err
    text = out.read_text()
    assert text.endswith("\n")
    with out.open(newline="") as fh:
        table = list(csv.reader(fh))
    assert {len(r) for r in table} == {len(table[0])}  # whole rows only
    done = len(table) - 1
    sweep = load_config(tmp_path / "sweep.toml")
    assert 1 <= done < len(sweep.tasks), (err, text)
    assert run_sweep(sweep, progress=False) == len(sweep.tasks) - done
    final = rows(out)
    assert len(final) == len({r["run_id"] for r in final}) == len(sweep.tasks)


def test_parallel_milp_runs_share_the_cores_and_keep_their_identity(tmp_path, monkeypatch):
    """With --workers 2 on 4 cores, a MILP run that names no thread count races 2 HiGHS runs, not 4;
    a thread count the config names stands; the run's identity is the config's."""
    from uavmilp.milp import params as milp_params
    from uavmilp.sweep.runner import _cores_shared

    cfg = tmp_path / "s.toml"
    cfg.write_text(SLOW_MILP.replace("seeds = [0, 1, 2, 3, 4, 5]", "seeds = [0]"))
    task = load_config(cfg).tasks[0]
    monkeypatch.setattr(milp_params, "available_cores", lambda: 4)
    shared = _cores_shared(task, 2)
    assert shared.params["threads"] == 2 and shared.run_id == task.run_id
    assert _cores_shared(task, 8).params["threads"] == 1
    named = type(task)(**{**task.__dict__, "params": {**task.params, "threads": 3}})
    assert _cores_shared(named, 2).params["threads"] == 3
