"""Root column generation with and without stabilisation and heuristic pricing, side by side.

For each instance and fleet size, the master LP is solved to convergence (:func:`decomp.lp_bound`)
with every combination of Wentges smoothing ``β`` and heuristic pricing, in one run on the same
machine; the table gives iterations, exact pricing rounds, wall time and the LP bound (which must
agree across settings). Usage::

    python benchmarks/stabilisation.py --case sf-micro:2,3 --case sf-small:3,6 \\
        --out benchmarks/results/stabilisation.csv

With pytest-benchmark: ``pytest benchmarks/stabilisation.py -m benchmark --benchmark-enable``.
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

SETTINGS = [(0.0, None), (0.0, 8), (0.5, 8), (0.8, 8), (0.5, None)]


def run(name: str, n: int, beta: float, labels: int | None,
        time_limit: float | None = None) -> dict[str, object]:
    inst = instances.load(name)
    t0 = time.perf_counter()
    r = lp_bound(inst, n, beta=beta, heuristic_labels=labels, pricer=price_fast,
                 time_limit=time_limit, max_iterations=5000)
    wall = time.perf_counter() - t0
    exact = sum(1 for it in r.iterations if it.pricing.startswith("exact"))
    return {"instance": name, "uavs": n, "beta": beta, "heuristic_labels": labels or "exact",
            "status": r.status, "iterations": len(r.iterations), "exact_rounds": exact,
            "columns": r.master.n_columns if r.master else 0, "wall_s": round(wall, 2),
            "bound": r.upper_bound, "lp": r.lp_value}


@pytest.mark.benchmark
@pytest.mark.parametrize(("beta", "labels"), SETTINGS)
def test_sf_micro_root(benchmark: object, beta: float, labels: int | None) -> None:
    warm_up()
    res = benchmark.pedantic(run, args=("sf-micro", 3, beta, labels), rounds=3)  # type: ignore[attr-defined]
    assert res["status"] == "converged"
    assert res["bound"] == pytest.approx(0.59552342, abs=1e-6)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", action="append", required=True, help="INSTANCE:N1,N2,...")
    p.add_argument("--time-limit", type=float, default=600.0, help="per run (s)")
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    warm_up()
    for name, n in fleet_cases(a.case):
        for beta, labels in SETTINGS:
            row = run(name, n, beta, labels, a.time_limit)
            print(row, flush=True)
            append_row(Path(a.out), row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
