"""Rows of a sweep: made from the Result by the one column table.

Fitness tests: a sweep row and ``uavmilp solve --json`` of the same run agree
on every shared key, for every status; a new column is one entry in
`COLUMN_TABLE`, and docs/benchmarking.md shows the table it generates.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from uavmilp import uniform_instance, write_instance
from uavmilp.cli import main
from uavmilp.sweep import COLUMN_TABLE, Column, columns, load_config, make_row, markdown_table, run_sweep, run_task
from uavmilp.sweep import rows as sweep_rows

ROOT = Path(__file__).resolve().parent.parent

# One file per case: a feasible instance, one proven infeasible by max_uavs (its
# combinatorial bound is finite: the old sweep wrote it as the row's bound), one
# whose far subarea no battery reaches (infeasible, and no bound at all), and the
# paper's physical instance (a continuous bound, the paper's own counts).
CASES = {
    "two": uniform_instance(2, 12, 6, 1, 1, 1, name="two"),
    "capped": uniform_instance(3, 12, 6, 1, 1, 1, name="capped").with_changes(max_uavs=2),
    "flat": uniform_instance(2, 12, 2.5, 1, 1, 1, name="flat"),
}
METHODS = ["sm", "cle", "spares", "cycles-opt", "milp"]


def _cell(value: object) -> str:
    """A JSON value as the CSV writes it."""
    return "" if value is None else str(value)


def _solve_json(path: Path, method: str, capsys) -> dict:
    assert main(["solve", str(path), "--method", method, "--json"]) in (0, 1)
    return json.loads(capsys.readouterr().out)


def test_sweep_row_equals_solve_json_on_every_shared_key(tmp_path, capsys, paper_path):
    files = []
    for name, inst in CASES.items():
        write_instance(tmp_path / f"{name}.json", inst)
        files.append(f"{name}.json")
    (tmp_path / "s.toml").write_text(
        f'name = "fit"\noutput = "out.csv"\nmethods = {json.dumps(METHODS)}\n\n'
        f"[[instances]]\nfile = {json.dumps(files)}\n\n"
        f'[[instances]]\nfile = "{paper_path}"\n'
    )
    sweep = load_config(tmp_path / "s.toml")
    run_sweep(sweep, progress=False)
    with (tmp_path / "out.csv").open() as fh:
        written = {(r["instance"], r["method"]): r for r in csv.DictReader(fh)}
    by_name = {**{n: tmp_path / f"{n}.json" for n in CASES}, "paper-4x4": paper_path}
    shared = [c.name for c in COLUMN_TABLE if c.source == "result" and c.name not in ("gap_abs", "gap_pct")]
    statuses = set()
    for task in sweep.tasks:
        name = task.instance.name
        js = _solve_json(by_name[name], task.method, capsys)
        row = written[(name, task.method)]
        statuses.add(js["status"])
        for key in shared:
            if key == "time_s":  # two runs, two clocks
                continue
            assert row[key] == _cell(js.get(key)), (name, task.method, key)
        gap = js["gap"]
        assert row["gap_pct"] == ("" if gap is None else str(round(100 * gap, 3))), (name, task.method)
        assert row["gap_abs"] == ("" if gap is None else str(js["uavs"] - js["bound"]))
    assert {"infeasible", "optimal"} <= statuses  # the infeasible rows are part of it
    assert written[("capped", "sm")]["bound"] == "" and written[("paper-4x4", "sm")]["paper_uavs"] != ""


def test_a_new_column_is_one_entry(tmp_path, monkeypatch):
    """One entry in COLUMN_TABLE: the rows, a new file's header, the docs table and a resume all follow."""
    extra = Column("spare_uavs", "UAVs", "UAVs beyond the bound", "result", lambda t, r: r.get("gap") and 1)
    monkeypatch.setattr(sweep_rows, "COLUMN_TABLE", (*COLUMN_TABLE, extra))
    assert columns()[-1] == "spare_uavs"
    (tmp_path / "s.toml").write_text(
        'name = "c"\noutput = "out.csv"\nmethods = ["sm", "cle"]\n\n[[instances]]\nfamily = "line"\nn = [2, 3]\n'
    )
    sweep = load_config(tmp_path / "s.toml")
    assert "spare_uavs" in run_task(sweep.tasks[0])
    assert "| `spare_uavs` | UAVs | result | UAVs beyond the bound |" in markdown_table()
    # A file of the version before the column: it resumes, under its own header.
    monkeypatch.setattr(sweep_rows, "COLUMN_TABLE", COLUMN_TABLE)
    run_sweep(sweep, progress=False)
    lines = (tmp_path / "out.csv").read_text().splitlines()
    (tmp_path / "out.csv").write_text("\n".join(lines[:-1]) + "\n")
    monkeypatch.setattr(sweep_rows, "COLUMN_TABLE", (*COLUMN_TABLE, extra))
    assert run_sweep(sweep, progress=False) == 1
    with (tmp_path / "out.csv").open() as fh:
        table = list(csv.reader(fh))
    assert table[0] == list(sweep_rows.COLUMNS) and {len(r) for r in table} == {len(table[0])}
    # A new file gets it.
    assert run_sweep(sweep, progress=False, fresh=True) == 4
    with (tmp_path / "out.csv").open() as fh:
        assert next(csv.reader(fh))[-1] == "spare_uavs"


