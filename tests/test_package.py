"""The package's shape: an acyclic import graph, solvers confined to the solve
side, a documented public API, short solve-layer functions, and registries
that a new method or formulation only needs one entry in."""

from __future__ import annotations

import ast
import pydoc
import subprocess
import sys
from pathlib import Path

import pytest

import uavmilp
from uavmilp import InputError, uniform_instance

PKG = Path(uavmilp.__file__).parent
SOLVER_SIDE = ("milp/", "solving.py")


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Every uavmilp module a file imports, at module level or in a function."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    tree = ast.parse(path.read_text())
    typing_only = {  # `if TYPE_CHECKING:` imports never run
        id(n)
        for block in ast.walk(tree)
        if isinstance(block, ast.If) and getattr(block.test, "id", "") == "TYPE_CHECKING"
        for n in ast.walk(block)
    }
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("uavmilp")}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            if not base.startswith("uavmilp"):
                continue
            for a in node.names:  # `from . import plot` imports a submodule, `from . import X` a name
                sub = PKG.parent / (base + "." + a.name).replace(".", "/")
                out.add(f"{base}.{a.name}" if sub.with_suffix(".py").exists() or sub.is_dir() else base)
    return out


def _graph() -> dict[str, set[str]]:
    files = sorted(PKG.rglob("*.py"))
    graph = {_module_name(f): _imports(f) for f in files}
    lazy = ast.literal_eval(
        next(
            n.value
            for n in ast.walk(ast.parse((PKG / "__init__.py").read_text()))
            if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "_LAZY"
        )
    )
    graph["uavmilp"] |= {f"uavmilp.{m}" for m in lazy.values()}  # the lazy exports count too
    return {k: {m for m in v if m in graph and m != k} for k, v in graph.items()}


def test_import_graph_has_no_cycle():
    graph = _graph()
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                pytest.fail("import cycle: " + " -> ".join([*path[path.index(n) :], n]))
            if n not in state:
                visit(n, [*path, n])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert len(graph) > 20  # the walk saw the package


def test_only_the_solve_side_imports_a_solver():
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG).as_posix()
        roots = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                roots |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                roots.add(node.module.split(".")[0])
        if roots & {"pyomo", "highspy", "pyscipopt"}:
            assert rel.startswith(SOLVER_SIDE), f"{rel} imports a solver"


def test_heuristics_do_not_import_the_milp_side():
    graph = _graph()
    for m, deps in graph.items():
        if m.startswith("uavmilp.heuristics"):
            assert not {d for d in deps if d.startswith(("uavmilp.milp", "uavmilp.solving"))}, m


def test_solve_layer_functions_are_short():
    for rel in ("solving.py", "milp/solve.py"):
        tree = ast.parse((PKG / rel).read_text())
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                assert length <= 60, f"{rel}:{node.name} has {length} lines"


def test_help_shows_the_api():
    text = pydoc.render_doc(uavmilp, renderer=pydoc.plaintext)
    for name in ("solve", "MilpParams", "Result", "read_instance", "verify", "gantt", "InputError"):
        assert name in text
    assert "Typical use" in text


def test_importing_data_types_loads_no_solver_and_no_matplotlib():
    code = (
        "import sys, uavmilp; uavmilp.read_instance; uavmilp.verify;"
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'pyomo', 'highspy', 'pyscipopt', 'matplotlib'}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=PKG.parent)
    assert out.stdout.strip() == "[]"


def test_a_new_heuristic_with_its_own_statistics_is_one_registry_entry(monkeypatch, capsys):
    """Its statistics class lives with it: result.py lists no method."""
    from uavmilp import cli, solving
    from uavmilp.heuristics import HEURISTICS, HeuristicRun

    class EveryoneStats:
        def to_dict(self, subareas):
            return {"everyone_rows": subareas * 2}

        def summary_rows(self, subareas):
            return [("everyone's rows", subareas * 2)]

        def summary_tail(self):
            return ["(a table of everyone)"]

    class Everyone:
        """Test heuristic: the spares schedule under another name, with statistics of its own."""

        name = "everyone"
        summary = "test only"
        warm_start_max_subareas = None

        def run(self, instance, slotted=None):
            out = HEURISTICS["spares"].run(instance, slotted)
            return HeuristicRun(out.schedule, EveryoneStats())

    monkeypatch.setitem(HEURISTICS, "everyone", Everyone())
    inst = uniform_instance(2, 8, 5, 1, 1, 1)
    r = uavmilp.solve(inst, "everyone")
    assert r.verified and r.method == "everyone"
    assert r.to_dict()["everyone_rows"] == 4
    assert "everyone's rows" in r.summary() and r.summary().endswith("(a table of everyone)")
    assert "everyone" in [h.name for h in solving.warm_start_candidates(inst)]
    assert cli.main(["solve", "--help"]) == 0
    assert "everyone" in capsys.readouterr().out


def test_a_new_heuristic_with_its_own_size_is_one_registry_entry(monkeypatch):
    """Its size estimate lives with it: the size guard (limits.py) names no method."""
    from uavmilp.heuristics import HEURISTICS
    from uavmilp.limits import check_size, estimate_size

    class Hungry:
        """Test heuristic: the spares schedule, declaring a table of 10^12 cells."""

        name = "hungry"
        summary = "test only"
        warm_start_max_subareas = None

        def run(self, instance, slotted=None):
            return HEURISTICS["spares"].run(instance, slotted)

        def estimate_cells(self, instance):
            return 10**12

    inst = uniform_instance(2, 8, 5, 1, 1, 1)
    before = check_size(inst)
    monkeypatch.setitem(HEURISTICS, "hungry", Hungry())
    assert estimate_size(inst).cells == 10**12 and estimate_size(inst).rows == before.rows
    with pytest.raises(InputError, match="hungry heuristic") as err:
        check_size(inst)
    assert err.value.field == "battery" and "Limits.max_cells" in err.value.why
    assert uavmilp.solve(inst, "hungry").verified  # a Python instance is not guarded: it still runs
    monkeypatch.delitem(HEURISTICS, "hungry")
    assert check_size(inst) == before


def test_a_new_formulation_is_one_registry_entry(monkeypatch):
    from uavmilp.milp import FORMULATIONS
    from uavmilp.milp.aggregated import Aggregated

    class Again(Aggregated):
        name = "again"

    monkeypatch.setitem(FORMULATIONS, "again", Again())
    r = uavmilp.solve(uniform_instance(2, 8, 5, 1, 1, 1), "milp", uavmilp.MilpParams(formulation="again", force=True))
    assert r.status == "optimal" and r.stats.formulation == "again"
    with pytest.raises(InputError, match="formulation"):
        uavmilp.solve(uniform_instance(2, 8, 5), "milp", uavmilp.MilpParams(formulation="nope"))


def test_lazy_exports_resolve_to_functions_not_modules():
    import uavmilp.solving

    assert callable(uavmilp.solve) and uavmilp.solve.__module__ == "uavmilp.solving"
    with pytest.raises(AttributeError):
        uavmilp.no_such_name  # noqa: B018
