"""Branch-and-price: branching rows, their duals in pricing, the tree's bound and its proofs.

The hand-made instance ``tiny-split`` has a root LP that price-and-branch cannot close: one UAV
whose battery lasts two airborne epochs, and demand of one unit in epochs 1, 2 and 3 with
one-epoch windows (H = 0). Epoch costs with the radio (5 kg): D→A 1 km 15.625 Wh, a hover
7.8125 Wh, so a sortie with two airborne epochs needs 39.06 Wh ≤ 40 and one with three
46.875 Wh > 40. A UAV landing in epoch k is grounded in k, so no plan covers all three epochs:
θ* = 0, and the best plan serves two of the three units, J* = ε_tb · 2/3.

The root LP flies a third of the UAV on each of [0,3], [0,2]+[2,4] and [1,4]: every epoch gets
2/3, J_LP = 2/3 + ε_tb · 2/3. Branching on the departures in epoch 0:

- none (≤ 0): nothing is airborne in epoch 1, so θ = 0 and the child's bound is J*;
- one (≥ 1): with ``a`` the weight of [0,3] (the rest lands in 2 and may fly again from 2),
  epoch 2 gets ``a`` and epoch 3 at most ``1 − a``, so θ ≤ 1/2, reached at a = 1/2 with
  epochs 1, 2, 3 served 1, 1/2, 1/2: the child's bound is 1/2 + ε_tb · 2/3, and the tree goes on
  until it proves J*.
"""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import instances
from decomp import solve
from decomp.branching import BranchAndPrice
from decomp.columns import Column, turns
from decomp.duals import Duals
from decomp.generation import ColumnGeneration
from decomp.master import END, START, TURN, VISIT
from decomp.pool import ColumnPool
from decomp.solve import SolveParams
from formulations.check import check
from formulations.plan import Sortie
from tests.decomp.roots import converged_root
from tests.decomp.test_pricing_fast import _assert_same, _random_duals
from tests.formulations.optima import SF_MICRO_OPTIMUM
from tests.tiny import _base

SF_MICRO_2 = SF_MICRO_OPTIMUM[2]
J_SPLIT = 0.001 * 2.0 / 3.0


def _split_doc() -> dict[str, Any]:
    T = 6
    doc = _base("tiny-split", T, 0, [("D", 0.0, 0.0), ("A", 1.0, 0.0)], 1, battery=40.0)
    doc["demand"]["coverage"] = [[0.0, 1.0, 1.0, 1.0, 0.0, 0.0]]
    doc["quality"]["coverage"] = [[0.0], [1.0]]
    return doc


@pytest.fixture(scope="module")
def split() -> instances.Instance:
    return instances.parse(_split_doc())


# ----------------------------------------------------------------------------- the rows
@pytest.fixture(scope="module")
def micro_branched(sf_micro: instances.Instance) -> ColumnGeneration:
    """sf-micro with 2 UAVs at convergence, then one bound on each kind of branching row (the
    turn row on the largest turn count of the root LP, bounded below it)."""
    cg = converged_root(sf_micro, 2)
    m = cg.master
    m.enable_penalties()
    x = m.solution.x
    occ = m.pool.occupancy(x)
    dep, land = m.pool.departures(x)
    k, loc = np.unravel_index(int(np.argmax(np.abs(occ[0] - np.round(occ[0])))), occ[0].shape)
    m.set_branch_bounds(VISIT, 0, int(k), int(loc), -math.inf, math.floor(occ[0, k, loc]))
    b, k0 = np.unravel_index(int(np.argmax(dep[0] * (dep[0] < 1 - 1e-6))), dep[0].shape)
    m.set_branch_bounds(START, 0, int(b), int(k0), math.ceil(dep[0, b, k0] - 1e-9), math.inf)
    b1, k1 = np.unravel_index(int(np.argmax(land[0])), land[0].shape)
    m.set_branch_bounds(END, 0, int(b1), int(k1), -math.inf, math.floor(land[0, b1, k1]))
    count: dict[tuple[int, int, int, int], float] = {}
    for j in np.flatnonzero(x > 1e-6):
        for t in turns(m.pool.sorties[int(j)]):
            count[t] = count.get(t, 0.0) + float(x[j])
    tk, l1, l2, l3 = max(count, key=lambda t: count[t])
    L = sf_micro.n_locations
    m.set_branch_bounds(TURN, 0, tk * L + l2, l1 * L + l3, -math.inf,
                        math.ceil(count[tk, l1, l2, l3] - 1e-9) - 1.0)
    cg.begin_node()
    for _ in range(300):
        if cg.iterate("node").converged:
            break
    return cg


