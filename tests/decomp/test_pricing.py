"""Pricing: the node LP against HiGHS, the labeling against hand derivations and brute force."""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np
import pytest
from scipy.optimize import linprog

import instances
from decomp.duals import Duals
from decomp.pricing import ALL_EQUIPMENT_SETS, labeling, node_value, price, solve_node, t_hat
from decomp.pricing.node_value import TIE_BREAK
from tests.tiny import instance_doc


# ------------------------------------------------------------------------------------ node LP
def _node_lp(gamma: Any, n: Any, q: Any, s: Any, that: float, radio: bool, camera: bool,
             tb: float) -> float:
    """The node LP of DECOMPOSITION.md written out for linprog: variables μ(m, z) and ρ."""
    Z = q.shape[1]
    keys = [(m, z) for m in (0, 1) for z in range(Z)]
    nv = len(keys)
    c = np.zeros(nv + 1)
    ub = []
    for i, (m, z) in enumerate(keys):
        c[i] = -(gamma[m, z] + tb) * q[m, z]
        ok = q[m, z] > 0 and n[m, z] > 0 and (radio if m == 0 else camera)
        ub.append(min(1.0, n[m, z] / q[m, z]) if ok else 0.0)
    radio_row = [1.0 if m == 0 else 0.0 for m, _ in keys] + [1.0]
    camera_row = [1.0 if m == 1 else 0.0 for m, _ in keys] + [0.0]
    offload = [s[m] * q[m, z] for m, z in keys] + [-that]
    res = linprog(c, A_ub=np.array([radio_row, camera_row, offload]), b_ub=[1.0, 1.0, 0.0],
                  bounds=[(0, u) for u in ub] + [(0, 1.0 if radio else 0.0)], method="highs")
    assert res.status == 0
    return float(-res.fun)


def test_node_value_matches_linprog() -> None:
    rng = np.random.default_rng(1)
    for _ in range(1500):
        Z = int(rng.integers(1, 8))
        gamma = rng.random((2, Z)) * (rng.random((2, Z)) < 0.7)
        if rng.random() < 0.3:  # ties
            gamma = np.round(gamma * 3) / 3
        n = rng.random((2, Z)) * 2 * (rng.random((2, Z)) < 0.8)
        q = rng.random((2, Z)) * 2 * (rng.random((2, Z)) < 0.8)
        s = rng.random(2) * 3 * (rng.random(2) < 0.7)
        that = float(rng.random() * 2 * (rng.random() < 0.8))
        radio, camera = bool(rng.random() < 0.7), bool(rng.random() < 0.7)
        # A visible tie-break weight, so that HiGHS's tolerances do not hide it.
        tb = float(rng.choice([0.0, 1e-3, 0.1]))
        nv = solve_node(gamma, n, q, s, that, radio, camera, tb)
        assert nv.objective == pytest.approx(_node_lp(gamma, n, q, s, that, radio, camera, tb),
                                             abs=1e-9)
        # The solution is feasible and its value is Σ γ q μ.
        cov = sum(v for (m, _), v in nv.mu.items() if m == 0)
        mon = sum(v for (m, _), v in nv.mu.items() if m == 1)
        data = sum(s[m] * q[m, z] * v for (m, z), v in nv.mu.items())
        assert cov + nv.rho <= 1 + 1e-9 and mon <= 1 + 1e-9
        assert data <= that * nv.rho + 1e-9
        assert all(0 <= v <= min(1, n[m, z] / q[m, z]) + 1e-12 for (m, z), v in nv.mu.items())
        assert nv.value == pytest.approx(sum(gamma[m, z] * q[m, z] * v
                                             for (m, z), v in nv.mu.items()), abs=1e-12)
        if not radio:
            assert cov == 0 and nv.rho == 0
        if not camera:
            assert mon == 0


