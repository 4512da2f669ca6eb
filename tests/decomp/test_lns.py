"""Fix-and-reprice: the other UAVs' columns, one UAV re-optimised, deadlines."""

from __future__ import annotations

import dataclasses
import time
import types
from typing import Any

import pytest

import instances
from decomp.generation import ColumnGeneration
from decomp.lns import (
    MIN_SEARCH_S,
    ORDERS,
    dependents,
    improve,
    plan_columns,
    rebase,
    round_robin,
    uav_order,
)
from decomp.master import MasterLP
from decomp.pricing.labeling import ALL_EQUIPMENT_SETS
from formulations.check import check
from formulations.plan import Plan, Sortie, plan_from_dict
from formulations.repair import repair
from tests.decomp.roots import converged_root
from tests.tiny import TINY, instance_doc, plan_doc

RELAY_OPTIMUM = TINY["tiny-relay"][1][2][2]          # 0.25025


def _solve_paths(inst: instances.Instance, n: int) -> Any:
    def solve_paths(cands: list[Sortie], required: list[Sortie], req_cls: list[int],
                    hint: list[Sortie], hint_cls: list[int]) -> tuple[Plan | None, float | None]:
        r = repair(inst, n, cands, required=required, hint=required + hint, time_limit=20,
                   method="cg", required_classes=req_cls, hint_classes=req_cls + hint_cls)
        if r.plan is None:
            return None, None
        rep = check(inst, r.plan)
        assert rep.feasible and rep.objective == pytest.approx(r.objective, abs=1e-6)
        return r.plan, rep.objective
    return solve_paths


def _camera_alone(inst: instances.Instance) -> Plan:
    """tiny-relay's optimal plan for 2 UAVs without its relay UAV: the camera UAV at A can send
    nothing, so J = 0."""
    doc = plan_doc("tiny-relay", 2, inst.content_hash)
    doc["uavs"][1]["sorties"] = []
    doc["service"], doc["transfers"] = [], []
    return plan_from_dict(doc, inst)


def test_plan_columns_carry_the_plans_own_service() -> None:
    # tiny-relay's optimum: the camera UAV serves monitoring 0.5 at A (q = 1) in epochs 1, 2
    inst = instances.parse(instance_doc("tiny-relay"))
    plan = plan_from_dict(plan_doc("tiny-relay", 2, inst.content_hash), inst)
    cols = plan_columns(inst, plan)
    assert [c.sortie.path for c in cols] == [plan.uavs[0].sorties[0].path,
                                             plan.uavs[1].sorties[0].path]
    mon = instances.MISSIONS.index("monitoring")
    assert cols[0].capacity == ((1, mon, 0, 0.5), (2, mon, 0, 0.5))
    assert cols[1].capacity == ()            # the relay UAV serves no zone
    assert cols[0].energy == pytest.approx(plan.uavs[0].sorties[0].energy(inst))
    assert [c.sortie for c in plan_columns(inst, plan, skip=0)] == [plan.uavs[1].sorties[0]]


def test_repricing_the_idle_uav_against_the_camera_uav_finds_the_relay() -> None:
    # UAV 0 re-optimised (UAV 1 idle, so no sortie is required) takes both UAVs: the camera
    # sortie and its relay at R, the 2-UAV optimum; UAV 1, re-optimised next beside that plan,
    # cannot improve it
    inst = instances.parse(instance_doc("tiny-relay"))
    start = _camera_alone(inst)
    assert check(inst, start).objective == pytest.approx(0.0, abs=1e-12)
    cg = converged_root(inst, 2)
    seen: list[tuple[Plan, float]] = []
    plan, j, info = improve(cg, start, 0.0, _solve_paths(inst, 2), deadline=lambda: False,
                            pairs=False, on_improve=lambda p, v: seen.append((p, v)))
    assert j == pytest.approx(RELAY_OPTIMUM, abs=1e-6)
    assert check(inst, plan).objective == pytest.approx(j, abs=1e-9)
    assert info == {"tried": 2, "improved": 1}
    assert cg.master.lower_bounds == {}      # the fixings are released
    # the improvement was reported as it was found: the plan returned, with its J
    assert len(seen) == 1 and seen[0][0] is plan and seen[0][1] == j


