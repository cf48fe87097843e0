"""Resumable sweeps: methods x instances (x seeds) -> one CSV row per run.

The config is TOML (see docs/benchmarking.md). Every finished run is appended
at once as one complete line and flushed to disk, so an interrupted sweep
loses no finished run; on start, a trailing partial line (a kill during a
write) is cut off. Re-running skips the runs whose ``run_id`` is in the file.
Runs go to a local process pool (``workers``) or a Dask cluster
(``dask_scheduler``); only the parent process writes.
"""

from __future__ import annotations

import csv
import fcntl
import hashlib
import io
import itertools
import json
import os
import re
import time
import tomllib
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import __version__
from .errors import InputError

COLUMNS = (
    "run_id",
    "sweep",
    "instance",
    "family",
    "param",
    "value",
    "N",
    "mode",
    "horizon",
    "method",
    "seed",
    "status",
    "fleet",
    "additional",
    "paper_uavs",
    "paper_additional",
    "bound",
    "certified",
    "gap_abs",
    "gap_pct",
    "seconds",
    "verified",
    "message",
    "version",
)
_TOP = {"name", "output", "methods", "seeds", "milp", "instances", "sweep"}
_METHODS = ("sm", "cle", "spares", "cycles-opt", "milp")
_MILP_KEYS = {"time_limit", "gap", "threads", "formulation", "resolution"}


@dataclass(frozen=True)
class Task:
    run_id: str
    spec: dict[str, Any]
    method: str
    seed: int
    milp: dict[str, Any]
    sweep: str
    param: str
    value: Any


@dataclass(frozen=True)
class Sweep:
    name: str
    output: Path
    tasks: tuple[Task, ...]


def _expand(spec: dict[str, Any]) -> Iterator[tuple[dict[str, Any], str, Any]]:
    """Lists in an instance spec expand into one spec per value (cartesian)."""
    keys = [k for k, v in spec.items() if isinstance(v, list)]
    if not keys:
        yield spec, "", ""
        return
    for combo in itertools.product(*(spec[k] for k in keys)):
        out = dict(spec)
        out.update(zip(keys, combo))
        yield out, ",".join(keys), combo[0] if len(combo) == 1 else "/".join(map(str, combo))


