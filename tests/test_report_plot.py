from __future__ import annotations

import json

import pandas as pd

from uavmilp import read_instance
from uavmilp.cli import main
from uavmilp.report import gap_table


def test_gap_table_by_hand():
    # instance a: bounds 5 (milp, fleet 5: certified) -> sm 8 is 37.5 % off;
    # instance b: best bound 4 -> sm 5 is 20 % off, spares 4 certified.
    df = pd.DataFrame(
        [
            ("a", "f", "sm", 8, 4, 0.1, True),
            ("a", "f", "milp", 5, 5, 2.0, True),
            ("b", "f", "sm", 5, 3, 0.3, True),
            ("b", "f", "spares", 4, 4, 0.2, True),
            ("b", "f", "milp", None, 4, 9.0, False),
        ],
        columns=["instance", "family", "method", "fleet", "bound", "seconds", "verified"],
    )
    t = gap_table(df).set_index("method")
    assert t.loc["sm", "mean_gap_pct"] == round((37.5 + 20.0) / 2, 2)
    assert t.loc["sm", "max_gap_pct"] == 37.5
    assert t.loc["sm", "certified"] == 0 and t.loc["milp", "certified"] == 1
    assert t.loc["spares", "mean_gap_pct"] == 0.0 and t.loc["spares", "certified"] == 1
    assert t.loc["sm", "median_s"] == 0.2
    assert "milp" in t.index and t.loc["milp", "runs"] == 1  # the unverified run is left out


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
