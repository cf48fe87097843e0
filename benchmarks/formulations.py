"""Aggregated flow model vs the paper's per-UAV model: speed, scale, build and hand-off.

    python benchmarks/formulations.py [--time-limit 120] [--sections 1,2,3,4]

1. Time to the proven optimum on the paper-formulation benchmark instances,
   both models warm-started by CLE and forced to solve (no shortcut), so the
   ratio measures the formulations, not the heuristics.
2. The 3x3 grid with distance-dependent moves over 3+ battery cycles, solved
   the default way (best heuristic warm start, bounds, then HiGHS).
3. The paper's 4x4 Table II instance in periodic mode (steady state).
4. Build + hand-off of the aggregated model through Pyomo against building the
   same matrix directly with numpy + highspy.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
import pandas as pd

from uavmilp import MilpParams, discretize, read_instance, solve, solve_milp, uniform_instance
from uavmilp.generate import Energies, generate
from uavmilp.milp.aggregated import build_aggregated_model, matrix_from_network
from uavmilp.milp.compile import compile_model
from uavmilp.milp.highs import load, new_highs
from uavmilp.milp.network import build_network
from uavmilp.schedule import COVER

ROOT = Path(__file__).resolve().parent.parent


def grid_instance(horizon: int = 36):
    en = Energies(battery=10, cover=1, move_base=0.5, move_per_unit=0.5, step=1, charge_slots=2)
    return generate("grid", rows=3, cols=3, horizon=horizon, energies=en)


def direct_highspy(net) -> None:
    """The baseline: the aggregated matrix built with numpy in this script, handed to highspy."""
    n_arcs, n_nodes = len(net.arc_t), len(net.node_t)
    inst = net.instance
    rows, cols, vals = [], [], []
    # conservation rows: in - out = 0 for every interior node
    interior = np.ones(n_nodes, dtype=bool)
    if not net.periodic:
        interior[net.start] = False
        has_out = np.zeros(n_nodes, dtype=bool)
        has_out[net.arc_tail] = True
        interior &= has_out
    row_of = -np.ones(n_nodes, dtype=np.int64)
    row_of[interior] = np.arange(interior.sum())
    a = np.arange(n_arcs)
    m_in, m_out = row_of[net.arc_head] >= 0, row_of[net.arc_tail] >= 0
    rows += [row_of[net.arc_head][m_in], row_of[net.arc_tail][m_out]]
    cols += [a[m_in], a[m_out]]
    vals += [np.ones(m_in.sum()), -np.ones(m_out.sum())]
    r0 = int(interior.sum())
    cover = net.arc_kind == COVER
    t_req = range(inst.slots) if net.periodic else range(1, inst.horizon)
    key = net.arc_src * (inst.slots + 1) + net.arc_t
    wanted = {
        j * (inst.slots + 1) + t: r0 + k
        for k, (j, t) in enumerate((j, t) for j in range(1, inst.subareas + 1) for t in t_req)
    }
    cov_rows = np.array([wanted.get(int(k), -1) for k in key[cover]])
    ok = cov_rows >= 0
    rows.append(cov_rows[ok])
    cols.append(a[cover][ok])
    vals.append(np.ones(ok.sum()))
    n_rows = r0 + len(wanted) + 1
    fleet_arcs = (net.arc_t == 0) if net.periodic else (net.arc_tail == net.start)
    rows.append(np.full(fleet_arcs.sum(), n_rows - 1))
    cols.append(a[fleet_arcs])
    vals.append(np.ones(fleet_arcs.sum()))
    rows.append(np.array([n_rows - 1]))
    cols.append(np.array([n_arcs]))
    vals.append(np.array([-1.0]))
    import scipy.sparse as sp

    mat = sp.csc_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n_rows, n_arcs + 1)
    )
    lo = np.concatenate([np.zeros(r0), np.ones(len(wanted)), [0.0]])
    h = new_highs()
    cost = np.zeros(n_arcs + 1)
    cost[-1] = 1.0
    import highspy

    h.passModel(
        n_arcs + 1,
        n_rows,
        int(mat.nnz),
        int(highspy.MatrixFormat.kColwise),
        int(highspy.ObjSense.kMinimize),
        0.0,
        cost,
        np.zeros(n_arcs + 1),
        np.full(n_arcs + 1, np.inf),
        lo,
        lo,
        mat.indptr.astype(np.int32),
        mat.indices.astype(np.int32),
        mat.data,
        np.ones(n_arcs + 1, dtype=np.int32),
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--sections", default="1,2,3,4", help="which tables to make, e.g. 4 (default: all)")
    args = ap.parse_args()
    tl = args.time_limit
    sections = {int(x) for x in args.sections.split(",")}
    solve_milp(uniform_instance(1, 4, 4), MilpParams(force=True))  # imports warmed up
    for n, section in ((1, formulations), (2, distance_grid), (3, paper_periodic), (4, handoff)):
        if n in sections:
            section(tl)


def formulations(tl: float) -> None:

    rows = []
    cases = [uniform_instance(4, t, 10, 1, 1, 2) for t in (12, 16, 20, 24)] + [
        uniform_instance(n, 12, 10, 1, 1, 2) for n in (2, 3)
    ]
    for inst in cases:
        out = {"N": inst.subareas, "horizon": inst.horizon}
        for f in ("paper", "aggregated"):
            t = time.perf_counter()
            params = MilpParams(formulation=f, force=True, time_limit_s=tl, warm_start=False)
            r = solve_milp(inst, params, warm_start=solve(inst, "cle").schedule)
            out[f"{f}_s"] = round(time.perf_counter() - t, 3)
            out[f"{f}_status"] = str(r.status)
            out[f"{f}_uavs"] = r.uavs
            out[f"{f}_lp"] = r.stats.lp_bound
        out["speed-up"] = round(out["paper_s"] / out["aggregated_s"], 1)
        rows.append(out)
    print("## 1. Time to proven optimum, CLE warm start, both forced to solve\n")
    print(pd.DataFrame(rows).to_markdown(index=False))
    print("\n(paper_s of a 'feasible' row is the time limit: no proof within it, so the speed-up is a lower bound)")


def distance_grid(tl: float) -> None:
    rows = []
    for horizon in (30, 36, 48):
        inst = grid_instance(horizon)
        t = time.perf_counter()
        r = solve_milp(inst, MilpParams(time_limit_s=tl))
        rows.append(
            {
                "instance": inst.name,
                "states": getattr(r.stats, "network_states", None),
                "arcs": getattr(r.stats, "network_arcs", None),
                "seconds": round(time.perf_counter() - t, 2),
                "status": str(r.status),
                "uavs": r.uavs,
                "bound": r.bound,
                "bound_source": str(r.bound_source),
                "spares": solve(inst, "spares").uavs,
                "cle": solve(inst, "cle").uavs,
                "sm": solve(inst, "sm").uavs,
            }
        )
    print("\n## 2. 3x3 grid, distance-dependent moves (battery 10 cover-slots), default solve\n")
    print(pd.DataFrame(rows).to_markdown(index=False))


def paper_periodic(tl: float) -> None:
    phys = dataclasses.replace(read_instance(ROOT / "instances" / "paper-4x4.json"), mode="periodic")
    slot = discretize(phys)
    rows = []
    for method in ("sm", "cle", "spares", "milp"):
        t = time.perf_counter()
        r = solve(slot, method, MilpParams(time_limit_s=tl)) if method == "milp" else solve(slot, method)
        rows.append(
            {
                "method": method,
                "status": str(r.status),
                "uavs (verified)": r.uavs,
                "paper_uavs": getattr(r.stats, "paper_uavs", ""),
                "bound": r.bound,
                "certified": r.certified,
                "seconds": round(time.perf_counter() - t, 2),
                "note": r.message,
            }
        )
    print(f"\n## 3. Paper 4x4 (Table II), periodic, period {slot.horizon} slots ({phys.duration_min:g} min)\n")
    print(pd.DataFrame(rows).to_markdown(index=False))


def handoff(tl: float) -> None:
    rows = []
    for inst in (
        uniform_instance(4, 24, 10, 1, 1, 2),
        grid_instance(36),
        uniform_instance(9, 48, 20, 1, 1, 2, mode="periodic"),
        generate("grid", rows=4, cols=4, horizon=48),
    ):
        net = build_network(inst)

        def pyomo_route(net=net):
            matrix, _, _ = compile_model(build_aggregated_model(net, 1, None))
            load(matrix)

        def production(net=net):
            load(matrix_from_network(net, 1, None))

        pyomo_s = best(pyomo_route, 1)
        production_s = best(production)
        direct_s = best(lambda net=net: direct_highspy(net))
        rows.append(
            {
                "instance": inst.name,
                "arcs": net.arcs,
                "Pyomo build+hand-off_s": round(pyomo_s, 3),
                "uavmilp build+hand-off_s": round(production_s, 4),
                "baseline direct_s": round(direct_s, 4),
                "uavmilp / baseline": round(production_s / direct_s, 2),
                "Pyomo / baseline": round(pyomo_s / direct_s, 1),
            }
        )
    print("\n## 4. Aggregated model: build + hand-off, uavmilp's vectorised route and Pyomo's, against a direct build")
    print("(the network itself is built once beforehand; best of 3, Pyomo once)\n")
    print(pd.DataFrame(rows).to_markdown(index=False))


def best(fn, repeat: int = 3) -> float:
    out = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return min(out)


if __name__ == "__main__":
    main()
