"""Fix-and-reprice variants from one start plan and one converged root, side by side.

A whole solve's J at 300 s depends on everything before fix-and-reprice (the integer masters,
the concurrent one's timing), and fix-and-reprice is chaotic: single solves cannot separate its
variants. Here every variant starts from the same checked plan (a file, e.g. a solve's result)
and from the same root: the master LP solved to convergence with the solve's settings (Wentges
β = 0.5, ``lp_tol`` 1e-4, ``max_active`` 3000, the flexible policy), then
:func:`decomp.lns.improve` for ``--time`` seconds with the solve's integer masters (10 s each,
the exact relay). Every plan it returns is checked. Usage::

    python benchmarks/lns_from_plan.py --instance sf-small --uavs 6 --plan start.plan.json \\
        --time 150 --variant base --variant lift=0.05 --variant near=50 \\
        --out benchmarks/results/lns_from_plan.csv

A variant is ``base`` or comma-separated ``lift=F``, ``near=N``, ``pairs=0|1``, ``rounds=N``,
``order=index|most_dependents|fewest_dependents`` (the order of the UAVs in a single pass:
``SolveParams.lns_order``), ``relay=0|1`` (the integer masters' relay candidates:
``SolveParams.lns_relay_columns``),
``repair=S`` (each integer master's seconds), ``gap=G`` (SCIP's ``limits/gap`` there),
``inner=N`` (the re-pricing's iterations), ``pipe=0|1`` (pipelined passes, the integer
masters in a child process: ``improve(ahead=…)``), ``zero=F`` (moves on the plateau at θ = 0
towards F times the root LP value, ``improve(zero_level=…)``, as ``decomp.solve`` does with
its bound; 0: none) and ``stall=F`` (re-pricing ends on a stall: ``improve(stall=…)``).
``milp_s`` is the time spent waiting for the integer masters, the rest of ``lns_s`` is
re-pricing. ``--trace FILE`` appends each rise of J (seconds into fix-and-reprice, J) to a CSV.
With pytest-benchmark: ``pytest benchmarks/lns_from_plan.py -m benchmark --benchmark-enable``.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from root_runs import append_row, warm_up

import instances
from decomp.generation import ColumnGeneration
from decomp.lns import ORDERS, improve
from decomp.master import MasterLP
from decomp.pricing.labeling import ALL_EQUIPMENT_SETS
from formulations.background import BackgroundRepair
from formulations.check import check
from formulations.greedy import greedy_plan
from formulations.plan import Plan, Sortie, load_plan
from formulations.repair import repair
from instances.errors import InputError

#: Per variant key: its type and default (the defaults of ``decomp.SolveParams``).
KEYS: dict[str, tuple[type, Any]] = {"lift": (float, None), "near": (int, 0),
                                     "pairs": (int, 1), "rounds": (int, 10), "relay": (int, 0),
                                     "repair": (float, 10.0), "gap": (float, 0.0),
                                     "inner": (int, 50), "pipe": (int, 0),
                                     "zero": (float, 0.1), "stall": (float, None),
                                     "order": (str, "index")}


def parse_variant(text: str) -> dict[str, Any]:
    """``base`` or ``key=value,...`` (:data:`KEYS`) as keyword values, defaults filled in."""
    out = {k: d for k, (_, d) in KEYS.items()}
    if text == "base":
        return out
    for item in text.split(","):
        key, sep, value = item.partition("=")
        if not sep or key not in KEYS:
            raise ValueError(f"variant item {item!r}: expected one of "
                             f"{', '.join(k + '=…' for k in KEYS)}")
        out[key] = KEYS[key][0](value)
    if out["order"] not in ORDERS:
        raise ValueError(f"variant item order={out['order']}: expected one of "
                         f"{', '.join(ORDERS)}")
    return out


def run(inst: instances.Instance, n: int, start: Plan, seconds: float,
        variant: str, trace: list[tuple[float, float]] | None = None) -> dict[str, object]:
    """One variant from ``start``: a fresh converged root, then fix-and-reprice; the start and
    each rise of the best J are appended to ``trace`` as (seconds of fix-and-reprice, J)."""
    kw = parse_variant(variant)
    j0 = check(inst, start).objective
    t0 = time.perf_counter()
    cg = ColumnGeneration(inst, MasterLP(inst, n), [list(ALL_EQUIPMENT_SETS)], beta=0.5,
                          lp_tol=1e-4, max_active=3000)
    while not cg.iterate().converged:
        pass
    t1 = time.perf_counter()
    end = t1 + seconds
    root_lp = cg.master.solution.objective
    milp_s = [0.0]             # seconds in the integer masters (the rest is re-pricing)

    def solve_paths(cands: list[Sortie], required: list[Sortie], req_cls: list[int],
                    hint: list[Sortie], hint_cls: list[int],
                    floor: tuple[float, float] | None = None) -> tuple[Plan | None, float | None]:
        t = time.perf_counter()
        r = repair(inst, n, cands, required=required, hint=required + hint,
                   time_limit=max(0.5, min(kw["repair"], end - time.perf_counter())),
                   gap=kw["gap"] or None, method="cg",
                   required_classes=req_cls, hint_classes=req_cls + hint_cls, floor=floor,
                   relay_columns=bool(kw["relay"]))
        milp_s[0] += time.perf_counter() - t
        if r.plan is None or r.objective is None:
            return None, None
        rep = check(inst, r.plan)
        ok = rep.feasible and abs(rep.objective - r.objective) <= 1e-6
        return (r.plan, rep.objective) if ok else (None, None)

    class Ahead:
        """The integer master in a child process (``improve(ahead=…)``)."""

        def __init__(self, cands: list[Sortie], required: list[Sortie], req_cls: list[int],
                     hint: list[Sortie], hint_cls: list[int]) -> None:
            self.bg = BackgroundRepair(
                inst, n, cands, required=required, hint=required + hint,
                time_limit=max(0.5, min(kw["repair"], end - time.perf_counter())),
                gap=kw["gap"] or None, method="cg", required_classes=req_cls,
                hint_classes=req_cls + hint_cls, relay_columns=bool(kw["relay"]))

        def result(self) -> tuple[Plan | None, float | None]:
            t = time.perf_counter()
            r = self.bg.result(None)
            milp_s[0] += time.perf_counter() - t
            if r is None or r.plan is None or r.objective is None:
                return None, None
            rep = check(inst, r.plan)
            ok = rep.feasible and abs(rep.objective - r.objective) <= 1e-6
            return (r.plan, rep.objective) if ok else (None, None)

        def cancel(self) -> None:
            self.bg.cancel()

    if trace is not None:
        trace.append((0.0, round(j0, 6)))

    def on_improve(plan_: Plan, j_: float) -> None:
        if trace is not None:
            trace.append((round(time.perf_counter() - t1, 1), round(j_, 6)))

    plan, j, info = improve(cg, start, j0, solve_paths,
                            deadline=lambda: time.perf_counter() >= end,
                            remaining=lambda: end - time.perf_counter(),
                            rounds=kw["rounds"], pairs=bool(kw["pairs"]), lift=kw["lift"],
                            near=kw["near"], max_inner=kw["inner"],
                            ahead=Ahead if kw["pipe"] else None,
                            zero_level=kw["zero"] * root_lp if kw["zero"] else None,
                            stall=kw["stall"], order=kw["order"], on_improve=on_improve)
    rep = check(inst, plan)
    assert rep.feasible and abs(rep.objective - j) <= 1e-9, rep.summary()
    return {"instance": inst.name, "uavs": n, "variant": variant, "start_J": round(j0, 6),
            "J": round(j, 6), "tried": info["tried"], "improved": info["improved"],
            "lifted": info.get("lifted", 0), "root_s": round(t1 - t0, 1),
            "lns_s": round(time.perf_counter() - t1, 1), "milp_s": round(milp_s[0], 1)}


@pytest.mark.benchmark
@pytest.mark.parametrize("variant", ["base", "relay=1", "lift=0.05", "near=20"])
def test_sf_micro_from_the_constructive_plan(benchmark: object, variant: str) -> None:
    inst = instances.load("sf-micro")
    start = greedy_plan(inst, 2)
    res = benchmark.pedantic(run, args=(inst, 2, start, 20.0, variant),  # type: ignore[attr-defined]
                             rounds=1)
    assert float(res["start_J"]) - 1e-9 <= float(res["J"]) <= 0.3467952576843096 + 1e-6


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--instance", required=True)
    p.add_argument("--uavs", type=int, required=True)
    p.add_argument("--plan", required=True, help="the start plan (a plan JSON file)")
    p.add_argument("--time", type=float, default=150.0, help="fix-and-reprice seconds per variant")
    p.add_argument("--variant", action="append", required=True,
                   help="base, or key=value,... with keys " + ", ".join(KEYS))
    p.add_argument("--out", required=True)
    p.add_argument("--trace", help="a CSV to append each rise of J to (variant, seconds, J)")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="the package's debug log (e.g. each move on a plateau) on stderr")
    a = p.parse_args(argv)
    if a.verbose:
        logger = logging.getLogger("uavdecomp")
        logger.setLevel(logging.DEBUG)
        logger.addHandler(logging.StreamHandler())
    try:
        variants = [(v, parse_variant(v)) for v in a.variant]
    except ValueError as e:
        p.error(str(e))
    try:
        inst = instances.load(a.instance)
        start = load_plan(a.plan, inst)
    except (InputError, OSError) as e:
        p.error(str(e))
    if not check(inst, start).feasible:
        p.error(f"--plan {a.plan}: the checker rejects it")
    warm_up()
    for v, _ in variants:
        trace: list[tuple[float, float]] = []
        row = run(inst, a.uavs, start, a.time, v, trace)
        print(row, flush=True)
        append_row(Path(a.out), row)
        if a.trace:
            for seconds, j in trace:
                append_row(Path(a.trace), {"instance": inst.name, "uavs": a.uavs,
                                           "variant": v, "seconds": seconds, "J": j})
    return 0


if __name__ == "__main__":
    sys.exit(main())
