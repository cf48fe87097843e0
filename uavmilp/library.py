"""The benchmark library ``uavmilp-lib/1``: fixed instances, best-known schedules, proven bounds.

A library is a directory (``instances/lib/`` in the repository, shipped with
the package as ``uavmilp/lib_data/``; docs/library.md)::

    library.toml                       format = "uavmilp-lib/1", index = "index.csv", counts, families
    index.csv                          one row per instance (INDEX_COLUMNS)
    <family>/<name>.json               the instance (slotted, or physical for the paper family)
    <family>/<name>.schedule           its best-known schedule (uavmilp-schedule/1, JSON)

Schedule files end in ``.schedule``, not ``.json``: every ``*.json`` file under
``instances/`` is an instance file.

An entry only ever improves (:func:`merge`): a new schedule replaces the old one
only if it verifies and uses fewer UAVs; a new bound replaces the old one only
if it is larger and its proof is a relaxation (``RELAXATION_SOURCES``), never
the other way. ``optimal`` means the best-known fleet equals the proven bound,
in the slotted model.

The instances the library holds are :func:`library_specs`; ``uavmilp lib
build`` adds the missing ones, ``uavmilp lib update`` re-solves existing ones,
``uavmilp lib check`` checks the library's consistency.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
import tomllib
from collections.abc import Callable, Collection, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from .discretize import as_slotted
from .errors import InputError
from .instance import SlottedInstance
from .io import dumps, parse_instance, read_schedule, read_text, write_atomic, write_schedule
from .physical import PhysicalInstance
from .result import BoundSource
from .schedule import Schedule
from .verify import verify

if TYPE_CHECKING:
    import pandas as pd

LIBRARY_FORMAT = "uavmilp-lib/1"
META = "library.toml"
"""The file that makes a directory a library: its format, index, counts and families."""
"""The format (and version) of a library directory's ``library.toml``."""

RELAXATION_SOURCES = frozenset(str(source) for source in BoundSource)
"""Bound sources whose proofs bound every schedule the verifier accepts (docs/bounds.md): every
:class:`~uavmilp.result.BoundSource`, the sortie model's exact-energy bound (``sortie_lp``) among them.
A bound from anything else (a conservative model, a guess) never enters the library."""

INDEX_COLUMNS = (
    "instance",
    "family",
    "file",
    "schedule",
    "subareas",
    "mode",
    "horizon",
    "uavs",
    "bound",
    "bound_source",
    "status",
    "code_state",
    "time_s",
    "time_limit_s",
    "schedule_method",
    "schedule_code_state",
    "schedule_time_s",
)
"""Columns of ``index.csv``, in order (docs/library.md says what each means)."""

FAMILIES = {
    "paper": "the paper's Table II (paper-4x4) and every distinct instance of its figures 3-7 (physical)",
    "scale": "the slotted families of benchmarks/exact_scale.py: line, grid and random at T = 36 and 48",
    "bench": "the committed benchmark set of instances/bench/ (prefixed bench-)",
    "periodic": "steady-state (periodic mode) instances of the generator families and the paper's 4x4",
    "large": "25 to 100 subareas, slotted and physical, where mostly only bounds are known",
}
"""The library's families and what each holds."""

_STATUSES = ("optimal", "open")


@dataclass(frozen=True)
class Spec:
    """One instance the library holds: its family, name and file mapping."""

    family: str
    name: str
    data: dict[str, Any]

    def parse(self) -> SlottedInstance | PhysicalInstance:
        """The instance the mapping describes."""
        return parse_instance(json.dumps(self.data))


@dataclass(frozen=True)
class Entry:
    """One row of ``index.csv``.

    Attributes
    ----------
    instance, family
        The instance's name (unique in the library) and family.
    file, schedule
        Paths of the instance and of its best-known schedule, relative to the index.
    subareas, mode, horizon
        Of the slotted instance (horizon T, or the period P).
    uavs
        The verified fleet of the best-known schedule.
    bound, bound_source
        The best proven lower bound and where it comes from (``RELAXATION_SOURCES``).
    status
        ``optimal`` when ``bound == uavs``, else ``open``.
    code_state, time_s, time_limit_s
        The code state of the run that proved ``bound``, its wall-clock seconds and its MILP time limit.
    schedule_method, schedule_code_state, schedule_time_s
        The method, code state and seconds of the run that found the best-known schedule.
    """

    instance: str
    family: str
    file: str
    schedule: str
    subareas: int
    mode: str
    horizon: int
    uavs: int
    bound: int | None
    bound_source: str | None
    status: str
    code_state: str
    time_s: float
    time_limit_s: float | None
    schedule_method: str
    schedule_code_state: str
    schedule_time_s: float

    @property
    def optimal(self) -> bool:
        """True when the proven bound meets the best-known fleet."""
        return self.bound is not None and self.bound >= self.uavs


