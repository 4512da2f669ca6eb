"""The column generation bound beside the heuristic (the "bound heuristics" use): under the full
policy it is never below the heuristic's J, and it proves sf-large infeasible below 5 UAVs."""

from __future__ import annotations

import pytest

import instances
from decomp.lp_bound import lp_bound
from formulations.heuristic import heuristic


@pytest.mark.parametrize("n", [3, 4])
def test_sf_large_needs_five_uavs_under_full(n: int) -> None:
    assert lp_bound(instances.load("sf-large"), n, policy="full",
                    heuristic_labels=8).status == "infeasible"


def test_bound_is_above_the_heuristic() -> None:
    inst = instances.load("sf-micro")
    for n in (2, 3):
        h = heuristic(inst, n)
        b = lp_bound(inst, n, policy="full")
        assert b.status == "converged" and h.objective is not None
        assert b.upper_bound is not None and b.upper_bound >= h.objective - 1e-9
        flex = lp_bound(inst, n)
        assert flex.upper_bound is not None and flex.upper_bound >= b.upper_bound - 1e-7


def test_lp_bound_rejects_the_fixed_policy() -> None:
    with pytest.raises(ValueError, match="flexible or full"):
        lp_bound(instances.load("sf-micro"), 2, policy="fixed")
