"""The verifier, rule by rule, on hand-made schedules.

Instance: one subarea, T = 6 (coverage in slots 1..5), E = 4, every cover and
move costs 1, Tc = 1. A sortie covers at most D = 2 slots, so the optimum is
3 UAVs (closed form 1 + ceil(min(Tc + 2, 5 - 2) / 2) = 3).
"""

from __future__ import annotations

import pytest

from uavmilp import InputError, schedule_from_dict, uniform_instance, verify
from uavmilp.energy import REL_TOL, tolerance
from uavmilp.schedule import SCHEDULE_FORMAT

INST = uniform_instance(1, 6, 4, 1, 1, 1, name="one")
A = ["move:0>1", "cover:1", "cover:1", "move:1>0", "charge", "idle", "idle"]
B = ["idle", "idle", "move:0>1", "cover:1", "cover:1", "move:1>0", "charge"]
C = ["idle", "idle", "idle", "idle", "move:0>1", "cover:1", "move:1>0"]


def sched(*rows, **extra):
    return schedule_from_dict(
        {"format": SCHEDULE_FORMAT, "instance": "one", "actions": [list(r) for r in rows], **extra}
    )


def rules(report):
    return {(v.rule, v.uav, v.slot) for v in report.violations}


def test_valid_schedule():
    rep = verify(INST, sched(A, B, C))
    assert rep.ok, rep.violations
    assert rep.fleet == 3
    assert rep.min_battery == 0


def test_unused_rows_do_not_count():
    rep = verify(INST, sched(A, B, C, ["idle"] * 7))
    assert rep.ok and rep.fleet == 3


def test_start_rule_only():
    d = ["move:1>0", "charge", "idle", "idle", "idle", "idle", "idle"]
    rep = verify(INST, sched(A, B, C, d))
    assert rules(rep) == {("start", 3, 0)}


def test_place_rule_only():
    a = [*A[:5], "move:1>0", "charge"]  # A is at the station in slot 5
    rep = verify(INST, sched(a, B, C))
    assert rules(rep) == {("place", 0, 5)}


def test_handoff_uav_leaves_before_relief_arrives():
    b = ["idle", "idle", "move:0>1", "cover:1", "move:1>0", "charge", "idle"]
    rep = verify(INST, sched(A, b, C))
    assert rules(rep) == {("coverage", None, 4)}
    assert "nobody covers" in rep.violations[0].message


def test_double_coverage():
    a = ["move:0>1", "cover:1", "cover:1", "cover:1", "move:1>0", "charge", "idle"]
    rep = verify(uniform_instance(1, 6, 5, 1, 1, 1, name="one"), sched(a, B, C))
    assert rules(rep) == {("coverage", None, 3)}
    assert "2 UAVs cover" in rep.violations[0].message


def test_end_rule_only():
    c = [*C[:6], "cover:1"]
    rep = verify(INST, sched(A, B, c))
    assert rules(rep) == {("end", 2, 6)}


def test_energy_rule_only():
    rep = verify(INST.with_changes(battery=3.5), sched(A, B, C))
    assert rules(rep) == {("energy", 0, 3), ("energy", 1, 5)}


def test_charging_rule_idle_instead_of_charge():
    a = [*A[:4], "idle", "idle", "idle"]
    rep = verify(INST, sched(a, B, C))
    assert {r for r, _, _ in rules(rep)} == {"charging"}
    assert ("charging", 0, 4) in rules(rep)


def test_charging_rule_charge_with_nothing_owed():
    c = ["charge", *C[1:]]
    rep = verify(INST, sched(A, B, c))
    assert rules(rep) == {("charging", 2, 0)}


def test_leaving_before_charge_is_done():
    inst = uniform_instance(1, 8, 4, 1, 1, 2, name="one")
    a = ["move:0>1", "cover:1", "cover:1", "move:1>0", "charge", "move:0>1", "cover:1", "move:1>0", "charge"]
    b = ["idle", "idle", "move:0>1", "cover:1", "cover:1", "move:1>0", "charge", "charge", "idle"]
    rep = verify(inst, sched(a, b))
    assert ("charging", 0, 5) in rules(rep)


# -- input errors: a schedule that does not describe anything in the instance --------


@pytest.mark.parametrize(
    ("rows", "field"),
    [
        ((A[:6], B[:6], C[:6]), r"actions\[0\]: every row needs T \+ 1 = 7 actions \(got 6\)"),
        (
            (A, B, [*C[:3], "cover:99", *C[4:]]),
            r"actions\[2\]\[3\]: the instance has subareas 1\.\.1 \(got 'cover:99'\)",
        ),
        ((A, ["move:0>2", *B[1:]], C), r"actions\[1\]\[0\]: .*moves i>j between distinct locations 0\.\.1"),
        ((A, B, ["move:0>0", *C[1:]]), r"actions\[2\]\[0\]"),
        ((), r"actions: a schedule needs at least one row"),
    ],
)
def test_input_errors_name_the_field(rows, field):
    with pytest.raises(InputError, match=field):
        verify(INST, sched(*rows))


