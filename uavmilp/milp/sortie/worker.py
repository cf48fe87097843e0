"""The worker process of the branch-and-price search (the process's side of :mod:`.remote`): it
builds its own master and pricer from the root's sorties and solves the nodes the search's proxy
thread sends it, one at a time (docs/formulation.md, "Workers in processes (0.13)")."""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import time
from multiprocessing.connection import Connection
from typing import Any

from ...progress import Clock, Progress
from .branch import BranchRow, Search, _Node, _NodeFailed, _NodeOpen
from .master import SavedBasis
from .remote import NodeReply, NodeTask, WorkerSpec


class _ChildSearch(Search):
    """The search as a worker process runs it: one worker, no tree of its own. The children a
    node pushes and the schedules it finds go back to the search's process."""

    def __init__(self, spec: WorkerSpec) -> None:
        self.children: list[tuple[tuple[BranchRow, ...], int, int, int | None]] = []
        self.bases: dict[int, SavedBasis] = {}
        self.tokens = 0
        # Every option of the spec is the search's option of the same name (the remote tests check
        # that the spec carries them all); the search's own deadline and progress are the child's.
        first = ("instance", "pool", "incumbent", "root_bound")
        fields = [f.name for f in dataclasses.fields(spec) if f.name not in first]
        options: dict[str, Any] = {name: getattr(spec, name) for name in fields}
        quiet = Progress(None, Clock())
        super().__init__(spec.instance, list(spec.pool), spec.incumbent, spec.root_bound, math.inf, quiet, **options)
        self.children.clear()  # the root Search.__init__ pushes: the search's process holds it
        self.dive_done = True

    def push(self, rows: tuple[BranchRow, ...], bound: int, depth: int, start: SavedBasis | None = None) -> None:
        token = None
        if start is not None:
            # Both children of a node share its basis: one token for both.
            token = next((t for t, b in self.bases.items() if b is start), None)
            if token is None:
                self.tokens += 1
                token = self.tokens
                self.bases[token] = start
        self.children.append((rows, bound, depth, token))

    def handle(self, task: NodeTask) -> NodeReply:
        if task.incumbent is not None and task.incumbent.fleet < self.upper:
            self.incumbent = task.incumbent
        self.deadline = time.perf_counter() + task.left_s
        self.bases = {t: b for t, b in self.bases.items() if t in task.keep or t == task.token}
        me = self.workers[0]
        # Column management keeps the columns basic in the bases of the worker's open nodes, and
        # remaps those bases (Search.purge): they stand in its heap while the node is solved.
        holders = {t: _Node(0, 0, 0, (), b) for t, b in self.bases.items()}
        me.heap = list(holders.values())
        start = None if task.token is None else self.bases.get(task.token)
        node = _Node(task.bound, -task.depth, 0, task.rows, start, 0)
        self.children = []
        stuck0, fixed0, purged0, upper0 = len(self.stuck), self.fixed, self.purged, self.upper
        kind = "settled"
        try:
            self.solve_node(node)
        except _NodeFailed:
            kind = "failed"
        except _NodeOpen:
            kind = "open"
        self.bases.update({t: h.start for t, h in holders.items() if isinstance(h.start, SavedBasis)})
        me.heap = []
        return NodeReply(
            kind,
            tuple(self.children),
            tuple(self.stuck[stuck0:]),
            self.incumbent if self.upper < upper0 else None,
            self.fixed - fixed0,
            self.purged - purged0,
        )


def serve(conn: Connection) -> None:
    """The child's loop: build the master from the spec, then answer node tasks until the
    socket closes."""
    try:
        spec = conn.recv()
        child = _ChildSearch(spec)
        conn.send("ready")
        while True:
            task = conn.recv()
            conn.send(child.handle(task))
    except (EOFError, OSError, KeyboardInterrupt):
        return


if __name__ == "__main__":
    # Through the package, so that what the child pickles names the package's modules, not __main__.
    from uavmilp.milp.sortie.worker import serve as _serve

    _serve(Connection(int(sys.argv[1])))
    os._exit(0)  # HiGHS's worker threads need no orderly shutdown
