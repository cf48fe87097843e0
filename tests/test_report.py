from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from uavmilp import InputError
from uavmilp.cli import main
from uavmilp.report import (
    OLD_COLUMN_NAMES,
    REQUIRED_COLUMNS,
    code_states,
    format_table,
    gap_table,
    latest_runs,
    markdown,
    normalise_columns,
    read_results,
    report_warnings,
)
from uavmilp.sweep import COLUMNS, load_config, run_sweep

ROOT = Path(__file__).resolve().parent.parent

# instance a: bounds 5 (milp, 5 UAVs: certified) -> sm 8 is 37.5 % off;
# instance b: best bound 4 -> sm 5 is 20 % off, spares 4 certified.
BY_HAND = [
    ("a", "f", "sm", 8, 4, 0.1, True),
    ("a", "f", "milp", 5, 5, 2.0, True),
    ("b", "f", "sm", 5, 3, 0.3, True),
    ("b", "f", "spares", 4, 4, 0.2, True),
    ("b", "f", "milp", None, 4, 9.0, False),
]


def check_by_hand(t: pd.DataFrame) -> None:
    t = t.set_index("method")
    assert t.loc["sm", "mean_gap_pct"] == round((37.5 + 20.0) / 2, 2)
    assert t.loc["sm", "max_gap_pct"] == 37.5
    assert t.loc["sm", "certified"] == 0 and t.loc["milp", "certified"] == 1
    assert t.loc["spares", "mean_gap_pct"] == 0.0 and t.loc["spares", "certified"] == 1
    assert t.loc["sm", "median_s"] == 0.2
    assert "milp" in t.index and t.loc["milp", "runs"] == 1  # the unverified run is left out


def test_gap_table_by_hand():
    df = pd.DataFrame(BY_HAND, columns=["instance", "family", "method", "uavs", "bound", "time_s", "verified"])
    check_by_hand(gap_table(df))


def test_gap_table_reads_the_old_column_names():
    df = pd.DataFrame(BY_HAND, columns=["instance", "family", "method", "fleet", "bound", "seconds", "verified"])
    check_by_hand(gap_table(df))


def test_normalise_columns_maps_every_old_name():
    old = pd.DataFrame([[1] * len(OLD_COLUMN_NAMES)], columns=list(OLD_COLUMN_NAMES))
    assert list(normalise_columns(old).columns) == list(OLD_COLUMN_NAMES.values())
    assert set(OLD_COLUMN_NAMES.values()) <= set(COLUMNS)  # the sweep writes the new names
    assert not set(OLD_COLUMN_NAMES) & set(COLUMNS)
    both = pd.DataFrame({"fleet": [1], "uavs": [2]})  # a new column wins over an old one
    assert normalise_columns(both)["uavs"].tolist() == [2]


def test_committed_old_results_stay_readable():
    df = read_results(ROOT / "benchmarks" / "paper" / "results" / "fig4.csv")
    assert set(REQUIRED_COLUMNS) | {"additional_uavs", "paper_additional_uavs", "subareas"} <= set(df.columns)
    assert not set(OLD_COLUMN_NAMES) & set(df.columns)
    assert len(gap_table(df)) > 0


NOT_RESULTS = [
    "README.md",
    "pyproject.toml",
    "docs/figures/fig3.png",
    "benchmarks/bench.toml",
    "instances/tiny-uniform-1.json",
]


