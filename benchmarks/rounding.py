"""The integer master with and without LP rounding, side by side, on the same root pool.

For each instance and fleet size the root master LP is solved to convergence
(:func:`decomp.lp_bound`, the solve's β = 0.5 and 8 labels); the candidates are the paths
positive in its final LP and the hint is the best of the insertion heuristic's three plans (as
:func:`decomp.solve` starts, without the dive). Then :func:`formulations.repair.repair` selects
under the optimistic relay and completes exactly, once per time limit and rounding share (off;
1: the rounding alone; 0.5: half of SCIP's time on the rounding, then the whole model;
:mod:`formulations.rounding`). Every plan is checked; the table gives its J, the wall and
CPU time, and the rounding's LP seconds and free/fixed ``x``. Usage::

    python benchmarks/rounding.py --case sf-small:6,9 --limits 30,60 \\
        --out benchmarks/results/rounding.csv

With pytest-benchmark: ``pytest benchmarks/rounding.py -m benchmark --benchmark-enable``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import pytest
from root_runs import append_row, fleet_cases, warm_up

import instances
from decomp.lp_bound import lp_bound
from decomp.pricing.fast import price_fast
from formulations.check import check
from formulations.heuristic import heuristic
from formulations.insertion import SETTINGS
from formulations.plan import Sortie
from formulations.repair import path_key, repair
from formulations.route_graph import RouteGraph


def root_pool(inst: instances.Instance, n: int) -> tuple[list[Sortie], list[Sortie], float]:
    """The paths positive in the converged root LP, the best heuristic plan's sorties and its J."""
    r = lp_bound(inst, n, beta=0.5, heuristic_labels=8, pricer=price_fast, max_iterations=5000)
    assert r.master is not None and r.status == "converged", r.status
    m = r.master
    cand: dict[tuple[object, ...], Sortie] = {}
    for j, v in enumerate(m.solution.x):
        if v > 1e-9:
            s = m.pool.sorties[j]
            cand.setdefault(path_key(s), s)
    graph = RouteGraph(inst)
    best, best_j = None, -1.0
    for setting in SETTINGS:
        h = heuristic(inst, n, setting=setting, graph=graph)
        if h.plan is None:
            continue
        rep = check(inst, dataclasses.replace(h.plan, policy="flexible"))
        if rep.feasible and rep.objective > best_j:
            best, best_j = h.plan, rep.objective
    hint = [] if best is None else [s for u in best.uavs for s in u.sorties if s.path]
    return list(cand.values()), hint, best_j


def run(inst: instances.Instance, n: int, cands: list[Sortie], hint: list[Sortie],
        limit: float, rounding: float | None) -> dict[str, object]:
    t0, c0 = time.perf_counter(), time.process_time()
    r = repair(inst, n, cands, hint=hint, time_limit=limit, relay="optimistic",
               rounding=rounding, method="cg")
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    j = None
    if r.plan is not None:
        rep = check(inst, r.plan)
        assert rep.feasible, rep.summary()
        assert r.objective is not None and abs(rep.objective - r.objective) <= 1e-6
        j = rep.objective
    return {"instance": inst.name, "uavs": n, "limit_s": limit,
            "rounding": "off" if rounding is None else rounding,
            "paths": len(cands), "status": r.status, "J": j, "wall_s": round(wall, 2),
            "cpu_s": round(cpu, 2), "lp_s": r.meta.get("rounding_s"),
            "fixed": r.meta.get("rounding_fixed"), "free": r.meta.get("rounding_free"),
            "rounding_solved": r.meta.get("rounding_solved"),
            "widened": r.meta.get("rounding_widened")}


@pytest.mark.benchmark
@pytest.mark.parametrize("rounding", [None, 0.5])
def test_sf_micro_integer_master(benchmark: object, rounding: float | None) -> None:
    warm_up()
    inst = instances.load("sf-micro")
    cands, hint, _ = root_pool(inst, 3)
    res = benchmark.pedantic(run, args=(inst, 3, cands, hint, 30.0, rounding),  # type: ignore[attr-defined]
                             rounds=2)
    assert res["J"] is not None and res["J"] <= 0.5662 + 1e-4


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", action="append", required=True, help="INSTANCE:N1,N2,...")
    p.add_argument("--limits", default="30,60", help="comma-separated time limits (s)")
    p.add_argument("--shares", default="off,1,0.5",
                   help="comma-separated rounding shares ('off': no rounding)")
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    shares = [None if x == "off" else float(x) for x in a.shares.split(",")]
    warm_up()
    for name, n in fleet_cases(a.case):
        inst = instances.load(name)
        cands, hint, hint_j = root_pool(inst, n)
        print(f"{name} {n}: {len(cands)} root paths, heuristic J {hint_j:.6f}", flush=True)
        for limit in (float(x) for x in a.limits.split(",")):
            for rounding in shares:
                row = {**run(inst, n, cands, hint, limit, rounding), "heuristic_J": hint_j}
                print(row, flush=True)
                append_row(Path(a.out), row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