def test_node_value_default_tie_break_serves_with_zero_duals() -> None:
    inst = instances.parse(instance_doc("tiny-hover"))
    nv = node_value(inst, 1, 1, ("radio",), np.zeros((2, 1)))
    assert nv.value == 0 and nv.mu == {(0, 0): 1.0} and nv.capacity == [(0, 0, 1.0)]
    assert node_value(inst, 1, 1, ("camera",), np.ones((2, 1))).mu == {}


def test_t_hat_is_optimistic_rate() -> None:
    inst = instances.parse(instance_doc("tiny-relay"))
    assert t_hat(inst, 1) == 0.5 and t_hat(inst, 2) == 1.0 and t_hat(inst, 0) == 0.0


# ------------------------------------------------------------------------------- helpers
def _check_columns(inst: instances.Instance, duals: Duals, res: labeling.PricingResult) -> None:
    """Every column: reduced cost = label reward, energy ≤ E, a valid sortie."""
    assert len(res.columns) == len(res.reduced_costs)
    for col, rc in zip(res.columns, res.reduced_costs):
        s = col.sortie
        assert col.reduced_cost(inst, duals) == pytest.approx(rc, abs=1e-9)
        assert rc > 0
        assert col.energy == pytest.approx(s.energy(inst), abs=1e-9)
        assert col.energy <= inst.battery + 1e-9
        assert s.load(inst) <= inst.capacity + 1e-12
        assert len(s.path) == s.end_epoch - s.start_epoch - 1 >= 1
        assert s.end_epoch <= inst.n_epochs - 1
        assert inst.is_depot[s.start_depot] and inst.is_depot[s.end_depot]
        assert not any(inst.is_depot[loc] for loc in s.path)
        locs = s.locations()
        assert all(inst.can_move[a, b] for a, b in zip(locs[:-1], locs[1:]))
        assert tuple(sorted(p for p, _ in s.serves)) == s.items == col.covers
        for p, k in s.serves:
            assert s.location(k) == inst.delivery_target[p]
            assert inst.delivery_start[p] <= k <= inst.delivery_end[p]
            assert s.start_epoch < k < s.end_epoch
        for k, m, z, a in col.capacity:
            assert s.start_epoch < k < s.end_epoch
            assert 0 < a <= inst.demand[k, m, z] + 1e-12


def _omega(duals: Duals, k: int, loc: int, inst: instances.Instance) -> tuple[float, float,
                                                                          float | None]:
    """``(tie_break, ω, t(l, Ω))`` of the node LP at ``(k, l)``: the offload dual λ there
    enters as ``ω + λ`` on the data and ``λ·t̃(l)`` on the radio (:meth:`Duals.node_omega`,
    written out again here)."""
    lam = 0.0 if duals.offload is None else float(duals.offload[k, loc])
    omega = duals.omega_at(k)
    if lam == 0.0:
        return TIE_BREAK, omega, None
    out = max(float(inst.link_rate[loc, m]) for m in range(inst.n_locations) if m != loc)
    return TIE_BREAK, omega + lam, lam * out / (omega + lam)


def _turn_reward(duals: Duals, k: int, three: Sequence[int]) -> float:
    """The reward of class 0 for being at ``three`` in epochs ``k − 1``, ``k``, ``k + 1``."""
    l1, l2, l3 = three
    return (duals.turn or {}).get((0, k, l1, l2, l3), 0.0)


