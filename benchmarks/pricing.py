"""Sortie pricing: the numpy labelling of ``Pricer`` against the same algorithm compiled with numba.

    python benchmarks/pricing.py [--time-limit 60] [--names paper-4x4,line-6-T36,...] [--captures 12]
        [--capture-time 10] [--repeat 3] [--no-end-to-end]

Needs numba (``pip install numba``), which uavmilp does not depend on. ``NumbaPricer`` below
replaces ``Pricer._label`` (uavmilp.milp.sortie.pricing) by a compiled kernel of the same
algorithm: the same candidates in the same order, the same floating point operations in the same
order, the same tolerance (``uavmilp.energy.tolerance``, through ``Pricer``), the same dominance
and the same stable order of labels, so the same labels, the same least reduced cost and the same
columns. The kernel runs a chunk of slots per call so that the deadline is still checked between
chunks (numba cannot read the clock).

Rows: ``paper-4x4`` (``instances/paper-4x4.json``, discretised as the CLI does) and the named
families of ``benchmarks/exact_scale.py``. For each row:

1. **capture**: a sortie solve (``MilpParams(formulation="sortie", force=True, threads=1)``)
   of ``--capture-time`` seconds records the arguments of every ``Pricer.run`` call (the column
   generation's and the branch-and-price nodes' duals, branching costs included); ``--captures``
   of them, evenly spaced, are kept.
2. **pricing**: both kernels price the kept duals in this process, ``--repeat`` times each (the
   best total counts); they must agree (least reduced cost to 1e-9, the same number of labels);
   ``flights`` says whether they also returned the same columns. ``ratio`` = compiled / numpy.
   numba's compile time (the first call) is reported apart and excluded.
3. **end-to-end** (unless ``--no-end-to-end``): the same solve with ``--time-limit``, once with
   each kernel (the compiled one patched into the sortie modules), wall-clock seconds, the share
   of it in pricing (``Pricer.run`` and ``Pricer.chain``), status, fleet, bound and
   branch-and-price nodes. A run that hits the limit compares the work done, not the time.

Times are wall-clock seconds on the machine that ran them; compare the ratios.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import uavmilp.milp.sortie as sortie_mod
import uavmilp.milp.sortie.branch as branch_mod
from uavmilp import MilpParams, read_instance, solve
from uavmilp.discretize import as_slotted
from uavmilp.instance import SlottedInstance
from uavmilp.milp.sortie.pricing import OutOfTimeInPricing, Pricer
from uavmilp.physical import PhysicalInstance

try:
    from numba import njit
except ImportError:  # the benchmark compares against numba; the package never needs it
    sys.exit("benchmarks/pricing.py needs numba: pip install numba")

ROOT = Path(__file__).resolve().parent.parent
DEFAULT = "paper-4x4,line-6-T36,random-8-s2-T36,random-9-s1-T48,grid-4x4-T36"
CHUNK = 8  # slots per kernel call when there is a deadline to check between calls


# --------------------------------------------------------------------------- the compiled kernel


@njit(cache=False)
def _grow_f(a, need):
    if need <= a.shape[0]:
        return a
    out = np.empty(max(need, 2 * a.shape[0]), dtype=a.dtype)
    out[: a.shape[0]] = a
    return out


@njit(cache=False)
def _label_chunk(
    t_from,
    t_to,
    b,
    c,
    loc,
    n,
    last,
    departs,
    horizon,
    tc,
    w,
    tail,
    cover_dual,
    is_cover,
    move,
    step,
    home,
    depart_b,
    floor,
    prune,
    chain,
    ready,
    came,
    has_arc,
    arc_cost,
):
    """Slots t_from..t_to-1 of the labelling pass (Pricer._label); the same arithmetic in the same order."""
    # The labels made at each slot boundary, flat, with the count per slot.
    out_loc = np.empty(1024, dtype=np.int64)
    out_par = np.empty(1024, dtype=np.int64)
    out_cnt = np.zeros(t_to - t_from, dtype=np.int64)
    n_out = 0
    e_t = np.empty(256, dtype=np.int64)
    e_i = np.empty(256, dtype=np.int64)
    e_rc = np.empty(256, dtype=np.float64)
    e_loc = np.empty(256, dtype=np.int64)
    n_end = 0
    stopped = False
    t_done = t_from
    for t in range(t_from, t_to):
        m = b.shape[0]
        if chain and t > 0 and ready[t - 1] < ready[t]:
            ready[t] = ready[t - 1]
            came[t, 0] = -1
            came[t, 1] = -1
            came[t, 2] = t - 1
        if m:
            if chain:
                r = min(t + tc + 1, horizon + 1)
                kbest = -1
                for i in range(m):
                    if (b[i] - move[loc[i], 0]) >= floor and (kbest < 0 or c[i] < c[kbest]):
                        kbest = i  # the first least cost, as np.argmin
                if kbest >= 0 and c[kbest] < ready[r]:
                    ready[r] = c[kbest]
                    came[r, 0] = t
                    came[r, 1] = kbest
                    came[r, 2] = -1
            else:
                need = n_end + m
                e_t = _grow_f(e_t, need)
                e_i = _grow_f(e_i, need)
                e_rc = _grow_f(e_rc, need)
                e_loc = _grow_f(e_loc, need)
                for i in range(m):
                    if (b[i] - move[loc[i], 0]) >= floor:
                        e_t[n_end] = t
                        e_i[n_end] = i
                        v = c[i] + w[t] + tail[t]
                        if has_arc:
                            v = v + arc_cost[t, loc[i], 0]
                        e_rc[n_end] = v
                        e_loc[n_end] = loc[i]
                        n_end += 1
        t_done = t + 1
        if t == last or (t >= departs and m == 0):
            stopped = True
            break
        # Candidates at the start of slot t + 1: departures, then every label's cover or move.
        n_dep = n if t < departs else 0
        total = n_dep + m * n
        cb = np.empty(total)
        cc = np.empty(total)
        ck = np.empty(total, dtype=np.int64)
        cp = np.empty(total, dtype=np.int64)
        q = 0
        if n_dep:
            start = ready[t] if chain else w[t]
            for j in range(n):
                cb[q] = depart_b[j]
                cc[q] = start + arc_cost[t, 0, j + 1] if has_arc else start
                ck[q] = j + 1
                cp[q] = -1
                q += 1
        cov = is_cover[t]
        for i in range(m):
            li = loc[i]
            base = c[i] + w[t]
            for j in range(n):
                nb = b[i] - step[li, j]
                nc = base
                if has_arc:
                    nc = nc + arc_cost[t, li, j + 1]
                if li == j + 1:
                    if cov:
                        nc = nc - cover_dual[li, t]
                    else:
                        nb = -np.inf
                cb[q] = nb
                cc[q] = nc
                ck[q] = j + 1
                cp[q] = i
                q += 1
        # Filter, then bucket by destination in candidate order (lexsort is stable).
        cnt = np.zeros(n + 2, dtype=np.int64)
        keep = np.zeros(total, dtype=np.bool_)
        for q in range(total):
            if cb[q] >= floor and cb[q] - home[ck[q]] >= prune:
                keep[q] = True
                cnt[ck[q] + 1] += 1
        for k in range(1, n + 2):
            cnt[k] += cnt[k - 1]
        kept = cnt[n + 1]
        pos = cnt.copy()
        order = np.empty(kept, dtype=np.int64)
        for q in range(total):
            if keep[q]:
                order[pos[ck[q]]] = q
                pos[ck[q]] += 1
        nbv = np.empty(kept)
        ncv = np.empty(kept)
        nlv = np.empty(kept, dtype=np.int64)
        npv = np.empty(kept, dtype=np.int64)
        g = 0
        for k in range(1, n + 1):
            lo, hi = cnt[k], cnt[k + 1]
            if lo == hi:
                continue
            idx = order[lo:hi]
            # lexsort((c, -b)) within the bucket: stable by c, then stable by -b.
            s1 = idx[np.argsort(cc[idx], kind="mergesort")]
            s2 = s1[np.argsort(-cb[s1], kind="mergesort")]
            # Pareto filter: keep a label only if it is cheaper than every label with at least its battery.
            best = np.inf
            first = True
            for q in s2:
                if first or cc[q] < best:
                    nbv[g] = cb[q]
                    ncv[g] = cc[q]
                    nlv[g] = k
                    npv[g] = cp[q]
                    g += 1
                    best = cc[q]
                first = False
        b = nbv[:g]
        c = ncv[:g]
        loc = nlv[:g]
        out_loc = _grow_f(out_loc, n_out + g)
        out_par = _grow_f(out_par, n_out + g)
        out_loc[n_out : n_out + g] = loc
        out_par[n_out : n_out + g] = npv[:g]
        out_cnt[t - t_from] = g
        n_out += g
    n_slots = t_done - t_from - (1 if stopped else 0)
    return (
        t_done,
        stopped,
        b,
        c,
        loc,
        out_loc[:n_out],
        out_par[:n_out],
        out_cnt[:n_slots],
        e_t[:n_end],
        e_i[:n_end],
        e_rc[:n_end],
        e_loc[:n_end],
    )


class NumbaPricer(Pricer):
    """``Pricer`` with the labelling pass compiled (``_label_chunk``); everything else inherited."""

    def _label(self, cover_dual, busy_w, deadline, ready, came, ends=None, arc_cost=None):
        n, horizon, last = self.n, self.horizon, self.last
        w = np.asarray(busy_w, dtype=float)
        cover_dual = np.asarray(cover_dual, dtype=float)
        if self.period is not None:
            ext = np.arange(last + self.tc + 2) % self.period
            w = w[ext]
            cover_dual = cover_dual[:, ext]
        # C-contiguous: numba compiles one specialisation per array layout.
        w, cover_dual = np.ascontiguousarray(w), np.ascontiguousarray(cover_dual)
        csum = np.concatenate([[0.0], np.cumsum(w)])
        cap = horizon if self.period is None else last + self.tc
        tail = np.array([csum[min(t + self.tc, cap) + 1] - csum[t + 1] for t in range(last + 1)])
        departs = horizon if self.period is None else self.period
        is_cover = np.zeros(last + 1, dtype=np.bool_)
        if self.period is None:
            is_cover[1:horizon] = True
        else:
            is_cover[:] = True
        chain = ready is not None
        ready_a = ready if chain else np.zeros(1)
        came_a = np.full((horizon + 2, 3), -1, dtype=np.int64)
        if chain:
            for t, x in enumerate(came):
                came_a[t] = x
        has_arc = arc_cost is not None
        arc = np.ascontiguousarray(arc_cost, dtype=float) if has_arc else np.zeros((1, 1, 1))
        b = np.empty(0)
        c = np.empty(0)
        loc = np.empty(0, dtype=np.int64)
        store_loc = [loc]
        store_par = [loc]
        labels = 0
        t = 0
        step = last + 1 if math.isinf(deadline) else CHUNK
        while t <= last:
            if time.perf_counter() > deadline:
                raise OutOfTimeInPricing
            res = _label_chunk(
                t,
                min(t + step, last + 1),
                b,
                c,
                loc,
                n,
                last,
                departs,
                horizon,
                self.tc,
                w,
                tail,
                cover_dual,
                is_cover,
                self.move,
                self.step,
                self.home,
                self.depart_b,
                self.floor,
                self.prune,
                chain,
                ready_a,
                came_a,
                has_arc,
                arc,
            )
            t, stopped, b, c, loc, o_loc, o_par, o_cnt, et, ei, erc, el = res
            cuts = np.cumsum(o_cnt)[:-1]
            store_loc.extend(np.split(o_loc, cuts) if len(o_cnt) else [])
            store_par.extend(np.split(o_par, cuts) if len(o_cnt) else [])
            labels += int(o_cnt.sum())
            if ends is not None and len(et):
                ends[0].append(et)
                ends[1].append(ei)
                ends[2].append(erc)
                ends[3].append(el)
            if stopped:
                break
        if chain:
            for k in range(horizon + 2):
                came[k] = tuple(int(x) for x in came_a[k])
            if ready[horizon] < ready[horizon + 1]:
                ready[horizon + 1], came[horizon + 1] = ready[horizon], (-1, -1, horizon)
        return (store_loc, store_par), labels


# --------------------------------------------------------------------------- rows, capture, timing


def rows(names: list[str]) -> list[tuple[str, SlottedInstance | PhysicalInstance]]:
    """(name, the instance the solve is given): paper-4x4 physical, as the CLI solves it."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from exact_scale import instances

    family = {i.name: i for i in instances(names=set(names))}
    out: list[tuple[str, SlottedInstance | PhysicalInstance]] = []
    for name in names:
        if name == "paper-4x4":
            out.append((name, read_instance(ROOT / "instances" / "paper-4x4.json")))
        elif name in family:
            out.append((name, family[name]))
        else:
            sys.exit(f"unknown row {name!r}")
    return out


