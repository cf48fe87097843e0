"""The sortie formulation (column generation) on the paper's instances and against the network LP.

    python benchmarks/sortie.py [--time-limit 600] [--open-time-limit 300] [--sections 1,2,3]
    python benchmarks/sortie.py --sections 3 --exact-scale [--family-time-limit 120] [--only line]
    python benchmarks/sortie.py --sections 3 --exact-scale --periodic [--family-time-limit 120]

1. ``instances/paper-4x4.json`` (Table II, discretised: 16 subareas, T = 193):
   the column generation's LP value (when pricing closes), its Lagrangian bound,
   the bound they prove, the restricted master's schedule, columns, iterations
   and the seconds in pricing, master LP and MIP; beside it the combinatorial
   bound and the warm start (``spares``).
2. The two open rows of the paper figures, ``uavmilp generate table2
   --battery-wh 990`` (fig. 4) and ``--charge-min 10`` (fig. 6): does the
   sortie bound narrow the gap between the combinatorial bound and the best
   heuristic schedule (best of ``spares`` and ``cle``)?
3. Slotted families of ``benchmarks/exact_scale.py`` (line-6-T36, grid-3x3-T36,
   random-8-s1-T36): the sortie LP value against the aggregated network's LP
   value (``uavmilp.milp.highs.lp_bound`` on the exact network), both timed in
   this process, both on one HiGHS thread. ``--exact-scale``: every slotted
   family of ``benchmarks/exact_scale.py`` (its ``instances()``); an instance
   whose network LP does not finish within ``--family-time-limit`` is skipped
   and named. ``--periodic``: the same in periodic mode (the three families at
   P = 36, or with ``--exact-scale`` every periodic family, ``instances(periodic=True)``:
   P = 24 and 36); ``equal`` says whether the two LP values agree to 1e-6.

Every schedule is verified. Times are wall-clock seconds on the machine that ran them.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import pandas as pd

from uavmilp import physical_from_dict, read_instance, solve, verify
from uavmilp.bounds import combinatorial_bound
from uavmilp.discretize import as_slotted
from uavmilp.generate import generate, table2
from uavmilp.instance import SlottedInstance
from uavmilp.milp.aggregated import matrix_from_network
from uavmilp.milp.highs import lp_bound
from uavmilp.milp.network import build_network
from uavmilp.milp.sortie import Sortie
from uavmilp.progress import Clock, Progress, silent

ROOT = Path(__file__).resolve().parent.parent


def best_heuristic(inst: SlottedInstance):
    """The best verified schedule of spares and cle."""
    best = None
    for method in ("spares", "cle"):
        r = solve(inst, method)
        if r.schedule is not None and r.verified and (best is None or r.schedule.fleet < best.fleet):
            best = r.schedule
    return best


def sortie_row(name: str, inst: SlottedInstance, time_limit_s: float, verbose: bool) -> dict:
    warm = best_heuristic(inst)
    comb = combinatorial_bound(inst)
    progress = Progress(sys.stderr, Clock()) if verbose else silent()
    t0 = time.perf_counter()
    out = Sortie().solve(inst, fleet_bound=comb or 0, warm=warm, time_limit_s=time_limit_s, progress=progress)
    total = time.perf_counter() - t0
    ok = None if out.schedule is None else verify(inst, out.schedule).ok
    return {
        "instance": name,
        "N": inst.subareas,
        "T": inst.horizon,
        "comb. bound": comb,
        "heuristic": None if warm is None else warm.fleet,
        "LP (closed)": None if out.lp_value is None else round(out.lp_value, 6),
        "Lagrangian": None if out.lagrangian_bound is None else round(out.lagrangian_bound, 4),
        "timeline": None if out.chain_bound is None else round(out.chain_bound, 4),
        "sortie bound": out.bound,
        "schedule": None if out.schedule is None else out.schedule.fleet,
        "verified": ok,
        "columns": out.columns,
        "iterations": out.iterations,
        "labels": out.labels,
        "pricing s": round(out.pricing_s, 1),
        "timeline s": round(out.chain_s, 1),
        "master s": round(out.master_s, 1),
        "MIP s": round(out.mip_s, 1),
        "total s": round(total, 1),
        "message": out.message,
    }


def paper(time_limit_s: float, verbose: bool) -> pd.DataFrame:
    inst = as_slotted(read_instance(ROOT / "instances" / "paper-4x4.json"))
    return pd.DataFrame([sortie_row("paper-4x4", inst, time_limit_s, verbose)])


def open_rows(time_limit_s: float, verbose: bool) -> pd.DataFrame:
    rows = []
    cases = (("table2 --battery-wh 990", {"battery_wh": 990.0}), ("table2 --charge-min 10", {"charge_min": 10.0}))
    for name, kw in cases:
        inst = as_slotted(physical_from_dict(table2(**kw)))
        rows.append(sortie_row(name, inst, time_limit_s, verbose))
    return pd.DataFrame(rows)


def families(
    time_limit_s: float, exact_scale: bool = False, only: str | None = None, periodic: bool = False
) -> pd.DataFrame:
    """Sortie LP against network LP; ``exact_scale``: every slotted family of benchmarks/exact_scale.py;
    ``periodic``: in periodic mode."""
    rows = []
    mode = "periodic" if periodic else "horizon"
    if exact_scale:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from exact_scale import instances

        cases = instances(only, periodic=periodic)
    else:
        cases = [
            generate("line", n=6, horizon=36, mode=mode),
            generate("grid", rows=3, cols=3, horizon=36, mode=mode),
            generate("random", n=8, seed=1, horizon=36, mode=mode),
        ]
    for inst in cases:
        t0 = time.perf_counter()
        net = build_network(inst)
        # One HiGHS thread for both, so the ratio compares like with like.
        net_lp = lp_bound(matrix_from_network(net, 0, None), Clock(time_limit_s), silent(), [("threads", 1)])
        net_s = time.perf_counter() - t0
        if net_lp is None:
            print(f"{inst.name}: the network LP did not finish in {time_limit_s:g} s: skipped", file=sys.stderr)
            rows.append({"instance": inst.name, "arcs": net.arcs, "network s": round(net_s, 2), "skipped": True})
            continue
        warm = best_heuristic(inst)
        t0 = time.perf_counter()
        out = Sortie(mip_share=0.0, mip=False, threads=1, stop_at_upper=False).solve(
            inst, fleet_bound=combinatorial_bound(inst) or 0, warm=warm, time_limit_s=time_limit_s, progress=silent()
        )
        cg_s = time.perf_counter() - t0  # the LP only: no restricted master MIP
        rows.append(
            {
                "instance": inst.name,
                "arcs": net.arcs,
                "network LP": None if net_lp is None else round(net_lp, 6),
                "network s": round(net_s, 2),
                "sortie LP": None if out.lp_value is None else round(out.lp_value, 6),
                "closed": out.closed,
                "sortie s": round(cg_s, 2),
                "ratio": round(cg_s / net_s, 2),
                "columns": out.columns,
                "iterations": out.iterations,
                "pricing s": round(out.pricing_s, 2),
                "master s": round(out.master_s, 2),
                "|diff|": None
                if net_lp is None or out.lp_value is None
                else float(f"{abs(net_lp - out.lp_value):.2g}"),
                "equal": None if out.lp_value is None else abs(net_lp - out.lp_value) <= 1e-6,
            }
        )
    return pd.DataFrame(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--time-limit", type=float, default=600.0, help="seconds for paper-4x4 (default 600)")
    ap.add_argument("--open-time-limit", type=float, default=300.0, help="seconds for each open row (default 300)")
    ap.add_argument("--family-time-limit", type=float, default=120.0, help="seconds for each family (default 120)")
    ap.add_argument("--sections", default="1,2,3", help="which tables (default 1,2,3)")
    ap.add_argument("--verbose", action="store_true", help="progress lines on stderr")
    ap.add_argument(
        "--exact-scale",
        action="store_true",
        help="section 3 over every slotted family of benchmarks/exact_scale.py (line 4..8, grid 3x3/4x4, "
        "random 6..10 seeds 1..3, T = 36 and 48) instead of three; an instance whose network LP does not "
        "finish within --family-time-limit is skipped",
    )
    ap.add_argument("--only", default=None, help="with --exact-scale: instances whose name starts with this")
    ap.add_argument("--periodic", action="store_true", help="section 3 in periodic mode (the periodic families)")
    args = ap.parse_args()
    sections = {int(s) for s in args.sections.split(",")}
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 30)
    pd.set_option("display.max_colwidth", 120)
    if 1 in sections:
        print("## 1. paper-4x4 (Table II, discretised)\n")
        print(paper(args.time_limit, args.verbose).to_string(index=False), "\n", flush=True)
    if 2 in sections:
        print("## 2. the open rows of figs. 4 and 6\n")
        print(open_rows(args.open_time_limit, args.verbose).to_string(index=False), "\n", flush=True)
    if 3 in sections:
        mode = "periodic" if args.periodic else "horizon"
        print(f"## 3. sortie LP against the network LP (exact_scale.py families, {mode} mode)\n")
        table = families(args.family_time_limit, args.exact_scale, args.only, args.periodic)
        print(table.to_string(index=False), flush=True)
        if args.exact_scale or args.periodic:
            both = table.dropna(subset=["|diff|"]) if "|diff|" in table else table.iloc[:0]
            worst = float(both["|diff|"].max()) if len(both) else math.nan
            print(
                f"\n{len(both)} of {len(table)} instances compared, {int(both['equal'].sum()) if len(both) else 0} "
                f"equal to 1e-6; largest |diff| {worst:.2g}; "
                f"median time ratio sortie/network {both['ratio'].median() if len(both) else math.nan:.2f}",
                flush=True,
            )


if __name__ == "__main__":
    main()
