from __future__ import annotations

import json

import pytest

from uavmilp import read_instance, read_schedule
from uavmilp.cli import main


def run(capsys, *argv):
    code = main(list(map(str, argv)))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_help(capsys):
    code, out, _ = run(capsys, "--help")
    assert code == 0 and "solve" in out and "verify" in out


def test_solve_cle_json_on_paper(capsys, paper_path, tmp_path):
    sched = tmp_path / "s.json"
    code, out, _ = run(capsys, "solve", paper_path, "--method", "cle", "--json", "--schedule-out", sched)
    assert code == 0
    d = json.loads(out)
    for key in ("instance", "method", "status", "uavs", "additional_uavs", "bound", "gap", "time_s", "verified"):
        assert key in d
    assert len(d["cycles"]) == 5 and d["paper_uavs"] == 21 and d["verified"] is True
    assert read_schedule(sched).fleet == d["uavs"]
    code, out, _ = run(capsys, "verify", paper_path, sched)
    assert code == 0 and f"{d['uavs']} UAVs" in out


def test_solve_table(capsys, paper_path):
    code, out, _ = run(capsys, "solve", paper_path, "--method", "sm")
    assert code == 0
    assert "paper's count N + Σk" in out and "32   (Theorem 2, not a verified schedule)" in out
    assert "UAVs (verified fleet)       32   (verified)" in out


def test_verify_reports_violations(capsys, tmp_path):
    inst = tmp_path / "i.json"
    inst.write_text(
        json.dumps(
            {
                "format": "uavmilp-instance/1",
                "subareas": 1,
                "horizon": 3,
                "battery": 5,
                "cover_energy": 1,
                "move_energy": 1,
                "charge_slots": 0,
            }
        )
    )
    s = tmp_path / "s.json"
    s.write_text(json.dumps({"format": "uavmilp-schedule/1", "actions": [["move:0>1", "cover:1", "idle", "idle"]]}))
    code, out, _ = run(capsys, "verify", inst, s)
    assert code == 1
    assert "[place] UAV 0, slot 2" in out and "[coverage]" in out
    code, out, _ = run(capsys, "verify", inst, s, "--json")
    assert code == 1 and not json.loads(out)["valid"]


@pytest.mark.parametrize("name", ["bad-negative.json", "bad-not-json.json", "bad-unknown-key.json"])
def test_bad_input_exit_2_nothing_written(capsys, data_dir, tmp_path, name):
    out_file = tmp_path / "never.json"
    code, out, err = run(capsys, "solve", data_dir / name, "--method", "cle", "--schedule-out", out_file)
    assert code == 2 and out == ""
    assert "error" in err
    assert not out_file.exists()
    code, _, _ = run(capsys, "discretize", data_dir / name, "-o", out_file)
    assert code == 2 and not out_file.exists()


def test_missing_file_exit_2(capsys, tmp_path):
    code, _, err = run(capsys, "show", tmp_path / "nope.json")
    assert code == 2 and "cannot be read" in err


def test_discretize_and_show(capsys, paper_path, tmp_path):
    out_file = tmp_path / "slotted.json"
    assert run(capsys, "discretize", paper_path, "-o", out_file)[0] == 0
    inst = read_instance(out_file)
    assert inst.subareas == 16 and inst.horizon == 193
    code, out, _ = run(capsys, "show", out_file, "--json")
    assert code == 0 and json.loads(out)["kind"] == "slotted"
    code, out, _ = run(capsys, "show", paper_path)
    assert code == 0 and "hover power" in out and " W" in out and "battery E" in out and "Wh" in out
    code, out, _ = run(capsys, "show", paper_path, "--json")
    assert json.loads(out)["hover_power_w"] > 0


def test_bad_option_value_exit_2(capsys, data_dir):
    code, _, err = run(capsys, "solve", data_dir / "good-uniform-2.json", "--method", "milp", "--time-limit", "-1")
    assert code == 2 and "--time-limit" in err


def test_unknown_method_exit_2(capsys, data_dir):
    code, _, _ = run(capsys, "solve", data_dir / "good-uniform-2.json", "--method", "magic")
    assert code == 2


def test_plot_and_generate_cli(tmp_path, capsys, paper_path):
    inst = tmp_path / "g.json"
    assert main(["generate", "grid", "--rows", "2", "--cols", "2", "--horizon", "12", "-o", str(inst)]) == 0
    assert json.loads(inst.read_text())["subareas"] == 4
    sched = tmp_path / "s.json"
    assert main(["solve", str(inst), "--method", "spares", "--schedule-out", str(sched)]) == 0
    png = tmp_path / "g.png"
    assert main(["plot", str(sched), "--instance", str(inst), "-o", str(png)]) == 0
    assert png.stat().st_size > 1000
    assert main(["plot", str(paper_path), "--map", "--method", "cle", "-o", str(tmp_path / "m.png")]) == 0
    assert main(["plot", str(sched), "-o", str(tmp_path / "x.png")]) == 2  # needs --instance
    phys = tmp_path / "t2.json"
    assert main(["generate", "table2", "--rows", "2", "--cols", "2", "-o", str(phys)]) == 0
    assert read_instance(phys).subareas == 4
    assert "wrote" in capsys.readouterr().out


