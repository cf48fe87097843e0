"""``uavmilp score``: schedules made by anything, verified and compared with the library.

The fixture directory holds one schedule per case: a best-known schedule at a
certified optimum, CLE's schedule of Table II (19 is optimal, CLE needs more),
the best-known schedule of an open instance, one made invalid, and three files
that cannot be scored (an unknown instance, another instance's schedule, a
truncated file).
"""

from __future__ import annotations

import io
import json
import shlex
import shutil
from pathlib import Path

import matplotlib
import pandas as pd
import pytest

import uavmilp
from uavmilp.cli import main
from uavmilp.library import read_library
from uavmilp.score import SCORE_COLUMNS, family_table, instance_table, plot_gaps, score_directory

matplotlib.use("Agg")
import matplotlib.pyplot as plt

ROOT = Path(__file__).resolve().parents[1]
LIB = ROOT / "instances" / "lib"


@pytest.fixture(scope="module")
def lib():
    return read_library(LIB)


@pytest.fixture(scope="module")
def open_entry(lib):
    """The smallest open entry (since 0.12 every open entry has 25 subareas or more)."""
    return min((e for e in lib.entries if not e.optimal), key=lambda e: (e.subareas, e.instance))


@pytest.fixture(scope="module")
def cle_uavs():
    return uavmilp.solve(uavmilp.read_instance(LIB / "paper" / "paper-4x4.json"), "cle").uavs


@pytest.fixture
def schedules(tmp_path, lib, open_entry):
    d = tmp_path / "mine"
    d.mkdir()
    shutil.copy(LIB / lib.get("bench-line-5-T30").schedule, d / "a-optimal.json")
    cle = uavmilp.solve(lib.instance("paper-4x4"), "cle").schedule
    uavmilp.write_schedule(d / "b-cle.json", cle)
    shutil.copy(LIB / open_entry.schedule, d / "c-open.json")
    bad = json.loads((LIB / lib.get("bench-grid-2x2-T24").schedule).read_text())
    row = next(r for r in bad["actions"] if any(a.startswith("cover:") for a in r))
    k = next(t for t, a in enumerate(row) if a.startswith("cover:"))
    row[k] = "idle"  # the UAV is over a subarea: an idle there breaks the place rule, coverage has a hole
    (d / "d-invalid.json").write_text(json.dumps(bad))
    unknown = json.loads((d / "a-optimal.json").read_text()) | {"instance": "no-such-instance"}
    (d / "e-unknown.json").write_text(json.dumps(unknown))
    other = json.loads((LIB / lib.get("bench-line-3-T24").schedule).read_text()) | {"instance": "bench-line-5-T30"}
    (d / "f-other.json").write_text(json.dumps(other))  # T = 24 actions for a T = 30 instance
    (d / "g-truncated.json").write_text((LIB / lib.get("bench-line-3-T24").schedule).read_text()[:200])
    (d / "notes.txt").write_text("not a schedule: not a .json file, not read")
    return d


def test_each_schedule_is_scored_by_hand(schedules, lib, open_entry, cle_uavs):
    scores, errors = score_directory(schedules, lib)
    by = {s.file: s for s in scores}
    assert list(by) == ["a-optimal.json", "b-cle.json", "c-open.json", "d-invalid.json"]
    a = by["a-optimal.json"]
    assert a.valid and a.gap == 0.0 and a.gap_best_known == 0.0 and a.gap_to == "optimum" and a.optimal
    b = by["b-cle.json"]
    assert b.instance == "paper-4x4" and b.best_known == b.bound == 19 and b.uavs == cle_uavs > 19
    assert b.gap == pytest.approx((cle_uavs - 19) / cle_uavs) and b.gap_to == "optimum"
    assert b.gap_best_known == pytest.approx((cle_uavs - 19) / 19)
    c = by["c-open.json"]
    assert c.gap_to == "bound" and c.bound == open_entry.bound < c.uavs == open_entry.uavs
    assert c.gap == pytest.approx((open_entry.uavs - open_entry.bound) / open_entry.uavs) and c.gap_best_known == 0
    d = by["d-invalid.json"]
    assert not d.valid and d.gap is None and d.gap_best_known is None and d.violations >= 1
    assert d.first_violation.startswith("[place]")
    assert [e.split(":", 1)[0] for e in errors] == ["e-unknown.json", "f-other.json", "g-truncated.json"]
    assert "no-such-instance" in errors[0] and "actions" in errors[1] and "JSON" in errors[2]
    assert all("\n" not in e for e in errors)


