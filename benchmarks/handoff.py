"""Pyomo -> HiGHS hand-off routes, timed on the same models.

    python benchmarks/handoff.py

Routes:
* ``compiler``: Pyomo's LinearStandardFormCompiler, then highspy passModel
  (the route uavmilp uses; it also takes a full MIP start with setSolution);
* ``appsi``: Pyomo's appsi_highs ``set_instance`` (persistent interface);
* ``passModel only``: the compiled arrays handed to highspy again, the floor
  any route pays.

Each route is run three times per model and the best time is printed, with
its ratio to the ``passModel only`` floor.
"""

from __future__ import annotations

import time

import pandas as pd
from formulations import best  # the same best-of-n timer (this script runs from benchmarks/)
from pyomo.contrib import appsi

from uavmilp import uniform_instance
from uavmilp.milp.compile import compile_model
from uavmilp.milp.highs import load
from uavmilp.milp.paper import build_paper_model


def compile_and_pass(model):
    """Pyomo's standard-form compiler, then highspy passModel (uavmilp's route)."""
    matrix, _, _ = compile_model(model)
    return matrix, load(matrix)


def main() -> None:
    rows = []
    for n, horizon, uavs in ((4, 12, 8), (4, 24, 8), (9, 30, 16)):
        inst = uniform_instance(n, horizon, 10, 1, 1, 2)
        t = time.perf_counter()
        model = build_paper_model(inst, uavs)
        build = time.perf_counter() - t
        compiled, _ = compile_and_pass(model)

        def pass_only(compiled=compiled):
            load(compiled)

        t_compiler = best(lambda model=model: compile_and_pass(model))
        t_pass = best(pass_only)

        def via_appsi(model=model):
            s = appsi.solvers.Highs()
            s.set_instance(model)

        t_appsi = best(via_appsi)
        rows.append(
            {
                "instance": f"N={n} T={horizon} U={uavs}",
                "vars": compiled.columns,
                "rows": compiled.rows,
                "nnz": int(compiled.a.nnz),
                "pyomo build_s": round(build, 3),
                "compiler+passModel_s": round(t_compiler, 3),
                "appsi set_instance_s": round(t_appsi, 3),
                "passModel only_s": round(t_pass, 4),
                "compiler/appsi": round(t_compiler / t_appsi, 2),
            }
        )
    print(pd.DataFrame(rows).to_markdown(index=False))


if __name__ == "__main__":
    main()
