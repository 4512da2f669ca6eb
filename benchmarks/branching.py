"""Column generation with and without the branch-and-price tree, side by side at one time limit.

Each case is solved twice in one run on the same machine, at the same time limit: with the tree
(the default phases) and without it (price-and-branch: the tree's share goes to fix-and-reprice).
The table gives J, the bound, the gap, the tree's nodes and the wall time. Usage::

    python benchmarks/branching.py --case sf-micro:2,3 --case sf-small:6 --time-limit 30 \\
        --out benchmarks/results/branching.csv

With pytest-benchmark: ``pytest benchmarks/branching.py -m benchmark --benchmark-enable``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
import time
from pathlib import Path

import pytest

import instances
from decomp import solve
from decomp.solve import SolveParams
from formulations.check import check

#: The compact optimum of sf-micro with 2 UAVs (tests/formulations/optima.py).
SF_MICRO_2 = 0.3467952576843096


def run(name: str, n: int, branching: bool, time_limit: float | None,
        policy: str = "flexible", node_limit: int | None = None) -> dict[str, object]:
    inst = instances.load(name)
    params = dataclasses.replace(SolveParams(), branching=branching, bp_node_limit=node_limit)
    t0 = time.perf_counter()
    r = solve(inst, n, policy=policy, time_limit=time_limit, params=params)
    wall = time.perf_counter() - t0
    if r.plan is not None:      # every plan reported is the checker's
        rep = check(inst, r.plan)
        assert rep.feasible and abs(rep.objective - (r.objective or 0.0)) <= 1e-9
    root = min((it.upper_bound for it in r.iterations
                if it.phase in ("root", "dive") and it.upper_bound is not None), default=None)
    return {"instance": name, "uavs": n, "policy": policy, "branching": branching,
            "time_limit_s": time_limit, "status": r.status, "objective": r.objective,
            "bound": r.bound, "root_bound": root, "gap": r.gap, "source": r.source,
            "bp_nodes": r.counts.get("bp_nodes", 0), "bp_open": r.counts.get("bp_open", 0),
            "bp_unresolved": r.counts.get("bp_unresolved", 0), "wall_s": round(wall, 1)}


@pytest.mark.benchmark
def test_sf_micro_tree(benchmark: object) -> None:
    res = benchmark.pedantic(run, args=("sf-micro", 2, True, None, "flexible", 20),  # type: ignore[attr-defined]
                             rounds=1)
    assert res["bound"] is not None and res["root_bound"] is not None
    assert SF_MICRO_2 - 1e-6 <= float(res["bound"]) <= float(res["root_bound"]) + 1e-12


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", action="append", required=True, help="INSTANCE:N1,N2,...")
    p.add_argument("--time-limit", type=float, default=30.0, help="per solve (s)")
    p.add_argument("--policy", default="flexible")
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    rows = []
    for case in a.case:
        name, ns = case.split(":")
        for n in (int(v) for v in ns.split(",")):
            for branching in (True, False):
                row = run(name, n, branching, a.time_limit, a.policy)
                rows.append(row)
                print(row, file=sys.stderr, flush=True)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
