"""The cost of the column generation itself: the root and fix-and-reprice's re-pricings.

For each ``--threads`` value in turn (repeated ``--repeat`` times, alternating, so that the
machine's noise falls on all of them alike): the root column generation to convergence with the
solve's settings (Wentges β = 0.5, ``lp_tol`` 1e-4, ``max_active`` 3000, the flexible policy),
then one fix-and-reprice re-pricing request (:func:`decomp.lns._request`, at most 50
iterations) per UAV in ``--free`` from the start plan ``--plan``. The pricing runs on that many
threads (:func:`decomp.pricing.fast.price_fast` ``threads``; ``auto``: its default); the
iterations and the bound must not depend on it, and the script stops with an error if they
do. Usage::

    python benchmarks/reprice_cost.py --instance sf-large --uavs 5 --plan start.plan.json \\
        --threads auto,1,2 --repeat 2 --out benchmarks/results/reprice_cost.csv
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from pathlib import Path

from root_runs import append_row, warm_up

import instances
from decomp.generation import ColumnGeneration
from decomp.lns import _request
from decomp.master import MasterLP
from decomp.pricing.fast import price_fast
from decomp.pricing.labeling import ALL_EQUIPMENT_SETS
from formulations.check import check
from formulations.plan import Plan, PlanError, load_plan


def run(inst: instances.Instance, n: int, start: Plan, threads: int | None,
        free: list[int]) -> dict[str, object]:
    """One root and one request per freed UAV on ``threads`` pricing threads."""
    cg = ColumnGeneration(inst, MasterLP(inst, n), [list(ALL_EQUIPMENT_SETS)], beta=0.5,
                          lp_tol=1e-4, max_active=3000,
                          pricer=functools.partial(price_fast, threads=threads))
    t = time.perf_counter()
    iterations = 1
    while not cg.iterate().converged:
        iterations += 1
    row: dict[str, object] = {"instance": inst.name, "uavs": n,
                              "threads": "auto" if threads is None else threads,
                              "root_iterations": iterations,
                              "root_bound": round(float(cg.upper_bound or 0.0), 9),
                              "root_s": round(time.perf_counter() - t, 2)}
    for d in free:
        t = time.perf_counter()
        _request(cg, start, (d,), 50, lambda: False)
        row[f"request_uav{d}_s"] = round(time.perf_counter() - t, 2)
    row["columns"] = cg.master.n_columns
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--instance", required=True)
    ap.add_argument("--uavs", type=int, required=True)
    ap.add_argument("--plan", required=True, help="the start plan of the re-pricings")
    ap.add_argument("--threads", default="auto,1,2",
                    help="comma-separated thread counts (auto: price_fast's default)")
    ap.add_argument("--free", default="0,1", help="the UAVs freed, one request each")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--out", type=Path)
    a = ap.parse_args(argv)
    try:
        threads = [None if x == "auto" else int(x) for x in a.threads.split(",")]
        free = [int(x) for x in a.free.split(",") if x]
        counts = [t for t in threads if t is not None]
        if min(counts, default=1) < 1 or (free and min(free) < 0) or a.repeat < 1:
            raise ValueError("threads must be >= 1, UAVs >= 0, repeat >= 1")
        if free and max(free) >= a.uavs:
            raise ValueError(f"--free names UAV {max(free)}, but there are {a.uavs} UAVs")
        inst = instances.load(a.instance)
        start = load_plan(a.plan, inst)
        if start.n_uavs != a.uavs:
            raise ValueError(f"--plan has {start.n_uavs} UAVs, not {a.uavs}")
        check(inst, start)                  # a plan of this instance, or a clear error
    except (ValueError, instances.InputError, PlanError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    warm_up()
    seen: tuple[object, object] | None = None
    for _ in range(a.repeat):
        for th in threads:
            row = run(inst, a.uavs, start, th, free)
            print(row, flush=True)
            got = (row["root_iterations"], row["root_bound"])
            if seen is not None and got != seen:
                print(f"error: the root differs with {th} threads: {got} against {seen}",
                      file=sys.stderr)
                return 1
            seen = got
            if a.out is not None:
                append_row(a.out, row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
