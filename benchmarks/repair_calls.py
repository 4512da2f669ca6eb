"""Every in-process integer master of one solve, timed: which phase, limit, time, status.

The in-process integer master and fix-and-reprice's small integer masters are all calls of
:func:`formulations.repair.repair` from :mod:`decomp.solve`; this script wraps that function
for one solve and writes one CSV row per call (the concurrent integer master, in another
process, is not among them). The phase is ``fix-and-reprice`` for fix-and-reprice's calls
and ``integer-master`` for the others: the integer master's and, when the tree runs, its
nodes'. It shows where a phase's integer masters stop: at their time limit, or optimal over
their candidates well before it. Usage::

    python benchmarks/repair_calls.py --instance sf-large --uavs 15 --time 300 \\
        --out benchmarks/results/repair_calls_large15.csv

``--variant`` takes ``FIELD=VALUE,...`` of :class:`decomp.solve.SolveParams` as in
``solve_variants.py`` (default: the defaults).
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from root_runs import append_row
from solve_variants import check_result, parse_variant

import instances
from decomp.pricing.fast import warm_up
from decomp.solve import SolveParams

#: The module decomp.solve (the package's ``decomp.solve`` is the function), to wrap in.
SOLVE_MODULE = importlib.import_module("decomp.solve")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--instance", required=True)
    ap.add_argument("--uavs", type=int, required=True)
    ap.add_argument("--time", type=float, required=True, help="the solve's time limit (s)")
    ap.add_argument("--variant", default="base")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    try:
        params = SolveParams(**parse_variant(a.variant))
        if a.uavs < 1 or not a.time > 0:
            raise ValueError("--uavs must be >= 1 and --time > 0")
        inst = instances.load(a.instance)
    except (ValueError, TypeError, instances.InputError) as exc:
        print(f"repair_calls: {exc}", file=sys.stderr)
        return 2
    real = SOLVE_MODULE.repair
    calls: list[dict[str, Any]] = []
    t0 = time.perf_counter()

    def timed(*args: Any, **kw: Any) -> Any:
        t = time.perf_counter()
        r = real(*args, **kw)
        calls.append({
            # fix-and-reprice's integer masters are the ones given a floor (even None)
            "phase": "fix-and-reprice" if "floor" in kw else "integer-master",
            "start_s": round(t - t0, 2), "limit_s": kw.get("time_limit"),
            "wall_s": round(time.perf_counter() - t, 3), "status": r.status,
            "n_paths": r.n_paths, "J": r.objective,
            "paths_used": r.meta.get("paths_used"),
            "rounding_s": r.meta.get("rounding_s"),
            "selection_status": r.meta.get("selection_status"),
            "completion_s": r.meta.get("completion_s")})
        return r

    setattr(SOLVE_MODULE, "repair", timed)  # noqa: B010 - a module attribute mypy cannot see
    warm_up()
    try:
        res = SOLVE_MODULE.solve(inst, a.uavs, time_limit=a.time, params=params)
    finally:
        setattr(SOLVE_MODULE, "repair", real)  # noqa: B010
    check_result(inst, res, a.variant)
    for c in calls:
        append_row(a.out, {"instance": a.instance, "uavs": a.uavs, "time_limit_s": a.time,
                           "variant": a.variant, "solve_J": res.objective,
                           "solve_bound": res.bound, **c})
    lns = [c for c in calls if c["phase"] == "fix-and-reprice"]
    print(f"J {res.objective}, bound {res.bound}; {len(calls)} integer masters")
    if lns:
        print(f"fix-and-reprice: {len(lns)}, {sum(c['status'] == 'optimal' for c in lns)} "
              f"optimal, median {statistics.median(c['wall_s'] for c in lns):.2f} s, "
              f"{sum(c['wall_s'] for c in lns):.1f} s in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
