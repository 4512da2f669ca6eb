"""The integer master in a child process: the same plan as in process, failures reported."""

from __future__ import annotations

import time

import pytest

import instances
from decomp.lp_bound import lp_bound
from formulations.background import BackgroundRepair
from formulations.check import check
from formulations.repair import repair
from tests.tiny import TINY, instance_doc


@pytest.mark.parametrize(("name", "uavs"), [("tiny-relay", 2), ("tiny-relay2", 3)])
def test_background_master_returns_the_hand_optimum(name: str, uavs: int) -> None:
    inst = instances.parse(instance_doc(name))
    pool = [c.sortie for c in lp_bound(inst, uavs).master.columns]
    here = repair(inst, uavs, pool, time_limit=20, relay="optimistic", rounding=1.0)
    bg = BackgroundRepair(inst, uavs, pool, time_limit=20, relay="optimistic", rounding=1.0,
                          params={"separating/maxroundsroot": 0})
    res = bg.result(timeout=None)
    assert bg.collected and bg.error is None and res is not None
    assert res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(res.objective, abs=1e-6)
    assert res.objective == pytest.approx(TINY[name][1][uavs][2], abs=1e-6)
    assert res.objective == pytest.approx(here.objective, abs=1e-6)
    assert bg.wall_s is not None and bg.wall_s > 0
    assert bg.result() is None          # a result is handed out once


def test_background_failure_is_reported_not_raised() -> None:
    # repair refuses the rounding share 0: the child reports the ValueError, the caller goes on
    inst = instances.parse(instance_doc("tiny-hover"))
    bg = BackgroundRepair(inst, 1, [], time_limit=5, rounding=0.0)
    assert bg.result(timeout=None) is None
    assert bg.collected
    assert bg.error is not None and "ValueError" in bg.error and "rounding must be" in bg.error


def test_a_running_child_is_polled_then_cancelled() -> None:
    # the child needs at least its interpreter's start (imports of numpy, SCIP, HiGHS), so a
    # poll right after the launch finds it running; cancel kills it, nothing is collected later
    inst = instances.load("sf-small")
    bg = BackgroundRepair(inst, 3, [], time_limit=30)
    t0 = time.perf_counter()
    assert bg.result(timeout=0.0) is None and not bg.collected
    bg.cancel()
    assert bg.collected and bg.done() and bg.result(timeout=None) is None
    assert time.perf_counter() - t0 < 5.0
