"""The sortie formulation on every MILP row of the reproduced paper figures (fig. 3-7).

    python benchmarks/sortie_figures.py [--time-limit 300] [--figures 3,4,5,6,7] [--jobs 1]

Each MILP run of ``benchmarks/paper/figN.toml`` (physical instances around the
paper's Table II, discretised at exact energies) is solved with
``MilpParams(formulation="sortie", force=True, time_limit_s=...)``: the sortie
model runs even where a heuristic meets the combinatorial bound. The table
gives, per row, the combinatorial bound, the bound of the sortie model (its
``lp_bound``), the result's status, fleet and bound, and the seconds; the
summary counts the rows that ran within the limit and those it certified.
Every schedule is verified (``solve`` does it).
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

from uavmilp import MilpParams, solve
from uavmilp.bounds import combinatorial_bound
from uavmilp.discretize import as_slotted
from uavmilp.sweep import load_config

ROOT = Path(__file__).resolve().parent.parent


def rows_of(figures: list[int]) -> list[tuple[str, str, object, object]]:
    """(figure, swept value, instance) for every MILP task of the figures' configs."""
    out = []
    for n in figures:
        sweep = load_config(ROOT / "benchmarks" / "paper" / f"fig{n}.toml")
        for t in sweep.tasks:
            if t.method == "milp":
                out.append((f"fig{n}", f"{t.param}={t.value}" if t.param else t.instance.name, t.instance))
    return out


def run_row(fig: str, value: str, instance, time_limit: float) -> dict:
    slot = as_slotted(instance)
    t0 = time.perf_counter()
    r = solve(instance, "milp", MilpParams(formulation="sortie", force=True, time_limit_s=time_limit, threads=1))
    stats = r.stats
    return {
        "figure": fig,
        "row": value,
        "N": slot.subareas,
        "T": slot.horizon,
        "combinatorial": combinatorial_bound(slot),
        "sortie_bound": getattr(stats, "lp_bound", None),
        "status": str(r.status),
        "uavs": r.uavs,
        "bound": r.bound,
        "bound_source": str(r.bound_source),
        "s": round(time.perf_counter() - t0, 1),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--time-limit", type=float, default=300.0, help="seconds per row (default 300)")
    ap.add_argument("--figures", default="3,4,5,6,7", help="which figures (default 3,4,5,6,7)")
    ap.add_argument("--jobs", type=int, default=1, help="rows solved side by side (each on one thread)")
    args = ap.parse_args()
    todo = rows_of([int(f) for f in args.figures.split(",")])
    out = []
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        jobs = [pool.submit(run_row, f, v, i, args.time_limit) for f, v, i in todo]
        for job in jobs:
            row = job.result()
            out.append(row)
            print(f"{row['figure']} {row['row']}: {row['status']} {row['uavs']} [{row['bound']}] {row['s']} s",
                  file=sys.stderr, flush=True)  # fmt: skip
    df = pd.DataFrame(out)
    print(df.to_markdown(index=False))
    within = int((df["s"] <= args.time_limit + 5).sum())
    proven = int((df["status"] == "optimal").sum())
    print(f"\n- {within} of {len(df)} rows ran within {args.time_limit:g} s (+5 s for the process); "
          f"{proven} of {len(df)} optimal")  # fmt: skip
    lifted = df[df["sortie_bound"].notna() & (df["sortie_bound"] > df["combinatorial"])]
    print(f"- the sortie bound exceeds the combinatorial bound on {len(lifted)} rows")


if __name__ == "__main__":
    main()
