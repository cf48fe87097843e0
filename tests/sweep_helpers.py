"""Run functions to inject into a sweep's spawned pool (importable by name, as spawned workers need)."""

from __future__ import annotations

import os
import signal
from typing import Any

from uavmilp.sweep import Task, run_task

SMALL = """
name = "small"
output = "out.csv"
methods = ["sm", "cle"]

[[instances]]
family = "line"
n = [2, 3]
horizon = 16
"""
"""A small sweep config: 2 line instances x 2 methods, results in out.csv beside it."""


def kill_own_worker_on_cle(task: Task) -> dict[str, Any]:
    """The CLE runs kill the worker process that makes them (SIGKILL, as the OOM killer does); others run."""
    if task.method == "cle":
        os.kill(os.getpid(), signal.SIGKILL)
    return run_task(task)


def leave_a_solver_thread(_: object) -> str:
    """A run that answers and leaves a solver thread behind, winding down (a HiGHS run abandoned
    in its root node, say): here a plain thread of that name, not a daemon, asleep for two minutes."""
    import threading
    import time

    from uavmilp.progress import HIGHS_THREAD

    threading.Thread(target=time.sleep, args=(120.0,), name=HIGHS_THREAD).start()
    return "answered"
