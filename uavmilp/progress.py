"""Run control: one time budget for a whole run, and progress lines on stderr.

A :class:`Clock` starts when a solve starts, so ``--time-limit`` covers every
phase of it: warm start, network, build, hand-off, LP bound and search; it
also carries the run's interrupt flag (a Ctrl-C seen anywhere stops every
later step). :class:`Progress` prints a line when a
phase starts and, from a background thread, at least every
``Progress.heartbeat_s`` seconds while it runs, so a long phase that cannot
report by itself (a Pyomo compile, a network enumeration) never leaves the
terminal silent.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import IO, NoReturn


class OutOfTime(Exception):
    """The run's time budget is spent (or the run was interrupted)."""


class Clock:
    """Wall-clock budget of one run, and whether the run was interrupted.

    A clock is never changed by the steps that read it: a step that needs a
    budget of its own takes a derived clock (:meth:`sub`, :meth:`limited`),
    which expires no later than its parent and shares its interrupt flag, so a
    Ctrl-C seen by any step stops the whole run.

    Parameters
    ----------
    limit_s
        Seconds for the whole run, or None for no limit.
    """

    def __init__(self, limit_s: float | None = None, *, parent: Clock | None = None) -> None:
        self.start = time.perf_counter()
        self.limit_s = limit_s
        self._parent = parent
        self._interrupt: threading.Event = threading.Event() if parent is None else parent._interrupt
        self._cancel = threading.Event()  # this clock's own: its budget withdrawn (see cancel)

    def elapsed(self) -> float:
        """Seconds since this clock started."""
        return time.perf_counter() - self.start

    def left(self) -> float:
        """Seconds left (``inf`` without a limit, never below 0; 0 once cancelled)."""
        if self.cancelled:
            return 0.0
        own = math.inf if self.limit_s is None else max(0.0, self.limit_s - self.elapsed())
        return own if self._parent is None else min(own, self._parent.left())

    def overrun(self) -> float:
        """Seconds past the deadline (0 before it, or without one; ``inf`` once cancelled)."""
        if self.cancelled:
            return math.inf
        own = 0.0 if self.limit_s is None else max(0.0, self.elapsed() - self.limit_s)
        return own if self._parent is None else max(own, self._parent.overrun())

    @property
    def cancelled(self) -> bool:
        """True once this clock or an ancestor was cancelled."""
        return self._cancel.is_set() or (self._parent is not None and self._parent.cancelled)

    def cancel(self) -> None:
        """Withdraw this clock's budget: its steps end at once, as at a time limit (not an interrupt).

        For a racer whose question another racer answered; the parent and the run go on.
        """
        self._cancel.set()

    @property
    def interrupted(self) -> bool:
        """True once the run was interrupted (Ctrl-C, SIGTERM)."""
        return self._interrupt.is_set()

    def interrupt(self) -> None:
        """Mark the run interrupted: from now on every step sees the clock as expired."""
        self._interrupt.set()

    def expired(self) -> bool:
        return self.interrupted or self.left() <= 0.0

    def sub(self, share: float) -> Clock:
        """A derived clock for part of the run: ``share`` of the time left (no limit without one)."""
        left = self.left()
        return Clock(None if math.isinf(left) else left * share, parent=self)

    def limited(self, limit_s: float | None) -> Clock:
        """A derived clock that also stops after ``limit_s`` seconds (None: the parent's limit only)."""
        return Clock(limit_s, parent=self)

    def check(self) -> None:
        """Raise :class:`OutOfTime` once the budget is spent (or the run was interrupted)."""
        if self.interrupted:
            raise OutOfTime("the run was interrupted")
        if self.expired():
            raise OutOfTime("the time limit is spent")


class Progress:
    """Progress lines ``[uavmilp] 12.3s  phase: text`` on a stream (or nowhere).

    Parameters
    ----------
    stream
        Where lines go (``sys.stderr`` on the command line); None is silent.
    clock
        The run's clock, for the elapsed time in every line.
    """

    heartbeat_s = 5.0

    def __init__(self, stream: IO[str] | None, clock: Clock) -> None:
        self.stream = stream
        self.clock = clock
        self._lock = threading.Lock()
        self._phase: str | None = None
        self._last = -math.inf

    def say(self, text: str) -> None:
        """Print one line now."""
        if self.stream is None:
            return
        with self._lock:
            phase = f"{self._phase}: " if self._phase else ""
            print(f"[uavmilp] {self.clock.elapsed():7.1f}s  {phase}{text}", file=self.stream, flush=True)
            self._last = time.perf_counter()

    def maybe(self, text: str, every_s: float = 1.0) -> None:
        """Print a line unless one was printed in the last ``every_s`` seconds."""
        if time.perf_counter() - self._last >= every_s:
            self.say(text)

    @contextmanager
    def phase(self, name: str, text: str = "started") -> Iterator[None]:
        """Announce a phase, keep a heartbeat while it runs, report its time."""
        previous, self._phase = self._phase, name
        started = time.perf_counter()
        self.say(text)
        stop = threading.Event()
        beat = None
        if self.stream is not None:
            beat = threading.Thread(target=self._beat, args=(stop, started), daemon=True)
            beat.start()
        try:
            yield
        finally:
            stop.set()
            if beat is not None:
                beat.join()
            self.say(f"done in {time.perf_counter() - started:.1f} s")
            self._phase = previous

    def _beat(self, stop: threading.Event, started: float) -> None:
        while not stop.wait(0.5):
            if time.perf_counter() - self._last >= self.heartbeat_s:
                self.say(f"still running ({time.perf_counter() - started:.0f} s)")


def silent(clock: Clock | None = None) -> Progress:
    """A Progress that prints nothing."""
    return Progress(None, clock or Clock())


# The threads a solve starts, by name: a HiGHS run, a SCIP run, the sortie racer, a branch-and-price
# worker. One may still be winding down when its solve has answered (exit_process).
HIGHS_THREAD = "uavmilp-highs"
SCIP_THREAD = "uavmilp-scip"
SORTIE_THREAD = "uavmilp-sortie"
SEARCH_THREAD = "uavmilp-bnp"
SOLVER_THREADS = (HIGHS_THREAD, SCIP_THREAD, SORTIE_THREAD, SEARCH_THREAD)


def solver_threads_running() -> int:
    """Threads of solver runs that answered or were abandoned and are still winding down."""
    return sum(1 for t in threading.enumerate() if t.name in SOLVER_THREADS and t.is_alive())


def exit_process(code: int) -> NoReturn:
    """End the process with ``code``; at once where a solver thread is still winding down.

    A HiGHS run that was abandoned (docs/choices.md, "Abandoned HiGHS runs") is native code in a
    thread of its own: under it a normal interpreter exit can abort in HiGHS's C++ teardown
    ("terminate called without an active exception", seen in benchmark workers). Every answer
    is written by then, so the process ends without that teardown.
    """
    if solver_threads_running():
        with contextlib.suppress(Exception):
            sys.stdout.flush()
            sys.stderr.flush()
        os._exit(code)
    sys.exit(code)
