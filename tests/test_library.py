"""The benchmark library: its instances, its consistency, the improve-only merge, the builder, ``uavmilp lib``."""

from __future__ import annotations

import dataclasses
import importlib.util
import io
import json
import shutil
import sys
import tomllib
from pathlib import Path

import pandas as pd
import pytest

import uavmilp
from uavmilp import InputError, parse_instance, read_instance, uniform_instance
from uavmilp.cli import main
from uavmilp.library import (
    INDEX_COLUMNS,
    LIBRARY_FORMAT,
    RELAXATION_SOURCES,
    Attempt,
    Spec,
    check_library,
    default_library_path,
    library_specs,
    merge,
    read_library,
    update_library,
)

ROOT = Path(__file__).resolve().parents[1]
LIB = ROOT / "instances" / "lib"


# --------------------------------------------------------------------------- which instances


def test_the_specs_are_unique_and_cover_the_families():
    specs = library_specs()
    names = [s.name for s in specs]
    assert len(specs) >= 60 and len(set(names)) == len(names)
    families = {s.family for s in specs}
    assert families == {"paper", "scale", "bench", "periodic", "large"}
    assert any(s.parse().subareas >= 100 for s in specs) and any(s.parse().mode == "periodic" for s in specs)


def _same(a, b) -> bool:
    return a.to_dict() | {"name": ""} == b.to_dict() | {"name": ""}


def test_table_ii_and_every_distinct_figure_instance_is_in_the_paper_family():
    paper = {s.name: s for s in library_specs() if s.family == "paper"}
    table2 = read_instance(ROOT / "instances" / "paper-4x4.json")
    assert dataclasses.replace(paper["paper-4x4"].parse(), mode="horizon") == table2
    swept = {"battery_wh": "E{:g}-c5-h2.5", "size": "", "charge_min": "E880-c{:g}-h2.5", "slot_min": "E880-c5-h{:g}"}
    expected = {"paper-4x4"}
    for k in (3, 4, 5, 6, 7):
        spec = tomllib.loads((ROOT / "benchmarks" / "paper" / f"fig{k}.toml").read_text())["instances"][0]
        for key, values in spec.items():
            if key == "size":
                expected |= {f"table2-{v}x{v}-E880-c5-h2.5" for v in values}
            elif key in swept:
                expected |= {"table2-4x4-" + swept[key].format(v) for v in values}
    expected.discard("table2-4x4-E880-c5-h2.5")  # it is Table II, already in as paper-4x4
    assert set(paper) == expected


def test_the_bench_family_is_the_committed_benchmark_set():
    bench = {s.name: s for s in library_specs() if s.family == "bench"}
    files = sorted((ROOT / "instances" / "bench").glob("*.json"))
    assert sorted(bench) == sorted("bench-" + f.stem for f in files)
    for f in files:
        assert _same(bench["bench-" + f.stem].parse(), read_instance(f)), f.name


def test_the_scale_family_is_the_exact_scale_benchmark():
    spec = importlib.util.spec_from_file_location("exact_scale", ROOT / "benchmarks" / "exact_scale.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    ours = [s.parse() for s in library_specs() if s.family == "scale"]
    theirs = module.instances()
    assert [i.name for i in ours] == [i.name for i in theirs]
    assert all(_same(a, b) for a, b in zip(ours, theirs))


# --------------------------------------------------------------------------- the committed library


@pytest.fixture(scope="module")
def lib():
    return read_library(LIB)


def test_the_committed_library_is_consistent(lib):
    assert check_library(lib) == []  # every best-known schedule verifies, names its instance, has the index's fleet


def test_the_committed_library_meets_its_targets(lib):
    df = lib.frame()
    assert list(df.columns) == list(INDEX_COLUMNS)
    assert len(df) >= 60 and df["instance"].is_unique
    assert set(df["instance"]) == {s.name for s in library_specs()}  # the build is complete
    opt = df[df["status"] == "optimal"]
    assert len(opt) >= 45
    assert (opt["bound"] == opt["uavs"]).all()
    bounded = df.dropna(subset=["bound"])
    assert (bounded["bound"] <= bounded["uavs"]).all()
    assert set(bounded["bound_source"]) <= RELAXATION_SOURCES
    assert (df.loc[df["status"] == "open", "bound"] < df.loc[df["status"] == "open", "uavs"]).all()
    assert df["code_state"].str.match(r"^\d+\.\d+\.\d+\+").all() and (df["time_s"] >= 0).all()
    meta = tomllib.loads((LIB / "library.toml").read_text())
    assert meta["format"] == LIBRARY_FORMAT and meta["instances"] == len(df) and meta["optimal"] == len(opt)


def test_index_paths_are_relative_and_files_are_small(lib):
    for e in lib.entries:
        for rel in (e.file, e.schedule):
            assert not Path(rel).is_absolute() and (LIB / rel).is_file()
            assert (LIB / rel).stat().st_size < 2_000_000
        assert e.file == f"{e.family}/{e.instance}.json" and e.schedule == f"{e.family}/{e.instance}.schedule"


def test_the_library_ships_with_the_package():
    link = Path(uavmilp.__file__).parent / "lib_data"
    assert link.resolve() == LIB.resolve()
    assert default_library_path().resolve() == LIB.resolve()
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())
    data = pyproject["tool"]["setuptools"]["package-data"]["uavmilp"]
    assert {"lib_data/*.csv", "lib_data/*.toml", "lib_data/*/*.json", "lib_data/*/*.schedule"} <= set(data)
    assert read_library(LIB / "index.csv").entries == read_library().entries  # a directory or its index