@dataclass(frozen=True)
class Attempt:
    """What one solve of an instance found: the smallest verified schedule and the best proven bound."""

    schedule: Schedule | None
    uavs: int | None
    method: str
    bound: int | None
    bound_source: str | None
    time_s: float
    time_limit_s: float | None
    code_state: str


# --------------------------------------------------------------------------- the instances


def _table2(name: str | None = None, **kw: Any) -> dict[str, Any]:
    from .generate import table2

    data = table2(**kw)
    if name is not None:
        data["name"] = name
    return data


def _slotted(family: str, name: str | None = None, energies: Any = None, **kw: Any) -> dict[str, Any]:
    from .generate import generate

    data = generate(family, energies=energies, **kw).to_dict()
    if name is not None:
        data["name"] = name
    return data


def _paper_specs() -> list[Spec]:
    """Table II, then every distinct instance of figures 3-7 (benchmarks/paper/fig*.toml)."""
    specs = [Spec("paper", "paper-4x4", _table2("paper-4x4"))]
    variants: list[dict[str, Any]] = []
    variants += [{"battery_wh": e} for e in (440, 550, 660, 770, 880, 990, 1100, 1320)]  # figure 4
    variants += [{"rows": s, "cols": s} for s in (2, 3, 4, 5, 6)]  # figure 5
    variants += [{"charge_min": c} for c in (2.5, 5, 7.5, 10, 15, 20)]  # figure 6
    variants += [{"slot_min": h} for h in (2, 2.5, 3, 4, 5, 6)]  # figure 7
    seen = {_content_key(specs[0].data)}
    for kw in variants:
        data = _table2(**kw)
        if _content_key(data) not in seen:  # the figures share their centre point, Table II itself
            seen.add(_content_key(data))
            specs.append(Spec("paper", data["name"], data))
    return specs


def _content_key(data: dict[str, Any]) -> str:
    def norm(v: Any) -> Any:  # 5 and 5.0 minutes are the same instance
        return float(v) if isinstance(v, int | float) and not isinstance(v, bool) else v

    return json.dumps({k: norm(v) for k, v in data.items() if k != "name"}, sort_keys=True)


def _scale_specs() -> list[Spec]:
    """The instances of benchmarks/exact_scale.py, in its order."""
    out = []
    for horizon in (36, 48):
        kws: list[dict[str, Any]] = [{"family": "line", "n": n} for n in range(4, 9)]
        kws += [{"family": "grid", "rows": r, "cols": r} for r in (3, 4)]
        kws += [{"family": "random", "n": n, "seed": s} for n in range(6, 11) for s in (1, 2, 3)]
        for kw in kws:
            data = _slotted(horizon=horizon, **kw)
            out.append(Spec("scale", data["name"], data))
    return out


def _bench_specs() -> list[Spec]:
    """instances/bench/ (its README gives the commands), under the names ``bench-<file name>``."""
    from .generate import Energies

    half = {"cover": 1.0, "move_base": 0.5, "move_per_unit": 0.5}
    uni = {"cover": 1.0, "move_base": 1.0}
    rows: list[tuple[str, dict[str, Any], dict[str, Any]]] = [
        ("uniform-grid", {"rows": 2, "cols": 2, "horizon": 20}, {"battery": 10, **uni}),
        ("uniform-grid", {"rows": 2, "cols": 3, "horizon": 24}, {"battery": 10, **uni}),
        ("uniform-grid", {"rows": 2, "cols": 2, "horizon": 12, "mode": "periodic"}, {"battery": 10, **uni}),
        ("grid", {"rows": 2, "cols": 2, "horizon": 24}, {"battery": 10, **half}),
        ("grid", {"rows": 3, "cols": 3, "horizon": 36}, {"battery": 10, **half}),
        ("grid", {"rows": 3, "cols": 3, "horizon": 20, "mode": "periodic"}, {"battery": 10, **half}),
        ("line", {"n": 3, "horizon": 24}, {"battery": 10, **half}),
        ("line", {"n": 5, "horizon": 30}, {"battery": 12, **half}),
        ("random", {"n": 4, "seed": 1, "side": 3.0, "horizon": 24}, {"battery": 10, **half}),
        ("random", {"n": 6, "seed": 2, "side": 3.0, "horizon": 30}, {"battery": 12, **half}),
    ]
    out = []
    for family, kw, en in rows:
        e = Energies(**en)
        data = _slotted(family, energies=e, **kw)
        data["name"] = "bench-" + data["name"]
        out.append(Spec("bench", data["name"], data))
    return out


