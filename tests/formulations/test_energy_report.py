"""The rotorcraft energy report beside the checker."""

from __future__ import annotations

import pytest

import instances
from formulations.energy_report import energy_report, summary
from formulations.heuristic import heuristic
from formulations.plan import load_plan
from instances.rotorcraft import RotorcraftEnergy
from instances.scenario import generate
from tests.tiny import instance_doc, plan_doc

MODEL = RotorcraftEnergy()


def test_a_sortie_is_priced_leg_by_leg() -> None:
    # tiny-hover: D(0) A(1) A(2) D(3) with the radio (5 kg): 1 km out, one hover, 1 km back
    inst = instances.parse(instance_doc("tiny-hover"))
    from formulations.plan import plan_from_dict

    plan = plan_from_dict(plan_doc("tiny-hover", 1, inst.content_hash), inst)
    (row,) = energy_report(inst, plan, MODEL)
    move, hover = MODEL.move_energy(1.0, 5.0, 600.0), MODEL.move_energy(0.0, 5.0, 600.0)
    assert row.load_kg == 1.0 and row.table_wh == pytest.approx(39.0625)
    assert row.exact_wh == pytest.approx(2 * move + hover, rel=1e-12)
    # three airborne epochs at 5 kg need 203.0 Wh of the exact model: 3 Wh more than the
    # battery, where the paper's tables charge 39.06 Wh
    assert row.margin_wh == pytest.approx(200.0 - row.exact_wh)
    assert row.exact_wh == pytest.approx(203.0, abs=0.01) and not row.flyable


def test_the_papers_tables_are_not_flyable_and_rotorcraft_tables_are() -> None:
    sf = instances.load("sf-small")
    rows = energy_report(sf, load_plan(instances.io.DATA_DIR / "sf-small.plan.json", sf), MODEL)
    assert all(r.table_wh <= sf.battery + 1e-9 for r in rows)   # the checker accepts the plan
    assert sum(not r.flyable for r in rows) >= len(rows) // 2    # the physics does not
    assert "not flyable" in summary(rows, sf.battery)
    # a plan made on the (conservative) rotorcraft tables keeps a margin on every sortie
    inst = generate("micro", energy=MODEL)
    plan = heuristic(inst, 3).plan
    assert plan is not None
    rows = energy_report(inst, plan, MODEL)
    assert rows and all(r.flyable and r.exact_wh <= r.table_wh + 1e-9 for r in rows)


def test_sf_small_plans_under_both_models() -> None:
    from instances.scenario import ScenarioParams

    paper = instances.load("sf-small")
    # the paper's 200 Wh cannot place sf-small's deliveries under the physics (docs/energy.md);
    # 400 Wh, a plausible pack for a 6.5 kg multirotor, can
    rotor = generate("small", energy=MODEL, params=ScenarioParams(battery=400.0))
    assert rotor.energy_model["model"] == "rotorcraft" and rotor.battery == 400.0
    for inst in (paper, rotor):
        res = heuristic(inst, 6)
        assert res.status == "feasible" and res.report is not None and res.report.feasible
        assert res.report.deliveries_served == inst.n_deliveries
    plan = heuristic(rotor, 6).plan
    assert plan is not None
    assert all(r.flyable for r in energy_report(rotor, plan, MODEL))
