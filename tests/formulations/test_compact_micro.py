"""sf-micro in the default suite: the fixed thirds (fast to prove) against the stored optima."""

from __future__ import annotations

import pytest

import instances
from formulations.check import check
from formulations.compact import solve_compact
from tests.formulations.optima import (
    SF_MICRO_FIXED_CLASSES,
    SF_MICRO_FIXED_OPTIMUM,
    SF_MICRO_HASH,
    SF_MICRO_OPTIMUM,
)


def test_fixed_thirds_is_optimal_and_below_flexible() -> None:
    inst = instances.load("sf-micro")
    assert inst.content_hash == SF_MICRO_HASH  # the stored optima belong to this instance
    r = solve_compact(inst, 3, policy="fixed", classes=SF_MICRO_FIXED_CLASSES)
    assert r.status == "optimal" and r.plan is not None
    assert r.objective is not None
    assert r.objective == pytest.approx(SF_MICRO_FIXED_OPTIMUM[3], abs=1e-6)
    rep = check(inst, r.plan)
    assert rep.feasible and rep.objective == pytest.approx(r.objective, abs=1e-6)
    # Flexible relaxes fixed (MODEL 1), so its optimum bounds fixed's: 0.566 >= 0.308. The
    # camera-only UAV cannot offload (s(monitoring) = 2 > 0, MODEL 3.12), hence the wide margin.
    assert SF_MICRO_OPTIMUM[3] >= r.objective - 1e-6
    assert {c.uav_class for c in r.plan.uavs} == {"radio", "camera", "both"}


def test_warm_start_and_node_limit() -> None:
    # With one node SCIP alone finds J = 0.1205; started from the greedy plan (J = 0.343) it may
    # never return less, and every plan a work-limited solve returns passes the checker.
    from formulations.greedy import greedy_plan

    inst = instances.load("sf-micro")
    g = check(inst, greedy_plan(inst, 3))
    r = solve_compact(inst, 3, node_limit=1, warm_start=greedy_plan(inst, 3))
    assert r.status == "feasible" and r.plan is not None and r.bound is not None
    assert r.objective is not None
    assert r.objective >= g.objective - 1e-9
    assert r.bound >= SF_MICRO_OPTIMUM[3] - 1e-6  # a valid bound
    rep = check(inst, r.plan)
    assert rep.feasible and rep.objective == pytest.approx(r.objective, abs=1e-6)
    r2 = solve_compact(inst, 2, node_limit=20)
    assert r2.plan is not None and check(inst, r2.plan).feasible
    assert r2.objective is not None and r2.bound is not None
    assert r2.objective <= SF_MICRO_OPTIMUM[2] + 1e-6 <= r2.bound + 2e-6
