"""The ``uavmilp`` command line. ``main(argv) -> int``.

Exit status: 0 success (including an instance proven infeasible), 1 a
schedule with violations (``verify``) or a solve that ended in error, 2 bad
input or a bad option (nothing written). No traceback reaches a user: an
unexpected failure is one line on stderr and exit status 1.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import signal
import sys
import types
import typing
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from . import __version__, commands_lib
from .discretize import as_slotted, discretize
from .errors import InputError
from .instance import SlottedInstance
from .io import check_writable, dumps, read_instance, read_schedule, write_atomic, write_instance
from .physical import PhysicalInstance
from .progress import exit_process
from .verify import verify

Command = Callable[[argparse.Namespace], int]


def _methods_help() -> str:
    from .heuristics import HEURISTICS

    lines = [f"{name}: {h.summary}" for name, h in HEURISTICS.items()]
    return "; ".join([*lines, "milp: the exact MILP (HiGHS), proven optimal or with a proven bound"])


_METAVARS = {
    "time_limit_s": "S",
    "certify_time_limit_s": "S",
    "gap": "G",
    "threads": "N",
    "resolution": "E",
    "memory_limit_gb": "GB",
    "export": "FILE",
    "highs_options": "NAME=VALUE",
}


def _add_milp_options(s: argparse.ArgumentParser) -> None:
    """One option per MilpParams field, from the field's type and metadata."""
    from .milp import FORMULATIONS, MilpParams

    g = s.add_argument_group("MILP options (--method milp)")
    hints = typing.get_type_hints(MilpParams)
    for f in dataclasses.fields(MilpParams):
        meta, dest = f.metadata, f"milp_{f.name}"
        base = _without_none(hints[f.name])
        if base is bool:
            action = "store_false" if meta.get("negate") else "store_true"
            g.add_argument(meta["flag"], dest=dest, action=action, default=None, help=meta["help"])
            continue
        extra: dict[str, Any] = {"metavar": _METAVARS.get(f.name)}
        if typing.get_origin(base) is tuple:  # a repeatable option, parsed in _milp_params
            extra.update(action="append", type=str)
        elif typing.get_origin(base) is typing.Literal:
            extra.update(type=str, choices=list(typing.get_args(base)), metavar=None)
        else:
            extra.update(type=base)
        if f.name == "formulation":
            extra.update(choices=list(FORMULATIONS), metavar=None)
        g.add_argument(meta["flag"], dest=dest, default=None, help=meta["help"], **extra)
    g.add_argument("--warm-start", metavar="SCHEDULE", help="start from this schedule file (it must verify)")


def _without_none(hint: Any) -> Any:
    """``X | None`` -> ``X``; anything else as it is."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        return args[0] if len(args) == 1 else hint
    return hint


_LIMIT_HELP = {
    "max_file_bytes": "largest instance or schedule file to read, in bytes (default: %(default)s)",
    "max_subareas": "largest number of subareas N (default: %(default)s)",
    "max_slots": "most slots a method may simulate (default: %(default)s)",
    "max_cells": "most schedule cells, UAV rows x slots (default: %(default)s)",
}


def _add_limit_options(s: argparse.ArgumentParser) -> None:
    """The size guard's policy limits (docs/limits.md), one option per Limits field."""
    from .limits import DEFAULT_LIMITS, Limits

    g = s.add_argument_group("size limits (docs/limits.md; raise them on a big machine)")
    for f in dataclasses.fields(Limits):
        flag = "--" + f.name.replace("_", "-")
        g.add_argument(flag, dest=f"limit_{f.name}", type=int, default=getattr(DEFAULT_LIMITS, f.name),
                       metavar="N", help=_LIMIT_HELP[f.name])  # fmt: skip


def _limits(args: argparse.Namespace) -> Any:
    from .limits import Limits

    return Limits(**{k[len("limit_") :]: v for k, v in vars(args).items() if k.startswith("limit_")})


