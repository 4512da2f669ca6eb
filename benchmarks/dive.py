"""The dive with different batch thresholds, side by side, from the same converged root.

For each threshold the root column generation is run to convergence (so every dive starts from
the same LP, up to the solver's ties), then :func:`decomp.dive.dive` until integral paths or the
time limit. Usage::

    python benchmarks/dive.py sf-small 6 --thresholds None,0.8,0.5,0.3

With pytest-benchmark: ``pytest benchmarks/dive.py -m benchmark --benchmark-enable``.
"""

from __future__ import annotations

import argparse
import time

import pytest

import instances
from decomp.dive import dive
from decomp.generation import ColumnGeneration
from decomp.master import MasterLP
from decomp.pricing.labeling import ALL_EQUIPMENT_SETS


def run(name: str, n: int, threshold: float | None, limit: float = 600.0) -> dict[str, object]:
    inst = instances.load(name)
    t0 = time.perf_counter()
    cg = ColumnGeneration(inst, MasterLP(inst, n), [list(ALL_EQUIPMENT_SETS)], beta=0.5,
                          lp_tol=1e-4)
    while not cg.iterate().converged:
        pass
    t1 = time.perf_counter()
    res = dive(cg, deadline=lambda: time.perf_counter() - t1 > limit, max_steps=200,
               batch_threshold=threshold)
    return {"instance": name, "uavs": n, "threshold": threshold,
            "root_s": round(t1 - t0, 1), "dive_s": round(time.perf_counter() - t1, 1),
            "fixings": res.steps, "rounds": res.rounds, "integral": res.integral,
            "lp": res.lp_value, "hint_sorties": len(res.hint)}


@pytest.mark.benchmark
@pytest.mark.parametrize("threshold", [None, 0.3])
def test_sf_micro_dive(benchmark: object, threshold: float | None) -> None:
    res = benchmark.pedantic(run, args=("sf-micro", 2, threshold), rounds=1)  # type: ignore[attr-defined]
    assert res["integral"] or res["fixings"] > 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("instance")
    p.add_argument("uavs", type=int)
    p.add_argument("--thresholds", default="None,0.3")
    p.add_argument("--limit", type=float, default=600.0, help="dive seconds")
    a = p.parse_args(argv)
    for v in a.thresholds.split(","):
        print(run(a.instance, a.uavs, None if v == "None" else float(v), a.limit), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
