"""Running a sweep: the local worker pool, a Dask cluster, progress, interrupts.

Only the parent process writes the results file and holds its lock. Local
workers are spawned (they inherit no descriptor) and die with the parent. The
pool knows which run each worker makes, so a worker that dies (killed, out of
memory, a crash in a solver) costs one run: that run gets an ``error`` row
saying how the worker died, a new worker takes its place and the sweep goes
on. Ctrl-C or SIGTERM stops the sweep at once: the workers are killed, every
finished row is kept and the runs in progress get none.
"""

from __future__ import annotations

import contextlib
import dataclasses
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from pathlib import Path
from types import FrameType
from typing import Any

from ..progress import exit_process
from ..provenance import code_state
from .config import Sweep
from .identity import Task
from .rows import columns, error_result, make_row, run_task
from .store import Appender, done_ids, exclusive, make_parent, move_aside, note, read_results_file, results_path

Run = Callable[[Task], dict[str, Any]]

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


# -- worker processes -------------------------------------------------------------


def _worker_init(parent: int) -> None:
    """Make a pool worker die with the sweep that started it, and leave interrupts to the sweep.

    Linux: the kernel sends SIGKILL when the parent dies (prctl PR_SET_PDEATHSIG).
    Elsewhere: a daemon thread watches the parent pid once a second. SIGINT
    and SIGTERM are ignored: a Ctrl-C reaches the whole process group, and the
    parent, which alone decides what is kept, kills the workers.
    """
    armed = False
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)
    if not armed:
        threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="uavmilp-parent-watch").start()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    # A spawned child inherits the start method "spawn", under which every multiprocessing lock
    # made here (Pyomo makes one when imported) is registered with the shared resource tracker;
    # a worker killed on Ctrl-C never unregisters it and the tracker warns of a "leaked
    # semaphore". This worker starts no processes: with "fork", a lock is unlinked when made.
    if "fork" in multiprocessing.get_all_start_methods():
        multiprocessing.set_start_method("fork", force=True)
    code_state()  # the code this worker imported, computed before any run


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(1.0)
    os._exit(1)


def _worker_main(conn: Connection, parent: int, run: Callable[[Any], Any]) -> None:
    """A worker's loop: ``(arg,)`` in, one ``(kind, value)`` out, until ``()`` or the pipe closes.

    It ends through :func:`uavmilp.progress.exit_process`: a HiGHS run that an earlier run of this
    worker abandoned may still be winding down, and a normal exit under it would abort."""
    _worker_init(parent)
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            exit_process(0)
        if not message:
            exit_process(0)
        (arg,) = message
        try:
            out: tuple[str, Any] = ("done", run(arg))
        except KeyboardInterrupt:  # the run was interrupted in the worker alone: no row
            out = ("interrupted", None)
        except Exception as exc:  # run_task never raises; another run function might
            out = ("failed", f"{type(exc).__name__}: {exc}")
        try:
            conn.send(out)
        except OSError:  # the sweep has gone (it was interrupted): nothing to say to anyone
            exit_process(0)


def death(exitcode: int | None) -> str:
    """How a worker process ended, in words (its exit code as `multiprocessing` gives it)."""
    if exitcode is None:
        return "the worker process stopped answering"
    if exitcode < 0:
        try:
            name = f", {signal.Signals(-exitcode).name}"
        except ValueError:
            name = ""
        return f"the worker process died (signal {-exitcode}{name})"
    return f"the worker process exited with status {exitcode} before the run ended"


@dataclass(eq=False)
class _Worker:
    proc: BaseProcess
    conn: Connection
    key: Any = None
    since: float = 0.0