# -- a CLI that starts at once, survives a closed pipe and a Ctrl-C (issue 16, items 2, 4, 5) -------------

_LIGHT = """
import contextlib, io, sys
from uavmilp.cli import main
root, out = sys.argv[1], sys.argv[2]
inst = root + "/instances/bench/grid-2x2-T24.json"
paper = root + "/instances/paper-4x4.json"
runs = [
    ["--help"], ["solve", "--help"], ["show", inst], ["show", paper], ["discretize", paper, "-o", out + "/d.json"],
    ["generate", "grid", "-o", out + "/g.json"], ["report", root + "/benchmarks/results/bench.csv"],
    ["solve", inst, "--method", "sm", "--schedule-out", out + "/s.json"], ["verify", inst, out + "/s.json"],
    ["solve", paper, "--method", "cle"], ["solve", inst, "--method", "spares"],
    ["solve", inst, "--method", "cycles-opt"],
]
for argv in runs:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            main(argv)
        except SystemExit:
            pass
print(",".join(sorted(m for m in ("pyomo", "highspy") if m in sys.modules)) or "none")
"""


def test_light_commands_and_heuristics_never_import_a_solver(tmp_path):
    import subprocess
    import sys

    from .conftest import ROOT

    out = subprocess.run([sys.executable, "-c", _LIGHT, str(ROOT), str(tmp_path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "none"


def test_a_closed_pipe_exits_quietly(tmp_path):
    import subprocess
    import sys

    from .conftest import ROOT

    inst = ROOT / "instances" / "paper-4x4.json"
    code = "from uavmilp.cli import console_main; console_main()"
    argv = ["solve", str(inst), "--method", "cle"]
    proc = subprocess.Popen([sys.executable, "-c", code, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None
    proc.stdout.close()  # what `| head` does once it has read its lines: before uavmilp prints
    _, err = proc.communicate(timeout=60)
    assert b"Traceback" not in err and b"internal error" not in err and b"BrokenPipe" not in err, err
    assert proc.returncode == 141


def test_sigint_ends_a_milp_solve_with_status_interrupted_and_exit_130(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    from uavmilp.generate import Energies, generate
    from uavmilp.io import write_instance

    inst = tmp_path / "line6.json"
    write_instance(inst, generate("line", n=6, horizon=36, energies=Energies()))
    out = tmp_path / "s.json"
    code = "import sys; from uavmilp.cli import console_main; console_main()"
    argv = ["solve", str(inst), "--method", "milp", "--force-solve", "--threads", "1", "--json"]
    proc = subprocess.Popen(
        [sys.executable, "-c", code, *argv, "--schedule-out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    # Wait for the descent's first step, past the imports, the warm start and the LP bound (a fixed
    # sleep of 6 s once caught a loaded machine before the LP bound); then HiGHS is searching.
    assert proc.stderr is not None
    seen: list[str] = []
    for line in proc.stderr:
        seen.append(line)
        if "is there a schedule with at most" in line:
            break
    time.sleep(1.0)
    t0 = time.perf_counter()
    proc.send_signal(signal.SIGINT)
    stdout, rest = proc.communicate(timeout=30)
    stderr = "".join(seen) + rest
    assert time.perf_counter() - t0 < 5.0
    assert proc.returncode == 130, stderr
    result = json.loads(stdout)
    assert result["status"] == "interrupted" and result["verified"] and result["bound"] >= 11
    assert read_schedule(out).fleet == result["uavs"]  # written whole


def test_formulation_sortie_solves_a_periodic_instance(tmp_path, capsys):
    inst = tmp_path / "line-2-P5.json"
    assert main(["generate", "line", "--n", "2", "--horizon", "5", "--mode", "periodic", "-o", str(inst)]) == 0
    capsys.readouterr()
    answers = {}
    for form in ("sortie", "aggregated"):
        argv = ["solve", inst, "--method", "milp", "--formulation", form, "--threads", "1", "--time-limit", "30"]
        code, out, _ = run(capsys, *argv, "--json")
        assert code == 0
        answers[form] = json.loads(out)
    assert answers["sortie"]["status"] == answers["aggregated"]["status"] == "optimal"
    assert answers["sortie"]["uavs"] == answers["aggregated"]["uavs"] == 4
    assert answers["sortie"]["bound_source"] == "sortie_lp"
