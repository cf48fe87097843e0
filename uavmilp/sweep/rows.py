"""The results columns, and a run's row: made from its `Result` and its task, nothing else.

`COLUMN_TABLE` is the one place a column is defined: its name, unit, meaning
and how its value comes from the run's `Result.to_dict()` (the JSON of
``uavmilp solve --json``), from the task (the run's identity and parameters) or
from the process that made the row. The header of a new results file, the
rows, and the table in docs/benchmarking.md (`markdown_table`) all come from it.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from .. import __version__
from ..errors import InputError
from ..provenance import code_state
from ..result import BoundSource, Result
from .identity import Task

Cell = Callable[[Task, Mapping[str, Any]], Any]
"""How a column's value is made: from the task and the result's ``to_dict()``."""


@dataclass(frozen=True)
class Column:
    """One column of the results CSV.

    Attributes
    ----------
    name
        The header name (the `Result.to_dict` key, where both have the field).
    unit
        The unit of its values, ``""`` for none.
    meaning
        One phrase for docs/benchmarking.md.
    source
        Where the value comes from, for people: ``result``, ``task`` or ``run``.
    cell
        The value, from the task and the result mapping (None: an empty cell).
    """

    name: str
    unit: str
    meaning: str
    source: str
    cell: Cell


def from_result(name: str, unit: str, meaning: str) -> Column:
    """A column that is the `Result.to_dict()` key of the same name (empty when absent)."""
    return Column(name, unit, meaning, "result", lambda t, res: res.get(name))


def from_task(name: str, unit: str, meaning: str) -> Column:
    """A column that is the task's attribute of the same name."""
    return Column(name, unit, meaning, "task", lambda t, res: getattr(t, name))


def _gap_abs(task: Task, res: Mapping[str, Any]) -> int | None:
    # the Result's gap decides whether there is one (verified, both known); this is its numerator
    return None if res.get("gap") is None else max(0, res["uavs"] - res["bound"])


def _gap_pct(task: Task, res: Mapping[str, Any]) -> float | None:
    return None if res.get("gap") is None else round(100.0 * res["gap"], 3)


def _certificate(task: Task, res: Mapping[str, Any]) -> str | None:
    cert = res.get("certificate")
    return None if cert is None else cert.get("verdict")


_SOURCES = ", ".join(f"`{s.value}`" for s in BoundSource)


def _params(task: Task, res: Mapping[str, Any]) -> str:
    return json.dumps(task.params, sort_keys=True) if task.params else ""


COLUMN_TABLE: tuple[Column, ...] = (
    from_task("run_id", "", "hash of `instance_hash`, `method`, `params`"),
    from_task("sweep", "", "the config's `name`"),
    from_result("instance", "", "the instance's name"),
    from_task("instance_hash", "", "hash of the instance's canonical content"),
    from_task("family", "", "generator family; for files, the name's leading words (`grid-3x3-T36` → `grid`)"),
    from_task("param", "", "the swept key(s) of the spec (`,`-joined for several)"),
    from_task("value", "", "the swept value(s) (`/`-joined for several)"),
    from_task("subareas", "subareas", "N of the slotted instance the method solved"),
    from_task("mode", "", "`horizon` or `periodic`"),
    from_task("horizon", "slots", "the horizon T (or the period P) of the slotted instance"),
    from_task("method", "", "the method"),
    Column("params", "", "the method's parameters as JSON (empty for the heuristics)", "task", _params),
    from_task("seed", "", "the seed the instance was generated with (the first of `seeds` unless `random`)"),
    from_result("status", "", "`optimal`, `feasible`, `infeasible`, `no_solution`, `error`"),
    from_result("termination", "", "why the method stopped (`completed`, `optimal`, `time_limit`, ...)"),
    from_result("uavs", "UAVs", "the verified fleet"),
    from_result("additional_uavs", "UAVs", "the verified fleet − N"),
    from_result("paper_uavs", "UAVs", "the paper's own count N + Σk (SM, CLE)"),
    from_result("paper_additional_uavs", "UAVs", "the paper's count − N"),
    from_result("bound", "UAVs", "the best proven lower bound of the run (empty when infeasible)"),
    from_result("bound_source", "", f"where `bound` comes from ({_SOURCES})"),
    from_result("continuous_bound", "UAVs", "physical instances: the bound of the paper's continuous-time problem"),
    from_result("certified", "", "verified and `bound >= uavs`"),
    Column("gap_abs", "UAVs", "`uavs − bound`, where the Result has a `gap`", "result", _gap_abs),
    Column("gap_pct", "%", "100 × the Result's `gap`, 3 decimals", "result", _gap_pct),
    from_result("time_s", "s", "wall-clock seconds of the run (discretization included)"),
    from_result("verified", "", "the verifier accepted the schedule behind `uavs`"),
    Column(
        "certificate",
        "",
        "with `certify = true`: a second engine's verdict on `bound` (`agrees`, `disagrees`, `undecided`)",
        "result",
        _certificate,
    ),
    from_result("message", "", "a note, or the error"),
    Column("version", "", "the package version of the process that made the row", "run", lambda t, r: __version__),
    Column("code_state", "", "the code state of that process (`uavmilp.provenance`)", "run", lambda t, r: code_state()),
)
"""Every column of the results CSV, in the order a new file gets them."""