def test_nothing_is_tried_past_the_deadline() -> None:
    inst = instances.parse(instance_doc("tiny-relay"))
    start = _camera_alone(inst)
    cg = converged_root(inst, 2)
    plan, j, info = improve(cg, start, 0.0, _solve_paths(inst, 2), deadline=lambda: True)
    assert plan is start and j == 0.0 and info == {"tried": 0, "improved": 0}
    # a UAV is not started when the last one (here: the expected first one) took longer than
    # the time left
    plan, j, info = improve(cg, start, 0.0, _solve_paths(inst, 2), deadline=lambda: False,
                            remaining=lambda: 1.0, first_step=5.0)
    assert plan is start and info["tried"] == 0


@pytest.mark.parametrize("min_step_s, tried", [(0.2, 2), (10.0, 1)])
def test_a_step_starts_with_less_time_than_the_last_one_took_when_it_holds_min_step_s(
        monkeypatch: pytest.MonkeyPatch, min_step_s: float, tried: int) -> None:
    # each integer master takes 1 s and 0.6 s are left: the second UAV's step starts (with
    # 0.6 s, not the 1 s the last step took) when MIN_STEP_S fits in them, and not when
    # neither does
    inst = instances.parse(instance_doc("tiny-relay"))
    start = _camera_alone(inst)
    cg = converged_root(inst, 2)
    solve = _solve_paths(inst, 2)
    import decomp.lns as lns

    monkeypatch.setattr(lns, "MIN_STEP_S", min_step_s)

    def slow(*args: Any, **kw: Any) -> tuple[Plan | None, float | None]:
        time.sleep(1.0)
        return solve(*args, **kw)

    _, _, info = improve(cg, start, 0.0, slow, deadline=lambda: False, pairs=False,
                         remaining=lambda: 0.6)
    assert info["tried"] == tried


def test_a_repricing_the_deadline_ends_midway_still_goes_to_the_integer_master() -> None:
    # tiny-relay from the camera UAV alone (J = 0), on a master with no columns yet: freeing
    # UAV 0 takes three re-pricing iterations (two that add columns, one that converges).
    # A deadline after the first still hands its one candidate to the integer master, which
    # reaches the optimum with its relay candidates; before, the step was given up, and the
    # time to the end of the solve stayed idle (4.2 s of sf-small's 30 s at the median)
    inst = instances.parse(instance_doc("tiny-relay"))
    start = _camera_alone(inst)
    cg = ColumnGeneration(inst, MasterLP(inst, 2), [list(ALL_EQUIPMENT_SETS)], beta=0.0)
    calls: list[int] = []
    solve = _solve_paths(inst, 2)

    def solve_paths(cands: list[Sortie], *args: Any) -> tuple[Plan | None, float | None]:
        calls.append(len(cands))
        return solve(cands, *args)

    plan, j, info = improve(cg, start, 0.0, solve_paths, deadline=lambda: len(cg.stats) >= 1,
                            pairs=False)
    assert len(cg.stats) == 1 and cg.stats[0].new_columns > 0     # cut short, not converged
    assert calls == [1] and info == {"tried": 1, "improved": 1}
    assert j == pytest.approx(RELAY_OPTIMUM, abs=1e-6)
    assert check(inst, plan).objective == pytest.approx(j, abs=1e-9)
    assert cg.master.lower_bounds == {}
    # a re-pricing that leaves less than MIN_SEARCH_S of the steps' time gives up: its
    # integer master would end past it
    cg = ColumnGeneration(inst, MasterLP(inst, 2), [list(ALL_EQUIPMENT_SETS)], beta=0.0)
    calls.clear()
    plan, j, info = improve(cg, start, 0.0, solve_paths, deadline=lambda: len(cg.stats) >= 1,
                            remaining=lambda: 10.0 if not cg.stats else MIN_SEARCH_S / 2,
                            pairs=False)
    assert len(cg.stats) == 1 and calls == [] and info == {"tried": 0, "improved": 0}
    assert plan is start and cg.master.lower_bounds == {}


class _Later:
    """A :class:`decomp.lns.Pending` that solves when its result is asked for."""

    def __init__(self, log: list[str], solve: Any, *args: Any) -> None:
        self.log, self.solve, self.args = log, solve, args
        self.log.append("launched")

    def result(self) -> tuple[Plan | None, float | None]:
        self.log.append("result")
        return self.solve(*self.args)

    def cancel(self) -> None:
        self.log.append("cancel")


