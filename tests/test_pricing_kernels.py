"""The compiled labelling kernel of benchmarks/pricing.py prices exactly as ``Pricer`` does.

The benchmark's table (docs/formulation.md, "Pricing: numpy against compiled") means something
only if both kernels compute the same thing: the same least reduced cost, the same labels and the
same columns, with and without branching costs, in periodic mode, and for the timeline pricing.
numba is not a dependency of uavmilp: without it these tests skip. Compiling takes ~20 s: slow.
"""

from __future__ import annotations

import importlib.util
import math
import time
from pathlib import Path

import numpy as np
import pytest

from uavmilp.generate import generate
from uavmilp.milp.sortie.pricing import OutOfTimeInPricing, Pricer

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fast_pricer() -> type[Pricer]:
    pytest.importorskip("numba")
    spec = importlib.util.spec_from_file_location("pricing_benchmark", ROOT / "benchmarks" / "pricing.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.NumbaPricer  # type: ignore[no-any-return]


def duals(inst, rng):
    cols = inst.horizon + 1 if inst.mode == "horizon" else inst.horizon
    pi = rng.uniform(0.0, 0.3, size=(inst.subareas + 1, cols))
    pi[0] = 0.0
    return pi, rng.uniform(0.0, 0.2, size=cols)


@pytest.mark.slow
@pytest.mark.parametrize(
    "inst",
    [
        generate("line", n=4, horizon=12),
        generate("random", n=5, seed=1, horizon=16),
        generate("grid", rows=2, cols=3, horizon=14),
        generate("line", n=4, horizon=8, mode="periodic"),
    ],
    ids=lambda i: i.name,
)
def test_the_compiled_kernel_prices_as_the_numpy_one(fast_pricer, inst):
    rng = np.random.default_rng(7)
    ref, fast = Pricer(inst), fast_pricer(inst)
    negative = 0
    for trial in range(4):
        pi, w = duals(inst, rng)
        arc = None
        if trial % 2 and inst.mode == "horizon":  # branching costs on some actions, of both signs
            arc = rng.uniform(-0.05, 0.05, size=(inst.horizon + 1, inst.subareas + 1, inst.subareas + 1))
        for deadline in (math.inf, time.perf_counter() + 1e6):  # one call, and chunks of slots
            a = ref.run(pi, w, 20, deadline, 2, arc)
            b = fast.run(pi, w, 20, deadline, 2, arc)
            assert (a.min_rc, a.labels, a.flights, a.rcs) == (b.min_rc, b.labels, b.flights, b.rcs)
        negative += a.min_rc < 0
        if inst.mode == "horizon":
            ca, cb = ref.chain(pi), fast.chain(pi)
            assert (ca.value, ca.labels, ca.flights) == (cb.value, cb.labels, cb.flights)
            assert np.array_equal(ca.ready, cb.ready)
    assert negative  # the duals were such that some sortie prices out


@pytest.mark.slow
def test_the_compiled_kernel_keeps_the_deadline(fast_pricer):
    inst = generate("line", n=4, horizon=12)
    pi, w = duals(inst, np.random.default_rng(1))
    with pytest.raises(OutOfTimeInPricing):
        fast_pricer(inst).run(pi, w, 5, time.perf_counter() - 1.0)


def test_the_package_imports_numba_nowhere():
    """docs/choices.md, "The sortie pricing stays numpy": numba is a benchmark's, not a dependency."""
    import ast

    import uavmilp

    pkg = Path(uavmilp.__file__).parent
    for path in pkg.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and not node.level and node.module:
                names = [node.module]
            assert not [n for n in names if n.split(".")[0] == "numba"], f"{path.relative_to(pkg)} imports numba"
    assert "numba" not in (ROOT / "pyproject.toml").read_text()
