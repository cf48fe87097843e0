from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uavmilp import InputError
from uavmilp.cli import main
from uavmilp.sweep import COLUMNS, load_config, run_sweep

CONFIG = """
name = "tiny"
output = "out.csv"
methods = ["sm", "cle", "spares"]
seeds = [0, 1]

[[instances]]
family = "random"
n = [2, 3]
horizon = 20
battery = 12

[[instances]]
family = "line"
n = 2
horizon = 16
"""


def write(tmp_path: Path, text: str = CONFIG) -> Path:
    p = tmp_path / "sweep.toml"
    p.write_text(text)
    return p


def rows(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def test_runs_every_task_once_and_resumes(tmp_path):
    sweep = load_config(write(tmp_path))
    assert len(sweep.tasks) == 3 * 2 * 3  # 3 instances x 2 seeds x 3 methods
    assert run_sweep(sweep, progress=False) == 18
    first = rows(sweep.output)
    assert len(first) == 18 and len({r["run_id"] for r in first}) == 18
    assert all(r["verified"] == "True" for r in first)
    assert run_sweep(sweep, progress=False) == 0  # everything is done
    assert rows(sweep.output) == first


def test_partial_last_line_is_cut_and_redone(tmp_path):
    sweep = load_config(write(tmp_path))
    run_sweep(sweep, progress=False)
    text = sweep.output.read_text()
    lines = text.splitlines(keepends=True)
    sweep.output.write_text("".join(lines[:-1]) + lines[-1][:10])  # a kill mid-write
    assert run_sweep(sweep, progress=False) == 1
    again = rows(sweep.output)
    assert len(again) == 18 and len({r["run_id"] for r in again}) == 18


def test_one_or_two_workers_same_numbers(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    s1, s2 = load_config(write(a)), load_config(write(b))
    run_sweep(s1, workers=1, progress=False)
    run_sweep(s2, workers=2, progress=False)
    key = lambda r: (r["run_id"], r["fleet"], r["bound"], r["status"], r["verified"])  # noqa: E731
    assert sorted(map(key, rows(s1.output))) == sorted(map(key, rows(s2.output)))


def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    sweep = load_config(write(tmp_path))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl:
        assert run_sweep(sweep, dask_scheduler=cl.scheduler_address, progress=False) == 18
    assert len(rows(sweep.output)) == 18


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_interrupt_loses_no_finished_run(tmp_path, sig):
    slow = CONFIG.replace('methods = ["sm", "cle", "spares"]', 'methods = ["cycles-opt", "milp", "spares"]').replace(
        "seeds = [0, 1]", "seeds = [0, 1, 2, 3]"
    )
    cfg = write(tmp_path, slow)
    out = tmp_path / "out.csv"
    proc = subprocess.Popen(
        [sys.executable, "-m", "uavmilp.cli", "sweep", str(cfg), "--no-progress"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.time() + 60
    while time.time() < deadline and (not out.exists() or out.read_text().count("\n") < 3):
        time.sleep(0.05)
    os.kill(proc.pid, sig)
    proc.wait(timeout=30)
    text = out.read_text()
    done = rows(out) if text.endswith("\n") else None
    sweep = load_config(cfg)
    made = run_sweep(sweep, progress=False)
    final = rows(out)
    assert len(final) == len(sweep.tasks) and len({r["run_id"] for r in final}) == len(final)
    assert all(len(r) == len(COLUMNS) and None not in r.values() for r in final)
    if done is not None:
        assert made == len(sweep.tasks) - len(done)
        assert final[: len(done)] == done


@pytest.mark.parametrize(
    ("text", "key"),
    [
        (CONFIG.replace("methods", "methodz"), "methodz"),
        (CONFIG.replace('"spares"', '"magic"'), "methods"),
        (CONFIG.replace("battery = 12", "batery = 12"), "instances[0].batery"),
        (CONFIG.replace('family = "line"', 'family = "circle"'), "instances[1].family"),
        (CONFIG.replace('name = "tiny"\n', ""), "name"),
        (CONFIG + "\n[milp]\ntimelimit = 3\n", "milp.timelimit"),
        ("name = [", "config"),
    ],
)
def test_config_errors_name_the_key(tmp_path, text, key):
    with pytest.raises(InputError) as err:
        load_config(write(tmp_path, text))
    assert err.value.field == key
    assert main(["sweep", str(tmp_path / "sweep.toml")]) == 2
