"""What every method returns: a typed :class:`Result`.

As linopy does, the solver's *termination* (why it stopped) and the result's
*status* (what the answer is) are kept apart. Every result carries a proven
lower bound and a gap. ``uavs`` is always the fleet of a schedule that the
verifier accepted, or None; the paper's own accounting of the cycle heuristics
is reported beside it as ``paper_uavs``.

Results are built in one place only (:mod:`uavmilp.solving`), by one status
rule:

* ``infeasible``: proven that no schedule exists (within ``max_uavs``).
* ``optimal``: a verified schedule whose fleet equals a proven lower bound.
* ``feasible``: a verified schedule, with the best proven bound.
* ``no_solution``: no schedule found (a limit, or a heuristic that cannot
  handle the instance), and none proven impossible.
* ``error``: the solver failed with nothing to show, or the verifier rejected
  the schedule a method produced (a bug, reported with the broken rules).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, runtime_checkable

from .schedule import Schedule
from .verify import Report


class Status(enum.StrEnum):
    """What the answer is (``status`` in docs/formats.md)."""

    OPTIMAL = "optimal"
    FEASIBLE = "feasible"
    INFEASIBLE = "infeasible"
    NO_SOLUTION = "no_solution"
    INTERRUPTED = "interrupted"
    ERROR = "error"


class Termination(enum.StrEnum):
    """Why the method stopped."""

    COMPLETED = "completed"  # a heuristic ran to its end
    BOUND_MET = "bound_met"  # a verified schedule met a proven bound: no search needed
    OPTIMAL = "optimal"  # HiGHS proved optimality
    INFEASIBLE = "infeasible"  # proven infeasible
    CUTOFF = "cutoff"  # proven: no schedule below the objective cutoff
    GAP_LIMIT = "gap_limit"  # HiGHS stopped at its gap tolerance (it says "optimal"; its objective is no bound)
    TIME_LIMIT = "time_limit"
    ITERATION_LIMIT = "iteration_limit"
    INTERRUPTED = "interrupted"
    MEMORY_LIMIT = "memory_limit"
    TOO_LARGE = "too_large"  # the model would not fit the memory budget
    UNSUPPORTED = "unsupported"  # the method cannot handle this instance
    SOLVER_ERROR = "solver_error"


WHY: dict[Termination, str] = {
    Termination.COMPLETED: "the method ran to its end",
    Termination.BOUND_MET: "a verified schedule meets a proven lower bound, so no search was needed",
    Termination.OPTIMAL: "the search ended with a proof",
    Termination.INFEASIBLE: "it is proven that no schedule exists",
    Termination.CUTOFF: "it is proven that no better schedule exists",
    Termination.GAP_LIMIT: "HiGHS stopped at the requested gap",
    Termination.TIME_LIMIT: "the time limit was reached",
    Termination.ITERATION_LIMIT: "the solver reached an iteration limit",
    Termination.INTERRUPTED: "the run was interrupted (Ctrl-C or SIGTERM)",
    Termination.MEMORY_LIMIT: "the solver ran out of memory",
    Termination.TOO_LARGE: "the model would not fit the memory limit",
    Termination.UNSUPPORTED: "the method cannot handle this instance",
    Termination.SOLVER_ERROR: "the solver failed",
}
"""Why a run stopped, as the end of a sentence (the status line of ``uavmilp solve``)."""


class BoundSource(enum.StrEnum):
    """Where the proven lower bound comes from (docs/bounds.md)."""

    COMBINATORIAL = "combinatorial"
    LP = "lp"  # the LP relaxation of the exact (or a relaxed) model, rounded up
    MILP = "milp"  # HiGHS's dual bound, rounded up
    RELAXED = "relaxed"  # the optimum of a relaxed (rounded-down) discretisation
    DESCENT = "descent"  # a fleet proven infeasible one below
    SORTIE_LP = "sortie_lp"  # the sortie model's column-generation LP (or its Lagrangian bound), rounded up


@dataclass(frozen=True)
class CycleInfo:
    """One cycle of a cycle heuristic.

    Attributes
    ----------
    subareas
        The cycle's subareas in visiting order.
    spares
        k, the spares the paper's Theorem 2 gives the cycle (continuous time
        on a physical instance).
    slotted_spares
        The UAVs beyond ``len(subareas)`` that its verified slotted schedule
        uses.
    dwell_slots
        Slots each UAV covers each subarea of the cycle per sortie.
    coverage_per_subarea
        T_cov / n of Theorem 2, in minutes (physical) or slots, when known.
    """

    subareas: tuple[int, ...]
    spares: int
    slotted_spares: int
    dwell_slots: int
    coverage_per_subarea: float | None = None


@dataclass(frozen=True)
class CycleStats:
    """Statistics of SM, CLE and cycles-opt.

    ``paper_uavs`` is the paper's own count N + Σk (None for cycles-opt, which
    the paper does not have); ``setting`` says whether the cycles were found in
    continuous time (a physical instance) or in slots.
    """

    cycles: tuple[CycleInfo, ...]
    paper_uavs: int | None
    setting: str
    candidates: int | None = None
    optimal_among: str | None = None
    notes: tuple[str, ...] = ()

    def to_dict(self, subareas: int) -> dict[str, Any]:
        out: dict[str, Any] = {
            "cycles": [
                {
                    "subareas": list(c.subareas),
                    "spares": c.spares,
                    "slotted_spares": c.slotted_spares,
                    "dwell_slots": c.dwell_slots,
                    **({} if c.coverage_per_subarea is None else {"coverage_per_subarea": c.coverage_per_subarea}),
                }
                for c in self.cycles
            ],
            "setting": self.setting,
        }
        if self.paper_uavs is not None:
            out["paper_uavs"] = self.paper_uavs
            out["paper_additional_uavs"] = self.paper_uavs - subareas
        if self.candidates is not None:
            out["candidates"] = self.candidates
        if self.optimal_among is not None:
            out["optimal_among"] = self.optimal_among
        if self.notes:
            out["notes"] = list(self.notes)
        return out

    def summary_rows(self, subareas: int) -> list[tuple[str, Any]]:
        rows: list[tuple[str, Any]] = []
        if self.paper_uavs is not None:
            rows.append(("paper's count N + Σk", f"{self.paper_uavs}   (Theorem 2, not a verified schedule)"))
        if self.optimal_among is not None:
            rows.append(("optimal among", self.optimal_among))
        return rows + [("note", n) for n in self.notes]

    def summary_tail(self) -> list[str]:
        return ["", _cycle_table(self)] if self.cycles else []


@dataclass(frozen=True)
class SparesStats:
    """Statistics of the shared-spares heuristic: the fleet its plan predicts
    and the longest direct sortie (in cover slots)."""

    predicted_uavs: int
    max_dwell_slots: int

    def to_dict(self, subareas: int) -> dict[str, Any]:
        return {"predicted_uavs": self.predicted_uavs, "max_dwell_slots": self.max_dwell_slots}

    def summary_rows(self, subareas: int) -> list[tuple[str, Any]]:
        return [("longest direct sortie", f"{self.max_dwell_slots} cover slots")]

    def summary_tail(self) -> list[str]:
        return []


@dataclass(frozen=True)
class ProofStep:
    """One question the exact search asked, and its answer: a line of the proof log.

    A ``descent`` bound rests on the steps whose outcome is ``infeasible``:
    each is a proof, by ``engine`` on ``model``, that no schedule has at most
    ``fleet`` UAVs.

    Attributes
    ----------
    fleet
        The question: is there a schedule with at most this many UAVs? (For a
        ``min-fleet`` step, the least fleet it searched from.)
    outcome
        ``found``, a termination (``infeasible``, ``time_limit``, ...), or the
        verdict of a cross-check on the state network.
    engine, model
        Who answered, and on which model (``HiGHS 1.16.1``, ``the state network``).
    nodes, seconds
        The branch-and-bound nodes and the wall-clock seconds of the answer.
    racer, racers
        Which run of a portfolio answered (0-based; its HiGHS ``random_seed``), and
        how many raced on the question (1: no portfolio).
    """

    fleet: int
    outcome: str
    engine: str = ""
    model: str = ""
    nodes: int | None = None
    seconds: float | None = None
    racer: int = 0
    racers: int = 1

    def to_dict(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if v not in (None, "")}

    def describe(self) -> str:
        how = [f"{self.nodes} nodes" if self.nodes is not None else "", f"{self.seconds:.3g} s" if self.seconds else ""]
        if self.racers > 1:
            how.append(f"racer {self.racer} of {self.racers}")
        detail = ", ".join(h for h in how if h)
        return f"at most {self.fleet} UAVs: {self.outcome.replace('_', ' ')}" + (f" ({detail})" if detail else "")


@dataclass(frozen=True)
class MilpStats:
    """What the exact solver did: model sizes, phase times, bounds, warm start.

    Times are wall-clock seconds; ``lp_bound`` is the LP relaxation's optimum
    rounded up and ``dual_bound`` HiGHS's final dual bound (unrounded), both of
    the model that was solved (see ``resolution``). ``descent`` lists the
    fleets the feasibility descent tried and what HiGHS said of each (the proof log,
    :class:`ProofStep`). With a resolution, two
    models are solved (two-sided discretisation, docs/bounds.md): a relaxed
    one, whose optimum or bound ``relaxed_bound`` bounds the real instance,
    and a conservative one, whose schedule (``conservative_uavs``) verifies on
    it; ``resolution_auto`` says that the step was chosen because the exact
    network did not fit.
    """

    formulation: str
    resolution: float | None = None
    resolution_auto: bool | None = None
    relaxed_bound: int | None = None
    conservative_uavs: int | None = None
    network_states: int | None = None
    network_arcs: int | None = None
    variables: int | None = None
    constraints: int | None = None
    network_s: float | None = None
    build_s: float | None = None
    handoff_s: float | None = None
    lp_s: float | None = None
    search_s: float | None = None
    lp_bound: int | None = None
    lp_model: str | None = None
    dual_bound: float | None = None
    nodes: int | None = None
    highs_status: str | None = None
    warm_start_method: str | None = None
    warm_start_uavs: int | None = None
    warm_start_accepted: bool | None = None
    search: str | None = None
    descent: tuple[ProofStep, ...] = ()
    notes: tuple[str, ...] = ()

    def to_dict(self, subareas: int) -> dict[str, Any]:
        out = {k: v for k, v in self.__dict__.items() if v is not None and k not in ("notes", "descent")}
        if self.descent:
            out["descent"] = [step.to_dict() for step in self.descent]
        if "dual_bound" in out:
            out["milp_dual_bound"] = out.pop("dual_bound")
        if self.notes:
            out["notes"] = list(self.notes)
        return out

    def summary_rows(self, subareas: int) -> list[tuple[str, Any]]:
        rows: list[tuple[str, Any]] = [("formulation", self.formulation)]
        if self.resolution is not None:
            how = " (chosen automatically: the exact network does not fit)" if self.resolution_auto else ""
            rows.append(("energy resolution", f"{self.resolution:.6g}{how}"))
            low = "-" if self.relaxed_bound is None else self.relaxed_bound
            high = "-" if self.conservative_uavs is None else self.conservative_uavs
            rows.append(("two-sided discretisation", f"relaxed model bound {low}, conservative model fleet {high}"))
        if self.variables is not None:
            rows.append(("model size", f"{self.variables} variables, {self.constraints} constraints"))
        if self.warm_start_method is not None:
            accepted = {True: "accepted by HiGHS", False: "not accepted by HiGHS", None: "not handed over"}
            start = f"{self.warm_start_method}, {self.warm_start_uavs} UAVs ({accepted[self.warm_start_accepted]})"
            rows.append(("warm start", start))
        if self.lp_bound is not None:
            of = f"   (the LP of {self.lp_model})" if self.lp_model else ""
            rows.append(("LP bound (rounded up)", f"{self.lp_bound}{of}"))
        if self.descent:
            steps = "; ".join(step.describe() for step in self.descent)
            rows.append(("descent", steps))
        phases = [
            (name, value)
            for name, value in (
                ("network", self.network_s),
                ("build", self.build_s),
                ("hand-off", self.handoff_s),
                ("LP", self.lp_s),
                ("search", self.search_s),
            )
            if value is not None
        ]
        if phases:
            rows.append(("phase times", ", ".join(f"{n} {v:.2f} s" for n, v in phases)))
        return rows + [("note", n) for n in self.notes]

    def summary_tail(self) -> list[str]:
        return []


@runtime_checkable
class Stats(Protocol):
    """What a method's statistics give a Result: its JSON keys and its summary lines.

    A heuristic or formulation with statistics of its own defines a class
    with these methods in its own module; nothing here lists the methods."""

    def to_dict(self, subareas: int) -> dict[str, Any]:
        """Keys added to ``Result.to_dict()``."""
        ...

    def summary_rows(self, subareas: int) -> list[tuple[str, Any]]:
        """(label, value) rows of ``Result.summary()``."""
        ...

    def summary_tail(self) -> list[str]:
        """Lines printed after the rows (a table), or none."""
        ...


Verdict = Literal["agrees", "disagrees", "undecided"]


@dataclass(frozen=True)
class Certificate:
    """A second engine's answer on a result's bound (``--certify``, docs/bounds.md).

    A bound L is the claim that no schedule has at most L - 1 UAVs; the
    certificate is that question asked again on another engine or model.

    Attributes
    ----------
    question_fleet
        k = L - 1: "is there a schedule with at most k UAVs?"
    engine
        ``scip``, ``highs`` (a second model only), or ``none``.
    model
        ``state network`` or ``paper`` (empty when nothing ran).
    verdict
        ``agrees`` (the engine proves no such schedule), ``disagrees`` (it found
        one, which the verifier accepts: ``schedule``) or ``undecided``.
    termination
        Why the engine stopped: ``infeasible`` (the proof), ``optimal`` (a
        schedule found), ``time_limit``, ``interrupted``, ``too_large``,
        ``unsupported`` (no second engine), ``solver_error``.
    nodes
        Branch-and-bound nodes, when the engine ran.
    seconds
        Wall-clock seconds of the check (model build included).
    detail
        A sentence on what happened, for people.
    schedule
        With ``disagrees``: the verified schedule with at most k UAVs.
    """

    question_fleet: int
    engine: str
    model: str
    verdict: Verdict
    termination: Termination
    nodes: int | None
    seconds: float
    detail: str
    schedule: Schedule | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """The ``certificate`` object of ``uavmilp solve --json``."""
        out: dict[str, Any] = {
            "question_fleet": self.question_fleet,
            "engine": self.engine,
            "model": self.model,
            "verdict": self.verdict,
            "termination": str(self.termination),
            "nodes": self.nodes,
            "seconds": round(self.seconds, 6),
            "detail": self.detail,
        }
        if self.schedule is not None:
            out["schedule_uavs"] = self.schedule.fleet
            out["schedule"] = self.schedule.to_dict()
        return out

    def summary(self) -> str:
        """One line: the verdict, what the engine said, and its time."""
        nodes = "" if self.nodes is None else f", {self.nodes} node{'' if self.nodes == 1 else 's'}"
        return f"{self.verdict} (at most {self.question_fleet} UAVs?): {self.detail} ({self.seconds:.2f} s{nodes})"


@dataclass(frozen=True)
class Result:
    """The answer of one method on one instance.

    Attributes
    ----------
    instance, method
        Names of the instance and the method.
    status
        :class:`Status`: optimal, feasible, infeasible, no_solution or error.
    termination
        :class:`Termination`: why the method stopped.
    uavs
        The fleet of the verified schedule behind the result, or None.
    subareas
        N, for ``additional_uavs``.
    bound
        A proven lower bound on the optimal fleet, or None.
    bound_source
        Where ``bound`` comes from.
    time_s
        Wall-clock seconds of the whole run.
    verified
        True when the verifier accepted the schedule behind ``uavs``.
    schedule
        That schedule (or the rejected one, for an ``error`` from the verifier).
    report
        The verifier's report on ``schedule``.
    message
        A sentence on what happened, for people.
    stats
        Per-method statistics (:class:`CycleStats`, :class:`SparesStats`,
        :class:`MilpStats`) or None.
    continuous_bound
        Physical instances: a lower bound for the paper's continuous-time
        problem (minutes, flight-only energies). It bounds the slotted fleet
        too; how far it lies below ``bound`` is what the slots cost.
    certificate
        With ``MilpParams(certify=True)``: a second engine's answer on
        ``bound`` (:class:`Certificate`), or None.
    """

    instance: str
    method: str
    status: Status
    termination: Termination
    uavs: int | None
    subareas: int
    bound: int | None
    bound_source: BoundSource | None
    time_s: float
    verified: bool
    schedule: Schedule | None = field(default=None, repr=False)
    report: Report | None = field(default=None, repr=False)
    message: str = ""
    stats: Stats | None = field(default=None, repr=False)
    continuous_bound: int | None = None
    certificate: Certificate | None = None

    @property
    def additional_uavs(self) -> int | None:
        """The paper's "additional UAVs": ``uavs - N``."""
        return None if self.uavs is None else self.uavs - self.subareas

    @property
    def gap(self) -> float | None:
        """``(uavs - bound) / uavs``; 0 when the fleet is proven optimal, None
        when either is unknown."""
        if not self.verified or self.uavs is None or self.bound is None or self.uavs == 0:
            return None
        return max(0.0, (self.uavs - self.bound) / self.uavs)

    @property
    def certified(self) -> bool:
        """True when a proven bound equals the verified fleet (and no certificate refutes the bound)."""
        refuted = self.certificate is not None and self.certificate.verdict == "disagrees"
        proven = self.verified and self.uavs is not None and self.bound is not None and self.bound >= self.uavs
        return proven and not refuted

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of ``uavmilp solve --json`` (keys in docs/formats.md)."""
        out: dict[str, Any] = {
            "instance": self.instance,
            "method": self.method,
            "status": str(self.status),
            "termination": str(self.termination),
            "uavs": self.uavs,
            "additional_uavs": self.additional_uavs,
            "bound": self.bound,
            "bound_source": None if self.bound_source is None else str(self.bound_source),
            "gap": self.gap,
            "certified": self.certified,
            "time_s": round(self.time_s, 6),
            "verified": self.verified,
        }
        if self.continuous_bound is not None:
            out["continuous_bound"] = self.continuous_bound
        if self.message:
            out["message"] = self.message
        if self.report is not None and not self.report.ok:
            out["violations"] = [str(v) for v in self.report.violations[:20]]
        if self.stats is not None:
            out.update(self.stats.to_dict(self.subareas))
        if self.certificate is not None:
            out["certificate"] = self.certificate.to_dict()
        return out

    def summary(self) -> str:
        """The table that ``uavmilp solve`` prints."""
        rows: list[tuple[str, Any]] = [
            ("instance", self.instance),
            ("method", self.method),
            ("status", self.status_line()),
        ]
        if self.message:
            rows.append(("message", self.message))
        verified = "verified" if self.verified else "no verified schedule"
        rows.append(("UAVs (verified fleet)", f"{self.uavs if self.uavs is not None else '-'}   ({verified})"))
        if self.additional_uavs is not None:
            rows.append(("additional UAVs (beyond N)", self.additional_uavs))
        source = f" ({self.bound_source})" if self.bound_source is not None else ""
        rows.append(("proven lower bound", f"{self.bound if self.bound is not None else '-'}{source}"))
        if self.continuous_bound is not None:
            rows.append(
                (
                    "continuous-time bound",
                    f"{self.continuous_bound}   (the paper's model in minutes, where every hop takes one full slot: "
                    "its assumption 4)",
                )
            )
        gap = self.gap
        rows.append(("gap (UAVs - bound) / UAVs", "-" if gap is None else f"{100 * gap:.1f} %"))
        if self.certified:
            rows.append(("certified optimal", "yes, in the slotted model: the verified fleet equals the proven bound"))
        if self.certificate is not None:
            rows.append(("certificate", self.certificate.summary()))
        if self.stats is not None:
            rows += self.stats.summary_rows(self.subareas)
        rows.append(("time", f"{self.time_s:.3f} s"))
        width = max(len(k) for k, _ in rows)
        lines = [f"{k:<{width}}  {v}" for k, v in rows]
        if self.stats is not None:
            lines += self.stats.summary_tail()
        if self.report is not None and not self.report.ok:
            lines += ["", "verifier violations:"] + [f"  {v}" for v in self.report.violations[:20]]
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.summary()

    def status_line(self) -> str:
        """The status and why the run stopped, as one sentence."""
        why = WHY[self.termination]
        if self.status == Status.OPTIMAL and self.termination not in (Termination.OPTIMAL, Termination.BOUND_MET):
            return f"optimal: the verified schedule meets the proven bound (the search itself stopped: {why})"
        if self.status == Status.INFEASIBLE:
            return "infeasible: it is proven that no schedule exists"
        if self.status == Status.ERROR and self.termination == Termination.COMPLETED:
            return "error: the verifier rejects the schedule the method made"
        return f"{self.status}: {why}"


def _cycle_table(stats: CycleStats) -> str:
    """Cycles with plain-word headers: k of Theorem 2 vs the spares its slotted
    schedule needed, and how long each UAV covers each subarea."""
    head = f"{'cycle':>5}  {'subareas':<28} {'spares (Theorem 2)':>18} {'spares (slotted)':>16} {'slots per visit':>15}"
    lines = [head]
    for i, c in enumerate(stats.cycles, 1):
        subs = " ".join(str(j) for j in c.subareas)
        if len(subs) > 28:
            subs = subs[:25] + "..."
        lines.append(f"{i:>5}  {subs:<28} {c.spares:>18} {c.slotted_spares:>16} {c.dwell_slots:>15}")
    return "\n".join(lines)


__all__ = [
    "BoundSource",
    "Certificate",
    "CycleInfo",
    "CycleStats",
    "MilpStats",
    "Result",
    "SparesStats",
    "Stats",
    "Status",
    "Termination",
]