def _periodic_specs() -> list[Spec]:
    kws: list[dict[str, Any]] = [
        {"family": "uniform-grid", "rows": 2, "cols": 3, "horizon": 16},
        {"family": "uniform-grid", "rows": 3, "cols": 3, "horizon": 20},
        {"family": "line", "n": 3, "horizon": 16},
        {"family": "line", "n": 4, "horizon": 20},
        {"family": "line", "n": 5, "horizon": 24},
        {"family": "grid", "rows": 2, "cols": 2, "horizon": 16},
        {"family": "grid", "rows": 2, "cols": 3, "horizon": 20},
        {"family": "grid", "rows": 3, "cols": 3, "horizon": 24},
        {"family": "random", "n": 5, "seed": 1, "horizon": 20},
        {"family": "random", "n": 6, "seed": 2, "horizon": 24},
    ]
    out = [Spec("periodic", data["name"], data) for data in (_slotted(mode="periodic", **kw) for kw in kws)]
    out.append(Spec("periodic", "paper-4x4-periodic", _table2("paper-4x4-periodic", mode="periodic")))
    return out


def _large_specs() -> list[Spec]:
    kws: list[dict[str, Any]] = [
        {"family": "grid", "rows": 5, "cols": 5, "horizon": 36},
        {"family": "uniform-grid", "rows": 6, "cols": 6, "horizon": 36},
        {"family": "random", "n": 30, "seed": 1, "side": 5.0, "horizon": 36},
        {"family": "uniform-grid", "rows": 7, "cols": 7, "horizon": 36},  # grid 7x7: its corners are out of reach
        {"family": "uniform-grid", "rows": 10, "cols": 10, "horizon": 36},
    ]
    out = [Spec("large", data["name"], data) for data in (_slotted(**kw) for kw in kws)]
    for size in (8, 10):
        data = _table2(rows=size, cols=size)
        out.append(Spec("large", data["name"], data))
    return out


def library_specs() -> list[Spec]:
    """Every instance of the library ``uavmilp-lib/1``, family by family.

    Returns
    -------
    list of Spec
        Names are unique; each mapping is an instance file (slotted or physical).
    """
    specs = _paper_specs() + _bench_specs() + _periodic_specs() + _scale_specs() + _large_specs()
    names = [s.name for s in specs]
    dup = {n for n in names if names.count(n) > 1}
    assert not dup, f"library names must be unique: {sorted(dup)}"
    return specs


# --------------------------------------------------------------------------- reading a library


def default_library_path() -> Path:
    """The library that comes with uavmilp: ``uavmilp/lib_data`` if installed, else the checkout's ``instances/lib``."""
    pkg = Path(__file__).resolve().parent
    installed = pkg / "lib_data"
    if (installed / "index.csv").is_file():
        return installed.resolve()  # in a checkout: instances/lib, which the link points to
    return pkg.parent / "instances" / "lib"


def _root(path: str | os.PathLike[str] | None) -> Path:
    p = default_library_path() if path is None else Path(path)
    return p.parent if p.name == "index.csv" else p


