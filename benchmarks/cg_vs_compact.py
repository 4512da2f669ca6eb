"""Column generation beside the compact MILP (SCIP), on the same machine in one run.

The protocol of issue 4 (docs/benchmarks.md): for each instance, fleet size and policy, run
:func:`decomp.solve` with a time limit, then the compact MILP at the same time and at ``F×`` that
time (``--compact-factors``, capped by ``--compact-cap``). Every plan goes through the checker;
each row is appended to ``--out`` (CSV) as soon as it is done, so an interrupted run keeps what
it finished. Usage::

    python benchmarks/cg_vs_compact.py --case sf-micro:2,3 --policies flexible,full \\
        --compact-factors 1,10 --out benchmarks/results/cg_vs_compact.csv

``--cg-time 0`` runs column generation without a time limit (to convergence, then the integer
master with its default limit).
"""

from __future__ import annotations

import argparse
import csv
import platform
import sys
import time
from pathlib import Path
from typing import Any

import instances
from decomp.pricing.fast import warm_up
from decomp.solve import solve
from formulations.check import check
from formulations.compact import solve_compact

FIELDS = ["instance", "hash", "uavs", "policy", "method", "time_limit_s", "status", "J", "bound",
          "gap", "root_lp", "wall_s", "columns", "iterations", "source", "machine"]


def _row(**kw: Any) -> dict[str, Any]:
    return {k: kw.get(k, "") for k in FIELDS}


def run_case(name: str, n: int, policy: str, cg_time: float | None, factors: list[float],
             cap: float, writer: csv.DictWriter, fh: Any) -> list[dict[str, Any]]:
    inst = instances.load(name)
    rows = []
    t0 = time.perf_counter()
    r = solve(inst, n, policy=policy, time_limit=cg_time)
    wall = time.perf_counter() - t0
    rows.append(_row(instance=name, hash=inst.content_hash, uavs=n, policy=policy, method="cg",
                     time_limit_s=cg_time or "", status=r.status, J=r.objective, bound=r.bound,
                     gap=r.gap, root_lp=r.lp_value, wall_s=round(wall, 2),
                     columns=r.counts.get("columns"), iterations=len(r.iterations),
                     source=r.source, machine=platform.node()))
    writer.writerow(rows[-1])
    fh.flush()
    for f in factors:
        tl = min(cap, f * wall)
        t0 = time.perf_counter()
        c = solve_compact(inst, n, policy=policy, time_limit=tl)
        cw = time.perf_counter() - t0
        J = None
        if c.plan is not None:
            rep = check(inst, c.plan)
            J = rep.objective if rep.feasible else None
        rows.append(_row(instance=name, hash=inst.content_hash, uavs=n, policy=policy,
                         method=f"compact@{f:g}x", time_limit_s=round(tl, 1), status=c.status,
                         J=J, bound=c.bound, gap=c.gap, wall_s=round(cw, 2),
                         machine=platform.node()))
        writer.writerow(rows[-1])
        fh.flush()
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", action="append", required=True,
                   help="INSTANCE:N1,N2,... (repeatable)")
    p.add_argument("--policies", default="flexible", help="comma-separated")
    p.add_argument("--cg-time", type=float, default=0.0, help="seconds (0: to convergence)")
    p.add_argument("--compact-factors", default="1,10",
                   help="compact time limits as multiples of the CG wall time")
    p.add_argument("--compact-cap", type=float, default=600.0, help="longest compact run (s)")
    p.add_argument("--out", required=True, help="CSV to append to")
    a = p.parse_args(argv)
    factors = [float(x) for x in a.compact_factors.split(",") if x.strip()]
    # the one-off compile of the pricing kernels (about 15 s after an installation or in a
    # new checkout) is not part of any solve's wall time: the first row would carry it
    warm_up()
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    new = not out.exists()
    with out.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        if new:
            w.writeheader()
        for case in a.case:
            name, _, fleets = case.partition(":")
            for n in (int(x) for x in fleets.split(",")):
                for policy in a.policies.split(","):
                    for row in run_case(name, n, policy, a.cg_time or None, factors,
                                        a.compact_cap, w, fh):
                        print(" ".join(f"{k}={row[k]}" for k in
                                       ("instance", "uavs", "policy", "method", "status", "J",
                                        "bound", "gap", "wall_s")), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
