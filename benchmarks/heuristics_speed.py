"""SM and CLE speed on large grids (paper Table II physics, continuous time).

    python benchmarks/heuristics_speed.py

The baseline is one nearest-neighbour sweep: N times, the distances from one
point to all N points (numpy), which any greedy cycle builder must pay; the
ratio shows how close CLE stays to that floor. The last table times the full
pipeline (cycles -> slotted schedule -> verifier) where the slotted instance's
(N+1)^2 move matrix still fits in memory.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
import pandas as pd

from uavmilp import read_instance, solve
from uavmilp.heuristics import cycles as cyc
from uavmilp.physical import grid_centres_m

ROOT = Path(__file__).resolve().parent.parent


def grid(side: int):
    paper = read_instance(ROOT / "instances" / "paper-4x4.json")
    return dataclasses.replace(paper, name=f"grid-{side}x{side}", centres_m=grid_centres_m(side, side, 1000, 1000))


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def baseline(phys) -> float:
    pts = phys.points_m
    t = time.perf_counter()
    for i in range(len(pts)):
        np.hypot(pts[:, 0] - pts[i, 0], pts[:, 1] - pts[i, 1]).argmin()
    return time.perf_counter() - t


def main() -> None:
    rows = []
    for side in (10, 30, 100):
        phys = grid(side)
        base = baseline(phys)
        sm_sol, t_sm = timed(lambda phys=phys: cyc.find_cycles("sm", phys))
        cle_sol, t_cle = timed(lambda phys=phys: cyc.find_cycles("cle", phys))
        rows.append(
            {
                "subareas": side * side,
                "baseline_s": round(base, 3),
                "sm_s": round(t_sm, 3),
                "cle_s": round(t_cle, 3),
                "cle/baseline": round(t_cle / base, 2),
                "cle_cycles": len(cle_sol.cycles),
                "cle_paper_uavs": cle_sol.paper_uavs,
                "sm_paper_uavs": sm_sol.paper_uavs,
            }
        )
    print("## Cycle algorithms alone (continuous time)\n")
    print(pd.DataFrame(rows).to_markdown(index=False))
    rows = []
    for side in (4, 10, 20):
        phys = grid(side)
        for method in ("sm", "cle"):
            r, t = timed(lambda m=method, phys=phys: solve(phys, m))
            rows.append(
                {
                    "subareas": side * side,
                    "method": method,
                    "seconds": round(t, 3),
                    "uavs (verified)": r.uavs,
                    "paper_uavs": r.stats.paper_uavs,
                    "verified": r.verified,
                    "schedule rows x slots": f"{r.schedule.rows} x {r.schedule.slots}",
                }
            )
    print("\n## Full pipeline: cycles, slotted schedule, verifier\n")
    print(pd.DataFrame(rows).to_markdown(index=False))


if __name__ == "__main__":
    main()
