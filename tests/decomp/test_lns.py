"""Fix-and-reprice: the other UAVs' columns, one UAV re-optimised, deadlines."""

from __future__ import annotations

from typing import Any

import pytest

import instances
from decomp.lns import improve, plan_columns
from formulations.check import check
from formulations.plan import Plan, Sortie, plan_from_dict
from formulations.repair import repair
from tests.decomp.roots import converged_root
from tests.tiny import TINY, instance_doc, plan_doc

RELAY_OPTIMUM = TINY["tiny-relay"][1][2][2]          # 0.25025


def _solve_paths(inst: instances.Instance, n: int) -> Any:
    def solve_paths(cands: list[Sortie], required: list[Sortie], req_cls: list[int],
                    hint: list[Sortie], hint_cls: list[int]) -> tuple[Plan | None, float | None]:
        r = repair(inst, n, cands, required=required, hint=required + hint, time_limit=20,
                   method="cg", required_classes=req_cls, hint_classes=req_cls + hint_cls)
        if r.plan is None:
            return None, None
        rep = check(inst, r.plan)
        assert rep.feasible and rep.objective == pytest.approx(r.objective, abs=1e-6)
        return r.plan, rep.objective
    return solve_paths


def _camera_alone(inst: instances.Instance) -> Plan:
    """tiny-relay's optimal plan for 2 UAVs without its relay UAV: the camera UAV at A can send
    nothing, so J = 0."""
    doc = plan_doc("tiny-relay", 2, inst.content_hash)
    doc["uavs"][1]["sorties"] = []
    doc["service"], doc["transfers"] = [], []
    return plan_from_dict(doc, inst)


def test_plan_columns_carry_the_plans_own_service() -> None:
    # tiny-relay's optimum: the camera UAV serves monitoring 0.5 at A (q = 1) in epochs 1, 2
    inst = instances.parse(instance_doc("tiny-relay"))
    plan = plan_from_dict(plan_doc("tiny-relay", 2, inst.content_hash), inst)
    cols = plan_columns(inst, plan)
    assert [c.sortie.path for c in cols] == [plan.uavs[0].sorties[0].path,
                                             plan.uavs[1].sorties[0].path]
    mon = instances.MISSIONS.index("monitoring")
    assert cols[0].capacity == ((1, mon, 0, 0.5), (2, mon, 0, 0.5))
    assert cols[1].capacity == ()            # the relay UAV serves no zone
    assert cols[0].energy == pytest.approx(plan.uavs[0].sorties[0].energy(inst))
    assert [c.sortie for c in plan_columns(inst, plan, skip=0)] == [plan.uavs[1].sorties[0]]


def test_repricing_the_idle_uav_against_the_camera_uav_finds_the_relay() -> None:
    # UAV 0 re-optimised alone (UAV 1 idle) can do no better than J = 0 (the 1-UAV optimum);
    # UAV 1 re-optimised beside UAV 0's sortie becomes its relay at R: the 2-UAV optimum
    inst = instances.parse(instance_doc("tiny-relay"))
    start = _camera_alone(inst)
    assert check(inst, start).objective == pytest.approx(0.0, abs=1e-12)
    cg = converged_root(inst, 2)
    plan, j, info = improve(cg, start, 0.0, _solve_paths(inst, 2), deadline=lambda: False)
    assert j == pytest.approx(RELAY_OPTIMUM, abs=1e-6)
    assert check(inst, plan).objective == pytest.approx(j, abs=1e-9)
    assert info == {"tried": 2, "improved": 1}
    assert cg.master.lower_bounds == {}      # the fixings are released


def test_nothing_is_tried_past_the_deadline() -> None:
    inst = instances.parse(instance_doc("tiny-relay"))
    start = _camera_alone(inst)
    cg = converged_root(inst, 2)
    plan, j, info = improve(cg, start, 0.0, _solve_paths(inst, 2), deadline=lambda: True)
    assert plan is start and j == 0.0 and info == {"tried": 0, "improved": 0}
    # a UAV is not started when the last one (here: the expected first one) took longer than
    # the time left
    plan, j, info = improve(cg, start, 0.0, _solve_paths(inst, 2), deadline=lambda: False,
                            remaining=lambda: 1.0, first_step=5.0)
    assert plan is start and info["tried"] == 0