class _Pool:
    """Spawned worker processes, one run each at a time; it knows which run each makes.

    Parameters
    ----------
    workers
        How many processes at most.
    run
        The function a worker calls on each argument; importable by name
        (spawned workers unpickle it by reference).
    """

    def __init__(self, workers: int, run: Callable[[Any], Any]) -> None:
        self._ctx = multiprocessing.get_context("spawn")
        self._size, self._run = workers, run
        self._idle: list[_Worker] = []
        self._busy: list[_Worker] = []
        self._queue: deque[tuple[Any, Any]] = deque()

    def submit(self, key: Any, arg: Any) -> None:
        """Queue ``run(arg)``; `next_done` gives its outcome under ``key``."""
        self._queue.append((key, arg))
        self._dispatch()

    def _dispatch(self) -> None:
        while self._queue and (self._idle or len(self._busy) < self._size):
            w = self._idle.pop() if self._idle else self._start()
            w.key, arg = self._queue.popleft()
            w.since = time.monotonic()
            self._busy.append(w)
            with contextlib.suppress(OSError):  # a worker that died idle: next_done reports it with this run
                w.conn.send((arg,))

    def _start(self) -> _Worker:
        ours, theirs = self._ctx.Pipe()
        proc = self._ctx.Process(target=_worker_main, args=(theirs, os.getpid(), self._run), daemon=True)
        proc.start()
        theirs.close()
        return _Worker(proc, ours)

    def next_done(self) -> tuple[Any, str, Any, float]:
        """Wait for a run to end: ``(key, kind, value, seconds)``.

        ``kind`` is ``done`` (value: what ``run`` returned), ``failed`` (``run``
        raised; value: the error), ``died`` (value: how the worker died; a new
        worker takes its place) or ``interrupted`` (the worker alone was
        interrupted).
        """
        if not self._busy:
            raise LookupError("no run is in progress")
        ready = set(wait([w.conn for w in self._busy] + [w.proc.sentinel for w in self._busy]))
        w = next(w for w in self._busy if w.conn in ready or w.proc.sentinel in ready)
        seconds = time.monotonic() - w.since
        try:
            kind, value = w.conn.recv() if w.conn.poll() else (None, None)
        except (EOFError, OSError):
            kind, value = None, None
        self._busy.remove(w)  # only now: an interrupt before this still finds the worker to kill
        if kind is None or not w.proc.is_alive():
            self._reap(w)
            if kind is None:
                kind, value = "died", death(w.proc.exitcode)
        else:
            self._idle.append(w)
        self._dispatch()
        return w.key, kind, value, seconds

    @staticmethod
    def _reap(w: _Worker) -> None:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            w.proc.kill()
        w.proc.join(10.0)
        w.conn.close()

    def close(self) -> None:
        """Let idle workers end, then stop (every run is done)."""
        for w in self._idle:
            with contextlib.suppress(OSError):
                w.conn.send(())
        for w in self._idle:
            w.proc.join(5.0)
        self.stop()

    def stop(self) -> None:
        """Kill every worker at once (an interrupt must not wait for a long MILP) and reap them."""
        self._queue.clear()
        workers, self._idle, self._busy = self._idle + self._busy, [], []
        for w in workers:  # all the signals first, then the waits: they die together
            with contextlib.suppress(OSError, ValueError, AttributeError):
                w.proc.kill()
        for w in workers:
            self._reap(w)

    def pids(self) -> list[int]:
        """The worker processes' ids."""
        return [w.proc.pid for w in self._idle + self._busy if w.proc.pid is not None]


# -- progress ------------------------------------------------------------------------


class _Progress:
    """One tqdm bar on stderr, closed once.

    On a terminal it is live; elsewhere (a log, CI, a pipe) carriage-return
    redraws would pile up, so the bar is printed once, when it closes.
    """

    def __init__(self, name: str, total: int, initial: int, enabled: bool) -> None:
        from tqdm import tqdm

        stream = sys.stderr
        self._tqdm = tqdm
        self._enabled = enabled and stream is not None
        self._live = self._enabled and bool(getattr(stream, "isatty", lambda: False)())
        self._name, self._total, self._initial, self.n = name, total, initial, initial
        self._start = time.monotonic()
        self._bar = tqdm(total=total, initial=initial, desc=name, unit="run", file=stream, disable=not self._live)
        self._closed = False

    def update(self) -> None:
        self.n += 1
        self._bar.update(1)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self._bar.close()
        if self._enabled and not self._live:
            meter = self._tqdm.format_meter(
                self.n,
                self._total,
                time.monotonic() - self._start,
                prefix=self._name,
                unit="run",
                initial=self._initial,
            )
            print(meter, file=sys.stderr, flush=True)


class _Sink:
    """Where finished rows go: the file, the bar, and a note on a worker of other code."""

    def __init__(self, out: Appender, bar: _Progress, state: str) -> None:
        self.out, self.bar, self.state, self.foreign = out, bar, state, set[str]()

    def write(self, row: dict[str, Any]) -> None:
        self.out.write(row)
        self.bar.update()
        other = row.get("code_state")
        if other != self.state and other not in self.foreign:
            self.foreign.add(str(other))
            note(f"a worker runs code state {other}, this sweep {self.state}; its rows will be made again")


# -- the sweep ----------------------------------------------------------------------