# --------------------------------------------------------------------------- improve only


TINY = uniform_instance(2, 10, 4, 1, 1, 1, name="tiny")  # spares: 5 UAVs (optimal), SM: 6
SPEC = Spec("bench", "tiny", TINY.to_dict())


def attempt(schedule=None, bound=None, source="lp", method="spares"):
    uavs = None if schedule is None else schedule.fleet
    return Attempt(schedule, uavs, method, bound, source, 1.5, 20.0, "0.2.0+gtest")


@pytest.fixture(scope="module")
def schedules():
    """The spares schedule (optimal) and the SM schedule (larger) of the tiny instance."""
    spares, sm = uavmilp.solve(TINY, "spares"), uavmilp.solve(TINY, "sm")
    assert spares.uavs < sm.uavs
    return spares.schedule, sm.schedule


def test_a_new_entry_takes_the_attempt(schedules):
    _, sm = schedules
    entry, written, notes = merge(None, attempt(sm, 2, "combinatorial", "sm"), SPEC, TINY)
    assert written is not None and written.instance == "tiny" and notes == []
    assert (entry.uavs, entry.bound, entry.bound_source, entry.status) == (sm.fleet, 2, "combinatorial", "open")
    assert (entry.file, entry.schedule) == ("bench/tiny.json", "bench/tiny.schedule")
    assert (entry.schedule_method, entry.code_state, entry.time_s, entry.time_limit_s) == ("sm", "0.2.0+gtest", 1.5, 20)


def test_a_schedule_replaces_only_a_larger_one(schedules):
    spares, sm = schedules
    old, _, _ = merge(None, attempt(sm, 2, "combinatorial", "sm"), SPEC, TINY)
    same, written, _ = merge(old, attempt(sm, None, None, "cle"), SPEC, TINY)
    assert written is None and same == old  # as large: nothing changes
    better, written, notes = merge(old, attempt(spares, None, None), SPEC, TINY)
    assert written is not None and better.uavs == spares.fleet and better.schedule_method == "spares"
    assert notes == [f"schedule {sm.fleet} -> {spares.fleet} UAVs (spares)"]
    worse, written, _ = merge(better, attempt(sm, None, None, "sm"), SPEC, TINY)
    assert written is None and worse.uavs == spares.fleet


def test_a_schedule_that_does_not_verify_is_refused(schedules):
    spares, sm = schedules
    old, _, _ = merge(None, attempt(sm, 2, "combinatorial", "sm"), SPEC, TINY)
    kind = spares.kind.copy()
    kind[:, :] = 0  # everybody idles: nothing is covered
    broken = dataclasses.replace(spares, kind=kind, src=spares.src * 0, dst=spares.dst * 0)
    entry, written, notes = merge(old, attempt(broken), SPEC, TINY)
    assert written is None and entry.uavs == old.uavs and "verifier rejects" in notes[0]
    none, _, notes = merge(None, attempt(broken), SPEC, TINY)
    assert none is None and "not added" in notes[-1]


def test_a_bound_rises_only_by_a_relaxation(schedules):
    spares, sm = schedules
    old, _, _ = merge(None, attempt(sm, 2, "combinatorial", "sm"), SPEC, TINY)
    conservative, _, notes = merge(old, attempt(None, 3, "conservative"), SPEC, TINY)
    assert conservative.bound == 2 and "not a relaxation" in notes[0]
    lower, _, _ = merge(old, attempt(None, 1, "lp"), SPEC, TINY)
    assert lower.bound == 2 and lower.bound_source == "combinatorial"
    too_high, _, notes = merge(old, attempt(None, sm.fleet + 1, "milp"), SPEC, TINY)
    assert too_high.bound == 2 and "exceeds the verified fleet" in notes[0]
    both = attempt(spares, spares.fleet, "descent")
    done, _, _ = merge(old, dataclasses.replace(both, code_state="0.2.0+gnew", time_s=7.0), SPEC, TINY)
    assert (done.uavs, done.bound, done.bound_source, done.status) == (spares.fleet, spares.fleet, "descent", "optimal")
    assert (done.code_state, done.time_s) == ("0.2.0+gnew", 7.0)
    assert done.optimal