def test_branch_rows_enter_the_reduced_costs(micro_branched: ColumnGeneration,
                                              sf_micro: instances.Instance) -> None:
    m = micro_branched.master
    sol = m.solve()
    d = sol.duals()
    assert d.visit is not None and d.start is not None and d.end is not None
    assert d.turn is not None and any(v != 0.0 for v in d.turn.values())
    assert len(m.branch_bounds) == 4
    rc = m.pool.reduced_costs(d)
    # highspy's own column duals, and the rows' duals rebuilt by Column.reduced_cost
    assert rc == pytest.approx(m.solver_reduced_costs(), abs=1e-7)
    for j in range(0, len(m.pool), max(1, len(m.pool) // 50)):
        assert m.pool.column(j).reduced_cost(sf_micro, d) == pytest.approx(rc[j], abs=1e-9)
    basic = m.basic()
    assert np.all(np.abs(rc[basic]) <= 1e-7)
    assert np.all(rc[~basic] <= 1e-7)


def test_lagrangian_at_the_rmp_duals_is_its_value(micro_branched: ColumnGeneration) -> None:
    m = micro_branched.master
    sol = m.solve()
    assert m.lagrangian_part(sol.duals()) == pytest.approx(sol.objective, abs=1e-7)


def test_node_bound_is_the_node_lp(micro_branched: ColumnGeneration) -> None:
    cg = micro_branched
    assert cg.node_bound is not None and cg.upper_bound is not None
    assert cg.node_bound >= cg.master.solution.objective - 1e-9
    assert cg.node_bound <= cg.upper_bound + 1e-9     # a child never beats its root


def test_compiled_pricing_with_branching_duals(sf_micro: instances.Instance) -> None:
    rng = np.random.default_rng(5)
    T, L, nb = sf_micro.n_epochs, sf_micro.n_locations, len(sf_micro.depots)
    for _ in range(4):
        d = _random_duals(sf_micro, rng)
        d = Duals(d.service, d.window, d.delivery, d.flow, d.fleet, d.omega,
                  rng.normal(0.0, 0.3, (1, T, L)) * (rng.random((1, T, L)) < 0.3),
                  rng.normal(0.0, 0.3, (1, nb, T)), rng.normal(0.0, 0.3, (1, nb, T)))
        _assert_same(sf_micro, d)
        _assert_same(sf_micro, d, max_labels=4)


def _crossing_pool(inst: instances.Instance) -> ColumnPool:
    """Four sorties of sf-micro from the depot in epoch 0 to it in epoch 4 through X = L31 in
    epoch 2: from A = L30 or B = L21 on to C = L22 or E = L32."""
    pool = ColumnPool(inst)
    d = int(inst.depots[0])
    for path in ((1, 3, 4), (2, 3, 5), (1, 3, 5), (2, 3, 4)):
        s = Sortie(start_depot=d, start_epoch=0, end_depot=d, end_epoch=4, path=path,
                   equipment=("radio",), items=(), serves=())
        pool.add(Column(s, (), (), 0.0))
    return pool


def test_turns_split_paths_mixed_where_they_cross(sf_micro: instances.Instance) -> None:
    # Half A X C + B X E and half A X E + B X C: every departure, landing and visit count is
    # integral (one UAV at A and at B, two at X, one at C and at E), so the visits give
    # nothing to branch on; each turn at X is used by half a UAV. The first of them in key
    # order, A -> X -> C in epoch 2, is the candidate.
    pool = _crossing_pool(sf_micro)
    L = sf_micro.n_locations
    tree: Any = SimpleNamespace(master=SimpleNamespace(pool=pool, n_classes=1),
                                cg=SimpleNamespace(inst=sf_micro), turns=True)
    tree._turn_candidate = lambda x: BranchAndPrice._turn_candidate(tree, x)
    mixed = np.full(4, 0.5)
    assert BranchAndPrice._branch_candidate(tree, mixed) == (TURN, 0, 2 * L + 3, 1 * L + 4, 0.5)
    assert BranchAndPrice._branch_candidate(tree, np.array([1.0, 1.0, 0.0, 0.0])) is None
    tree.turns = False                   # the tree without turns leaves the mix unresolved
    assert BranchAndPrice._branch_candidate(tree, mixed) is None


# ----------------------------------------------------------------------------- the tree
def test_split_root_gap_is_not_closed_by_price_and_branch(split: instances.Instance) -> None:
    res = solve(split, 1, params=SolveParams(branching=False))
    assert res.objective == pytest.approx(J_SPLIT, abs=1e-9)
    assert res.bound is not None and res.bound >= 0.5 - 1e-6
    assert res.status == "feasible"


def test_split_branch_and_price_proves_the_optimum(split: instances.Instance) -> None:
    res = solve(split, 1)
    assert res.status == "optimal"
    assert res.objective == pytest.approx(J_SPLIT, abs=1e-9)
    assert res.bound == pytest.approx(J_SPLIT, abs=1e-6)
    assert res.counts["bp_complete"] == 1
    assert res.counts["bp_nodes"] >= 3        # the root and both children at least
    assert res.plan is not None and check(split, res.plan).objective == pytest.approx(J_SPLIT)


def test_split_children_bounds_by_hand(split: instances.Instance) -> None:
    """The root and its two children on the departures in epoch 0 (module doc)."""
    root = converged_root(split, 1)
    assert root.master.solution.objective == pytest.approx(2 / 3 + J_SPLIT, abs=1e-9)
    for lo, up, want in ((1.0, math.inf, 0.5 + J_SPLIT), (-math.inf, 0.0, J_SPLIT)):
        cg = converged_root(split, 1)
        m = cg.master
        m.enable_penalties()
        m.set_branch_bounds(START, 0, 0, 0, lo, up)
        cg.begin_node()
        for _ in range(100):
            if cg.iterate("node").converged:
                break
        assert cg.master.solution.objective == pytest.approx(want, abs=1e-9)
        assert cg.node_bound == pytest.approx(want, abs=1e-6)
        assert cg.master.slack_violation() == 0.0


def test_tree_bound_valid_and_falling_on_sf_micro(sf_micro: instances.Instance) -> None:
    cg = converged_root(sf_micro, 2)
    root = cg.upper_bound
    assert root is not None
    seen: list[float] = []
    planned: list[int] = []

    def try_plan(pos: object) -> float | None:
        planned.append(bp.result.nodes)
        return None

    bp = BranchAndPrice(cg, root, lambda: None, try_plan, plan_every=1)
    res = bp.run(lambda: False, max_nodes=12,
                 on_node=lambda tr: seen.append(math.nan if tr.bound is None else tr.bound))
    assert res.nodes == 12 and res.stopped_by == "node_limit"
    # no plan raises the incumbent: the periodic integer masters back off (every node, then
    # 2, 4, 8 nodes later); these nodes' visits are fractional, so no other master runs
    assert planned == [1, 3, 7]
    assert res.branched >= 1
    assert all(b >= SF_MICRO_2 - 1e-6 for b in seen)
    assert all(b2 <= b1 + 1e-12 for b1, b2 in zip(seen, seen[1:]))
    assert res.bound is not None and SF_MICRO_2 - 1e-6 <= res.bound <= root + 1e-12
    assert not cg.master.branch_bounds          # the master is the root master again


def test_tree_plans_at_every_interval_while_they_raise_the_incumbent(
        sf_micro: instances.Instance) -> None:
    cg = converged_root(sf_micro, 2)
    assert cg.upper_bound is not None
    planned: list[int] = []

    def try_plan(pos: object) -> float | None:
        planned.append(bp.result.nodes)      # each plan raises J a little (no node is pruned)
        return 1e-3 * len(planned)

    bp = BranchAndPrice(cg, cg.upper_bound, lambda: 1e-3 * len(planned) if planned else None,
                        try_plan, plan_every=2)
    bp.run(lambda: False, max_nodes=7)
    assert planned == [1, 3, 5, 7]
    for bad in (0.5, math.inf):
        with pytest.raises(ValueError, match="plan_backoff"):
            BranchAndPrice(cg, cg.upper_bound, lambda: None, try_plan, plan_backoff=bad)


@pytest.mark.parametrize("after", [1, 5, 40])
def test_ctrl_c_inside_a_node_keeps_the_node_and_the_bound_valid(
        sf_micro: instances.Instance, after: int) -> None:
    # a Ctrl-C in a node's pricing (after ``after`` pricing calls in the tree): the node being
    # solved is open again, so the bound still covers the optimum. Before, it was dropped: with
    # an incumbent of 0.3142 the tree's bound became that incumbent, below the optimum 0.3468
    cg = converged_root(sf_micro, 2)
    root = cg.upper_bound
    assert root is not None
    real, calls = cg.pricer, {"n": 0}

    def pricer(*a: Any, **kw: Any) -> Any:
        calls["n"] += 1
        if calls["n"] > after:
            raise KeyboardInterrupt
        return real(*a, **kw)

    cg.pricer = pricer
    incumbent = 0.3142
    bp = BranchAndPrice(cg, root, lambda: incumbent, lambda pos: None)
    with pytest.raises(KeyboardInterrupt):
        bp.run(lambda: False)
    assert SF_MICRO_2 - 1e-6 <= bp.bound() <= root + 1e-12


def test_interrupt_in_the_tree_leaves_the_root_master_and_a_valid_bound(
        sf_micro: instances.Instance) -> None:
    cg = converged_root(sf_micro, 2)
    root, root_lp = cg.upper_bound, cg.master.solution.objective
    assert root is not None
    calls = {"n": 0}

    def interrupting(pos: object) -> float | None:
        calls["n"] += 1
        calls["node"] = bp.result.nodes
        raise KeyboardInterrupt

    bp = BranchAndPrice(cg, root, lambda: None, interrupting, plan_every=1)
    with pytest.raises(KeyboardInterrupt):
        bp.run(lambda: False)
    # plan_every=1 plans at the first node solved (before, ``nodes % 1 == 1`` never held and
    # the first plan waited for an integral node: 77 s)
    assert calls == {"n": 1, "node": 1}
    assert not cg.master.branch_bounds and not cg.node_mode
    assert SF_MICRO_2 - 1e-6 <= bp.bound() <= root + 1e-12
    # the root master again: the converged root LP's value (the nodes' columns cannot raise it
    # above the bound, and it cannot fall below the root's optimum)
    assert root_lp - 1e-7 <= cg.master.solve().objective <= root + 1e-7
