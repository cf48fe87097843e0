from __future__ import annotations

import contextlib
import csv
import dataclasses
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from uavmilp import InputError, read_instance, uniform_instance, write_instance
from uavmilp.cli import main
from uavmilp.provenance import _git_state, code_state, source_hash
from uavmilp.result import BoundSource, Result, Status, Termination
from uavmilp.sweep import (
    COLUMNS,
    _exclusive,
    _line,
    _Pool,
    instance_hash,
    load_config,
    results_path,
    run_sweep,
    run_task,
)
from uavmilp.sweep import rows as sweep_rows

ROOT = Path(__file__).resolve().parent.parent
LINUX = sys.platform.startswith("linux")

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
# random: 2 sizes x 2 seeds; line: one instance (the seed does not change it) -> 5 instances x 3 methods
TASKS = 15


def write(tmp_path: Path, text: str = CONFIG) -> Path:
    p = tmp_path / "sweep.toml"
    p.write_text(text)
    return p


def rows(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return list(csv.DictReader(fh))


def rewrite(path: Path, table: list[dict[str, str]]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(table)


def _default_sigint() -> None:
    # A shell starts background jobs with SIGINT ignored, and a child would inherit that.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def cli(*args: str, **kw) -> subprocess.Popen:
    """``python -m uavmilp.cli`` of this checkout (cwd: the repository root), SIGINT as on a terminal."""
    return subprocess.Popen([sys.executable, "-m", "uavmilp.cli", *args], cwd=ROOT, preexec_fn=_default_sigint, **kw)


def cli_python(code: str, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, **kw)


# -- runs, resume, workers ---------------------------------------------------------


def test_runs_every_task_once_and_resumes(tmp_path):
    sweep = load_config(write(tmp_path))
    assert len(sweep.tasks) == TASKS
    assert run_sweep(sweep, progress=False) == TASKS
    first = rows(sweep.output)
    assert len(first) == TASKS and len({r["run_id"] for r in first}) == TASKS
    assert all(r["verified"] == "True" for r in first)
    assert list(first[0]) == list(COLUMNS)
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
    assert len(again) == TASKS and len({r["run_id"] for r in again}) == TASKS
    (torn,) = tmp_path.glob("out.csv.torn-*")  # set aside, not dropped
    assert torn.read_text() == lines[-1][:10]


def test_header_cut_short_is_written_again(tmp_path):
    sweep = load_config(write(tmp_path))
    sweep.output.write_text("run_id,sweep,inst")  # killed while writing the header
    assert run_sweep(sweep, progress=False) == TASKS
    assert len(rows(sweep.output)) == TASKS


def test_one_or_two_workers_same_numbers(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    s1, s2 = load_config(write(a)), load_config(write(b))
    run_sweep(s1, workers=1, progress=False)
    run_sweep(s2, workers=2, progress=False)
    key = lambda r: (r["run_id"], r["uavs"], r["bound"], r["status"], r["verified"], r["code_state"])  # noqa: E731
    assert sorted(map(key, rows(s1.output))) == sorted(map(key, rows(s2.output)))


def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    sweep = load_config(write(tmp_path))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cl:
        assert run_sweep(sweep, dask_scheduler=cl.scheduler_address, progress=False) == TASKS
    assert len(rows(sweep.output)) == TASKS
    assert {r["code_state"] for r in rows(sweep.output)} == {code_state()}


SLOW = CONFIG.replace('methods = ["sm", "cle", "spares"]', 'methods = ["cycles-opt", "milp", "spares"]').replace(
    "seeds = [0, 1]", "seeds = [0, 1, 2, 3]"
)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_interrupt_loses_no_finished_run(tmp_path, sig):
    cfg = write(tmp_path, SLOW)
    out = tmp_path / "out.csv"
    proc = cli("sweep", str(cfg), "--no-progress", stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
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


# Many quick runs: the sweep is still busy when it is killed after its first rows.
MANY = f"""
name = "many"
output = "out.csv"
methods = ["sm", "cle"]
seeds = [{", ".join(map(str, range(100)))}]

[[instances]]
family = "random"
n = [2, 3]
horizon = 20
battery = 12
"""


def _proc_stat(pid: int) -> list[str] | None:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text.rsplit(")", 1)[1].split()  # [state, ppid, ...]


def _pool_workers(parent: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        st = _proc_stat(int(d.name)) if d.name.isdigit() else None
        if st and int(st[1]) == parent:
            try:
                if b"spawn_main" in (d / "cmdline").read_bytes():
                    out.append(int(d.name))
            except OSError:
                pass
    return out


def _alive(pid: int) -> bool:
    st = _proc_stat(pid)
    return st is not None and st[0] != "Z"  # a zombie is dead, only not yet reaped


def _reap(proc: subprocess.Popen, workers: list[int]) -> None:
    """After a failed check: end what this test started, by pid."""
    if proc.poll() is None:
        proc.kill()
        proc.wait(timeout=30)
    for pid in workers:
        if _alive(pid):
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)


@pytest.mark.skipif(not LINUX, reason="finds the workers in /proc")
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_killed_pooled_sweep_leaves_no_worker_and_no_lock(tmp_path, sig):
    cfg = write(tmp_path, MANY)
    out = tmp_path / "out.csv"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    proc = cli("sweep", str(cfg), "--workers", "2", "--no-progress", **quiet)
    workers: list[int] = []
    try:
        deadline = time.time() + 120
        while time.time() < deadline and proc.poll() is None:
            workers = _pool_workers(proc.pid)
            if len(workers) == 2 and out.exists() and out.read_bytes().count(b"\n") >= 3:
                break
            time.sleep(0.02)
        assert proc.poll() is None and len(workers) == 2, "the sweep should still be running with two workers"
        os.kill(proc.pid, sig)
        code = proc.wait(timeout=60)
        assert code == (130 if sig == signal.SIGINT else -signal.SIGKILL)
        # At once, with the workers perhaps still dying: the lock went with the parent.
        sweep = load_config(cfg)
        made = run_sweep(sweep, workers=2, progress=False)
        final = rows(out)
        assert len(final) == len(sweep.tasks) == len({r["run_id"] for r in final})
        assert 0 < made < len(sweep.tasks)
        deadline = time.time() + 30
        while time.time() < deadline and any(map(_alive, workers)):
            time.sleep(0.05)
        assert not any(map(_alive, workers)), "pool workers outlived their parent"
    finally:
        _reap(proc, workers)


WATCHED = """
import os, subprocess, sys, time
child = subprocess.Popen([sys.executable, "-c", '''
import os, sys, time
sys.platform = "elsewhere"  # no prctl: the portable watcher thread
from uavmilp.sweep import _worker_init
_worker_init(os.getppid())
print("armed", flush=True)
time.sleep(120)
'''], stdout=sys.stdout)
print(child.pid, flush=True)
time.sleep(120)
"""


@pytest.mark.skipif(not LINUX, reason="finds the worker in /proc")
def test_without_prctl_a_worker_still_dies_with_its_parent():
    parent = cli_python(WATCHED, stdout=subprocess.PIPE, text=True)
    worker = int(parent.stdout.readline())
    try:
        assert parent.stdout.readline().strip() == "armed"
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(timeout=30)
        deadline = time.time() + 30
        while time.time() < deadline and _alive(worker):
            time.sleep(0.05)
        assert not _alive(worker)
    finally:
        _reap(parent, [worker])


def _open_files() -> list[str]:
    out = []
    for fd in os.listdir("/proc/self/fd"):
        with contextlib.suppress(OSError):  # the fd of the listing itself is gone
            out.append(os.readlink(f"/proc/self/fd/{fd}"))
    return out


def _open_files_of_worker(_: object) -> list[str]:
    return _open_files()


@pytest.mark.skipif(not LINUX, reason="lists open files in /proc")
def test_pool_workers_do_not_hold_the_lock(tmp_path):
    real = tmp_path / "out.csv"
    with _exclusive(real):
        assert str(real) + ".lock" in _open_files()  # the check below can see a lock
        pool = _Pool(1, _open_files_of_worker)
        try:
            pool.submit("k", None)
            key, kind, seen, _ = pool.next_done()
        finally:
            pool.close()
    assert (key, kind) == ("k", "done"), seen
    assert seen and str(real) + ".lock" not in seen


def test_a_worker_ends_at_once_though_a_solver_thread_is_winding_down():
    """The worker exits without waiting for (or tearing down under) a thread an earlier run left
    running: through exit_process, with status 0, not killed when the pool gives up on it."""
    from tests.sweep_helpers import leave_a_solver_thread

    pool = _Pool(1, leave_a_solver_thread)
    try:
        pool.submit("k", None)
        key, kind, value, _ = pool.next_done()
        worker = pool._idle[0].proc
    finally:
        t0 = time.perf_counter()
        pool.close()
    assert (key, kind, value) == ("k", "done", "answered")
    assert worker.exitcode == 0 and time.perf_counter() - t0 < 5.0


@pytest.mark.skipif(not LINUX, reason="finds the workers in /proc")
def test_stopping_the_pool_kills_a_busy_worker():
    pool = _Pool(1, time.sleep)
    pool.submit("long", 300)  # a long MILP, say
    workers: list[int] = []
    deadline = time.time() + 120
    while time.time() < deadline and len(workers) != 1:
        time.sleep(0.02)
        workers = _pool_workers(os.getpid())
    assert workers == pool.pids()
    pool.stop()
    deadline = time.time() + 30
    while time.time() < deadline and _alive(workers[0]):
        time.sleep(0.05)
    assert not _alive(workers[0])


def test_lock_and_rows_follow_symlinks(tmp_path):
    (tmp_path / "real").mkdir()
    real = tmp_path / "real" / "results.csv"
    (tmp_path / "out.csv").symlink_to(real)  # dangling until the first row
    sweep = load_config(write(tmp_path))
    assert results_path(sweep.output) == real.resolve()
    with _exclusive(real.resolve()), pytest.raises(InputError) as err:
        run_sweep(sweep, progress=False)  # the lock is beside the real file, not the link
    assert err.value.field == "output" and "another sweep" in str(err.value)
    assert f"pid {os.getpid()}" in str(err.value)
    assert run_sweep(sweep, progress=False) == TASKS
    assert (tmp_path / "out.csv").is_symlink() and len(rows(real)) == TASKS
    assert (tmp_path / "real" / "results.csv.lock").exists() and not (tmp_path / "out.csv.lock").exists()


# -- run identity ---------------------------------------------------------------------

FILES = """
name = "files"
output = "out.csv"
methods = ["sm", "cle"]

[[instances]]
file = {files}
"""


def test_identity_is_the_instance_content_not_the_file(tmp_path):
    inst = uniform_instance(2, 12, 6, 1, 1, 1, name="two")
    write_instance(tmp_path / "a.json", inst)
    (tmp_path / "sub").mkdir()
    write_instance(tmp_path / "sub" / "copy.json", inst)
    cfg = write(tmp_path, FILES.format(files='["a.json", "a.json", "sub/../a.json", "sub/copy.json"]'))
    sweep = load_config(cfg)
    assert len(sweep.tasks) == 2  # one instance, two methods
    assert run_sweep(sweep, progress=False) == 2
    assert len(rows(sweep.output)) == 2
    # The same content under a new file name is the same run.
    shutil.move(tmp_path / "a.json", tmp_path / "renamed.json")
    assert run_sweep(load_config(write(tmp_path, FILES.format(files='["renamed.json"]'))), progress=False) == 0
    # A changed instance under the same name (file and instance name) runs again.
    write_instance(tmp_path / "renamed.json", inst.with_changes(battery=7))
    changed = load_config(write(tmp_path, FILES.format(files='["renamed.json"]')))
    assert {t.instance_hash for t in changed.tasks} != {t.instance_hash for t in sweep.tasks}
    assert run_sweep(changed, progress=False) == 2
    table = rows(changed.output)
    assert len(table) == 4 and {r["instance"] for r in table} == {"two"}
    assert len({r["instance_hash"] for r in table}) == 2


def test_instance_hash_is_canonical(paper_path):
    a = uniform_instance(3, 10, 8, 1, 2, 1, name="x")
    b = a.with_changes(cover_energy=list(a.cover), move_energy=a.move.tolist())
    assert instance_hash(a) == instance_hash(b)
    assert instance_hash(a) != instance_hash(a.with_changes(charge_slots=2))
    phys = read_instance(paper_path)
    assert instance_hash(dataclasses.replace(phys, duration_min=480)) == instance_hash(
        dataclasses.replace(phys, duration_min=480.0)
    )
    assert instance_hash(phys) != instance_hash(dataclasses.replace(phys, battery_wh=phys.battery_wh + 1))


def test_milp_options_are_part_of_the_milp_runs_only(tmp_path):
    a = load_config(write(tmp_path, CONFIG.replace('"spares"]', '"milp"]') + "\n[milp]\ntime_limit_s = 10\n"))
    b = load_config(write(tmp_path, CONFIG.replace('"spares"]', '"milp"]') + "\n[milp]\ntime_limit_s = 20.0\n"))
    c = load_config(write(tmp_path, CONFIG.replace('"spares"]', '"milp"]') + "\n[milp]\ntime_limit_s = 10.0\n"))
    ids = lambda s, m: {t.run_id for t in s.tasks if t.method == m}  # noqa: E731
    assert ids(a, "sm") == ids(b, "sm") and ids(a, "milp") != ids(b, "milp")
    assert ids(a, "milp") == ids(c, "milp")  # 10 and 10.0 are one time limit
    assert next(t for t in a.tasks if t.method == "milp").params == {"time_limit_s": 10.0}


# -- code state -------------------------------------------------------------------------

STATE = re.compile(r"^\d+\.\d+\.\d+\+(g[0-9a-f]{12}(-dirty-[0-9a-f]{12})?|src-[0-9a-f]{12})$")


def test_rows_record_the_code_state(tmp_path):
    sweep = load_config(write(tmp_path))
    run_sweep(sweep, progress=False)
    assert STATE.match(code_state())
    assert {(r["code_state"], r["version"]) for r in rows(sweep.output)} == {(code_state(), code_state().split("+")[0])}


def test_resume_reuses_rows_of_this_code_state_only_and_retries_errors(tmp_path):
    sweep = load_config(write(tmp_path))
    run_sweep(sweep, progress=False)
    table = rows(sweep.output)
    for r in table[:3]:
        r["code_state"] = "0.0.1+g0123456789ab"
    for r in table[3:5]:
        r["status"] = "error"
    rewrite(sweep.output, table)
    assert run_sweep(sweep, progress=False) == 5
    after = rows(sweep.output)
    assert len(after) == TASKS + 5 and after[:TASKS] == table  # appended, nothing rewritten
    assert {r["run_id"] for r in after[TASKS:]} == {r["run_id"] for r in table[:5]}
    assert run_sweep(sweep, progress=False) == 0
    # The latest row of a run decides: an older row of this code state does not count.
    after.append(dict(after[0], code_state="0.0.1+g0123456789ab"))
    rewrite(sweep.output, after)
    assert run_sweep(sweep, progress=False) == 1


def test_fresh_moves_the_old_results_aside(tmp_path):
    sweep = load_config(write(tmp_path))
    run_sweep(sweep, progress=False)
    old = sweep.output.read_bytes()
    assert run_sweep(sweep, progress=False, fresh=True) == TASKS
    aside = list(tmp_path.glob("out.csv.old-*"))
    assert len(aside) == 1 and aside[0].read_bytes() == old
    assert len(rows(sweep.output)) == TASKS
    assert run_sweep(sweep, progress=False, fresh=True) == TASKS
    assert len(list(tmp_path.glob("out.csv.old-*"))) == 2  # never overwritten


def test_file_with_other_columns_is_refused_untouched(tmp_path):
    sweep = load_config(write(tmp_path))
    # A results file with the columns before 0.2: old names, no code state.
    before = {"uavs": "fleet", "time_s": "seconds", "additional_uavs": "additional", "subareas": "N"}
    frame = pd.read_csv(ROOT / "benchmarks" / "paper" / "results" / "fig3.csv")
    old = frame.rename(columns=before).drop(columns=["code_state"]).to_csv(index=False).encode()
    sweep.output.write_bytes(old[:-5])  # a partial last line, too: it must not be cut
    with pytest.raises(InputError) as err:
        run_sweep(sweep, progress=False)
    assert err.value.field == "output" and "fresh" in str(err.value)
    assert sweep.output.read_bytes() == old[:-5]
    assert run_sweep(sweep, progress=False, fresh=True) == TASKS


def _git(repo: Path, *args: str) -> str:
    cmd = ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-c", "commit.gpgsign=false", "-C", str(repo), *args]
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.strip()


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_code_state_names_the_commit_that_changed_the_package(tmp_path):
    pkg = tmp_path / "uavmilp"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("X = 1\n")
    _git(tmp_path, "init", "-q")
    _git(tmp_path, "add", ".")
    _git(tmp_path, "commit", "-qm", "code")
    commit = _git(tmp_path, "rev-parse", "HEAD")
    clean = _git_state(pkg)
    assert clean is not None and clean.endswith(f"+g{commit[:12]}")
    # A commit that touches no code (docs, results) keeps the state: those rows stay comparable.
    (tmp_path / "README.md").write_text("docs\n")
    _git(tmp_path, "add", ".")
    _git(tmp_path, "commit", "-qm", "docs")
    assert _git_state(pkg) == clean
    (tmp_path / "NOTES.md").write_text("untracked, not code\n")
    assert _git_state(pkg) == clean
    # Uncommitted code: dirty, with a hash of the change; the same change gives the same state.
    (pkg / "__init__.py").write_text("X = 2\n")
    dirty = _git_state(pkg)
    assert dirty is not None and dirty.startswith(clean + "-dirty-")
    assert _git_state(pkg) == dirty
    (pkg / "__init__.py").write_text("X = 3\n")
    assert _git_state(pkg) not in (clean, dirty)
    (pkg / "__init__.py").write_text("X = 1\n")
    (pkg / "new.py").write_text("Y = 1\n")  # an untracked module is code too
    assert _git_state(pkg).startswith(clean + "-dirty-")
    (pkg / "new.py").unlink()
    assert _git_state(pkg) == clean


def test_source_hash_follows_the_sources(tmp_path):
    (tmp_path / "a.py").write_text("A = 1\n")
    (tmp_path / "__pycache__").mkdir()
    (tmp_path / "__pycache__" / "a.cpython-311.pyc").write_bytes(b"junk")
    h = source_hash(tmp_path)
    assert _git_state(tmp_path) is None  # no checkout here: the installed-package form is used
    (tmp_path / "__pycache__" / "a.cpython-311.pyc").write_bytes(b"other junk")
    assert source_hash(tmp_path) == h
    (tmp_path / "a.py").write_text("A = 2\n")
    assert source_hash(tmp_path) != h


# -- rows ---------------------------------------------------------------------------------


def test_bound_and_gap_are_the_results(tmp_path, monkeypatch):
    """The row takes the bound, its source, the gap and `certified` from the Result, as they are."""
    sweep = load_config(write(tmp_path))
    task = next(t for t in sweep.tasks if t.method == "sm")
    row = run_task(task)
    assert row["bound_source"] == "combinatorial" and isinstance(row["bound"], int)
    cheap = row["bound"]

    def fake(uavs, bound, source):
        res = Result(
            task.instance.name, "milp", Status.FEASIBLE, Termination.TIME_LIMIT, uavs,
            task.instance.subareas, bound, BoundSource(source), 0.1, True,
        )  # fmt: skip
        return lambda *a: res

    monkeypatch.setattr(sweep_rows, "_run_method", fake(cheap + 5, cheap + 5, "lp"))
    row = run_task(task)
    assert (row["bound"], row["bound_source"], row["certified"], row["gap_abs"], row["gap_pct"]) == (
        cheap + 5, "lp", True, 0, 0.0,
    )  # fmt: skip
    monkeypatch.setattr(sweep_rows, "_run_method", fake(cheap + 4, cheap - 1, "descent"))  # no recomputed bound
    row = run_task(task)
    assert (row["bound"], row["bound_source"], row["certified"], row["gap_abs"]) == (cheap - 1, "descent", False, 5)
    assert row["gap_pct"] == round(100 * 5 / (cheap + 4), 3) and row["termination"] == "time_limit"


def test_an_error_is_a_row_on_one_line(tmp_path, monkeypatch):
    sweep = load_config(write(tmp_path))

    def boom(*args):
        raise RuntimeError("first\nsecond")

    monkeypatch.setattr(sweep_rows, "_run_method", boom)
    row = run_task(sweep.tasks[0])
    assert row["status"] == "error" and row["verified"] is False
    assert _line(row).count("\n") == 1 and "RuntimeError: first / second" in _line(row)


# -- config checks ----------------------------------------------------------------------------

MILP = CONFIG + "\n[milp]\n"


@pytest.mark.parametrize(
    ("text", "key"),
    [
        (CONFIG.replace("methods", "methodz"), "methodz"),
        (CONFIG.replace('"spares"', '"magic"'), "methods"),
        (CONFIG.replace("battery = 12", "batery = 12"), "instances[0].batery"),
        (CONFIG.replace('family = "line"', 'family = "circle"'), "instances[1].family"),
        (CONFIG.replace('name = "tiny"\n', ""), "name"),
        (CONFIG.replace('name = "tiny"', "name = 3"), "name"),
        (MILP + "timelimit = 3\n", "milp.timelimit"),
        ("name = [", "config"),
        (CONFIG.replace("n = [2, 3]", 'n = ["two", 3]'), "instances[0].n"),
        (CONFIG.replace("n = [2, 3]", "n = []"), "instances[0].n"),
        (CONFIG.replace("n = 2\n", "n = 2.5\n"), "instances[1].n"),  # a float where an integer is expected
        (CONFIG.replace("horizon = 16", "horizon = true"), "instances[1].horizon"),
        (CONFIG.replace("battery = 12", "battery = true"), "instances[0].battery"),  # a bool for a number
        (CONFIG.replace("battery = 12", 'battery = "x"'), "instances[0].battery"),
        (CONFIG.replace("battery = 12", "battery = nan"), "instances[0].battery"),
        (CONFIG.replace("battery = 12", "battery = -1"), "instances[0].battery"),
        (CONFIG.replace('family = "line"\nn = 2', 'family = "grid"\nrows = "three"'), "instances[1].rows"),
        (CONFIG.replace('family = "line"\nn = 2', 'family = "line"\nside = 2'), "instances[1].side"),
        (CONFIG.replace('family = "line"\nn = 2', 'family = "table2"\nsize = 2\nrows = 2'), "instances[1].size"),
        (CONFIG.replace('family = "line"', 'family = ["line"]'), "instances[1].family"),
        (CONFIG.replace("seeds = [0, 1]", "seeds = [0, true]"), "seeds[1]"),
        (CONFIG.replace("seeds = [0, 1]", "seeds = [0.5]"), "seeds[0]"),
        (MILP + 'threads = "x"\n', "milp.threads"),
        (MILP + "threads = 2.0\n", "milp.threads"),
        (MILP + "time_limit_s = -5\n", "milp.time_limit_s"),
        (MILP + "time_limit_s = nan\n", "milp.time_limit_s"),
        (MILP + "time_limit_s = true\n", "milp.time_limit_s"),
        (MILP + 'formulation = "magic"\n', "milp.formulation"),
        (MILP + "gap = inf\n", "milp.gap"),
        (CONFIG + '\n[[instances]]\nfile = "missing.json"\n', "instances[2].file"),
        (CONFIG + '\n[[instances]]\nfile = "sweep.toml"\n', "instances[2].file"),
        (CONFIG + "\n[[instances]]\nfile = 3\n", "instances[2].file"),
    ],
)
def test_config_errors_name_the_key_before_any_run(tmp_path, text, key):
    with pytest.raises(InputError) as err:
        load_config(write(tmp_path, text))
    assert err.value.field == key
    assert main(["sweep", str(tmp_path / "sweep.toml")]) == 2
    assert not (tmp_path / "out.csv").exists()


def test_duration_min_only_for_physical_files(tmp_path, paper_path):
    write_instance(tmp_path / "s.json", uniform_instance(2, 12, 6, 1, 1, 1))
    with pytest.raises(InputError) as err:
        load_config(write(tmp_path, FILES.format(files='"s.json"') + "duration_min = 60\n"))
    assert err.value.field == "instances[0].duration_min"
    sweep = load_config(write(tmp_path, FILES.format(files=f'"{paper_path}"') + "duration_min = 60\n"))
    assert {t.instance.duration_min for t in sweep.tasks} == {60.0}


# -- progress ----------------------------------------------------------------------------------


def test_progress_without_a_terminal_is_one_line_once(tmp_path, capsys):
    cfg = write(tmp_path)
    assert main(["sweep", str(cfg)]) == 0
    err = capsys.readouterr().err
    assert "\r" not in err and err.count("\n") == 1 and f"{TASKS}/{TASKS}" in err and err.startswith("tiny: 100%")
    assert main(["sweep", str(cfg)]) == 0  # nothing to do: no bar
    assert capsys.readouterr().err == ""


def test_progress_in_a_real_pipe_and_on_a_terminal(tmp_path):
    cfg = write(tmp_path)
    piped = cli("sweep", str(cfg), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out, err = piped.communicate(timeout=120)
    assert piped.returncode == 0 and "15 runs made" in out
    assert err.count("\n") == 1 and "\r" not in err and f"{TASKS}/{TASKS}" in err
    if not hasattr(os, "openpty"):
        return
    (tmp_path / "out.csv").unlink()
    master, slave = os.openpty()
    import fcntl
    import struct
    import termios

    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # a new pty is 0 x 0
    tty = cli("sweep", str(cfg), stdout=subprocess.DEVNULL, stderr=slave, stdin=subprocess.DEVNULL)
    os.close(slave)
    chunks = []
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO: the other side closed
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(master)
    assert tty.wait(timeout=120) == 0
    text = b"".join(chunks).decode()
    assert text.count("\n") == 1 and text.rstrip().endswith("]") and f"{TASKS}/{TASKS}" in text


def test_a_physical_spec_that_does_not_discretize_is_a_config_error(tmp_path):
    text = 'name = "p"\noutput = "out.csv"\nmethods = ["sm"]\n\n[[instances]]\nfamily = "table2"\nsize = 2\n'
    with pytest.raises(InputError) as err:
        load_config(write(tmp_path, text + "slot_min = 0.01\n"))
    assert err.value.field == "instances[0].slot_min" and "every move must fit in one slot" in str(err.value)
    assert str(err.value).count("(got") == 1  # the key's own error, not wrapped twice
    assert main(["sweep", str(tmp_path / "sweep.toml")]) == 2 and not (tmp_path / "out.csv").exists()
