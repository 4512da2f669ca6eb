"""The insertion heuristic on hand-checked cases (energy: 3.125 Wh/km/kg, W = 4 kg, hover
0.5 km; the kit is radio + camera, 2 kg, and a pack weighs 0.5 kg)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from formulations.check import check
from formulations.heuristic import heuristic, resolve_weights
from formulations.insertion import SETTINGS, Inserter, Weights
from formulations.route_graph import RouteGraph
from formulations.tour import Tour
from instances import parse
from tests.tiny import _base


def _delivery(name: str, loc: str, a: int, b: int) -> dict[str, Any]:
    return {"name": name, "kind": "blood", "location": loc, "window": [a, b], "weight": 0.5}


def _ids(inst: Any, *names: str) -> list[int]:
    return [inst.location_id(n) for n in names]


# ---------------------------------------------------------------- alternative route
# A chain D B1 B2 B3 T, 0.65 km apart (V = 1.2 cannot skip a link): the shortest walk D → T is
# 2.6 km in 4 moves. D X1 X2 T is 3.09 km (≤ 2 × 2.6) in 3 moves. The pack is due at T by epoch 3:
# departing at epoch 0, only the alternative arrives in time.
def _alternative() -> Any:
    doc = _base("alt", 8, 1, [("D", 0, 0), ("B1", 0.65, 0), ("B2", 1.3, 0), ("B3", 1.95, 0),
                              ("T", 2.6, 0), ("X1", 0.9, 0.7), ("X2", 1.75, 0.7)], 1,
                move=1.2)
    doc["deliveries"] = [_delivery("p", "T", 1, 3)]
    return parse(doc)


def test_a_delivery_only_an_alternative_route_reaches_in_time() -> None:
    inst = _alternative()
    g = RouteGraph(inst)
    d, b1, b2, b3, t, x1, x2 = _ids(inst, "D", "B1", "B2", "B3", "T", "X1", "X2")
    assert g.shortest_walk(d, t) == (d, b1, b2, b3, t)
    paths = {r.path for r in g.routes(d, t)}
    assert (d, x1, x2, t) in paths and (d, b1, b2, b3, t) in paths
    assert g.routes(d, t)[0].path == (d, x1, x2, t)  # fewest epochs first
    # the shortest path alone misses the window: the tour through it is infeasible
    chain = next(r for r in g.routes(d, t) if r.path == (d, b1, b2, b3, t))
    back = g.routes(t, d)[0]
    assert not Tour(d, (0,), (chain, back)).feasible(inst)
    for name in SETTINGS:
        res = heuristic(inst, 1, setting=name)
        assert res.status == "feasible", res.message
        s = res.plan.uavs[0].sorties[0]  # type: ignore[union-attr]
        assert s.path[:3] == (x1, x2, t) and s.serves == ((0, 3),)
        assert res.report is not None and res.report.feasible


# ---------------------------------------------------------------- battery and windows
# D(0,0), A(1,0), B(1,1), V = 1.1 (D-B is 1.41 km: B is reached through A). Capacity 3 kg takes
# the kit and two packs. Alone: D A D is 2 km at 6.5 kg = 40.625 Wh; D A B A D is 4 km at 6.5 kg
# = 81.25 Wh. Together D A B A D carries 7 kg: 87.5 Wh.
def _pair(battery: float, window_a: tuple[int, int], window_b: tuple[int, int]) -> Any:
    doc = _base("pair", 10, 1, [("D", 0, 0), ("A", 1, 0), ("B", 1, 1)], 1,
                battery=battery, move=1.1)
    doc["fleet"]["capacity"] = 3.0
    doc["deliveries"] = [_delivery("pa", "A", *window_a), _delivery("pb", "B", *window_b)]
    return parse(doc)


def _inserter(inst: Any, setting: str = "save-time") -> Inserter:
    return Inserter(inst, RouteGraph(inst), Weights(*SETTINGS[setting]))


def test_battery_refuses_an_insertion() -> None:
    wide = ((1, 8), (1, 7))  # B has the earlier deadline: it seeds the tour
    ins = _inserter(_pair(100.0, *wide))
    tours = ins.build()
    assert [t.deliveries for t in tours] == [(0, 1)]
    assert tours[0].timing(ins.inst, 0).energy == pytest.approx(87.5)
    ins = _inserter(_pair(85.0, *wide))
    seed = ins.dedicated(1, 0)
    assert seed is not None and seed.tour.timing(ins.inst, 0).energy == pytest.approx(81.25)
    assert ins.best_insertion(seed.tour, 0) is None
    assert sorted(t.deliveries for t in ins.build()) == [(0,), (1,)]
    res = heuristic(ins.inst, 2, setting="save-time")
    assert res.status == "feasible" and res.report is not None and res.report.feasible


def test_time_window_refuses_an_insertion() -> None:
    # A due in epoch 1, B (two moves away) in epoch 2: D A B A D serves both
    ins = _inserter(_pair(200.0, (1, 1), (2, 2)))
    seed = ins.dedicated(0, 0)
    assert seed is not None
    ok = ins.best_insertion(seed.tour, 1)
    assert ok is not None and ok.tour.timing(ins.inst, 0).serve == (1, 2)
    # both due in epoch 3: one UAV cannot be at A and at B then
    ins = _inserter(_pair(200.0, (3, 3), (3, 3)))
    seed = ins.dedicated(0, 0)
    assert seed is not None and ins.best_insertion(seed.tour, 1) is None
    assert sorted(t.deliveries for t in ins.build()) == [(0,), (1,)]
    res = heuristic(ins.inst, 1)
    assert res.status == "no_plan" and "proven impossible" in res.message
    assert heuristic(ins.inst, 2).status == "feasible"


def test_waiting_for_a_window_costs_hover_energy() -> None:
    inst = _pair(200.0, (4, 8), (1, 8))
    ins = _inserter(inst)
    t = ins.dedicated(0, 0)
    assert t is not None
    # depart 0, at A in epoch 1, hover 3 epochs (0.5 km each at 6.5 kg), serve at 4, land at 5
    tm = t.tour.timing(inst, 0)
    assert tm.serve == (4,) and tm.land == 5
    assert tm.energy == pytest.approx(2 * 20.3125 + 3 * 0.5 * 20.3125)
    assert t.tour.departures(inst) == (0, 7)  # departing at 7 reaches A at 8, the deadline
    assert t.tour.timing(inst, 3).energy == pytest.approx(2 * 20.3125)  # at 3: no wait
    s = t.tour.sortie(inst, 0)
    a = inst.location_id("A")
    assert s.path == (a, a, a, a) and s.end_epoch == 5


# ---------------------------------------------------------------- the three settings
# D(0,0), T(1,0): direct in one move; C(0.5,0.5) and M(0.5,-0.5) two moves each (1.41 km). Zone
# zc is covered from C only, zone zm monitored from M only. Saving time flies straight, privileging
# coverage goes through C, privileging monitoring through M.
def _settings() -> Any:
    doc = _base("settings", 8, 1, [("D", 0, 0), ("T", 1, 0), ("C", 0.5, 0.5),
                                   ("M", 0.5, -0.5)], 2, move=1.1)
    doc["deliveries"] = [_delivery("p", "T", 1, 6)]
    doc["demand"]["coverage"][0] = [1.0] * 8
    doc["demand"]["monitoring"][1] = [1.0] * 8
    doc["quality"]["coverage"][2][0] = 1.0
    doc["quality"]["monitoring"][3][1] = 1.0
    return parse(doc)


def test_each_setting_chooses_its_own_route() -> None:
    inst = _settings()
    d, t, c, m = _ids(inst, "D", "T", "C", "M")
    g = RouteGraph(inst)
    np.testing.assert_allclose(g.location_value[[c, m]], [[1.0, 0.0], [0.0, 1.0]])
    expect = {"save-time": ((d, t), (t, d)), "privilege-coverage": ((d, c, t), (t, c, d)),
              "privilege-monitoring": ((d, m, t), (t, m, d))}
    for name, (out, back) in expect.items():
        tours = _inserter(inst, name).build()
        assert [tuple(r.path) for r in tours[0].routes] == [out, back], name
        res = heuristic(inst, 1, setting=name, service=False)
        assert res.status == "feasible" and res.report is not None and res.report.feasible
    # coverage through C: the checker sees coverage served only under that setting
    cov = heuristic(inst, 1, setting="privilege-coverage", service=False).report
    fast = heuristic(inst, 1, setting="save-time", service=False).report
    assert cov is not None and fast is not None
    assert cov.phi["coverage"] is not None
    assert cov.phi["coverage"] > 0 and fast.phi["coverage"] == 0


def test_weights_and_settings_are_validated() -> None:
    assert resolve_weights() == (Weights(1.0, 0.0), "privilege-coverage")
    assert resolve_weights(alpha1=0.0, alpha2=1.0)[1] == "privilege-monitoring"
    assert resolve_weights(alpha1=0.3, alpha2=0.3)[1] is None
    with pytest.raises(ValueError, match="α1 \\+ α2"):
        resolve_weights(alpha1=0.7, alpha2=0.5)
    with pytest.raises(ValueError, match="unknown setting"):
        resolve_weights("fast")
    with pytest.raises(ValueError, match="not both"):
        resolve_weights("save-time", alpha1=0.5)


def test_service_tours_add_service_and_pass_the_checker() -> None:
    inst = _settings()
    lone = heuristic(inst, 2, service=False)
    full = heuristic(inst, 2)
    assert lone.report is not None and full.report is not None
    assert full.report.feasible
    assert full.objective is not None and lone.objective is not None
    assert full.objective >= lone.objective
    assert sum(len(s) for s in full.schedules) > sum(len(s) for s in lone.schedules)
    assert check(inst, full.plan).objective == pytest.approx(full.objective)  # type: ignore[arg-type]


def test_without_deliveries_service_tours_reach_the_hand_optimum() -> None:
    # tiny-hover (tests/tiny.py): hovering at A in epochs 1 and 2 is optimal, J = 0.5005
    from tests.tiny import instance_doc

    inst = parse(instance_doc("tiny-hover"))
    r = heuristic(inst, 1)
    assert r.status == "feasible" and r.tours == [] and r.delivery_uavs == 0
    assert r.objective == pytest.approx(0.5005, abs=1e-9)


def test_a_delivery_beyond_the_battery_with_the_kit_is_explained() -> None:
    # tiny-delivery: with radio, camera and the pack (6.5 kg) the 4 km round trip needs
    # 4 · 20.3125 = 81.25 Wh > 60 Wh, so the full policy has no plan (tests/tiny.py)
    from tests.tiny import instance_doc

    r = heuristic(parse(instance_doc("tiny-delivery")), 2)
    assert r.status == "no_plan" and r.plan is None
    assert r.message == ("delivery p0: the round trip to B needs at least 81.2 Wh, more than "
                         "the battery 60 Wh")
