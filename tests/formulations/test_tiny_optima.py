"""The hand-optimal plans of the tiny instances: the checker accepts them with the derived values.

The derivations are in :mod:`tests.tiny`; the solvers' tests assert that they reach these optima.
"""

from __future__ import annotations

import pytest

import instances
from formulations.check import check
from formulations.plan import plan_from_dict
from tests.tiny import TINY, assert_hand_optimum, instance_doc, plan_doc

CASES = [(name, n) for name, (_, by_n) in sorted(TINY.items()) for n, v in by_n.items()
         if v[3] is not None]


@pytest.mark.parametrize(("name", "uavs"), CASES)
def test_hand_optimal_plan_has_the_derived_value(name: str, uavs: int) -> None:
    inst = instances.parse(instance_doc(name))
    plan = plan_from_dict(plan_doc(name, uavs, inst.content_hash), inst)
    report = check(inst, plan)
    assert_hand_optimum(report, name, uavs, 1e-9)
    assert report.deliveries_served == inst.n_deliveries


def test_delivery_energy_is_what_the_derivation_says() -> None:
    # Pack alone over four 1-km legs: 4 · 3.125 · 4.5 = 56.25 Wh of the 60 Wh battery; with the
    # radio too (5.5 kg) it would be 68.75 Wh, which is why one UAV cannot cover and deliver.
    inst = instances.parse(instance_doc("tiny-delivery"))
    plan = plan_from_dict(plan_doc("tiny-delivery", 1, inst.content_hash), inst)
    report = check(inst, plan)
    assert report.energy_used == pytest.approx(56.25)
    assert report.battery[0, 3] == pytest.approx(60 - 3 * 14.0625)
    sortie = plan.uavs[0].sorties[0]
    assert sortie.energy(inst) == pytest.approx(56.25)
    heavier = type(sortie)(sortie.start_depot, sortie.start_epoch, sortie.end_depot,
                           sortie.end_epoch, sortie.path, ("radio",), sortie.items, sortie.serves)
    assert heavier.energy(inst) == pytest.approx(68.75) and heavier.energy(inst) > inst.battery


def test_every_empty_battery_is_reported() -> None:
    # Two D-A-D sorties on tiny-delivery with radio and pack but E = 20 Wh: each 2-leg sortie
    # needs 2 · 17.1875 = 34.375 Wh, so both batteries run out, on their second leg.
    doc = instance_doc("tiny-delivery")
    doc["fleet"]["battery"] = 20.0
    inst = instances.parse(doc)
    pd = plan_doc("tiny-delivery", 1, inst.content_hash)
    s = pd["uavs"][0]["sorties"][0]
    pd["uavs"][0]["sorties"] = [
        dict(s, path=["A"], depart=0, land=2, equipment=["radio"], serves=[]),
        dict(s, path=["A"], depart=2, land=4, equipment=["radio"], serves=[]),
    ]
    report = check(inst, plan_from_dict(pd, inst))
    assert [(v.uav, v.epoch) for v in report.violations if v.constraint == "6"] == [(0, 2),
                                                                                   (0, 4)]
    assert report.battery[0, 2] == pytest.approx(20 - 2 * 17.1875)