def _brute_force(inst: instances.Instance, duals: Duals) -> dict[tuple[int, int], float]:
    """Best reduced cost per (k0, k1) over all paths × equipment sets × pack subsets."""
    T = inst.n_epochs
    air = [loc for loc in range(inst.n_locations) if not inst.is_depot[loc]]
    dep = {int(b): i for i, b in enumerate(inst.depots)}
    psi = duals.flow[0]
    best: dict[tuple[int, int], float] = {}
    for Q in ALL_EQUIPMENT_SETS:
        wq = sum(inst.equipment_weight[e] for e in Q)
        for b0, b1 in itertools.product(dep, dep):
            for k0 in range(T):
                for k1 in range(k0 + 2, T):
                    for path in itertools.product(air, repeat=k1 - k0 - 1):
                        locs = (b0, *path, b1)
                        if not all(inst.can_move[a, b] for a, b in zip(locs[:-1], locs[1:])):
                            continue
                        nodes = sum(node_value(inst, k0 + 1 + i, loc, Q, duals.service[k0 + 1 + i],
                                               *_omega(duals, k0 + 1 + i, loc, inst)).value
                                    for i, loc in enumerate(path))
                        reach = [p for p in range(inst.n_deliveries)
                                 if any(loc == inst.delivery_target[p] and inst.delivery_start[p]
                                        <= k0 + 1 + i <= inst.delivery_end[p]
                                        for i, loc in enumerate(path))]
                        for r in range(len(reach) + 1):
                            for sub in itertools.combinations(reach, r):
                                w = wq + sum(inst.delivery_weight[p] for p in sub)
                                e = sum(inst.move_energy(a, b, w)
                                        for a, b in zip(locs[:-1], locs[1:]))
                                if w > inst.capacity + 1e-12 or e > inst.battery + 1e-9:
                                    continue
                                v = (nodes + sum(duals.delivery[p] for p in sub)
                                     + psi[dep[b0], k0] - psi[dep[b1], k1]
                                     + sum(_turn_reward(duals, k0 + i, locs[i - 1:i + 2])
                                           for i in range(1, len(locs) - 1)))
                                best[(k0, k1)] = max(best.get((k0, k1), -np.inf), v)
    return best


def _assert_exact(inst: instances.Instance, duals: Duals) -> labeling.PricingResult:
    """The labeling's best reduced cost per (k0, k1) is the brute force's, and its columns are
    valid sorties with the reduced cost it claims; returns the labeling's result."""
    res = price(inst, duals)
    bf = _brute_force(inst, duals)
    assert res.best_by_interval.keys() == bf.keys()
    for key, v in bf.items():
        assert res.best_by_interval[key] == pytest.approx(v, abs=1e-9), key
    _check_columns(inst, duals, res)
    return res


def _brute_doc() -> dict[str, Any]:
    """Two depots D, E on a line D A B E, two zones with data, two packs, T = 6."""
    rng = np.random.default_rng(7)
    doc = instance_doc("tiny-delivery")
    T, Z = 6, 2
    doc["name"] = "tiny-brute"
    doc["epochs"]["count"] = T
    doc["locations"].append({"name": "E", "x": 3.0, "y": 0.0})
    doc["depots"] = ["D", "E"]
    doc["fleet"]["battery"] = 80.0
    doc["zones"] = [{"name": f"z{j}", "x": 1.0 + j, "y": 0.5} for j in range(Z)]
    doc["deliveries"] = [
        {"name": "p0", "kind": "blood", "location": "B", "window": [2, 3], "weight": 0.5},
        {"name": "p1", "kind": "medicine", "location": "A", "window": [1, 4], "weight": 0.5},
    ]
    doc["missions"] = {"coverage": {"data_per_work": 0.5}, "monitoring": {"data_per_work": 1.0}}
    doc["demand"] = {m: np.round(rng.random((Z, T)), 3).tolist()
                     for m in ("coverage", "monitoring")}
    q = {m: np.round(rng.random((4, Z)) * 1.5, 3) for m in ("coverage", "monitoring")}
    for m in q:
        q[m][[0, 3]] = 0.0
    doc["quality"] = {m: v.tolist() for m, v in q.items()}
    uav = np.zeros((4, 4))
    uav[2, 1] = 0.4
    doc["links"] = {"uav": uav.tolist(), "ground": [0.0, 0.7, 0.0, 0.0]}
    return doc


def _random_duals(inst: instances.Instance, rng: np.random.Generator) -> Duals:
    d = Duals.zeros(inst)
    mask = rng.random(d.service.shape) < 0.6
    return Duals(rng.random(d.service.shape) * mask, d.window,
                 rng.random(d.delivery.shape) * (rng.random(d.delivery.shape) < 0.7),
                 rng.normal(0.0, 0.5, d.flow.shape), d.fleet)


