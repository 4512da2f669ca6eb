"""Pricing on sf-small: the plain-Python reference labeling against the numba kernel; on
sf-large: the kernel on one thread against two.

Run ``python -m pytest benchmarks/bench_pricing.py -m benchmark --benchmark-enable`` (the default
options deselect and disable benchmarks). Both implementations price the same duals: those of the
master LP after three rounds of column generation with 6 UAVs (phase two, a few packs with α > 0).
The kernel is compiled (or loaded from numba's cache) before timing starts. The threads
benchmark prices the duals of the master LP after twelve rounds with 5 UAVs on sf-large (the
equipment sets and ranges of starts on a pool of threads, the same columns).
"""

from __future__ import annotations

import os
from collections.abc import Callable

import pytest
from pytest_benchmark.fixture import BenchmarkFixture

import instances
from decomp.duals import Duals
from decomp.master import MasterLP
from decomp.pricing import PricingResult, price
from decomp.pricing.fast import price_fast

Pricer = Callable[..., PricingResult]


def _rounds(impl: Pricer) -> int:
    # The reference takes about a second a call; the kernel allows a steadier estimate.
    return 3 if impl is price else 15


@pytest.fixture(scope="module")
def sf_small() -> instances.Instance:
    return instances.load("sf-small")


@pytest.fixture(scope="module")
def duals(sf_small: instances.Instance) -> Duals:
    master = MasterLP(sf_small, 6)
    for _ in range(3):
        master.add_columns(price_fast(sf_small, master.solve().duals()).columns)
    d = master.solve().duals()
    price_fast(sf_small, d)  # compile before timing
    return d


@pytest.mark.benchmark(group="pricing sf-small exact")
@pytest.mark.parametrize("impl", [price, price_fast], ids=["reference", "fast"])
def test_exact(benchmark: BenchmarkFixture, impl: Pricer, sf_small: instances.Instance,
               duals: Duals) -> None:
    res = benchmark.pedantic(impl, args=(sf_small, duals), rounds=_rounds(impl),
                             warmup_rounds=1)
    assert res.exact and res.columns


@pytest.mark.benchmark(group="pricing sf-small max_labels=8")
@pytest.mark.parametrize("impl", [price, price_fast], ids=["reference", "fast"])
def test_heuristic(benchmark: BenchmarkFixture, impl: Pricer,
                   sf_small: instances.Instance, duals: Duals) -> None:
    res = benchmark.pedantic(impl, args=(sf_small, duals), kwargs={"max_labels": 8},
                             rounds=_rounds(impl), warmup_rounds=1)
    assert not res.exact and res.columns


@pytest.fixture(scope="module")
def sf_large_duals() -> tuple[instances.Instance, Duals]:
    inst = instances.load("sf-large")
    master = MasterLP(inst, 5)
    for _ in range(12):
        master.add_columns(price_fast(inst, master.solve().duals()).columns)
    d = master.solve().duals()
    price_fast(inst, d, threads=2)  # compile, and start the pool, before timing
    return inst, d


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="two threads need two cores")
@pytest.mark.benchmark(group="pricing sf-large threads")
@pytest.mark.parametrize("threads", [1, 2])
def test_threads(benchmark: BenchmarkFixture, threads: int,
                 sf_large_duals: tuple[instances.Instance, Duals]) -> None:
    inst, d = sf_large_duals
    res = benchmark.pedantic(price_fast, args=(inst, d), kwargs={"threads": threads},
                             rounds=8, warmup_rounds=1)
    assert res.exact and res.columns
