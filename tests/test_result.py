"""Result: the gap, the certificate, the JSON keys and the printed summary."""

from __future__ import annotations

import pytest

from uavmilp import solve, uniform_instance
from uavmilp.result import BoundSource, Result, Status, Termination


def _result(uavs, bound, verified=True):
    return Result("i", "m", Status.FEASIBLE, Termination.COMPLETED, uavs, 4, bound, BoundSource.LP, 1.0, verified)


def test_gap_and_certificate():
    assert _result(8, 6).gap == pytest.approx(0.25) and not _result(8, 6).certified
    assert _result(6, 6).gap == 0 and _result(6, 6).certified
    assert _result(None, 6, verified=False).gap is None
    assert _result(8, None).gap is None


def test_to_dict_and_summary_of_a_milp_result():
    r = solve(uniform_instance(2, 8, 5, 1, 1, 1), "milp")
    d = r.to_dict()
    assert d["status"] == "optimal" and d["certified"] is True and d["bound_source"] == "combinatorial"
    text = r.summary()
    assert "UAVs (verified fleet)" in text and "proven lower bound" in text and str(r) == text


def test_summary_of_a_cycle_heuristic_explains_its_columns():
    text = solve(uniform_instance(3, 30, 12, 1, 1, 1), "cle").summary()
    assert "spares (Theorem 2)" in text and "slots per visit" in text and "paper's count" in text