# ------------------------------------------------------------------------------ hand cases
def test_tiny_hover_by_hand() -> None:
    # γ = 1 at (k = 1, 2, coverage, z0), ψ = 0. Only A sees z0 (q = 1, n = 1), so a radio UAV
    # at A earns 1 per epoch: D A A D (0 -> 3) earns 2; D A D (0 -> 2 or 1 -> 3) earns 1.
    # Energy of D A A D with the radio: 39.0625 Wh.
    inst = instances.parse(instance_doc("tiny-hover"))
    duals = Duals.zeros(inst)
    duals.service[1, 0, 0] = duals.service[2, 0, 0] = 1.0
    res = price(inst, duals)
    assert res.best_by_interval == pytest.approx({(0, 2): 1.0, (0, 3): 2.0, (1, 3): 1.0},
                                                 abs=1e-12)
    best = res.columns[0]
    assert best.sortie.path == (1, 1) and best.sortie.equipment == ("radio",)
    assert best.energy == pytest.approx(39.0625)
    assert res.reduced_costs[0] == pytest.approx(2.0, abs=1e-12)
    _check_columns(inst, duals, res)


def test_zero_duals_give_served_work() -> None:
    # All duals 0: every sortie has reduced cost 0, so none is returned by default; asked for
    # all, ties go to the most served work: D A A D with the radio serves q·μ = 1 + 1.
    inst = instances.parse(instance_doc("tiny-hover"))
    duals = Duals.zeros(inst)
    assert price(inst, duals).columns == []
    res = price(inst, duals, min_reduced_cost=-np.inf)
    best03 = [c for c in res.columns if (c.sortie.start_epoch, c.sortie.end_epoch) == (0, 3)]
    assert {c.sortie.equipment for c in best03} == {Q for Q in ALL_EQUIPMENT_SETS}
    radio = next(c for c in best03 if c.sortie.equipment == ("radio",))
    assert radio.sortie.path == (1, 1) and radio.capacity == ((1, 0, 0, 1.0), (2, 0, 0, 1.0))
    assert all(rc == 0 for rc in res.reduced_costs)


@pytest.mark.parametrize("alpha,expected", [(1.0, 1.0), (0.2, 0.3)])
def test_tiny_delivery_by_hand(alpha: float, expected: float) -> None:
    # γ = 0.1 at coverage z0 in epochs 1..3, α_p0 = alpha. The pack forces D A B A D (0 -> 4);
    # with the radio it needs 68.75 Wh > 60 (the pack's energy is paid retroactively), so the
    # carrier flies the pack alone: alpha + 0.1 (coverage at A? no radio -> 0) = alpha.
    # The radio-only D A A A D earns 0.3. Best (0, 4): max(alpha, 0.3).
    inst = instances.parse(instance_doc("tiny-delivery"))
    duals = Duals.zeros(inst)
    duals.service[1:4, 0, 0] = 0.1
    duals.delivery[0] = alpha
    res = price(inst, duals)
    assert res.best_by_interval[(0, 4)] == pytest.approx(expected, abs=1e-12)
    top = res.columns[0]
    if alpha == 1.0:
        assert top.covers == (0,) and top.sortie.equipment == () and top.sortie.path == (1, 2, 1)
    else:
        assert top.covers == () and top.sortie.equipment == ("radio",)
    _check_columns(inst, duals, res)


