"""The constructive (greedy) plan: feasible on the generated scenarios, exact on a tiny case."""

from __future__ import annotations

import copy
from functools import cache

import pytest

from formulations.check import check
from formulations.greedy import greedy_plan
from instances import Instance, parse
from instances.routes import Route, build_routes
from instances.scenario import generate
from tests.tiny import instance_doc


@cache
def _generated(size: str) -> Instance:
    return generate(size)


@pytest.mark.parametrize("size", ["micro", "small", "large"])
def test_generated_default_fleet_is_feasible(size: str) -> None:
    inst = _generated(size)
    report = check(inst, greedy_plan(inst))
    assert report.feasible, report.violations
    assert not report.violations


def test_deterministic() -> None:
    inst = _generated("small")
    assert build_routes(inst, 6) == build_routes(inst, 6)


def test_tiny_hover_by_hand() -> None:
    # tiny-hover: depot D(0,0), A(1,0), zone z0 served from A only (q = 1, n = 1 per epoch, no
    # data), T = 4, H = 1. The only service epochs are 1 and 2 (0 and 3 are grounded), so the
    # obvious plan D(0) A(1) A(2) D(3) with μ = 1 in both epochs is the best: y = (0, 1, 1, 0),
    # σ = 1/2, 2/2, 1/2, θ = 1/2, φ = 1/2, J = 0.5 + 0.001 · 0.5 = 0.5005. With radio and
    # camera (6 kg) it costs 18.75 + 9.375 + 18.75 Wh, far within the battery.
    inst = parse(copy.deepcopy(instance_doc("tiny-hover")))
    D, A = inst.location_id("D"), inst.location_id("A")
    assert build_routes(inst, 1) == [Route(0, D, 0, D, 3, (A, A))]
    plan = greedy_plan(inst, 1)
    mu = sorted((s.epoch, s.mission, s.zone, s.value) for s in plan.service)
    assert mu == [(1, "coverage", 0, pytest.approx(1.0)), (2, "coverage", 0, pytest.approx(1.0))]
    report = check(inst, plan)
    assert report.feasible, report.violations
    assert report.theta == pytest.approx(0.5)
    assert report.objective == pytest.approx(0.5005)