@dataclass(frozen=True)
class Library:
    """A library directory read from its index. Instances are parsed on first use, once each."""

    root: Path
    entries: tuple[Entry, ...]
    _cache: dict[tuple[str, str], Any] = dataclasses.field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_names", {e.instance: e for e in self.entries})

    def __len__(self) -> int:
        return len(self.entries)

    def get(self, name: str) -> Entry | None:
        """The entry of instance ``name``, or None."""
        names: dict[str, Entry] = self._names  # type: ignore[attr-defined]
        return names.get(name)

    def instance(self, name: str) -> SlottedInstance | PhysicalInstance:
        """The instance file of entry ``name`` (cached)."""
        key = ("raw", name)
        if key not in self._cache:
            entry = self._entry(name)
            self._cache[key] = parse_instance(read_text(self.root / entry.file, "instance file"))
        return self._cache[key]  # type: ignore[no-any-return]

    def slotted(self, name: str) -> SlottedInstance:
        """The slotted instance of entry ``name`` (a physical one discretized once, cached)."""
        key = ("slotted", name)
        if key not in self._cache:
            self._cache[key] = as_slotted(self.instance(name))
        return self._cache[key]  # type: ignore[no-any-return]

    def best_schedule(self, name: str) -> Schedule:
        """The best-known schedule of entry ``name``."""
        return read_schedule(self.root / self._entry(name).schedule)

    def frame(self) -> pd.DataFrame:
        """The index as a DataFrame (INDEX_COLUMNS)."""
        import pandas as pd

        return pd.DataFrame([dataclasses.asdict(e) for e in self.entries], columns=list(INDEX_COLUMNS))

    def _entry(self, name: str) -> Entry:
        entry = self.get(name)
        if entry is None:
            raise InputError("instance", name, f"is not in the library {self.root}")
        return entry


def _opt_int(v: Any) -> int | None:
    return None if v is None or (isinstance(v, float) and math.isnan(v)) or v == "" else int(v)


def _opt_str(v: Any) -> str | None:
    return None if v is None or (isinstance(v, float) and math.isnan(v)) or v == "" else str(v)


def read_library(path: str | os.PathLike[str] | None = None) -> Library:
    """Read a library directory (or its ``index.csv``).

    Parameters
    ----------
    path
        The directory, its ``index.csv``, or None for the library that comes
        with uavmilp (:func:`default_library_path`).

    Returns
    -------
    Library

    Raises
    ------
    InputError
        When the directory has no ``library.toml`` of this format or no readable index.
    """
    import pandas as pd

    root = _root(path)
    meta_path = root / META
    try:
        meta = tomllib.loads(meta_path.read_text(encoding="utf-8"))
    except OSError:
        raise InputError("library", str(root), f"is not a uavmilp library (no {META})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError):
        raise InputError("library", str(meta_path), "is not valid TOML") from None
    if not isinstance(meta, dict) or meta.get("format") != LIBRARY_FORMAT:
        raise InputError("library", str(meta_path), f"is not a {LIBRARY_FORMAT} library")
    index = root / str(meta.get("index", "index.csv"))
    try:
        df = pd.read_csv(index, dtype={"bound_source": str, "code_state": str}, keep_default_na=True)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError):
        raise InputError("library", str(index), "cannot be read as the library's index CSV") from None
    missing = [c for c in INDEX_COLUMNS if c not in df.columns]
    if missing:
        raise InputError("library", str(index), f"the index has no column {missing[0]!r}")
    entries = []
    for k, row in enumerate(df.to_dict("records")):
        try:
            entries.append(_entry(row))
        except (TypeError, ValueError) as exc:  # a hand-edited index: name the line
            raise InputError("library", f"{index}, line {k + 2}", f"is not a valid index row ({exc})") from None
    return Library(root, tuple(entries))


def _entry(row: dict[str, Any]) -> Entry:
    import pandas as pd

    return Entry(
        instance=str(row["instance"]),
        family=str(row["family"]),
        file=str(row["file"]),
        schedule=str(row["schedule"]),
        subareas=int(row["subareas"]),
        mode=str(row["mode"]),
        horizon=int(row["horizon"]),
        uavs=int(row["uavs"]),
        bound=_opt_int(row["bound"]),
        bound_source=_opt_str(row["bound_source"]),
        status=str(row["status"]),
        code_state=str(row["code_state"]),
        time_s=float(row["time_s"]),
        time_limit_s=None if pd.isna(row["time_limit_s"]) else float(row["time_limit_s"]),
        schedule_method=str(row["schedule_method"]),
        schedule_code_state=str(row["schedule_code_state"]),
        schedule_time_s=float(row["schedule_time_s"]),
    )