def test_tiny_relay_by_hand() -> None:
    # γ = 1 at (k = 1, 2, monitoring, z0), ψ(D, 0) = 0.3, ψ(D, 3) = 0.1. At A with radio and
    # camera, t̂(A) = max(t(A,Ω) = 0, t(A,R) = 0.5) = 0.5: μ ≤ 0.5 ρ and ρ ≤ 1 give μ = 0.5,
    # worth 0.5 per epoch. D A A D: 0.5 + 0.5 + 0.3 − 0.1 = 1.2. Camera alone cannot offload: 0.
    inst = instances.parse(instance_doc("tiny-relay"))
    duals = Duals.zeros(inst)
    duals.service[1:3, 1, 0] = 1.0
    duals.flow[0, 0, 0], duals.flow[0, 0, 3] = 0.3, 0.1
    res = price(inst, duals)
    assert res.best_by_interval[(0, 3)] == pytest.approx(1.2, abs=1e-12)
    top = res.columns[0]
    assert top.sortie.equipment == ("radio", "camera") and top.sortie.path == (1, 1)
    assert top.capacity == ((1, 1, 0, 0.5), (2, 1, 0, 0.5))
    cam = price(inst, duals, equipment_sets=[("camera",)])
    assert cam.best_by_interval[(0, 3)] == pytest.approx(0.2, abs=1e-12)
    _check_columns(inst, duals, res)


# ----------------------------------------------------------------------------- brute force
@pytest.mark.parametrize("name", ["tiny-delivery", "tiny-relay", "brute"])
def test_labeling_matches_brute_force(name: str) -> None:
    doc = _brute_doc() if name == "brute" else instance_doc(name)
    inst = instances.parse(doc)
    rng = np.random.default_rng(abs(hash(name)) % 1000)
    for _ in range(6 if name == "brute" else 10):
        duals = _random_duals(inst, rng)
        res = _assert_exact(inst, duals)
        # The heuristic never claims more than the exact value.
        heur = price(inst, duals, max_labels=1)
        assert not heur.exact
        for key, v in heur.best_by_interval.items():
            assert v <= res.best_by_interval[key] + 1e-9


# ------------------------------------------------------------------------------- dominance
def _dominance_doc() -> dict[str, Any]:
    """D A B X Y with tables: D A X Y D is cheap at no load (E0) but heavy per kg (E1); D B X Y D
    the other way round. The pack (0.5 kg, α = 5) is at Y in epoch 3, after the routes meet at X."""
    doc = instance_doc("tiny-hover")
    doc["name"] = "tiny-dominance"
    doc["epochs"]["count"] = 5
    doc["locations"] = [{"name": n, "x": x, "y": 0.0}
                        for n, x in (("D", 0.0), ("A", 0.2), ("B", 0.4), ("X", 0.6), ("Y", 0.8))]
    doc["fleet"]["battery"] = 50.0
    doc["demand"] = {"coverage": [[0.0] * 5], "monitoring": [[0.0] * 5]}
    doc["quality"] = {"coverage": [[0.0]] * 5, "monitoring": [[0.0]] * 5}
    doc["links"] = {"uav": [[0.0] * 5 for _ in range(5)], "ground": [0.0] * 5}
    doc["deliveries"] = [{"name": "p0", "kind": "blood", "location": "Y", "window": [3, 3],
                          "weight": 0.5}]
    e0 = np.full((5, 5), 1000.0)
    e1 = np.full((5, 5), 1000.0)
    e0[0, 0] = e1[0, 0] = 0.0
    D, A, B, X, Y = range(5)
    for (a, b), (c0, c1) in {(D, A): (10.0, 100.0), (D, B): (30.0, 1.0), (A, X): (1.0, 1.0),
                             (B, X): (1.0, 1.0), (X, Y): (1.0, 1.0), (Y, D): (1.0, 1.0)}.items():
        e0[a, b], e1[a, b] = c0, c1
    doc["energy"] = {"model": "tables", "e0": e0.tolist(), "e1": e1.tolist()}
    return doc