def load_config(path: str | os.PathLike[str]) -> Sweep:
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError("config", str(p), f"cannot be read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError("config", str(p), f"is not valid TOML ({exc})") from None
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise InputError(unknown[0], data[unknown[0]], "unknown key in the sweep config")
    for key in ("name", "output", "methods", "instances"):
        if key not in data:
            raise InputError(key, None, "required key is missing from the sweep config")
    methods = data["methods"]
    if not isinstance(methods, list) or not methods or any(m not in _METHODS for m in methods):
        raise InputError("methods", methods, f"must be a non-empty list of {', '.join(_METHODS)}")
    seeds = data.get("seeds", [0])
    if not isinstance(seeds, list) or not all(isinstance(s, int) for s in seeds):
        raise InputError("seeds", seeds, "must be a list of integers")
    milp = data.get("milp", {})
    if not isinstance(milp, dict) or set(milp) - _MILP_KEYS:
        bad = sorted(set(milp) - _MILP_KEYS) if isinstance(milp, dict) else ["milp"]
        raise InputError(f"milp.{bad[0]}" if isinstance(milp, dict) else "milp", milp, "unknown MILP option")
    instances = data["instances"]
    if not isinstance(instances, list) or not instances:
        raise InputError("instances", instances, "must be a non-empty list of [[instances]] tables")
    tasks = []
    base = p.parent
    for i, spec in enumerate(instances):
        if not isinstance(spec, dict) or ("file" in spec) == ("family" in spec):
            raise InputError(f"instances[{i}]", spec, 'needs exactly one of "file" and "family"')
        for one, param, value in _expand(spec):
            if "file" in one and not Path(one["file"]).is_absolute():
                one = dict(one, file=str((base / one["file"]).resolve()))
            _check_spec(one, i)
            for method, seed in itertools.product(methods, seeds):
                key = json.dumps({"spec": _portable(one), "method": method, "seed": seed, "milp": milp}, sort_keys=True)
                run_id = hashlib.sha256(key.encode()).hexdigest()[:16]
                tasks.append(Task(run_id, one, method, seed, milp, data["name"], param, value))
    out = Path(data["output"])
    return Sweep(data["name"], out if out.is_absolute() else (base / out), tuple(tasks))


def _portable(spec: dict[str, Any]) -> dict[str, Any]:
    """The spec as it identifies a run: file names relative, not machine paths."""
    if "file" in spec:
        return dict(spec, file=Path(spec["file"]).name)
    return spec


_GEN_KEYS = {
    "family",
    "size",
    "rows",
    "cols",
    "n",
    "side",
    "horizon",
    "mode",
    "battery",
    "cover",
    "move_base",
    "move_per_unit",
    "step",
    "charge_slots",
    "battery_wh",
    "charge_min",
    "slot_min",
    "duration_min",
}


def _check_spec(spec: dict[str, Any], i: int) -> None:
    if "family" in spec:
        from .generate import FAMILIES

        if spec["family"] not in FAMILIES:
            raise InputError(f"instances[{i}].family", spec["family"], f"must be one of {', '.join(FAMILIES)}")
        bad = sorted(set(spec) - _GEN_KEYS)
        if bad:
            raise InputError(f"instances[{i}].{bad[0]}", spec[bad[0]], "unknown generator parameter")
    elif set(spec) - {"file", "mode", "duration_min"}:
        bad = sorted(set(spec) - {"file", "mode", "duration_min"})
        raise InputError(f"instances[{i}].{bad[0]}", spec[bad[0]], "unknown key for a file instance")


def make_instance(spec: dict[str, Any], seed: int) -> Any:
    """The instance a spec describes (a physical or a slotted one)."""
    import dataclasses

    from .generate import Energies, generate, table2
    from .instance import SlottedInstance
    from .io import read_instance
    from .physical import PhysicalInstance, physical_from_dict

    if "file" in spec:
        inst = read_instance(spec["file"])
        changes = {k: spec[k] for k in ("mode", "duration_min") if k in spec}
        if changes and isinstance(inst, PhysicalInstance):
            return dataclasses.replace(inst, **changes)
        if "mode" in changes and isinstance(inst, SlottedInstance):
            return inst.with_changes(mode=changes["mode"])
        return inst
    fam = spec["family"]
    if fam == "table2":
        keys = {"rows", "cols", "battery_wh", "charge_min", "slot_min", "duration_min", "mode"}
        args = {k: v for k, v in spec.items() if k in keys}
        if "size" in spec:  # a square grid: rows = cols = size
            args.update(rows=spec["size"], cols=spec["size"])
        return physical_from_dict(table2(**args))
    en_keys = {"battery", "cover", "move_base", "move_per_unit", "step", "charge_slots"}
    en = Energies(**{k: spec[k] for k in en_keys if k in spec})
    kw = {k: spec[k] for k in ("rows", "cols", "n", "side", "horizon", "mode") if k in spec}
    return generate(fam, seed=seed, energies=en, **kw)


def run_task(task: Task) -> dict[str, Any]:
    """One run; never raises (an error becomes a row with status ``error``)."""
    from .bounds import combinatorial_bound
    from .discretize import as_slotted as slotted
    from .milp.params import MilpParams
    from .solving import solve

    start = time.perf_counter()
    row: dict[str, Any] = {c: "" for c in COLUMNS}
    row.update(
        run_id=task.run_id,
        sweep=task.sweep,
        method=task.method,
        seed=task.seed,
        version=__version__,
        family=task.spec.get("family", "file"),
        param=task.param,
        value=task.value,
    )
    try:
        inst = make_instance(task.spec, task.seed)
        slot = slotted(inst)
        row.update(instance=slot.name, N=slot.subareas, mode=slot.mode, horizon=slot.horizon)
        if "file" in task.spec:  # the family is the name's leading words (grid-3x3-T36 -> grid)
            m = re.match(r"[a-z]+(?:-[a-z]+)*", slot.name)
            row["family"] = m.group(0) if m else "file"
        opts = {("time_limit_s" if k == "time_limit" else k): v for k, v in task.milp.items()}
        r = solve(inst, task.method, MilpParams(**opts) if task.method == "milp" else None)
        cheap = combinatorial_bound(slot)
        known = [b for b in (r.bound, cheap) if b is not None]
        best = max(known) if known else None
        row.update(
            status=r.status,
            fleet=r.uavs,
            additional=r.additional_uavs,
            bound=best,
            verified=r.verified,
            message=r.message,
        )
        paper_uavs = getattr(r.stats, "paper_uavs", None)
        if paper_uavs is not None:
            row.update(paper_uavs=paper_uavs, paper_additional=paper_uavs - slot.subareas)
        if r.uavs is not None and best is not None:
            row.update(
                gap_abs=r.uavs - best,
                gap_pct=round(100.0 * (r.uavs - best) / r.uavs, 3),
                certified=r.verified and best >= r.uavs,
            )
        else:
            row.update(certified=False)
    except InputError as exc:
        row.update(
            status="infeasible" if exc.field == "battery" else "error",
            message=str(exc),
            certified=False,
            verified=False,
        )
    except Exception as exc:  # a run that fails is a row, never a crashed sweep
        row.update(status="error", message=f"{type(exc).__name__}: {exc}", certified=False, verified=False)
    row["seconds"] = round(time.perf_counter() - start, 4)
    return row


def _done_ids(path: Path) -> set[str]:
    """Run ids already in the file; a trailing partial line is cut off first."""
    if not path.exists():
        return set()
    raw = path.read_bytes()
    if raw and not raw.endswith(b"\n"):
        cut = raw.rfind(b"\n") + 1
        with path.open("r+b") as fh:
            fh.truncate(cut)
        raw = raw[:cut]
    reader = csv.DictReader(io.StringIO(raw.decode("utf-8")))
    return {r["run_id"] for r in reader if r.get("run_id")}


def _line(row: dict[str, Any]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(["" if row.get(c) is None else row.get(c) for c in COLUMNS])
    return buf.getvalue()


def run_sweep(sweep: Sweep, workers: int = 1, dask_scheduler: str | None = None, progress: bool = True) -> int:
    """Run what is not done yet; returns the number of runs made now. One sweep
    at a time may write a results file (an exclusive lock beside it)."""
    sweep.output.parent.mkdir(parents=True, exist_ok=True)
    lock_fd = os.open(f"{sweep.output}.lock", os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        fcntl.flock(lock_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(lock_fd)
        raise InputError("output", str(sweep.output), "another sweep is writing these results now") from None
    try:
        return _run_locked(sweep, workers, dask_scheduler, progress)
    finally:
        fcntl.flock(lock_fd, fcntl.LOCK_UN)
        os.close(lock_fd)


def _run_locked(sweep: Sweep, workers: int, dask_scheduler: str | None, progress: bool) -> int:
    from tqdm import tqdm

    done = _done_ids(sweep.output)
    todo = [t for t in sweep.tasks if t.run_id not in done]
    new_file = not sweep.output.exists() or sweep.output.stat().st_size == 0
    fd = os.open(sweep.output, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    bar = tqdm(
        total=len(sweep.tasks), initial=len(sweep.tasks) - len(todo), desc=sweep.name, disable=not progress, unit="run"
    )

    def write(row: dict[str, Any]) -> None:
        os.write(fd, _line(row).encode("utf-8"))  # one write per complete line
        os.fsync(fd)
        bar.update(1)

    try:
        if new_file:
            os.write(fd, _line({c: c for c in COLUMNS}).encode())
        if dask_scheduler:
            from distributed import Client
            from distributed import as_completed as dask_completed

            with Client(dask_scheduler) as client:
                futures = [client.submit(run_task, t, pure=False) for t in todo]
                for fut in dask_completed(futures):
                    write(fut.result())
        elif workers > 1:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures = [pool.submit(run_task, t) for t in todo]
                for fut in as_completed(futures):
                    write(fut.result())
        else:
            for t in todo:
                write(run_task(t))
    finally:
        os.close(fd)
        bar.close()
    return len(todo)
