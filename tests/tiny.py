"""Tiny hand-made instances whose optima are derived by hand (the derivations are below).

Every instance uses the paper's energy (ε = 3.125 Wh/km/kg, W = 4 kg, hover-equivalent
h = 0.5 km): an airborne epoch from l1 to l2 costs ``3.125 · max(v, 0.5) · (4 + load)`` Wh.
Each entry of :data:`TINY` gives the instance document and, per fleet size, the optimal
(θ, φ by mission, J) and one optimal plan document.
"""

from __future__ import annotations

import copy
from typing import Any


def _base(name: str, T: int, H: int, locs: list[tuple[str, float, float]], zones: int,
          battery: float = 200.0, move: float = 1.1) -> dict[str, Any]:
    L = len(locs)
    return {
        "format": "uavdecomp-instance/1",
        "name": name,
        "epochs": {"count": T, "minutes": 10},
        "objective": {"horizon": H, "tie_break": 0.001},
        "locations": [{"name": n, "x": x, "y": y} for n, x, y in locs],
        "depots": ["D"],
        "zones": [{"name": f"z{j}", "x": 1.0, "y": 0.5} for j in range(zones)],
        "fleet": {"empty_weight": 4, "capacity": 2.5, "battery": battery, "max_move_km": move,
                  "default_uavs": 1},
        "equipment": {"radio": 1.0, "camera": 1.0},
        "deliveries": [],
        "missions": {"coverage": {"data_per_work": 0.0}, "monitoring": {"data_per_work": 0.0}},
        "demand": {"coverage": [[0.0] * T for _ in range(zones)],
                   "monitoring": [[0.0] * T for _ in range(zones)]},
        "quality": {"coverage": [[0.0] * zones for _ in range(L)],
                    "monitoring": [[0.0] * zones for _ in range(L)]},
        "links": {"uav": [[0.0] * L for _ in range(L)], "ground": [0.0] * L},
        "energy": {"model": "paper", "parameters": {"epsilon": 3.125, "hover_km": 0.5}},
    }


def _plan(name: str, uavs: list[dict[str, Any]], service: list[dict[str, Any]],
          transfers: list[dict[str, Any]] | None = None, policy: str = "flexible"
          ) -> dict[str, Any]:
    # The hash is filled in by :func:`plan_doc`, which knows the parsed instance.
    return {"format": "uavdecomp-plan/1", "instance": {"name": name, "hash": ""},
            "method": "hand", "policy": policy, "uavs": uavs, "service": service,
            "transfers": transfers or []}


def _sortie(path: list[str], depart: int, equipment: list[str], items: list[str] | None = None,
            serves: list[tuple[str, int]] | None = None) -> dict[str, Any]:
    return {"from": "D", "depart": depart, "to": "D", "land": depart + len(path) + 1,
            "path": path, "equipment": equipment, "items": items or [],
            "serves": [{"delivery": p, "epoch": k} for p, k in (serves or [])]}


# --------------------------------------------------------------------------- hover
# D(0,0) depot, A(1,0), B(0,1); zone z0 covered from A only, q = 1, coverage demand 1 in
# every epoch, no data (s = 0). T = 4, H = 1: windows k = 1, 2, 3 over [k-1, k].
# A UAV is grounded at epochs 0 and 3, so service happens at most in epochs 1 and 2, and at
# most n = 1 per epoch. Best: D(0) A(1) A(2) D(3) with μ = 1 at epochs 1, 2: y = (0, 1, 1, 0).
# σ(1) = 1/2, σ(2) = 2/2, σ(3) = 1/2, so θ = 1/2; φ = 2/4. J = 0.5 + 0.001 · 0.5 = 0.5005.
# A second UAV cannot add: the need caps y at 1 per epoch. Energy with the radio (5 kg):
# 15.625 (D→A, 1 km) + 7.8125 (hover, 0.5 km) + 15.625 (A→D) = 39.0625 Wh.
def _hover() -> dict[str, Any]:
    doc = _base("tiny-hover", 4, 1, [("D", 0, 0), ("A", 1, 0), ("B", 0, 1)], 1)
    doc["demand"]["coverage"] = [[1.0, 1.0, 1.0, 1.0]]
    doc["quality"]["coverage"][1][0] = 1.0
    return doc


HOVER_PLAN = _plan(
    "tiny-hover",
    [{"start": "D", "sorties": [_sortie(["A", "A"], 0, ["radio"])]}],
    [{"uav": 0, "epoch": 1, "mission": "coverage", "zone": "z0", "value": 1.0},
     {"uav": 0, "epoch": 2, "mission": "coverage", "zone": "z0", "value": 1.0}],
)


