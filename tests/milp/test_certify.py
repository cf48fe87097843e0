"""``--certify``: a second engine re-asks "is there a schedule with at most bound - 1 UAVs?"."""

from __future__ import annotations

import dataclasses
import json

import pytest

import uavmilp
from uavmilp import InputError, MilpParams
from uavmilp.cli import main
from uavmilp.generate import generate
from uavmilp.milp import certify as cert
from uavmilp.result import Certificate, Termination
from uavmilp.verify import verify

LINE3 = generate("line", n=3, horizon=12)  # optimum 5 UAVs (the combinatorial bound, met by spares)
SHORT = generate("line", n=3, horizon=8)  # optimum 4 UAVs: small enough for the paper model's weak LP
needs_scip = pytest.mark.skipif(not cert.scip_available(), reason="pyscipopt is not installed")


@pytest.fixture
def no_scip(monkeypatch):
    def missing():
        raise ImportError("No module named 'pyscipopt'")

    monkeypatch.setattr(cert, "_pyscipopt", missing)


@needs_scip
def test_scip_agrees_on_a_proven_optimum():
    r = uavmilp.solve(LINE3, "milp", MilpParams(certify=True, threads=1))
    assert r.status == "optimal" and r.bound == 5
    c = r.certificate
    assert c is not None and c.verdict == "agrees" and c.question_fleet == 4
    assert (c.engine, c.model, c.termination) == ("scip", "state network", Termination.INFEASIBLE)
    assert c.schedule is None and c.seconds > 0 and r.certified


@needs_scip
def test_a_bound_one_too_high_is_refuted_with_a_verified_schedule():
    c = cert.certify(LINE3, 6)  # claims that 5 UAVs cannot do: they can
    assert c.verdict == "disagrees" and c.question_fleet == 5 and c.engine == "scip"
    assert c.schedule is not None and c.schedule.fleet <= 5 and verify(LINE3, c.schedule).ok


def test_a_refuted_bound_is_not_certified():
    r = uavmilp.solve(LINE3, "spares")
    refuted = Certificate(4, "scip", "state network", "disagrees", Termination.OPTIMAL, 0, 0.1, "found one", None)
    agreed = Certificate(4, "scip", "state network", "agrees", Termination.INFEASIBLE, 1, 0.1, "proved", None)
    assert dataclasses.replace(r, certificate=agreed).certified
    assert not dataclasses.replace(r, certificate=refuted).certified
    assert dataclasses.replace(r, certificate=refuted).to_dict()["certificate"]["verdict"] == "disagrees"
    assert "disagrees (at most 4 UAVs?): found one" in dataclasses.replace(r, certificate=refuted).summary()


