"""Tests of the compact MILP ``formulations.compact`` on hand-solved tiny instances.

``line``: a depot D and two locations A (1 km east) and B (2 km east), V = 1.2 km, so the only
moves are D-A and A-B (and staying). T = 5 (epochs 0..4), one zone z1 served by coverage from A
only (q = 1), demand n = 1 in every epoch, no monitoring demand (the mission is left out of J),
s(coverage) = 1, the ground network up at A only (t(A, Ω) = 4), no UAV-UAV links, one blood pack
(0.5 kg) due at B in epoch 2 exactly. Paper energy (ε = 3.125, W = 4, hover h = 0.5 km):
e0(D,A) = e0(A,B) = 12.5 Wh, e1 = 3.125 Wh/kg per 1 km leg.

``relay``: the same line without deliveries, coverage from B only (q = 1), ground only at A
(t = 4), UAV links A-B at 4 (none at the same location), H = 2.
"""

from __future__ import annotations

import copy
from functools import cache
from typing import Any

import pytest

from formulations.check import check
from formulations.compact import build_compact, solve_compact
from instances import Instance, parse

TIE = 0.01


def line_doc(battery: float = 100.0, horizon: int = 1) -> dict[str, Any]:
    T = 5
    return {
        "format": "uavdecomp-instance/1",
        "name": "line",
        "epochs": {"count": T, "minutes": 10},
        "objective": {"horizon": horizon, "tie_break": TIE},
        "locations": [
            {"name": "D", "x": 0.0, "y": 0.0},
            {"name": "A", "x": 1.0, "y": 0.0},
            {"name": "B", "x": 2.0, "y": 0.0},
        ],
        "depots": ["D"],
        "zones": [{"name": "z1", "x": 1.0, "y": 0.2}],
        "fleet": {"empty_weight": 4.0, "capacity": 2.5, "battery": battery,
                  "max_move_km": 1.2, "default_uavs": 1},
        "equipment": {"radio": 1.0, "camera": 1.0},
        "deliveries": [
            {"name": "blood-B", "kind": "blood", "location": "B", "window": [2, 2],
             "weight": 0.5},
        ],
        "missions": {"coverage": {"data_per_work": 1.0}, "monitoring": {"data_per_work": 1.0}},
        "demand": {"coverage": [[1.0] * T], "monitoring": [[0.0] * T]},
        "quality": {"coverage": [[0.0], [1.0], [0.0]], "monitoring": [[0.0], [0.0], [0.0]]},
        "links": {"uav": [[0.0] * 3] * 3, "ground": [10.0, 4.0, 0.0]},
        "energy": {"model": "paper", "parameters": {"hover_km": 0.5}},
    }


@cache
def line(battery: float = 100.0) -> Instance:
    return parse(line_doc(battery))


@cache
def relay() -> Instance:
    doc = copy.deepcopy(line_doc(horizon=2))
    doc["name"] = "relay"
    doc["deliveries"] = []
    doc["quality"]["coverage"] = [[0.0], [0.0], [1.0]]
    doc["links"]["uav"] = [[0.0, 0.0, 0.0], [0.0, 0.0, 4.0], [0.0, 4.0, 0.0]]
    return parse(doc)


def assert_checked(inst: Instance, res: Any) -> None:
    assert res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(res.objective, abs=1e-6)


def test_line_one_uav() -> None:
    # The delivery forces D(0) A(1) B(2) A(3) D(4): B is 2 km from D, so epoch 2 at B needs A in
    # epochs 1 and 3. Service happens at A in epochs 1 and 3 only. The UAV's own data (s q μ = μ)
    # must go to Ω from A at rate 4, using radio time μ/4 (MODEL 3.12), so μ + μ/4 <= 1 (3.9):
    # μ = 0.8, y(1) = y(3) = 0.8, y(2) = 0. Windows (H = 1) {0,1}, {1,2}, {2,3}, {3,4} with
    # N = 2: σ = 0.4 each, θ = 0.4; φ = 1.6 / 5 = 0.32; J = 0.4 + 0.01 * 0.32 = 0.4032.
    # Energy with radio and pack (1.5 kg): 4 legs of 12.5 + 3.125 * 1.5 = 17.1875 Wh, 68.75 <= 100.
    inst = line()
    res = solve_compact(inst, 1)
    assert res.status == "optimal"
    assert res.objective == pytest.approx(0.4 + TIE * 0.32, abs=1e-6)
    assert res.bound == pytest.approx(res.objective, abs=1e-6)
    assert_checked(inst, res)
    assert res.plan is not None
    (s,) = res.plan.uavs[0].sorties
    assert s.path == (1, 2, 1) and s.items == (0,) and s.serves == ((0, 2),)


def test_line_energy_binds() -> None:
    # E = 60: the forced route with the radio needs 68.75 Wh, without it (pack only, 0.5 kg)
    # 4 * (12.5 + 1.5625) = 56.25 Wh: the UAV must fly without radio, so nothing is served, J = 0.
    inst = line(60.0)
    res = solve_compact(inst, 1)
    assert res.status == "optimal"
    assert res.objective == pytest.approx(0.0, abs=1e-9)
    assert_checked(inst, res)
    assert res.plan is not None
    assert res.plan.uavs[0].sorties[0].equipment == ()