# --------------------------------------------------------------------------- delivery
# D(0,0) depot, A(1,0), B(2,0), V = 1.1 (D-B is not one move); E = 60 Wh. A blood pack
# (0.5 kg) is due at B in epoch 2 exactly; zone z0 covered from A only (q = 1), coverage
# demand 1 per epoch, no data. T = 5, H = 2: windows k = 2, 3, 4 over [k-2, k].
# Being at B at epoch 2 and at a depot at epoch 4 forces D(0) A(1) B(2) A(3) D(4): four 1-km
# legs. With radio and pack (5.5 kg) they cost 4 · 17.1875 = 68.75 Wh > 60, so the carrier
# flies the pack alone (4.5 kg: 4 · 14.0625 = 56.25 Wh) and does no coverage.
# 1 UAV: θ = 0, φ = 0, J = 0. (If the leg into the depot were free, as in the paper's
# literal [eq:b-consumption], 3 · 17.1875 = 51.56 Wh would fit and θ would be 1/3.)
# 2 UAVs: the second flies the radio D(0) A(1) A(2) A(3) D(4): 15.625 + 2 · 7.8125 +
# 15.625 = 46.875 Wh, y = 1 at epochs 1, 2, 3. σ(2) = 2/3, σ(3) = 3/3, σ(4) = 2/3, θ = 2/3
# (epochs 0 and 4 are grounded, so no window [0..2] or [2..4] can reach more than 2/3);
# φ = 3/5; J = 2/3 + 0.001 · 0.6 = 0.6672666...
def _delivery() -> dict[str, Any]:
    doc = _base("tiny-delivery", 5, 2, [("D", 0, 0), ("A", 1, 0), ("B", 2, 0)], 1,
                battery=60.0)
    doc["deliveries"] = [{"name": "p0", "kind": "blood", "location": "B", "window": [2, 2],
                          "weight": 0.5}]
    doc["demand"]["coverage"] = [[1.0] * 5]
    doc["quality"]["coverage"][1][0] = 1.0
    return doc


DELIVERY_PLAN_1 = _plan(
    "tiny-delivery",
    [{"start": "D", "sorties": [_sortie(["A", "B", "A"], 0, [], ["p0"], [("p0", 2)])]}],
    [],
)
DELIVERY_PLAN_2 = _plan(
    "tiny-delivery",
    [{"start": "D", "sorties": [_sortie(["A", "B", "A"], 0, [], ["p0"], [("p0", 2)])]},
     {"start": "D", "sorties": [_sortie(["A", "A", "A"], 0, ["radio"])]}],
    [{"uav": 1, "epoch": k, "mission": "coverage", "zone": "z0", "value": 1.0}
     for k in (1, 2, 3)],
)


# --------------------------------------------------------------------------- relay
# D(0,0) depot, A(1,0), R(0,1). Zone z0 needs monitoring (n = 1 per epoch), seen from A only
# (q = 1), s(monitoring) = 1. The ground network is down at A and up at R (t(R,Ω) = 1);
# the only UAV link is A→R with t = 0.5. T = 4, H = 1 as in tiny-hover.
# 1 UAV: its video cannot leave A (no link to Ω there, nobody to relay), so μ = 0: J = 0.
# 2 UAVs: one at A with camera and radio, one at R with a radio, epochs 1 and 2. The camera
# UAV sends all it makes to R: μ_mon · 1 · 1 = τ(A→R) ≤ 0.5 · ρ_A ≤ 0.5, so y ≤ 0.5 per
# epoch; the relay sends it on, τ(R→Ω) = 0.5 = 1 · ρ_R with ρ_R = 0.5. y = (0, .5, .5, 0):
# σ(1) = 0.25, σ(2) = 0.5, σ(3) = 0.25, θ = 0.25, φ = 1/4, J = 0.25 + 0.001 · 0.25 = 0.25025.
def _relay() -> dict[str, Any]:
    doc = _base("tiny-relay", 4, 1, [("D", 0, 0), ("A", 1, 0), ("R", 0, 1)], 1)
    doc["demand"]["monitoring"] = [[1.0] * 4]
    doc["quality"]["monitoring"][1][0] = 1.0
    doc["missions"]["monitoring"]["data_per_work"] = 1.0
    doc["links"]["uav"][1][2] = 0.5
    doc["links"]["ground"] = [0.0, 0.0, 1.0]
    return doc


RELAY_PLAN_2 = _plan(
    "tiny-relay",
    [{"start": "D", "sorties": [_sortie(["A", "A"], 0, ["radio", "camera"])]},
     {"start": "D", "sorties": [_sortie(["R", "R"], 0, ["radio"])]}],
    [s for k in (1, 2) for s in (
        {"uav": 0, "epoch": k, "mission": "monitoring", "zone": "z0", "value": 0.5},
        {"uav": 0, "epoch": k, "mission": "relay", "value": 1.0},
        {"uav": 1, "epoch": k, "mission": "relay", "value": 0.5},
    )],
    [t for k in (1, 2) for t in (
        {"epoch": k, "from": 0, "to": 1, "amount": 0.5},
        {"epoch": k, "from": 1, "to": "omega", "amount": 0.5},
    )],
)


