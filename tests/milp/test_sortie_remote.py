"""Workers of the branch-and-price search in processes of their own (uavmilp.milp.sortie.remote):
the tree closes at the same optimum, the process solves nodes, and a process that fails, a
Ctrl-C or a time limit loses no node and leaves no process behind."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
import time

import pytest

from uavmilp import verify
from uavmilp.milp.sortie import Sortie
from uavmilp.milp.sortie.branch import _PRUNED, Search
from uavmilp.milp.sortie.remote import RemoteWorker
from uavmilp.progress import silent

from .test_sortie_branch import _gap, _periodic_gap, _search

pytestmark = pytest.mark.skipif(os.name != "posix", reason="worker processes are POSIX only")


def _filed(monkeypatch) -> list[str]:
    """The kinds of the replies the worker processes' proxies file."""
    kinds: list[str] = []
    original = Search._file

    def file(self, me, node, reply):
        if reply is not None and reply is not _PRUNED:
            kinds.append(reply.kind)
        return original(self, me, node, reply)

    monkeypatch.setattr(Search, "_file", file)
    return kinds


def _hold_the_first_worker(monkeypatch) -> None:
    """The trees here are small: below the root, worker 0 waits until the process is ready, and a
    little at each node, so that the process takes nodes."""
    original = Search.solve_node

    def slow(self, node):
        if self._me().index == 0 and node.neg_depth < 0:
            t0 = time.perf_counter()
            while (r := self.workers[1].remote) is not None and not r.ready and time.perf_counter() - t0 < 30:
                time.sleep(0.05)
            time.sleep(0.2)
        return original(self, node)

    monkeypatch.setattr(Search, "solve_node", slow)


def _processes(search: Search) -> list[subprocess.Popen]:
    return [w.remote.proc for w in search.workers if w.remote is not None]


@pytest.mark.parametrize("make", [_gap, _periodic_gap])
def test_a_worker_process_shares_the_tree_and_the_search_proves_the_same_optimum(monkeypatch, make):
    """random-3-s1-T14 and random-3-s2-P8 (5 at the root, 6 optimal), with column management at
    nearly every node: the tree closes at 6 with a verified schedule, and the process solved
    nodes of it (the root's children are the first nodes either worker can take)."""
    inst = make()
    kinds = _filed(monkeypatch)
    search = _search(inst, workers=2, processes=True, column_cap=0.5, column_keep=0.25)
    _hold_the_first_worker(monkeypatch)
    got = search.run()
    assert got.closed and got.bound == 6 and got.schedule.fleet == 6 and verify(inst, got.schedule).ok
    assert got.open_nodes == 0 and got.open_share == 0.0
    assert search.workers[1].master is None and search.workers[1].remote is not None
    assert kinds and set(kinds) == {"settled"}
    assert got.nodes >= len(kinds) + 1
    assert all(p.poll() is not None for p in _processes(search))  # stopped when the search ended


def test_a_worker_process_that_dies_loses_no_node(monkeypatch):
    """The process is killed as it gets its first node: that node goes back to the tree, the
    worker goes on in a thread, and the tree still closes at the optimum."""
    original = RemoteWorker.solve
    killed: list[int] = []

    def die(self, task, give_up):
        self.proc.kill()
        self.proc.wait()
        killed.append(task.depth)
        return original(self, task, give_up)

    monkeypatch.setattr(RemoteWorker, "solve", die)
    _hold_the_first_worker(monkeypatch)
    inst = _gap()
    search = _search(inst, workers=2, processes=True)
    got = search.run()
    assert killed == [1]  # the process got one of the root's children, and no node after it
    assert search.workers[1].remote is None and search.workers[1].master is not None  # a thread since
    assert got.closed and got.bound == 6 and got.schedule.fleet == 6 and verify(inst, got.schedule).ok