def write_index(root: str | os.PathLike[str], entries: Iterable[Entry]) -> None:
    """Write ``library.toml`` and ``index.csv`` atomically, entries in :func:`library_specs` order then by name."""
    import pandas as pd

    root = Path(root)
    order = {s.name: k for k, s in enumerate(library_specs())}
    rows = sorted(entries, key=lambda e: (order.get(e.instance, len(order)), e.instance))
    df = pd.DataFrame([dataclasses.asdict(e) for e in rows], columns=list(INDEX_COLUMNS))
    df["bound"] = df["bound"].astype("Int64")
    # TOML, not JSON: every *.json file under instances/ is an instance file. Strings as JSON are TOML strings.
    lines = [
        f"format = {json.dumps(LIBRARY_FORMAT)}",
        'index = "index.csv"',
        f"instances = {len(rows)}",
        f"optimal = {sum(e.optimal for e in rows)}",
        'cite = "docs/library.md"',
        "",
        "[families]",
    ]
    lines += [f"{f} = {json.dumps(FAMILIES[f])}" for f in FAMILIES if any(e.family == f for e in rows)]
    write_atomic(root / META, "\n".join(lines) + "\n", META)
    write_atomic(root / "index.csv", df.to_csv(index=False, lineterminator="\n"), "index.csv")


# --------------------------------------------------------------------------- solving and improving


def solve_attempt(
    instance: SlottedInstance | PhysicalInstance, time_limit_s: float, threads: int | None = 1
) -> Attempt:
    """Solve one instance: the MILP (warm-started by the heuristics), and the heuristics it leaves out.

    Parameters
    ----------
    instance
        A slotted or physical instance.
    time_limit_s
        Seconds for the MILP run.
    threads
        HiGHS threads.

    Returns
    -------
    Attempt
        The smallest verified schedule of any method and the best proven bound.
    """
    import uavmilp

    from .provenance import code_state

    t0 = time.perf_counter()
    milp = uavmilp.solve(instance, "milp", uavmilp.MilpParams(time_limit_s=time_limit_s, threads=threads))
    results = [milp]
    n = as_slotted(instance).subareas
    for h in uavmilp.HEURISTICS.values():  # the MILP's warm start tried the others already
        cap = getattr(h, "warm_start_max_subareas", None)
        if milp.uavs is None or (cap is not None and n > cap):
            results.append(uavmilp.solve(instance, h.name))
    best = None
    for r in results:
        if r.verified and r.schedule is not None and (best is None or r.uavs < best.uavs):
            best = r
    bounds = [r for r in results if r.bound is not None and str(r.bound_source) in RELAXATION_SOURCES]
    top = max(bounds, key=lambda r: r.bound, default=None)
    method = "-"
    if best is not None:
        method = best.method
        warm = getattr(best.stats, "warm_start_method", None)
        if best.method == "milp" and warm and getattr(best.stats, "warm_start_uavs", None) == best.uavs:
            method = f"milp (warm start {warm})"
    schedule = None if best is None else best.schedule
    return Attempt(
        schedule=schedule,
        uavs=None if best is None else best.uavs,
        method=method,
        bound=None if top is None else top.bound,
        bound_source=None if top is None else str(top.bound_source),
        time_s=round(time.perf_counter() - t0, 3),
        time_limit_s=time_limit_s,
        code_state=code_state(),
    )


