"""The root column generation with and without purging the master LP, side by side.

For each instance and fleet size, the master LP is solved to convergence (:func:`decomp.lp_bound`,
Wentges β = 0.5 and 8 labels, the solve's defaults) keeping every column in the LP and keeping
about ``max_active`` of them (:meth:`decomp.master.MasterLP.purge`), in one run on the same
machine. The LP bound must agree across settings; the table gives iterations, columns in the pool
and in the LP at the end, wall time and the process's CPU time (less sensitive to other work on
the machine: HiGHS' simplex and the pricing kernels run on one thread). Usage::

    python benchmarks/purge.py --case sf-small:6 --case sf-large:10,15 \\
        --out benchmarks/results/purge.csv

With pytest-benchmark: ``pytest benchmarks/purge.py -m benchmark --benchmark-enable``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import pytest
from root_runs import append_row, fleet_cases, warm_up

import instances
from decomp.lp_bound import lp_bound
from decomp.pricing.fast import price_fast

KEEP: list[int | None] = [None, 3000, 1500]


def run(name: str, n: int, keep: int | None, time_limit: float | None = None,
        ) -> dict[str, object]:
    inst = instances.load(name)
    t0, c0 = time.perf_counter(), time.process_time()
    r = lp_bound(inst, n, beta=0.5, heuristic_labels=8, pricer=price_fast,
                 time_limit=time_limit, max_iterations=5000, max_active=keep)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    m = r.master
    return {"instance": name, "uavs": n, "max_active": keep or "all", "status": r.status,
            "iterations": len(r.iterations), "columns": m.n_columns if m else 0,
            "in_lp": m.n_active if m else 0, "wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
            "bound": r.upper_bound, "lp": r.lp_value}


@pytest.mark.benchmark
@pytest.mark.parametrize("keep", [None, 300])
def test_sf_micro_root(benchmark: object, keep: int | None) -> None:
    warm_up()
    res = benchmark.pedantic(run, args=("sf-micro", 3, keep), rounds=3)  # type: ignore[attr-defined]
    assert res["status"] == "converged"
    assert res["bound"] == pytest.approx(0.59552342, abs=1e-6)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", action="append", required=True, help="INSTANCE:N1,N2,...")
    p.add_argument("--keep", default="all,3000,1500",
                   help="comma-separated max_active values ('all': no purging)")
    p.add_argument("--time-limit", type=float, default=900.0, help="per run (s)")
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    keeps = [None if k == "all" else int(k) for k in a.keep.split(",")]
    warm_up()
    for name, n in fleet_cases(a.case):
        for keep in keeps:
            row = run(name, n, keep, a.time_limit)
            print(row, flush=True)
            append_row(Path(a.out), row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
