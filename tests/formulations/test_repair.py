"""The integer master: checker-feasible plans from the LP pool, exact relay, J as the MILP says."""

from __future__ import annotations

import time
import types
from typing import Any

import numpy as np
import pytest

import instances
from decomp.lp_bound import lp_bound
from formulations.check import check
from formulations.plan import Sortie
from formulations.repair import repair, spare_relays
from tests.formulations.optima import SF_MICRO_HASH, SF_MICRO_OPTIMUM
from tests.tiny import TINY, instance_doc

CASES = [(name, n) for name, (_, by_n) in sorted(TINY.items()) for n in by_n]


@pytest.mark.parametrize(("name", "uavs"), CASES)
def test_tiny_integer_plan_is_feasible(name: str, uavs: int) -> None:
    inst = instances.parse(instance_doc(name))
    optimum = TINY[name][1][uavs][2]
    pool = lp_bound(inst, uavs).master
    assert pool is not None
    res = repair(inst, uavs, [c.sortie for c in pool.columns], time_limit=20)
    assert res.plan is not None and res.objective is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(res.objective, abs=1e-6)
    if res.status == "optimal":
        assert res.milp_objective == pytest.approx(rep.objective, abs=1e-6)
    assert rep.objective <= optimum + 1e-6
    assert len(res.plan.uavs) == uavs


@pytest.mark.parametrize("name", ["tiny-hover", "tiny-relay"])
def test_tiny_two_uavs_reach_the_optimum(name: str) -> None:
    # tiny-relay needs the exact relay: the camera UAV at A sends to the radio UAV at R.
    inst = instances.parse(instance_doc(name))
    master = lp_bound(inst, 2).master
    assert master is not None
    res = repair(inst, 2, [c.sortie for c in master.columns], time_limit=20)
    assert res.status == "optimal"
    assert res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(TINY[name][1][2][2], abs=1e-6)
    if name == "tiny-relay":
        assert any(t.receiver >= 0 for t in res.plan.transfers)


def test_sf_micro_three_uavs_is_feasible() -> None:
    inst = instances.load("sf-micro")
    assert inst.content_hash == SF_MICRO_HASH
    pool = lp_bound(inst, 3, time_limit=15).master
    assert pool is not None
    # (SCIP's plan over the whole pool is J = 0 after 4 s and after 15 s alike: measured)
    res = repair(inst, 3, [c.sortie for c in pool.columns], time_limit=5)
    assert res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(res.objective, abs=1e-6)
    assert rep.objective <= SF_MICRO_OPTIMUM[3] + 1e-6
    print(f"sf-micro 3 UAVs: integer J = {rep.objective:.6f} ({res.status}, "
          f"{res.wall_time_s:.1f} s, {res.n_paths} paths)")


