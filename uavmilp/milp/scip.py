"""SCIP (pyscipopt) as a racer of the descent's portfolio (docs/bounds.md, "The portfolio").

The time an engine needs to prove that no schedule has at most k UAVs varies
more between engines than between seeds: on ``line-6-T36`` SCIP proved "at most
11 UAVs" infeasible in 63 s where HiGHS had taken minutes. So where SCIP is
installed (the ``certify`` extra) and the run may use two cores or more, one
core of the portfolio runs SCIP on the question instead of a second HiGHS.

:class:`ScipRacer` builds the SCIP model in its own thread (so HiGHS starts at
once), runs ``optimizeNogil`` there and stops when asked
(``interruptSolve``); its answer is a :class:`~uavmilp.milp.highs.MipRun` like
HiGHS's. pyscipopt is imported on use.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from typing import Any

import numpy as np

from ..progress import Clock
from ..result import Termination
from .certify import _SCIP_STATUS, SCIP_THREAD, _scip_model, scip_available
from .highs import MatrixModel, MipRun

# Beyond the statuses of the certify check: a solution ends a feasibility question (limits/solutions = 1).
_STATUS = {**_SCIP_STATUS, "optimal": Termination.OPTIMAL, "sollimit": Termination.ITERATION_LIMIT}
_SETTLED = ("infeasible", "optimal", "sollimit")


class ScipRacer:
    """SCIP on one question, raced beside HiGHS runs on the same matrix.

    Parameters
    ----------
    model
        The question as a matrix (bounds, objective) exactly as HiGHS gets it.
    memory_limit_gb, clock
        SCIP's memory limit and the question's clock (its time limit).
    """

    engine = "SCIP"

    def __init__(self, model: MatrixModel, memory_limit_gb: float, clock: Clock) -> None:
        self.model, self.memory_limit_gb, self.clock = model, memory_limit_gb, clock
        self.done = threading.Event()
        self._stop = threading.Event()
        self._scip: Any = None
        self._status = ""
        self._run: MipRun | None = None
        self._t0 = time.perf_counter()

    def start(self, any_done: threading.Event) -> None:
        threading.Thread(target=self._main, args=(any_done,), name=SCIP_THREAD, daemon=True).start()

    def _main(self, any_done: threading.Event) -> None:
        try:
            scip, xs = _scip_model(self.model, self.memory_limit_gb, self.clock)
            left = self.clock.left()
            if math.isfinite(left):
                scip.setParam("limits/time", max(1e-3, left))
            if self._stop.is_set():  # settled while the model was built: SCIP never runs (nor may it be read)
                self._run = MipRun(Termination.INTERRUPTED, "SCIP not started", None, None, None, 0, 0.0)
                return
            self._scip = scip
            scip.optimizeNogil()
            self._status = str(scip.getStatus())
            self._run = self._answer(scip, xs)
        except BaseException as exc:  # SCIP's failure loses the race; it never ends the solve
            self._run = MipRun(Termination.SOLVER_ERROR, f"SCIP failed ({type(exc).__name__})", None, None, None, 0, 0)
        finally:
            self.done.set()
            any_done.set()

    def ask_stop(self) -> None:
        """Ask SCIP to stop (asked again until it does: a request before its solve began is lost)."""
        self._stop.set()
        if self._scip is not None and not self.done.is_set():
            # SCIP refuses the request before its solve has begun: the race asks again on its next turn
            with contextlib.suppress(Exception):
                self._scip.interruptSolve()

    def settled(self) -> bool:
        return self.done.is_set() and self._status in _SETTLED

    def result(self) -> MipRun:
        """Its answer, or what an abandoned run means (nothing)."""
        if self._run is not None and self.done.is_set():
            return self._run
        seconds = time.perf_counter() - self._t0
        term = Termination.INTERRUPTED if self.clock.interrupted else Termination.TIME_LIMIT
        return MipRun(term, "abandoned", None, None, None, 0, seconds)

    def _answer(self, scip: Any, xs: list[Any]) -> MipRun:
        seconds = time.perf_counter() - self._t0
        term = _STATUS.get(self._status, Termination.SOLVER_ERROR)
        x = obj = None
        if scip.getNSols() > 0:
            sol = scip.getBestSol()
            x = np.array([scip.getSolVal(sol, v) for v in xs], dtype=float)
            obj = float(scip.getSolObjVal(sol))
        dual = float(scip.getDualbound())
        nodes = int(scip.getNNodes())
        return MipRun(term, f"SCIP {self._status}", x, obj, dual if math.isfinite(dual) else None, nodes, seconds)


__all__ = ["ScipRacer", "scip_available"]