@needs_scip
def test_cli_certify_json_has_the_certificate(capsys, tmp_path):
    path = tmp_path / "line3.json"
    uavmilp.write_instance(path, LINE3)
    code = main(["solve", str(path), "--method", "milp", "--threads", "1", "--certify", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    c = out["certificate"]
    assert c["verdict"] == "agrees" and c["engine"] == "scip" and c["question_fleet"] == out["bound"] - 1
    assert c["termination"] == "infeasible" and "schedule" not in c


def test_cli_help_names_certify(capsys):
    assert main(["solve", "--help"]) == 0
    text = capsys.readouterr().out
    assert "--certify " in text and "--certify-time-limit" in text


def test_without_scip_highs_checks_on_the_paper_model(no_scip):
    assert uavmilp.solve(SHORT, "milp").bound == 4
    c = cert.certify(SHORT, 4)
    assert (c.engine, c.model, c.verdict) == ("highs", "paper", "agrees")
    assert "same engine" in c.detail and "uavmilp[certify]" in c.detail
    wrong = cert.certify(SHORT, 5)
    assert wrong.verdict == "disagrees" and wrong.schedule is not None and verify(SHORT, wrong.schedule).ok


def test_without_scip_a_paper_bound_is_checked_on_the_network(no_scip):
    c = cert.certify(LINE3, 5, avoid_model="paper")
    assert (c.engine, c.model, c.verdict) == ("highs", "state network", "agrees")


def test_without_scip_periodic_mode_is_undecided_and_says_why(no_scip):
    periodic = generate("line", n=2, horizon=8, mode="periodic")
    c = cert.certify(periodic, 3)
    assert (c.engine, c.verdict, c.termination) == ("none", "undecided", Termination.UNSUPPORTED)
    assert "no second engine is installed" in c.detail


@needs_scip
def test_a_network_too_large_is_undecided_with_the_reason():
    c = cert.certify(LINE3, 5, memory_limit_gb=1e-6)
    assert c.verdict == "undecided" and c.termination == Termination.TOO_LARGE and "memory limit" in c.detail


@needs_scip
def test_an_interrupt_during_certify_keeps_the_result(monkeypatch):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cert, "_scip_model", interrupted)
    r = uavmilp.solve(LINE3, "milp", MilpParams(certify=True, threads=1))
    assert r.status == "optimal" and r.uavs == 5 and r.bound == 5
    assert r.certificate is not None and r.certificate.verdict == "undecided"
    assert r.certificate.termination == Termination.INTERRUPTED


def test_a_spent_time_limit_is_undecided():
    c = cert.certify(generate("line", n=4, horizon=36), 7, time_limit_s=1e-9)
    assert c.verdict == "undecided" and c.termination == Termination.TIME_LIMIT


def test_the_certify_time_limit_defaults_to_the_time_limit(monkeypatch):
    seen = {}

    def fake(instance, bound, **kw):
        seen["limit"] = kw["clock"].limit_s
        return Certificate(bound - 1, "none", "", "undecided", Termination.UNSUPPORTED, None, 0.0, "test")

    monkeypatch.setattr(cert, "certify", fake)
    uavmilp.solve(LINE3, "milp", MilpParams(certify=True, time_limit_s=30))
    assert seen["limit"] == 30
    uavmilp.solve(LINE3, "milp", MilpParams(certify=True, time_limit_s=30, certify_time_limit_s=5))
    assert seen["limit"] == 5
    assert uavmilp.solve(LINE3, "milp", MilpParams(time_limit_s=30)).certificate is None


def test_a_bound_of_one_needs_no_engine():
    c = cert.certify(generate("line", n=1, horizon=4), 1)
    assert c.verdict == "agrees" and c.engine == "none" and c.question_fleet == 0


def test_certify_time_limit_must_be_positive():
    with pytest.raises(InputError) as err:
        MilpParams(certify_time_limit_s=0)
    assert err.value.field == "certify_time_limit_s"
    with pytest.raises(InputError) as err:
        MilpParams(certify="yes")  # type: ignore[arg-type]
    assert err.value.field == "certify"


def test_a_failing_check_is_undecided_and_the_result_stands(monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("SCIP went away")

    monkeypatch.setattr(cert, "_scip", broken)
    monkeypatch.setattr(cert, "_highs_paper", broken)
    r = uavmilp.solve(LINE3, "milp", MilpParams(certify=True, threads=1))
    assert r.status == "optimal" and r.certificate is not None
    assert r.certificate.verdict == "undecided" and r.certificate.termination == Termination.SOLVER_ERROR
    assert "SCIP went away" in r.certificate.detail


@needs_scip
def test_a_ctrl_c_while_scip_runs_asks_it_to_stop():
    """The waiting thread marks the check's clock interrupted; SCIP is asked to stop (interruptSolve)."""
    import threading

    from uavmilp.progress import Clock

    inst = generate("line", n=5, horizon=48)  # SCIP needs seconds to prove 8 UAVs too few
    clock = Clock()
    threading.Timer(0.5, clock.interrupt).start()
    c = cert.certify(inst, 9, clock=clock)
    assert c.verdict == "undecided" and c.termination == Termination.INTERRUPTED
    assert "interrupted" in c.detail and c.seconds < 5


def test_cli_exits_1_when_the_certificate_disagrees(capsys, tmp_path, monkeypatch):
    better = uavmilp.solve(LINE3, "spares").schedule  # a verified schedule standing in for a refutation
    refuted = Certificate(4, "scip", "state network", "disagrees", Termination.OPTIMAL, 3, 0.1, "found one", better)
    monkeypatch.setattr(cert, "certify", lambda *a, **kw: refuted)
    path = tmp_path / "line3.json"
    uavmilp.write_instance(path, LINE3)
    code = main(["solve", str(path), "--method", "milp", "--certify", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 1 and out["certified"] is False and out["status"] == "optimal"
    assert out["certificate"]["schedule_uavs"] == better.fleet
    assert out["certificate"]["schedule"]["format"] == "uavmilp-schedule/1"
