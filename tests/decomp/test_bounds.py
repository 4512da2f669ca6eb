"""The interval DP of the Lagrangian bound, by hand."""

from __future__ import annotations

import pytest

from decomp.bounds import best_schedule_value, lagrangian_upper_bound


def test_disjoint_sorties_are_added_overlapping_are_not() -> None:
    # T = 6: sorties (0,2) worth 1 and (2,5) worth 2 chain (a UAV lands in 2 and departs again in
    # 2): 3. (1,4) worth 2.5 overlaps both; (4,5) worth 0.4 chains after it: 2.9 < 3.
    best = {(0, 2): 1.0, (2, 5): 2.0, (1, 4): 2.5, (4, 5): 0.4, (3, 4): -1.0}
    assert best_schedule_value(best, 6) == pytest.approx(3.0)
    best[(1, 4)] = 2.7  # now 2.7 + 0.4 = 3.1 wins
    assert best_schedule_value(best, 6) == pytest.approx(3.1)


def test_no_positive_reduced_cost_gives_the_rmp_value() -> None:
    assert best_schedule_value({(0, 3): -0.2}, 5) == 0.0
    assert lagrangian_upper_bound(0.4, {(0, 3): -0.2}, 3, 5, 1.001) == pytest.approx(0.4)


def test_fleet_scaling_and_cap() -> None:
    assert lagrangian_upper_bound(0.2, {(0, 3): 0.1}, 3, 5, 1.001) == pytest.approx(0.5)
    assert lagrangian_upper_bound(0.2, {(0, 3): 0.5}, 3, 5, 1.001) == pytest.approx(1.001)
    with pytest.raises(ValueError, match="outside"):
        best_schedule_value({(0, 5): 1.0}, 5)
