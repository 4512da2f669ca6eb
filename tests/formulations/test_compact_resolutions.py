"""The compact MILP reaches the hand-derived optima, and pins the Resolutions of MODEL.md 3.

First, every tiny instance of :mod:`tests.tiny` at every fleet size of its table: SCIP proves the
hand-derived J, and the checker accepts the plan with the same J.

Then one tiny instance per Resolution of MODEL.md section 3 (3.3, 3.6, 3.9, 3.12) on which the
paper's *literal* reading gives a different optimum. Each test pins our optimum; the comment
derives it and states the literal value. All instances use the paper's energy (ε = 3.125
Wh/km/kg, W = 4 kg, hover-equivalent h = 0.5 km), so an airborne epoch from l1 to l2 costs
``3.125 · max(v, 0.5) · (4 + load)`` Wh, and the locations D(0,0) depot, A(1,0), B(2,0) or
R(0,1) of :func:`tests.tiny._base` (V = 1.1 km: D-A, A-B and D-R are single moves).

Symmetry breaking on/off on a 2-UAV case is tested in ``test_compact.py``
(``test_line_two_uavs_symmetry``, ``test_relay``) and is not repeated here.
"""

from __future__ import annotations

from typing import Any

import pytest

import instances
from formulations.check import check
from formulations.compact import CompactResult, build_compact, solve_compact
from formulations.plan import Plan
from instances import Instance
from tests.tiny import TINY, _base, assert_hand_optimum, instance_doc

CASES = [(name, n) for name, (_, by_n) in sorted(TINY.items()) for n in sorted(by_n)]


