"""The ``uavmilp`` command line (SPEC §7). ``main(argv) -> int``.

Exit status: 0 success, 1 a schedule with violations (``verify``) or a solve
that ended in error, 2 bad input (nothing written).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import __version__
from .discretize import discretize
from .errors import InputError
from .instance import SlottedInstance
from .io import dumps, read_instance, read_schedule, write_atomic, write_instance
from .methods import METHODS, slotted, solve
from .physical import PhysicalInstance, physical_from_dict
from .result import Result
from .verify import verify


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="uavmilp",
        description="Fewest UAVs for continuous coverage with recharging: exact MILPs, heuristics, a verifier.",
    )
    p.add_argument("--version", action="version", version=f"uavmilp {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    s = sub.add_parser("solve", help="run a method on an instance and verify its schedule")
    s.add_argument("instance", help="slotted or physical instance (JSON)")
    s.add_argument("--method", choices=METHODS, default="cle")
    s.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    s.add_argument("--schedule-out", metavar="FILE", help="write the verified schedule here")
    s.add_argument("--time-limit", type=float, default=None, metavar="S", help="MILP time limit in seconds")
    s.add_argument("--gap", type=float, default=None, metavar="G", help="MILP relative gap to stop at")
    s.add_argument("--threads", type=int, default=None, metavar="N", help="HiGHS threads")
    s.add_argument(
        "--formulation",
        choices=("aggregated", "paper"),
        default="aggregated",
        help="MILP formulation: the symmetry-free flow (default) or the paper's x/y/z",
    )
    s.add_argument(
        "--resolution",
        type=float,
        default=None,
        metavar="E",
        help="aggregated model: round consumptions up to multiples of E (conservative)",
    )
    s.add_argument("--no-warm-start", action="store_true", help="MILP without the heuristic warm start")
    s.add_argument("--no-symmetry", action="store_true", help="MILP without symmetry breakers")
    s.add_argument("--verbose", action="store_true", help="show the HiGHS log on stderr")
    s.add_argument(
        "--force-solve", action="store_true", help="solve the MILP even when a heuristic already meets the bound"
    )

    v = sub.add_parser("verify", help="check a schedule against an instance")
    v.add_argument("instance")
    v.add_argument("schedule")
    v.add_argument("--json", action="store_true")

    d = sub.add_parser("discretize", help="physical instance -> slotted instance")
    d.add_argument("physical")
    d.add_argument("-o", "--output", required=True, metavar="SLOTTED")

    sh = sub.add_parser("show", help="summarise an instance")
    sh.add_argument("instance")
    sh.add_argument("--json", action="store_true")

    g = sub.add_parser("generate", help="write a seeded instance of a family")
    g.add_argument("family", choices=("uniform-grid", "grid", "line", "random", "table2"))
    g.add_argument("-o", "--output", required=True)
    for name, typ, default in (
        ("rows", int, 3),
        ("cols", int, 3),
        ("n", int, 5),
        ("horizon", int, 24),
        ("seed", int, 0),
        ("side", float, 3.0),
        ("battery", float, 20.0),
        ("cover", float, 2.0),
        ("move-base", float, 1.0),
        ("move-per-unit", float, 1.0),
        ("step", float, 1.0),
        ("charge-slots", int, 2),
        ("battery-wh", float, 880.0),
        ("charge-min", float, 5.0),
        ("slot-min", float, 2.5),
        ("duration-min", float, 480.0),
    ):
        g.add_argument(f"--{name}", type=typ, default=default)
    g.add_argument("--mode", choices=("horizon", "periodic"), default="horizon")

    sw = sub.add_parser("sweep", help="run methods x instances from a TOML config, resumable")
    sw.add_argument("config")
    sw.add_argument("--workers", type=int, default=1, help="local worker processes")
    sw.add_argument("--dask-scheduler", metavar="ADDRESS", help="run on a Dask distributed cluster")
    sw.add_argument("--no-progress", action="store_true")

    rp = sub.add_parser("report", help="markdown gap report of sweep results")
    rp.add_argument("results")

    pl = sub.add_parser("plot", help="Gantt chart of a schedule, a cycle map, or a sweep figure")
    pl.add_argument("file", help="schedule JSON, instance (with --map) or results CSV")
    pl.add_argument("-o", "--output", required=True, metavar="PNG")
    pl.add_argument("--instance", help="the instance a schedule belongs to")
    pl.add_argument("--map", action="store_true", help="draw the cycles (or relief flights) of --method")
    pl.add_argument("--method", default="cle", choices=("sm", "cle", "spares", "cycles-opt"))
    pl.add_argument("--title", default=None)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    try:
        return _COMMANDS[args.command](args)
    except InputError as exc:
        print(f"uavmilp: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("uavmilp: interrupted", file=sys.stderr)
        return 130


def _solve(args: argparse.Namespace) -> int:
    instance = read_instance(args.instance)
    options: dict[str, Any] = {}
    if args.method == "milp":
        for key in ("time_limit", "gap", "threads"):
            value = getattr(args, key)
            if value is not None:
                if value < 0 or (key == "threads" and value < 1):
                    raise InputError(f"--{key.replace('_', '-')}", value, "must be positive")
                options[key] = value
        options["formulation"] = args.formulation
        if args.resolution is not None:
            if not args.resolution > 0:
                raise InputError("--resolution", args.resolution, "must be > 0")
            options["resolution"] = args.resolution
        options["warm_start"] = not args.no_warm_start
        options["symmetry"] = not args.no_symmetry
        options["verbose"] = args.verbose
        options["force"] = args.force_solve
        options["progress"] = sys.stderr
    result = solve(instance, args.method, **options)
    if args.schedule_out and result.schedule is not None and result.verified:
        write_atomic(args.schedule_out, dumps(result.schedule.to_dict()))
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(_table(result))
    return 1 if result.status == "error" else 0


def _table(r: Result) -> str:
    lines = [f"instance  {r.instance}", f"method    {r.method}", f"status    {r.status}"]
    if r.message:
        lines.append(f"message   {r.message}")
    cycles = r.extras.get("cycles")
    if cycles:
        lines.append("")
        lines.append(f"{'cycle':>5}  {'subareas':<24} {'k (paper)':>9} {'k (slots)':>9} {'dwell':>5}")
        for i, c in enumerate(cycles, 1):
            subs = " ".join(str(j) for j in c["subareas"])
            lines.append(f"{i:>5}  {subs:<24} {c['spares']:>9} {c['slotted_spares']:>9} {c['dwell_slots']:>5}")
        lines.append("")
        lines.append(f"paper's count N + sum(k)   {r.extras['paper_uavs']}")
    lines.append(f"verified fleet (uavs)      {r.uavs}   ({'verified' if r.verified else 'NOT verified'})")
    if r.additional_uavs is not None:
        lines.append(f"additional UAVs            {r.additional_uavs}")
    lines.append(f"proven lower bound         {r.bound}")
    gap = r.gap
    lines.append(f"gap                        {'-' if gap is None else f'{100 * gap:.1f}%'}")
    for key in ("warm_start_uavs", "build_s", "handoff_s", "solve_s"):
        if key in r.extras:
            lines.append(f"{key.replace('_', ' '):<27}{r.extras[key]}")
    if r.certified and r.method != "milp":
        lines.append("certified optimal: the verified fleet equals a proven lower bound, no MILP needed")
    lines.append(f"time                       {r.time_s:.3f} s")
    return "\n".join(lines)


def _verify(args: argparse.Namespace) -> int:
    instance = slotted(read_instance(args.instance))
    schedule = read_schedule(args.schedule)
    report = verify(instance, schedule)
    if args.json:
        print(
            json.dumps(
                {
                    "valid": report.ok,
                    "uavs": report.fleet,
                    "violations": [
                        {"rule": v.rule, "uav": v.uav, "slot": v.slot, "message": v.message} for v in report.violations
                    ],
                }
            )
        )
    elif report.ok:
        print(f"valid: {report.fleet} UAVs, every rule holds")
    else:
        print(f"invalid: {len(report.violations)} violations")
        for v in report.violations:
            print(f"  {v}")
    return 0 if report.ok else 1


def _discretize(args: argparse.Namespace) -> int:
    physical = read_instance(args.physical)
    if not isinstance(physical, PhysicalInstance):
        raise InputError("physical", args.physical, "is already a slotted instance")
    write_instance(args.output, discretize(physical))
    return 0


def _show(args: argparse.Namespace) -> int:
    raw = read_instance(args.instance)
    inst: SlottedInstance = slotted(raw)
    off = inst.move[~np.eye(inst.subareas + 1, dtype=bool)]
    info: dict[str, Any] = {
        "name": inst.name,
        "kind": "physical" if isinstance(raw, PhysicalInstance) else "slotted",
        "subareas": inst.subareas,
        "mode": inst.mode,
        "horizon": inst.horizon,
        "battery": inst.battery,
        "cover_energy": [float(inst.cover[1:].min()), float(inst.cover[1:].max())],
        "move_energy": [float(off.min()), float(off.max())],
        "charge_slots": inst.charge_slots,
        "uniform": inst.is_uniform,
        "direct_cover_slots": [inst.direct_cover_slots(j) for j in range(1, inst.subareas + 1)],
    }
    if isinstance(raw, PhysicalInstance):
        info.update(
            hover_power_w=round(raw.hover_power_w, 3),
            transmit_power_w=raw.transmit_power_w,
            travel_power_w=round(raw.travel_power_w, 3),
            slot_min=raw.slot_min,
        )
    if args.json:
        print(json.dumps(info))
    else:
        width = max(len(k) for k in info)
        for k, v in info.items():
            if isinstance(v, list) and len(v) > 12:
                v = f"{v[:12]} ... ({len(v)} values)"
            print(f"{k:<{width}}  {v}")
    return 0


def _generate(args: argparse.Namespace) -> int:
    from .generate import Energies, generate, table2

    if args.family == "table2":
        data = table2(
            args.rows, args.cols, args.battery_wh, args.charge_min, args.slot_min, args.duration_min, args.mode
        )
        physical_from_dict(data)  # validate before writing
        write_atomic(args.output, dumps(data))
        return 0
    en = Energies(args.battery, args.cover, args.move_base, args.move_per_unit, args.step, args.charge_slots)
    inst = generate(
        args.family,
        rows=args.rows,
        cols=args.cols,
        n=args.n,
        side=args.side,
        horizon=args.horizon,
        seed=args.seed,
        mode=args.mode,
        energies=en,
    )
    write_instance(args.output, inst)
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from .sweep import load_config, run_sweep

    if args.workers < 1:
        raise InputError("--workers", args.workers, "must be >= 1")
    sweep = load_config(args.config)
    made = run_sweep(sweep, workers=args.workers, dask_scheduler=args.dask_scheduler, progress=not args.no_progress)
    print(f"{sweep.name}: {made} runs made, {len(sweep.tasks) - made} already done; results in {sweep.output}")
    return 0


def _report(args: argparse.Namespace) -> int:
    from .report import markdown, read_results

    print(markdown(read_results(args.results)))
    return 0


def _plot(args: argparse.Namespace) -> int:
    from . import plot

    if args.file.endswith(".csv"):
        from .report import read_results

        df = read_results(args.file)
        plot.sweep_figure(df, "value", args.title or str(df["sweep"].iloc[0]), args.output)
        return 0
    if args.map:
        raw = read_instance(args.file)
        if not isinstance(raw, PhysicalInstance):
            raise InputError("file", args.file, "--map needs a physical instance (it has coordinates)")
        r = solve(raw, args.method)
        if "cycles" in r.extras:
            cycles = [c["subareas"] for c in r.extras["cycles"]]
        else:  # relief flights: every subarea on its own
            cycles = [[j] for j in range(1, raw.subareas + 1)]
        title = args.title or f"{raw.name}: {args.method}, {r.uavs} UAVs (verified)"
        plot.cycle_map(raw.points_m, cycles, title, args.output)
        return 0
    if not args.instance:
        raise InputError("--instance", None, "a schedule plot needs the instance it belongs to")
    instance = slotted(read_instance(args.instance))
    plot.gantt(instance, read_schedule(args.file), args.output)
    return 0


_COMMANDS = {
    "solve": _solve,
    "verify": _verify,
    "discretize": _discretize,
    "show": _show,
    "generate": _generate,
    "sweep": _sweep,
    "report": _report,
    "plot": _plot,
}

if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