def params(time_limit_s: float) -> MilpParams:
    return MilpParams(formulation="sortie", force=True, threads=1, time_limit_s=time_limit_s)


def capture(inst: SlottedInstance | PhysicalInstance, seconds: float, keep: int) -> list[tuple]:
    """The arguments of the ``Pricer.run`` calls of a sortie solve of ``seconds``, ``keep`` evenly spaced."""
    calls: list[tuple] = []
    original = Pricer.run

    def recording(self, cover_dual, busy_w, limit, deadline=math.inf, per_key=1, arc_cost=None):
        calls.append(
            (np.array(cover_dual), np.array(busy_w), limit, per_key, None if arc_cost is None else np.array(arc_cost))
        )
        return original(self, cover_dual, busy_w, limit, deadline, per_key, arc_cost)

    Pricer.run = recording  # type: ignore[method-assign]
    try:
        solve(inst, "milp", params(seconds))
    finally:
        Pricer.run = original  # type: ignore[method-assign]
    if len(calls) <= keep:
        return calls
    return [calls[i] for i in np.linspace(0, len(calls) - 1, keep).round().astype(int)]


def price_all(pricer: Pricer, calls: list[tuple]) -> tuple[float, list]:
    # A far but finite deadline, as in a solve with a time limit (the compiled kernel then runs in chunks).
    deadline = time.perf_counter() + 1e6
    t0 = time.perf_counter()
    out = [pricer.run(pi, w, limit, deadline, per_key, arc) for pi, w, limit, per_key, arc in calls]
    return time.perf_counter() - t0, out


