"""The shared SCIP options: the stall watch."""

from __future__ import annotations

import random

from pyscipopt import Model, quicksum

from formulations.scip import StallWatch


def _knapsack(n: int = 40, seed: int = 1) -> Model:
    """A knapsack whose search takes SCIP about 170 000 nodes (43 s) with the defaults."""
    rnd = random.Random(seed)
    m = Model()
    m.hideOutput()
    w = [rnd.randint(10**5, 10**6) for _ in range(n)]
    x = [m.addVar(vtype="B") for _ in range(n)]
    m.addCons(quicksum(wi * xi for wi, xi in zip(w, x, strict=True)) <= sum(w) // 2)
    m.setObjective(quicksum((wi + rnd.randint(0, 10)) * xi for wi, xi in zip(w, x, strict=True)),
                   "maximize")
    return m


def test_a_search_with_a_plan_is_stopped_once_it_stalls() -> None:
    m = _knapsack()
    watch = StallWatch(m, 0.0)
    m.optimize()
    assert watch.fired and str(m.getStatus()) == "userinterrupt"
    assert m.getNSols() >= 1 and m.getNNodes() < 1000


def test_a_search_that_improves_is_not_stopped() -> None:
    m = _knapsack()
    m.setParam("limits/nodes", 200)
    watch = StallWatch(m, 1e9)
    m.optimize()
    assert not watch.fired and str(m.getStatus()) == "nodelimit"


def test_a_search_without_a_plan_is_never_stopped() -> None:
    m = Model()
    m.hideOutput()
    x = m.addVar(vtype="I", lb=0, ub=10)
    y = m.addVar(vtype="I", lb=0, ub=10)
    m.addCons(2 * x + 2 * y == 7)          # no integer solution: SCIP proves it
    watch = StallWatch(m, 0.0)
    m.optimize()
    assert not watch.fired and str(m.getStatus()) == "infeasible"