def test_dominance_needs_e1(monkeypatch: pytest.MonkeyPatch) -> None:
    # No equipment (Q = ()), so the load is the pack alone. At (2, X): via A, R = 0, E0 = 11,
    # E1 = 101; via B, R = 0, E0 = 31, E1 = 2. With the pack (w = 0.5) at Y: via A
    # 12 + 102·0.5 + back = 63 + 1.5 > 50 Wh; via B 33 + 4·0.5 = 35 Wh ≤ 50, worth α = 5.
    # Best (0, 4) = 5. Without E1 in the rule the label via B is dominated (same R, E0 11 < 31,
    # same C) and the optimum is lost: only the empty D A X Y D (worth 0) remains.
    inst = instances.parse(_dominance_doc())
    duals = Duals.zeros(inst)
    duals.delivery[0] = 5.0
    res = price(inst, duals, equipment_sets=[()])
    assert res.best_by_interval[(0, 4)] == pytest.approx(5.0)
    assert res.columns[0].sortie.path == (2, 3, 4)
    assert res.columns[0].energy == pytest.approx(35.0)
    _check_columns(inst, duals, res)
    monkeypatch.setattr(labeling, "DOMINANCE_USES_E1", False)
    weak = price(inst, duals, equipment_sets=[()])
    assert weak.best_by_interval[(0, 4)] == pytest.approx(0.0)


# ------------------------------------------------------------------------------------ turns
def _random_turns(inst: instances.Instance, duals: Duals, rng: np.random.Generator,
                  share: float = 0.3) -> Duals:
    """``duals`` with rewards of both signs on a random share of the turns (k, l1, l2, l3)."""
    air = [loc for loc in range(inst.n_locations) if not inst.is_depot[loc]]
    turn = {}
    for k in range(1, inst.n_epochs - 1):
        for l2 in air:
            for l1 in range(inst.n_locations):
                for l3 in range(inst.n_locations):
                    if rng.random() < share:
                        turn[0, k, l1, l2, l3] = float(rng.normal(0.0, 0.5))
    return Duals(duals.service, duals.window, duals.delivery, duals.flow, duals.fleet,
                 duals.omega, turn=turn)


@pytest.mark.parametrize("name", ["tiny-delivery", "brute"])
def test_labeling_with_turn_rewards_matches_brute_force(name: str) -> None:
    doc = _brute_doc() if name == "brute" else instance_doc(name)
    inst = instances.parse(doc)
    rng = np.random.default_rng(11)
    for _ in range(6):
        duals = _random_turns(inst, _random_duals(inst, rng), rng)
        _assert_exact(inst, duals)


def test_turn_rewards_need_dominance_by_the_previous_location(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # Labels at a node with turn rewards that came from different locations have different
    # futures; comparing them anyway (the plain rule) loses optima the brute force finds.
    inst = instances.parse(_brute_doc())
    rng = np.random.default_rng(11)
    cases = []
    for _ in range(6):
        duals = _random_turns(inst, _random_duals(inst, rng), rng)
        cases.append((duals, _brute_force(inst, duals)))
    plain = labeling._Pricer._insert

    def unsafe(bucket: list[labeling.Label], lab: labeling.Label,
               by_prev: bool = False) -> None:
        plain(bucket, lab, False)

    monkeypatch.setattr(labeling._Pricer, "_insert", staticmethod(unsafe))
    lost = 0
    for duals, bf in cases:
        res = price(inst, duals)
        lost += sum(res.best_by_interval.get(key, -np.inf) < v - 1e-9 for key, v in bf.items())
    assert lost > 0


# ---------------------------------------------------------------------------------- offload
def test_labeling_with_offload_duals_matches_brute_force() -> None:
    # B (no ground link, linked to A at 0.4) is where the offload row's dual λ(k, B) acts:
    # data made there pays ω + λ, a radio there earns λ·t̃(B) less λ·t̃(B) per unit of
    # coverage time.
    inst = instances.parse(_brute_doc())
    b = inst.location_names.index("B")
    assert inst.ground_rate[b] == 0 and not inst.is_depot[b]
    rng = np.random.default_rng(3)
    for _ in range(6):
        d = _random_duals(inst, rng)
        off = np.zeros((inst.n_epochs, inst.n_locations))
        off[:, b] = rng.random(inst.n_epochs) * (rng.random(inst.n_epochs) < 0.7)
        duals = dataclasses.replace(d, omega=rng.random(inst.n_epochs) * 0.5, offload=off)
        _assert_exact(inst, duals)
