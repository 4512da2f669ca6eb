"""The compact optimum is never below a feasible plan's J, and its bound never below either.

The greedy plans are feasible (the checker says so), so a compact "optimum" below one of them
would mean the MILP cuts off feasible plans: over-restriction, the error the hand-made optima
cannot all catch.
"""

from __future__ import annotations

import pytest

from formulations.check import check
from formulations.compact import solve_compact
from formulations.greedy import greedy_plan
from instances.scenario import generate


def _inst(seed: int):
    return generate("custom", seed, cols=3, rows=2, n_zones=5, n_deliveries=1, epochs=7,
                    horizon=2, default_uavs=2, monitored_zones=2, depot_cells=((0, 0),))


def _compare(seed: int, n: int) -> None:
    inst = _inst(seed)
    g = check(inst, greedy_plan(inst, n))
    assert g.feasible
    r = solve_compact(inst, n, time_limit=120)
    assert r.status == "optimal" and r.plan is not None
    assert r.objective is not None
    c = check(inst, r.plan)
    assert c.feasible and c.objective == pytest.approx(r.objective, abs=1e-6)
    assert r.objective >= g.objective - 1e-6
    assert r.bound is not None and r.bound >= r.objective - 1e-9


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 5])
def test_one_uav(seed: int) -> None:
    _compare(seed, 1)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 5])
def test_two_uavs(seed: int) -> None:
    _compare(seed, 2)