@pytest.mark.parametrize("name", NOT_RESULTS)
def test_a_file_that_is_not_results_is_an_input_error(name, capsys):
    with pytest.raises(InputError) as err:
        read_results(ROOT / name)
    text = str(err.value)
    assert "\n" not in text and name.split("/")[-1] in text and "results CSV" in text
    assert main(["report", str(ROOT / name)]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_empty_and_missing_files(tmp_path):
    (tmp_path / "empty.csv").write_text("")
    for p in (tmp_path / "empty.csv", tmp_path / "missing.csv", tmp_path):
        with pytest.raises(InputError) as err:
            read_results(p)
        assert str(p) in str(err.value) and "\n" not in str(err.value)


def frame(rows: list[tuple]) -> pd.DataFrame:
    cols = ["run_id", "instance", "family", "method", "uavs", "bound", "time_s", "verified", "status", "code_state"]
    return pd.DataFrame(rows, columns=cols)


def test_the_latest_row_of_a_run_counts():
    df = frame(
        [
            ("r1", "a", "f", "sm", 9, 4, 0.1, True, "feasible", "s1"),
            ("r2", "a", "f", "milp", None, None, 1.0, False, "error", "s1"),
            ("r1", "a", "f", "sm", 8, 4, 0.1, True, "feasible", "s2"),
            ("r2", "a", "f", "milp", 5, 5, 1.0, True, "optimal", "s2"),
        ]
    )
    assert latest_runs(df)["uavs"].tolist() == [8, 5]
    t = gap_table(df).set_index("method")
    assert t.loc["sm", "runs"] == 1 and t.loc["sm", "max_gap_pct"] == 37.5
    assert code_states(df).counts == (("s2", 2),) and report_warnings(df) == []


def test_mixed_code_states_are_shown_and_warned_about_deterministically():
    base = [
        ("r1", "a", "f", "sm", 8, 4, 0.1, True, "feasible", "0.1.0+gbbbbbbbbbbbb"),
        ("r2", "a", "f", "cle", 7, 4, 0.1, True, "feasible", "0.1.0+gaaaaaaaaaaaa"),
        ("r3", "b", "f", "sm", 6, 4, 0.1, True, "feasible", "0.1.0+gbbbbbbbbbbbb"),
        ("r4", "b", "f", "milp", None, 4, 3.0, False, "error", "0.1.0+gbbbbbbbbbbbb"),
    ]
    df = frame(base)
    states = code_states(df)
    assert states.counts == (("0.1.0+gaaaaaaaaaaaa", 1), ("0.1.0+gbbbbbbbbbbbb", 2)) and states.mixed
    warnings = report_warnings(df)
    assert len(warnings) == 2 and "2 code states" in warnings[0] and "1 runs ended in error" in warnings[1]
    text = markdown(df, provenance=True)
    assert text.endswith("code states: 0.1.0+gaaaaaaaaaaaa (1 runs), 0.1.0+gbbbbbbbbbbbb (2 runs)")
    assert markdown(df) == text.split("\n\n")[0]
    for order in ([3, 2, 1, 0], [1, 3, 0, 2]):  # the same rows in another order: the same report
        other = frame([base[i] for i in order])
        assert markdown(other, provenance=True) == text and report_warnings(other) == warnings


def test_rows_without_a_code_state_are_unrecorded(tmp_path):
    # A results file from before code states were recorded: no code_state column, version 0.1.0.
    rows = pd.read_csv(ROOT / "benchmarks" / "paper" / "results" / "fig3.csv").drop(columns=["code_state"])
    rows.assign(version="0.1.0").to_csv(tmp_path / "old.csv", index=False)
    states = code_states(read_results(tmp_path / "old.csv"))
    assert states.counts[0][0] == "0.1.0+unrecorded" and states.mixed
    assert "--fresh" in (states.warning() or "")


def test_report_of_a_sweep(tmp_path):
    (tmp_path / "sweep.toml").write_text(
        'name = "r"\noutput = "out.csv"\nmethods = ["sm", "cle"]\n\n[[instances]]\nfamily = "line"\nn = [2, 3]\n'
        "horizon = 16\n"
    )
    sweep = load_config(tmp_path / "sweep.toml")
    run_sweep(sweep, progress=False)
    df = read_results(sweep.output)
    assert list(df.columns) == list(COLUMNS)
    t = gap_table(df)
    assert t["family"].tolist() == ["line", "line"] and t["runs"].tolist() == [2, 2]
    assert code_states(df).counts == ((df["code_state"].iloc[0], 4),) and report_warnings(df) == []


def test_readme_gap_table_is_the_committed_report():
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Gap report of the committed benchmark set", 1)[1].split("\n## ", 1)[0]
    table = "\n".join(line for line in section.splitlines() if line.startswith("|"))
    df = read_results(ROOT / "benchmarks" / "results" / "bench.csv")
    assert "code_state" in df.columns and not code_states(df).mixed  # one code state, recorded
    assert table == markdown(df)


# --------------------------------------------------------------------------- --by and --format


def by_hand_frame() -> pd.DataFrame:
    return pd.DataFrame(BY_HAND, columns=["instance", "family", "method", "uavs", "bound", "time_s", "verified"])


def test_gap_table_by_method_and_by_instance():
    by_method = gap_table(by_hand_frame(), by="method").set_index("method")
    assert list(by_method.columns) == ["runs", "mean_gap_pct", "max_gap_pct", "certified", "median_s"]
    assert by_method.loc["sm", "mean_gap_pct"] == round((37.5 + 20.0) / 2, 2) and by_method.loc["sm", "runs"] == 2
    by_inst = gap_table(by_hand_frame(), by="instance").set_index(["instance", "method"])
    assert list(by_inst.columns)[:4] == ["family", "runs", "uavs", "bound"]
    assert by_inst.loc[("a", "sm"), "uavs"] == 8 and by_inst.loc[("a", "sm"), "bound"] == 5
    assert by_inst.loc[("a", "sm"), "mean_gap_pct"] == 37.5 and by_inst.loc[("b", "spares"), "certified"] == 1
    assert ("b", "milp") not in by_inst.index  # unverified
    with pytest.raises(InputError, match="by"):
        gap_table(by_hand_frame(), by="seed")


def test_formats_csv_and_latex():
    t = gap_table(by_hand_frame(), by="method")
    csv = format_table(t, "csv")
    assert pd.read_csv(__import__("io").StringIO(csv)).equals(t)
    tex = format_table(pd.DataFrame({"name": ["a_b & c%", None], "x": [1.5, float("nan")]}), "latex")
    assert tex.splitlines() == [
        "\\begin{tabular}{lr}",
        "\\toprule",
        "name & x \\\\",
        "\\midrule",
        "a\\_b \\& c\\% & 1.5 \\\\",
        "-- & -- \\\\",
        "\\bottomrule",
        "\\end{tabular}",
    ]
    with pytest.raises(InputError, match="format"):
        format_table(t, "html")


def test_report_command_by_and_format(capsys):
    path = str(ROOT / "benchmarks" / "results" / "bench.csv")
    assert main(["report", path, "--by", "method", "--format", "csv"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0] == "method,runs,mean_gap_pct,max_gap_pct,certified,median_s" and "code state" not in out
    assert main(["report", path, "--by", "instance"]) == 0
    assert capsys.readouterr().out.count("| grid-2x2-T24") == 5  # five methods
    assert main(["report", path, "--format", "yaml"]) == 2


def test_readme_latex_report_is_the_committed_report():
    readme = (ROOT / "README.md").read_text()
    block = readme.split("--by method --format latex` prints:", 1)[1].split("```latex\n", 1)[1].split("```", 1)[0]
    df = read_results(ROOT / "benchmarks" / "results" / "bench.csv")
    assert block.rstrip("\n") == markdown(df, provenance=True, by="method", fmt="latex")