def columns() -> tuple[str, ...]:
    """The names of `COLUMN_TABLE` (read when called, so a new entry is seen everywhere)."""
    return tuple(c.name for c in COLUMN_TABLE)


COLUMNS = columns()
"""The results CSV columns of this version, in order (docs/benchmarking.md describes each)."""


def make_row(task: Task, res: Mapping[str, Any]) -> dict[str, Any]:
    """The row of a run: every column of `COLUMN_TABLE`, from the task and ``res``.

    Parameters
    ----------
    task
        The run.
    res
        Its `Result.to_dict()`, or `error_result` for a run that has none.

    Returns
    -------
    dict
        Column name -> value (None for an empty cell).
    """
    return {c.name: c.cell(task, res) for c in COLUMN_TABLE}


def error_result(task: Task, message: str, time_s: float) -> dict[str, Any]:
    """The result mapping of a run that failed before it had a `Result` (a ``to_dict()`` of status error)."""
    return {
        "instance": task.instance.name,
        "method": task.method,
        "status": "error",
        "verified": False,
        "certified": False,
        "time_s": round(time_s, 6),
        "message": message,
    }


def _run_method(task: Task) -> Result:
    """The one call into the solvers: MILP options are MilpParams fields."""
    from ..milp.params import MilpParams
    from ..solving import solve

    params = MilpParams(**task.params) if task.method == "milp" else None
    return solve(task.instance, task.method, params)


def run_task(task: Task) -> dict[str, Any]:
    """Make one run; never raises for a failing run (it becomes a row with status ``error``).

    An interrupt (KeyboardInterrupt) is not a failing run: it goes through, and
    the run gets no row.

    Parameters
    ----------
    task
        One of `Sweep.tasks`.

    Returns
    -------
    dict
        The row: a value (or None) for every name in `COLUMN_TABLE`.
    """
    start = time.perf_counter()
    try:
        res = _run_method(task).to_dict()
    except InputError as exc:
        res = error_result(task, str(exc), time.perf_counter() - start)
    except Exception as exc:  # a run that fails is a row, never a crashed sweep
        res = error_result(task, f"{type(exc).__name__}: {exc}", time.perf_counter() - start)
    return make_row(task, res)


def markdown_table() -> str:
    """The column table of docs/benchmarking.md, made from `COLUMN_TABLE`."""
    lines = ["| column | unit | from | meaning |", "| --- | --- | --- | --- |"]
    for c in COLUMN_TABLE:
        lines.append(f"| `{c.name}` | {c.unit or '—'} | {c.source} | {c.meaning} |")
    return "\n".join(lines) + "\n"


_BEGIN, _END = "<!-- results columns: begin (python -m uavmilp.sweep FILE) -->\n", "<!-- results columns: end -->"


def write_docs_table(path: str) -> None:
    """Put `markdown_table` between the markers of the docs file ``path`` (docs/benchmarking.md)."""
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    head, rest = text.split(_BEGIN, 1)
    _, tail = rest.split(_END, 1)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(head + _BEGIN + markdown_table() + _END + tail)