def pricing_row(name: str, inst: SlottedInstance, calls: list[tuple], repeat: int) -> dict:
    ref, fast = Pricer(inst), NumbaPricer(inst)
    price_all(fast, calls[:1])  # any specialisation numba still compiles for these arrays, outside the timing
    t_np, t_nb = math.inf, math.inf
    for _ in range(repeat):  # alternating, so that a change in the machine's load hits both
        t, r_np = price_all(ref, calls)
        t_np = min(t_np, t)
        t, r_nb = price_all(fast, calls)
        t_nb = min(t_nb, t)
    for a, b in zip(r_np, r_nb):
        same = (math.isinf(a.min_rc) and math.isinf(b.min_rc)) or abs(a.min_rc - b.min_rc) <= 1e-9
        assert same and a.labels == b.labels, (
            f"{name}: the kernels disagree ({a.min_rc}, {a.labels}) ({b.min_rc}, {b.labels})"
        )
    return {
        "instance": name,
        "calls": len(calls),
        "labels/call": round(statistics.mean(r.labels for r in r_np)),
        "numpy ms/call": round(1e3 * t_np / len(calls), 2),
        "numba ms/call": round(1e3 * t_nb / len(calls), 2),
        "ratio": round(t_nb / t_np, 3),
        "flights": "same" if all(a.flights == b.flights for a, b in zip(r_np, r_nb)) else "differ",
    }


