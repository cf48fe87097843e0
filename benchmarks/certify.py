"""``--certify``: how long SCIP takes to re-prove a bound, against the solve that found it.

    python benchmarks/certify.py [--time-limit 300] [--only NAME,NAME]

For each instance (line-4-T36, line-5-T36, random-7-s1-T36, line-5-T48 of
``uavmilp generate``, and three library instances whose bound the descent
proved when the library was built: bench-uniform-grid-2x2-P12,
uniform-grid-3x3-P20, both periodic, and random-6-s1-T36): ``uavmilp.solve(inst, "milp", MilpParams(threads=1,
certify=True))``, then the certificate SCIP gives for the result's bound L
(is there a schedule with at most L - 1 UAVs, on the exact state network?),
and beside it HiGHS asked the same question on the same network
(``mip_max_improving_sols = 1``, the moves as the objective, as the descent
asks it). The baseline of the ratios is the solve's own time (warm start,
LP, descent; the certificate's seconds are not in it).

Times are wall-clock seconds on the machine that ran them; run it alone
(one HiGHS thread, SCIP is single-threaded).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pandas as pd

from uavmilp import MilpParams, read_instance, solve
from uavmilp.discretize import as_slotted
from uavmilp.generate import generate
from uavmilp.milp import certify as cert
from uavmilp.progress import Clock, silent

INSTANCES = {
    "line-4-T36": dict(family="line", n=4, horizon=36),
    "line-5-T36": dict(family="line", n=5, horizon=36),
    "random-7-s1-T36": dict(family="random", n=7, seed=1, horizon=36),
    "line-5-T48": dict(family="line", n=5, horizon=48),
    "bench-uniform-grid-2x2-P12": dict(file="bench/bench-uniform-grid-2x2-P12.json"),
    "uniform-grid-3x3-P20": dict(file="periodic/uniform-grid-3x3-P20.json"),
    "random-6-s1-T36": dict(file="scale/random-6-s1-T36.json"),
}
LIB = Path(__file__).resolve().parent.parent / "instances" / "lib"


def row(name: str, spec: dict, time_limit_s: float) -> dict:
    inst = as_slotted(read_instance(LIB / spec["file"])) if "file" in spec else generate(spec.pop("family"), **spec)
    r = solve(inst, "milp", MilpParams(threads=1, time_limit_s=time_limit_s, certify=True))
    c = r.certificate
    assert c is not None and r.bound is not None
    solve_s = r.time_s  # the solve alone: the check's seconds are the certificate's
    clock = Clock(time_limit_s)
    t0 = time.perf_counter()
    # The same question to HiGHS on the same network (the module's fallback when the paper model found the bound).
    h = cert._highs_network(inst, r.bound - 1, 4.0, 1, silent(), clock)
    highs_s = time.perf_counter() - t0
    steps = "" if r.stats is None else "; ".join(f"{k}:{o}" for k, o in getattr(r.stats, "descent", ()))
    return {
        "instance": name,
        "uavs": r.uavs,
        "bound": r.bound,
        "source": str(r.bound_source),
        "descent": steps,
        "solve_s": round(solve_s, 2),
        "scip": c.verdict,
        "scip_term": str(c.termination),
        "scip_nodes": c.nodes,
        "scip_s": round(c.seconds, 2),
        "scip/solve": round(c.seconds / solve_s, 2) if solve_s > 0 else None,
        "highs": h.verdict,
        "highs_s": round(highs_s, 2),
        "scip/highs": round(c.seconds / highs_s, 2) if highs_s > 0 else None,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--time-limit", type=float, default=300.0, help="seconds for each solve and each check")
    ap.add_argument("--only", help="instance names, comma-separated")
    args = ap.parse_args(argv)
    if not cert.scip_available():
        print("pyscipopt is not installed (pip install 'uavmilp[certify]')", file=sys.stderr)
        return 2
    rows = []
    for name, spec in INSTANCES.items():
        if args.only and name not in args.only.split(","):
            continue
        rows.append(row(name, dict(spec), args.time_limit))
        print(pd.DataFrame(rows[-1:]).to_string(index=False), file=sys.stderr, flush=True)
    print(pd.DataFrame(rows).to_markdown(index=False))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