def _parser() -> argparse.ArgumentParser:
    from .solving import methods

    p = argparse.ArgumentParser(
        prog="uavmilp",
        description="Fewest UAVs for continuous coverage with recharging: exact MILPs, heuristics, a verifier. "
        "File formats and result keys: docs/formats.md.",
    )
    p.add_argument("--version", action="version", version=f"uavmilp {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_solve(sub, methods())
    _add_checks(sub)
    _add_generate(sub)
    _add_sweeps(sub)
    _add_plot(sub, methods())
    commands_lib.add_parsers(sub)
    return p


def _add_solve(sub: Any, methods: tuple[str, ...]) -> None:
    s = sub.add_parser("solve", help="run a method on an instance and verify its schedule")
    s.add_argument("instance", help="slotted or physical instance (JSON)")
    s.add_argument(
        "--method", choices=methods, default="cle", metavar="METHOD",
        help=f"one of {', '.join(methods)} (default: cle). {_methods_help()}",
    )  # fmt: skip
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.add_argument("--schedule-out", metavar="FILE", help="write the verified schedule here (JSON)")
    _add_milp_options(s)
    _add_limit_options(s)


def _add_checks(sub: Any) -> None:
    """verify, discretize and show: the commands that read an instance and compute nothing big."""
    v = sub.add_parser("verify", help="check a schedule against an instance (exit 0 valid, 1 violations, 2 bad input)")
    v.add_argument("instance", help="slotted or physical instance (JSON)")
    v.add_argument("schedule", help="schedule (JSON)")
    v.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    _add_limit_options(v)

    d = sub.add_parser("discretize", help="physical instance -> slotted instance")
    d.add_argument("physical", help="physical instance (JSON)")
    d.add_argument("-o", "--output", required=True, metavar="SLOTTED", help="where to write the slotted instance")
    _add_limit_options(d)

    sh = sub.add_parser("show", help="summarise an instance, with units")
    sh.add_argument("instance", help="slotted or physical instance (JSON)")
    sh.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    _add_limit_options(sh)


def _add_sweeps(sub: Any) -> None:
    """sweep and report: benchmark runs and their tables."""
    sw = sub.add_parser("sweep", help="run methods x instances from a TOML config, resumable")
    sw.add_argument("config", help="sweep config (TOML, docs/benchmarking.md)")
    sw.add_argument("--workers", type=int, default=1, help="local worker processes (default: 1)")
    sw.add_argument("--dask-scheduler", metavar="ADDRESS", help="run on a Dask distributed cluster at ADDRESS")
    sw.add_argument("--fresh", action="store_true", help="start over: the old results file is moved aside")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")

    rp = sub.add_parser("report", help="gap report of sweep results (markdown, CSV or LaTeX)")
    rp.add_argument("results", help="results CSV written by `uavmilp sweep`")
    rp.add_argument("--by", choices=("family", "instance", "method"), default="family",
                    help="one row per family and method (default), per instance and method, or per method")  # fmt: skip
    rp.add_argument("--format", choices=("markdown", "csv", "latex"), default="markdown",
                    help="markdown (default), csv or a LaTeX tabular (booktabs)")  # fmt: skip


def _add_plot(sub: Any, methods: tuple[str, ...]) -> None:
    pl = sub.add_parser("plot", help="Gantt chart of a schedule, a cycle map, or a figure of sweep results")
    pl.add_argument("file", help="a schedule (JSON), a physical instance (with --map) or a results CSV")
    pl.add_argument("-o", "--output", required=True, metavar="FILE", help="image file (png, pdf, svg, ...)")
    pl.add_argument("--instance", help="the instance a schedule belongs to")
    pl.add_argument("--map", action="store_true", help="draw the cycles (or relief flights) of --method on a map")
    pl.add_argument(
        "--method", default="cle", choices=[m for m in methods if m != "milp"], help="method for --map (default: cle)"
    )
    pl.add_argument("--title", default=None, help="figure title (default: made from the input)")
    pl.add_argument("--slots", metavar="A:B", help="schedule plot: only slots A to B-1 (A: and :B leave an end open)")
    pl.add_argument(
        "--uavs",
        metavar="LIST",
        help="schedule plot: only these UAV rows, numbered from 0 as the chart labels them (0,3,5-9)",
    )
    pl.add_argument(
        "--max-segments",
        type=int,
        default=None,
        metavar="N",
        help="schedule plot: most bars to draw, about 30 us and 0.8 KB each (default: 1,000,000; docs/plotting.md)",
    )
    _add_limit_options(pl)


def _add_generate(sub: Any) -> None:
    from .generate import FAMILIES

    g = sub.add_parser(
        "generate",
        help="write a seeded instance of a family",
        description="Slotted families (uniform-grid, grid, line, random): station at the origin, subareas at unit "
        "spacing, a move costs move-base + move-per-unit x distance rounded up to --step. "
        "table2: a physical instance around the paper's Table II.",
    )
    g.add_argument("family", choices=FAMILIES, help="instance family")
    g.add_argument("-o", "--output", required=True, help="where to write the instance (JSON)")
    opts: list[tuple[str, type, Any, str]] = [
        ("rows", int, None, "grid rows (default: 3; table2: 4)"),
        ("cols", int, None, "grid columns (default: 3; table2: 4)"),
        ("n", int, 5, "subareas of line and random (default: %(default)s)"),
        ("horizon", int, 24, "slotted families: horizon T in slots, or the period P (default: %(default)s)"),
        ("seed", int, 0, "random: seed of the points (default: %(default)s)"),
        ("side", float, 3.0, "random: side of the square, in distance units (default: %(default)s)"),
        ("battery", float, 20.0, "battery E, in energy units (default: %(default)s)"),
        ("cover", float, 2.0, "energy of one covering slot, in energy units (default: %(default)s)"),
        ("move-base", float, 1.0, "energy of any move, in energy units (default: %(default)s)"),
        ("move-per-unit", float, 1.0, "extra move energy per distance unit, in energy units (default: %(default)s)"),
        ("step", float, 1.0, "round move energies up to multiples of this, in energy units (default: %(default)s)"),
        ("charge-slots", int, 2, "slots of charging after each arrival, Tc (default: %(default)s)"),
        ("battery-wh", float, 880.0, "table2: battery in Wh (default: %(default)s)"),
        ("charge-min", float, 5.0, "table2: charging (battery swap) time in minutes (default: %(default)s)"),
        ("slot-min", float, 2.5, "table2: travel time per hop = slot length, minutes (default: %(default)s)"),
        ("duration-min", float, 480.0, "table2: coverage duration in minutes (default: %(default)s)"),
    ]
    for name, typ, default, text in opts:
        g.add_argument(f"--{name}", type=typ, default=default, help=text)
    g.add_argument(
        "--mode",
        choices=("horizon", "periodic"),
        default="horizon",
        help="horizon: cover slots 1..T-1 from a full start; periodic: a steady state of period P "
        "(default: %(default)s)",
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    try:
        with _sigterm_interrupts():
            return _COMMANDS[args.command](args)
    except InputError as exc:
        print(f"uavmilp: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader went away (`| head`): normal in a shell
        _silence_stdout()
        return 141  # 128 + SIGPIPE, what a shell reports for a command that lost its pipe
    except KeyboardInterrupt:
        print("uavmilp: interrupted", file=sys.stderr)
        return 130
    except (MemoryError, RecursionError) as exc:
        print(f"uavmilp: error: the input is too large or too deeply nested ({type(exc).__name__})", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug: one line, never a traceback
        print(f"uavmilp: internal error: {type(exc).__name__}: {exc} (please report it)", file=sys.stderr)
        return 1


def console_main() -> None:
    """The ``uavmilp`` console script: :func:`main`, then exit.

    A HiGHS or SCIP run that had to be abandoned (uavmilp.milp.highs.race, uavmilp.milp.certify),
    or a sortie racer whose run answered first (uavmilp.milp.solve), may still be winding down in
    its thread: the process then exits at once instead of waiting for it (the answer is already
    printed; :func:`uavmilp.progress.exit_process`)."""
    exit_process(main())


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """SIGINT and SIGTERM end a run as Ctrl-C does, even where the parent ignored
    SIGINT (a shell's background job); only the main thread can set handlers."""
    if not _in_main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, _raise_interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _in_main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _raise_interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's last flush does not fail again."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())


def _milp_params(args: argparse.Namespace) -> tuple[Any, list[str]]:
    """MilpParams from the MILP options, and the flags the user set."""
    from .milp import MilpParams
    from .milp.params import parse_highs_option

    given: dict[str, Any] = {}
    for f in dataclasses.fields(MilpParams):
        value = getattr(args, f"milp_{f.name}")
        if value is not None:
            given[f.name] = value
    if "highs_options" in given:
        given["highs_options"] = tuple(parse_highs_option(text) for text in given["highs_options"])
    flags = [MilpParams.flag(name) for name in given]
    if args.warm_start:
        flags.append("--warm-start")
    try:
        return MilpParams(**given), flags
    except InputError as exc:  # name the flag the user typed
        raise InputError(MilpParams.flag(exc.field), exc.value, exc.why) from None


def _solve(args: argparse.Namespace) -> int:
    from .solving import Interrupted, solve

    if args.schedule_out:
        check_writable(args.schedule_out, "--schedule-out")
    if args.milp_export:
        check_writable(args.milp_export, "--export")
    params, flags = _milp_params(args)
    limits = _limits(args)
    instance = read_instance(args.instance, limits)
    warm = read_schedule(args.warm_start, limits) if args.warm_start else None
    if args.method != "milp" and flags:
        print(f"uavmilp: note: {', '.join(flags)} apply to --method milp only; ignored", file=sys.stderr)
    try:
        if args.method != "milp":
            result = solve(instance, args.method)
        else:
            result = solve(instance, "milp", params, warm, progress=sys.stderr)
    except Interrupted as exc:
        result = exc.result
    if args.schedule_out and result.verified and result.schedule is not None:
        write_atomic(args.schedule_out, dumps(result.schedule.to_dict()), "--schedule-out")
        print(f"uavmilp: wrote the {result.uavs}-UAV schedule to {args.schedule_out}", file=sys.stderr)
    print(json.dumps(result.to_dict()) if args.json else result.summary(), flush=True)
    if result.status == "interrupted":
        return 130
    refuted = result.certificate is not None and result.certificate.verdict == "disagrees"
    return 1 if result.status == "error" or refuted else 0


def _verify(args: argparse.Namespace) -> int:
    limits = _limits(args)
    instance = as_slotted(read_instance(args.instance, limits))
    schedule = read_schedule(args.schedule, limits)
    report = verify(instance, schedule)
    if args.json:
        violations = [{"rule": v.rule, "uav": v.uav, "slot": v.slot, "message": v.message} for v in report.violations]
        print(json.dumps({"valid": report.ok, "uavs": report.fleet, "violations": violations}))
    elif report.ok:
        print(f"valid: {report.fleet} UAVs, every rule holds")
    else:
        print(f"invalid: {len(report.violations)} violations")
        for v in report.violations:
            print(f"  {v}")
    return 0 if report.ok else 1


def _discretize(args: argparse.Namespace) -> int:
    check_writable(args.output, "--output")
    physical = read_instance(args.physical, _limits(args))
    if not isinstance(physical, PhysicalInstance):
        raise InputError("physical", args.physical, "is already a slotted instance (expected uavmilp-physical/1)")
    slotted = discretize(physical)
    write_instance(args.output, slotted, "--output")
    print(f"uavmilp: wrote the slotted instance ({slotted.subareas} subareas, T = {slotted.horizon}) to {args.output}")
    return 0


def _show(args: argparse.Namespace) -> int:
    raw = read_instance(args.instance, _limits(args))
    info = _describe(raw)
    if args.json:
        print(json.dumps({key: value for key, _, value, _ in info}))
        return 0
    width = max(len(label) for _, label, _, _ in info)
    for _, label, value, unit in info:
        if isinstance(value, list) and len(value) > 12:
            value = f"{value[:12]} ... ({len(value)} values)"
        print(f"{label:<{width}}  {value}{'  ' + unit if unit else ''}")
    return 0


def _describe(raw: SlottedInstance | PhysicalInstance) -> list[tuple[str, str, Any, str]]:
    """Every number of ``show``: (JSON key, label, value, unit)."""
    inst = as_slotted(raw)
    physical = isinstance(raw, PhysicalInstance)
    energy = "Wh" if physical else "energy units"
    off = inst.move[~np.eye(inst.subareas + 1, dtype=bool)]
    length = "period P" if inst.mode == "periodic" else "horizon T"
    info: list[tuple[str, str, Any, str]] = [
        ("name", "name", inst.name, ""),
        ("kind", "kind", "physical" if physical else "slotted", ""),
        ("subareas", "subareas N", inst.subareas, ""),
        ("mode", "mode", inst.mode, ""),
        ("horizon", length, inst.horizon, "slots"),
        ("battery", "battery E", inst.battery, energy),
        ("cover_energy_min", "cover energy, least", float(inst.cover[1:].min()), f"{energy} per slot"),
        ("cover_energy_max", "cover energy, most", float(inst.cover[1:].max()), f"{energy} per slot"),
        ("move_energy_min", "move energy, least", float(off.min()), f"{energy} per move"),
        ("move_energy_max", "move energy, most", float(off.max()), f"{energy} per move"),
        ("charge_slots", "charge slots Tc", inst.charge_slots, "slots after each arrival"),
        ("uniform", "uniform energies", inst.is_uniform, ""),
        (
            "direct_cover_slots",
            "cover slots of a direct sortie 0 -> j -> 0",
            [inst.direct_cover_slots(j) for j in range(1, inst.subareas + 1)],
            "slots, per subarea j",
        ),
    ]
    if isinstance(raw, PhysicalInstance):
        info += [
            ("hover_power_w", "hover power", round(raw.hover_power_w, 3), "W"),
            ("transmit_power_w", "transmit power", raw.transmit_power_w, "W"),
            ("travel_power_w", "travel power", round(raw.travel_power_w, 3), "W"),
            ("slot_min", "slot (travel time per hop)", raw.slot_min, "min"),
        ]
    return info


def _generate(args: argparse.Namespace) -> int:
    from .generate import Energies, generate, table2
    from .physical import physical_from_dict

    check_writable(args.output, "--output")
    if args.family == "table2":
        rows = 4 if args.rows is None else args.rows
        cols = 4 if args.cols is None else args.cols
        data = table2(rows, cols, args.battery_wh, args.charge_min, args.slot_min, args.duration_min, args.mode)
        physical_from_dict(data)  # validate before writing
        write_atomic(args.output, dumps(data), "--output")
        print(f"uavmilp: wrote the physical instance {data['name']} to {args.output}")
        return 0
    en = Energies(args.battery, args.cover, args.move_base, args.move_per_unit, args.step, args.charge_slots)
    inst = generate(
        args.family,
        rows=3 if args.rows is None else args.rows,
        cols=3 if args.cols is None else args.cols,
        n=args.n,
        side=args.side,
        horizon=args.horizon,
        seed=args.seed,
        mode=args.mode,
        energies=en,
    )
    write_instance(args.output, inst, "--output")
    print(f"uavmilp: wrote the instance {inst.name} to {args.output}")
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from .sweep import load_config, run_sweep

    if args.workers < 1:
        raise InputError("--workers", args.workers, "must be >= 1")
    sweep = load_config(args.config)
    made = run_sweep(
        sweep, workers=args.workers, dask_scheduler=args.dask_scheduler, progress=not args.no_progress, fresh=args.fresh
    )
    print(f"{sweep.name}: {made} runs made, {len(sweep.tasks) - made} already done; results in {sweep.output}")
    return 0


def _report(args: argparse.Namespace) -> int:
    from .report import markdown, read_results, report_warnings

    df = read_results(args.results)
    print(markdown(df, provenance=True, by=args.by, fmt=args.format))
    for warning in report_warnings(df):
        print(f"uavmilp: warning: {warning}", file=sys.stderr)
    return 0


def _plot(args: argparse.Namespace) -> int:
    from . import plot

    plot.check_plot_path(args.output)
    check_writable(args.output, "--output")
    window = {"--slots": args.slots, "--uavs": args.uavs, "--max-segments": args.max_segments}
    if args.file.endswith(".csv") or args.map:
        for flag, value in window.items():
            if value is not None:
                raise InputError(flag, value, "applies to a schedule plot (SCHEDULE --instance INSTANCE) only")
    if args.file.endswith(".csv"):
        from .report import read_results

        fig = plot.results_figure(read_results(args.file), title=args.title)
    elif args.map:
        from .solving import solve

        raw = read_instance(args.file, _limits(args))
        if not isinstance(raw, PhysicalInstance):
            raise InputError("file", args.file, "--map needs a physical instance (it has coordinates)")
        r = solve(raw, args.method)
        stats = r.stats
        cycles = [list(c.subareas) for c in getattr(stats, "cycles", ())] or [[j] for j in range(1, raw.subareas + 1)]
        title = args.title or f"{raw.name}: {args.method}, {r.uavs} UAVs (verified)"
        fig = plot.cycle_map(raw, cycles, title)
    else:
        if not args.instance:
            raise InputError("--instance", None, "a schedule plot needs the instance it belongs to")
        limits = _limits(args)
        instance, schedule = read_instance(args.instance, limits), read_schedule(args.file, limits)
        slots = plot.parse_slots(args.slots) if args.slots is not None else None
        uavs = plot.parse_uavs(args.uavs, schedule.rows) if args.uavs is not None else None
        segments = plot.GANTT_MAX_SEGMENTS if args.max_segments is None else args.max_segments
        guard = {"max_cells": limits.max_cells, "max_segments": segments}
        try:
            fig = plot.gantt(instance, schedule, title=args.title, slots=slots, uavs=uavs, **guard)
        except InputError as e:  # the library names its parameters; the user typed options
            flag = "--" + e.field.replace("_", "-")
            if flag not in (*window, "--max-cells"):
                raise
            raise InputError(flag, window.get(flag) or e.value, e.why) from None
    plot.save_figure(fig, args.output)
    print(f"uavmilp: wrote {args.output}")
    return 0


_COMMANDS: dict[str, Command] = {
    "solve": _solve,
    "verify": _verify,
    "discretize": _discretize,
    "show": _show,
    "generate": _generate,
    "sweep": _sweep,
    "report": _report,
    "plot": _plot,
    **commands_lib.COMMANDS,
}

if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