def merge(
    old: Entry | None, attempt: Attempt, spec: Spec, slotted: SlottedInstance
) -> tuple[Entry | None, Schedule | None, list[str]]:
    """The entry after an attempt: only ever better.

    Parameters
    ----------
    old
        The current entry, or None for a new instance.
    attempt
        What a solve found.
    spec
        The instance's spec (family, name).
    slotted
        The slotted instance, to verify the attempt's schedule.

    Returns
    -------
    (Entry or None, Schedule or None, list of str)
        The new entry (None when there was no entry and the attempt has no
        verified schedule), the schedule to write (None: keep the file), and
        one line per change or refusal.
    """
    notes: list[str] = []
    new_schedule: Schedule | None = None
    sched = attempt.schedule
    if sched is not None:
        sched = dataclasses.replace(sched, instance=spec.name)
        report = verify(slotted, sched)
        if not report.ok:
            notes.append(f"refused the {attempt.method} schedule: the verifier rejects it ({report.violations[0]})")
            sched = None
    if old is None and sched is None:
        return None, None, [*notes, "no verified schedule: the instance is not added"]
    uavs = old.uavs if old is not None else None
    if sched is not None and (uavs is None or sched.fleet < uavs):
        if uavs is not None:
            notes.append(f"schedule {uavs} -> {sched.fleet} UAVs ({attempt.method})")
        new_schedule, uavs = sched, sched.fleet
    assert uavs is not None
    bound = old.bound if old is not None else None
    source = old.bound_source if old is not None else None
    proof = (old.code_state, old.time_s, old.time_limit_s) if old is not None else None
    if attempt.bound is not None:
        if attempt.bound_source not in RELAXATION_SOURCES:
            notes.append(f"refused the bound {attempt.bound}: its source {attempt.bound_source!r} is not a relaxation")
        elif attempt.bound > uavs:
            notes.append(f"refused the bound {attempt.bound}: it exceeds the verified fleet {uavs} (a bug)")
        elif bound is None or attempt.bound > bound:
            if bound is not None:
                notes.append(f"bound {bound} -> {attempt.bound} ({attempt.bound_source})")
            bound, source = attempt.bound, attempt.bound_source
            proof = (attempt.code_state, attempt.time_s, attempt.time_limit_s)
    if proof is None:  # no bound at all: the run is still what the entry records
        proof = (attempt.code_state, attempt.time_s, attempt.time_limit_s)
    if new_schedule is not None or old is None:
        made = (attempt.method, attempt.code_state, attempt.time_s)
    else:
        made = (old.schedule_method, old.schedule_code_state, old.schedule_time_s)
    family_dir = spec.family
    entry = Entry(
        instance=spec.name,
        family=spec.family,
        file=old.file if old is not None else f"{family_dir}/{spec.name}.json",
        schedule=old.schedule if old is not None else f"{family_dir}/{spec.name}.schedule",
        subareas=slotted.subareas,
        mode=slotted.mode,
        horizon=slotted.horizon,
        uavs=uavs,
        bound=bound,
        bound_source=source,
        status="optimal" if bound is not None and bound >= uavs else "open",
        code_state=proof[0],
        time_s=proof[1],
        time_limit_s=proof[2],
        schedule_method=made[0],
        schedule_code_state=made[1],
        schedule_time_s=made[2],
    )
    return entry, new_schedule, notes


Solver = Callable[[SlottedInstance | PhysicalInstance, float], Attempt]


def update_library(
    root: str | os.PathLike[str] | None = None,
    *,
    time_limit_s: float = 20.0,
    add_missing: bool = True,
    resolve: bool = False,
    only: Sequence[str] = (),
    names: Collection[str] | None = None,
    specs: Sequence[Spec] | None = None,
    solver: Solver | None = None,
    log: IO[str] | None = None,
    budget_s: float | None = None,
) -> list[Entry]:
    """Add missing instances and (with ``resolve``) re-solve existing ones; entries only improve.

    The index is written after every instance, so an interrupted build resumes
    where it stopped.

    Parameters
    ----------
    root
        The library directory (created if missing); None for the repository's.
    time_limit_s
        MILP seconds per instance.
    add_missing
        Solve and add the specs not in the index yet.
    resolve
        Re-solve the instances already in the index.
    only
        Only instances whose name starts with one of these (all when empty).
    names
        Only the instances of these names (all when None).
    specs
        The instances (default: :func:`library_specs`).
    solver
        ``solver(instance, time_limit_s) -> Attempt`` (default: :func:`solve_attempt`).
    log
        A stream for one line per instance.
    budget_s
        Start no instance after this many seconds of the whole run (None: no budget).

    Returns
    -------
    list of Entry
        The index after the run.
    """
    root = _root(root)
    root.mkdir(parents=True, exist_ok=True)
    specs = library_specs() if specs is None else list(specs)
    solver = solver or solve_attempt
    started = time.perf_counter()
    current: dict[str, Entry] = {}
    if (root / META).exists():
        current = {e.instance: e for e in read_library(root).entries}
    for spec in specs:
        if (only and not spec.name.startswith(tuple(only))) or (names is not None and spec.name not in names):
            continue
        old = current.get(spec.name)
        if (old is None and not add_missing) or (old is not None and not resolve):
            continue
        if budget_s is not None and time.perf_counter() - started > budget_s:
            _say(log, f"the budget of {budget_s:g} s is spent: {spec.name} and the rest wait for the next run")
            break
        if old is not None and not same_instance_file(root / old.file, spec):
            _say(log, f"{spec.name}: its file differs from the library's definition; not re-solved (rebuild it)")
            continue
        inst = spec.parse()
        slotted = as_slotted(inst)
        attempt = solver(inst, time_limit_s)
        entry, schedule, notes = merge(old, attempt, spec, slotted)
        if entry is None:
            _say(log, f"{spec.name}: " + "; ".join(notes))
            continue
        if old is None:
            (root / entry.file).parent.mkdir(parents=True, exist_ok=True)
            write_atomic(root / entry.file, dumps(spec.data), "instance file")
        if schedule is not None:
            write_schedule(root / entry.schedule, schedule, "schedule file")
        current[spec.name] = entry
        write_index(root, current.values())
        what = "; ".join(notes) if notes else ("added" if old is None else "no improvement")
        _say(log, f"{spec.name}: {entry.status} {entry.uavs} [{entry.bound}] {attempt.time_s:.1f} s; {what}")
    return list(current.values())


