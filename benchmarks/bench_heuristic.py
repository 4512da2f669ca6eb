"""The heuristic's construction on sf-large with 15 UAVs (issue 5's target: under 2 s wall for
the heuristic part, the repair MILP reported separately).

Run ``python -m pytest benchmarks/bench_heuristic.py -m benchmark --benchmark-enable``. Each
round builds everything from the instance (route graph, insertion, packing, service tours) for
one setting; the numba Pareto kernel is compiled (or loaded from cache) before timing starts.
The repair MILP over the resulting sorties is timed on its own.
"""

from __future__ import annotations

import pytest
from pytest_benchmark.fixture import BenchmarkFixture

import instances
from formulations.heuristic import build_schedules
from formulations.insertion import SETTINGS, Weights
from formulations.repair import repair


@pytest.fixture(scope="module")
def sf_large() -> instances.Instance:
    build_schedules(instances.load("sf-micro"), 2, Weights(0.0, 0.0))  # compile the kernel
    return instances.load("sf-large")


@pytest.mark.benchmark(group="heuristic sf-large 15 UAVs")
@pytest.mark.parametrize("setting", list(SETTINGS))
def test_construction(benchmark: BenchmarkFixture, sf_large: instances.Instance,
                      setting: str) -> None:
    w = Weights(*SETTINGS[setting])
    tours, schedules, used = benchmark.pedantic(build_schedules, args=(sf_large, 15, w),
                                                rounds=3, iterations=1)
    assert len(schedules) == 15 and len(tours) == sf_large.n_deliveries


@pytest.mark.benchmark(group="heuristic sf-large 15 UAVs")
def test_repair(benchmark: BenchmarkFixture, sf_large: instances.Instance) -> None:
    _, schedules, _ = build_schedules(sf_large, 15, Weights(1.0, 0.0))
    req = [s for ss in schedules for s in ss]
    r = benchmark.pedantic(repair, args=(sf_large, 15, []),
                           kwargs={"required": req, "relay_columns": False, "policy": "full"},
                           rounds=3, iterations=1)
    assert r.plan is not None
