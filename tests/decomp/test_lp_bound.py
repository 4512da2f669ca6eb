"""Column generation on the master LP: converged bounds are never below the compact optima."""

from __future__ import annotations

import pytest

import instances
from decomp.lp_bound import lp_bound
from decomp.solve import SolveParams, solve
from tests.formulations.optima import SF_MICRO_HASH, SF_MICRO_OPTIMUM
from tests.tiny import TINY, instance_doc

CASES = [(name, n) for name, (_, by_n) in sorted(TINY.items()) for n in by_n]


@pytest.mark.parametrize(("name", "uavs"), CASES)
def test_tiny_bound_is_valid(name: str, uavs: int) -> None:
    inst = instances.parse(instance_doc(name))
    optimum = TINY[name][1][uavs][2]
    res = lp_bound(inst, uavs)
    assert res.status == "converged"
    assert res.upper_bound is not None and res.lp_value is not None
    # the bound carries the tie-break slack 2·max q·1e-9·(T−2) per UAV (generation._bound)
    assert res.upper_bound == pytest.approx(res.lp_value, abs=1e-7)
    assert res.upper_bound >= res.lp_value
    assert res.upper_bound >= optimum - 1e-6
    # every bound along the way was valid too
    assert all(it.upper_bound is None or it.upper_bound >= optimum - 1e-6
               for it in res.iterations)


def test_hover_bound_is_tight() -> None:
    # One UAV, one zone: the LP cannot beat the integer optimum 0.5005 (MODEL: y <= n per epoch,
    # epochs 0 and 3 grounded).
    res = lp_bound(instances.parse(instance_doc("tiny-hover")), 1)
    assert res.upper_bound == pytest.approx(0.5005, abs=1e-6)


def test_unservable_delivery_is_infeasible() -> None:
    doc = instance_doc("tiny-delivery")
    doc["fleet"]["battery"] = 50.0  # the pack alone needs 56.25 Wh
    res = lp_bound(instances.parse(doc), 1)
    assert res.status == "infeasible" and res.uncovered == [0]


@pytest.mark.parametrize(("battery", "J"), [
    (68.74, 0.0),                  # just below the threshold of the paid return leg
    (68.75, 1 / 3 + 0.001 * 0.4),  # exactly at it
    (51.5625, None),               # the literal reading's threshold (free return): infeasible
])
def test_a_delivery_just_reachable_before_the_return(battery: float, J: float | None) -> None:
    # tiny-delivery with 1 UAV, as tests/formulations/test_compact_resolutions.py derives it
    # by hand (MODEL 3.6): the pack is due at B in epoch 2, so the route D A B A D is forced;
    # with the radio too its four legs need 4 · 17.1875 = 68.75 Wh, the pack alone 56.25. A
    # pricing that let the leg into the depot go free would price the radio sortie at 51.5625
    # Wh and 68.74 Wh and give a bound of 1/3 where the optimum is 0 (below 56.25 Wh, no
    # plan at all)
    doc = instance_doc("tiny-delivery")
    doc["fleet"]["battery"] = battery
    inst = instances.parse(doc)
    res = lp_bound(inst, 1)
    if J is None:
        assert res.status == "infeasible" and res.uncovered == [0]
        return
    assert res.status == "converged" and res.upper_bound is not None
    assert res.upper_bound == pytest.approx(J, abs=1e-6)
    # and the whole solve proves that optimum with a checked plan
    r = solve(inst, 1, params=SolveParams(integer_time_limit=20, bp_node_limit=10))
    assert r.status == "optimal" and r.objective == pytest.approx(J, abs=1e-6)
    assert r.report is not None and r.report.feasible


@pytest.mark.parametrize("uavs", sorted(SF_MICRO_OPTIMUM))
def test_sf_micro_bound_is_valid(uavs: int) -> None:
    # Measured: 2 UAVs converge to 0.40505 (35 iterations, 2.6 s), 3 UAVs to 0.59552 (84, 5.7 s),
    # above the optima 0.34680 and 0.56622.
    inst = instances.load("sf-micro")
    assert inst.content_hash == SF_MICRO_HASH
    res = lp_bound(inst, uavs)
    assert res.status == "converged"
    assert res.upper_bound is not None and res.upper_bound >= SF_MICRO_OPTIMUM[uavs] - 1e-6
