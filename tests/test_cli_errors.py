"""Every command on a catalogue of mistaken inputs: one line, exit 2, nothing
written, never a traceback."""

from __future__ import annotations

import pytest

from uavmilp.cli import main

from .conftest import DATA, ROOT

GOOD = DATA / "good-uniform-2.json"
PAPER = ROOT / "instances" / "paper-4x4.json"
CSV = ROOT / "benchmarks" / "results" / "bench.csv"


@pytest.fixture
def schedule(tmp_path):
    path = tmp_path / "s.json"
    assert main(["solve", str(GOOD), "--method", "spares", "--schedule-out", str(path)]) == 0
    return path


CASES = {
    "instance is a schedule": lambda t, s: ["solve", str(s), "--method", "cle"],
    "instance is a CSV": lambda t, s: ["show", str(CSV)],
    "instance is a folder": lambda t, s: ["solve", str(t), "--method", "cle"],
    "schedule is an instance": lambda t, s: ["verify", str(GOOD), str(GOOD)],
    "schedule of another instance": lambda t, s: ["verify", str(PAPER), str(s)],
    "report of a README": lambda t, s: ["report", str(ROOT / "README.md")],
    "report of an instance": lambda t, s: ["report", str(GOOD)],
    "plot of a README as results": lambda t, s: ["plot", str(ROOT / "README.md"), "-o", str(t / "x.png")],
    "plot with an unknown format": lambda t, s: ["plot", str(s), "--instance", str(GOOD), "-o", str(t / "g.xyz")],
    "plot into a missing folder": lambda t, s: ["plot", str(s), "--instance", str(GOOD), "-o", str(t / "no" / "g.png")],
    "map of a slotted instance": lambda t, s: ["plot", str(GOOD), "--map", "-o", str(t / "m.png")],
    "schedule into a missing folder": lambda t, s: ["solve", str(GOOD), "--schedule-out", str(t / "no" / "s.json")],
    "schedule onto a folder": lambda t, s: ["solve", str(GOOD), "--schedule-out", str(t)],
    "export with a bad suffix": lambda t, s: ["solve", str(GOOD), "--method", "milp", "--export", str(t / "m.txt")],
    "discretize a slotted instance": lambda t, s: ["discretize", str(GOOD), "-o", str(t / "x.json")],
    "discretize into a missing folder": lambda t, s: ["discretize", str(PAPER), "-o", str(t / "no" / "x.json")],
    "generate into a missing folder": lambda t, s: ["generate", "grid", "-o", str(t / "no" / "g.json")],
    "generate a grid of zero rows": lambda t, s: ["generate", "grid", "--rows", "0", "-o", str(t / "g.json")],
    "sweep of a missing config": lambda t, s: ["sweep", str(t / "none.toml")],
    "sweep of a JSON file": lambda t, s: ["sweep", str(GOOD)],
    "time limit of zero": lambda t, s: ["solve", str(GOOD), "--method", "milp", "--time-limit", "0"],
    "time limit of nan": lambda t, s: ["solve", str(GOOD), "--method", "milp", "--time-limit", "nan"],
    "gap as a percentage": lambda t, s: ["solve", str(GOOD), "--method", "milp", "--gap", "5"],
    "zero threads": lambda t, s: ["solve", str(GOOD), "--method", "milp", "--threads", "0"],
    "warm start that does not verify": lambda t, s: ["solve", str(GOOD), "--method", "milp", "--warm-start", str(GOOD)],
    "limit of zero slots": lambda t, s: ["show", str(GOOD), "--max-slots", "0"],
    "workers of zero": lambda t, s: ["sweep", str(ROOT / "benchmarks" / "bench.toml"), "--workers", "0"],
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_mistaken_input_is_one_line_and_exit_2(case, tmp_path, schedule, capsys):
    before = sorted(p.name for p in tmp_path.iterdir())
    code = main(CASES[case](tmp_path, schedule))
    out, err = capsys.readouterr()
    assert code == 2, (case, out, err)
    assert "Traceback" not in err and "Traceback" not in out
    lines = [line for line in err.splitlines() if line.strip()]
    assert lines and lines[-1].startswith(("uavmilp: error:", "usage:", "uavmilp: ")), err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
