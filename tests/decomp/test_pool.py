"""The column pool: exact round trips, deduplication, vectorised reduced costs."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import instances
from decomp.columns import turns
from decomp.duals import Duals
from decomp.master import MasterLP
from decomp.pool import ColumnPool
from decomp.pricing.fast import price_fast


@pytest.fixture(scope="module")
def grown() -> MasterLP:
    inst = instances.load("sf-micro")
    master = MasterLP(inst, 3)
    for _ in range(4):
        master.add_columns(price_fast(inst, master.solve().duals()).columns)
    return master


def test_columns_round_trip_exactly(grown: MasterLP) -> None:
    pool = grown.pool
    assert len(pool) == grown.n_columns > 20
    cols = list(pool)
    for i, c in enumerate(cols):
        assert pool.column(i) == c and pool.index(c) == i
        assert pool.sorties[i] is c.sortie
    np.testing.assert_array_equal(pool.energy, [c.energy for c in cols])
    with pytest.raises(IndexError):
        pool.column(len(pool))


def test_duplicates_are_one_column(grown: MasterLP) -> None:
    fresh = ColumnPool(grown.inst)
    first = grown.pool.column(3)
    assert fresh.add(first) == (0, True)
    assert fresh.add(grown.pool.column(3)) == (0, False)
    assert fresh.add(grown.pool.column(5)) == (1, True)
    before = grown.n_columns
    assert grown.add_columns([first]) == [3] and grown.n_columns == before


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reduced_costs_match_the_column_formula(grown: MasterLP, seed: int) -> None:
    rng = np.random.default_rng(seed)
    z = Duals.zeros(grown.inst, grown.n_classes)
    d = Duals(rng.random(z.service.shape), rng.random(z.window.shape),
              rng.random(z.delivery.shape), rng.normal(size=z.flow.shape),
              rng.random(z.fleet.shape), rng.random(int(z.service.shape[0])))
    vec = grown.pool.reduced_costs(d)
    ref = [c.reduced_cost(grown.inst, d) for c in grown.pool]
    np.testing.assert_allclose(vec, ref, rtol=0, atol=1e-9)
    # with rewards on turns some columns make (and on one none makes)
    seen = sorted({(0, *t) for s in grown.pool.sorties for t in turns(s)})
    picked = [seen[i] for i in rng.choice(len(seen), size=12, replace=False)]
    turn = {key: float(rng.normal()) for key in picked}
    turn[0, 1, 0, 0, 0] = 5.0            # a depot in the middle: no sortie turns there
    dt = dataclasses.replace(d, turn=turn)
    vec_t = grown.pool.reduced_costs(dt)
    ref_t = [c.reduced_cost(grown.inst, dt) for c in grown.pool]
    np.testing.assert_allclose(vec_t, ref_t, rtol=0, atol=1e-9)
    assert np.abs(vec_t - vec).max() > 0.1
    # and with offload duals at every (k, l) (only those without a ground link enter)
    do = dataclasses.replace(d, offload=rng.random((grown.inst.n_epochs,
                                                    grown.inst.n_locations)))
    vec_o = grown.pool.reduced_costs(do)
    np.testing.assert_allclose(vec_o, [c.reduced_cost(grown.inst, do) for c in grown.pool],
                               rtol=0, atol=1e-9)
    assert np.abs(vec_o - vec).max() > 0.01
    # and at the master's own duals, as the master reports them
    np.testing.assert_allclose(grown.reduced_costs(),
                               [c.reduced_cost(grown.inst, grown.duals()) for c in grown.pool],
                               atol=1e-9)


def _arrays(pool: ColumnPool) -> dict[str, np.ndarray]:
    return {k: v.view for k, v in vars(pool).items() if hasattr(v, "view")}


def test_add_many_builds_the_arrays_of_adding_one_at_a_time(grown: MasterLP) -> None:
    cols = list(grown.pool)
    # copies within the batch, and of columns already in the pool, are not new
    batch = [cols[0], cols[1], cols[0], *cols[2:], cols[5]]
    one, many = ColumnPool(grown.inst), ColumnPool(grown.inst)
    singles = [one.add(c) for c in batch]
    assert many.add_many(batch[:7]) + many.add_many(batch[7:]) == singles
    assert singles[2] == (0, False) and singles[-1] == (5, False)
    a, b = _arrays(one), _arrays(many)
    assert a.keys() == b.keys() and len(a) >= 15
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
        assert a[k].dtype == b[k].dtype, k
    assert [many.column(i) for i in range(len(many))] == cols
    assert many.add_many([]) == [] and len(many) == len(cols)


def test_add_columns_in_one_call_gives_the_lp_of_one_call_each(grown: MasterLP) -> None:
    cols = list(grown.pool)
    one, many = MasterLP(grown.inst, 3), MasterLP(grown.inst, 3)
    for c in cols:
        one.add_columns([c])
    assert many.add_columns([*cols, cols[4]]) == [*range(len(cols)), 4]
    la, lb = one._h.getLp(), many._h.getLp()
    assert la.num_col_ == lb.num_col_ == one._h.getNumCol()
    for f in ("col_cost_", "col_lower_", "col_upper_"):
        np.testing.assert_array_equal(getattr(la, f), getattr(lb, f))
    ma, mb = la.a_matrix_, lb.a_matrix_
    np.testing.assert_array_equal(ma.start_, mb.start_)
    np.testing.assert_array_equal(ma.index_, mb.index_)
    np.testing.assert_array_equal(ma.value_, mb.value_)
    assert one._col_index == many._col_index
    assert one.solve().objective == pytest.approx(grown.solve().objective, abs=1e-9)
    assert many.solve().objective == pytest.approx(grown.solve().objective, abs=1e-9)


def test_a_bad_column_in_a_batch_adds_none(grown: MasterLP) -> None:
    cols = list(grown.pool)
    m = MasterLP(grown.inst, 3)
    n_lp = m._h.getNumCol()
    bad = dataclasses.replace(cols[1], uav_class=1)
    with pytest.raises(ValueError, match="class 1, master has 1"):
        m.add_columns([cols[0], bad, cols[2]])
    assert m.n_columns == 0 and m._h.getNumCol() == n_lp
