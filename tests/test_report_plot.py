from __future__ import annotations

import json

import pandas as pd

from uavmilp import read_instance, solve, uniform_instance
from uavmilp.cli import main
from uavmilp.plot import cycle_map, gantt, sweep_figure


def test_gantt_axes_hold_the_schedule():
    inst = uniform_instance(2, 12, 6, 1, 1, 1)
    r = solve(inst, "spares")
    fig = gantt(inst, r.schedule)
    ax, axb = fig.axes
    assert len(ax.get_yticks()) == r.schedule.rows
    assert f"{r.uavs} UAVs" in ax.get_title()
    assert len(axb.get_lines()) == r.schedule.rows  # one battery line per UAV
    assert min(line.get_ydata().min() for line in axb.get_lines()) >= 0


def test_cycle_map_draws_every_cycle(paper_path):
    phys = read_instance(paper_path)
    r = solve(phys, "cle")
    cycles = [c["subareas"] for c in r.extras["cycles"]]
    fig = cycle_map(phys.points_m, cycles, "t")
    lines = fig.axes[0].get_lines()
    assert len(lines) == 5
    assert lines[0].get_xydata()[0].tolist() == [0.0, 0.0]  # from the station


def test_sweep_figure_lines():
    df = pd.DataFrame(
        {
            "method": ["sm", "sm", "cle", "cle"],
            "value": [1, 2, 1, 2],
            "additional": [4, 4, 2, 1],
            "paper_additional": [4, 4, 2, 1],
            "bound": [5, 5, 5, 4],
            "N": [4, 4, 4, 4],
            "verified": [True] * 4,
            "param": ["battery_wh"] * 4,
        }
    )
    fig = sweep_figure(df, "value", "t")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "battery_wh"
    labels = [line.get_label() for line in ax.get_lines()]
    assert "cle (verified)" in labels and "proven lower bound" in labels
    cle = next(line for line in ax.get_lines() if line.get_label() == "cle (verified)")
    assert cle.get_ydata().tolist() == [2, 1]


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