def test_docs_show_the_generated_column_table():
    """docs/benchmarking.md holds `markdown_table()` verbatim (python -m uavmilp.sweep docs/benchmarking.md)."""
    text = (ROOT / "docs" / "benchmarking.md").read_text()
    assert markdown_table() in text


def test_every_result_column_is_a_result_key():
    """A column said to come from the Result is a key of ``Result.to_dict()`` (or made from its gap)."""
    from uavmilp.result import Result

    keys = set(Result.__dataclass_fields__) | {"additional_uavs", "gap", "certified", "paper_uavs"}
    keys |= {"paper_additional_uavs", "termination"}
    for c in COLUMN_TABLE:
        if c.source == "result":
            assert c.name in keys or c.name.startswith("gap_"), c.name


@pytest.mark.parametrize("exc", [RuntimeError("x"), ValueError("y")])
def test_a_failing_run_is_an_error_row_with_a_status_rule_of_one(tmp_path, monkeypatch, exc):
    (tmp_path / "s.toml").write_text(
        'name = "e"\noutput = "out.csv"\nmethods = ["sm"]\n\n[[instances]]\nfamily = "line"\nn = 2\n'
    )
    task = load_config(tmp_path / "s.toml").tasks[0]

    def boom(*args):
        raise exc

    monkeypatch.setattr(sweep_rows, "_run_method", boom)
    row = run_task(task)
    assert (row["status"], row["verified"], row["certified"], row["bound"]) == ("error", False, False, None)
    assert row["message"] == f"{type(exc).__name__}: {exc}" and row["run_id"] == task.run_id


def test_a_certified_sweep_records_the_verdict_and_a_plain_one_leaves_it_empty(tmp_path):
    """line-2/3 (tiny): ``certify = true`` puts the second engine's verdict in the row, as
    `solve --certify` reports it; without it the cell is empty."""
    from uavmilp import MilpParams, solve
    from uavmilp.generate import generate

    (tmp_path / "s.toml").write_text(
        'name = "c"\noutput = "out.csv"\nmethods = ["milp"]\n\n[milp]\ncertify = true\nforce = true\n'
        'time_limit_s = 30\n\n[[instances]]\nfamily = "line"\nn = [2]\n'
    )
    row = run_task(load_config(tmp_path / "s.toml").tasks[0])
    alone = solve(generate("line", n=2), "milp", MilpParams(certify=True, force=True, time_limit_s=30))
    assert alone.certificate is not None
    assert row["certificate"] == alone.certificate.verdict
    plain = make_row(load_config(tmp_path / "s.toml").tasks[0], {"status": "optimal"})
    assert plain["certificate"] is None