def test_a_stalled_search_returns_its_checked_plan(monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-relay2 with 2 UAVs: SCIP's first plan is the optimum J = 0 (no relay chain fits), and
    # with stall_s = 0 the search stops at the next event after it, once plans with θ = 0 count
    # for the stall (they do not: the next test)
    import formulations.repair_model as repair_model

    monkeypatch.setattr(repair_model, "zero_theta_objective", lambda inst, floor: None)
    inst = instances.parse(instance_doc("tiny-relay2"))
    pool = lp_bound(inst, 2, time_limit=15).master
    assert pool is not None
    res = repair(inst, 2, [c.sortie for c in pool.columns], time_limit=15, stall_s=0.0)
    assert res.status == "stalled" and res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible and rep.objective == pytest.approx(res.objective, abs=1e-9)
    assert res.objective == pytest.approx(TINY["tiny-relay2"][1][2][2], abs=1e-9)
    assert repair(inst, 2, [c.sortie for c in pool.columns], time_limit=15).status == "optimal"


@pytest.mark.parametrize("tie_break", [None, 0.0])
def test_a_search_holding_a_plan_with_theta_zero_does_not_stall(
        tie_break: float | None) -> None:
    # the same search: its only plans have θ = 0, so the stall's clock never starts and SCIP
    # proves the optimum; also with ε_tb = 0, where a plan with θ = 0 has objective 0 up to
    # SCIP's round-off, which must not count as a plan above it
    doc = instance_doc("tiny-relay2")
    if tie_break is not None:
        doc.setdefault("objective", {})["tie_break"] = tie_break
    inst = instances.parse(doc)
    pool = lp_bound(inst, 2, time_limit=15).master
    assert pool is not None
    res = repair(inst, 2, [c.sortie for c in pool.columns], time_limit=15, stall_s=0.0)
    assert res.status == "optimal" and res.plan is not None
    assert check(inst, res.plan).feasible
    assert res.objective == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("relay", ["exact", "optimistic"])
def test_no_plan_with_theta_zero_has_more_than_zero_theta_objective(relay: str) -> None:
    # tiny-hover, 1 UAV, floor (0.5, 0.1): with θ fixed at 0 the MILP's best objective is
    # the tie-break of the served work (0.0005 of ε_tb = 0.001) and the whole lift 0.05, just
    # under ε_tb + level · weight = 0.051
    from formulations.repair_model import (
        build_model,
        candidates,
        classes_of,
        zero_theta_objective,
    )

    inst = instances.parse(instance_doc("tiny-hover"))
    master = lp_bound(inst, 1).master
    assert master is not None
    cls = classes_of("flexible", None, 1)
    cand = candidates(inst, cls, [c.sortie for c in master.columns], (), (), None, True,
                      "flexible")
    floor = (0.5, 0.1)
    rm = build_model(inst, 1, cls, cand, policy="flexible", optimistic=relay == "optimistic",
                     hint=(), hint_classes=None, floor=floor, time_limit=20, gap=None,
                     verbose=False, stall_s=None, aggressive_heuristics=False, params=None)
    theta = next(v for v in rm.m.getVars() if v.name == "theta")
    rm.m.chgVarUb(theta, 0.0)
    rm.m.optimize()
    assert str(rm.m.getStatus()) == "optimal"
    limit = zero_theta_objective(inst, floor)
    assert limit is not None and limit == pytest.approx(inst.tie_break + 0.05)
    assert 0.05 < rm.m.getObjVal() <= limit + 1e-9
    assert zero_theta_objective(inst, None) == pytest.approx(inst.tie_break, abs=0.0)


def test_without_window_demand_no_plan_has_theta_zero() -> None:
    from formulations.repair_model import zero_theta_objective

    # (θ's lower bound is then 1: _add_objective) -- only the two fields it reads
    inst = types.SimpleNamespace(window_demand=np.zeros((3, 2, 1)), tie_break=1e-3)
    assert zero_theta_objective(inst, (0.5, 0.1)) is None  # type: ignore[arg-type]


def test_repair_stop_above_completes_the_first_plan_above_it_or_resumes(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # sf-micro with 2 UAVs over its root paths, no hint: the optimistic selection's first plan
    # with θ > 0 ends the search (status "reached"), and the completion (with the time held
    # back for it) returns it checked
    import formulations.repair as repair_module
    from formulations.repair_model import ZERO_OBJECTIVE_TOL

    # (a completion capped as after a Ctrl-C or stop_when would get no time at all here)
    monkeypatch.setattr(repair_module, "INTERRUPT_COMPLETION_S", 0.0)
    inst = instances.load("sf-micro")
    master = lp_bound(inst, 2, time_limit=30).master
    assert master is not None
    res = repair(inst, 2, [c.sortie for c in master.columns], time_limit=60,
                 relay="optimistic", stop_above=inst.tie_break + ZERO_OBJECTIVE_TOL)
    assert res.meta["selection_status"] == "reached" and res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible and rep.objective == pytest.approx(res.objective, abs=1e-9)
    assert res.meta["selection_objective"] > inst.tie_break
    # stop_above between that selection's objective and its completion's (its optimistic
    # relay is a little above the exact one): the same search reaches the same selection,
    # which now completes below stop_above, so the search resumes until a selection
    # completes above it
    s1, c1 = res.meta["selection_objective"], res.milp_objective
    assert c1 is not None and c1 < s1
    res2 = repair(inst, 2, [c.sortie for c in master.columns], time_limit=60,
                  relay="optimistic", stop_above=(s1 + c1) / 2)
    assert res2.meta["completions"] >= 2 and res2.meta["selection_status"] == "reached"
    assert res2.milp_objective is not None and res2.milp_objective > (s1 + c1) / 2
    assert res2.plan is not None and res2.objective is not None and res.objective is not None
    assert res2.objective > res.objective
    rep2 = check(inst, res2.plan)
    assert rep2.feasible and rep2.objective == pytest.approx(res2.objective, abs=1e-9)
    # a Ctrl-C in Python as the search resumes (SCIP catches SIGINT only inside its calls):
    # the first completion is returned, checked, and the result says it was interrupted
    import formulations.scip as scip

    def interrupt(self: Any) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(scip.StallWatch, "rearm", interrupt)
    res3 = repair(inst, 2, [c.sortie for c in master.columns], time_limit=60,
                  relay="optimistic", stop_above=(s1 + c1) / 2)
    assert res3.meta["interrupted"] is True and res3.meta["completions"] == 1
    assert res3.plan is not None and res3.objective == pytest.approx(res.objective, abs=1e-9)
    assert check(inst, res3.plan).feasible


def test_a_search_stop_when_ends_returns_its_checked_plan(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # the same search, stopped by stop_when at its first question (asked with SCIP's plan
    # so far: the optimum here), in the optimistic selection: the selection's status is
    # "stopped", not Ctrl-C's, and the completion still makes the checked plan
    import formulations.scip as scip

    monkeypatch.setattr(scip, "STOP_POLL_S", 0.0)
    inst = instances.parse(instance_doc("tiny-relay2"))
    pool = lp_bound(inst, 2, time_limit=15).master
    assert pool is not None
    asked: list[float | None] = []

    def stop_when(best: float | None) -> bool:
        asked.append(best)
        return True

    res = repair(inst, 2, [c.sortie for c in pool.columns], time_limit=15, relay="optimistic",
                 stop_when=stop_when)
    assert asked and res.meta["selection_status"] == "stopped"
    assert "interrupted" not in res.meta and res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible and rep.objective == pytest.approx(res.objective, abs=1e-9)
    assert res.objective == pytest.approx(TINY["tiny-relay2"][1][2][2], abs=1e-9)


def test_a_ctrl_c_before_the_first_completion_still_completes_the_selection(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-relay2 with 2 UAVs under the optimistic relay: a KeyboardInterrupt as the first
    # exact completion starts (in Python, where SCIP does not catch it: building its model)
    # no longer loses the selection's plan: it is completed again with
    # INTERRUPT_COMPLETION_S, checked, and the result says it was interrupted
    import formulations.repair as repair_module

    inst = instances.parse(instance_doc("tiny-relay2"))
    pool = lp_bound(inst, 2, time_limit=15).master
    assert pool is not None
    real = repair_module.repair
    limits: list[float | None] = []

    def once(*a: Any, **kw: Any) -> Any:
        if "required" in kw:              # (the completion)
            limits.append(kw["time_limit"])
            if len(limits) == 1:
                raise KeyboardInterrupt
        return real(*a, **kw)

    monkeypatch.setattr(repair_module, "repair", once)
    res = real(inst, 2, [c.sortie for c in pool.columns], time_limit=15, relay="optimistic")
    assert len(limits) == 2 and limits[1] == repair_module.INTERRUPT_COMPLETION_S
    assert limits[0] is not None and limits[0] > limits[1]         # (the time left: ~15 s)
    assert res.meta["interrupted"] is True and res.meta["completions"] == 1
    assert res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible and rep.objective == pytest.approx(res.objective, abs=1e-9)
    assert res.objective == pytest.approx(TINY["tiny-relay2"][1][2][2], abs=1e-9)


def test_an_error_in_stop_when_is_raised_by_repair(monkeypatch: pytest.MonkeyPatch) -> None:
    import formulations.scip as scip

    monkeypatch.setattr(scip, "STOP_POLL_S", 0.0)
    inst = instances.parse(instance_doc("tiny-relay2"))
    pool = lp_bound(inst, 2, time_limit=15).master
    assert pool is not None

    def stop_when(best: float | None) -> bool:
        raise ValueError("no such plan")

    with pytest.raises(ValueError, match="no such plan"):
        repair(inst, 2, [c.sortie for c in pool.columns], time_limit=15, relay="optimistic",
               stop_when=stop_when)


# ------------------------------------------------------------------ optimistic selection
@pytest.mark.parametrize(("name", "uavs"), CASES)
def test_optimistic_selection_is_completed_exactly(name: str, uavs: int) -> None:
    # The selection relaxes the relay; the plan is the exact completion of what it selected,
    # so it is checker-feasible, J is the checker's, and J never exceeds the exact optimum.
    inst = instances.parse(instance_doc(name))
    optimum = TINY[name][1][uavs][2]
    master = lp_bound(inst, uavs).master
    assert master is not None
    pool = [c.sortie for c in master.columns]
    res = repair(inst, uavs, pool, time_limit=20, relay="optimistic")
    assert res.plan is not None and res.objective is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(res.objective, abs=1e-6)
    assert rep.objective <= optimum + 1e-6
    assert res.bound is None                       # the selection's bound is not the plan's
    assert res.meta["selection_objective"] >= rep.objective - 1e-6     # it is a relaxation


@pytest.mark.parametrize(("name", "uavs"), [("tiny-relay", 2), ("tiny-relay2", 3)])
def test_optimistic_selection_keeps_the_relay_optimum(name: str, uavs: int) -> None:
    # The service UAV at A cannot reach Ω itself: the completion adds the relay UAVs.
    inst = instances.parse(instance_doc(name))
    master = lp_bound(inst, uavs).master
    assert master is not None
    pool = [c.sortie for c in master.columns]
    res = repair(inst, uavs, pool, time_limit=20, relay="optimistic")
    assert res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(TINY[name][1][uavs][2], abs=1e-6)
    assert any(t.receiver >= 0 for t in res.plan.transfers)


def test_unknown_relay_mode_is_refused() -> None:
    inst = instances.parse(instance_doc("tiny-hover"))
    with pytest.raises(ValueError, match="relay must be exact or optimistic"):
        repair(inst, 1, [], relay="pessimistic")


def test_spare_relays_drops_candidates_when_the_class_is_all_airborne() -> None:
    # One UAV flies epochs 1-2 (sortie 0..3); a relay airborne in epoch 2 has no UAV left, one
    # airborne in 4-5 has; with two UAVs both fit. Under fixed kits only a matching class counts.
    busy = Sortie(0, 0, 0, 3, (1, 1), ("radio", "camera"))
    overlap = Sortie(0, 1, 0, 3, (2,), ("radio",))
    later = Sortie(0, 3, 0, 6, (2, 2), ("radio",))
    assert spare_relays([overlap, later], [(busy, 0)], [1], 8) == [later]
    assert spare_relays([overlap, later], [(busy, 0)], [2], 8) == [overlap, later]
    # two classes: the busy one (radio+camera) and a radio class with one UAV
    assert spare_relays([overlap], [(busy, 0)], [1, 1], 8,
                        [("radio", "camera"), ("radio",)]) == [overlap]
    assert spare_relays([overlap], [(busy, 0), (overlap, 1)], [1, 1], 8,
                        [("radio", "camera"), ("radio",)]) == []


@pytest.mark.parametrize("relay", ["exact", "optimistic"])
def test_a_floor_adds_the_lift_of_its_own_plan_to_the_milp_objective(relay: str) -> None:
    # tiny-hover, 1 UAV: the optimum hovers at A in epochs 1 and 2, σ = (1/2, 1, 1/2) over the
    # windows k = 1, 2, 3 and J = 0.5005. With floor (0.8, 0.1) the MILP maximises
    # J + 0.1 · mean(min(σ, 0.8)) = 0.5005 + 0.1 · (0.5 + 0.8 + 0.5) / 3 = 0.5605, at the same plan
    inst = instances.parse(instance_doc("tiny-hover"))
    master = lp_bound(inst, 1).master
    assert master is not None
    sorties = [c.sortie for c in master.columns]
    res = repair(inst, 1, sorties, time_limit=20, floor=(0.8, 0.1), relay=relay)
    assert res.status == "optimal" and res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert res.objective == pytest.approx(0.5005, abs=1e-6)
    assert rep.objective == pytest.approx(res.objective, abs=1e-9)
    assert rep.satisfaction[:, 0, 0] == pytest.approx([0.5, 1.0, 0.5], abs=1e-6)
    assert res.milp_objective == pytest.approx(0.5605, abs=1e-6)
    with pytest.raises(ValueError, match="floor"):
        repair(inst, 1, sorties, floor=(0.8, -1.0))


_CHILD = """
import json, sys, time
import instances
from decomp.lp_bound import lp_bound
from formulations.check import check
from formulations.repair import repair
inst = instances.load("sf-micro")
pool = [c.sortie for c in lp_bound(inst, 3, time_limit=60).master.columns]
print("ready", flush=True)
t0 = time.perf_counter()
res = repair(inst, 3, pool, time_limit=60, relay="optimistic")
wall = time.perf_counter() - t0
rep = None if res.plan is None else check(inst, res.plan)
print(json.dumps({"interrupted": res.meta.get("interrupted"), "wall": wall,
                  "selection": res.meta.get("selection_status"), "J": res.objective,
                  "feasible": None if rep is None else rep.feasible,
                  "completion_s": res.meta.get("completion_s"),
                  "checked_J": None if rep is None else rep.objective}), flush=True)
"""


def test_ctrl_c_in_scips_search_is_reported_and_ends_the_call_promptly() -> None:
    # sf-micro with 3 UAVs over its whole root pool (1452 sorties): the optimistic selection
    # runs to its 60 s limit. A Ctrl-C (SIGINT from outside, as a terminal sends it) 3 s in:
    # SCIP catches it (no KeyboardInterrupt follows; it stops once its root LP ends, about 5 s
    # later here), the completion gets INTERRUPT_COMPLETION_S instead of a quarter of the
    # limit (15 s), and the result says it was interrupted, with the plan found before it,
    # checked. (A SIGINT sent from a thread of the same process is not caught by SCIP, so the
    # search runs in a child process.)
    import json
    import signal
    import subprocess
    import sys

    from formulations.repair import INTERRUPT_COMPLETION_S

    child = subprocess.Popen([sys.executable, "-c", _CHILD], stdout=subprocess.PIPE,
                             text=True, preexec_fn=lambda: signal.signal(signal.SIGINT,
                                                                         signal.SIG_DFL))
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "ready"
        time.sleep(3.0)
        child.send_signal(signal.SIGINT)
        out, _ = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    res = json.loads(out.strip().splitlines()[-1])
    assert res["interrupted"] is True and res["selection"] == "userinterrupt"
    assert res["completion_s"] <= INTERRUPT_COMPLETION_S + 1.0
    assert res["wall"] < 40.0                   # (uninterrupted: its 60 s limit)
    assert res["J"] is not None and res["feasible"] is True
    assert res["checked_J"] == pytest.approx(res["J"], abs=1e-6)
