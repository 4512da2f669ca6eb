"""The column generation loop: Lagrangian bounds at smoothed duals stay valid, smoothing and
heuristic pricing converge to the same LP bound, and the bound part is exact at the RMP's duals."""

from __future__ import annotations

import time
from typing import Any

import pytest

import instances
from decomp.generation import ColumnGeneration
from decomp.master import MasterLP
from decomp.pricing.fast import price_fast
from decomp.pricing.labeling import ALL_EQUIPMENT_SETS, price
from tests.formulations.optima import SF_MICRO_OPTIMUM
from tests.tiny import TINY, instance_doc

CASES = [(name, n) for name, (_, by_n) in sorted(TINY.items()) for n in by_n]


def _run(inst: instances.Instance, n: int, **kw: object) -> ColumnGeneration:
    cg = ColumnGeneration(inst, MasterLP(inst, n), [list(ALL_EQUIPMENT_SETS)], **kw)  # type: ignore[arg-type]
    for _ in range(500):
        oc = cg.iterate()
        assert not oc.infeasible
        if oc.converged:
            return cg
    raise AssertionError("no convergence in 500 iterations")


@pytest.mark.parametrize(("name", "uavs"), CASES)
@pytest.mark.parametrize("beta", [0.0, 0.5, 0.9])
def test_every_bound_is_valid_and_smoothing_keeps_the_lp_value(name: str, uavs: int,
                                                               beta: float) -> None:
    inst = instances.parse(instance_doc(name))
    optimum = TINY[name][1][uavs][2]
    cg = _run(inst, uavs, beta=beta, heuristic_labels=2)
    plain = _run(inst, uavs, beta=0.0, heuristic_labels=None, pricer=price)
    assert cg.upper_bound == pytest.approx(plain.upper_bound, abs=1e-7)
    for it in cg.stats:
        for b in (it.upper_bound, it.lagrangian):
            assert b is None or b >= optimum - 1e-6


@pytest.mark.parametrize("uavs", sorted(SF_MICRO_OPTIMUM))
def test_sf_micro_stabilised_bounds_are_valid(uavs: int) -> None:
    inst = instances.load("sf-micro")
    cg = _run(inst, uavs, beta=0.7)
    bounds = [it.lagrangian for it in cg.stats if it.lagrangian is not None]
    assert bounds and min(bounds) >= SF_MICRO_OPTIMUM[uavs] - 1e-6
    assert cg.upper_bound is not None and cg.upper_bound >= SF_MICRO_OPTIMUM[uavs] - 1e-6
    # converged: the least bound is the LP value (measured 0.40304 and 0.59552 with the Ω rows)
    assert cg.upper_bound == pytest.approx({2: 0.40303618, 3: 0.59552342}[uavs], abs=1e-6)


def test_lagrangian_part_is_the_rmp_value_at_its_own_duals() -> None:
    inst = instances.load("sf-micro")
    cg = ColumnGeneration(inst, MasterLP(inst, 3), [list(ALL_EQUIPMENT_SETS)], beta=0.0)
    for _ in range(6):
        cg.iterate()
    sol = cg.master.solve()
    assert sol.status == "optimal"
    assert cg.master.lagrangian_part(sol.duals()) == pytest.approx(sol.objective, abs=1e-9)


def test_lower_bounds_make_a_restriction_without_bounds() -> None:
    inst = instances.parse(instance_doc("tiny-hover"))
    cg = _run(inst, 1)
    ub = cg.upper_bound
    cg.master.set_lower(0, 1.0)
    oc = cg.iterate("dive")
    assert oc.stats.lagrangian is None and cg.upper_bound == ub
    cg.master.clear_lower()
    assert cg.master.lower_bounds == {}


def test_bad_beta_is_refused() -> None:
    inst = instances.parse(instance_doc("tiny-hover"))
    with pytest.raises(ValueError, match="beta"):
        ColumnGeneration(inst, MasterLP(inst, 1), [list(ALL_EQUIPMENT_SETS)], beta=1.0)


@pytest.mark.parametrize(("values", "stall", "iterations"), [
    # rises 0.45, 0.16, 0.061, then 0.0112 over three iterations against 0.05 of 0.9612: stop
    ([0.0, 0.5, 0.8, 0.9, 0.95, 0.96, 0.961, 0.9612, 0.9613, 0.9614], 0.05, 8),
    ([0.0, 0.5, 0.8, 0.9, 0.95, 0.96, 0.961, 0.9612, 0.9613, 0.9614], None, 10),
    # nothing has risen yet (a degenerate start): no stall, whatever the tolerance
    ([0.3] * 10, 0.05, 10),
    # a late rise after a flat start: judged against the rise since the first iteration
    ([0.3, 0.3, 0.3, 0.3, 0.6, 0.6, 0.6, 0.6, 0.6, 0.6], 0.05, 8),
])
def test_reoptimise_ends_on_a_stall(values: list[float], stall: float | None,
                                    iterations: int) -> None:
    import types

    from decomp.generation import Outcome

    seen: list[float] = []

    def iterate(phase_name: str) -> Outcome:
        v = values[len(seen)]
        seen.append(v)
        sol: Any = types.SimpleNamespace(status="optimal", objective=v)
        return Outcome(sol, 1, False, False, None)  # type: ignore[arg-type]

    fake: Any = types.SimpleNamespace(iterate=iterate)
    sol = ColumnGeneration.reoptimise(fake, "lns", len(values), lambda: False, stall)
    assert len(seen) == iterations and sol is not None and sol.objective == values[iterations - 1]


def test_iterations_record_their_lp_and_pricing_seconds() -> None:
    inst = instances.load("sf-micro")
    calls: list[float] = []

    def slow_pricer(*args: Any, **kw: Any) -> Any:
        time.sleep(0.02)            # a known floor under every pricing call
        calls.append(0.02)
        return price_fast(*args, **kw)

    cg = _run(inst, 2, beta=0.5, pricer=slow_pricer)
    frame = cg.stats[0].__dataclass_fields__
    assert {"lp_s", "pricing_s", "simplex_iterations"} <= frame.keys()
    prev = 0.0
    for it in cg.stats:
        assert it.lp_s > 0.0
        # one pricing call per class per pricing: heuristic, then exact when it finds nothing
        assert it.pricing_s >= 0.02 - 1e-9
        assert it.time_s - prev >= it.lp_s + it.pricing_s - 1e-6
        prev = it.time_s
    assert sum(it.pricing_s for it in cg.stats) >= 0.02 * len(calls) - 1e-6
    assert sum(it.simplex_iterations for it in cg.stats) > len(cg.stats)
