"""Resumable sweeps: methods x instances (x seeds) -> one CSV row per run.

The config is TOML (see docs/benchmarking.md) and is checked in full, instance
files and generated instances included, before any run. A run is identified by
the content of its instance (a hash of the canonical instance), its method and
the method's parameters, so a changed instance under the same name runs again
and one instance listed twice runs once.

Every finished run is appended at once as one complete line and flushed to
disk, so an interrupted sweep loses no finished run; on start, a trailing
partial line (a kill during a write) is cut off. A re-run reuses a run's latest
row only when it was made by the same code state (`uavmilp.provenance`) and did
not end in error. Runs go to a local process pool (``workers``) or a Dask
cluster (``dask_scheduler``); only the parent process writes, and only the
parent holds the lock: pool workers are spawned (they inherit no descriptor)
and die with the parent.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import fcntl
import hashlib
import io
import itertools
import json
import math
import multiprocessing
import os
import re
import signal
import sys
import threading
import time
import tomllib
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import __version__
from .errors import InputError
from .instance import SlottedInstance
from .physical import PHYSICAL_FORMAT, PhysicalInstance
from .provenance import code_state
from .result import Result

COLUMNS = (
    "run_id",
    "sweep",
    "instance",
    "instance_hash",
    "family",
    "param",
    "value",
    "subareas",
    "mode",
    "horizon",
    "method",
    "params",
    "seed",
    "status",
    "uavs",
    "additional_uavs",
    "paper_uavs",
    "paper_additional_uavs",
    "bound",
    "bound_source",
    "continuous_bound",
    "certified",
    "gap_abs",
    "gap_pct",
    "time_s",
    "verified",
    "message",
    "version",
    "code_state",
)
"""The results CSV columns, in order (docs/benchmarking.md describes each)."""

_TOP = {"name", "output", "methods", "seeds", "milp", "instances"}
_MODES = ("horizon", "periodic")


@dataclass(frozen=True)
class Task:
    """One run: an instance as the method gets it, the method and its parameters.

    ``instance`` is built when the config is loaded, so the run uses exactly the
    instance its ``run_id`` hashes (a file edited mid-sweep changes nothing).
    """

    run_id: str
    instance: SlottedInstance | PhysicalInstance = dataclasses.field(repr=False)
    instance_hash: str
    method: str
    params: dict[str, Any]
    seed: int
    sweep: str
    family: str
    param: str
    value: Any


@dataclass(frozen=True)
class Sweep:
    """A loaded sweep config: its name, the results file and the distinct runs."""

    name: str
    output: Path
    tasks: tuple[Task, ...]


# -- checking a config --------------------------------------------------------


def _integer(key: str, v: Any, minimum: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise InputError(key, v, "must be an integer")
    if v < minimum:
        raise InputError(key, v, f"must be >= {minimum}")
    return v


def _number(key: str, v: Any, *, positive: bool) -> int | float:
    """A finite int or float (no bool), returned as written (the row's ``value`` shows it so)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError(key, v, "must be a finite number")
    if positive and v <= 0:
        raise InputError(key, v, "must be > 0")
    if v < 0:
        raise InputError(key, v, "must be >= 0")
    return v


def _choice(choices: tuple[str, ...]) -> Callable[[str, Any], str]:
    def check(key: str, v: Any) -> str:
        if v not in choices or not isinstance(v, str):
            raise InputError(key, v, f"must be one of {', '.join(map(repr, choices))}")
        return v

    return check


def _string(key: str, v: Any) -> str:
    if not isinstance(v, str) or not v:
        raise InputError(key, v, "must be a non-empty string")
    return v


def _int_from(minimum: int) -> Callable[[str, Any], int]:
    return lambda key, v: _integer(key, v, minimum)


def _positive(key: str, v: Any) -> int | float:
    return _number(key, v, positive=True)


def _non_negative(key: str, v: Any) -> int | float:
    return _number(key, v, positive=False)


def _as_float(check: Callable[[str, Any], Any]) -> Callable[[str, Any], float]:
    """MILP options are parameters of the run's identity: 120 and 120.0 are one time limit."""
    return lambda key, v: float(check(key, v))


# Each instance-spec key and how its values are checked.
_SPEC_KEYS: dict[str, Callable[[str, Any], Any]] = {
    "file": _string,
    "rows": _int_from(1),
    "cols": _int_from(1),
    "size": _int_from(1),
    "n": _int_from(1),
    "horizon": _int_from(2),
    "charge_slots": _int_from(0),
    "side": _positive,
    "battery": _positive,
    "cover": _positive,
    "step": _positive,
    "move_base": _non_negative,
    "move_per_unit": _non_negative,
    "battery_wh": _positive,
    "charge_min": _non_negative,
    "slot_min": _positive,
    "duration_min": _positive,
    "mode": _choice(_MODES),
}
_SLOTTED_COMMON = {"horizon", "mode", "battery", "cover", "move_base", "charge_slots"}
_FAMILY_KEYS = {
    "uniform-grid": _SLOTTED_COMMON | {"rows", "cols"},
    "grid": _SLOTTED_COMMON | {"rows", "cols", "move_per_unit", "step"},
    "line": _SLOTTED_COMMON | {"n", "move_per_unit", "step"},
    "random": _SLOTTED_COMMON | {"n", "side", "move_per_unit", "step"},
    "table2": {"rows", "cols", "size", "battery_wh", "charge_min", "slot_min", "duration_min", "mode"},
}
_FILE_KEYS = {"file", "mode", "duration_min"}


def _check_spec(spec: Any, i: int) -> dict[str, Any]:
    """The spec with every value checked and normalised; lists stay lists."""
    where = f"instances[{i}]"
    if not isinstance(spec, dict) or ("file" in spec) == ("family" in spec):
        raise InputError(where, spec, 'needs exactly one of "file" and "family"')
    if "family" in spec:
        fam = spec["family"]
        if not isinstance(fam, str) or fam not in _FAMILY_KEYS:
            raise InputError(f"{where}.family", fam, f"must be one of {', '.join(_FAMILY_KEYS)}")
        allowed, what = _FAMILY_KEYS[fam], f"a parameter the {fam} family does not take"
        if "size" in spec and ("rows" in spec or "cols" in spec):
            raise InputError(f"{where}.size", spec["size"], "give size (a square grid) or rows and cols, not both")
    else:
        allowed, what = _FILE_KEYS, "unknown key for a file instance"
    out: dict[str, Any] = {}
    for key in spec:
        if key == "family":
            out[key] = spec[key]
            continue
        if key not in allowed:
            raise InputError(f"{where}.{key}", spec[key], what)
        values = spec[key]
        if isinstance(values, list):
            if not values:
                raise InputError(f"{where}.{key}", values, "an empty list expands into no instance")
            out[key] = [_SPEC_KEYS[key](f"{where}.{key}", v) for v in values]
        else:
            out[key] = _SPEC_KEYS[key](f"{where}.{key}", values)
    return out


def _check_milp(milp: Any) -> dict[str, Any]:
    """The [milp] table: MilpParams fields, checked by MilpParams itself."""
    from .milp import FORMULATIONS, MilpParams

    if not isinstance(milp, dict):
        raise InputError("milp", milp, "must be a table of MILP options")
    fields = {f.name: f for f in dataclasses.fields(MilpParams)}
    for key in sorted(milp):
        if key not in fields:
            raise InputError(f"milp.{key}", milp[key], f"unknown MILP option (known: {', '.join(fields)})")
    try:
        MilpParams(**milp)
    except InputError as exc:
        raise InputError(f"milp.{exc.field}", exc.value, exc.why) from None
    if milp.get("formulation", "aggregated") not in FORMULATIONS:
        raise InputError("milp.formulation", milp["formulation"], f"must be one of {', '.join(FORMULATIONS)}")
    # 120 and 120.0 are one time limit: numbers of float fields count as floats in the run's identity
    floats = {name for name, f in fields.items() if str(f.type).startswith("float")}
    return {k: float(v) if k in floats else v for k, v in sorted(milp.items())}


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
    """Read and check a sweep config; build every instance it names.

    Parameters
    ----------
    path
        The TOML config. ``output`` and instance files are relative to it.

    Returns
    -------
    Sweep
        The distinct runs (one per instance content, method and parameters).

    Raises
    ------
    InputError
        Naming the key (``instances[0].rows``, ``milp.time_limit`` ...) of the
        first flaw: an unknown key, a value of the wrong type or range, an
        instance file that cannot be read.
    """
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError("config", str(p), f"cannot be read ({exc.strerror})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError("config", str(p), f"is not valid TOML ({exc})") from None
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise InputError(unknown[0], data[unknown[0]], "unknown key in the sweep config")
    for key in ("name", "output", "methods", "instances"):
        if key not in data:
            raise InputError(key, None, "required key is missing from the sweep config")
    name = _string("name", data["name"])
    output = _string("output", data["output"])
    methods = data["methods"]
    from .solving import methods as known_methods

    known = known_methods()
    if not isinstance(methods, list) or not methods or any(m not in known for m in methods):
        raise InputError("methods", methods, f"must be a non-empty list of {', '.join(known)}")
    seeds = data.get("seeds", [0])
    if not isinstance(seeds, list) or not seeds:
        raise InputError("seeds", seeds, "must be a non-empty list of integers")
    seeds = [_integer(f"seeds[{k}]", s, 0) for k, s in enumerate(seeds)]
    milp = _check_milp(data.get("milp", {}))
    instances = data["instances"]
    if not isinstance(instances, list) or not instances:
        raise InputError("instances", instances, "must be a non-empty list of [[instances]] tables")
    base = p.parent
    tasks: dict[str, Task] = {}  # run_id -> the first task with it: an instance listed twice runs once
    for i, raw in enumerate(instances):
        spec = _check_spec(raw, i)
        for one, param, value in _expand(spec):
            if "file" in one and not Path(one["file"]).is_absolute():
                one = dict(one, file=str(base / one["file"]))
            for seed in seeds if one.get("family") == "random" else seeds[:1]:
                inst = _build(one, seed, i)
                digest = instance_hash(inst)
                family = one["family"] if "family" in one else family_of(inst.name)
                for method in methods:
                    params = dict(milp) if method == "milp" else {}
                    rid = _run_id(digest, method, params)
                    if rid not in tasks:
                        tasks[rid] = Task(rid, inst, digest, method, params, seed, name, family, param, value)
    out = Path(output)
    return Sweep(name, out if out.is_absolute() else (base / out), tuple(tasks.values()))


def _build(spec: dict[str, Any], seed: int, i: int) -> SlottedInstance | PhysicalInstance:
    """`make_instance`, with its errors named after the spec's key."""
    try:
        return make_instance(spec, seed)
    except InputError as exc:
        key = exc.field if exc.field in spec else ("file" if "file" in spec else "")
        raise InputError(f"instances[{i}].{key}" if key else f"instances[{i}]", spec.get(key, spec), str(exc)) from None


def family_of(name: str) -> str:
    """The family of an instance read from a file: its name's leading words (grid-3x3-T36 -> grid)."""
    m = re.match(r"[a-z]+(?:-[a-z]+)*", name)
    return m.group(0) if m else "file"


def make_instance(spec: dict[str, Any], seed: int) -> SlottedInstance | PhysicalInstance:
    """The instance a checked spec describes (a physical or a slotted one).

    Parameters
    ----------
    spec
        One expanded instance spec (no lists).
    seed
        Used by the random family only.

    Returns
    -------
    SlottedInstance or PhysicalInstance
        As the method gets it (physical instances are discretized by the method).
    """
    from .generate import Energies, generate, table2
    from .io import read_instance
    from .physical import physical_from_dict

    if "file" in spec:
        inst = read_instance(spec["file"])
        if isinstance(inst, PhysicalInstance):
            changes = {k: spec[k] for k in ("mode", "duration_min") if k in spec}
            return dataclasses.replace(inst, **changes) if changes else inst
        if "duration_min" in spec:
            raise InputError("duration_min", spec["duration_min"], "applies to physical instances only")
        return inst.with_changes(mode=spec["mode"]) if "mode" in spec else inst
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


# -- run identity ---------------------------------------------------------------


def canonical_instance(instance: SlottedInstance | PhysicalInstance) -> dict[str, Any]:
    """The instance's content as a JSON mapping (integral floats written as ints).

    Parameters
    ----------
    instance
        A slotted instance (its file mapping) or a physical one (all its fields).

    Returns
    -------
    dict
        Equal for equal instances, whatever file or generator they came from.
    """
    if isinstance(instance, SlottedInstance):
        data = instance.to_dict()
    else:
        data = dict(dataclasses.asdict(instance), format=PHYSICAL_FORMAT)
    return _plain(data)  # type: ignore[no-any-return]


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, float) and v.is_integer():
        return int(v)
    return v


def instance_hash(instance: SlottedInstance | PhysicalInstance) -> str:
    """16 hex digits of a SHA-256 over the canonical instance (JSON, sorted keys).

    Parameters
    ----------
    instance
        A slotted or physical instance.

    Returns
    -------
    str
        The same for the same content, under any file name.
    """
    text = json.dumps(canonical_instance(instance), sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _run_id(digest: str, method: str, params: dict[str, Any]) -> str:
    key = json.dumps({"instance": digest, "method": method, "params": params}, sort_keys=True)
    return hashlib.sha256(key.encode()).hexdigest()[:16]


# -- one run ----------------------------------------------------------------------


def _run_method(instance: SlottedInstance | PhysicalInstance, method: str, milp_options: dict[str, Any]) -> Result:
    """The one call into the solvers: MILP options are MilpParams fields."""
    from .milp.params import MilpParams
    from .solving import solve

    return solve(instance, method, MilpParams(**milp_options) if method == "milp" else None)


def run_task(task: Task) -> dict[str, Any]:
    """Make one run; never raises (an error becomes a row with status ``error``).

    Parameters
    ----------
    task
        One of `Sweep.tasks`.

    Returns
    -------
    dict
        The row: a value (or ``""``) for every name in `COLUMNS`.
    """
    from .bounds import combinatorial_bound
    from .discretize import as_slotted as slotted

    start = time.perf_counter()
    row: dict[str, Any] = dict.fromkeys(COLUMNS, "")
    row.update(
        run_id=task.run_id,
        sweep=task.sweep,
        instance=task.instance.name,
        instance_hash=task.instance_hash,
        family=task.family,
        param=task.param,
        value=task.value,
        method=task.method,
        params=json.dumps(task.params, sort_keys=True) if task.params else "",
        seed=task.seed,
        version=__version__,
        code_state=code_state(),  # this process's: a Dask worker may run other code than the parent
    )
    try:
        slot = slotted(task.instance)
        row.update(instance=slot.name, subareas=slot.subareas, mode=slot.mode, horizon=slot.horizon)
        r = _run_method(task.instance, task.method, dict(task.params))
        cheap = combinatorial_bound(slot)
        best: int | None
        if r.bound is not None and (cheap is None or r.bound >= cheap):
            best, source = r.bound, str(r.bound_source or "")
        else:
            best, source = cheap, "combinatorial" if cheap is not None else ""
        row.update(
            status=r.status,
            uavs=r.uavs,
            additional_uavs=r.additional_uavs,
            bound=best,
            bound_source=source,
            continuous_bound=r.continuous_bound,
            verified=r.verified,
            message=r.message,
        )
        paper = getattr(r.stats, "paper_uavs", None)
        if paper is not None:
            row.update(paper_uavs=paper, paper_additional_uavs=paper - slot.subareas)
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
    row["time_s"] = round(time.perf_counter() - start, 4)
    return row


# -- the results file ---------------------------------------------------------------


def results_path(output: str | os.PathLike[str]) -> Path:
    """The file a sweep really writes: ``output`` with every symlink resolved.

    The lock sits beside this file, so two sweeps that name it through
    different links still exclude each other.
    """
    return Path(os.path.realpath(output))


def _line(row: dict[str, Any]) -> str:
    buf = io.StringIO()
    # No newline inside a record: a partial last line must be the only damage a kill can do.
    cells = ["" if row.get(c) is None else row.get(c) for c in COLUMNS]
    cells = [re.sub(r"\s*[\r\n]+\s*", " / ", c) if isinstance(c, str) else c for c in cells]
    csv.writer(buf, lineterminator="\n").writerow(cells)
    return buf.getvalue()


_HEADER = _line({c: c for c in COLUMNS})


def _existing_rows(path: Path) -> list[dict[str, str]] | None:
    """The rows already in the file (None: no file or an empty one).

    A trailing partial line (a kill mid-write) is cut off first; a file with
    other columns is refused before anything in it is touched.
    """
    if not path.exists():
        return None
    raw = path.read_bytes()
    header = _HEADER.encode()
    if not raw.startswith(header):
        if not header.startswith(raw):
            raise InputError(
                "output",
                str(path),
                "has other columns than this uavmilp writes (an older sweep or not a results file); "
                "start over with fresh=True (uavmilp sweep --fresh), which moves it aside",
            )
        raw = b""  # an empty file, or a header cut short by a kill
    if not raw.endswith(b"\n"):
        cut = raw.rfind(b"\n") + 1
        with path.open("r+b") as fh:
            fh.truncate(cut)
        raw = raw[:cut]
    if not raw:
        return None
    return list(csv.DictReader(io.StringIO(raw.decode("utf-8"))))


def _done_ids(rows: list[dict[str, str]], state: str) -> set[str]:
    """Runs whose latest row was made by this code state and did not end in error."""
    latest = {r["run_id"]: r for r in rows if r.get("run_id")}
    return {rid for rid, r in latest.items() if r.get("code_state") == state and r.get("status") != "error"}


def _move_aside(path: Path) -> Path | None:
    """``fresh``: rename the old results to ``<name>.old-<UTC time>`` (never deleted)."""
    if not path.exists():
        return None
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    target = path.with_name(f"{path.name}.old-{stamp}")
    k = 1
    while target.exists():
        target = path.with_name(f"{path.name}.old-{stamp}-{k}")
        k += 1
    os.replace(path, target)
    return target


@contextlib.contextmanager
def _exclusive(path: Path) -> Iterator[None]:
    """Hold ``<path>.lock`` for this process alone.

    O_CLOEXEC and spawned workers: no child gets the descriptor, so the lock
    goes when the parent goes (even by SIGKILL) and never outlives it in a
    worker. The holder's pid is written in the file for the message.
    """
    fd = os.open(f"{path}.lock", os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
            who = f" (pid {holder})" if holder.isdigit() else ""
            raise InputError("output", str(path), f"another sweep{who} is writing these results now") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock; the file stays (removing it would race another sweep)


# -- worker processes -------------------------------------------------------------

_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _worker_init(parent: int) -> None:
    """Make a pool worker die with the sweep that started it.

    Linux: the kernel sends SIGKILL when the parent dies (prctl PR_SET_PDEATHSIG).
    Elsewhere: a daemon thread watches the parent pid once a second.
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
    code_state()  # the code this worker imported, computed before any run


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(1.0)
    os._exit(1)


def _pool(workers: int) -> ProcessPoolExecutor:
    """A process pool whose workers are spawned (no inherited descriptors) and die with this process."""
    return ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_worker_init,
        initargs=(os.getpid(),),
    )


def _stop(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and kill the workers (an interrupt must not wait for a long MILP)."""
    kill = getattr(pool, "kill_workers", None)  # Python >= 3.14 (it shuts the pool down, too)
    if kill is not None:
        kill()
        return
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            proc.kill()
    # The workers are gone, so this returns at once, and it frees the queues.
    pool.shutdown(wait=True, cancel_futures=True)


# -- the sweep ----------------------------------------------------------------------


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


def _note(text: str) -> None:
    print(f"uavmilp: {text}", file=sys.stderr, flush=True)


def run_sweep(
    sweep: Sweep,
    workers: int = 1,
    dask_scheduler: str | None = None,
    progress: bool = True,
    fresh: bool = False,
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

    Returns
    -------
    int
        The number of runs made now. A run is done, and not made again, when its
        latest row in the file comes from this code state and is not an error.

    Raises
    ------
    InputError
        When another sweep holds the lock of the (symlink-resolved) results
        file, or the file has other columns than `COLUMNS` and ``fresh`` is off.
    """
    real = results_path(sweep.output)
    real.parent.mkdir(parents=True, exist_ok=True)
    with _exclusive(real):
        if fresh:
            moved = _move_aside(real)
            if moved is not None:
                _note(f"--fresh: the old results are now {moved}")
        return _run_locked(sweep, real, workers, dask_scheduler, progress)


def _run_locked(sweep: Sweep, real: Path, workers: int, dask_scheduler: str | None, progress: bool) -> int:
    state = code_state()
    rows = _existing_rows(real)
    done = _done_ids(rows or [], state)
    todo = [t for t in sweep.tasks if t.run_id not in done]
    if not todo:
        return 0
    fd = os.open(real, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_CLOEXEC, 0o644)
    bar = _Progress(sweep.name, len(sweep.tasks), len(sweep.tasks) - len(todo), progress)
    foreign: set[str] = set()

    def write(row: dict[str, Any]) -> None:
        os.write(fd, _line(row).encode("utf-8"))  # one write per complete line
        os.fsync(fd)
        bar.update()
        if row["code_state"] != state and row["code_state"] not in foreign:
            foreign.add(row["code_state"])
            _note(f"a worker runs code state {row['code_state']}, this sweep {state}; its rows will be made again")

    try:
        if rows is None:
            os.write(fd, _HEADER.encode())
        if dask_scheduler:
            from distributed import Client
            from distributed import as_completed as dask_completed

            with Client(dask_scheduler) as client:
                futures = [client.submit(run_task, t, pure=False) for t in todo]
                for fut in dask_completed(futures):
                    write(fut.result())
        elif workers > 1 and len(todo) > 1:
            pool = _pool(min(workers, len(todo)))
            try:
                pending: list[Future[dict[str, Any]]] = [pool.submit(run_task, t) for t in todo]
                for f in as_completed(pending):
                    write(f.result())
            except BaseException:
                _stop(pool)
                raise
            pool.shutdown()
        else:
            for t in todo:
                write(run_task(t))
    finally:
        os.close(fd)
        bar.close()
    return len(todo)
