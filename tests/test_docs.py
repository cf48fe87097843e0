"""The Python examples of the README and the docs run, and say what they print.

Each ```python block runs as written, from a scratch folder that sees the
repository's ``instances/`` and ``benchmarks/`` (the examples write into ``out/``).
"""

from __future__ import annotations

import re
from pathlib import Path

import matplotlib
import pytest

import uavmilp

matplotlib.use("Agg")  # headless: the examples draw figures
import matplotlib.pyplot as plt

ROOT = Path(__file__).resolve().parents[1]


def python_blocks(doc: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / doc).read_text(), flags=re.S)


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    for name in ("instances", "benchmarks"):
        (tmp_path / name).symlink_to(ROOT / name)
    (tmp_path / "out").mkdir()
    monkeypatch.chdir(tmp_path)
    yield tmp_path
    plt.close("all")


def run(doc: str, before: dict | None = None) -> dict:
    ns: dict = dict(before or {})
    for block in python_blocks(doc):
        exec(compile(block, doc, "exec"), ns)  # the documented example itself
    return ns


def test_readme_example_runs(scratch):
    ns = run("README.md")
    assert ns["exact"].status == "optimal" and ns["exact"].uavs == ns["exact"].bound


def test_api_walkthrough_runs_and_its_comments_are_true(scratch):
    inst = uavmilp.read_instance(ROOT / "instances" / "bench" / "grid-2x2-T24.json")
    uavmilp.write_schedule(scratch / "out" / "s.json", uavmilp.solve(inst, "spares").schedule)
    ns = run("docs/api.md")
    text = (ROOT / "docs" / "api.md").read_text()
    cle, exact = ns["cle"], ns["exact"]
    assert f"cle.status, cle.uavs, cle.bound  # {cle.status}, {cle.uavs}, {cle.bound}" in text
    source = f"BoundSource.{exact.bound_source.name}"
    assert f"exact.uavs, exact.bound, exact.bound_source  # {exact.uavs}, {exact.bound}, {source}" in text
    assert f"exact.status  # Status.{exact.status.name}" in text
    assert f"exact.termination  # Termination.{exact.termination.name}" in text
    assert (scratch / "out" / "map.png").stat().st_size > 0


def test_plotting_example_runs(scratch):
    run("docs/plotting.md")
    assert (scratch / "fig4.pdf").stat().st_size > 0


def test_readme_first_hour_commands_run(scratch, capsys):
    import shlex

    from uavmilp.cli import main

    readme = (ROOT / "README.md").read_text()
    block = readme.split("## The first hour", 1)[1].split("```sh\n", 1)[1].split("```", 1)[0]
    commands = [shlex.split(line.split("  #", 1)[0]) for line in block.splitlines() if line.startswith("uavmilp ")]
    assert len(commands) >= 10
    for argv in commands:
        assert main(argv[1:]) == 0, argv
    assert (scratch / "out" / "gantt.png").stat().st_size > 0 and (scratch / "out" / "gaps.png").stat().st_size > 0
    assert "Traceback" not in capsys.readouterr().err
