"""The hostile-input catalogue: every malformed file is refused fast, in bounded memory.

Each ``tests/data/hostile-*.json`` carries one flaw (tests/data/README.md says
which); a few large ones are generated here instead of committed. Every file
goes through the real CLI, ``uavmilp.cli.main``, with each method (and
``verify`` for schedules), in one subprocess whose address space is capped
with RLIMIT_AS: a regression that allocates gigabytes fails there instead of
swapping. Each run must exit 2, name the flawed field first on stderr, print
no traceback, write nothing and finish within a few seconds.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DATA = Path(__file__).resolve().parent / "data"

MEMORY_CAP = 2 * 2**30  # bytes of address space for the subprocess
SECONDS_PER_RUN = 3.0
ALARM_SECONDS = 5.0  # a run still going after this is stopped (and fails)
METHODS = ("sm", "cle", "spares", "milp")

# Instance files -> the field the error must name (first, after "uavmilp: error: ").
INSTANCES = {
    "hostile-battery-1e300.json": "battery",
    "hostile-battery-400-digits.json": "battery",
    "hostile-battery-cover-ratio.json": "cover_energy[1]",
    "hostile-bool-battery.json": "battery",
    "hostile-bool-subareas.json": "subareas",
    "hostile-charge-slots-1e9.json": "charge_slots",
    "hostile-cover-energy-1e-300.json": "cover_energy[1]",
    "hostile-duplicate-key.json": "battery",
    "hostile-dwell-table.json": "battery",
    "hostile-float-horizon.json": "horizon",
    "hostile-float-max-uavs.json": "max_uavs",
    "hostile-float-subareas.json": "subareas",
    "hostile-horizon-1e30.json": "horizon",
    "hostile-horizon-1e7.json": "horizon",
    "hostile-integer-5000-digits.json": "instance",
    "hostile-max-uavs-1e30.json": "max_uavs",
    "hostile-move-energy-400-digits.json": "move_energy[0][1]",
    "hostile-name-surrogate.json": "name",
    "hostile-nan-cover.json": "cover_energy[2]",
    "hostile-not-utf8.json": "instance file",
    "hostile-period-1e7.json": "horizon",
    "hostile-subareas-100000.json": "subareas",
    "hostile-utf16.json": "instance file",
    "hostile-physical-alpha-huge.json": "radio.alpha",
    "hostile-physical-altitude-zero.json": "radio.altitude_m",
    "hostile-physical-beta-huge.json": "radio.beta",
    "hostile-physical-bool-speed.json": "speed_m_s",
    "hostile-physical-carrier-zero.json": "radio.carrier_hz",
    "hostile-physical-charge-min-huge.json": "charge_min",
    "hostile-physical-coordinate-huge.json": "subareas_m[0][0]",
    "hostile-physical-duplicate-key.json": "battery_wh",
    "hostile-physical-duration-1e7.json": "duration_min",
    "hostile-physical-duration-huge.json": "duration_min",
    "hostile-physical-float-grid-rows.json": "grid.rows",
    "hostile-physical-grid-huge.json": "grid",
    "hostile-physical-mass-huge.json": "vehicle_mass_kg",
    "hostile-physical-received-power-huge.json": "radio.received_power_dbm",
    "hostile-physical-slot-tiny.json": "slot_min",
}

# Schedule files (checked with `verify` against a valid instance) -> field.
SCHEDULES = {
    "hostile-schedule-cover-huge-index.json": "actions[0][1]",
    "hostile-schedule-cover-leading-zero.json": "actions[0][1]",
    "hostile-schedule-cover-plus.json": "actions[0][1]",
    "hostile-schedule-cover-space.json": "actions[0][1]",
    "hostile-schedule-cover-underscore.json": "actions[0][1]",
    "hostile-schedule-cover-unicode-digit.json": "actions[0][1]",
    "hostile-schedule-cover-zero.json": "actions[0][1]",
    "hostile-schedule-duplicate-key.json": "instance",
    "hostile-schedule-initial-battery-400-digits.json": "initial[0].battery",
    "hostile-schedule-initial-location-huge.json": "initial[0].location",
    "hostile-schedule-move-negative.json": "actions[0][1]",
    "hostile-schedule-move-same.json": "actions[0][1]",
    "hostile-schedule-move-trailing-space.json": "actions[0][1]",
    "hostile-schedule-not-utf8.json": "schedule file",
    "hostile-schedule-successor-bools.json": "successor[0]",
    "hostile-schedule-successor-string.json": "successor[1]",
    "hostile-schedule-utf16.json": "schedule file",
}

# Generated here (too large to commit) -> (kind, field).
GENERATED = {
    "generated-deep-nesting.json": ("instance", "instance"),
    "generated-huge-file.json": ("instance", "instance file"),
    "generated-schedule-deep-nesting.json": ("schedule", "schedule"),
}

_RUNNER = textwrap.dedent(
    """
    import contextlib, io, json, resource, signal, sys, time, traceback
    cap, alarm = int(sys.argv[2]), float(sys.argv[3])
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))

    def timeout(signum, frame):
        raise TimeoutError(f"still running after {alarm} s")

    signal.signal(signal.SIGALRM, timeout)
    from uavmilp.cli import main
    import uavmilp.solving  # imported once up front: each case's time is its refusal, not Pyomo's import (~2 s)
    for case in json.loads(open(sys.argv[1], encoding="utf-8").read()):
        out, err = io.StringIO(), io.StringIO()
        start = time.perf_counter()
        signal.setitimer(signal.ITIMER_REAL, alarm)  # one hanging case must not stall the rest
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = main(case["argv"])
        except BaseException:  # the CLI let an exception escape: record it as a traceback
            code = None
            err.write(traceback.format_exc())
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        seconds = time.perf_counter() - start
        row = {"key": case["key"], "code": code, "stdout": out.getvalue(), "stderr": err.getvalue(), "s": seconds}
        print(json.dumps(row), flush=True)
    """
)


def _generate(directory: Path) -> dict[str, Path]:
    deep = 50_000
    paths = {name: directory / name for name in GENERATED}
    paths["generated-deep-nesting.json"].write_text("[" * deep + "]" * deep, encoding="utf-8")
    with paths["generated-huge-file.json"].open("wb") as fh:  # sparse: 100 MiB of NUL bytes, no disk used
        fh.truncate(100 * 2**20)
    actions = "[" * deep + "]" * deep
    paths["generated-schedule-deep-nesting.json"].write_text(
        f'{{"format": "uavmilp-schedule/1", "actions": {actions}}}', encoding="utf-8"
    )
    return paths


def _run_in_capped_process(cases: list[dict], tmp: Path, cap: int = MEMORY_CAP) -> dict[str, dict]:
    case_file = tmp / "cases.json"
    case_file.write_text(json.dumps(cases), encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    argv = [sys.executable, "-c", _RUNNER, str(case_file), str(cap), str(ALARM_SECONDS)]
    try:
        proc = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, timeout=120, check=False)
        stdout, stderr, code = proc.stdout, proc.stderr, proc.returncode
    except subprocess.TimeoutExpired as exc:  # keep the cases that did finish
        stdout = exc.stdout.decode() if isinstance(exc.stdout, bytes) else exc.stdout or ""
        stderr, code = "timed out", -1
    rows = {}
    for line in stdout.splitlines():
        row = json.loads(line)
        rows[row["key"]] = row
    if code != 0:
        rows["__crash__"] = {"stderr": stderr[-3000:], "code": code}
    return rows


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict]:
    tmp = tmp_path_factory.mktemp("hostile")
    generated = _generate(tmp)
    good = str(DATA / "good-uniform-2.json")
    cases = []
    instances = {name: DATA / name for name in INSTANCES}
    instances.update({n: p for n, p in generated.items() if GENERATED[n][0] == "instance"})
    schedules = {name: DATA / name for name in SCHEDULES}
    schedules.update({n: p for n, p in generated.items() if GENERATED[n][0] == "schedule"})
    for name, path in instances.items():
        for method in METHODS:
            out = tmp / f"{name}.{method}.out.json"
            argv = ["solve", str(path), "--method", method, "--schedule-out", str(out)]
            cases.append({"key": f"{name}|{method}", "argv": argv, "out": str(out)})
        cases.append({"key": f"{name}|show", "argv": ["show", str(path)], "out": None})
    for name, path in schedules.items():
        cases.append({"key": f"{name}|verify", "argv": ["verify", good, str(path)], "out": None})
    rows = _run_in_capped_process(cases, tmp)
    for case in cases:
        if case["key"] in rows:
            rows[case["key"]]["out"] = case["out"]
    return rows


def _expected() -> list[tuple[str, str]]:
    out = []
    for name, field in INSTANCES.items():
        out += [(f"{name}|{m}", field) for m in (*METHODS, "show")]
    out += [(f"{name}|verify", field) for name, field in SCHEDULES.items()]
    for name, (kind, field) in GENERATED.items():
        commands = (*METHODS, "show") if kind == "instance" else ("verify",)
        out += [(f"{name}|{c}", field) for c in commands]
    return out


@pytest.mark.parametrize(("key", "field"), _expected())
def test_refused_fast_naming_the_field(results, key, field):
    assert key in results, f"no result: the capped subprocess died first: {results.get('__crash__')}"
    r = results[key]
    assert "Traceback" not in r["stderr"], r["stderr"]
    assert r["code"] == 2, r
    assert r["stderr"].startswith(f"uavmilp: error: {field}: "), r["stderr"]
    assert r["stdout"] == ""
    assert r["s"] < SECONDS_PER_RUN, f"{key} took {r['s']:.2f} s"
    if r["out"] is not None:
        out = Path(r["out"])
        assert not out.exists()
        assert not list(out.parent.glob(f".{out.name}*")), "a temporary file was left behind"


def test_every_hostile_file_is_in_the_catalogue():
    on_disk = {p.name for p in DATA.glob("hostile-*.json")}
    assert on_disk == set(INSTANCES) | set(SCHEDULES)


def test_every_hostile_file_is_described_in_the_readme():
    readme = (DATA / "README.md").read_text(encoding="utf-8")
    missing = [name for name in (*INSTANCES, *SCHEDULES) if f"`{name}`" not in readme]
    assert not missing


def test_the_memory_cap_bites(tmp_path):
    """The harness would catch a regression: under the cap a 3 GiB allocation fails."""
    probe = tmp_path / "probe.py"
    probe.write_text("import numpy as np\nnp.ones(3 * 2**30 // 8)\n", encoding="utf-8")
    cases = [{"key": "probe", "argv": ["--version"]}]
    rows = _run_in_capped_process(cases, tmp_path)
    assert rows["probe"]["code"] == 0  # the CLI runs at all under the cap
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    code = f"import resource, runpy; resource.setrlimit(resource.RLIMIT_AS, ({MEMORY_CAP}, {MEMORY_CAP})); "
    code += f"runpy.run_path({str(probe)!r})"
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False)
    assert proc.returncode != 0 and "MemoryError" in proc.stderr