def test_line_infeasible() -> None:
    # E = 50 < 56.25: the delivery cannot be made with the pack on board; E = 45 < 50: even the
    # empty route does not fit. Both times the pruning names the delivery and the battery
    # before SCIP starts.
    for battery in (50.0, 45.0):
        res = solve_compact(line(battery), 1)
        assert res.status == "infeasible" and res.plan is None
        assert "blood-B" in res.message and "battery" in res.message


def test_line_full_policy() -> None:
    # Policy full adds the camera (2.5 kg in all): 4 * (12.5 + 3.125 * 2.5) = 81.25 <= 100, same J.
    inst = line()
    res = solve_compact(inst, 1, policy="full")
    assert res.objective == pytest.approx(0.4 + TIE * 0.32, abs=1e-6)
    assert_checked(inst, res)
    assert res.plan is not None
    assert res.plan.uavs[0].sorties[0].equipment == ("radio", "camera")


@pytest.mark.parametrize("symmetry", [True, False, "scip"])
def test_line_two_uavs_symmetry(symmetry: bool | str) -> None:
    # One UAV must be at B in epoch 2 (route forced as above); the other hovers at A in 1..3.
    # Epochs 1 and 3: two UAVs at A, the need n = 1 binds: y = 1; epoch 2: one UAV, y = 0.8.
    # σ = (0 + 1)/2, (1 + 0.8)/2, (0.8 + 1)/2, (1 + 0)/2: θ = 0.5; φ = 2.8/5 = 0.56;
    # J = 0.5 + 0.01 * 0.56 = 0.5056.
    inst = line()
    res = solve_compact(inst, 2, symmetry=symmetry)
    assert res.status == "optimal"
    assert res.objective == pytest.approx(0.5 + TIE * 0.56, abs=1e-6)
    assert_checked(inst, res)


@pytest.mark.parametrize("symmetry", [True, False])
def test_relay(symmetry: bool | str) -> None:
    # B (the only place serving z1) is reachable in epoch 2 only, and has no ground network.
    # One UAV alone cannot offload its data: J = 0. With two, one at B relays via the other at A:
    # the sender uses μ/4 of its radio for the link, μ + μ/4 <= 1 gives μ = 0.8; the receiver
    # forwards 0.8 to Ω using 0.2 of its radio. Windows (H = 2) {0,1,2}, {1,2,3}, {2,3,4}, N = 3:
    # θ = 0.8/3; φ = 0.8/5 = 0.16; J = 0.8/3 + 0.01 * 0.16.
    inst = relay()
    one = solve_compact(inst, 1)
    assert one.objective == pytest.approx(0.0, abs=1e-9)
    res = solve_compact(inst, 2, symmetry=symmetry)
    assert res.status == "optimal"
    assert res.objective == pytest.approx(0.8 / 3 + TIE * 0.16, abs=1e-6)
    assert_checked(inst, res)
    assert res.plan is not None
    assert any(t.receiver >= 0 for t in res.plan.transfers)


def test_warm_start_and_names() -> None:
    inst = line()
    first = solve_compact(inst, 2)
    again = solve_compact(inst, 2, warm_start=first.plan, symmetry=False)
    assert again.objective == pytest.approx(first.objective, abs=1e-6)
    cm = build_compact(inst, 1)
    names = {c.name.split("[")[0] for c in cm.model.getConss()}
    for num in ("c01", "c02", "c04", "c05", "c06", "c07", "c08_09", "c10", "c11", "c12"):
        assert any(n.startswith(num) for n in names), num


def test_fixed_policy() -> None:
    # A radio-only UAV does what the flexible optimum does (J = 0.4032); a camera-only UAV
    # cannot cover (no radio), J = 0; the plan names the class.
    from formulations.plan import UavClass

    inst = line()
    radio = UavClass("radio", ("radio",))
    res = solve_compact(inst, 1, policy="fixed", classes=[(radio, 1)])
    assert res.objective == pytest.approx(0.4 + TIE * 0.32, abs=1e-6)
    assert_checked(inst, res)
    assert res.plan is not None
    assert res.plan.uavs[0].uav_class == "radio"
    cam = UavClass("camera", ("camera",))
    res = solve_compact(inst, 1, policy="fixed", classes=[(cam, 1)])
    assert res.objective == pytest.approx(0.0, abs=1e-9)
    assert_checked(inst, res)


def test_no_bound_when_scip_solved_no_lp() -> None:
    # half a second on sf-small: SCIP has solved no LP, its dual bound is infinite — no bound
    import instances as _inst
    from formulations.compact import solve_compact

    res = solve_compact(_inst.load("sf-small"), 6, time_limit=0.5)
    assert res.bound is None or res.bound < 10.0
