"""``spares`` on 10,000 subareas and ``cycles-opt`` on the paper's 4x4 instance.

    python benchmarks/heuristics_large.py

``spares`` runs on two slotted 100x100 instances: uniform (every move costs the
same) and the paper's Table II physics over a 100x100 grid (distance-dependent
moves, so unequal dwell and the greedy staggering). Times are split into the
plan, the explicit schedule, and the verifier; the baseline is SM's cycles on
the same physical grid in the same process. The last table lists the fleets
of every method on the paper instance and the benchmark set.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import pandas as pd

from uavmilp import MilpParams, discretize, read_instance, solve, uniform_instance, verify
from uavmilp.heuristics import cycles as cyc
from uavmilp.heuristics import spares
from uavmilp.physical import grid_centres_m

ROOT = Path(__file__).resolve().parent.parent


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def main() -> None:
    paper = read_instance(ROOT / "instances" / "paper-4x4.json")
    phys = dataclasses.replace(paper, name="table2-100x100", centres_m=grid_centres_m(100, 100, 1000, 1000))
    _, base = timed(lambda: cyc.find_cycles("sm", phys))
    slotted_phys, t_disc = timed(lambda: discretize(phys))
    rows = []
    for inst in (uniform_instance(10_000, 193, 10, 1, 1, 2, name="uniform-10000"), slotted_phys):
        p, t_plan = timed(lambda inst=inst: spares.plan(inst))
        sched, t_build = timed(lambda inst=inst, p=p: spares.build(inst, p))
        rep, t_verify = timed(lambda inst=inst, sched=sched: verify(inst, sched))
        total = t_plan + t_build + t_verify
        rows.append(
            {
                "instance": inst.name,
                "N": inst.subareas,
                "plan_s": round(t_plan, 2),
                "schedule_s": round(t_build, 2),
                "verify_s": round(t_verify, 2),
                "spares_total_s": round(total, 2),
                "uavs (verified)": rep.fleet,
                "verified": rep.ok,
                "total / SM-cycles baseline": round(total / base, 1),
            }
        )
    print(
        f"## spares on 10,000 subareas (baseline: SM cycles on the grid, {base:.2f} s; "
        f"discretizing the physical grid took {t_disc:.1f} s)\n"
    )
    print(pd.DataFrame(rows).to_markdown(index=False))

    r, t = timed(lambda: solve(paper, "cycles-opt"))
    _, t_cle = timed(lambda: solve(paper, "cle"))
    print("\n## cycles-opt on the paper's 4x4 instance\n")
    print(
        pd.DataFrame(
            [
                {
                    "seconds": round(t, 2),
                    "cle_seconds": round(t_cle, 3),
                    "candidates": r.stats.candidates,
                    "uavs (verified)": r.uavs,
                    "optimal_among": r.stats.optimal_among,
                }
            ]
        ).to_markdown(index=False)
    )

    rows = []
    files = [ROOT / "instances" / "paper-4x4.json", *sorted((ROOT / "instances" / "bench").glob("*.json"))]
    for f in files:
        inst = read_instance(f)
        row = {"instance": f.stem}
        for m in ("sm", "cle", "cycles-opt", "spares", "milp"):
            try:
                res = solve(inst, m, MilpParams(time_limit_s=120)) if m == "milp" else solve(inst, m)
                row[m] = res.uavs if res.status != "optimal" or m != "milp" else f"{res.uavs} (opt)"
                if m == "milp" and res.status != "optimal":
                    row[m] = f"{res.uavs} (bound {res.bound})"
            except Exception as exc:  # a method that does not apply says so in the table
                row[m] = type(exc).__name__
        row["paper_uavs (CLE)"] = solve(inst, "cle").stats.paper_uavs
        rows.append(row)
    print("\n## Fleets (verified) of every method\n")
    print(pd.DataFrame(rows).to_markdown(index=False))


if __name__ == "__main__":
    main()
