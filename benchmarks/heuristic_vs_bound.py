"""The insertion heuristic beside the column generation bound (issue 5's benchmark).

For each instance and fleet size: the column generation LP bound under the heuristic's ``full``
policy (:func:`decomp.lp_bound.lp_bound`, heuristic pricing, a time limit; the Lagrangian bound
is valid at any iteration), then each setting of the heuristic, alone (:func:`heuristic`) and
along the fleet sweep (:func:`heuristic_fleets`, J non-decreasing). Every plan goes through the
checker (inside :func:`heuristic`); one CSV row per (instance, fleet, setting) is appended as it
finishes. Usage::

    python benchmarks/heuristic_vs_bound.py --case sf-small:3,6,9,12,15 \\
        --case sf-large:5,10,15 --bound-time 120 --out benchmarks/results/heuristic.csv

``--bounds OLD.csv`` takes the bounds from an earlier run instead of recomputing them.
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
from decomp.lp_bound import lp_bound
from formulations.heuristic import heuristic, heuristic_fleets
from formulations.insertion import SETTINGS
from formulations.route_graph import RouteGraph

FIELDS = ["instance", "hash", "uavs", "setting", "status", "J", "J_sweep", "theta", "bound",
          "bound_status", "gap", "gap_sweep", "heuristic_s", "repair_s", "bound_s",
          "delivery_uavs", "sorties", "machine"]


def _gap(j: float | None, b: float | None) -> float | str:
    if j is None or b is None:
        return ""
    return max(0.0, b - j) / max(abs(b), 1e-7)


def _known_bounds(path: str | None) -> dict[tuple[str, str, int], tuple[float, str, float]]:
    """Bounds of an earlier run of this script (same instance hash and fleet)."""
    out: dict[tuple[str, str, int], tuple[float, str, float]] = {}
    if path:
        with open(path, newline="") as fh:
            for row in csv.DictReader(fh):
                if row["bound"]:
                    out[(row["instance"], row["hash"], int(row["uavs"]))] = (
                        float(row["bound"]), row["bound_status"], float(row["bound_s"]))
    return out


def run_case(name: str, fleets: list[int], bound_time: float, writer: csv.DictWriter,
             fh: Any, known: dict[tuple[str, str, int], tuple[float, str, float]]) -> None:
    inst = instances.load(name)
    bounds: dict[int, tuple[float | None, str, float]] = {}   # None: no exact round in time
    for n in fleets:
        if (name, inst.content_hash, n) in known:
            bounds[n] = known[(name, inst.content_hash, n)]
            continue
        t0 = time.perf_counter()
        lb = lp_bound(inst, n, policy="full", time_limit=bound_time, heuristic_labels=8)
        bounds[n] = (lb.upper_bound, lb.status, time.perf_counter() - t0)
        print(f"{name} {n} UAVs: bound {lb.upper_bound} ({lb.status})", file=sys.stderr)
    graph = RouteGraph(inst)
    for setting in SETTINGS:
        sweep = heuristic_fleets(inst, fleets, setting=setting, graph=graph)
        for n, sw in zip(fleets, sweep):
            r = heuristic(inst, n, setting=setting, graph=graph)
            b, bst, bs = bounds[n]
            writer.writerow({
                "instance": name, "hash": inst.content_hash, "uavs": n, "setting": setting,
                "status": r.status, "J": r.objective, "J_sweep": sw.objective,
                "theta": None if r.report is None else r.report.theta, "bound": b,
                "bound_status": bst, "gap": _gap(r.objective, b),
                "gap_sweep": _gap(sw.objective, b), "heuristic_s": round(r.heuristic_s, 3),
                "repair_s": round(r.repair_s, 3), "bound_s": round(bs, 1),
                "delivery_uavs": r.delivery_uavs,
                "sorties": sum(len(s) for s in r.schedules), "machine": platform.node()})
            fh.flush()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", action="append", required=True,
                   help="INSTANCE:N1,N2,... ascending (repeatable)")
    p.add_argument("--bound-time", type=float, default=120.0,
                   help="seconds of column generation per bound")
    p.add_argument("--out", required=True, help="CSV to append to")
    p.add_argument("--bounds", help="reuse the bounds of an earlier run's CSV (same instance "
                   "hash and fleet) instead of recomputing them")
    a = p.parse_args(argv)
    known = _known_bounds(a.bounds)
    out = Path(a.out)
    new = not out.exists()
    with out.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        if new:
            w.writeheader()
        for case in a.case:
            name, _, ns = case.partition(":")
            run_case(name, [int(x) for x in ns.split(",")], a.bound_time, w, fh, known)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
