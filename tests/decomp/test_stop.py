"""Stopping criteria: each fires exactly when its condition holds, and ``|`` combines them."""

from __future__ import annotations

import pytest

from decomp.stop import (
    AnyOf,
    GapReached,
    MaxIterations,
    MaxRuntime,
    NoImprovement,
    Progress,
    relative_gap,
)


def _p(it: int = 1, t: float = 0.0, ub: float | None = None, lb: float | None = None) -> Progress:
    return Progress(it, t, ub, lb, None)


def test_max_runtime_and_iterations() -> None:
    assert not MaxRuntime(5)(_p(t=4.99)) and MaxRuntime(5)(_p(t=5.0))
    assert not MaxIterations(3)(_p(it=2)) and MaxIterations(3)(_p(it=3))


def test_gap_reached_needs_both_bounds() -> None:
    g = GapReached(0.01)
    assert not g(_p(ub=0.5))
    assert not g(_p(ub=0.5, lb=0.49))          # gap 2%
    assert g(_p(ub=0.5, lb=0.496))             # gap 0.8%
    assert _p(ub=0.5, lb=0.4).gap == pytest.approx(0.2)


def test_relative_gap_edge_cases() -> None:
    assert relative_gap(0.0, 0.0) == 0.0
    assert relative_gap(0.4, 0.5) == 0.0        # a lower bound above the upper: clamped
    assert relative_gap(0.0, 0.0) == 0.0 and relative_gap(0.2, 0.0) == 1.0


def test_no_improvement_counts_iterations_without_a_better_bound() -> None:
    s = NoImprovement(2)
    assert not s(_p(ub=None))                   # 1 without a bound
    assert not s(_p(ub=0.9))                    # improves: reset
    assert not s(_p(ub=0.9))                    # 1
    assert s(_p(ub=0.9 - 1e-9))                 # below tol: 2 -> stop
    s2 = NoImprovement(2)
    for ub in (0.9, 0.8, 0.7, 0.6):
        assert not s2(_p(ub=ub))


def test_combination_with_or() -> None:
    stop = MaxIterations(10) | GapReached(0.0)
    assert isinstance(stop, AnyOf)
    assert not stop(_p(it=3, ub=0.5, lb=0.4))
    assert stop(_p(it=3, ub=0.5, lb=0.5))
    assert stop(_p(it=10))
    assert "MaxIterations" in repr(stop | MaxRuntime(1))


@pytest.mark.parametrize("bad", [lambda: MaxRuntime(-1), lambda: MaxIterations(0),
                                 lambda: GapReached(1.0), lambda: NoImprovement(0)])
def test_bad_parameters_are_refused(bad: object) -> None:
    with pytest.raises(ValueError):
        bad()  # type: ignore[operator]


def test_gap_closes_at_the_bounds_precision() -> None:
    assert relative_gap(6e-9, 0.0) == 0.0          # within the bound's 1e-7 precision
    assert relative_gap(2e-7, 0.0) == 1.0
    assert relative_gap(0.5, 0.5 - 4e-7) == pytest.approx(8e-7)
