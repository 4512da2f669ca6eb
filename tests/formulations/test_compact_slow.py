"""Slow ground truths of the compact MILP on the bundled sf-micro (run with ``-m slow``).

Recomputes the stored optima of :mod:`tests.formulations.optima` (flexible, full and fixed
with 2 and 3 UAVs) and checks every plan with the referee. About 2.5 minutes in
all on the project's 2-core machine. Note next to the fixed numbers: sf-micro has
s(monitoring) = 2 > 0, so the camera-only UAV cannot offload its video (MODEL 3.12) and does no
monitoring.
"""

from __future__ import annotations

from functools import cache

import pytest

import instances
from formulations.check import check
from formulations.compact import CompactResult, solve_compact
from instances import Instance
from tests.formulations.optima import (
    SF_MICRO_FIXED_CLASSES_BY_N,
    SF_MICRO_FIXED_OPTIMUM,
    SF_MICRO_FULL_OPTIMUM,
    SF_MICRO_HASH,
    SF_MICRO_OPTIMUM,
)

pytestmark = pytest.mark.slow


@cache
def micro() -> Instance:
    inst = instances.load("sf-micro")
    assert inst.content_hash == SF_MICRO_HASH, "the bundled sf-micro changed: re-measure optima.py"
    return inst


@cache
def flexible(n: int) -> CompactResult:
    return solve_compact(micro(), n)


@cache
def fixed(n: int) -> CompactResult:
    return solve_compact(micro(), n, policy="fixed", classes=SF_MICRO_FIXED_CLASSES_BY_N[n])


def assert_optimal_and_checked(res: CompactResult, J: float) -> None:
    assert res.status == "optimal", (res.status, res.message)
    assert res.objective == pytest.approx(J, abs=1e-6)
    assert res.bound == pytest.approx(J, abs=1e-6)
    assert res.plan is not None
    rep = check(micro(), res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(res.objective, abs=1e-6)
    assert rep.deliveries_served == micro().n_deliveries


@pytest.mark.slow
@pytest.mark.parametrize("n", sorted(SF_MICRO_OPTIMUM))
def test_sf_micro_flexible_optimum(n: int) -> None:
    assert_optimal_and_checked(flexible(n), SF_MICRO_OPTIMUM[n])


@pytest.mark.slow
@pytest.mark.parametrize("n", sorted(SF_MICRO_FIXED_OPTIMUM))
def test_sf_micro_fixed_optimum(n: int) -> None:
    res = fixed(n)
    assert_optimal_and_checked(res, SF_MICRO_FIXED_OPTIMUM[n])
    assert res.plan is not None
    assert {u.uav_class for u in res.plan.uavs} == \
        {c.name for c, _ in SF_MICRO_FIXED_CLASSES_BY_N[n]}


@pytest.mark.slow
def test_sf_micro_flexible_at_least_fixed() -> None:
    # Every fixed plan is a flexible plan (the flexible policy may choose each sortie's
    # equipment), so the flexible optimum is >= the fixed one; on sf-micro with 3 UAVs it is
    # strictly larger (0.566 vs 0.308, see optima.py).
    flex, fix = flexible(3), fixed(3)
    assert flex.status == "optimal" and flex.objective is not None
    assert fix.objective is not None
    assert fix.objective <= flex.objective + 1e-6
    assert fix.objective <= SF_MICRO_OPTIMUM[3] + 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("n", sorted(SF_MICRO_FULL_OPTIMUM))
def test_sf_micro_full_optimum(n: int) -> None:
    assert_optimal_and_checked(solve_compact(micro(), n, policy="full"), SF_MICRO_FULL_OPTIMUM[n])
