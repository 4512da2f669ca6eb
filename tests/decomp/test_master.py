"""The restricted master LP: tiny-instance values, phase one, ferries, dual signs, warm starts."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

import instances
from decomp.columns import Column
from decomp.duals import Duals
from decomp.master import MasterLP, MasterSolution
from formulations.plan import Sortie
from instances import Instance
from tests.tiny import instance_doc

TOL = 1e-7


def check_duals(master: MasterLP, sol: MasterSolution) -> None:
    """Dual signs of duals.py; basic columns c̄ = 0, non-basic c̄ <= 0; highspy agrees."""
    d = sol.duals()
    assert (d.service >= -TOL).all() and (d.window >= -TOL).all()
    assert (d.delivery >= -TOL).all() and (d.fleet >= -TOL).all()
    if master.n_columns == 0:
        return
    rc = master.reduced_costs(d)
    basic = master.basic()
    assert np.all(np.abs(rc[basic]) <= TOL), rc[basic]
    assert np.all(rc[~basic] <= TOL), rc[~basic]
    np.testing.assert_allclose(master.solver_reduced_costs(), rc, atol=TOL)


def col(inst: Instance, start: str, k0: int, path: list[str], end: str,
        equipment: tuple[str, ...] = (), capacity: tuple[tuple[int, int, int, float], ...] = (),
        covers: tuple[int, ...] = (), items: tuple[int, ...] = ()) -> Column:
    ids = [inst.location_id(v) for v in path]
    sortie = Sortie(inst.location_id(start), k0, inst.location_id(end), k0 + len(path) + 1,
                    tuple(ids), equipment, items)
    load = sortie.load(inst)
    legs = list(zip([sortie.start_depot, *ids], [*ids, sortie.end_depot]))
    energy = sum(inst.move_energy(a, b, load) for a, b in legs)
    return Column(sortie, covers, capacity, energy)


@pytest.fixture
def hover() -> Instance:
    return instances.parse(instance_doc("tiny-hover"))


@pytest.fixture
def delivery() -> Instance:
    return instances.parse(instance_doc("tiny-delivery"))


def test_hover_one_uav_hand_optimum(hover: Instance) -> None:
    c = col(hover, "D", 0, ["A", "A"], "D", ("radio",), ((1, 0, 0, 1.0), (2, 0, 0, 1.0)))
    assert c.energy == pytest.approx(39.0625)
    m = MasterLP(hover, 1)
    assert m.add_columns([c]) == [0]
    sol = m.solve()
    assert sol.status == "optimal"
    assert sol.objective == pytest.approx(0.5005, abs=1e-9)
    assert sol.theta == pytest.approx(0.5)
    assert sol.x == pytest.approx([1.0])
    np.testing.assert_allclose(sol.y[:, 0, 0], [0, 1, 1, 0], atol=1e-9)
    check_duals(m, sol)


def test_hover_two_uavs_two_copies_capped_by_need(hover: Instance) -> None:
    cap = ((1, 0, 0, 1.0), (2, 0, 0, 1.0))
    c1 = col(hover, "D", 0, ["A", "A"], "D", ("radio",), cap)
    c2 = Column(c1.sortie, (), cap, c1.energy)              # an identical copy
    c3 = col(hover, "D", 0, ["A"], "D", ("radio",), ((1, 0, 0, 1.0),))
    m = MasterLP(hover, 2)
    idx = m.add_columns([c1, c2, c3])
    assert idx == [0, 0, 1]                                   # the copy is deduplicated
    sol = m.solve()
    assert sol.status == "optimal"
    assert sol.objective == pytest.approx(0.5005, abs=1e-9)   # y <= n caps the second UAV
    assert sol.y.max() <= 1.0 + 1e-9
    check_duals(m, sol)


def test_fleet_and_flow_duals_positive_when_fleet_binds(hover: Instance) -> None:
    # Two single-epoch sorties that both want the only UAV at epoch 0..2 / 1..3.
    a = col(hover, "D", 0, ["A"], "D", ("radio",), ((1, 0, 0, 1.0),))
    b = col(hover, "D", 1, ["A"], "D", ("radio",), ((2, 0, 0, 1.0),))
    m = MasterLP(hover, 1)
    m.add_columns([a])
    s1 = m.solve()
    check_duals(m, s1)
    assert s1.theta == pytest.approx(0.0)
    m.add_columns([b])
    s2 = m.solve()
    check_duals(m, s2)
    # One UAV: 'a' lands at (D, 2), 'b' starts at (D, 1): they overlap, x_a + x_b <= 1.
    assert s2.x.sum() == pytest.approx(1.0)
    assert s2.objective == pytest.approx(0.25 + 0.001 * 0.25)


def test_delivery_phase_one_then_binding_row(delivery: Instance) -> None:
    p0 = delivery.delivery_id("p0")
    radio = col(delivery, "D", 0, ["A", "A", "A"], "D", ("radio",),
                ((1, 0, 0, 1.0), (2, 0, 0, 1.0), (3, 0, 0, 1.0)))
    pack = col(delivery, "D", 0, ["A", "B", "A"], "D", (), (), (p0,), (p0,))
    assert pack.energy == pytest.approx(56.25)
    m = MasterLP(delivery, 1)
    m.add_columns([radio])
    s1 = m.solve()
    assert s1.status == "infeasible_deliveries" and s1.uncovered == (p0,)
    assert s1.objective == pytest.approx(-1.0)
    assert m.phase == 1
    check_duals(m, s1)
    # Phase-one duals price the covering sortie positive and the radio one at <= 0.
    assert pack.reduced_cost(delivery, s1.duals()) > 1e-6
    m.add_columns([pack])
    s2 = m.solve()
    assert s2.status == "optimal" and m.phase == 2
    check_duals(m, s2)
    # The only UAV must fly the pack: the delivery row binds and J = 0 (hand optimum).
    assert s2.objective == pytest.approx(0.0, abs=1e-9)
    assert s2.x == pytest.approx([0.0, 1.0])
    assert s2.duals().delivery[p0] > 1e-6
    # Without the delivery the radio sortie alone would give 2/3 + 0.0006.
    free = copy.deepcopy(instance_doc("tiny-delivery"))
    free["deliveries"] = []
    m0 = MasterLP(instances.parse(free), 1)
    m0.add_columns([col(instances.parse(free), "D", 0, ["A", "A", "A"], "D", ("radio",),
                        radio.capacity)])
    assert m0.solve().objective == pytest.approx(2 / 3 + 0.0006)


def test_delivery_two_uavs_hand_optimum(delivery: Instance) -> None:
    p0 = delivery.delivery_id("p0")
    radio = col(delivery, "D", 0, ["A", "A", "A"], "D", ("radio",),
                ((1, 0, 0, 1.0), (2, 0, 0, 1.0), (3, 0, 0, 1.0)))
    pack = col(delivery, "D", 0, ["A", "B", "A"], "D", (), (), (p0,), (p0,))
    m = MasterLP(delivery, 2)
    m.add_columns([radio, pack])
    sol = m.solve()                 # phase one reaches 0 and phase two follows in the same call
    assert sol.status == "optimal"
    assert sol.objective == pytest.approx(2 / 3 + 0.0006)
    check_duals(m, sol)


def test_relay_instance_builds_monitoring_rows() -> None:
    inst = instances.parse(instance_doc("tiny-relay"))
    c = col(inst, "D", 0, ["A", "A"], "D", ("radio", "camera"),
            ((1, 1, 0, 0.5), (2, 1, 0, 0.5)))
    r = col(inst, "D", 0, ["R", "R"], "D", ("radio",))
    m = MasterLP(inst, 2, omega_rows=False)
    m.add_columns([c, r])
    sol = m.solve()
    # Without the Ω-capacity rows the master ignores who receives the data (the columns'
    # capacity is their own claim), so two copies of the camera sortie double y: 0.5005.
    assert sol.objective == pytest.approx(0.5005)
    assert sol.y[:, 0].sum() == 0.0                    # no coverage demand: no coverage rows
    check_duals(m, sol)
    # With them, the 0.5 the camera sortie makes per epoch must fit in what radios at
    # network-up locations can send: 0.5·x_c <= 1·x_r with x_c + x_r <= 2 gives x_c = 4/3,
    # y = 2/3 in epochs 1 and 2, θ = 1/3, φ = 1/3: J = 1/3 + 0.001/3, still above 0.25025.
    m = MasterLP(inst, 2)
    m.add_columns([c, r])
    sol = m.solve()
    assert sol.objective == pytest.approx(1 / 3 + 0.001 / 3)
    assert sol.x == pytest.approx([4 / 3, 2 / 3])
    d = sol.duals()
    assert d.omega is not None and d.omega.min() >= -1e-12 and d.omega.max() > 0
    check_duals(m, sol)


# --------------------------------------------------------------------------- ferries
def two_depot_doc(gap: float) -> dict[str, Any]:
    """D1(0,0), D2(gap,0), A(0,1) near D1, B(gap,1) near D2; z0 served from A or B (q = 1).
    Coverage demand 1 in every epoch, T = 6, H = 4: windows k = 4, 5 over [k-4, k]."""
    doc = instance_doc("tiny-hover")
    T = 6
    doc["name"] = "two-depots"
    doc["epochs"]["count"] = T
    doc["objective"]["horizon"] = 4
    doc["locations"] = [{"name": "D1", "x": 0, "y": 0}, {"name": "D2", "x": gap, "y": 0},
                        {"name": "A", "x": 0, "y": 1}, {"name": "B", "x": gap, "y": 1}]
    doc["depots"] = ["D1", "D2"]
    doc["demand"] = {"coverage": [[1.0] * T], "monitoring": [[0.0] * T]}
    doc["quality"] = {"coverage": [[0.0], [0.0], [1.0], [1.0]],
                      "monitoring": [[0.0], [0.0], [0.0], [0.0]]}
    doc["links"] = {"uav": [[0.0] * 4 for _ in range(4)], "ground": [0.0] * 4}
    return doc


@pytest.mark.parametrize("gap, theta", [(1.0, 0.4), (2.0, 0.2)])
def test_ferry_arc_needed_for_the_bound(gap: float, theta: float) -> None:
    inst = instances.parse(two_depot_doc(gap))
    s1 = col(inst, "D1", 0, ["A"], "D1", ("radio",), ((1, 0, 0, 1.0),))   # lands (D1, 2)
    s2 = col(inst, "D2", 3, ["B"], "D2", ("radio",), ((4, 0, 0, 1.0),))   # starts (D2, 3)
    m = MasterLP(inst, 1)
    m.add_columns([s1, s2])
    sol = m.solve()
    check_duals(m, sol)
    assert sol.theta == pytest.approx(theta)
    assert sol.objective == pytest.approx(theta + 0.001 * sol.y.sum() / 6)
    if gap <= inst.max_move_km:
        assert len(m.ferry_arcs) == 2 * (inst.n_epochs - 1)
        assert m.ferry_values().get((0, 0, 1, 2), 0.0) == pytest.approx(1.0)
        assert sol.x == pytest.approx([1.0, 1.0])
    else:
        assert m.ferry_arcs == ()


def test_ferry_needs_energy_for_the_hop() -> None:
    doc = two_depot_doc(1.0)
    doc["fleet"]["battery"] = 10.0             # empty hop costs 3.125 · 1 · 4 = 12.5 Wh
    m = MasterLP(instances.parse(doc), 1)
    assert m.ferry_arcs == ()


def test_classes_need_sizes(hover: Instance) -> None:
    with pytest.raises(ValueError):
        MasterLP(hover, 2, n_classes=2)
    m = MasterLP(hover, 3, n_classes=2, class_sizes=(1, 2))
    c = col(hover, "D", 0, ["A", "A"], "D", ("radio",), ((1, 0, 0, 1.0), (2, 0, 0, 1.0)))
    m.add_columns([Column(c.sortie, (), c.capacity, c.energy, uav_class=1)])
    sol = m.solve()
    assert sol.objective == pytest.approx(0.5005)
    d = sol.duals()
    assert d.flow.shape == (2, 1, 4) and d.fleet.shape == (2,)
    check_duals(m, sol)


# --------------------------------------------------------------------------- warm starts
def grid_instance() -> Instance:
    """A 3x3 grid around one depot, T = 12, H = 3, three zones, both missions."""
    doc = instance_doc("tiny-hover")
    T, Z = 12, 3
    locs = [("D", 0.0, 0.0)] + [(f"L{i}{j}", float(i), float(j))
                                 for i in range(3) for j in range(3) if (i, j) != (0, 0)]
    rng = np.random.default_rng(7)
    doc["name"] = "grid"
    doc["epochs"]["count"] = T
    doc["objective"]["horizon"] = 3
    doc["locations"] = [{"name": n, "x": x, "y": y} for n, x, y in locs]
    doc["zones"] = [{"name": f"z{j}", "x": 1.0, "y": 1.0} for j in range(Z)]
    doc["demand"] = {m: rng.uniform(0.5, 1.5, (Z, T)).round(2).tolist()
                     for m in ("coverage", "monitoring")}
    doc["quality"] = {m: (rng.uniform(0, 1, (len(locs), Z)) * (rng.uniform(0, 1, (len(locs), Z))
                                                             > 0.5)).round(2).tolist()
                      for m in ("coverage", "monitoring")}
    for m in ("coverage", "monitoring"):
        doc["quality"][m][0] = [0.0] * Z
    doc["links"] = {"uav": [[0.0] * len(locs) for _ in locs], "ground": [0.0] * len(locs)}
    return instances.parse(doc)


def random_columns(inst: Instance, n: int, seed: int) -> list[Column]:
    rng = np.random.default_rng(seed)
    T, L = inst.n_epochs, inst.n_locations
    out = []
    for _ in range(n):
        k0 = int(rng.integers(0, T - 2))
        k1 = int(rng.integers(k0 + 2, min(T - 1, k0 + 5) + 1))
        path = tuple(int(v) for v in rng.integers(1, L, k1 - k0 - 1))
        cap = []
        for k, loc in zip(range(k0 + 1, k1), path):
            for mm in range(2):
                for z in range(inst.n_zones):
                    q = float(inst.quality[loc, mm, z])
                    if q > 0 and rng.uniform() < 0.7:
                        cap.append((k, mm, z, round(q * rng.uniform(0.2, 1.0), 3)))
        out.append(Column(Sortie(0, k0, 0, k1, path, ("radio", "camera")), (), tuple(cap), 0.0))
    return out


def test_warm_resolves_take_no_more_iterations_than_cold() -> None:
    inst = grid_instance()
    batches = [random_columns(inst, 30, seed) for seed in range(6)]
    warm = MasterLP(inst, 3)
    warm_iters = []
    for batch in batches:
        warm.add_columns(batch)
        sol = warm.solve()
        assert sol.status == "optimal"
        check_duals(warm, sol)
        warm_iters.append(sol.iterations)
    cold = MasterLP(inst, 3)
    cold.add_columns([c for b in batches for c in b])
    csol = cold.solve()
    check_duals(cold, csol)
    assert csol.objective == pytest.approx(sol.objective, abs=1e-8)
    print(f"warm iterations per solve {warm_iters}; cold solve of the final LP {csol.iterations}")
    assert warm_iters[-1] <= csol.iterations


def test_duals_zeros_shape_matches(hover: Instance) -> None:
    m = MasterLP(hover, 1)
    sol = m.solve()                       # empty pool: θ = 0, the master is still feasible
    z = Duals.zeros(hover)
    d = sol.duals()
    for a, b in ((d.service, z.service), (d.window, z.window), (d.delivery, z.delivery),
                 (d.flow, z.flow), (d.fleet, z.fleet)):
        assert a.shape == b.shape
    assert sol.objective == pytest.approx(0.0)


def test_no_solve_runs_past_the_deadline() -> None:
    import time

    from decomp.lns import plan_columns
    from formulations.greedy import greedy_plan

    inst = instances.load("sf-micro")
    cols = plan_columns(inst, greedy_plan(inst, 2))
    m = MasterLP(inst, 2)
    m.add_columns(cols)
    m.deadline = time.perf_counter() - 1.0
    assert m.solve().status == "Time limit reached"
    m.deadline = time.perf_counter() + 60.0
    assert m.solve().status == "optimal"


def _strategy(m: MasterLP) -> int:
    v = m._h.getOptionValue("simplex_strategy")
    return int(v[1] if isinstance(v, tuple) else v)     # (status, value) in highspy 1.16


def test_fixings_are_solved_again_by_the_dual_simplex_when_asked(hover: Instance) -> None:
    # a lower bound leaves the basis dual feasible, not primal: the dual simplex restarts from
    # it (the primal one ran for over 10 minutes on a fix-and-reprice master of sf-large)
    c = col(hover, "D", 0, ["A", "A"], "D", ("radio",), ((1, 0, 0, 1.0), (2, 0, 0, 1.0)))
    m = MasterLP(hover, 2)
    m.add_columns([c])
    m.solve()
    m.set_lower(0, 2.0, dual=True)
    sol = m.solve()
    assert _strategy(m) == 1
    assert sol.status == "optimal" and sol.x == pytest.approx([2.0])
    m.add_columns([col(hover, "D", 0, ["A"], "D", ("radio",), ((1, 0, 0, 1.0),))])
    m.solve()                               # new columns only: the primal simplex again
    assert _strategy(m) == 4
    m.set_lower(0, 1.0)                     # a dive's fixing: the primal simplex
    m.solve()
    assert _strategy(m) == 4


# ------------------------------------------------------------------------------ offload rows
@pytest.mark.parametrize("name,n", [("sf-micro", 3), ("sf-small", 6), ("sf-small", 9),
                                    ("sf-large", 10)])
def test_offload_rows_hold_for_feasible_plans(name: str, n: int) -> None:
    # The rows are valid inequalities of MODEL 3.11-3.12: the data made where there is no
    # ground link must leave for another location, at no more than t̃(l) per unit of the radio
    # time the UAVs there have left. Every checked plan's sorties, with the plan's own service,
    # must satisfy them; and the heuristic's plans do make data there.
    from decomp.columns import offload_entries
    from decomp.lns import plan_columns
    from formulations.check import check
    from formulations.heuristic import heuristic

    inst = instances.load(name)
    plan = heuristic(inst, n).plan
    assert plan is not None and check(inst, plan).feasible
    rows: dict[tuple[int, int], float] = {}
    made = 0.0
    for c in plan_columns(inst, plan):
        for k, loc, a in offload_entries(inst, c):
            rows[k, loc] = rows.get((k, loc), 0.0) + a
        spw = inst.data_per_work
        made += sum(spw[m] * a for k, m, z, a in c.capacity
                    if inst.ground_rate[c.sortie.location(k)] <= 0)
    assert made > 0
    assert max(rows.values()) <= 1e-9


def test_rate_out_leaves_out_depots() -> None:
    # tiny-brute (D A B E, depots D and E): B links to A at 0.4; a faster link to the depot E
    # (0.9) does not count, since a UAV at E is grounded and receives nothing (MODEL 3.3, 3.11)
    from decomp.columns import rate_out
    from tests.decomp.test_pricing import _brute_doc

    doc = _brute_doc()
    assert doc["locations"][2]["name"] == "B" and doc["locations"][3]["name"] == "E"
    doc["links"]["uav"][2][3] = doc["links"]["uav"][3][2] = 0.9
    inst = instances.parse(doc)
    assert rate_out(inst, 2) == pytest.approx(0.4)
    doc["links"]["uav"][2][1] = doc["links"]["uav"][1][2] = 0.0
    assert rate_out(instances.parse(doc), 2) == 0.0


def test_offload_rows_cut_the_lp_on_sf_micro() -> None:
    # sf-micro with 3 UAVs: the root LP with the rows is lower (0.591278) than without
    # (0.595523) and stays above the compact optimum 0.566216.
    from decomp.generation import ColumnGeneration
    from decomp.pricing.labeling import ALL_EQUIPMENT_SETS

    inst = instances.load("sf-micro")
    vals = {}
    for off in (False, True):
        cg = ColumnGeneration(inst, MasterLP(inst, 3, offload_rows=off),
                              [list(ALL_EQUIPMENT_SETS)], beta=0.0, lp_tol=1e-6)
        for _ in range(500):
            if cg.iterate().converged:
                break
        vals[off] = cg.master.solve().objective
        assert cg.upper_bound is not None and cg.upper_bound >= 0.566216 - 1e-6
    assert vals[True] < vals[False] - 1e-3
    assert vals[False] == pytest.approx(0.595523, abs=1e-5)
    assert vals[True] == pytest.approx(0.591278, abs=1e-5)


def test_offload_rows_added_after_convergence_reach_the_same_lp() -> None:
    # The root converged without the rows, then the rows added over the LP's columns: HiGHS'
    # reduced costs agree with the pool's at the new duals, the LP over the pool falls, and
    # column generation goes on to the LP of a master built with them (0.591278).
    from decomp.generation import ColumnGeneration
    from decomp.pricing.labeling import ALL_EQUIPMENT_SETS

    inst = instances.load("sf-micro")
    master = MasterLP(inst, 3, offload_rows=False)
    cg = ColumnGeneration(inst, master, [list(ALL_EQUIPMENT_SETS)], beta=0.0, lp_tol=1e-6)
    for _ in range(500):
        if cg.iterate().converged:
            break
    before = master.solve().objective
    assert master.n_offload_rows == 0
    assert master.add_offload_rows() == master.n_offload_rows > 0
    assert master.add_offload_rows() == 0                 # once only
    master.set_offload_active(False)                      # free rows: the master without them
    free = master.solve()
    assert free.objective == pytest.approx(before, abs=1e-9)
    freed = free.duals().offload
    assert freed is not None and not freed.any()
    master.set_offload_active(True)
    sol = master.solve()
    assert sol.objective < before - 1e-3
    solver = master.solver_reduced_costs()
    in_lp = ~np.isnan(solver)
    assert in_lp.sum() > 100
    np.testing.assert_allclose(master.pool.reduced_costs(sol.duals())[in_lp], solver[in_lp],
                               atol=1e-7)
    for _ in range(500):
        if cg.iterate().converged:
            break
    assert master.solve().objective == pytest.approx(0.591278, abs=1e-5)