def same_instance_file(path: Path, spec: Spec) -> bool:
    """True when the instance file holds exactly the spec's mapping (an entry's bound belongs to its file)."""
    try:
        return bool(json.loads(path.read_text(encoding="utf-8")) == json.loads(json.dumps(spec.data)))
    except (OSError, ValueError):
        return False


def _say(log: IO[str] | None, line: str) -> None:
    if log is not None:
        print(line, file=log, flush=True)


# --------------------------------------------------------------------------- consistency


def check_library(lib: Library) -> list[str]:
    """Every problem of a library, one line each (empty when it is consistent).

    Checks: unique names; every instance file parses; every best-known schedule
    names its instance, verifies and has the fleet the index says; ``status``
    is ``optimal`` exactly when ``bound == uavs``; no bound exceeds its fleet;
    every bound source is a relaxation.
    """
    problems: list[str] = []
    names = [e.instance for e in lib.entries]
    problems += [f"{n}: the name appears {names.count(n)} times" for n in sorted(set(names)) if names.count(n) > 1]
    for e in lib.entries:
        try:
            slotted = lib.slotted(e.instance)
            schedule = lib.best_schedule(e.instance)
            report = verify(slotted, schedule)
        except InputError as exc:
            problems.append(f"{e.instance}: {exc}")
            continue
        if schedule.instance != e.instance:
            problems.append(f"{e.instance}: the schedule names the instance {schedule.instance!r}")
        if not report.ok:
            problems.append(f"{e.instance}: the best-known schedule does not verify: {report.violations[0]}")
        if report.fleet != e.uavs:
            problems.append(f"{e.instance}: the index says {e.uavs} UAVs, the schedule uses {report.fleet}")
        if e.bound is not None and e.bound > e.uavs:
            problems.append(f"{e.instance}: the bound {e.bound} exceeds the fleet {e.uavs}")
        if e.status not in _STATUSES or (e.status == "optimal") != (e.bound == e.uavs):
            problems.append(f"{e.instance}: status {e.status!r} with bound {e.bound} and fleet {e.uavs}")
        if e.bound is not None and e.bound_source not in RELAXATION_SOURCES:
            problems.append(f"{e.instance}: the bound source {e.bound_source!r} is not a relaxation")
        if (slotted.subareas, slotted.mode, slotted.horizon) != (e.subareas, e.mode, e.horizon):
            problems.append(f"{e.instance}: subareas, mode or horizon differ from the instance file")
    return problems


def library_table(lib: Library) -> pd.DataFrame:
    """The table of docs/library.md: one row per instance, the interval [bound, uavs] and its status."""
    import pandas as pd

    df = lib.frame()
    out = pd.DataFrame(
        {
            "instance": df["instance"],
            "family": df["family"],
            "N": df["subareas"],
            "mode": df["mode"],
            "T": df["horizon"],
            "best_known": df["uavs"],
            "bound": df["bound"].astype("Int64"),
            "source": df["bound_source"].fillna("-"),
            "status": df["status"],
            "s": df["time_s"].round(1),
        }
    )
    return out