def test_the_builder_resumes_and_only_improves(tmp_path, schedules):
    spares, _ = schedules
    other = uniform_instance(3, 10, 6, 1, 1, 1, name="other")
    specs = [SPEC, Spec("periodic", "other", other.to_dict())]
    calls = []

    def weak(inst, limit):
        calls.append(inst.name)
        return attempt(uavmilp.solve(inst, "sm").schedule, 2, "combinatorial", "sm")

    entries = update_library(tmp_path, specs=specs, solver=weak, time_limit_s=3)
    assert calls == ["tiny", "other"] and len(entries) == 2
    assert check_library(read_library(tmp_path)) == []
    update_library(tmp_path, specs=specs, solver=weak)  # resumable: nothing is missing, nothing is solved
    assert calls == ["tiny", "other"]

    def strong(inst, limit):
        calls.append(inst.name)
        r = uavmilp.solve(inst, "spares")
        return attempt(r.schedule, r.bound, str(r.bound_source))

    update_library(tmp_path, specs=specs, solver=strong, resolve=True, only=["tin"])
    lib = read_library(tmp_path)
    assert calls[-1] == "tiny" and lib.get("tiny").uavs == spares.fleet and lib.get("tiny").status == "optimal"
    assert lib.get("other").schedule_method == "sm"  # not asked
    update_library(tmp_path, specs=specs, solver=weak, resolve=True)  # a weaker run changes nothing
    again = read_library(tmp_path)
    assert again.get("tiny") == lib.get("tiny") and check_library(again) == []


# --------------------------------------------------------------------------- the check and the command line


@pytest.fixture
def copy(tmp_path):
    """A copy of the library cut down to two optimal and two open instances (the check stays quick)."""
    dst = tmp_path / "lib"
    shutil.copytree(LIB, dst)
    df = pd.read_csv(dst / "index.csv")
    small = df[df["status"] == "optimal"].head(2), df[df["status"] == "open"].tail(2)
    pd.concat(small).to_csv(dst / "index.csv", index=False)
    return dst


def edit_index(root: Path, name: str, **values) -> None:
    df = pd.read_csv(root / "index.csv")
    for k, v in values.items():
        df[k] = df[k].astype(object)  # any value, as a hand edit could write
        df.loc[df["instance"] == name, k] = v
    df.to_csv(root / "index.csv", index=False)


def test_check_finds_each_kind_of_inconsistency(copy):
    lib = read_library(copy)
    opt = next(e for e in lib.entries if e.optimal)
    op = next(e for e in lib.entries if not e.optimal)
    edit_index(copy, opt.instance, status="open")
    edit_index(copy, op.instance, bound=op.uavs + 1)
    problems = check_library(read_library(copy))
    assert any(p.startswith(opt.instance) and "status 'open'" in p for p in problems)
    assert any(p.startswith(op.instance) and "exceeds the fleet" in p for p in problems)
    sched = json.loads((copy / opt.schedule).read_text())
    sched["actions"][0][1] = "charge"
    (copy / opt.schedule).write_text(json.dumps(sched))
    assert any("does not verify" in p for p in check_library(read_library(copy)))


def test_lib_check_and_table_commands(copy, capsys):
    assert main(["lib", "check", "--library", str(copy)]) == 0
    assert capsys.readouterr().out.startswith("consistent: ")
    assert main(["lib", "table", "--library", str(copy), "--format", "csv"]) == 0
    table = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert len(table) == len(read_library(copy)) and {"best_known", "bound", "status"} <= set(table.columns)
    edit_index(copy, table["instance"][0], uavs=1)
    assert main(["lib", "check", "--library", str(copy)]) == 1
    assert "the index says 1 UAVs" in capsys.readouterr().out


def test_lib_commands_reject_bad_input(tmp_path, capsys):
    assert main(["lib", "check", "--library", str(tmp_path)]) == 2
    assert "no library.toml" in capsys.readouterr().err
    (tmp_path / "library.toml").write_text('format = "other/1"')
    with pytest.raises(InputError, match="uavmilp-lib/1"):
        read_library(tmp_path)
    assert main(["lib", "update", "--library", str(tmp_path), "--time-limit", "0"]) == 2
    assert main(["lib", "build", "--library", str(tmp_path), "--threads", "0"]) == 2


