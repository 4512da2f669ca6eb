"""The shared SCIP options: the stall watch."""

from __future__ import annotations

import random

import pytest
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


def test_plans_at_most_stall_above_do_not_start_the_stall() -> None:
    # every plan of the knapsack has an objective below 1e12: no stall, the node limit ends it
    m = _knapsack()
    m.setParam("limits/nodes", 200)
    watch = StallWatch(m, 0.0, stall_above=1e12)
    m.optimize()
    assert not watch.fired and str(m.getStatus()) == "nodelimit"


def test_a_plan_above_stall_above_starts_the_stall() -> None:
    m = _knapsack()
    watch = StallWatch(m, 0.0, stall_above=0.0)
    m.optimize()
    assert watch.fired and watch.reason == "stalled" and m.getNSols() >= 1


def test_stop_above_ends_the_search_at_its_first_plan_above_it() -> None:
    # the knapsack's plans are worth millions: its first one above 1 ends the search at once
    m = _knapsack()
    m.setParam("limits/nodes", 1000)
    watch = StallWatch(m, None, stop_above=1.0)
    m.optimize()
    assert watch.fired and watch.reason == "reached" and str(m.getStatus()) == "userinterrupt"
    assert m.getPrimalbound() > 1.0 and m.getNNodes() < 1000


def test_stop_above_is_judged_on_the_new_plan_itself() -> None:
    # the best plan within 50 nodes, b, is the search's last: with stop_above just under b
    # the search must stop at it (at its event SCIP's primal bound is still the previous
    # plan's, which would let the search run on to the node limit)
    m = _knapsack()
    m.setParam("limits/nodes", 50)
    m.optimize()
    b = m.getPrimalbound()
    m2 = _knapsack()
    m2.setParam("limits/nodes", 50)
    watch = StallWatch(m2, None, stop_above=b - 0.5)
    m2.optimize()
    assert watch.fired and watch.reason == "reached" and m2.getPrimalbound() == b


def test_a_rearmed_watch_stops_the_resumed_search_at_its_next_plan() -> None:
    # SCIP resumes an interrupted search: rearmed, the watch stops it at its next plan
    m = _knapsack()
    m.setParam("limits/nodes", 1000)
    watch = StallWatch(m, None, stop_above=1.0)
    m.optimize()
    first, n_sols = m.getPrimalbound(), m.getNSols()
    watch.rearm()
    assert not watch.fired and watch.reason == ""
    m.optimize()
    assert watch.fired and watch.reason == "reached" and str(m.getStatus()) == "userinterrupt"
    assert m.getPrimalbound() > first and m.getNSols() > n_sols


def test_on_best_hears_every_new_plan_and_an_error_stops_the_search() -> None:
    m = _knapsack()
    m.setParam("limits/nodes", 200)
    heard: list[float] = []
    StallWatch(m, None, on_best=heard.append)
    m.optimize()
    # (SCIP also stores plans that are not new incumbents: getNSols counts those too)
    assert len(heard) >= 2 and all(a < b for a, b in zip(heard, heard[1:]))
    assert heard[-1] == m.getPrimalbound()
    m2 = _knapsack()

    def failing(objective: float) -> None:
        raise OSError("disk full")

    watch = StallWatch(m2, None, on_best=failing)
    m2.optimize()
    assert watch.fired and isinstance(watch.error, OSError)
    assert str(m2.getStatus()) == "userinterrupt" and m2.getNNodes() <= 1


def test_stop_above_no_plan_reaches_lets_the_search_go_on() -> None:
    m = _knapsack()
    m.setParam("limits/nodes", 200)
    watch = StallWatch(m, None, stop_above=1e12)
    m.optimize()
    assert not watch.fired and str(m.getStatus()) == "nodelimit"


def test_stop_when_stops_the_search_with_its_best_objective_so_far(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # asked every STOP_POLL_S (0 here) with SCIP's best objective (None before a plan);
    # True at the fifth question ends the search as a stall would, for its own reason
    import formulations.scip as scip

    asked: list[float | None] = []

    def stop_when(best: float | None) -> bool:
        asked.append(best)
        return len(asked) >= 5

    monkeypatch.setattr(scip, "STOP_POLL_S", 0.0)
    m = _knapsack()
    watch = StallWatch(m, None, stop_when)
    m.optimize()
    assert watch.fired and watch.reason == "stopped" and len(asked) == 5
    assert str(m.getStatus()) == "userinterrupt" and m.getNNodes() < 1000
    got = [b for b in asked if b is not None]
    assert got == sorted(got) and got[-1] <= m.getObjVal() + 1e-9


def test_a_search_that_stop_when_lets_go_on_is_not_stopped(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import formulations.scip as scip

    monkeypatch.setattr(scip, "STOP_POLL_S", 0.0)
    m = _knapsack()
    m.setParam("limits/nodes", 200)
    asked: list[float | None] = []

    def stop_when(best: float | None) -> bool:
        asked.append(best)
        return False

    watch = StallWatch(m, None, stop_when)
    m.optimize()
    assert not watch.fired and watch.reason == "" and str(m.getStatus()) == "nodelimit"
    assert asked


def test_an_error_in_stop_when_stops_the_search_and_is_kept(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # (SCIP turns an exception in an event handler into an unspecified error)
    import formulations.scip as scip

    monkeypatch.setattr(scip, "STOP_POLL_S", 0.0)

    def stop_when(best: float | None) -> bool:
        raise ValueError("the concurrent master's result could not be read")

    m = _knapsack()
    watch = StallWatch(m, None, stop_when)
    m.optimize()
    assert watch.fired and isinstance(watch.error, ValueError)
    assert str(m.getStatus()) == "userinterrupt"