# --------------------------------------------------------------------------- relay, two hops
# As tiny-relay, with the relay two hops away: D(0,0) depot, A(1,0), R1(0,1), R2(-1,0), all one
# move from D. z0 needs monitoring (n = 1 per epoch), seen from A only (q = 1), s = 1. The ground
# network is up at R2 only (t(R2,Ω) = 1); the UAV links are A→R1 and R1→R2, t = 0.5 each.
# 1 or 2 UAVs: no UAV chain reaches R2 from A, so nothing made at A can be sent: J = 0.
# 3 UAVs: camera + radio at A, radios at R1 and R2, epochs 1 and 2. τ(A→R1) ≤ 0.5·ρ_A ≤ 0.5,
# R1 forwards it, τ(R1→R2)/0.5 ≤ ρ_R1 ≤ 1, and R2 sends it on: y = 0.5 per epoch, the same
# numbers as tiny-relay with 2 UAVs: θ = 0.25, φ = 1/4, J = 0.25025.
def _relay2() -> dict[str, Any]:
    doc = _base("tiny-relay2", 4, 1, [("D", 0, 0), ("A", 1, 0), ("R1", 0, 1), ("R2", -1, 0)],
                1)
    doc["demand"]["monitoring"] = [[1.0] * 4]
    doc["quality"]["monitoring"][1][0] = 1.0
    doc["missions"]["monitoring"]["data_per_work"] = 1.0
    doc["links"]["uav"][1][2] = 0.5
    doc["links"]["uav"][2][3] = 0.5
    doc["links"]["ground"] = [0.0, 0.0, 0.0, 1.0]
    return doc


RELAY2_PLAN_3 = _plan(
    "tiny-relay2",
    [{"start": "D", "sorties": [_sortie(["A", "A"], 0, ["radio", "camera"])]},
     {"start": "D", "sorties": [_sortie(["R1", "R1"], 0, ["radio"])]},
     {"start": "D", "sorties": [_sortie(["R2", "R2"], 0, ["radio"])]}],
    [s for k in (1, 2) for s in (
        {"uav": 0, "epoch": k, "mission": "monitoring", "zone": "z0", "value": 0.5},
        {"uav": 0, "epoch": k, "mission": "relay", "value": 1.0},
        {"uav": 1, "epoch": k, "mission": "relay", "value": 1.0},
        {"uav": 2, "epoch": k, "mission": "relay", "value": 0.5},
    )],
    [t for k in (1, 2) for t in (
        {"epoch": k, "from": 0, "to": 1, "amount": 0.5},
        {"epoch": k, "from": 1, "to": 2, "amount": 0.5},
        {"epoch": k, "from": 2, "to": "omega", "amount": 0.5},
    )],
)

#: name -> (instance document, {uavs: (theta, phi by mission, J, plan document or None)})
TINY: dict[str, tuple[dict[str, Any], dict[int, tuple[float, dict[str, float | None], float,
                                                        dict[str, Any] | None]]]] = {
    "tiny-hover": (_hover(), {
        1: (0.5, {"coverage": 0.5, "monitoring": None}, 0.5005, HOVER_PLAN),
        2: (0.5, {"coverage": 0.5, "monitoring": None}, 0.5005, None),
    }),
    "tiny-delivery": (_delivery(), {
        1: (0.0, {"coverage": 0.0, "monitoring": None}, 0.0, DELIVERY_PLAN_1),
        2: (2 / 3, {"coverage": 0.6, "monitoring": None}, 2 / 3 + 0.0006, DELIVERY_PLAN_2),
    }),
    "tiny-relay": (_relay(), {
        1: (0.0, {"coverage": None, "monitoring": 0.0}, 0.0, None),
        2: (0.25, {"coverage": None, "monitoring": 0.25}, 0.25025, RELAY_PLAN_2),
    }),
    "tiny-relay2": (_relay2(), {
        2: (0.0, {"coverage": None, "monitoring": 0.0}, 0.0, None),
        3: (0.25, {"coverage": None, "monitoring": 0.25}, 0.25025, RELAY2_PLAN_3),
    }),
}


def instance_doc(name: str) -> dict[str, Any]:
    """A fresh copy of the tiny instance document ``name``."""
    return copy.deepcopy(TINY[name][0])


def plan_doc(name: str, uavs: int, content_hash: str) -> dict[str, Any]:
    """A fresh copy of the hand-optimal plan of ``name`` for ``uavs`` UAVs."""
    plan = TINY[name][1][uavs][3]
    assert plan is not None
    doc = copy.deepcopy(plan)
    doc["instance"]["hash"] = content_hash
    return doc


def assert_hand_optimum(report: Any, name: str, uavs: int, abs_tol: float) -> None:
    """The checker's report equals the hand-derived θ, φ and J of ``name`` for ``uavs``."""
    import pytest

    theta, phi, J, _ = TINY[name][1][uavs]
    assert report.feasible, report.summary()
    assert report.theta == pytest.approx(theta, abs=abs_tol)
    assert report.objective == pytest.approx(J, abs=abs_tol)
    for m, v in phi.items():
        assert report.phi[m] is None if v is None else report.phi[m] == pytest.approx(
            v, abs=abs_tol)