def test_python_m_uavmilp_runs_the_command_line():
    import subprocess

    out = subprocess.run([sys.executable, "-m", "uavmilp", "lib", "check"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0 and out.stdout.startswith("consistent: ")


@pytest.mark.slow
def test_lib_update_re_solves_and_never_worsens(copy, capsys):
    before = read_library(copy)
    assert main(["lib", "update", "--library", str(copy), "--time-limit", "10", "--open"]) == 0
    assert main(["lib", "update", "--library", str(copy), "--time-limit", "10", "--only", "paper-4x4"]) == 0
    after = read_library(copy)
    assert check_library(after) == []
    for e in before.entries:
        new = after.get(e.instance)
        assert new.uavs <= e.uavs and (new.bound or 0) >= (e.bound or 0)


def test_spec_data_are_instance_files():
    for s in library_specs()[:5]:
        assert parse_instance(json.dumps(s.data)).name == s.name


def test_license_and_citation_files():
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    assert tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["license"] == "MIT"
    cff = (ROOT / "CITATION.cff").read_text()
    assert "cff-version: 1.2.0" in cff and f"version: {uavmilp.__version__}" in cff and "license: MIT" in cff
    assert LIBRARY_FORMAT in cff


def test_docs_library_shows_the_committed_tables(lib):
    from uavmilp.library import tables

    text = (ROOT / "docs" / "library.md").read_text()
    section = text.split("\n## The instances\n", 1)[1]
    assert tables(lib, "markdown") in section
    n, opt = len(lib), sum(e.optimal for e in lib.entries)
    assert f"{n} instances, {opt} certified optimal" in section


def test_every_committed_instance_file_is_its_spec(lib):
    from uavmilp.library import same_instance_file

    specs = {s.name: s for s in library_specs()}
    for e in lib.entries:
        assert specs[e.instance].family == e.family
        assert same_instance_file(LIB / e.file, specs[e.instance]), e.instance


def test_an_edited_instance_file_is_not_re_solved(tmp_path, schedules):
    calls = []

    def solver(inst, limit):
        calls.append(inst.name)
        return attempt(uavmilp.solve(inst, "sm").schedule, 2, "combinatorial", "sm")

    update_library(tmp_path, specs=[SPEC], solver=solver)
    data = json.loads((tmp_path / "bench" / "tiny.json").read_text()) | {"battery": 5}
    (tmp_path / "bench" / "tiny.json").write_text(json.dumps(data))
    out = io.StringIO()
    update_library(tmp_path, specs=[SPEC], solver=solver, resolve=True, log=out)
    assert calls == ["tiny"] and "differs" in out.getvalue()


def test_the_budget_stops_starting_instances(tmp_path, schedules):
    calls = []

    def solver(inst, limit):
        calls.append(inst.name)
        return attempt(uavmilp.solve(inst, "sm").schedule, 2, "combinatorial", "sm")

    other = Spec("bench", "other", uniform_instance(3, 10, 6, 1, 1, 1, name="other").to_dict())
    out = io.StringIO()
    update_library(tmp_path, specs=[SPEC, other], solver=solver, budget_s=0, log=out)
    assert calls == [] and "budget of 0 s is spent: tiny and the rest wait" in out.getvalue()
    update_library(tmp_path, specs=[SPEC, other], solver=solver, budget_s=3600)
    assert calls == ["tiny", "other"]
    assert main(["lib", "update", "--library", str(tmp_path), "--budget", "-1"]) == 2


def test_a_bad_index_row_is_an_input_error(copy, capsys):
    edit_index(copy, read_library(copy).entries[0].instance, uavs="many")
    with pytest.raises(InputError, match="line 2"):
        read_library(copy)
    assert main(["lib", "check", "--library", str(copy)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "index.csv, line 2" in err


@pytest.mark.slow
def test_the_wheel_holds_the_library(tmp_path):
    """A plain install gets the library: the wheel carries every index, instance and schedule file."""
    import subprocess
    import zipfile

    src = tmp_path / "src"  # build from a copy: an in-tree build leaves build/ behind
    shutil.copytree(ROOT / "uavmilp", src / "uavmilp", symlinks=True, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(LIB, src / "instances" / "lib")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, src / name)
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path), str(src)],
        check=True,
        capture_output=True,
        cwd=tmp_path,
    )
    names = set(zipfile.ZipFile(next(tmp_path.glob("uavmilp-*.whl"))).namelist())
    lib = read_library(LIB)
    wanted = {"uavmilp/lib_data/index.csv", "uavmilp/lib_data/library.toml"}
    wanted |= {f"uavmilp/lib_data/{p}" for e in lib.entries for p in (e.file, e.schedule)}
    assert wanted <= names


def test_every_proven_bound_source_enters_the_library():
    """The sortie model's exact-energy bound (sortie_lp) closes library rows as any relaxation does."""
    from uavmilp.result import BoundSource

    assert RELAXATION_SOURCES == {str(s) for s in BoundSource} and "sortie_lp" in RELAXATION_SOURCES
    assert "conservative" not in RELAXATION_SOURCES
