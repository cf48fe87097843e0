"""Resumable sweeps: methods x instances (x seeds) -> one CSV row per run.

The config is TOML (see docs/benchmarking.md) and is checked in full, instance
files and generated instances included, before any run. A run is identified by
the content of its instance (a hash of the canonical instance), its method and
the method's parameters, so a changed instance under the same name runs again
and one instance listed twice runs once.

A row is made from the run's `Result` (its ``to_dict()``, the JSON of
``uavmilp solve --json``) and the run's identity and parameters, by the
column table of `uavmilp.sweep.rows`. Every finished run is appended at once as
one whole line and flushed to disk, so an interrupted sweep loses no finished
run. A re-run reuses a run's latest row only when it was made by the same code
state (`uavmilp.provenance`) and did not end in error.

Modules: `config` (TOML loading and checking), `identity` (canonical instance,
hashes, run ids, the task), `rows` (the column table and row building),
`store` (the results file: reading, appending, locking, resume), `runner`
(the worker pool, Dask, progress, interrupts).
"""

from __future__ import annotations

from .config import Sweep, load_config, make_instance
from .identity import Task, canonical_instance, family_of, instance_hash
from .identity import run_id as _run_id  # noqa: F401  (the name the single module had)
from .rows import COLUMN_TABLE, COLUMNS, Column, columns, make_row, markdown_table, run_task
from .runner import _Pool as _Pool
from .runner import _worker_init as _worker_init
from .runner import death, run_sweep
from .store import REQUIRED, read_results_file, regular_file, results_path
from .store import _line as _line
from .store import exclusive as _exclusive  # noqa: F401  (the name the single module had)

__all__ = [
    "COLUMNS",
    "COLUMN_TABLE",
    "REQUIRED",
    "Column",
    "Sweep",
    "Task",
    "canonical_instance",
    "columns",
    "death",
    "family_of",
    "instance_hash",
    "load_config",
    "make_instance",
    "make_row",
    "markdown_table",
    "read_results_file",
    "regular_file",
    "results_path",
    "run_sweep",
    "run_task",
]