def end_to_end(inst: SlottedInstance | PhysicalInstance, kernel: type[Pricer], time_limit_s: float) -> dict:
    spent = [0.0]
    run, chain = Pricer.run, Pricer.chain

    def timed(f):
        def inner(*a, **k):
            t = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                spent[0] += time.perf_counter() - t

        return inner

    Pricer.run, Pricer.chain = timed(run), timed(chain)  # type: ignore[method-assign]
    sortie_mod.Pricer = branch_mod.Pricer = kernel  # type: ignore[misc]
    try:
        t0 = time.perf_counter()
        r = solve(inst, "milp", params(time_limit_s))
        seconds = time.perf_counter() - t0
    finally:
        Pricer.run, Pricer.chain = run, chain  # type: ignore[method-assign]
        sortie_mod.Pricer = branch_mod.Pricer = Pricer  # type: ignore[misc]
    assert r.schedule is None or r.verified, "a schedule the verifier rejects"
    return {
        "s": seconds,
        "pricing": spent[0] / seconds,
        "status": str(r.status),
        "uavs": r.uavs,
        "bound": r.bound,
        "nodes": getattr(r.stats, "nodes", None),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--names", default=DEFAULT)
    ap.add_argument("--captures", type=int, default=12)
    ap.add_argument("--capture-time", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-end-to-end", action="store_true")
    args = ap.parse_args(argv)
    insts = rows(args.names.split(","))

    # numba's compile time: the first call, on the smallest row.
    small = min((as_slotted(i) for _, i in insts), key=lambda i: i.subareas * i.horizon)
    t0 = time.perf_counter()
    fast = NumbaPricer(small)
    cols = small.horizon if small.mode == "periodic" else small.horizon + 1
    fast.run(np.zeros((small.subareas + 1, cols)), np.zeros(cols), 1, time.perf_counter() + 1e6)
    print(f"numba compile (first call): {time.perf_counter() - t0:.2f} s\n")

    table = []
    for name, inst in insts:
        calls = capture(inst, args.capture_time, args.captures)
        table.append(pricing_row(name, as_slotted(inst), calls, args.repeat))
        print(f"{name}: priced", file=sys.stderr, flush=True)
    df = pd.DataFrame(table)
    print("pricing the same captured duals (best of", args.repeat, "repeats):")
    print(df.to_markdown(index=False))
    print(f"median pricing ratio numba/numpy: {statistics.median(df['ratio']):.3f}\n")

    if not args.no_end_to_end:
        e2e = []
        for name, inst in insts:
            a, b = end_to_end(inst, Pricer, args.time_limit), end_to_end(inst, NumbaPricer, args.time_limit)
            e2e.append(
                {
                    "instance": name,
                    "numpy s": round(a["s"], 2),
                    "numpy pricing": f"{a['pricing']:.0%}",
                    "numpy": f"{a['status']} [{a['bound']}, {a['uavs']}] {a['nodes']} nodes",
                    "numba s": round(b["s"], 2),
                    "numba pricing": f"{b['pricing']:.0%}",
                    "numba": f"{b['status']} [{b['bound']}, {b['uavs']}] {b['nodes']} nodes",
                    "ratio": round(b["s"] / a["s"], 3),
                }
            )
            print(f"{name}: end to end", file=sys.stderr, flush=True)
        ef = pd.DataFrame(e2e)
        print(f"end to end, time limit {args.time_limit:g} s:")
        print(ef.to_markdown(index=False))
        print(f"median end-to-end ratio numba/numpy: {statistics.median(ef['ratio']):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
