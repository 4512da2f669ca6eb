"""Pricing on sf-small: the plain-Python reference labeling against the numba kernel.

Run ``python -m pytest benchmarks/bench_pricing.py -m benchmark --benchmark-enable`` (the default
options deselect and disable benchmarks). Both implementations price the same duals: those of the
master LP after three rounds of column generation with 6 UAVs (phase two, a few packs with α > 0).
The kernel is compiled (or loaded from numba's cache) before timing starts.
"""

from __future__ import annotations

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