def run_sweep(
    sweep: Sweep,
    workers: int = 1,
    dask_scheduler: str | None = None,
    progress: bool = True,
    fresh: bool = False,
    *,
    run: Run = run_task,
) -> int:
    """Make the runs that are not done yet; one sweep at a time per results file.

    Parameters
    ----------
    sweep
        From `load_config`.
    workers
        Local worker processes (spawned; they die with this process).
    dask_scheduler
        Address of a Dask distributed scheduler; runs go there instead.
    progress
        Show one tqdm bar on stderr (live on a terminal, one line otherwise).
    fresh
        Start over: the old results file is renamed to ``<name>.old-<UTC time>``
        (kept, never truncated) and every run is made again.
    run
        What makes a row of a task (`run_task`); another function must be
        importable by name, as spawned workers unpickle it so.

    Returns
    -------
    int
        The rows written now. A run is done, and not made again, when its
        latest row in the file comes from this code state and is not an error.

    Raises
    ------
    InputError
        When another sweep holds the lock of the (symlink-resolved) results
        file, the file is no results file and ``fresh`` is off, or the file
        system refuses a read or a write (the message says what was kept).
    KeyboardInterrupt
        On Ctrl-C or SIGTERM, after every finished row is written.
    """
    real = results_path(sweep.output)
    make_parent(real)
    with exclusive(real), _sigterm_interrupts():
        if fresh:
            moved = move_aside(real)
            if moved is not None:
                note(f"--fresh: the old results are now {moved}")
        return _run_locked(sweep, real, workers, dask_scheduler, progress, run)


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """SIGTERM stops a sweep as Ctrl-C does (the main thread only can install a handler)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: FrameType | None) -> None:
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def _run_locked(sweep: Sweep, real: Path, workers: int, dask_scheduler: str | None, progress: bool, run: Run) -> int:
    state = code_state()
    stored = read_results_file(real)
    done = done_ids(stored, state)
    todo = [t for t in sweep.tasks if t.run_id not in done]
    if stored is not None:
        _warn_about_columns(real, stored.header, stored.malformed)
    if not todo:
        return 0
    out = Appender(real, None if stored is None else stored.header)
    sink = _Sink(out, _Progress(sweep.name, len(sweep.tasks), len(sweep.tasks) - len(todo), progress), state)
    try:
        if dask_scheduler:
            _run_dask(todo, dask_scheduler, run, sink)
        elif workers > 1 and len(todo) > 1:
            _run_pooled(todo, min(workers, len(todo)), run, sink)
        else:
            for t in todo:
                sink.write(run(t))
    except KeyboardInterrupt:
        note(f"interrupted: the {out.written} rows written now and every earlier row are kept in {real}; run again")
        raise
    finally:
        out.close()
        sink.bar.close()
    return out.written


def _warn_about_columns(real: Path, header: tuple[str, ...], malformed: int) -> None:
    lacking = [c for c in columns() if c not in header]
    if lacking:
        note(f"{real} has no column {', '.join(lacking)}: new rows leave it out (--fresh starts a file with it)")
    if malformed:
        note(f"{real}: {malformed} lines have not one cell per column (torn rows of an older uavmilp); made again")


def _error_row(task: Task, why: str, seconds: float) -> dict[str, Any]:
    return make_row(task, error_result(task, why, seconds))


def _run_pooled(todo: list[Task], workers: int, run: Run, sink: _Sink) -> None:
    """The runs on a local pool; a worker that dies gives its run an error row, and the sweep goes on."""
    by_id = {t.run_id: t for t in todo}
    pool = _Pool(workers, run)
    try:
        for t in todo:
            pool.submit(t.run_id, _cores_shared(t, workers))
        for _ in todo:
            key, kind, value, seconds = pool.next_done()
            task = by_id[key]
            if kind == "done":
                sink.write(value)
            elif kind in ("died", "failed"):
                note(f"run {key} ({task.instance.name}, {task.method}): {value}; an error row, a resume retries it")
                sink.write(_error_row(task, value, seconds))
    except BaseException:
        pool.stop()
        raise
    pool.close()


def _cores_shared(task: Task, workers: int) -> Task:
    """A MILP run that names no thread count gets its share of the cores: parallel runs whose
    portfolios each took every core would only slow one another (docs/choices.md)."""
    from ..milp.params import available_cores

    if task.method != "milp" or "threads" in task.params:
        return task
    return dataclasses.replace(task, params={**task.params, "threads": max(1, available_cores() // workers)})


def _run_dask(todo: list[Task], address: str, run: Run, sink: _Sink) -> None:
    """The runs on a Dask cluster; a run the cluster loses (a worker died) gets an error row."""
    from distributed import Client
    from distributed import as_completed as dask_completed

    with Client(address) as client:
        futures = {client.submit(run, t, pure=False): t for t in todo}
        start = time.monotonic()
        for fut in dask_completed(list(futures)):
            try:
                row = fut.result()
            except Exception as exc:  # KilledWorker and the like: the run is lost, not the sweep
                why = f"the Dask worker failed ({type(exc).__name__}: {exc})"
                row = _error_row(futures[fut], why, time.monotonic() - start)
            sink.write(row)
