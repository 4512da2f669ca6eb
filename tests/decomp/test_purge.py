"""Purging the master LP: the LP's optimum, the bounds and the pool are unchanged, and a purged
column comes back with all its coefficients (branching rows included)."""

from __future__ import annotations

import numpy as np
import pytest

import instances
from decomp.generation import ColumnGeneration
from decomp.master import VISIT, MasterLP
from decomp.pricing.labeling import ALL_EQUIPMENT_SETS
from tests.decomp.roots import converged_root
from tests.formulations.optima import SF_MICRO_OPTIMUM


def _converged(n: int, **kw: object) -> ColumnGeneration:
    return converged_root(instances.load("sf-micro"), n, **kw)


def test_purge_keeps_the_optimum_and_the_basis() -> None:
    cg = _converged(2)
    m = cg.master
    before = m.solve()
    pool = m.n_columns
    out = m.purge(10)
    assert out > 0 and m.n_active == pool - out and m.n_columns == pool
    basic = before.x > 1e-9
    assert m.n_active >= int(basic.sum())          # positive columns are basic: never purged
    after = m.solve()
    # only non-basic columns at 0 left: the same vertex, no pivot
    assert after.iterations == 0
    assert after.objective == pytest.approx(before.objective, abs=1e-12)
    np.testing.assert_allclose(after.x, before.x, atol=1e-12)
    assert m.purge(m.n_active) == 0                 # nothing left to take out


def test_purged_column_is_not_contained_and_comes_back() -> None:
    cg = _converged(2)
    m = cg.master
    x = m.solve().x
    m.purge(5)
    gone = [j for j in range(m.n_columns) if not m.contains(m.pool.column(j))]
    assert gone and all(x[j] <= 1e-9 for j in gone)
    with pytest.raises(ValueError, match="purged"):
        m.set_lower(gone[0], 1.0)
    n_active = m.n_active
    assert m.add_columns([m.pool.column(gone[0])]) == [gone[0]]
    assert m.contains(m.pool.column(gone[0])) and m.n_active == n_active + 1
    m.set_lower(gone[0], 1.0)                        # in the LP again: it can be fixed
    assert m.solve().x[gone[0]] >= 1.0 - 1e-9
    m.clear_lower()


def test_branching_row_covers_columns_that_come_back() -> None:
    cg = _converged(2)
    m = cg.master
    m.enable_penalties(10.0)
    m.solve()
    m.purge(5)
    gone = {j for j in range(m.n_columns) if not m.contains(m.pool.column(j))}
    n = m.n_columns

    def unit(j: int) -> np.ndarray:
        e = np.zeros(n)
        e[j] = 1.0
        return e

    occ = [m.pool.occupancy(unit(j), m.n_classes) for j in range(n)]
    total = sum(occ)
    assert isinstance(total, np.ndarray)
    c, k, loc = np.unravel_index(int(np.argmax(total)), total.shape)
    visiting = {j for j in range(n) if occ[j][c, k, loc] > 0}
    assert visiting & gone                          # some of them are out of the LP now
    row = m.branch_row(VISIT, int(c), int(k), int(loc))   # built over the columns in the LP
    m.add_columns([m.pool.column(j) for j in range(n)])
    assert m.n_active == n
    a = m._h.getLp().a_matrix_
    start, index = np.asarray(a.start_), np.asarray(a.index_)
    in_row = {int(col) for col in range(m._h.getNumCol())
              if row in index[start[col]:start[col + 1]]}
    pool_cols = {m._col_index[j] for j in range(n)}
    assert in_row & pool_cols == {m._col_index[j] for j in visiting}


@pytest.mark.parametrize("uavs", sorted(SF_MICRO_OPTIMUM))
def test_column_generation_with_purging_reaches_the_same_bound(uavs: int) -> None:
    plain = _converged(uavs)
    small = _converged(uavs, max_active=20)
    assert small.purged > 0 and small.master.n_active < small.master.n_columns
    assert small.upper_bound is not None and plain.upper_bound is not None
    assert small.upper_bound >= SF_MICRO_OPTIMUM[uavs] - 1e-6
    # both converge to the LP optimum over all sorties (within the loop's lp_tol)
    assert small.upper_bound == pytest.approx(plain.upper_bound, abs=1e-5)
    for it in small.stats:
        for b in (it.upper_bound, it.lagrangian):
            assert b is None or b >= SF_MICRO_OPTIMUM[uavs] - 1e-6


def test_bad_max_active_is_refused() -> None:
    inst = instances.load("sf-micro")
    with pytest.raises(ValueError, match="max_active"):
        ColumnGeneration(inst, MasterLP(inst, 2), [list(ALL_EQUIPMENT_SETS)], max_active=0)


def test_saved_basis_survives_a_node_purging_and_new_columns_and_rows() -> None:
    """A node's children start from its basis (BranchAndPrice ``warm_children``): saved at the
    root optimum, restored after a node that added columns, a branching row and its slacks and
    purged some of the saved basic columns, it is the root optimum again."""
    cg = _converged(2)
    m = cg.master
    m.enable_penalties(10.0)
    root = m.solve()
    saved = m.save_basis()
    assert len(saved.basic_pool) > 0
    occ = m.pool.occupancy(root.x, m.n_classes)
    frac = np.abs(occ - np.round(occ))
    c, k, loc = np.unravel_index(int(np.argmax(frac)), frac.shape)
    assert frac[c, k, loc] > 1e-6
    m.set_branch_bounds(VISIT, int(c), int(k), int(loc), float(np.ceil(occ[c, k, loc])), np.inf)
    cg.begin_node()
    n_before = m.n_columns
    for _ in range(5):
        if cg.iterate("node").converged:
            break
    cg.end_nodes()
    m.purge(0)                              # every non-basic column out of the LP
    gone = [j for j in saved.basic_pool if not m.contains(m.pool.column(int(j)))]
    assert gone, "the node's basis should differ from the root's"
    m.clear_branch_bounds()
    assert m.restore_basis(saved)
    assert all(m.contains(m.pool.column(int(j))) for j in saved.basic_pool)
    again = m.solve()
    assert again.objective == pytest.approx(root.objective, abs=1e-7)
    # from the saved basis the root optimum needs (next to) no pivot; the node's columns
    # priced at the node's duals may still improve on it by the LP tolerance
    assert again.iterations <= 5, again.iterations
    assert m.n_columns >= n_before


def test_purged_columns_come_back_in_one_batch_with_new_ones() -> None:
    cg = _converged(2)
    m = cg.master
    m.purge(5)
    gone = [j for j in range(m.n_columns) if not m.contains(m.pool.column(j))]
    assert len(gone) >= 3
    n_lp, n_pool = m._h.getNumCol(), m.n_columns
    back = [m.pool.column(j) for j in gone[:3]]
    # a purged column twice in the batch comes back once
    assert m.add_columns([back[0], *back, back[2]]) == [gone[0], *gone[:3], gone[2]]
    assert m._h.getNumCol() == n_lp + 3 and m.n_columns == n_pool
    assert sorted(m._col_index[j] for j in gone[:3]) == [n_lp, n_lp + 1, n_lp + 2]
    for j, col in zip(gone[:3], back):
        assert m.contains(col)
        # the column is in the LP with all its coefficients
        lp_col = m._col_index[j]
        _, idx, val = m._h.getColEntries(lp_col)
        assert dict(zip(idx.tolist(), val.tolist())) == m._entries(col)
