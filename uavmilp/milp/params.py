"""Typed parameters of the exact solver.

:class:`MilpParams` validates itself when built. Its fields carry the command
line flag and help text in their metadata, so the CLI and sweep configs are
generated from this one definition: a new parameter is one field here.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from typing import Any, Literal

from ..errors import InputError

MAX_THREADS = 256
"""Most HiGHS threads a run may ask for: beyond it each thread's memory alone would exhaust a large machine."""


def available_cores() -> int:
    """The cores this process may run on (what ``threads=None`` means)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _opt(flag: str, help: str, **extra: Any) -> dict[str, Any]:
    return {"flag": flag, "help": help, **extra}


@dataclass(frozen=True)
class MilpParams:
    """Parameters of ``solve(instance, "milp", params)``.

    Attributes
    ----------
    time_limit_s
        Seconds for the whole solve, every phase of it (warm start, model
        build, LP bound, search). None: no limit.
    gap
        Stop minimising the fleet once (incumbent - dual bound) / incumbent is
        at most this fraction (0.05 = 5 %). None: HiGHS's default, 1e-4;
        uavmilp reports ``optimal`` only when the bound meets the fleet anyway.
        It applies where HiGHS minimises F: ``search="min-fleet"``, and the
        last stage of the descent (its fixed-fleet steps ask yes or no).
    threads
        Cores the run may use, 1 to ``MAX_THREADS`` (at most the machine's).
        The descent asks each of its questions of a portfolio of that many
        HiGHS runs at once, one thread each, differing in their random seed;
        the first answer wins (docs/bounds.md). The LP bound and the
        ``min-fleet`` search give HiGHS that many threads. None: every core
        of the machine. 1: one HiGHS run at a time, which makes a run
        repeatable.
    scip
        Race SCIP (pyscipopt, the ``certify`` extra) in the portfolio: with
        two cores or more in the descent's portfolio (after the sortie
        racer's), one of them runs SCIP on each fixed-fleet question
        of the descent instead of a second HiGHS (docs/bounds.md). Where
        pyscipopt is not installed this changes nothing.
    sortie_racer
        Race the sortie model's branch-and-price beside the aggregated
        model's search, on a core of its own (the descent's portfolio gets
        one fewer), when the run has two cores or more and the search starts
        with a gap: the first proof ends both (docs/bounds.md, "The portfolio"). In periodic
        mode its branch-and-price takes every core instead, one worker each, and the descent
        does not run. False: the aggregated search alone.
    formulation
        A name in ``uavmilp.milp.FORMULATIONS``: ``aggregated`` (the
        symmetry-free flow, default) or ``paper`` (the paper's x/y/z model).
    resolution
        Energy step for the aggregated network: every consumption is rounded
        up and the battery down to multiples of it (a conservative model:
        its schedules verify on the real instance; it gives no bound). With
        ``auto`` unset and no resolution, the exact energies are used.
    auto_resolution
        When the exact network does not fit the memory budget, fall back:
        the sortie model at exact energies (horizon mode; column generation,
        docs/formulation.md), else coarsen the energies automatically and
        solve a conservative and a relaxed network (schedules from the first,
        proven bounds from the second).
    warm_start
        Start from the best verified heuristic schedule.
    symmetry
        Symmetry breakers in the paper formulation.
    force
        Run the MILP even when a heuristic already meets the proven bound.
    verbose
        Show HiGHS's own log on stderr.
    memory_limit_gb
        Largest estimated model memory to build (a policy; raise it on a big
        machine).
    search
        ``descent``: fix the fleet at the proven bound and ask HiGHS for any
        schedule (with as few moves as it finds); if it proves none exists,
        the bound rises by one, and so on up to the incumbent. ``min-fleet``:
        HiGHS minimises the fleet from the warm start.
    highs_options
        HiGHS options passed through to every HiGHS run, as (name, value)
        pairs (``--highs-option NAME=VALUE``, repeatable), set after
        uavmilp's own. An option HiGHS does not take is bad input. A run
        with any tolerance option set proves nothing: its infeasibility
        answers and bounds are not taken (the tolerances decide what a
        model may cut off; docs/bounds.md).
    export
        Write the model that is solved to this file before the search
        (``.lp`` or ``.mps``, by Pyomo), for inspection or other solvers.
        Setting it builds the model even where a heuristic already meets the
        bound (as ``force``). With a two-sided discretisation the relaxed
        model goes to ``<stem>-relaxed<suffix>`` and the conservative one, when
        it is solved, to the file itself.
    certify
        After the solve, ask a second engine whether some schedule has at
        most ``bound - 1`` UAVs (``Result.certificate``, docs/bounds.md):
        SCIP on the exact state network when pyscipopt is installed (the
        ``certify`` extra), else HiGHS on a second model.
    certify_time_limit_s
        Seconds for that check, on top of the solve. None: ``time_limit_s``
        again (no limit when that is None).
    """

    time_limit_s: float | None = field(
        default=None,
        metadata=_opt("--time-limit", "seconds for the whole solve, every phase of it (default: none)"),
    )
    gap: float | None = field(
        default=None,
        metadata=_opt(
            "--gap",
            "relative gap at which to stop minimising the fleet, a fraction (0.05 = 5 %%; default: HiGHS's 1e-4)",
        ),
    )
    threads: int | None = field(
        default=None,
        metadata=_opt(
            "--threads",
            "cores the run may use: the descent races that many HiGHS runs (seeds) on each question "
            "(default: every core; 1 makes a run repeatable)",
        ),
    )
    formulation: str = field(
        default="aggregated", metadata=_opt("--formulation", "MILP formulation (default: aggregated)")
    )
    resolution: float | None = field(
        default=None,
        metadata=_opt(
            "--resolution",
            "aggregated model: round energies to multiples of this step, in the instance's energy unit "
            "(conservative: its schedules verify, it gives no bound; default: exact energies)",
        ),
    )
    auto_resolution: bool = field(
        default=True,
        metadata=_opt(
            "--no-auto-resolution",
            "when the exact network is too large, do not fall back to the sortie model (horizon mode) or to coarsened "
            "energies (periodic mode)",
            negate=True,
        ),
    )
    warm_start: bool = field(
        default=True, metadata=_opt("--no-warm-start", "do not start from the best heuristic schedule", negate=True)
    )
    symmetry: bool = field(
        default=True, metadata=_opt("--no-symmetry", "paper model without symmetry breakers", negate=True)
    )
    scip: bool = field(
        default=True,
        metadata=_opt(
            "--no-scip",
            "do not race SCIP in the search's portfolio (by default one core runs SCIP on each fixed-fleet "
            "question, where pyscipopt is installed and the run has two cores or more)",
            negate=True,
        ),
    )
    sortie_racer: bool = field(
        default=True,
        metadata=_opt(
            "--no-sortie-racer",
            "do not race the sortie model's branch-and-price beside the aggregated search (by default it "
            "runs in a thread of its own where the run has two cores or more and the search starts with a gap; "
            "in periodic mode it takes every core instead of racing)",
            negate=True,
        ),
    )
    force: bool = field(
        default=False,
        metadata=_opt("--force-solve", "solve the MILP even when a heuristic already meets the proven bound"),
    )
    verbose: bool = field(default=False, metadata=_opt("--verbose", "show the HiGHS log on stderr"))
    memory_limit_gb: float = field(
        default=4.0, metadata=_opt("--memory-limit", "largest estimated model memory to build, in GB (default: 4)")
    )

    search: Literal["descent", "min-fleet"] = field(
        default="descent",
        metadata=_opt(
            "--search",
            "descent: is there a schedule with at most bound, bound + 1, ... UAVs? (default); "
            "min-fleet: HiGHS minimises the fleet",
        ),
    )
    export: str | None = field(
        default=None,
        metadata=_opt(
            "--export",
            "write the model to this .lp or .mps file before solving (builds it even when a heuristic meets the "
            "bound; two-sided: the relaxed model goes to STEM-relaxed.SUFFIX)",
        ),
    )

    highs_options: tuple[tuple[str, bool | int | float | str], ...] = field(
        default=(),
        metadata=_opt(
            "--highs-option",
            "a HiGHS option for every HiGHS run, NAME=VALUE (repeatable; a tolerance option makes the run prove "
            "nothing)",
        ),
    )

    certify: bool = field(
        default=False,
        metadata=_opt(
            "--certify",
            "after the solve, re-prove the bound on a second engine: is there a schedule with at most bound - 1 "
            "UAVs? (SCIP on the state network if pyscipopt is installed, else HiGHS on a second model); prints "
            "agrees, disagrees or undecided",
        ),
    )
    certify_time_limit_s: float | None = field(
        default=None,
        metadata=_opt(
            "--certify-time-limit",
            "seconds for --certify, on top of the solve (default: the --time-limit again; none if that is unset)",
        ),
    )

    def __post_init__(self) -> None:
        _positive("time_limit_s", self.time_limit_s)
        _positive("certify_time_limit_s", self.certify_time_limit_s)
        _positive("resolution", self.resolution)
        _positive("memory_limit_gb", self.memory_limit_gb, optional=False)
        if self.gap is not None:
            _number("gap", self.gap)
            if not 0 <= self.gap < 1:
                raise InputError("gap", self.gap, "must be a fraction in [0, 1), e.g. 0.05 for 5 %")
        if self.threads is not None and (
            isinstance(self.threads, bool) or not isinstance(self.threads, int) or not 1 <= self.threads <= MAX_THREADS
        ):
            raise InputError("threads", self.threads, f"must be an integer from 1 to {MAX_THREADS}")
        _check_highs_options(self.highs_options)
        if not isinstance(self.formulation, str):
            raise InputError("formulation", self.formulation, "must be the name of a formulation")
        if self.search not in ("descent", "min-fleet"):
            raise InputError("search", self.search, 'must be "descent" or "min-fleet"')
        if self.export is not None and not str(self.export).lower().endswith((".lp", ".mps")):
            raise InputError("export", self.export, "must end in .lp or .mps")
        flags = ("auto_resolution", "warm_start", "symmetry", "scip", "sortie_racer", "force", "verbose", "certify")
        for name in flags:
            if not isinstance(getattr(self, name), bool):
                raise InputError(name, getattr(self, name), "must be true or false")

    @staticmethod
    def flag(name: str) -> str:
        """The command line flag of a field."""
        return str(_FIELDS[name].metadata["flag"])


_FIELDS = {f.name: f for f in dataclasses.fields(MilpParams)}


def _check_highs_options(options: Any) -> None:
    if not isinstance(options, tuple):
        raise InputError("highs_options", options, "must be a tuple of (name, value) pairs")
    for pair in options:
        ok = isinstance(pair, tuple) and len(pair) == 2 and isinstance(pair[0], str) and pair[0]
        if not ok or not isinstance(pair[1], (bool, int, float, str)):
            raise InputError("highs_options", pair, "each option must be a (name, value) pair")
        if isinstance(pair[1], float) and not math.isfinite(pair[1]) and pair[0] != "time_limit":
            raise InputError("highs_options", pair, "the value must be finite")


def parse_highs_option(text: str) -> tuple[str, bool | int | float | str]:
    """``NAME=VALUE`` (the CLI's ``--highs-option``) as a (name, value) pair:
    ``true``/``false``, integers and numbers become what they say, the rest stays text."""
    name, sep, raw = text.partition("=")
    if not sep or not name.strip() or not raw.strip():
        raise InputError("--highs-option", text, "must be NAME=VALUE, e.g. random_seed=7")
    raw = raw.strip()
    value: bool | int | float | str = raw
    if raw.lower() in ("true", "false"):
        value = raw.lower() == "true"
    else:
        for kind in (int, float):
            try:
                value = kind(raw)
                break
            except ValueError:
                continue
    return name.strip(), value


def _number(name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(name, value, "must be a finite number")


def _positive(name: str, value: Any, optional: bool = True) -> None:
    if value is None and optional:
        return
    _number(name, value)
    if value <= 0:
        raise InputError(name, value, "must be > 0")
