"""Workers of the branch-and-price search in processes of their own
(docs/formulation.md, "Workers in processes (0.13)").

A worker in a thread shares the GIL with every other worker: the pricing's numpy code runs on
small arrays and holds it, so two workers in threads solved about 1.5 times the nodes of one.
A worker in a process of its own holds its own master LP and pricer, as a thread worker does, and
solves the nodes a proxy thread of the search hands it, one at a time: the tree, the incumbent
and every count stay in the search's process, so the search is the same whichever kind of worker
solved a node.

This module is the search's side: what goes to a worker process and back, and the proxy's
handle on the process. The process's side is :mod:`.worker`. The child is started with
``python -m uavmilp.milp.sortie.worker FD``, not by
:mod:`multiprocessing`: its spawn start method imports the caller's ``__main__``, which would
run an unguarded script's solve again in the child. The child is in a session of its own, so a
Ctrl-C in the terminal reaches the search alone, which then stops the child. Messages are pickled
over a socket pair (:class:`multiprocessing.connection.Connection`).
"""

from __future__ import annotations

import contextlib
import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import TYPE_CHECKING, Any

from ...instance import SlottedInstance
from ...schedule import Schedule
from .flight import Flight

if TYPE_CHECKING:
    from .branch import BranchRow

# The child's module (.worker): named, not imported, since it imports the search.
WORKER_MODULE = "uavmilp.milp.sortie.worker"

READY_TIMEOUT_S = 30.0  # a child that has not built its master by then is given up
_POLL_S = 0.05  # how often a proxy waiting on its child looks at the search's stop flag


@dataclass(frozen=True)
class WorkerSpec:
    """What a worker process needs to build its master and solve nodes as the search would."""

    instance: SlottedInstance
    pool: tuple[Flight, ...]
    incumbent: Schedule
    root_bound: int
    threads: int | None
    simplex_strategy: int
    columns_per_iteration: int
    per_key: int
    order: tuple[str, ...]
    strong: int
    trial_iterations: int | None
    parent_basis: bool
    column_cap: float | None
    column_keep: float
    fixing: bool
    split: tuple[tuple[tuple[BranchRow, ...], int], ...]


@dataclass(frozen=True)
class NodeTask:
    """A node for the child: its rows and bound, the token of its parent's basis in the child
    (None: none), the tokens of the bases the proxy's open nodes still hold, the seconds left,
    and the incumbent when it changed since the last task."""

    rows: tuple[BranchRow, ...]
    bound: int
    depth: int
    token: int | None
    keep: frozenset[int]
    left_s: float
    incumbent: Schedule | None


@dataclass(frozen=True)
class NodeReply:
    """What solving a node gave: ``kind`` "settled" (pruned, integral, branched or left to a MIP),
    "failed" (HiGHS failed on its LP) or "open" (time ran out); the children (rows, bound, depth,
    basis token); nodes left without a verdict (bound, depth); a better schedule found; and the
    actions fixed and sorties dropped."""

    kind: str
    children: tuple[tuple[tuple[BranchRow, ...], int, int, int | None], ...]
    stuck: tuple[tuple[int, int], ...]
    schedule: Schedule | None
    fixed: int
    purged: int


class RemoteWorker:
    """The search's side of one worker process: start it, hand it nodes, stop it."""

    def __init__(self, spec: WorkerSpec) -> None:
        ours, theirs = socket.socketpair()
        fd = theirs.fileno()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", WORKER_MODULE, str(fd)],
            pass_fds=(fd,),
            # The caller's import path: uavmilp may be importable here only through it.
            env={**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)},
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # a terminal's Ctrl-C goes to the search, which stops the child
        )
        theirs.close()
        self.conn = Connection(ours.detach())
        self.ready = False
        self.sent: Schedule | None = spec.incumbent  # the incumbent the process has
        self.conn.send(spec)

    def wait_ready(self, give_up: Callable[[], bool]) -> bool:
        """Wait until the child has built its master; False if it failed or ``give_up()``."""
        t0 = time.perf_counter()
        while not self.ready:
            if give_up() or time.perf_counter() - t0 > READY_TIMEOUT_S:
                return False
            got = self._receive()
            if got is _GONE:
                return False
            if got == "ready":
                self.ready = True
        return True

    def solve(self, task: NodeTask, give_up: Callable[[], bool]) -> NodeReply | None:
        """The child's reply for ``task``; None if the child failed or ``give_up()`` first."""
        try:
            self.conn.send(task)
        except (OSError, ValueError):
            return None
        while True:
            if give_up():
                return None
            got = self._receive()
            if got is _GONE:
                return None
            if isinstance(got, NodeReply):
                return got

    def _receive(self) -> Any:
        try:
            if not self.conn.poll(_POLL_S):
                return None
            return self.conn.recv()
        except (EOFError, OSError, ValueError):
            return _GONE

    def close(self) -> None:
        """Stop the child (at once: a node it is solving counts as open in the search)."""
        with contextlib.suppress(OSError):
            self.conn.close()
        if self.proc.poll() is None:
            self.proc.kill()
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.proc.wait(timeout=5.0)


_GONE = object()  # the child ended or its socket broke