def test_mode_mismatch_is_an_input_error():
    periodic = sched(A, initial=[{"location": 0, "battery": 4, "charge_done": None}], successor=[0], mode="periodic")
    with pytest.raises(InputError, match=r"^mode: .*horizon mode"):
        verify(INST, periodic)
    with pytest.raises(InputError, match=r"^mode"):
        verify(INST.with_changes(mode="periodic", horizon=7), sched(A, B, C))


def test_verify_cli_exit_codes(tmp_path, capsys):
    """docs/formats.md: 0 valid, 1 rule violations, 2 invalid input (nothing about rules)."""
    import json

    from uavmilp import write_instance
    from uavmilp.cli import main

    inst = tmp_path / "i.json"
    write_instance(inst, INST)
    cases = {
        0: [A, B, C],
        1: [A, B, ["idle"] * 7],
        2: [A, B, [*C[:3], "cover:99", *C[4:]]],
    }
    for code, rows in cases.items():
        path = tmp_path / f"s{code}.json"
        path.write_text(json.dumps({"format": SCHEDULE_FORMAT, "instance": "one", "actions": rows}))
        assert main(["verify", str(inst), str(path)]) == code
        out = capsys.readouterr()
        if code == 2:
            assert "actions[2][3]" in out.err and "[" not in out.out


# -- the one tolerance ε = 1e-9·E -----------------------------------------------------


def test_tolerance_is_one_epsilon_of_e():
    """The audit's instance: out, 10 covers, home costs 12 and E = 12 - 5e-9, so
    the battery ends at -5e-9 >= -ε = -1.2e-8: one UAV is a valid schedule."""
    inst = uniform_instance(1, 11, 11.999999995, 1, 1, 2, name="one")
    row = ["move:0>1"] + ["cover:1"] * 10 + ["move:1>0"]
    rep = verify(inst, sched(row))
    assert rep.ok and rep.fleet == 1
    assert -tolerance(inst.battery) <= rep.min_battery < 0
    # 2ε short: the same sortie ends at -2.4e-8 < -ε.
    rep = verify(inst.with_changes(battery=12 - 2e-8), sched(row))
    assert rules(rep) == {("energy", 0, 11)}


@pytest.mark.parametrize(("shortfall", "ok"), [(0.5, True), (0.999, True), (1.001, False), (3, False)])
def test_energy_tolerance_edge(shortfall, ok):
    # E is short of the sortie's 4 energy by `shortfall` times ε = 1e-9·E.
    battery = 4 / (1 + shortfall * REL_TOL)
    rep = verify(INST.with_changes(battery=battery), sched(A, B, C))
    assert rep.ok is ok
    assert ok or {r for r, _, _ in rules(rep)} == {"energy"}


def test_collects_every_violation():
    a = [*A[:4], "idle", "idle", "idle"]
    b = ["idle", "idle", "move:0>1", "cover:1", "move:1>0", "charge", "idle"]
    rep = verify(INST.with_changes(battery=3.5), sched(a, b, [*C[:6], "cover:1"]))
    assert {r for r, _, _ in rules(rep)} == {"coverage", "end", "energy", "charging"}


@pytest.mark.parametrize("bad", ["fly:0>1", "cover:x", "move:0-1", 3, "cover:0"])
def test_bad_action_strings(bad):
    with pytest.raises(InputError, match=r"actions\[0\]\[0\]"):
        sched([bad, *A[1:]])


def test_verifier_imports_no_solver():
    import subprocess
    import sys

    code = "import sys, uavmilp.verify; print(any(m.split('.')[0] in ('pyomo', 'highspy') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_verify_takes_a_physical_instance_and_discretizes_it(paper_path):
    from uavmilp import discretize, read_instance, solve

    physical = read_instance(paper_path)
    slotted = discretize(physical)
    schedule = solve(slotted, "cle").schedule
    on_physical, on_slotted = verify(physical, schedule), verify(slotted, schedule)
    assert on_physical.ok and on_physical == on_slotted
    broken = schedule_from_dict(schedule.to_dict() | {"actions": schedule.to_dict()["actions"][1:]})
    assert verify(physical, broken).violations == verify(slotted, broken).violations != ()


@pytest.mark.parametrize(
    ("instance", "schedule", "field"), [(None, "ok", "instance"), (INST, None, "schedule"), ("x", "ok", "instance")]
)
def test_verify_names_what_is_not_an_instance_or_a_schedule(instance, schedule, field):
    with pytest.raises(InputError) as err:
        verify(instance, sched(A, B, C) if schedule == "ok" else schedule)
    assert err.value.field == field
