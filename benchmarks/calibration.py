"""Calibration table of the bundled scenario: the constructive plan's θ and φ by fleet size.

Run ``python benchmarks/calibration.py`` (about 15 s); docs/scenario.md shows its output. Every
plan goes through the checker; a fleet too small to serve every delivery is marked infeasible.
"""

from __future__ import annotations

import sys
import time

import instances
from formulations.check import check
from formulations.greedy import greedy_plan


def table(name: str, fleets: range) -> list[str]:
    inst = instances.load(name)
    rows = [f"**{name}** (default fleet {inst.default_uavs})", "",
            "| UAVs | feasible | θ | σ̄ coverage | σ̄ monitoring | φ coverage | φ monitoring "
            "| J | s |", "|---|---|---|---|---|---|---|---|---|"]
    for n in fleets:
        t0 = time.perf_counter()
        plan = greedy_plan(inst, n)
        wall = time.perf_counter() - t0
        r = check(inst, plan)
        feas = "yes" if r.feasible else (
            f"no ({r.deliveries_total - r.deliveries_served} deliveries unserved)"
            if r.kinds == {"7"} else "no")
        sb, phi = r.sigma_bar, r.phi
        rows.append(f"| {n} | {feas} | {r.theta:.3f} | {sb['coverage']:.3f} | "
                    f"{sb['monitoring']:.3f} | {phi['coverage']:.3f} | {phi['monitoring']:.3f} | "
                    f"{r.objective:.4f} | {wall:.2f} |")
    return rows + [""]


def main() -> None:
    out: list[str] = []
    out += table("sf-micro", range(2, 5))
    out += table("sf-small", range(3, 16))
    out += table("sf-large", range(3, 16))
    sys.stdout.write("\n".join(out))


if __name__ == "__main__":
    main()
