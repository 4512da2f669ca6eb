"""The dive: fixings released at the end, batches of nearly integral sorties, integral hints."""

from __future__ import annotations

import pytest

import instances
from decomp.dive import dive
from formulations.repair import path_key
from tests.decomp.roots import converged_root


@pytest.mark.parametrize("threshold", [None, 0.8, 0.0])
def test_dive_releases_its_fixings_and_counts_rounds(sf_micro: instances.Instance,
                                                     threshold: float | None) -> None:
    cg = converged_root(sf_micro, 2)
    res = dive(cg, deadline=lambda: False, batch_threshold=threshold)
    assert cg.master.lower_bounds == {}
    assert res.steps >= 1 and 1 <= res.rounds <= res.steps
    if threshold is None:
        assert res.rounds == res.steps          # one fixing per round
    if threshold == 0.0:
        assert res.rounds < res.steps           # the first round fixes every fractional sortie
    if res.integral:
        # the hint is a plan's worth of sorties: no more UAVs airborne at once than the fleet
        for k in range(sf_micro.n_epochs):
            assert sum(1 for s in res.hint if s.start_epoch < k < s.end_epoch) <= 2
        keys = {path_key(cg.master.pool.sorties[j]) for j in res.positive}
        assert all(path_key(s) in keys for s in res.hint)