def tables(lib: Library, fmt: str = "markdown") -> str:
    """What ``uavmilp lib table`` prints (and docs/library.md shows): `summary`, then `library_table`.

    CSV gives the instance table alone, so that it stays one table.
    """
    from .report import format_table

    if fmt == "csv":
        return format_table(library_table(lib), fmt)
    return format_table(summary(lib), fmt) + "\n\n" + format_table(library_table(lib), fmt)


def summary(lib: Library) -> pd.DataFrame:
    """Per family: instances, optimal, open."""
    df = lib.frame()
    t = df.groupby("family", sort=False).agg(
        instances=("instance", "size"), optimal=("status", lambda s: int((s == "optimal").sum()))
    )
    t["open"] = t["instances"] - t["optimal"]
    t.loc["all"] = t.sum()
    return t.reset_index()


# --------------------------------------------------------------------------- the command line


def add_parser(subparsers: Any) -> None:
    """``uavmilp lib build|update|check|path|table``."""
    p = subparsers.add_parser("lib", help="the benchmark library (docs/library.md): build, update, check, path, table")
    sub = p.add_subparsers(dest="lib_command", required=True, metavar="ACTION")
    for name, text in (
        ("build", "solve and add the library's instances that are not in the index yet (resumable)"),
        ("update", "re-solve the library's instances; an entry only ever improves"),
    ):
        s = sub.add_parser(name, help=text, description=text)
        s.add_argument("--library", metavar="DIR", help="library directory (default: the one that comes with uavmilp)")
        s.add_argument("--time-limit", type=float, default=20.0, metavar="S", help="MILP seconds per instance "
                       "(default: %(default)s)")  # fmt: skip
        s.add_argument("--threads", type=int, default=1, metavar="N", help="HiGHS threads (default: %(default)s)")
        s.add_argument("--only", action="append", default=[], metavar="PREFIX",
                       help="only instances whose name starts with PREFIX (repeatable)")  # fmt: skip
        s.add_argument("--budget", type=float, default=None, metavar="S",
                       help="start no instance after S seconds of the whole run (default: none)")  # fmt: skip
        if name == "update":
            s.add_argument("--open", action="store_true", help="only the instances not yet proven optimal")
    c = sub.add_parser("check", help="check the library: every schedule verifies, optimal means bound = fleet, ...")
    c.add_argument("--library", metavar="DIR", help="library directory (default: the one that comes with uavmilp)")
    sub.add_parser("path", help="print the directory of the library that comes with uavmilp")
    t = sub.add_parser("table", help="print the library's table")
    t.add_argument("--library", metavar="DIR", help="library directory (default: the one that comes with uavmilp)")
    t.add_argument("--format", choices=("markdown", "csv", "latex"), default="markdown",
                   help="markdown (default) or latex: the families, then the instances; csv: instances")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    """Run ``uavmilp lib ...``; returns the exit status."""
    action = args.lib_command
    if action in ("build", "update"):
        if not (args.time_limit > 0 and math.isfinite(args.time_limit)):
            raise InputError("--time-limit", args.time_limit, "must be a number of seconds > 0")
        if args.threads < 1:
            raise InputError("--threads", args.threads, "must be >= 1")
        if args.budget is not None and not (args.budget >= 0 and math.isfinite(args.budget)):
            raise InputError("--budget", args.budget, "must be a number of seconds >= 0")
        root = _root(args.library) if args.library else default_library_path()
        names = None
        if action == "update" and args.open and (root / META).exists():
            names = {e.instance for e in read_library(root).entries if not e.optimal}
        entries = update_library(
            root,
            time_limit_s=args.time_limit,
            add_missing=action == "build",
            resolve=action == "update",
            only=args.only,
            names=names,
            solver=lambda inst, limit: solve_attempt(inst, limit, args.threads),
            log=sys.stderr,
            budget_s=args.budget,
        )
        opt = sum(e.optimal for e in entries)
        print(f"{root}: {len(entries)} instances, {opt} optimal, {len(entries) - opt} open")
        return 0
    if action == "path":
        print(default_library_path())
        return 0
    lib = read_library(args.library)
    if action == "check":
        problems = check_library(lib)
        for line in problems:
            print(line)
        if not problems:
            opt = sum(e.optimal for e in lib.entries)
            print(f"consistent: {len(lib)} instances, {opt} optimal, every best-known schedule verifies")
        return 1 if problems else 0
    print(tables(lib, args.format))
    return 0
