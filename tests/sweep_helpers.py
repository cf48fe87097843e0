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