def test_the_second_search_of_each_step_is_kept_when_better() -> None:
    # every step's integer master runs twice: here the in-process one finds nothing and the
    # launched one solves, so the 2-UAV optimum can only come from the launched search
    inst = instances.parse(instance_doc("tiny-relay"))
    start = _camera_alone(inst)
    cg = converged_root(inst, 2)
    log: list[str] = []
    solve = _solve_paths(inst, 2)
    plan, j, info = improve(cg, start, 0.0, lambda *a: (None, None), deadline=lambda: False,
                            rounds=2, launch=lambda *a: _Later(log, solve, *a))
    assert j == pytest.approx(RELAY_OPTIMUM, abs=1e-6)
    assert check(inst, plan).objective == pytest.approx(j, abs=1e-9)
    # UAV 0 reaches the optimum, UAV 1 and a second pass find nothing more, nor does the pair
    assert info == {"tried": 5, "improved": 1}
    assert log == ["launched", "result", "cancel"] * 5
    assert cg.master.lower_bounds == {}


def test_round_robin_lists_every_pair_in_disjoint_rounds() -> None:
    assert round_robin(1) == [] and round_robin(2) == [(0, 1)]
    for n in (3, 4, 5, 6, 9):
        pairs = round_robin(n)
        assert sorted(pairs) == [(a, b) for a in range(n) for b in range(a + 1, n)]
        per_round = n // 2
        for r in range(0, len(pairs), per_round):
            uavs = [d for pair in pairs[r:r + per_round] for d in pair]
            assert len(uavs) == len(set(uavs))


