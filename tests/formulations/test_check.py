"""Tests of the plan checker ``formulations.check`` (MODEL.md sections 3-5).

Two tiny instances are built here:

* ``tiny``: a line D0 - A - B (1 km apart) with a second depot D1 near A and a far location F,
  two zones, two deliveries, T = 6, H = 2, E = 92 Wh, and a hand-built feasible two-UAV plan
  (UAV 0 flies radio + camera + blood over A, B; UAV 1 relays for it at A, where the ground
  network is up, while B has none). Every number of its report is derived by hand below.
* ``grid``: a 2 x 2 grid between two depots, T = 16, used by the property-based tests, which
  generate random valid plans (feasible by construction, with relaying) and perturb them.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from functools import cache
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from formulations import (
    OMEGA,
    Plan,
    PlanError,
    Service,
    Sortie,
    Transfer,
    UavClass,
    UavSchedule,
    plan_from_dict,
)
from formulations.check import CheckReport, Violation, check
from instances import Instance, parse

PROPS = settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)


# =========================================================================== tiny instance
D0, A, B, D1, F = range(5)
Z1, Z2 = 0, 1
P1, P2 = 0, 1  # blood at B in [2, 3]; medicine at A in [2, 4]


def tiny_doc(**over: Any) -> dict[str, Any]:
    """The tiny instance document; keyword arguments replace top-level entries."""
    T = 6
    no_f = [4.0, 4.0, 4.0, 4.0, 0.0]
    doc: dict[str, Any] = {
        "format": "uavdecomp-instance/1",
        "name": "tiny",
        "epochs": {"count": T, "minutes": 10},
        "objective": {"horizon": 2, "tie_break": 0.01},
        "locations": [
            {"name": "D0", "x": 0.0, "y": 0.0},
            {"name": "A", "x": 1.0, "y": 0.0},
            {"name": "B", "x": 2.0, "y": 0.0},
            {"name": "D1", "x": 1.0, "y": 1.1},
            {"name": "F", "x": 6.0, "y": 0.0},
        ],
        "depots": ["D0", "D1"],
        "zones": [{"name": "z1", "x": 1.0, "y": 0.3}, {"name": "z2", "x": 2.0, "y": 0.3}],
        "fleet": {"empty_weight": 4.0, "capacity": 2.5, "battery": 92.0, "max_move_km": 1.2,
                  "default_uavs": 2},
        "equipment": {"radio": 1.0, "camera": 1.0},
        "deliveries": [
            {"name": "blood-1", "kind": "blood", "location": "B", "window": [2, 3],
             "weight": 0.5},
            {"name": "med-1", "kind": "medicine", "location": "A", "window": [2, 4],
             "weight": 0.5},
        ],
        "missions": {"coverage": {"data_per_work": 1.0}, "monitoring": {"data_per_work": 1.0}},
        "demand": {
            "coverage": [[0.5] * T, [1.0] * T],
            "monitoring": [[0.0] * T, [0, 0, 1, 1, 0, 0]],
        },
        "quality": {
            "coverage": [[0, 0], [1, 0], [0, 1], [0, 0], [0, 0]],
            "monitoring": [[0, 0], [1, 0], [0, 1], [0, 0], [0, 0]],
        },
        "links": {"uav": [no_f, no_f, no_f, no_f, [0.0] * 5],
                  "ground": [10.0, 8.0, 0.0, 10.0, 0.0]},
        "energy": {"model": "paper", "parameters": {"hover_km": 0.5}},
    }
    doc.update(over)
    return doc


@cache
def tiny() -> Instance:
    return parse(tiny_doc())


def tiny_plan(inst: Instance, monitoring: bool = True, **over: Any) -> Plan:
    """The hand-built feasible plan on ``tiny`` (without monitoring if asked)."""
    u0 = UavSchedule(D0, (Sortie(D0, 0, D0, 5, (A, B, B, A), ("radio", "camera"), (P1,),
                                 ((P1, 2),)),))
    u1 = UavSchedule(D0, (Sortie(D0, 1, D0, 4, (A, A), ("radio",), (P2,), ((P2, 2),)),))
    g0 = 1.5 if monitoring else 0.5  # UAV 0's data at B: coverage 0.5 (+ monitoring 1.0)
    service = [Service(0, 1, "coverage", Z1, 0.5), Service(0, 1, "relay", -1, 0.5 / 8)]
    transfers = [Transfer(1, 0, OMEGA, 0.5)]
    for k in (2, 3):
        service += [Service(0, k, "coverage", Z2, 0.5), Service(0, k, "relay", -1, g0 / 4)]
        if monitoring:
            service.append(Service(0, k, "monitoring", Z2, 1.0))
        service += [Service(1, k, "coverage", Z1, 0.25),
                    Service(1, k, "relay", -1, (g0 + 0.25) / 8)]
        transfers += [Transfer(k, 0, 1, g0), Transfer(k, 1, OMEGA, g0 + 0.25)]
    service += [Service(0, 4, "coverage", Z1, 0.5), Service(0, 4, "relay", -1, 0.5 / 8)]
    transfers.append(Transfer(4, 0, OMEGA, 0.5))
    kw: dict[str, Any] = dict(instance_name=inst.name, instance_hash=inst.content_hash,
                              uavs=(u0, u1), service=tuple(service), transfers=tuple(transfers))
    kw.update(over)
    return Plan(**kw)


# ------------------------------------------------------------------ plan editing helpers
def set_sortie(plan: Plan, d: int, j: int, **changes: Any) -> Plan:
    u = plan.uavs[d]
    sorties = list(u.sorties)
    sorties[j] = dataclasses.replace(sorties[j], **changes)
    return set_uav(plan, d, sorties=tuple(sorties))


def set_uav(plan: Plan, d: int, **changes: Any) -> Plan:
    uavs = list(plan.uavs)
    uavs[d] = dataclasses.replace(uavs[d], **changes)
    return dataclasses.replace(plan, uavs=tuple(uavs))


def add_service(plan: Plan, *entries: Service) -> Plan:
    return dataclasses.replace(plan, service=plan.service + entries)


def map_service(plan: Plan, fn: Any) -> Plan:
    """Replace every service entry e by fn(e) (None drops it)."""
    return dataclasses.replace(
        plan, service=tuple(x for x in (fn(e) for e in plan.service) if x is not None))


def map_transfers(plan: Plan, fn: Any) -> Plan:
    return dataclasses.replace(
        plan, transfers=tuple(x for x in (fn(t) for t in plan.transfers) if x is not None))


def at(v: list[Violation], kind: str) -> set[tuple[int | None, int | None]]:
    return {(x.uav, x.epoch) for x in v if x.constraint == kind}


# =========================================================================== hand-derived
def test_tiny_plan_metrics_by_hand() -> None:
    """Every number of the report of the hand-built plan, derived by hand.

    Energy (paper model, ε = 3.125, W = 4, h = 0.5): a 1 km leg costs e0 = 12.5 and
    e1 = 3.125 per kg, a hover e0 = 6.25 and e1 = 1.5625.
    UAV 0 carries radio + camera + blood = 2.5 kg: a 1 km leg 12.5 + 7.8125 = 20.3125 Wh, the
    hover at B 6.25 + 3.90625 = 10.15625 Wh. β = 92, 71.6875, 51.375, 41.21875, 20.90625,
    0.59375; energy 4 · 20.3125 + 10.15625 = 91.40625 Wh.
    UAV 1 carries radio + medicine = 1.5 kg, grounded in epochs 0, 1: D0 -> A 12.5 + 4.6875 =
    17.1875, hover 6.25 + 2.34375 = 8.59375. β = 92, 92, 74.8125, 66.21875, 49.03125, 92
    (at D0 in epoch 4: a fresh battery for the grounded epoch 5); energy 42.96875 Wh.
    Total 134.375 Wh = 134.375 / 92 charges.

    Served work y(k, m, z) (q = 1 where it is used):
      coverage z1: 0, .5 (UAV 0 at A), .25 (UAV 1), .25 (UAV 1), .5 (UAV 0 at A), 0
      coverage z2: 0, 0, .5, .5, 0, 0  (UAV 0 at B)
      monitoring z2: 0, 0, 1, 1, 0, 0  (= the demand); monitoring z1: no demand at all.
    Windows k = 2..5 of H + 1 = 3 epochs:
      coverage z1: .75, 1, 1, .75 over N = 1.5   -> σ = .5, 2/3, 2/3, .5
      coverage z2: .5, 1, 1, .5 over N = 3        -> σ = 1/6, 1/3, 1/3, 1/6
      monitoring z2: σ = 1 everywhere; monitoring z1 has N = 0 and is left out.
    σ̄(coverage) = 1/6, σ̄(monitoring) = 1, θ = 1/6.
    φ(coverage) = (.5 + .25 + .25 + .5 + .5 + .5) / (6 · .5 + 6 · 1) = 2.5 / 9; φ(monitoring) = 1.
    J = 1/6 + 0.01 · (2.5/9 + 1) / 2.
    Airborne UAV-epochs: UAV 0 in 1..4, UAV 1 in 2..3 (6), all with a radio (1/2.5 = .4), four
    with a camera (4/6 · .4), all with a 0.5 kg pack (.2).
    """
    inst = tiny()
    rep = check(inst, tiny_plan(inst))
    assert rep.violations == []
    assert rep.feasible
    approx = pytest.approx
    assert rep.sigma_bar == {"coverage": approx(1 / 6, abs=1e-9),
                             "monitoring": approx(1.0, abs=1e-9)}
    assert rep.theta == approx(1 / 6, abs=1e-9)
    assert rep.phi == {"coverage": approx(2.5 / 9, abs=1e-9), "monitoring": approx(1.0, abs=1e-9)}
    assert rep.objective == approx(1 / 6 + 0.01 * (2.5 / 9 + 1) / 2, abs=1e-9)
    np.testing.assert_allclose(rep.battery[0], [92, 71.6875, 51.375, 41.21875, 20.90625, 0.59375],
                               atol=1e-9)
    np.testing.assert_allclose(rep.battery[1], [92, 92, 74.8125, 66.21875, 49.03125, 92],
                               atol=1e-9)
    assert rep.energy_used == approx(91.40625 + 42.96875, abs=1e-9)
    assert rep.energy_charges == approx(134.375 / 92, abs=1e-9)
    assert (rep.deliveries_served, rep.deliveries_total) == (2, 2)
    assert (rep.uavs_used, rep.sorties) == (2, 2)
    assert rep.payload == {"radio": approx(0.4, abs=1e-9), "camera": approx(4 / 6 * 0.4, abs=1e-9),
                           "deliveries": approx(0.2, abs=1e-9)}
    assert rep.served.shape == (6, 2, 2)
    np.testing.assert_allclose(rep.served[:, 0, 0], [0, .5, .25, .25, .5, 0], atol=1e-12)
    np.testing.assert_allclose(rep.served[:, 0, 1], [0, 0, .5, .5, 0, 0], atol=1e-12)
    np.testing.assert_allclose(rep.served[:, 1, 1], [0, 0, 1, 1, 0, 0], atol=1e-12)
    np.testing.assert_array_equal(rep.location[0], [D0, A, B, B, A, D0])
    np.testing.assert_array_equal(rep.location[1], [D0, D0, A, A, D0, D0])
    assert rep.satisfaction.shape == (4, 2, 2)
    np.testing.assert_allclose(rep.satisfaction[:, 0, 0], [.5, 2 / 3, 2 / 3, .5], atol=1e-12)
    np.testing.assert_allclose(rep.satisfaction[:, 0, 1], [1 / 6, 1 / 3, 1 / 3, 1 / 6],
                               atol=1e-12)
    np.testing.assert_allclose(rep.satisfaction[:, 1, 1], [1, 1, 1, 1], atol=1e-12)
    assert np.isnan(rep.satisfaction[:, 1, 0]).all()      # no demand: left out


def test_report_json_and_summary() -> None:
    inst = tiny()
    rep = check(inst, tiny_plan(inst))
    doc = rep.to_dict()
    text = json.dumps(doc, allow_nan=False)
    assert json.loads(text)["feasible"] is True
    for key in ("feasible", "violations", "objective", "theta", "sigma_bar", "phi",
                "deliveries_served", "deliveries_total", "uavs_used", "sorties",
                "energy_charges", "payload", "battery"):
        assert key in doc
    assert doc["sigma_bar"]["coverage"] == pytest.approx(1 / 6)
    s = rep.summary()
    assert s.splitlines()[0] == "FEASIBLE"
    assert "theta" in s and "deliveries 2/2" in s


def test_summary_truncates_and_groups() -> None:
    inst = tiny()
    plan = add_service(tiny_plan(inst, policy="full"), Service(1, 0, "coverage", Z1, 0.1))
    plan = set_uav(plan, 0, start=A)  # first sortie departs D0 in epoch 0: two places at once
    rep = check(inst, plan)
    assert rep.kinds == {"1", "3", "policy"}
    lines = rep.summary(max_lines=2).splitlines()
    assert lines[0].startswith("INFEASIBLE (3 violations")
    assert lines[-1] == "  ... and 1 more"
    assert [line[:3] for line in lines if line.startswith("[")] == ["[1]", "[3]"]
    d = rep.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["violation_counts"] == {"1": 1, "3": 1, "policy": 1}
    assert set(d["violations"][0]) == {"constraint", "uav", "epoch", "message", "amount",
                                       "limit"}


def test_plan_for_another_instance_is_refused() -> None:
    inst = tiny()
    plan = dataclasses.replace(tiny_plan(inst), instance_hash="0123456789abcdef")
    with pytest.raises(PlanError) as exc:
        check(inst, plan)
    assert exc.value.field == "instance.hash"


def test_malformed_plan_is_refused() -> None:
    inst = tiny()
    plan = tiny_plan(inst)
    with pytest.raises(PlanError):
        check(inst, set_sortie(plan, 0, 0, path=(A, B)))
    with pytest.raises(PlanError):
        check(inst, add_service(plan, Service(5, 1, "coverage", Z1, 0.1)))
    with pytest.raises(PlanError):
        check(inst, dataclasses.replace(plan, transfers=(Transfer(2, 1, 1, 0.1),)))


def test_json_round_trip_gives_the_same_report() -> None:
    inst = tiny()
    plan = tiny_plan(inst)
    again = plan_from_dict(json.loads(plan.dumps(inst)), inst)
    a, b = check(inst, plan), check(inst, again)
    assert b.feasible and a.objective == pytest.approx(b.objective, abs=1e-12)
    np.testing.assert_allclose(a.battery, b.battery)


def test_duplicate_service_keys_are_summed() -> None:
    inst = tiny()

    def split(e: Service) -> Service:
        return dataclasses.replace(e, value=e.value / 2)

    plan = tiny_plan(inst)
    halves = dataclasses.replace(plan, service=tuple(split(e) for e in plan.service) * 2)
    rep = check(inst, halves)
    assert rep.feasible
    assert rep.objective == pytest.approx(check(inst, plan).objective, abs=1e-12)
    # doubling instead: radio share, needs, flow and the domain are all judged on the sums
    doubled = dataclasses.replace(plan, service=plan.service * 2)
    assert {"9", "10", "11", "domain"} <= check(inst, doubled).kinds


# =========================================================================== one kind each
def only(rep: CheckReport, kind: str) -> set[tuple[int | None, int | None]]:
    assert rep.kinds == {kind}, rep.summary()
    return at(rep.violations, kind)


def test_1_move_beyond_V() -> None:
    inst = tiny()
    rep = check(inst, set_uav(tiny_plan(inst), 1, start=D1))  # D1 -> D0 is 1.487 km > 1.2
    assert only(rep, "1") == {(1, 1)}
    assert "D1" in rep.violations[0].message and "D0" in rep.violations[0].message
    assert rep.violations[0].amount == pytest.approx(math.hypot(1, 1.1))


def test_1_overlapping_sorties() -> None:
    inst = tiny()
    plan = tiny_plan(inst)
    extra = Sortie(D0, 3, D0, 5, (A,), ("radio",), (P2,))
    rep = check(inst, set_uav(plan, 1, sorties=(*plan.uavs[1].sorties, extra)))
    assert only(rep, "1") == {(1, 3)}
    assert "two places" in rep.violations[0].message


def test_1_land_and_depart_at_different_places_in_one_epoch() -> None:
    inst = tiny()
    plan = tiny_plan(inst)
    extra = Sortie(D1, 4, D1, 5, (), ("radio",), (P2,))
    rep = check(inst, set_uav(plan, 1, sorties=(*plan.uavs[1].sorties, extra)))
    assert only(rep, "1") == {(1, 4)}
    # and the schedule's start counts as a landing in epoch 0
    rep = check(inst, set_uav(plan, 0, start=D1))
    assert only(rep, "1") == {(0, 0)}


def test_2_start_and_end_at_a_depot() -> None:
    inst = tiny()
    plan = tiny_plan(inst)
    assert only(check(inst, set_uav(plan, 1, start=A)), "2") == {(1, 0)}
    assert only(check(inst, set_sortie(plan, 1, 0, end_depot=A)), "2") == {(1, 5)}
    # a sortie may land at T: its last airborne epoch T-1 is then not at a depot
    longer = set_sortie(plan, 0, 0, end_epoch=6, path=(A, B, B, A, A))
    rep = check(inst, longer)
    assert only(rep, "2") == {(0, 5)}
    assert rep.battery[0, 5] == pytest.approx(20.90625 - 10.15625)


def test_3_depot_epochs_are_grounded() -> None:
    inst = tiny()
    rep = check(inst, add_service(tiny_plan(inst), Service(1, 1, "coverage", Z1, 0.3)))
    assert only(rep, "3") == {(1, 1)}
    assert "D0" in rep.violations[0].message
    # UAV 0 (at A) sends 0.1 of its epoch-1 data through UAV 1, grounded at D0: flows and relay
    # capacities balance, only the grounded UAV 1 is at fault
    plan = map_transfers(tiny_plan(inst), lambda t: dataclasses.replace(t, amount=0.4)
                         if (t.epoch, t.sender) == (1, 0) else t)
    plan = map_service(plan, lambda e: dataclasses.replace(e, value=0.4 / 8 + 0.1 / 4)
                       if (e.uav, e.epoch, e.mission) == (0, 1, "relay") else e)
    plan = dataclasses.replace(plan, transfers=plan.transfers + (
        Transfer(1, 0, 1, 0.1), Transfer(1, 1, OMEGA, 0.1)))
    rep = check(inst, add_service(plan, Service(1, 1, "relay", -1, 0.01)))
    assert only(rep, "3") == {(1, 1)}
    assert "receives" in rep.violations[0].message and "sends" in rep.violations[0].message


def test_4_capacity() -> None:
    inst = tiny()
    rep = check(inst, set_sortie(tiny_plan(inst), 1, 0, equipment=("radio", "camera"),
                                 items=(P1, P2)))
    assert only(rep, "4") == {(1, 0)}  # epochs before the first sortie carry its payload
    assert rep.violations[0].amount == pytest.approx(3.0)
    assert rep.violations[0].limit == pytest.approx(2.5)


def test_5_payload_changes_only_at_depots() -> None:
    inst = tiny()
    s1 = Sortie(D0, 1, A, 3, (A,), ("radio",), (P2,), ((P2, 2),))
    s2 = Sortie(A, 3, D0, 4, (), ("radio",), ())
    rep = check(inst, set_uav(tiny_plan(inst), 1, sorties=(s1, s2)))
    assert only(rep, "5") == {(1, 3)}
    assert "med-1" in rep.violations[0].message and " A " in rep.violations[0].message


def test_6_energy() -> None:
    inst = tiny()
    # landing at D1 (1.1 km from A) instead of D0: 13.75 + 3.4375 * 2.5 = 22.34375 Wh
    rep = check(inst, set_sortie(tiny_plan(inst), 0, 0, end_depot=D1))
    assert only(rep, "6") == {(0, 5)}
    assert rep.violations[0].amount == pytest.approx(22.34375 - 20.90625)
    assert rep.battery[0, 5] == pytest.approx(20.90625 - 22.34375)


def test_7_deliveries() -> None:
    inst = tiny()
    rep = check(inst, set_sortie(tiny_plan(inst), 0, 0, items=()))
    assert only(rep, "7") == {(None, None), (0, 2)}  # not served; the claim is false
    assert any("blood-1" in v.message for v in rep.violations)
    assert rep.deliveries_served == 1
    rep = check(inst, set_sortie(tiny_plan(inst), 0, 0, serves=((P1, 4),)))
    assert only(rep, "7") == {(0, 4)}
    assert "window" in rep.violations[0].message


@pytest.mark.parametrize(("window", "served"), [([3, 3], True), ([2, 2], True),
                                                ([4, 5], False), ([0, 1], False)])
def test_7_windows_are_inclusive(window: list[int], served: bool) -> None:
    doc = tiny_doc()
    doc["deliveries"][0]["window"] = window  # blood-1 at B; UAV 0 is there in epochs 2 and 3
    inst = parse(doc)
    rep = check(inst, set_sortie(tiny_plan(inst), 0, 0, serves=()))
    assert rep.deliveries_served == (2 if served else 1)
    assert rep.feasible == served
    if not served:
        assert only(rep, "7") == {(None, None)}


def test_8_equipment() -> None:
    inst = tiny()
    rep = check(inst, set_sortie(tiny_plan(inst), 0, 0, equipment=("radio",)))
    assert only(rep, "8") == {(0, 2), (0, 3)}
    assert "camera" in rep.violations[0].message and "z2" in rep.violations[0].message


def test_9_time_sharing() -> None:
    inst = tiny()
    # q(B, coverage, z1) = 0: only the radio time grows (0.875 + 0.2)
    rep = check(inst, add_service(tiny_plan(inst), Service(0, 2, "coverage", Z1, 0.2)))
    assert only(rep, "9") == {(0, 2)}
    assert rep.violations[0].amount == pytest.approx(1.075)


def test_10_needs() -> None:
    inst = tiny()

    def more(e: Service) -> Service:
        if (e.uav, e.epoch, e.mission) == (1, 2, "coverage"):
            return dataclasses.replace(e, value=0.6)
        if (e.uav, e.epoch, e.mission) == (1, 2, "relay"):
            return dataclasses.replace(e, value=2.1 / 8)
        return e

    plan = map_service(tiny_plan(inst), more)
    plan = map_transfers(plan, lambda t: dataclasses.replace(t, amount=2.1)
                         if (t.epoch, t.sender) == (2, 1) else t)
    rep = check(inst, plan)
    assert only(rep, "10") == {(None, 2)}
    assert rep.violations[0].amount == pytest.approx(0.6)
    assert rep.violations[0].limit == pytest.approx(0.5)


def test_11_flow() -> None:
    inst = tiny()
    plan = map_transfers(tiny_plan(inst), lambda t: None if (t.epoch, t.sender) == (2, 1) else t)
    rep = check(inst, plan)
    assert only(rep, "11") == {(1, 2)}
    assert rep.violations[0].amount == pytest.approx(1.75)


def test_12_relay_capacity() -> None:
    inst = tiny()
    plan = map_service(tiny_plan(inst), lambda e: dataclasses.replace(e, value=0.2)
                       if (e.uav, e.epoch, e.mission) == (0, 2, "relay") else e)
    rep = check(inst, plan)
    assert only(rep, "12") == {(0, 2)}
    assert rep.violations[0].amount == pytest.approx(0.375)
    # straight to Ω from B, where the ground network is down
    plan = map_transfers(tiny_plan(inst), lambda t: dataclasses.replace(t, receiver=OMEGA)
                         if (t.epoch, t.sender) == (2, 0) else t)
    rep = check(inst, plan)
    assert (0, 2) in at(rep.violations, "12")
    assert any("rate 0" in v.message for v in rep.violations if v.constraint == "12")


def test_domain() -> None:
    inst = tiny()
    rep = check(inst, add_service(tiny_plan(inst), Service(0, 2, "coverage", Z1, -0.1)))
    assert only(rep, "domain") == {(0, 2)}
    pair = (Transfer(2, 0, 1, 0.1), Transfer(2, 0, 1, -0.1))
    rep = check(inst, dataclasses.replace(tiny_plan(inst),
                                          transfers=tiny_plan(inst).transfers + pair))
    assert only(rep, "domain") == {(0, 2)}
    rep = check(inst, add_service(tiny_plan(inst), Service(0, 2, "relay", -1, 0.7)))
    assert {(0, 2)} == at(rep.violations, "domain") and "9" in rep.kinds


def test_policy_full() -> None:
    inst = tiny()
    rep = check(inst, tiny_plan(inst, policy="full"))
    assert only(rep, "policy") == {(1, 2)}  # UAV 1 flies epochs 2..3 without a camera
    ok = set_sortie(tiny_plan(inst, policy="full"), 1, 0, equipment=("radio", "camera"))
    assert check(inst, ok).feasible


def fixed(inst: Instance, cls1: str, *classes: UavClass) -> Plan:
    both = UavClass("both", ("radio", "camera"))
    radio = UavClass("radio", ("radio",))
    plan = tiny_plan(inst, policy="fixed", classes=(both, radio, *classes))
    return set_uav(set_uav(plan, 0, uav_class="both"), 1, uav_class=cls1)


def test_policy_fixed() -> None:
    inst = tiny()
    assert check(inst, fixed(inst, "radio")).feasible
    assert only(check(inst, set_uav(fixed(inst, "radio"), 1, uav_class=None)),
                "policy") == {(1, None)}
    assert only(check(inst, fixed(inst, "both")), "policy") == {(1, 1)}  # sortie lacks camera
    # a class without relay may send its own data but receives none from other UAVs
    no_relay = UavClass("cov", ("radio",), ("coverage",))
    assert only(check(inst, fixed(inst, "cov", no_relay)), "policy") == {(1, 2), (1, 3)}
    # a class that only relays must not cover
    relay_only = UavClass("relay", ("radio",), ("relay",))
    rep = check(inst, fixed(inst, "relay", relay_only))
    assert only(rep, "policy") == {(1, 2), (1, 3)}
    assert "coverage" in rep.violations[0].message
    # flexible ignores the classes
    assert check(inst, dataclasses.replace(fixed(inst, "cov", no_relay),
                                           policy="flexible")).feasible


# =========================================================================== metrics
def test_metrics_mission_without_demand_is_left_out() -> None:
    T = 6
    inst = parse(tiny_doc(demand={"coverage": [[0.5] * T, [1.0] * T],
                                  "monitoring": [[0.0] * T, [0.0] * T]}))
    rep = check(inst, tiny_plan(inst, monitoring=False))
    assert rep.feasible, rep.summary()
    assert rep.sigma_bar == {"coverage": pytest.approx(1 / 6, abs=1e-9), "monitoring": None}
    assert rep.phi == {"coverage": pytest.approx(2.5 / 9, abs=1e-9), "monitoring": None}
    assert rep.theta == pytest.approx(1 / 6, abs=1e-9)
    assert rep.objective == pytest.approx(1 / 6 + 0.01 * 2.5 / 9, abs=1e-9)
    assert rep.to_dict()["sigma_bar"]["monitoring"] is None


def test_metrics_zero_windows_are_left_out_and_tie_break() -> None:
    T = 6
    # monitoring z2 needs 1 only in epoch 0: N(2) = 1, N(3..5) = 0 (left out), so σ̄ = 0 / 1
    inst = parse(tiny_doc(demand={"coverage": [[0.5] * T, [1.0] * T],
                                  "monitoring": [[0.0] * T, [1, 0, 0, 0, 0, 0]]},
                          objective={"horizon": 2, "tie_break": 0.5}))
    rep = check(inst, tiny_plan(inst, monitoring=False))
    assert rep.feasible
    assert rep.sigma_bar == {"coverage": pytest.approx(1 / 6, abs=1e-9),
                             "monitoring": pytest.approx(0.0, abs=1e-12)}
    assert rep.theta == pytest.approx(0.0, abs=1e-12)
    assert rep.phi["monitoring"] == pytest.approx(0.0, abs=1e-12)
    assert rep.objective == pytest.approx(0.5 * (2.5 / 9 + 0.0) / 2, abs=1e-9)


def test_metrics_no_demand_at_all() -> None:
    T = 6
    zero = [[0.0] * T, [0.0] * T]
    inst = parse(tiny_doc(demand={"coverage": zero, "monitoring": zero}))
    plan = tiny_plan(inst, service=(), transfers=())
    rep = check(inst, plan)
    assert rep.feasible
    assert rep.theta == 1.0 and rep.objective == 1.0
    assert rep.sigma_bar == {"coverage": None, "monitoring": None}
    assert rep.phi == {"coverage": None, "monitoring": None}


def test_metrics_empty_fleet_plan() -> None:
    inst = tiny()
    plan = Plan(inst.name, inst.content_hash, (UavSchedule(D0), UavSchedule(D1)))
    rep = check(inst, plan)
    assert rep.kinds == {"7"} and rep.deliveries_served == 0
    assert (rep.uavs_used, rep.sorties, rep.energy_used) == (0, 0, 0.0)
    assert rep.payload == {"radio": 0.0, "camera": 0.0, "deliveries": 0.0}
    assert rep.theta == 0.0
    np.testing.assert_array_equal(rep.battery, np.full((2, 6), 92.0))


# =========================================================================== properties (tiny)
def tiny_keys(plan: Plan) -> list[Service]:
    return [e for e in plan.service if e.mission != "relay"]


@PROPS
@given(idx=st.integers(0, 100), extra=st.floats(1e-3, 0.5))
def test_prop_need_exceeded_is_caught(idx: int, extra: float) -> None:
    inst = tiny()
    plan = tiny_plan(inst)
    rep0 = check(inst, plan)
    keys = tiny_keys(plan)
    e = keys[idx % len(keys)]
    m = 0 if e.mission == "coverage" else 1
    loc = rep0.location[e.uav, e.epoch]
    q = inst.quality[loc, m, e.zone]
    y = rep0.served[e.epoch, m, e.zone]
    n = inst.demand[e.epoch, m, e.zone]
    delta = (n - y) / q + extra
    rep = check(inst, add_service(plan, dataclasses.replace(e, value=delta)))
    assert (None, e.epoch) in at(rep.violations, "10")


@PROPS
@given(spot=st.sampled_from([(0, 1), (0, 2), (0, 3), (0, 4), (1, 2), (1, 3)]),
       extra=st.floats(1e-3, 0.5))
def test_prop_time_share_exceeded_is_caught(spot: tuple[int, int], extra: float) -> None:
    inst = tiny()
    plan = tiny_plan(inst)
    uav, k = spot
    share = sum(e.value for e in plan.service
                if (e.uav, e.epoch) == (uav, k) and e.mission != "monitoring")
    rep = check(inst, add_service(plan, Service(uav, k, "relay", -1, 1 - share + extra)))
    assert (uav, k) in at(rep.violations, "9")
    assert rep.kinds <= {"9", "domain"}


@PROPS
@given(k=st.integers(0, 5), c=st.floats(0.0, 1.0))
def test_prop_tiny_epoch_scaling_keeps_feasibility(k: int, c: float) -> None:
    inst = tiny()
    plan = scale_epoch(tiny_plan(inst), k, c)
    rep = check(inst, plan)
    assert rep.feasible, rep.summary()


# =========================================================================== grid instance
G_D0, G_A, G_B, G_C, G_G, G_D1, G_F = range(7)
G_T = 20
#: non-depot neighbours within V of each service location; a depot's first hop
G_NEIGH = {G_A: [G_B, G_C], G_B: [G_A, G_G], G_C: [G_A, G_G], G_G: [G_B, G_C]}
G_FIRST = {G_D0: G_A, G_D1: G_B}
GP1, GP2 = 0, 1


@cache
def grid() -> Instance:
    names = [("D0", 0, 0), ("A", 1, 0), ("B", 2, 0), ("C", 1, 1), ("G", 2, 1), ("D1", 3, 0),
             ("F", 9, 9)]
    L, T = len(names), G_T
    link = [[0.0 if 6 in (i, j) else 3.0 for j in range(L)] for i in range(L)]
    doc = {
        "format": "uavdecomp-instance/1",
        "name": "grid",
        "epochs": {"count": T, "minutes": 10},
        "objective": {"horizon": 3},
        "locations": [{"name": n, "x": float(x), "y": float(y)} for n, x, y in names],
        "depots": ["D0", "D1"],
        "zones": [{"name": f"z{i}", "x": float(i), "y": 0.5} for i in range(3)],
        "fleet": {"empty_weight": 4.0, "capacity": 2.5, "battery": 90.0, "max_move_km": 1.2,
                  "default_uavs": 3},
        "equipment": {"radio": 1.0, "camera": 1.0},
        "deliveries": [
            {"name": "pk1", "kind": "blood", "location": "A", "window": [1, T - 2],
             "weight": 0.5},
            {"name": "pk2", "kind": "medicine", "location": "A", "window": [1, T - 2],
             "weight": 0.5},
        ],
        "missions": {"coverage": {"data_per_work": 0.2}, "monitoring": {"data_per_work": 0.5}},
        "demand": {"coverage": [[5.0] * T] * 3, "monitoring": [[5.0] * T] * 3},
        "quality": {
            "coverage": [[0, 0, 0], [1, .5, 0], [0, 1, .5], [.5, 0, 1], [0, .5, 1], [0, 0, 0],
                         [0, 0, 0]],
            "monitoring": [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [.5, .5, 0], [0, 0, 0],
                           [0, 0, 0]],
        },
        "links": {"uav": link, "ground": [5.0, 2.0, 0.0, 2.0, 2.0, 5.0, 0.0]},
        "energy": {"model": "paper", "parameters": {"hover_km": 0.5}},
    }
    return parse(doc)


def sortie_energy(inst: Instance, s: Sortie) -> float:
    """Energy of a sortie, from the instance's tables (the test's own arithmetic)."""
    w = s.load(inst)
    locs = s.locations()
    legs = zip(locs[:-1], locs[1:], strict=True)
    return sum(float(inst.e0[a, b] + inst.e1[a, b] * w) for a, b in legs)


#: equipment choices, biased towards a radio (without one a UAV can do nothing useful here)
ALL_EQ = [("radio", "camera"), ("radio",), (), ("camera",), ("radio", "camera"), ("radio",)]
FIRST_EQ = [("radio",), (), ("camera",), ("radio",)]  # beside both packs: at most one device


@st.composite
def grid_plans(draw: Any, relay: bool = False) -> Plan:
    """A random valid plan on ``grid``: out-and-back sorties, μ and τ feasible by construction.

    Every UAV returns to the depot it left; UAV 0's first sortie carries both packs to A one
    epoch after departing. Where the ground network is down (B), a UAV sends its data to one
    helper UAV at a location where it is up; every other UAV sends straight to Ω. With
    ``relay``, UAV 0 (from D0, to A) and UAV 1 (from D1, to B) both take off in epoch 0 with a
    radio, so that UAV 0 relays for UAV 1 in epoch 1.
    """
    inst = grid()
    T = inst.n_epochs
    n_uavs = draw(st.integers(2 if relay else 1, 4))
    uavs = []
    for d in range(n_uavs):
        paired = relay and d < 2
        depot = G_D0 if d == 0 else G_D1 if paired else draw(st.sampled_from([G_D0, G_D1]))
        sorties: list[Sortie] = []
        t = 0
        for j in range(draw(st.integers(1 if d == 0 or paired else 0, 2))):
            first = d == 0 and j == 0
            k0 = 0 if paired and j == 0 else t + draw(st.integers(0, 2))
            walk = [G_FIRST[depot]]
            for _ in range(draw(st.integers(1, 3)) - 1):
                walk.append(draw(st.sampled_from(G_NEIGH[walk[-1]])))
            h = draw(st.integers(0, 3))
            if first:
                eq = ("radio",) if paired else draw(st.sampled_from(FIRST_EQ))
                items: tuple[int, ...] = (GP1, GP2)
            else:
                eq = draw(st.sampled_from(ALL_EQ[:2] if paired and j == 0 else ALL_EQ))
                items = tuple(draw(st.sets(st.sampled_from([GP1, GP2]), max_size=2)))
                if len(eq) == 2 and len(items) == 2:
                    items = items[:1]
            while True:
                path = tuple(walk + [walk[-1]] * h + walk[-2::-1])
                s = Sortie(depot, k0, depot, k0 + len(path) + 1, path, eq, items,
                           ((GP1, k0 + 1), (GP2, k0 + 1)) if first else ())
                if sortie_energy(inst, s) <= inst.battery or (h == 0 and len(walk) == 1):
                    break
                if h:
                    h -= 1
                else:
                    walk.pop()
            if s.end_epoch > T - 1:
                break
            sorties.append(s)
            t = s.end_epoch
        uavs.append(UavSchedule(depot, tuple(sorties)))
    plan = Plan(inst.name, inst.content_hash, tuple(uavs))
    seed = draw(st.integers(0, 2**32 - 1))
    return with_random_service(inst, plan, np.random.default_rng(seed))


def with_random_service(inst: Instance, plan: Plan, rng: np.random.Generator) -> Plan:
    """Random μ and τ for ``plan``, feasible by construction (constraints 3, 8-12)."""
    T, D = inst.n_epochs, plan.n_uavs
    loc = np.zeros((D, T), dtype=np.int64)
    radio = np.zeros((D, T), dtype=bool)
    camera = np.zeros((D, T), dtype=bool)
    for d, u in enumerate(plan.uavs):  # the generator's sorties all leave and land at one depot
        loc[d] = u.start
        for s in u.sorties:
            for k in s.airborne_epochs:
                loc[d, k] = s.location(k)
                radio[d, k] = "radio" in s.equipment
                camera[d, k] = "camera" in s.equipment
    q, sd, ground = inst.quality, inst.data_per_work, inst.ground_rate
    service: list[Service] = []
    transfers: list[Transfer] = []
    for k in range(T):
        mu: dict[int, np.ndarray] = {}
        for d in range(D):
            if inst.is_depot[loc[d, k]] or not radio[d, k]:
                continue  # without a radio no data can leave, and s(m) > 0
            m = rng.uniform(0, 1, size=(2, inst.n_zones)) * (rng.uniform(size=(2, 1)) < 0.8)
            m *= q[loc[d, k]] > 0
            if not camera[d, k]:
                m[1] = 0
            for i in range(2):
                if m[i].sum() > 1:
                    m[i] /= m[i].sum()
            mu[d] = m

        def gen(d: int) -> float:
            return float((mu[d] * q[loc[d, k]] * sd[:, None]).sum())  # noqa: B023

        direct = [d for d in mu if ground[loc[d, k]] > 0]
        helped: dict[int, int] = {}  # helper -> the UAV at a location without ground network
        for f in [d for d in mu if ground[loc[d, k]] == 0]:
            free = [h for h in direct if h not in helped
                    and inst.link_rate[loc[f, k], loc[h, k]] > 0]
            if free:
                helped[free[0]] = f
            else:
                del mu[f]
        for h in direct:
            f = helped.get(h, -1)
            shares = [mu[h][0].sum() + (gen(h) + (gen(f) if f >= 0 else 0.0)) / ground[loc[h, k]]]
            if f >= 0:
                shares.append(mu[f][0].sum() + gen(f) / inst.link_rate[loc[f, k], loc[h, k]])
            c = 1.0 / max(1.0, *shares)  # scales every share of the pair by c
            mu[h] *= c
            if f >= 0:
                mu[f] *= c
        for d in mu:
            for i, name in enumerate(("coverage", "monitoring")):
                for z in np.flatnonzero(mu[d][i] > 0):
                    service.append(Service(d, k, name, int(z), float(mu[d][i, z])))
        for h in direct:
            f = helped.get(h, -1)
            for x, r, rate, amount in (
                (h, OMEGA, ground[loc[h, k]], gen(h) + (gen(f) if f >= 0 else 0.0)),
                *(((f, h, inst.link_rate[loc[f, k], loc[h, k]], gen(f)),) if f >= 0 else ()),
            ):
                if amount > 0:
                    transfers.append(Transfer(k, x, r, float(amount)))
                    service.append(Service(x, k, "relay", -1, float(amount / rate)))
    return dataclasses.replace(plan, service=tuple(service), transfers=tuple(transfers))


#: random valid plans, a third of them with relaying guaranteed
PLANS = st.one_of(grid_plans(), grid_plans(), grid_plans(relay=True))


def scale_epoch(plan: Plan, k: int, c: float, uav: int | None = None) -> Plan:
    """Scale every μ and τ of epoch k (of one UAV if given) by c."""

    def s(e: Service) -> Service:
        hit = e.epoch == k and (uav is None or e.uav == uav)
        return dataclasses.replace(e, value=e.value * c) if hit else e

    def t(x: Transfer) -> Transfer:
        hit = x.epoch == k and (uav is None or x.sender == uav)
        return dataclasses.replace(x, amount=x.amount * c) if hit else x

    return map_transfers(map_service(plan, s), t)


def airborne(plan: Plan) -> list[tuple[int, int, int, int]]:
    """(uav, sortie index, path index, epoch) of every airborne epoch."""
    return [(d, j, i, s.start_epoch + 1 + i) for d, u in enumerate(plan.uavs)
            for j, s in enumerate(u.sorties) for i in range(len(s.path))]


@PROPS
@given(plan=PLANS)
def test_prop_random_valid_plans_are_accepted(plan: Plan) -> None:
    rep = check(grid(), plan)
    assert rep.feasible, rep.summary()
    assert rep.deliveries_served == 2
    assert rep.sorties == sum(len(u.sorties) for u in plan.uavs)
    for d, u in enumerate(plan.uavs):  # on landing: a full battery minus the sortie's energy
        for s in u.sorties:
            assert rep.battery[d, s.end_epoch] == pytest.approx(
                grid().battery - sortie_energy(grid(), s))
    assert rep.energy_used == pytest.approx(
        sum(sortie_energy(grid(), s) for _, s in plan.sorties()))


@PROPS
@given(plan=PLANS, k=st.integers(0, G_T - 1), c=st.floats(0.0, 1.0),
       pick=st.integers(0, 100))
def test_prop_scaling_down_keeps_feasibility(plan: Plan, k: int, c: float, pick: int) -> None:
    inst = grid()
    assert check(inst, scale_epoch(plan, k, c)).feasible
    # one UAV-epoch that neither relays nor is relayed for
    lone = sorted({(x.sender, x.epoch) for x in plan.transfers if x.receiver == OMEGA}
                  - {(x.sender, x.epoch) for x in plan.transfers if x.receiver != OMEGA}
                  - {(x.receiver, x.epoch) for x in plan.transfers if x.receiver != OMEGA})
    assume(lone)
    d, kk = lone[pick % len(lone)]
    rep = check(inst, scale_epoch(plan, kk, c, uav=d))
    assert rep.feasible, rep.summary()


@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000))
def test_prop_far_move_is_caught(plan: Plan, pick: int) -> None:
    spots = airborne(plan)
    d, j, i, k = spots[pick % len(spots)]
    path = list(plan.uavs[d].sorties[j].path)
    path[i] = G_F
    rep = check(grid(), set_sortie(plan, d, j, path=tuple(path)))
    assert (d, k) in at(rep.violations, "1")


@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000))
def test_prop_dropped_transfer_is_caught(plan: Plan, pick: int) -> None:
    assume(plan.transfers)
    i = pick % len(plan.transfers)
    t = plan.transfers[i]
    assume(t.amount > 1e-5)
    rep = check(grid(), dataclasses.replace(plan, transfers=plan.transfers[:i]
                                            + plan.transfers[i + 1:]))
    hits = at(rep.violations, "11")
    assert (t.sender, t.epoch) in hits or (t.receiver, t.epoch) in hits


@PROPS
@given(plan=PLANS, which=st.sampled_from([GP1, GP2]))
def test_prop_removed_delivery_is_caught(plan: Plan, which: int) -> None:
    for d, u in enumerate(plan.uavs):
        for j, s in enumerate(u.sorties):
            plan = set_sortie(plan, d, j, items=tuple(p for p in s.items if p != which),
                              serves=())
    rep = check(grid(), plan)
    assert "7" in rep.kinds and rep.deliveries_served == 1


@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000))
def test_prop_added_weight_is_caught(plan: Plan, pick: int) -> None:
    sorties = plan.sorties()
    d, s = sorties[pick % len(sorties)]
    j = plan.uavs[d].sorties.index(s)
    heavy = set_sortie(plan, d, j, equipment=("radio", "camera"), items=(GP1, GP2))
    rep = check(grid(), heavy)
    hits = at(rep.violations, "4")
    assert any(u == d and e is not None and e <= s.start_epoch for u, e in hits)


@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000))
def test_prop_lengthened_hover_is_caught(plan: Plan, pick: int) -> None:
    """Hover at one path location until the battery cannot bring the UAV back."""
    inst = grid()
    plan = dataclasses.replace(plan, service=(), transfers=())  # μ = τ = 0 is always valid
    d, j, i, _ = airborne(plan)[pick % len(airborne(plan))]
    s = plan.uavs[d].sorties[j]
    at_l = s.path[i]
    hover = float(inst.e0[at_l, at_l] + inst.e1[at_l, at_l] * s.load(inst))
    n = int((inst.battery - sortie_energy(inst, s)) // hover) + 1
    path = s.path[:i + 1] + (at_l,) * n + s.path[i + 1:]
    longer = dataclasses.replace(s, path=path, end_epoch=s.end_epoch + n)
    assume(longer.end_epoch <= inst.n_epochs - 1)
    assert sortie_energy(inst, longer) > inst.battery
    # later sorties of that UAV are dropped so that the longer one fits
    plan = set_uav(plan, d, sorties=(*plan.uavs[d].sorties[:j], longer))
    rep = check(inst, plan)
    assert rep.kinds == {"6"}, rep.summary()
    ((u, k),) = at(rep.violations, "6")
    assert u == d and k is not None and longer.start_epoch < k <= longer.end_epoch


@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000))
def test_prop_missing_equipment_is_caught(plan: Plan, pick: int) -> None:
    work = [e for e in plan.service if e.value > 1e-5]
    assume(work)
    e = work[pick % len(work)]
    item = "camera" if e.mission == "monitoring" else "radio"
    rep0 = check(grid(), plan)
    d = e.uav
    j = next(j for j, s in enumerate(plan.uavs[d].sorties)
             if s.start_epoch < e.epoch < s.end_epoch)
    s = plan.uavs[d].sorties[j]
    assert rep0.location[d, e.epoch] == s.location(e.epoch)
    rep = check(grid(), set_sortie(plan, d, j,
                                   equipment=tuple(x for x in s.equipment if x != item)))
    assert (d, e.epoch) in at(rep.violations, "8")


@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000), extra=st.floats(1e-3, 0.3))
def test_prop_radio_overbooked_is_caught(plan: Plan, pick: int, extra: float) -> None:
    spots = [(d, k) for d, j, i, k in airborne(plan)]
    d, k = spots[pick % len(spots)]
    share = sum(e.value for e in plan.service if (e.uav, e.epoch) == (d, k)
                and e.mission != "monitoring")
    rep = check(grid(), add_service(plan, Service(d, k, "relay", -1, 1 - share + extra)))
    assert (d, k) in at(rep.violations, "9")
    assert rep.kinds <= {"9", "8", "domain"}


@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000), frac=st.floats(0.0, 0.9))
def test_prop_relay_short_is_caught(plan: Plan, pick: int, frac: float) -> None:
    relays = [e for e in plan.service if e.mission == "relay" and e.value > 1e-3]
    assume(relays)
    r = relays[pick % len(relays)]
    plan = map_service(plan, lambda e: dataclasses.replace(e, value=e.value * frac)
                       if e == r else e)
    rep = check(grid(), plan)
    assert rep.kinds == {"12"}, rep.summary()
    assert (r.uav, r.epoch) in at(rep.violations, "12")


@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000))
def test_prop_negative_mu_is_caught(plan: Plan, pick: int) -> None:
    assume(plan.service)
    e = plan.service[pick % len(plan.service)]
    rep = check(grid(), add_service(plan, dataclasses.replace(e, value=-e.value - 0.01)))
    assert (e.uav, e.epoch) in at(rep.violations, "domain")


@PROPS
@given(plan=PLANS)
def test_prop_full_policy_is_enforced(plan: Plan) -> None:
    lacking = {d for d, u in enumerate(plan.uavs) for s in u.sorties
               if s.path and tuple(s.equipment) != ("radio", "camera")}
    rep = check(grid(), dataclasses.replace(plan, policy="full"))
    assert {d for d, _ in at(rep.violations, "policy")} == lacking
    assert rep.kinds <= {"policy"}


# =========================================================================== speed
@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000))
def test_prop_start_away_from_a_depot_is_caught(plan: Plan, pick: int) -> None:
    # Caught as 2 (not at a depot in epoch 0), or as 1 when a sortie departs from a depot in
    # epoch 0 (the UAV would be at A and at the depot at once).
    d = pick % plan.n_uavs
    rep = check(grid(), set_uav(plan, d, start=G_A))
    assert (d, 0) in at(rep.violations, "2") | at(rep.violations, "1")


@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000), v=st.floats(1e-3, 0.5))
def test_prop_service_on_the_ground_is_caught(plan: Plan, pick: int, v: float) -> None:
    inst = grid()
    view = check(inst, plan).location
    grounded = [(d, k) for d in range(plan.n_uavs) for k in range(G_T)
                if inst.is_depot[view[d, k]]]
    d, k = grounded[pick % len(grounded)]
    rep = check(inst, add_service(plan, Service(d, k, "relay", -1, v)))
    # 8 as well when the grounded UAV has no radio on board: a second, separate fault.
    assert rep.kinds <= {"3", "8"} and (d, k) in at(rep.violations, "3")


@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000))
def test_prop_payload_change_in_the_air_is_caught(plan: Plan, pick: int) -> None:
    # Split a sortie at an airborne epoch into two, the second with other equipment: the UAV
    # "lands" at a non-depot location and changes its payload there.
    long = [(d, j) for d, u in enumerate(plan.uavs) for j, s in enumerate(u.sorties)
            if len(s.path) >= 2]
    assume(long)
    d, j = long[pick % len(long)]
    s = plan.uavs[d].sorties[j]
    i = 1 + pick % (len(s.path) - 1)  # split after path[i - 1], at epoch k
    k = s.start_epoch + i
    other = ("camera",) if "camera" not in s.equipment else ("radio",)
    first = dataclasses.replace(s, end_depot=s.path[i - 1], end_epoch=k, path=s.path[:i - 1],
                                serves=tuple((p, e) for p, e in s.serves if e < k))
    second = dataclasses.replace(s, start_depot=s.path[i - 1], start_epoch=k,
                                 path=s.path[i:], equipment=other,
                                 serves=tuple((p, e) for p, e in s.serves if e > k))
    sorties = list(plan.uavs[d].sorties)
    sorties[j:j + 1] = [first, second]
    rep = check(grid(), set_uav(plan, d, sorties=tuple(sorties)))
    assert (d, k) in at(rep.violations, "5")


@PROPS
@given(plan=PLANS, pick=st.integers(0, 1000))
def test_prop_fixed_classes_are_enforced(plan: Plan, pick: int) -> None:
    # Give every UAV the class of its first sortie's equipment; UAVs whose sorties all carry it
    # are then valid under `fixed`, and changing one sortie's equipment breaks the policy.
    inst = grid()
    same = [d for d, u in enumerate(plan.uavs)
            if u.sorties and len({s.equipment for s in u.sorties}) == 1]
    assume(same)
    classes = {}
    uavs = []
    for u in plan.uavs:
        eq = u.sorties[0].equipment if u.sorties else ()
        name = "+".join(eq) or "none"
        classes[name] = UavClass(name, eq)
        uavs.append(dataclasses.replace(u, uav_class=name))
    fixed_plan = dataclasses.replace(plan, policy="fixed", uavs=tuple(uavs),
                                     classes=tuple(classes.values()))
    if all(d in same for d in range(plan.n_uavs) if plan.uavs[d].sorties):
        assert check(inst, fixed_plan).feasible
    d = same[pick % len(same)]
    s = fixed_plan.uavs[d].sorties[0]
    other = ("radio",) if s.equipment != ("radio",) else ("radio", "camera")
    rep = check(inst, set_sortie(fixed_plan, d, 0, equipment=other))
    assert "policy" in rep.kinds and any(v.uav == d for v in rep.violations
                                         if v.constraint == "policy")


def big_instance(rng: np.random.Generator, L: int = 40, Z: int = 50, T: int = 20) -> Instance:
    xy = rng.uniform(0, 8, size=(L, 2))
    xy[:4] = [[0, 0], [8, 0], [0, 8], [8, 8]]
    return parse({
        "format": "uavdecomp-instance/1", "name": "big",
        "epochs": {"count": T, "minutes": 10}, "objective": {"horizon": 10},
        "locations": [{"name": f"l{i}", "x": float(x), "y": float(y)}
                      for i, (x, y) in enumerate(xy)],
        "depots": ["l0", "l1", "l2", "l3"],
        "zones": [{"name": f"z{i}", "x": 1.0, "y": 1.0} for i in range(Z)],
        "fleet": {"empty_weight": 4.0, "capacity": 2.5, "battery": 200.0, "max_move_km": 2.0,
                  "default_uavs": 15},
        "equipment": {"radio": 1.0, "camera": 1.0},
        "deliveries": [{"name": f"p{i}", "kind": "blood", "location": f"l{5 + i}",
                        "window": [2, 8], "weight": 0.5} for i in range(20)],
        "missions": {"coverage": {"data_per_work": 0.2}, "monitoring": {"data_per_work": 0.5}},
        "demand": {m: rng.uniform(0, 1, size=(Z, T)).tolist()
                   for m in ("coverage", "monitoring")},
        "quality": {m: rng.uniform(0, 1, size=(L, Z)).tolist()
                    for m in ("coverage", "monitoring")},
        "links": {"uav": rng.uniform(0, 3, size=(L, L)).tolist(),
                  "ground": rng.uniform(0, 3, size=L).tolist()},
        "energy": {"model": "paper", "parameters": {"hover_km": 0.5}},
    })


def test_large_plan_checks_fast() -> None:
    rng = np.random.default_rng(7)
    inst = big_instance(rng)
    T, Z, D = inst.n_epochs, inst.n_zones, 15
    uavs, service, transfers = [], [], []
    for d in range(D):
        path = tuple(int(v) for v in rng.integers(4, 40, size=T - 2))
        uavs.append(UavSchedule(0, (Sortie(0, 0, 0, T - 1, path, ("radio", "camera"),
                                           (d,)),)))
        for k in range(1, T - 1):
            for m in ("coverage", "monitoring"):
                service += [Service(d, k, m, z, float(v))
                            for z, v in enumerate(rng.uniform(0, 0.05, Z))]
            service.append(Service(d, k, "relay", -1, 0.3))
            transfers += [Transfer(k, d, (d + 1) % D, 0.1), Transfer(k, d, OMEGA, 0.2)]
    plan = Plan(inst.name, inst.content_hash, tuple(uavs), tuple(service), tuple(transfers))
    t0 = time.perf_counter()
    rep = check(inst, plan)
    elapsed = time.perf_counter() - t0
    assert len(plan.service) > 25000
    assert not rep.feasible and rep.to_dict()["violations"]
    rep.summary()
    assert elapsed < 1.0