def solve_checked(inst: Instance, n_uavs: int, **kw: Any) -> tuple[CompactResult, Plan]:
    """Solve to proven optimality and have the checker accept the plan with SCIP's J."""
    res = solve_compact(inst, n_uavs, **kw)
    assert res.status == "optimal", (res.status, res.message)
    plan = res.plan
    assert plan is not None
    rep = check(inst, plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(res.objective, abs=1e-6)
    assert res.bound == pytest.approx(res.objective, abs=1e-6)
    return res, plan


# --------------------------------------------------------------------------- tiny table
@pytest.mark.parametrize(("name", "uavs"), CASES)
def test_tiny_optimum(name: str, uavs: int) -> None:
    inst = instances.parse(instance_doc(name))
    res, plan = solve_checked(inst, uavs)
    assert res.objective == pytest.approx(TINY[name][1][uavs][2], abs=1e-6)
    rep = check(inst, plan)
    assert_hand_optimum(rep, name, uavs, 1e-6)
    assert rep.deliveries_served == inst.n_deliveries


# --------------------------------------------------------------------------- 3.6 return leg
@pytest.mark.parametrize(("battery", "J"), [
    (60.0, 0.0),                   # tiny-delivery as given
    (68.74, 0.0),                  # just below our threshold
    (68.75, 1 / 3 + 0.001 * 0.4),  # exactly our threshold
])
def test_return_leg_is_paid(battery: float, J: float) -> None:
    # tiny-delivery (see tests/tiny.py), 1 UAV: the pack is due at B in epoch 2 exactly, so the
    # route is forced, D(0) A(1) B(2) A(3) D(4), four 1-km legs. With radio and pack (1.5 kg) a
    # leg costs 3.125 · 5.5 = 17.1875 Wh, with the pack alone 3.125 · 4.5 = 14.0625 Wh.
    # Ours (MODEL 3.6, the leg into the depot is paid): 4 · 17.1875 = 68.75 Wh. Below that the
    # UAV flies the pack alone (56.25 Wh) and covers nothing: J = 0. At E = 68.75 it carries the
    # radio and covers z0 at A in epochs 1 and 3 (y = 0, 1, 0, 1, 0); H = 2, windows [0..2],
    # [1..3], [2..4] with N = 3: σ = 1/3, 2/3, 1/3, θ = 1/3; φ = 2/5; J = 1/3 + 0.001 · 0.4.
    # Literal [eq:b-consumption] (no constraint at epochs where L(d,k) is a depot, so the return
    # leg is free): 3 · 17.1875 = 51.5625 Wh suffices, and tiny-delivery as given (E = 60) would
    # have θ = 1/3, J = 1/3 + 0.0004 instead of our 0.
    doc = instance_doc("tiny-delivery")
    doc["name"] = f"tiny-delivery-E{battery:g}"
    doc["fleet"]["battery"] = battery
    inst = instances.parse(doc)
    res, plan = solve_checked(inst, 1)
    assert res.objective == pytest.approx(J, abs=1e-6)
    (s,) = plan.uavs[0].sorties
    assert s.items == (0,)
    assert s.equipment == (("radio",) if J > 0 else ())


def test_return_leg_literal_threshold_is_infeasible() -> None:
    # At the literal reading's threshold E = 51.5625 (radio and pack, free return leg) the
    # delivery is impossible for us: even the pack alone needs 4 · 14.0625 = 56.25 Wh > E.
    doc = instance_doc("tiny-delivery")
    doc["name"] = "tiny-delivery-E51.5625"
    doc["fleet"]["battery"] = 51.5625
    res = solve_compact(instances.parse(doc), 1)
    assert res.status == "infeasible" and res.plan is None


# --------------------------------------------------------------------------- 3.3 grounded depot
def grounded_doc(q_depot: float, q_a: float) -> dict[str, Any]:
    # tiny-hover with zone z0 also covered from the depot D.
    doc = instance_doc("tiny-hover")
    doc["name"] = "tiny-depot-zone"
    doc["quality"]["coverage"][0][0] = q_depot  # D
    doc["quality"]["coverage"][1][0] = q_a      # A
    return doc


def test_depot_epochs_are_grounded() -> None:
    # T = 4, H = 1, coverage demand n = 1 in every epoch, s = 0, q(D, z0) = 1, q(A, z0) = 0.5.
    # Ours (MODEL 3.3): no service at a depot. The UAV serves from A in epochs 1 and 2
    # (epochs 0 and 3 are at the depot): y = (0, .5, .5, 0); windows [0,1], [1,2], [2,3] with
    # N = 2: σ = 0.25, 0.5, 0.25, θ = 0.25; φ = 1/4; J = 0.25 + 0.001 · 0.25 = 0.25025.
    # Literal reading (a UAV at a depot may perform missions; the paper has no such rule): the
    # UAV hovers "at" D with the radio in all four epochs at zero energy, y = 1 every epoch,
    # θ = 1, φ = 1, J = 1.001.
    inst = instances.parse(grounded_doc(1.0, 0.5))
    res, plan = solve_checked(inst, 1)
    assert res.objective == pytest.approx(0.25 + 0.001 * 0.25, abs=1e-6)
    assert [s.epoch for s in plan.service] == [1, 2]  # from A, never from D
    assert [s.value for s in plan.service] == pytest.approx([1.0, 1.0], abs=1e-6)
    # no μ, ρ or τ variable exists at a depot
    cm = build_compact(inst, 1)
    assert cm.mu and all(not inst.is_depot[key[2]] for key in cm.mu)
    assert all(not inst.is_depot[key[2]] for key in cm.rho)


def test_zone_served_only_from_the_depot_gets_nothing() -> None:
    # q(D, z0) = 1 and q = 0 elsewhere: ours J = 0 (nothing can be served); literal J = 1.001.
    inst = instances.parse(grounded_doc(1.0, 0.0))
    res, plan = solve_checked(inst, 1)
    assert res.objective == pytest.approx(0.0, abs=1e-9)
    assert plan.service == ()


# --------------------------------------------------------------------------- 3.9 time sharing
def two_zones_doc(missions: tuple[str, str]) -> dict[str, Any]:
    # The tiny-hover geometry (T = 4, H = 1) with two zones z0, z1, both seen from A only with
    # q = 1 and need n = 1 in every epoch, for missions[0] and missions[1] respectively; s = 0.
    doc = _base("tiny-two-zones", 4, 1, [("D", 0, 0), ("A", 1, 0), ("B", 0, 1)], 2)
    for z, m in enumerate(missions):
        doc["demand"][m][z] = [1.0] * 4
        doc["quality"][m][1][z] = 1.0
    return doc


@pytest.mark.parametrize(("uavs", "J"), [(1, 0.25 + 0.001 * 0.25), (2, 0.5 + 0.001 * 0.5)])
def test_time_sharing_one_radio(uavs: int, J: float) -> None:
    # Coverage of z0 and z1 from A. Service only in epochs 1 and 2 (grounded at 0 and 3).
    # Ours (MODEL 3.9): one radio splits its epoch, μ(z0) + μ(z1) <= 1. For zone z the windows
    # give σ = y(1,z)/2, (y(1,z) + y(2,z))/2, y(2,z)/2, so θ = min_z min(y(1,z), y(2,z)) / 2,
    # best with μ = 1/2 for each zone in each epoch: θ = 1/4, φ = 2/8, J = 0.25 + 0.001 · 0.25.
    # Literal reading (the paper never bounds Σ μ): μ = 1 for both zones, θ = 1/2, φ = 1/2,
    # J = 0.5005 with ONE UAV. Ours needs two UAVs (one per zone) for that value.
    inst = instances.parse(two_zones_doc(("coverage", "coverage")))
    res, plan = solve_checked(inst, uavs)
    assert res.objective == pytest.approx(J, abs=1e-6)


def test_time_sharing_is_per_item() -> None:
    # Coverage of z0 and monitoring of z1 from A: the radio and the camera each have their own
    # epoch, so one UAV carrying both (2 kg; energy 18.75 + 9.375 + 18.75 Wh) serves both
    # zones fully in epochs 1 and 2: θ = 1/2 (σ = 1/2, 1, 1/2 per zone), φ = 1/2 per mission,
    # J = 0.5 + 0.001 · 0.5, the same as the literal reading.
    inst = instances.parse(two_zones_doc(("coverage", "monitoring")))
    res, plan = solve_checked(inst, 1)
    assert res.objective == pytest.approx(0.5 + 0.001 * 0.5, abs=1e-6)
    assert plan.uavs[0].sorties[0].equipment == ("radio", "camera")


# --------------------------------------------------------------------------- 3.12 relay capacity
def uplink_doc() -> dict[str, Any]:
    # The tiny-relay geometry (T = 4, H = 1): z0 covered from A only (q = 1, n = 1 in every
    # epoch), s(coverage) = 1; ground network t(A, Ω) = 0.25 and t(R, Ω) = 4; UAV link A→R at
    # t = 1.
    doc = _base("tiny-uplink", 4, 1, [("D", 0, 0), ("A", 1, 0), ("R", 0, 1)], 1)
    doc["demand"]["coverage"] = [[1.0] * 4]
    doc["quality"]["coverage"][1][0] = 1.0
    doc["missions"]["coverage"]["data_per_work"] = 1.0
    doc["links"]["ground"] = [0.0, 0.25, 4.0]
    doc["links"]["uav"][1][2] = 1.0
    return doc


def test_own_data_uses_radio_time() -> None:
    # 1 UAV at A in epochs 1 and 2. Ours (MODEL 3.12 with 3.9): its data μ·q·s goes to Ω at
    # rate t(A, Ω) and takes radio time ρ >= μ·q·s / t(A, Ω), and μ + ρ <= 1, so
    # μ <= 1 / (1 + q·s/t(A, Ω)) = 1 / (1 + 1/0.25) = 1/5. y = (0, .2, .2, 0): σ = 0.1, 0.2,
    # 0.1, θ = 0.1; φ = 0.4/4 = 0.1; J = 0.1 + 0.001 · 0.1 = 0.1001.
    # Literal [eq:max-trans] without 3.9 (μ(relay) = 1 beside μ(coverage)): only
    # τ(d, Ω) = μ <= 0.25 binds, μ = 1/4, θ = 1/8, J = 0.125125.
    inst = instances.parse(uplink_doc())
    res, plan = solve_checked(inst, 1)
    assert res.objective == pytest.approx(0.1 + 0.001 * 0.1, abs=1e-6)
    cov = [s.value for s in plan.service if s.mission == "coverage"]
    assert cov == pytest.approx([0.2, 0.2], abs=1e-6)


def test_links_share_radio_time() -> None:
    # 2 UAVs. Two UAVs at A give 2 · 1/5 = 0.4 per epoch. Better: UAV a at A sends to UAV b at
    # R. Ours (MODEL 3.12: Σ over links of τ/t <= ρ): μ = τ(a→b) + τ(a→Ω) and
    # τ(a→b)/1 + τ(a→Ω)/0.25 <= ρ = 1 - μ; the slow uplink only costs, so τ(a→Ω) = 0,
    # μ = 1 - μ, μ = 1/2; b forwards 1/2 to Ω with ρ_b = 1/8. y = (0, .5, .5, 0): θ = 0.25,
    # φ = 1/4, J = 0.25 + 0.001 · 0.25 = 0.25025.
    # Literal [eq:max-trans] (each link bounded by t·μ(relay) separately) with 3.9:
    # μ <= 1·ρ + 0.25·ρ = 1.25 (1 - μ), μ = 5/9, θ = 5/18; without 3.9: μ = 1, θ = 1/2.
    inst = instances.parse(uplink_doc())
    res, plan = solve_checked(inst, 2)
    assert res.objective == pytest.approx(0.25 + 0.001 * 0.25, abs=1e-6)
    assert any(t.receiver >= 0 for t in plan.transfers)
