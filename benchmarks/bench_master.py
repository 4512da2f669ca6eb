"""Growing the master LP on sf-large with 15 UAVs: columns added in one call per batch against
one call per column.

Run ``python -m pytest benchmarks/bench_master.py -m benchmark --benchmark-enable`` (the
default options deselect and disable benchmarks). The columns are those of eight rounds of
exact pricing from the empty master (8904 of them, in batches of 564–2254), added to a fresh
master each round (built outside the timing), batch by batch as column generation adds them
or one column per call. Both give the same LP (``tests/decomp/test_pool.py``); the ratio of
the two is the number to read: 2.0 (330 against 661 ms, five rounds each, 2026-12-24).
"""

from __future__ import annotations

import pytest
from pytest_benchmark.fixture import BenchmarkFixture

import instances
from decomp.columns import Column
from decomp.master import MasterLP
from decomp.pricing.fast import price_fast

UAVS = 15


@pytest.fixture(scope="module")
def batches() -> tuple[instances.Instance, list[list[Column]]]:
    inst = instances.load("sf-large")
    master = MasterLP(inst, UAVS)
    out = []
    for _ in range(8):
        cols = price_fast(inst, master.solve().duals()).columns
        master.add_columns(cols)
        out.append(cols)
    return inst, out


def _grow(master: MasterLP, batches: list[list[Column]], per_column: bool) -> MasterLP:
    for cols in batches:
        if per_column:
            for col in cols:
                master.add_columns([col])
        else:
            master.add_columns(cols)
    return master


@pytest.mark.benchmark(group="add columns sf-large 15")
@pytest.mark.parametrize("per_column", [False, True], ids=["batch", "per-column"])
def test_add_columns(benchmark: BenchmarkFixture, per_column: bool,
                     batches: tuple[instances.Instance, list[list[Column]]]) -> None:
    inst, cols = batches
    grown: list[MasterLP] = []

    def fresh() -> tuple[tuple[object, ...], dict[str, object]]:
        # a new empty master each round, built outside the timing
        return (MasterLP(inst, UAVS), cols, per_column), {}

    def grow(master: MasterLP, batch: list[list[Column]], one: bool) -> None:
        grown.append(_grow(master, batch, one))

    benchmark.pedantic(grow, setup=fresh, rounds=5, warmup_rounds=1)
    assert grown[-1].n_columns == len({c.key() for b in cols for c in b})
    assert grown[-1].solve().objective > 0.5
