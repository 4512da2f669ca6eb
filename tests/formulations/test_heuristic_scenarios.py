"""The heuristic on the bundled scenarios: every setting's plan passes the checker and J does not
fall as the fleet grows (fleets 3, 9, 15; the full range 3..15 under ``-m slow``).

sf-large needs at least 5 UAVs under the heuristic's full policy: with 3 or 4 the column
generation LP is infeasible (tests/decomp/test_heuristic_bound.py), so those fleets must report
``no_plan`` with a reason, and the sweep starts at 5.
"""

from __future__ import annotations

import pytest

import instances
from formulations.heuristic import heuristic, heuristic_fleets
from formulations.insertion import SETTINGS

FLEETS = {"sf-small": [3, 9, 15], "sf-large": [5, 9, 15]}


def _sweep(name: str, fleets: list[int], setting: str) -> None:
    inst = instances.load(name)
    results = heuristic_fleets(inst, fleets, setting=setting)
    js = []
    for n, r in zip(fleets, results):
        assert r.status == "feasible", (name, n, setting, r.message)
        assert r.report is not None and r.report.feasible
        assert r.report.deliveries_served == inst.n_deliveries
        assert r.plan is not None and r.plan.policy == "full" and r.plan.n_uavs == n
        assert r.objective == pytest.approx(r.report.objective, abs=1e-12)
        assert r.objective is not None
        js.append(r.objective)
    assert all(b >= a - 1e-9 for a, b in zip(js, js[1:])), (name, setting, js)


@pytest.mark.parametrize("setting", list(SETTINGS))
@pytest.mark.parametrize("name", list(FLEETS))
def test_every_setting_plans_and_more_uavs_never_hurt(name: str, setting: str) -> None:
    _sweep(name, FLEETS[name], setting)


@pytest.mark.parametrize("n", [3, 4])
def test_sf_large_below_five_uavs_reports_why(n: int) -> None:
    r = heuristic(instances.load("sf-large"), n)
    assert r.status == "no_plan" and r.plan is None
    assert f"on {n} UAVs: proven impossible" in r.message


@pytest.mark.slow
@pytest.mark.parametrize("setting", list(SETTINGS))
@pytest.mark.parametrize("name", list(FLEETS))
def test_full_fleet_range(name: str, setting: str) -> None:
    _sweep(name, list(range(FLEETS[name][0], 16)), setting)