def test_a_deadline_stops_the_worker_process():
    """Half a second for a tree the process cannot join before its end: the search stops at the
    deadline (closed or open at the root's bound) and the process it started is not running."""
    search = _search(_periodic_gap(), deadline=time.perf_counter() + 0.5, workers=2, processes=True)
    got = search.run()
    assert len(_processes(search)) == 1  # it was started
    assert not got.interrupted and got.schedule.fleet == 6
    assert got.bound == 6 if got.closed else got.bound == 5
    assert all(p.poll() is not None for p in _processes(search))


def test_the_worker_process_does_not_run_the_callers_script_again(tmp_path):
    """A script without a ``__main__`` guard: its top level runs once, where the spawn start
    method of multiprocessing would run it again in every worker process."""
    log = tmp_path / "runs.txt"
    script = tmp_path / "unguarded.py"
    script.write_text(
        textwrap.dedent(
            f"""
            import time
            from uavmilp import MilpParams, solve
            from uavmilp.generate import generate
            from uavmilp.milp.sortie.branch import _PRUNED, Search
            with open({str(log)!r}, "a") as f:
                f.write("run\\n")
            solved = []  # the nodes the worker process solved
            file, solve_node = Search._file, Search.solve_node
            def filed(self, me, node, reply):
                if reply is not None and reply is not _PRUNED:
                    solved.append(reply.kind)
                return file(self, me, node, reply)
            def held(self, node):  # the tree is small: worker 0 waits for the process below the root
                t0 = time.perf_counter()
                while node.neg_depth < 0 and self._me().index == 0 and time.perf_counter() - t0 < 30:
                    r = self.workers[1].remote
                    if r is None or r.ready:
                        break
                    time.sleep(0.05)
                time.sleep(0.2 if node.neg_depth < 0 and self._me().index == 0 else 0)
                return solve_node(self, node)
            Search._file, Search.solve_node = filed, held
            r = solve(generate("random", n=3, seed=1, horizon=14), "milp",
                      MilpParams(formulation="sortie", threads=2, time_limit_s=60))
            print(r.status, r.uavs, r.bound, len(solved) > 0)
            """
        )
    )
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["optimal", "6", "6", "True"]  # the worker process solved nodes
    assert log.read_text() == "run\n"


def test_a_worker_process_that_cannot_start_leaves_a_thread_worker(monkeypatch):
    """The child cannot import the package (an interpreter that exits at once): the search still
    has two workers, the second in a thread, and the tree closes at the optimum."""
    monkeypatch.setattr(sys, "executable", "/bin/false")
    inst = _periodic_gap()
    search = _search(inst, workers=2, processes=True)
    got = search.run()
    assert got.closed and got.bound == 6 and got.schedule.fleet == 6 and verify(inst, got.schedule).ok
    assert search.workers[1].remote is None and search.workers[1].master is not None


def test_the_worker_spec_forwards_every_option_the_search_takes_from_its_caller():
    """A worker process builds its Search from the spec: an option of Search that the spec does not
    carry would make the process search differently. The ones left out are the search's own
    (its deadline, progress, clock, node limit, root rows, workers, dive) or are the instance's."""
    import dataclasses
    import inspect

    from uavmilp.milp.sortie.remote import WorkerSpec

    own = {"deadline", "progress", "clock", "node_limit", "rows", "workers", "dive_share", "processes"}
    options = set(inspect.signature(Search.__init__).parameters) - {"self"} - own
    assert options == {f.name for f in dataclasses.fields(WorkerSpec)}


def test_worker_processes_are_a_sortie_option():
    assert Sortie().worker_processes is True
    assert Sortie(worker_processes=False).worker_processes is False


def test_no_process_is_started_for_a_tree_with_no_open_node():
    """The root's bound already meets the incumbent (as when the dive found the optimum): the
    search has nothing to hand a process, so its second worker is a thread."""
    inst = _gap()
    warm = _search(inst).incumbent
    search = Search(inst, [], warm, warm.fleet, math.inf, silent(), workers=2, processes=True)
    got = search.run()
    assert got.closed and got.nodes == 0 and got.bound == warm.fleet
    assert all(w.remote is None for w in search.workers)