def test_a_pair_of_uavs_moves_a_plan_no_single_uav_can(monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-relay, 2 UAVs, from the camera-only plan: with both UAVs free the pair step alone
    # reaches the optimum. Single steps are made to fail (their re-pricing gives no request), so
    # the gain must come from the pair: tried 2 singles (no request), then the pair
    import decomp.lns as lns

    inst = instances.parse(instance_doc("tiny-relay"))
    start = _camera_alone(inst)
    cg = converged_root(inst, 2)
    real = lns._request
    seen: list[tuple[int, ...]] = []

    def only_pairs(cg_: Any, plan: Plan, free: tuple[int, ...], *a: Any) -> Any:
        seen.append(free)
        return real(cg_, plan, free, *a) if len(free) == 2 else None

    monkeypatch.setattr(lns, "_request", only_pairs)
    plan, j, info = improve(cg, start, 0.0, _solve_paths(inst, 2), deadline=lambda: False,
                            rounds=2)
    assert j == pytest.approx(RELAY_OPTIMUM, abs=1e-6)
    assert check(inst, plan).objective == pytest.approx(j, abs=1e-9)
    # singles (nothing), the pair (the optimum), singles again (nothing), the pair (nothing)
    assert seen == [(0,), (1,), (0, 1), (0,), (1,), (0, 1)]
    assert info == {"tried": 2, "improved": 1}
    assert cg.master.lower_bounds == {}


def _swapped(plan: Plan) -> Plan:
    """``plan`` with its two UAVs' numbers exchanged (their service and transfers too)."""
    other = {0: 1, 1: 0}
    return dataclasses.replace(
        plan, uavs=plan.uavs[::-1],
        service=tuple(dataclasses.replace(s, uav=other[s.uav]) for s in plan.service),
        transfers=tuple(dataclasses.replace(t, sender=other[t.sender],
                                            receiver=other.get(t.receiver, t.receiver))
                        for t in plan.transfers))


def test_a_uavs_dependents_are_the_pairs_that_fall_without_its_service() -> None:
    # tiny-relay's optimum: UAV 0 monitors A in epochs 1 and 2 (μ 0.5 each, q 1, demand 1 per
    # epoch), so the windows [0, 1], [1, 2], [2, 3] have σ 0.25, 0.5, 0.25 and θ = 0.25;
    # without UAV 0 all three fall to 0, without the relay UAV 1 none falls (its radio time
    # carries the data but serves no zone)
    inst = instances.parse(instance_doc("tiny-relay"))
    plan = plan_from_dict(plan_doc("tiny-relay", 2, inst.content_hash), inst)
    assert dependents(inst, plan) == [3, 0]
    assert uav_order(inst, plan) == [0, 1]
    assert uav_order(inst, plan, "most_dependents") == [0, 1]
    assert uav_order(inst, plan, "fewest_dependents") == [1, 0]
    swapped = _swapped(plan)
    assert check(inst, swapped).objective == pytest.approx(check(inst, plan).objective)
    assert dependents(inst, swapped) == [0, 3]
    assert uav_order(inst, swapped, "most_dependents") == [1, 0]
    # on the plateau at zero (epoch 1's service taken out: the window [0, 1] gets none, θ = 0)
    # a UAV's dependents are the pairs it alone serves: [1, 2] and [2, 3], σ 0.25 each
    zero = dataclasses.replace(plan, service=tuple(s for s in plan.service if s.epoch != 1))
    assert check(inst, zero).theta == 0.0
    assert dependents(inst, zero) == [2, 0]
    assert uav_order(inst, zero, "fewest_dependents") == [1, 0]
    with pytest.raises(ValueError, match="order must be one of"):
        uav_order(inst, plan, "random")


@pytest.mark.parametrize("pipelined", [False, True])
@pytest.mark.parametrize("order", ORDERS)
def test_a_single_pass_frees_the_uavs_in_the_order_asked(
        monkeypatch: pytest.MonkeyPatch, order: str, pipelined: bool) -> None:
    # tiny-relay's optimum (UAV 0 has 3 dependents, UAV 1 none) and the same plan with the
    # UAVs swapped (UAV 1 has the 3); every re-pricing is made to give no request, so one single
    # pass (and no pair: pairs=False) shows the order of the steps, in the plain and in the
    # pipelined pass alike
    import decomp.lns as lns

    inst = instances.parse(instance_doc("tiny-relay"))
    optimum = plan_from_dict(plan_doc("tiny-relay", 2, inst.content_hash), inst)
    seen: list[tuple[int, ...]] = []

    def nothing(cg_: Any, plan_: Plan, free: tuple[int, ...], *a: Any) -> None:
        seen.append(free)

    monkeypatch.setattr(lns, "_request", nothing)
    ahead = (lambda *a: pytest.fail("no request, no integer master")) if pipelined else None
    expected = {"index": ([(0,), (1,)], [(0,), (1,)]),
                "most_dependents": ([(0,), (1,)], [(1,), (0,)]),
                "fewest_dependents": ([(1,), (0,)], [(0,), (1,)])}[order]
    for plan, steps in zip((optimum, _swapped(optimum)), expected, strict=True):
        seen.clear()
        out, j, info = improve(types.SimpleNamespace(inst=inst),  # type: ignore[arg-type]
                               plan, 0.25, lambda *a: pytest.fail("no integer master"),
                               deadline=lambda: False, pairs=False, order=order, ahead=ahead)
        assert out is plan and info == {"tried": 0, "improved": 0}
        assert seen == steps
    with pytest.raises(ValueError, match="order must be one of"):
        improve(types.SimpleNamespace(inst=inst), optimum, 0.25,  # type: ignore[arg-type]
                lambda *a: (None, None), deadline=lambda: False, order="reverse")


def _two_zone_hover() -> instances.Instance:
    """tiny-hover with a second zone z1, covered from A at quality 0.5, demand 1 per epoch."""
    doc = instance_doc("tiny-hover")
    doc["zones"].append({"name": "z1", "x": 1.0, "y": 0.5})
    doc["demand"]["coverage"].append([1.0] * 4)
    doc["demand"]["monitoring"].append([0.0] * 4)
    for mission in ("coverage", "monitoring"):
        for row in doc["quality"][mission]:
            row.append(0.0)
    doc["quality"]["coverage"][1][1] = 0.5
    return instances.parse(doc)


def _hover_plan(inst: instances.Instance, mu: list[tuple[float, float]]) -> Plan:
    """One UAV hovering at A in epochs 1 and 2 with coverage μ(z0), μ(z1) in each."""
    doc = plan_doc("tiny-hover", 1, inst.content_hash)
    doc["service"] = [{"uav": 0, "epoch": k, "mission": "coverage", "zone": z, "value": v}
                      for k, pair in zip((1, 2), mu) for z, v in zip(("z0", "z1"), pair)]
    return plan_from_dict(doc, inst)


def _scripted_search(monkeypatch: pytest.MonkeyPatch, inst: instances.Instance, start: Plan,
                     answers: list[Plan]) -> tuple[Any, Any, list[Any]]:
    """``improve``'s column generation and integer master for a scripted search: no
    re-pricing (an empty request), a plain step answers ``start``, a step with a floor the next
    of ``answers`` (then nothing); the floors asked for are recorded."""
    import decomp.lns as lns

    monkeypatch.setattr(lns, "_request", lambda *a: ([], [], [], [], []))
    left = list(answers)
    floors: list[Any] = []

    def solve_paths(*request: Any, **kw: Any) -> tuple[Plan | None, float | None]:
        floors.append(kw.get("floor"))
        p = start if kw.get("floor") is None else left.pop(0) if left else None
        return (None, None) if p is None else (p, check(inst, p).objective)

    return types.SimpleNamespace(inst=inst), solve_paths, floors


@pytest.mark.parametrize("lift", [None, 1.0])
def test_a_plan_that_lifts_the_pairs_at_theta_moves_the_search(
        monkeypatch: pytest.MonkeyPatch, lift: float | None) -> None:
    # Two zones, windows k = 1, 2, 3 over [k-1, k] (N = 2), y(z0) = μ(z0), y(z1) = μ(z1) / 2.
    # start:  μ = (.6, .4), (.6, .4): σ(z0) = (.3, .6, .3), σ(z1) = (.1, .2, .1), θ = .1,
    #         φ = 1.6 / 8, J = .1002; lift level θ·2 = .2: mean min(σ, .2) = 1.0 / 6
    # side:   μ = (.6, .4), (.4, .6): σ(z0) = (.3, .5, .2), σ(z1) = (.1, .25, .15), θ = .1,
    #         J = .1001875 (lower), mean min(σ, .2) = 1.05 / 6 (higher): a move on the plateau
    # better: μ = (.4, .6), (.4, .6): σ(z0) = (.2, .4, .2), σ(z1) = (.15, .3, .15), θ = .15,
    #         J = .150175
    # Plain steps (no floor) find nothing better than the start. Without lift the search ends
    # there; with it, steps with the floor follow: the first moves sideways, the next reaches
    # the better plan, after which plain steps come again (nothing), then the floor (nothing).
    import decomp.lns as lns

    inst = _two_zone_hover()
    start = _hover_plan(inst, [(0.6, 0.4), (0.6, 0.4)])
    side = _hover_plan(inst, [(0.6, 0.4), (0.4, 0.6)])
    better = _hover_plan(inst, [(0.4, 0.6), (0.4, 0.6)])
    for plan, j in ((start, 0.1002), (side, 0.1001875), (better, 0.150175)):
        rep = check(inst, plan)
        assert rep.feasible and rep.objective == pytest.approx(j, abs=1e-12)
    cg, solve_paths, floors = _scripted_search(monkeypatch, inst, start, [side, better])
    plan, j, info = improve(cg, start, 0.1002, solve_paths, deadline=lambda: False,
                            rounds=5, lift=lift)
    if lift is None:
        assert plan is start and j == pytest.approx(0.1002, abs=1e-12)
        assert info == {"tried": 1, "improved": 0} and floors == [None]
    else:
        assert plan is better and j == pytest.approx(0.150175, abs=1e-12)
        assert info == {"tried": 5, "improved": 1, "lifted": 1}
        # the level follows the current θ: .2 at the start and beside it, then .3
        assert [None if f is None else f[0] for f in floors] == \
            [None, pytest.approx(0.2), pytest.approx(0.2), None, pytest.approx(0.3)]
        assert {f[1] for f in floors if f is not None} == {lns.LIFT_WEIGHT}
    with pytest.raises(ValueError, match="lift"):
        improve(cg, start, 0.1002, solve_paths, deadline=lambda: False, lift=-0.5)


@pytest.mark.parametrize("zero_level", [None, 0.1])
def test_on_the_plateau_at_zero_plans_that_serve_more_pairs_move_the_search(
        monkeypatch: pytest.MonkeyPatch, zero_level: float | None) -> None:
    # The two zones of the test above, y(z0) = μ(z0), y(z1) = μ(z1) / 2, N = 2, Σn = 8.
    # start:  μ = (1, 0), (1, 0): z1 never served, θ = 0, φ = 2 / 8, J = .00025;
    #         level .1: mean min(σ, .1) = (.1 + .1 + .1 + 0 + 0 + 0) / 6 = .05
    # side:   μ = (1, 0), (.5, .5): σ(z1) = (0, .125, .125), θ = 0, J = .00021875 (lower),
    #         mean min(σ, .1) = .5 / 6 (higher): a move on the plateau at zero
    # better: μ = (.5, .5), (.5, .5): σ(z1) = (.125, .25, .125), θ = .125, J = .1251875
    # A plain step (no floor) answers the start, so without zero_level the search ends there.
    # With it, every step while θ = 0 has the floor at that level whatever ``lift`` is: the
    # first moves sideways, the next reaches the better plan; plain steps follow (nothing).
    import decomp.lns as lns

    inst = _two_zone_hover()
    start = _hover_plan(inst, [(1.0, 0.0), (1.0, 0.0)])
    side = _hover_plan(inst, [(1.0, 0.0), (0.5, 0.5)])
    better = _hover_plan(inst, [(0.5, 0.5), (0.5, 0.5)])
    for plan, j, theta in ((start, 0.00025, 0.0), (side, 0.00021875, 0.0),
                           (better, 0.1251875, 0.125)):
        rep = check(inst, plan)
        assert rep.feasible and rep.objective == pytest.approx(j, abs=1e-12)
        assert rep.theta == pytest.approx(theta, abs=1e-12)
    cg, solve_paths, floors = _scripted_search(monkeypatch, inst, start, [side, better])
    plan, j, info = improve(cg, start, 0.00025, solve_paths, deadline=lambda: False,
                            rounds=5, zero_level=zero_level)
    if zero_level is None:
        assert plan is start and j == pytest.approx(0.00025, abs=1e-12)
        assert info == {"tried": 1, "improved": 0} and floors == [None]
    else:
        assert plan is better and j == pytest.approx(0.1251875, abs=1e-12)
        assert info == {"tried": 3, "improved": 1, "lifted": 1}
        assert floors == [(0.1, lns.LIFT_WEIGHT), (0.1, lns.LIFT_WEIGHT), None]
    with pytest.raises(ValueError, match="zero_level"):
        improve(cg, start, 0.00025, solve_paths, deadline=lambda: False, zero_level=0.0)


def test_near_adds_the_pool_paths_of_highest_reduced_cost() -> None:
    # sf-micro, 2 UAVs, UAV 0 of the constructive plan freed: without ``near`` the candidates
    # are the restricted master's positive columns (and the UAV's own sorties); with near = 5,
    # exactly the 5 further distinct paths of highest reduced cost at its duals join them
    import numpy as np

    import decomp.lns as lns
    from formulations.greedy import greedy_plan
    from formulations.repair import path_key

    inst = instances.load("sf-micro")
    start = greedy_plan(inst, 2)
    cg = converged_root(inst, 2)
    base = lns._request(cg, start, (0,), 50, lambda: False)
    assert base is not None
    rc = cg.master.reduced_costs()        # at the restricted master's last duals
    more = lns._request(cg, start, (0,), 50, lambda: False, near=5)
    assert more is not None
    before = {path_key(s) for s in base[0]}
    added = {path_key(s) for s in more[0]} - before
    assert len(added) == 5
    pool = cg.master.pool.sorties
    fixed = {path_key(c.sortie) for c in lns.plan_columns(inst, start, skip=0)}
    best: list[tuple[object, ...]] = []
    for j in np.argsort(-rc, kind="stable"):
        key = path_key(pool[j])
        if key not in before and key not in fixed and key not in best:
            best.append(key)
        if len(best) == 5:
            break
    assert added == set(best)
    assert cg.master.lower_bounds == {}


def test_freeing_the_relay_uav_keeps_the_restricted_master_feasible() -> None:
    # tiny-relay's optimum with a master that holds no column yet: UAV 0's camera data at A
    # (network down) reaches Ω only through UAV 1's relay at R. With UAV 0 fixed and UAV 1
    # freed, the Ω-capacity rows need radio time that only UAV 1's own sortie gives, so the
    # restricted master must hold it (it was infeasible, and the step was skipped)
    import decomp.lns as lns
    from decomp.generation import ColumnGeneration
    from decomp.master import MasterLP
    from decomp.pricing.labeling import ALL_EQUIPMENT_SETS

    inst = instances.parse(instance_doc("tiny-relay"))
    plan = plan_from_dict(plan_doc("tiny-relay", 2, inst.content_hash), inst)
    cg = ColumnGeneration(inst, MasterLP(inst, 2), [list(ALL_EQUIPMENT_SETS)], beta=0.0)
    request = lns._request(cg, plan, (1,), 50, lambda: False)
    assert request is not None
    cands, required, _, hint, _ = request
    assert required == [plan.uavs[0].sorties[0]] and hint == [plan.uavs[1].sorties[0]]
    p, j = _solve_paths(inst, 2)(*request)
    assert j == pytest.approx(RELAY_OPTIMUM, abs=1e-6)
    assert cg.master.lower_bounds == {}


def test_rebase_takes_the_freed_sorties_out_of_the_new_plan() -> None:
    # tiny-relay's optimum P: UAV 0 films at A, UAV 1 relays at R. A request made for UAV 0 of
    # P keeps its candidates and hint; on P with the UAVs listed the other way round, its
    # required sorties are the relay sortie alone; on the camera-only plan S, nothing is
    # required (S flies the camera sortie and nothing else); a request for UAV 1 of P has no
    # base on S (S does not fly the relay sortie)
    inst = instances.parse(instance_doc("tiny-relay"))
    best = plan_from_dict(plan_doc("tiny-relay", 2, inst.content_hash), inst)
    camera, relay = best.uavs[0].sorties[0], best.uavs[1].sorties[0]
    request = ([camera, relay], [relay], [0], [camera], [0])
    assert rebase(request, best, best, (0,)) is request
    swapped = dataclasses.replace(best, uavs=(best.uavs[1], best.uavs[0]))
    assert rebase(request, best, swapped, (0,)) == ([camera, relay], [relay], [0], [camera], [0])
    start = _camera_alone(inst)
    assert rebase(request, best, start, (0,)) == ([camera, relay], [], [], [camera], [0])
    assert rebase(([relay], [camera], [0], [relay], [0]), best, start, (1,)) is None


def test_a_pipelined_pass_prices_the_next_uav_while_the_last_one_searches(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-relay from the camera-only plan, the integer masters "elsewhere" (solved when their
    # result is asked for): UAV 1 is priced before UAV 0's result is in, against the camera-
    # only plan; UAV 0's step reaches the optimum, so UAV 1's request is rebased on it (both
    # optimal sorties required, UAV 1 flying nothing in the plan it was priced against)
    import decomp.lns as lns

    inst = instances.parse(instance_doc("tiny-relay"))
    start = _camera_alone(inst)
    cg = converged_root(inst, 2)
    log: list[str] = []
    launched: list[tuple[Any, ...]] = []
    real = lns._request

    def request(cg_: Any, plan: Plan, free: tuple[int, ...], *a: Any) -> Any:
        log.append(f"price {free[0]}")
        return real(cg_, plan, free, *a)

    def ahead(*a: Any) -> _Later:
        launched.append(a)
        return _Later(log, _solve_paths(inst, 2), *a)

    monkeypatch.setattr(lns, "_request", request)
    plan, j, info = improve(cg, start, 0.0, lambda *a: (None, None), deadline=lambda: False,
                            pairs=False, ahead=ahead)
    assert j == pytest.approx(RELAY_OPTIMUM, abs=1e-6)
    assert check(inst, plan).objective == pytest.approx(j, abs=1e-9)
    assert log == ["price 0", "launched", "price 1", "result", "launched", "result"]
    assert info == {"tried": 2, "improved": 1}
    assert len(launched[1][1]) == 2 and launched[1][3] == []   # rebased: required, hint
    assert cg.master.lower_bounds == {}
    with pytest.raises(ValueError, match="ahead and launch"):
        improve(cg, start, 0.0, lambda *a: (None, None), deadline=lambda: False, ahead=ahead,
                launch=ahead)


def test_ctrl_c_returns_the_best_plan_found_so_far() -> None:
    # UAV 0's step reaches the optimum; Ctrl-C comes in UAV 1's integer master
    inst = instances.parse(instance_doc("tiny-relay"))
    start = _camera_alone(inst)
    cg = converged_root(inst, 2)
    solve = _solve_paths(inst, 2)
    calls: list[int] = []

    def solve_then_interrupt(*a: Any) -> tuple[Plan | None, float | None]:
        calls.append(1)
        if len(calls) > 1:
            raise KeyboardInterrupt
        return solve(*a)

    plan, j, info = improve(cg, start, 0.0, solve_then_interrupt, deadline=lambda: False)
    assert j == pytest.approx(RELAY_OPTIMUM, abs=1e-6)
    assert check(inst, plan).objective == pytest.approx(j, abs=1e-9)
    assert info == {"tried": 2, "improved": 1, "interrupted": True}
    assert cg.master.lower_bounds == {}



def _split_cover(inst: instances.Instance) -> Plan:
    """tiny-delivery with 2 UAVs: UAV 0 covers z0 from A in epochs 1 and 3, in two sorties
    (grounded at D in epoch 2), and UAV 1 flies the delivery (A, B, A in epochs 1-3).
    Windows of 2 epochs: σ = 1/3, 2/3, 1/3, so θ = 1/3 and J = 1/3 + 0.001 · 2/5."""
    doc = plan_doc("tiny-delivery", 2, inst.content_hash)
    hop = {"from": "D", "to": "D", "path": ["A"], "equipment": ["radio"], "items": [],
           "serves": []}
    delivery = doc["uavs"][0]
    doc["uavs"] = [{"start": "D", "sorties": [{**hop, "depart": 0, "land": 2},
                                              {**hop, "depart": 2, "land": 4}]}, delivery]
    doc["service"] = [{"uav": 0, "epoch": k, "mission": "coverage", "zone": "z0", "value": 1.0}
                      for k in (1, 3)]
    return plan_from_dict(doc, inst)


SPLIT_J = 1 / 3 + 0.001 * 2 / 5


def test_a_local_optimum_starts_again_from_the_next_plan(monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-delivery, 2 UAVs. From the split-cover plan (J = SPLIT_J) no step finds anything:
    # singles and the pair end at a local optimum. The search then starts again from the
    # alternative (the delivery alone, the other UAV idle: J = 0), where the first single
    # step answers the hand optimum
    import decomp.lns as lns

    inst = instances.parse(instance_doc("tiny-delivery"))
    opt = plan_from_dict(plan_doc("tiny-delivery", 2, inst.content_hash), inst)
    idle = dataclasses.replace(opt, uavs=(opt.uavs[0], dataclasses.replace(
        opt.uavs[1], sorties=())), service=())
    split = _split_cover(inst)
    assert check(inst, split).objective == pytest.approx(SPLIT_J, abs=1e-9)
    j_opt, j_idle = check(inst, opt).objective, check(inst, idle).objective
    assert j_idle == pytest.approx(0.0, abs=1e-12) and j_opt > SPLIT_J
    starts: list[Plan] = []

    def request(cg_: Any, plan: Plan, free: tuple[int, ...], *a: Any) -> Any:
        starts.append(plan)
        return ([plan], [], [], [], [])

    def solve_paths(cands: list[Any], *a: Any) -> tuple[Plan | None, float | None]:
        return (opt, j_opt) if cands[0] is idle else (None, None)

    monkeypatch.setattr(lns, "_request", request)
    cg = types.SimpleNamespace(inst=inst)
    plan, j, info = improve(cg, split, SPLIT_J, solve_paths,  # type: ignore[arg-type]
                            deadline=lambda: False, restarts=[(idle, j_idle)])
    assert plan is opt and j == j_opt
    # split: 2 singles and the pair; then idle's first single (the optimum), from opt the
    # second single and (one single pass: rounds=1) the pair, which find nothing
    assert [p is split for p in starts] == [True] * 3 + [False] * 3
    assert starts[3] is idle and starts[4] is opt and starts[5] is opt
    assert info == {"tried": 6, "improved": 1, "restarted": 1}
    # without the alternative the search ends at the split plan
    starts.clear()
    plan, j, info = improve(cg, split, SPLIT_J, solve_paths,  # type: ignore[arg-type]
                            deadline=lambda: False)
    assert plan is split and info == {"tried": 3, "improved": 0}


def test_a_better_plan_from_elsewhere_becomes_the_current_one(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-delivery, 2 UAVs, from the split-cover plan, where no step finds anything. The
    # optimum arrives from elsewhere (the third time arrivals is asked: before UAV 1's step
    # of the first pass); the passes start again from it (two singles and the pair, which
    # find nothing) and it is the result. A plan from elsewhere below the best is ignored.
    import decomp.lns as lns

    inst = instances.parse(instance_doc("tiny-delivery"))
    opt = plan_from_dict(plan_doc("tiny-delivery", 2, inst.content_hash), inst)
    idle = dataclasses.replace(opt, uavs=(opt.uavs[0], dataclasses.replace(
        opt.uavs[1], sorties=())), service=())
    split = _split_cover(inst)
    j_opt, j_idle = check(inst, opt).objective, check(inst, idle).objective
    starts: list[Plan] = []

    def request(cg_: Any, plan: Plan, free: tuple[int, ...], *a: Any) -> Any:
        starts.append(plan)
        return ([plan], [], [], [], [])

    def solve_paths(cands: list[Any], *a: Any) -> tuple[Plan | None, float | None]:
        return (None, None)

    asked = 0

    def arrivals() -> tuple[Plan, float] | None:
        nonlocal asked
        asked += 1
        return (opt, j_opt) if asked == 3 else None

    monkeypatch.setattr(lns, "_request", request)
    cg = types.SimpleNamespace(inst=inst)
    plan, j, info = improve(cg, split, SPLIT_J, solve_paths,  # type: ignore[arg-type]
                            deadline=lambda: False, arrivals=arrivals)
    assert plan is opt and j == j_opt
    assert starts == [split, opt, opt, opt]
    assert info == {"tried": 4, "improved": 0, "adopted": 1}
    starts.clear()
    plan, j, info = improve(cg, split, SPLIT_J, solve_paths,  # type: ignore[arg-type]
                            deadline=lambda: False, arrivals=lambda: (idle, j_idle))
    assert plan is split and j == SPLIT_J and starts == [split] * 3
    assert info == {"tried": 3, "improved": 0, "adopted": 0}
