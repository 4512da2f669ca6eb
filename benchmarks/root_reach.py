"""Does the root LP spread its UAVs thinner than one per (window, zone)? A test of cover cuts.

θ > 0 needs every (window, mission, zone) pair with demand served in some epoch of its window,
so by a sortie whose path reaches the zone then (a location with ``q(l, m, z) > 0``, with the
device of the mission). For an integer plan, with U any upper bound on θ (the root bound on J),

    θ ≤ U · Σ_{s reaches (i, m, z)} x_s            for every pair (i, m, z),

is therefore valid (the sum is ≥ 1 when θ > 0). It cuts the root LP's point only where the
pair's *reach weight* Σ_{s reaches} x_s is below θ / U. This script converges the root column
generation (the solve's settings: Wentges β = 0.5, ``lp_tol`` 1e-4, ``max_active`` 3000, the
flexible policy) and reports the distribution of the reach weights and how many cuts the point
violates. Usage::

    python benchmarks/root_reach.py sf-micro:2,3 sf-small:3,6,9 \\
        --out benchmarks/results/root_reach.csv
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from root_runs import append_row, fleet_cases, warm_up

import instances
from decomp.generation import ColumnGeneration
from decomp.master import MasterLP
from decomp.pricing.labeling import ALL_EQUIPMENT_SETS

#: The device a mission needs (coverage: the radio; monitoring: the camera).
DEVICE = ("radio", "camera")


def reach_weights(inst: instances.Instance, cg: ColumnGeneration) -> dict[tuple[int, int, int],
                                                                           float]:
    """Σ x_s over the pool's sorties that reach each (window, mission, zone) pair with demand,
    at the master's last solution (window ``i`` holds epochs ``i … i + H``)."""
    T, H = inst.n_epochs, inst.horizon
    serves = np.asarray(inst.quality) > 0
    weights = {(int(i), int(m), int(z)): 0.0
               for i, m, z in zip(*np.nonzero(np.asarray(inst.window_demand) > 0))}
    master = cg.master
    x = master.solution.x
    for j in np.nonzero(x > 1e-9)[0]:
        s = master.pool.column(int(j)).sortie
        missions = [m for m, dev in enumerate(DEVICE) if dev in s.equipment]
        hit: set[tuple[int, int, int]] = set()
        for step, loc in enumerate(s.path):
            h = s.start_epoch + 1 + step
            for m in missions:
                for z in np.nonzero(serves[loc, m])[0]:
                    hit.update((i, m, int(z)) for i in range(max(0, h - H), min(h, T - 1 - H) + 1))
        for pair in hit & weights.keys():
            weights[pair] += float(x[j])
    return weights


def run(inst: instances.Instance, n: int) -> dict[str, object]:
    """The root of ``n`` UAVs and its reach weights."""
    cg = ColumnGeneration(inst, MasterLP(inst, n), [list(ALL_EQUIPMENT_SETS)], beta=0.5,
                          lp_tol=1e-4, max_active=3000)
    t = time.perf_counter()
    while not cg.iterate().converged:
        pass
    root_s = time.perf_counter() - t
    sol = cg.master.solution
    bound = float(cg.upper_bound or 0.0)
    w = np.array(list(reach_weights(inst, cg).values()))
    return {"instance": inst.name, "uavs": n, "root_s": round(root_s, 2),
            "lp": round(sol.objective, 6), "theta": round(sol.theta, 6),
            "bound": round(bound, 6), "pairs": len(w),
            "reach_min": round(float(w.min()), 4), "reach_median": round(float(np.median(w)), 4),
            "pairs_below_1": int(np.sum(w < 1 - 1e-9)),
            "cuts_violated": int(np.sum(bound * w < sol.theta - 1e-9))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", nargs="+", help="INSTANCE:N1,N2,... (e.g. sf-small:3,6,9)")
    ap.add_argument("--out", type=Path)
    a = ap.parse_args(argv)
    try:
        cases = [(instances.load(name), n) for name, n in fleet_cases(a.cases)]
    except (ValueError, instances.InputError) as exc:
        print(f"root_reach: {exc}", file=sys.stderr)
        return 2
    warm_up()
    for inst, n in cases:
        row = run(inst, n)
        print(", ".join(f"{k} {v}" for k, v in row.items()), flush=True)
        if a.out is not None:
            append_row(a.out, row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