def test_tables_per_schedule_and_per_family(schedules, lib):
    scores, _ = score_directory(schedules, lib)
    t = instance_table(scores)
    assert list(t.columns) == list(SCORE_COLUMNS) and len(t) == 4
    notes = dict(zip(t["file"], t["note"]))
    assert notes["a-optimal.json"] == "optimal" and notes["d-invalid.json"].startswith("invalid: [place]")
    f = family_table(scores).set_index("family")
    assert f.loc["all", "schedules"] == 4 and f.loc["all", "valid"] == 3 and f.loc["all", "at_optimum"] == 1
    assert f.loc["bench", "schedules"] == 2 and f.loc["bench", "valid"] == 1
    valid = [s.gap for s in scores if s.valid]
    assert f.loc["all", "mean_gap_pct"] == round(100 * sum(valid) / 3, 2)
    assert f.loc["all", "max_gap_pct"] == round(100 * max(valid), 2)


def test_score_command_outputs(schedules, tmp_path, capsys):
    assert main(["score", str(schedules), "--json"]) == 2  # some files could not be scored
    out = capsys.readouterr()
    rows = json.loads(out.out)
    assert len(rows) == 4
    assert {"instance", "valid", "uavs", "best_known", "bound", "gap"} <= set(rows[0])
    err = out.err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("uavmilp: error: ") for line in err)
    assert "Traceback" not in out.err
    main(["score", str(schedules), "--csv"])
    csv = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert list(csv.columns) == list(SCORE_COLUMNS) and len(csv) == 4
    main(["score", str(schedules), "--latex", "--plot", str(tmp_path / "gaps.png")])
    text = capsys.readouterr().out
    assert text.count("\\begin{tabular}") == 2 and "best\\_known" in text and "best_known" not in text  # escaped
    assert (tmp_path / "gaps.png").stat().st_size > 0
    main(["score", str(schedules)])
    text = capsys.readouterr().out
    assert "| instance" in text and "| family" in text


def test_exit_status_valid_invalid(tmp_path, lib, capsys):
    d = tmp_path / "ok"
    d.mkdir()
    shutil.copy(LIB / lib.get("bench-line-3-T24").schedule, d / "x.json")
    assert main(["score", str(d)]) == 0
    bad = json.loads((d / "x.json").read_text())
    bad["actions"][0][0] = "charge"
    (d / "y.json").write_text(json.dumps(bad))
    assert main(["score", str(d)]) == 1
    capsys.readouterr()


def test_bad_arguments_are_one_line(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    for argv in (
        ["score", str(tmp_path / "missing")],
        ["score", str(empty)],
        ["score", str(empty), "--library", str(tmp_path)],
        ["score", str(empty), "--plot", str(tmp_path / "gaps.nope")],
    ):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("uavmilp: error: ")


def test_plot_gaps_draws_on_a_given_axes(schedules, lib):
    scores, _ = score_directory(schedules, lib)
    fig, ax = plt.subplots()
    assert plot_gaps(scores, ax=ax) is ax
    assert len(ax.patches) == 3 and [t.get_text() for t in ax.get_xticklabels()][1] == "paper-4x4"
    plt.close(fig)


def test_the_readme_walkthrough_scores_a_heuristic_in_process(tmp_path, monkeypatch, capsys):
    """The README's library walkthrough, command by command, in a scratch folder."""
    (tmp_path / "instances").symlink_to(ROOT / "instances")
    monkeypatch.chdir(tmp_path)
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## The benchmark library: scoring your heuristic", 1)[1].split("\n## ", 1)[0]
    block = section.split("```sh\n", 1)[1].split("```", 1)[0]
    lines = [line.split("  #", 1)[0] for line in block.splitlines()]
    assert lines[0].startswith("mkdir -p ")
    for path in shlex.split(lines[0])[2:]:
        Path(path).mkdir(parents=True)
    commands = [shlex.split(line) for line in lines if line.startswith("uavmilp ")]
    assert any(c[1] == "score" for c in commands) and any(c[1] == "solve" for c in commands)
    for argv in commands:
        assert main(argv[1:]) == 0, argv
    out = capsys.readouterr()
    assert "Traceback" not in out.err and '"best_known"' in out.out
    assert Path("out/mine-gaps.png").stat().st_size > 0
    plt.close("all")
