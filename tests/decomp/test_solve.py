"""decomp.solve end to end: checked plans, valid bounds, optimal only when the gap closes."""

from __future__ import annotations

import dataclasses
import importlib
import logging
import math
import os
import re
import time
from typing import Any

import pytest

import instances
from decomp.lns import LIFT_WEIGHT
from decomp.pricing.labeling import price
from decomp.result import Incumbent, Result
from decomp.solve import SolveParams, solve
from decomp.stop import MaxIterations, relative_gap
from formulations.check import check
from formulations.heuristic import heuristic
from formulations.plan import UavClass
from formulations.policy import parse_classes
from instances import InputError
from tests.formulations.optima import (
    SF_MICRO_2_OPTIMAL_SORTIES,
    SF_MICRO_FIXED_OPTIMUM,
    SF_MICRO_FULL_OPTIMUM,
    SF_MICRO_OPTIMUM,
)
from tests.tiny import TINY, instance_doc

CASES = [(name, n) for name, (_, by_n) in sorted(TINY.items()) for n in by_n]
FAST = SolveParams(integer_time_limit=20, lns_repair_s=5, bp_node_limit=10)
#: The module decomp.solve (the package's ``decomp.solve`` is the function), to patch in.
SOLVE_MODULE = importlib.import_module("decomp.solve")
#: The tree's summary line (``decomp.solve._log_tree``): nodes, the solve's bound, the tree's
#: own bound and why it stopped.
TREE_LINE = re.compile(r"branch-and-price: (\d+) nodes, \d+ open, \d+ unresolved, "
                       r"bound ([0-9.]+) \(the tree's ([0-9.]+)\), (\w+), ")


def _tree_lines(caplog: pytest.LogCaptureFixture) -> list[tuple[int, float, float, str]]:
    """Every tree summary line logged: (nodes, bound, the tree's bound, stopped by)."""
    return [(int(m[1]), float(m[2]), float(m[3]), m[4]) for r in caplog.records
            if (m := TREE_LINE.match(r.getMessage()))]


def _recording(real: Any, into: list[dict[str, Any]]) -> Any:
    """``real``, recording the keywords of its calls that pass ``floor`` (fix-and-reprice's
    integer masters) into ``into``."""
    def call(*a: object, **kw: Any) -> object:
        if "floor" in kw:
            into.append(kw)
        return real(*a, **kw)
    return call


def _valid(res: Result, inst: instances.Instance, optimum: float) -> None:
    assert res.plan is not None and res.objective is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(res.objective, abs=1e-9)
    assert res.objective <= optimum + 1e-6
    assert res.bound is not None and res.bound >= optimum - 1e-6
    assert all(it.upper_bound is None or it.upper_bound >= optimum - 1e-6
               for it in res.iterations)
    # the result reports the least bound recorded anywhere (the dive's first rounds included)
    assert res.bound == min(it.upper_bound for it in res.iterations
                            if it.upper_bound is not None)
    if res.status == "optimal":
        assert res.gap is not None and res.gap <= 1e-6


@pytest.mark.parametrize(("name", "uavs"), CASES)
def test_tiny_reaches_the_hand_optimum_with_a_closed_gap(name: str, uavs: int) -> None:
    inst = instances.parse(instance_doc(name))
    optimum = TINY[name][1][uavs][2]
    res = solve(inst, uavs, params=FAST)
    _valid(res, inst, optimum)
    assert res.objective == pytest.approx(optimum, abs=1e-6)
    assert res.lp_converged
    # branch-and-price closes the gaps price-and-branch leaves on tiny-relay (below); on
    # tiny-relay2 its leaves have integral visits but a relay chain the master relaxes (t̂):
    # they stay unresolved, measured bounds 0.25025 (2 UAVs) and 0.5005 (3)
    tight = res.bound is not None and res.bound - optimum <= 1e-6 * max(1.0, optimum)
    assert res.status == ("optimal" if tight else "feasible")
    assert tight == (name != "tiny-relay2")
    if name == "tiny-relay2":
        assert res.counts["bp_unresolved"] >= 1


@pytest.mark.parametrize(("name", "uavs"), CASES)
def test_tiny_price_and_branch_alone(name: str, uavs: int) -> None:
    """Without branching the root LP bound stays: it is weak where relaying needs partners
    (t̂ is optimistic and the Ω rows see fractional UAVs): measured 0.16683 (tiny-relay, 1 UAV,
    optimum 0) and 0.33367 (2 UAVs, optimum 0.25025); tight on the others."""
    inst = instances.parse(instance_doc(name))
    optimum = TINY[name][1][uavs][2]
    res = solve(inst, uavs, params=dataclasses.replace(FAST, branching=False))
    _valid(res, inst, optimum)
    assert res.objective == pytest.approx(optimum, abs=1e-6)
    tight = res.bound is not None and res.bound - optimum <= 1e-6 * max(1.0, optimum)
    assert res.status == ("optimal" if tight else "feasible")
    assert tight == (not name.startswith("tiny-relay"))


def test_a_tree_too_slow_for_its_share_is_left_out() -> None:
    # tiny-relay with 2 UAVs: price-and-branch leaves the root bound 0.33367 above the optimum
    # 0.25025 (above) and the tree closes it; when its share is predicted to hold fewer nodes
    # than bp_min_nodes (at the dive's pace), it does not run and the root bound stays
    inst = instances.parse(instance_doc("tiny-relay"))
    optimum = TINY["tiny-relay"][1][2][2]
    ran = solve(inst, 2, time_limit=30, params=FAST)
    assert ran.status == "optimal" and ran.counts["bp_skipped"] == 0 and ran.counts["bp_nodes"]
    assert ran.counts["bp_paced"] == 0 and ran.counts["bp_stalled"] == 0
    left = solve(inst, 2, time_limit=30, params=dataclasses.replace(FAST, bp_min_nodes=10**9))
    _valid(left, inst, optimum)
    assert left.counts["bp_skipped"] == 1 and "bp_nodes" not in left.counts
    assert left.objective == pytest.approx(optimum, abs=1e-6)
    assert left.status == "feasible" and left.bound == pytest.approx(0.33367, abs=1e-5)
    # without a time limit the tree always gets bp_time_limit
    free = solve(inst, 2, params=dataclasses.replace(FAST, bp_min_nodes=10**9))
    assert free.counts["bp_skipped"] == 0 and free.status == "optimal"


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the concurrent master needs two cores")
def test_a_tree_left_out_beside_the_concurrent_master_gives_its_share_to_fix_and_reprice(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-relay with 2 UAVs, the tree left out: its share (0.25 · 60 s) holds two of
    # fix-and-reprice's 5 s integer masters (lns_min_steps: 2 with at most 3 UAVs), so it goes
    # there when the concurrent master runs, and to the integer master when it does not, or
    # when the share is smaller (30 s: 7.5 s, with steps of 5 s); with steps of 3 s, a tenth
    # of the limit, the 7.5 s hold two again; without the concurrent master it stays the
    # integer master's at long limits too (210 s)
    inst = instances.parse(instance_doc("tiny-relay"))
    optimum = TINY["tiny-relay"][1][2][2]
    params = dataclasses.replace(FAST, bp_min_nodes=10**9)
    for time_limit, concurrent, step_share, to_lns in [
            (60, True, None, 1), (60, False, None, 0), (30, True, None, 0), (30, True, 0.1, 1),
            (210, False, None, 0), (210, True, None, 1)]:
        res = solve(inst, 2, time_limit=time_limit,
                    params=dataclasses.replace(params, concurrent=concurrent,
                                               lns_step_share=step_share))
        _valid(res, inst, optimum)
        assert res.objective == pytest.approx(optimum, abs=1e-6)
        assert res.counts["bp_skipped"] == 1 and res.counts["bp_to_lns"] == to_lns
        assert res.counts["concurrent"] == int(concurrent)
    assert [SOLVE_MODULE.lns_min_steps(n) for n in (1, 2, 3, 4, 9, 15)] == [2, 2, 2, 3, 3, 3]
    monkeypatch.setattr(SOLVE_MODULE, "SMALL_FLEET_STEPS", 3)      # (the rule before)
    assert SOLVE_MODULE.lns_min_steps(3) == 3


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the concurrent master needs two cores")
def test_the_rens_node_limits_reach_their_integer_masters_only(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-relay with 2 UAVs: integer_rens_nodes is a SCIP parameter of the in-process
    # integer master, concurrent_rens_nodes of the concurrent one (beside its own), and
    # neither of fix-and-reprice's integer masters
    calls: list[dict[str, Any]] = []
    real_repair, real_bg = SOLVE_MODULE.repair, SOLVE_MODULE.BackgroundRepair

    def repair(*a: object, **kw: Any) -> object:
        calls.append({"where": "lns" if "floor" in kw else "integer", **kw})
        return real_repair(*a, **kw)

    def background(*a: object, **kw: Any) -> object:
        if "floor" not in kw:
            calls.append({"where": "concurrent", **kw})
        return real_bg(*a, **kw)

    monkeypatch.setattr(SOLVE_MODULE, "repair", repair)
    monkeypatch.setattr(SOLVE_MODULE, "BackgroundRepair", background)
    inst = instances.parse(instance_doc("tiny-relay"))
    optimum = TINY["tiny-relay"][1][2][2]
    res = solve(inst, 2, time_limit=60, params=dataclasses.replace(
        FAST, integer_rens_nodes=7, concurrent_rens_nodes=11, bp_min_nodes=10**9,
        integer_node_limit=50))
    _valid(res, inst, optimum)
    by = {c["where"]: c.get("params") or {} for c in calls}
    # the node limit reaches both masters, each its own RENS limit
    assert by["integer"] == {"limits/nodes": 50, "heuristics/rens/maxnodes": 7}
    assert by["concurrent"] == {"separating/maxroundsroot": 0, "limits/nodes": 50,
                                "heuristics/rens/maxnodes": 11}
    assert "lns" in by and "heuristics/rens/maxnodes" not in by["lns"]
    # None in one: that one has none (SCIP's own limit), the other keeps its own
    for field, other, where in (("integer_rens_nodes", "concurrent", "integer"),
                                ("concurrent_rens_nodes", "integer", "concurrent")):
        calls.clear()
        limits: dict[str, Any] = {"integer_rens_nodes": 5, "concurrent_rens_nodes": 5,
                                  field: None}
        solve(inst, 2, time_limit=60, params=dataclasses.replace(
            FAST, bp_min_nodes=10**9, **limits))
        by = {c["where"]: c.get("params") or {} for c in calls}
        assert "heuristics/rens/maxnodes" not in by[where]
        assert by[other]["heuristics/rens/maxnodes"] == 5
    # the defaults: SCIP's limit in the in-process master, 200 nodes in the concurrent one
    calls.clear()
    solve(inst, 2, time_limit=60, params=dataclasses.replace(FAST, bp_min_nodes=10**9))
    by = {c["where"]: c.get("params") or {} for c in calls}
    assert "heuristics/rens/maxnodes" not in by["integer"]
    assert by["concurrent"]["heuristics/rens/maxnodes"] == 200


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the second search needs two cores")
def test_fix_and_reprice_with_a_second_search_in_a_child(sf_micro: instances.Instance) -> None:
    # sf-micro with 2 UAVs, the tree stopped at once: fix-and-reprice's integer masters run
    # twice (the second in a child process); the plan stays checked and within the optimum
    res = solve(sf_micro, 2, time_limit=20,
                params=dataclasses.replace(FAST, dive=False, bp_min_nodes=10**6,
                                           bp_resume=False, lns_second_search=True))
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert res.counts["lns_tried"] >= 1 and res.timings["total"] < 20.5


@pytest.mark.parametrize(("share", "expected"), [(0.1, 3.0), (None, 5.0)])
def test_fix_and_reprice_steps_get_a_share_of_the_time_limit(
        monkeypatch: pytest.MonkeyPatch, share: float | None, expected: float) -> None:
    # tiny-relay with 2 UAVs at 30 s, no tree (whose bound would close the gap): each of
    # fix-and-reprice's integer masters (the calls with a ``floor`` keyword) gets at most
    # lns_step_share of the 30 s, or lns_repair_s (5 s) without the share; the first, with the
    # whole time ahead of it, gets exactly that
    calls: list[dict[str, Any]] = []
    monkeypatch.setattr(SOLVE_MODULE, "repair", _recording(SOLVE_MODULE.repair, calls))
    inst = instances.parse(instance_doc("tiny-relay"))
    params = dataclasses.replace(FAST, branching=False, concurrent=False, lns_step_share=share)
    res = solve(inst, 2, time_limit=30, params=params)
    _valid(res, inst, TINY["tiny-relay"][1][2][2])
    limits = [float(kw["time_limit"]) for kw in calls]
    assert limits and res.counts["lns_tried"] == len(limits)
    assert limits[0] == pytest.approx(expected) and max(limits) <= expected + 1e-9
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match="lns_step_share"):
            SolveParams(lns_step_share=bad)
    with pytest.raises(ValueError, match="lns_repair_s"):
        SolveParams(lns_repair_s=0)
    for bad_backoff in (0.5, math.nan, math.inf):
        with pytest.raises(ValueError, match="bp_plan_backoff"):
            SolveParams(bp_plan_backoff=bad_backoff)


def test_fix_and_reprice_counts_its_time_to_the_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-relay with 2 UAVs at 30 s, no tree: fix-and-reprice starts a step when the time to
    # the limit holds the last step; its re-pricings stop min_integer_s before the limit, so
    # that the integer master of a re-pricing cut short has that much. Before, the steps
    # also held back min_integer_s, which then stayed idle (4.2 s of sf-small's 30 s at the median)
    import time

    seen: list[tuple[float, bool, float]] = []
    real = SOLVE_MODULE.improve

    def improve(*a: Any, **kw: Any) -> Any:
        seen.append((kw["remaining"](), kw["deadline"](), time.perf_counter()))
        return real(*a, **kw)

    monkeypatch.setattr(SOLVE_MODULE, "improve", improve)
    inst = instances.parse(instance_doc("tiny-relay"))
    params = dataclasses.replace(FAST, branching=False, concurrent=False)
    t0 = time.perf_counter()
    res = solve(inst, 2, time_limit=30, params=params)
    _valid(res, inst, TINY["tiny-relay"][1][2][2])
    assert len(seen) == 1
    left, past, at = seen[0]
    # (the solve's clock starts after the pricing kernels' compilation)
    assert left == pytest.approx(30.0 - (at - t0) + res.timings["compile"], abs=0.3)
    assert not past
    assert res.timings["total"] < 30.5


def test_the_dive_and_the_integer_master_keep_to_their_caps(
        sf_micro: instances.Instance, monkeypatch: pytest.MonkeyPatch) -> None:
    # sf-micro with 2 UAVs in 30 s: the dive's share would end at 10.5 s and the integer
    # master's at 15 s; capped at 0.5 s and 3 s, the dive's deadline comes 0.5 s after it
    # starts, the integer master is given 3 s (its minimum is 2 s), and the plan stays checked
    import time

    masters: list[dict[str, Any]] = []
    real = SOLVE_MODULE.repair
    real_dive = SOLVE_MODULE.dive
    deadlines: list[tuple[bool, bool]] = []

    def dive(cg: Any, *, deadline: Any, **kw: Any) -> Any:
        before = deadline()
        time.sleep(0.6)
        deadlines.append((before, deadline()))
        return real_dive(cg, deadline=deadline, **kw)

    monkeypatch.setattr(SOLVE_MODULE, "dive", dive)

    def recording(*a: Any, **kw: Any) -> Any:
        if "rounding_lp_paths" in kw:        # the in-process integer master's call
            masters.append(kw)
        return real(*a, **kw)

    monkeypatch.setattr(SOLVE_MODULE, "repair", recording)
    params = dataclasses.replace(FAST, concurrent=False, integer_twin=False, branching=False,
                                 dive_max_s=0.5, integer_max_s=3.0)
    res = solve(sf_micro, 2, time_limit=30, params=params)
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert [kw["time_limit"] for kw in masters] == [3.0]
    assert deadlines == [(False, True)]
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="dive_max_s"):
            SolveParams(dive_max_s=bad)
        with pytest.raises(ValueError, match="integer_max_s"):
            SolveParams(integer_max_s=bad)


def test_fix_and_reprice_options_reach_its_integer_masters(
        sf_micro: instances.Instance, monkeypatch: pytest.MonkeyPatch) -> None:
    # sf-micro with 2 UAVs, the tree stopped at once, plateau moves and wider candidates on:
    # fix-and-reprice's integer masters (the calls with a ``floor`` keyword) get no relay
    # candidates of their own (lns_relay_columns) and the floor only with lns_lift; the plan
    # stays checked and within the optimum
    calls: list[dict[str, Any]] = []
    monkeypatch.setattr(SOLVE_MODULE, "repair", _recording(SOLVE_MODULE.repair, calls))
    searches: list[dict[str, Any]] = []
    real_improve = SOLVE_MODULE.improve

    def improve(*a: Any, **kw: Any) -> Any:
        searches.append(kw)
        return real_improve(*a, **kw)

    monkeypatch.setattr(SOLVE_MODULE, "improve", improve)
    params = dataclasses.replace(FAST, dive=False, bp_min_nodes=10**6, bp_resume=False,
                                 lns_lift=0.05, lns_near=10, lns_order="most_dependents")
    res = solve(sf_micro, 2, time_limit=12, params=params)
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert res.counts["lns_tried"] == len(calls) >= 1
    assert searches and all(kw["order"] == "most_dependents" for kw in searches)
    assert all(kw["relay_columns"] is False for kw in calls)
    assert res.counts["lns_lifted"] <= sum(kw["floor"] is not None for kw in calls)
    # pipelined (on two cores): the single passes' integer masters run in child processes,
    # with the same options and the seed of the in-process ones
    if (os.cpu_count() or 1) >= 2:
        children: list[dict[str, Any]] = []
        monkeypatch.setattr(SOLVE_MODULE, "BackgroundRepair",
                            _recording(SOLVE_MODULE.BackgroundRepair, children))
        calls.clear()
        res = solve(sf_micro, 2, time_limit=12,
                    params=dataclasses.replace(params, lns_pipeline=True))
        _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
        assert children and res.counts["lns_tried"] == len(calls) + len(children)
        assert all(kw["relay_columns"] is False and kw["params"] is None for kw in children)
    with pytest.raises(ValueError, match="lns_near"):
        SolveParams(lns_near=-1)
    with pytest.raises(ValueError, match="lns_order"):
        SolveParams(lns_order="reverse")
    with pytest.raises(ValueError, match="lns_lift"):
        SolveParams(lns_lift=-0.1)
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match="lns_zero_level"):
            SolveParams(lns_zero_level=bad)
        with pytest.raises(ValueError, match="integer_zero_level"):
            SolveParams(integer_zero_level=bad)


def test_a_tree_slower_than_its_share_needs_stops_for_fix_and_reprice(
        sf_micro: instances.Instance, caplog: pytest.LogCaptureFixture) -> None:
    # sf-micro with 2 UAVs: its tree nodes take 0.05-0.4 s (the first 1-2 s). Without the
    # dive there is no prediction, so the tree starts; once it has three nodes and a tenth of
    # its share, its pace is far below bp_min_nodes and it stops between nodes (the
    # concurrent master is asked for its plan so far); the plan and the bound stay valid, and
    # fix-and-reprice gets the rest. How many nodes fit in that tenth depends on the
    # machine's speed (3-10 on 2026-12-24), so the tree has no node limit here: FAST's ten
    # nodes could end it before the check
    with caplog.at_level(logging.INFO, logger="uavdecomp"):
        res = solve(sf_micro, 2, time_limit=20,
                    params=dataclasses.replace(FAST, dive=False, bp_min_nodes=10**6,
                                               bp_resume=False, bp_node_limit=None))
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert res.counts["bp_skipped"] == 0 and res.counts["bp_paced"] == 1
    assert res.counts["bp_nodes"] >= 3 and res.counts["bp_open"] > 0
    assert not res.counts["bp_complete"] and res.timings["lns"] > 0
    assert res.counts["bp_resumed"] == 0       # time was left, but bp_resume is off
    assert any(r.getMessage().startswith("branch-and-price stopped:") for r in caplog.records)
    assert res.timings["total"] < 20.5


def test_a_tree_whose_bound_falls_too_slowly_stops_for_fix_and_reprice(
        sf_micro: instances.Instance, caplog: pytest.LogCaptureFixture) -> None:
    # the same tree judged on its bound instead of its pace: asked to close a million times
    # the gap in its share, it stops at its first check (three nodes and a tenth of its
    # share); asked for nothing (0), it runs on past that (no node limit: as above)
    def run(progress: float, **kw: Any) -> Result:
        return solve(sf_micro, 2, time_limit=12,
                     params=dataclasses.replace(FAST, dive=False, bp_min_nodes=None,
                                                bp_min_progress=progress, bp_resume=False,
                                                bp_node_limit=None, **kw))

    with caplog.at_level(logging.INFO, logger="uavdecomp"):
        res = run(1e6)
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert res.counts["bp_stalled"] == 1 and res.counts["bp_paced"] == 0
    assert res.counts["bp_nodes"] >= 3 and res.timings["lns"] > 0
    assert any("lowered the bound" in r.getMessage() for r in caplog.records)
    ran = run(0.0, lns_rounds=0)       # (only the tree is looked at)
    _valid(ran, sf_micro, SF_MICRO_OPTIMUM[2])
    assert ran.counts["bp_stalled"] == 0
    assert ran.counts["bp_nodes"] > res.counts["bp_nodes"]


def test_a_stopped_tree_resumes_when_fix_and_reprice_is_done(
        sf_micro: instances.Instance, caplog: pytest.LogCaptureFixture,
        monkeypatch: pytest.MonkeyPatch) -> None:
    # the paced tree above, with 18 s: fix-and-reprice (two single UAVs and the pair, 1.8 s
    # masters: a tenth of the limit) ends with more than RESUME_MIN_S (4 s here; about 10 s
    # were left on 2026-12-25, and the resumed tree went from 3 nodes to 63) left, and the
    # tree goes on from its open nodes: more nodes than when it stopped and a tree bound no
    # higher (a tree started again at the root would be back at the root's bound), still
    # above the optimum. The tree's two summary lines give the nodes and the bounds before and after
    monkeypatch.setattr(SOLVE_MODULE, "RESUME_MIN_S", 4.0)
    params = dataclasses.replace(FAST, dive=False, bp_min_nodes=10**6, bp_node_limit=None)
    with caplog.at_level(logging.INFO, logger="uavdecomp"):
        res = solve(sf_micro, 2, time_limit=18, params=params)
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert res.counts["bp_paced"] == 1 and res.timings["total"] < 18.5
    assert res.counts["bp_resumed"] == 1
    found = _tree_lines(caplog)
    assert len(found) == 2
    (stopped_nodes, _, stopped_tree, _), (nodes, bound, tree, _) = found
    # (the pace is judged after a tenth of the share: 3-9 nodes here, about 0.35 s each)
    assert stopped_nodes >= 3 and nodes == res.counts["bp_nodes"] > stopped_nodes + 3
    assert res.bound is not None and res.bound == pytest.approx(bound, abs=1e-6)
    assert SF_MICRO_OPTIMUM[2] - 1e-6 <= tree <= stopped_tree + 1e-9
    root = min(it.upper_bound for it in res.iterations
               if it.phase == "root" and it.upper_bound is not None)
    assert tree < root - 1e-6


def test_a_tree_that_used_its_share_resumes_when_fix_and_reprice_is_done(
        sf_micro: instances.Instance, caplog: pytest.LogCaptureFixture,
        monkeypatch: pytest.MonkeyPatch) -> None:
    # a tree neither paced nor judged on progress runs to the end of its share (a tenth of
    # the 16 s, after the LP's, the dive's and the integer master's: 5-8 s of tree on
    # 2026-12-25); one pass of fix-and-reprice over the two UAVs (1 s masters) ends with time
    # for more than RESUME_MIN_NODES nodes (one here) at the tree's pace (about 0.1-0.4 s a
    # node) left (about 5 s), though less than RESUME_MIN_S (made huge here), and the tree
    # goes on to half a second before the limit (before, only a paced or stalled tree did:
    # on sf-micro with 2 UAVs at 60 s, 11 s were left idle; then a tree resumed only with
    # RESUME_MIN_S, 10 s, left, and stopped min_integer_s before the limit: 11.6 s were idle)
    # (restarts of fix-and-reprice wait: without bp_min_progress, until the tree ends)
    monkeypatch.setattr(SOLVE_MODULE, "RESUME_MIN_S", 1e9)
    monkeypatch.setattr(SOLVE_MODULE, "RESUME_MIN_NODES", 1)
    params = dataclasses.replace(FAST, bp_node_limit=None, bp_min_nodes=None,
                                 bp_min_progress=None, bp_share=0.1, lns_rounds=1,
                                 lns_pairs=False, lns_repair_s=1.0)
    with caplog.at_level(logging.INFO, logger="uavdecomp"):
        res = solve(sf_micro, 2, time_limit=16, params=params)
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert res.counts["bp_resumed"] == 1 and 15.0 < res.timings["total"] < 16.5
    assert res.counts["bp_paced"] == 0 and res.counts["bp_stalled"] == 0
    found = _tree_lines(caplog)
    assert [line[3] for line in found] == ["time_limit", "time_limit"]
    (first, _, first_tree, _), (nodes, _, tree, _) = found
    assert nodes == res.counts["bp_nodes"] > first
    assert SF_MICRO_OPTIMUM[2] - 1e-6 <= tree <= first_tree + 1e-9


def test_a_tree_does_not_resume_for_fewer_nodes_than_worth_it(
        sf_micro: instances.Instance, monkeypatch: pytest.MonkeyPatch) -> None:
    # the solve above, with neither RESUME_MIN_S nor RESUME_MIN_NODES nodes' time left
    monkeypatch.setattr(SOLVE_MODULE, "RESUME_MIN_S", 1e9)
    monkeypatch.setattr(SOLVE_MODULE, "RESUME_MIN_NODES", 10**9)
    params = dataclasses.replace(FAST, bp_node_limit=None, bp_min_nodes=None,
                                 bp_min_progress=None, bp_share=0.1, lns_rounds=1,
                                 lns_pairs=False, lns_repair_s=1.0)
    res = solve(sf_micro, 2, time_limit=16, params=params)
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert res.counts["bp_resumed"] == 0 and res.counts["bp_nodes"] > 0


def test_restarts_wait_for_the_resumed_tree_until_its_bound_falls_too_slowly(
        sf_micro: instances.Instance, caplog: pytest.LogCaptureFixture,
        monkeypatch: pytest.MonkeyPatch) -> None:
    # with bp_min_progress so high that no fall of the bound is enough: fix-and-reprice
    # ends at a local optimum (one pass, no pairs) without its restarts, the tree resumes and
    # stops for its progress after three nodes and a tenth of its time, and fix-and-reprice
    # starts again from a plan of the other phases that it did not start from before
    calls: list[tuple[float, list[Any]]] = []
    real = SOLVE_MODULE.improve

    def recording(cg: Any, plan: Any, j: float, *a: Any, **kw: Any) -> Any:
        calls.append((j, list(kw["restarts"])))
        return real(cg, plan, j, *a, **kw)

    monkeypatch.setattr(SOLVE_MODULE, "improve", recording)
    monkeypatch.setattr(SOLVE_MODULE, "RESUME_MIN_S", 1.0)
    params = dataclasses.replace(FAST, bp_node_limit=None, bp_min_nodes=None,
                                 bp_min_progress=1e9, bp_share=0.1, lns_rounds=1,
                                 lns_pairs=False, lns_repair_s=1.0, lns_restarts=3)
    with caplog.at_level(logging.INFO, logger="uavdecomp"):
        res = solve(sf_micro, 2, time_limit=16, params=params)
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert res.counts["bp_resumed"] == 1 and res.counts["bp_stalled"] == 1
    assert res.timings["total"] < 16.5
    assert _tree_lines(caplog)[1][3] == "progress"         # the resumed tree
    assert len(calls) == 2 and calls[0][1] == []          # the first search waited
    (first_j, _), (second_j, rest) = calls
    assert second_j != first_j and all(j < second_j for _, j in rest)
    assert res.counts["lns_restarted"] >= 1


@pytest.mark.parametrize(("root_lp", "says"), [(None, "(all in the rounding's LP)"),
                                                (0, " in the rounding's LP)")])
def test_the_rounding_lp_holds_the_root_paths_past_a_candidate_count(
        root_lp: int | None, says: str, caplog: pytest.LogCaptureFixture) -> None:
    # with 0 the root paths alone are in the integer master's LP, with None every candidate;
    # tiny-relay keeps its optimum either way
    inst = instances.parse(instance_doc("tiny-relay"))
    with caplog.at_level(logging.INFO, logger="uavdecomp"):
        res = solve(inst, 2, params=dataclasses.replace(FAST, integer_rounding_root_lp=root_lp))
    line = next(r.getMessage() for r in caplog.records
                if r.getMessage().startswith("integer master:") and "candidate" in r.getMessage())
    assert says in line
    if root_lp is not None:
        assert "(all" not in line
    assert res.objective == pytest.approx(TINY["tiny-relay"][1][2][2], abs=1e-6)


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the concurrent master needs two cores")
@pytest.mark.parametrize("time_limit", [None, 30.0])
def test_the_concurrent_integer_master_plans_when_the_integer_master_cannot(
        time_limit: float | None, monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-relay with 2 UAVs: the start plan has J = 0 and the optimum is 0.25025. With every
    # in-process integer master returning nothing, only the one in the child process (on the
    # root LP's paths) can find the optimum; without it the start plan stays
    from formulations.repair import RepairResult

    monkeypatch.setattr(SOLVE_MODULE, "repair",
                        lambda *a, **k: RepairResult("infeasible", None, None, 0.0, 0))
    inst = instances.parse(instance_doc("tiny-relay"))
    optimum = TINY["tiny-relay"][1][2][2]
    params = dataclasses.replace(FAST, branching=False, lns_rounds=0)
    res = solve(inst, 2, time_limit=time_limit, params=params)
    _valid(res, inst, optimum)
    assert res.source == "concurrent-integer-master" and res.counts["concurrent"] == 1
    assert res.objective == pytest.approx(optimum, abs=1e-6)
    assert res.timings["concurrent"] > 0
    alone = solve(inst, 2, time_limit=time_limit,
                  params=dataclasses.replace(params, concurrent=False))
    assert alone.counts["concurrent"] == 0 and "concurrent" not in alone.timings
    assert alone.source == "greedy" and alone.objective == pytest.approx(0.0, abs=1e-12)


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the concurrent master needs two cores")
@pytest.mark.parametrize("first_theta", [True, False])
def test_a_concurrent_master_from_theta_zero_ends_at_its_first_plan_with_theta_above_zero(
        monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture,
        first_theta: bool) -> None:
    # tiny-relay with 2 UAVs: the start plan has θ = 0, so the concurrent master is asked to
    # stop at its first plan above ε_tb (+ the round-off margin); its plan, checked, is the
    # optimum 0.25025 here either way. sf-micro's start plans have θ > 0: no stop there
    from formulations.background import BackgroundRepair
    from formulations.repair import RepairResult
    from formulations.repair_model import ZERO_OBJECTIVE_TOL

    asked: list[float | None] = []

    def recording(*a: Any, **kw: Any) -> BackgroundRepair:
        asked.append(kw.get("stop_above"))
        return BackgroundRepair(*a, **kw)

    monkeypatch.setattr(SOLVE_MODULE, "BackgroundRepair", recording)
    monkeypatch.setattr(SOLVE_MODULE, "repair",
                        lambda *a, **k: RepairResult("infeasible", None, None, 0.0, 0))
    inst = instances.parse(instance_doc("tiny-relay"))
    optimum = TINY["tiny-relay"][1][2][2]
    params = dataclasses.replace(FAST, branching=False, lns_rounds=0,
                                 concurrent_first_theta=first_theta)
    with caplog.at_level(logging.INFO, logger="uavdecomp"):
        res = solve(inst, 2, time_limit=30, params=params)
    _valid(res, inst, optimum)
    assert res.source == "concurrent-integer-master"
    assert res.objective == pytest.approx(optimum, abs=1e-6)
    said = [r.getMessage() for r in caplog.records
            if r.getMessage().startswith("concurrent integer master:")]
    if first_theta:
        assert asked == [pytest.approx(inst.tie_break + ZERO_OBJECTIVE_TOL, abs=1e-15)]
        # (here the selection is solved to its optimum before any stop: test_repair has
        # the stop itself)
        assert "until its first plan with θ > 0" in said[0]
    else:
        assert asked == [None] and "until" not in said[0]
    # without a time limit its plan is taken after the tree only: no stop
    asked.clear()
    solve(inst, 2, params=params)
    assert asked == [None]
    # sf-micro's start plans have θ > 0: no stop there (if the master starts at all)
    monkeypatch.undo()
    monkeypatch.setattr(SOLVE_MODULE, "BackgroundRepair", recording)
    asked.clear()
    micro = instances.load("sf-micro")
    solve(micro, 2, time_limit=8, params=dataclasses.replace(FAST, branching=False,
                                                             lns_rounds=0, dive=False))
    assert all(a is None for a in asked)


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the twin needs two cores")
@pytest.mark.parametrize("time_limit", [None, 30.0])
def test_the_integer_masters_twin_plans_when_no_concurrent_master_runs(
        time_limit: float | None, monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-relay with 2 UAVs (start plan J = 0, optimum 0.25025), every in-process integer
    # master returning nothing: with the concurrent master left out (concurrent_max_paths=0),
    # only the twin, in a child process over the integer master's candidates, finds the
    # optimum; it does not run when the concurrent master does, nor when it is off
    from formulations.repair import RepairResult

    monkeypatch.setattr(SOLVE_MODULE, "repair",
                        lambda *a, **k: RepairResult("infeasible", None, None, 0.0, 0))
    inst = instances.parse(instance_doc("tiny-relay"))
    optimum = TINY["tiny-relay"][1][2][2]
    params = dataclasses.replace(FAST, branching=False, lns_rounds=0, integer_twin=True,
                                 concurrent_max_paths=0)
    res = solve(inst, 2, time_limit=time_limit, params=params)
    _valid(res, inst, optimum)
    assert res.source == "integer-twin" and res.objective == pytest.approx(optimum, abs=1e-6)
    assert res.counts["twin"] == 1 and res.counts["concurrent"] == 0
    assert res.timings["twin"] > 0
    for other in (dataclasses.replace(params, integer_twin=False),
                  dataclasses.replace(params, concurrent=False)):
        alone = solve(inst, 2, time_limit=time_limit, params=other)
        assert alone.counts["twin"] == 0 and "twin" not in alone.timings
        assert alone.source == "greedy" and alone.objective == pytest.approx(0.0, abs=1e-12)
    beside = solve(inst, 2, time_limit=time_limit,
                   params=dataclasses.replace(params, concurrent_max_paths=None))
    assert beside.counts["twin"] == 0 and beside.counts["concurrent"] == 1
    assert beside.source == "concurrent-integer-master"
    # with the in-process master back, its plan (offered first) is the optimum: the twin,
    # asked for its plan at once, can only tie
    monkeypatch.undo()
    both = solve(inst, 2, time_limit=time_limit, params=params)
    _valid(both, inst, optimum)
    assert both.counts["twin"] == 1 and both.source == "integer-master"
    assert both.objective == pytest.approx(optimum, abs=1e-6)


def test_no_concurrent_integer_master_past_its_root_path_count(
        caplog: pytest.LogCaptureFixture) -> None:
    # tiny-relay with 2 UAVs starts one by default (test_cli); with a count of 0 its root
    # paths are too many, the log says so, and the in-process integer master finds the optimum
    inst = instances.parse(instance_doc("tiny-relay"))
    with caplog.at_level(logging.INFO, logger="uavdecomp"):
        res = solve(inst, 2, params=dataclasses.replace(FAST, concurrent_max_paths=0))
    assert res.counts["concurrent"] == 0
    assert any(r.getMessage().startswith("no concurrent integer master:") and
               "(more than 0)" in r.getMessage() for r in caplog.records)
    assert res.objective == pytest.approx(TINY["tiny-relay"][1][2][2], abs=1e-6)


def test_no_concurrent_integer_master_once_the_root_closes_the_gap() -> None:
    # tiny-hover with 2 UAVs: the start plan is optimal and the root bound meets it
    inst = instances.parse(instance_doc("tiny-hover"))
    res = solve(inst, 2, params=FAST)
    assert res.status == "optimal" and res.counts["concurrent"] == 0


def test_two_hop_relay_plan() -> None:
    # tiny-relay2: the video goes A -> R1 -> R2 -> Ω, three UAVs in a chain.
    inst = instances.parse(instance_doc("tiny-relay2"))
    res = solve(inst, 3, params=FAST)
    assert res.plan is not None and res.objective == pytest.approx(0.25025, abs=1e-6)
    names = inst.location_names
    at = {d: names[u.sorties[0].path[0]] for d, u in enumerate(res.plan.uavs) if u.sorties}
    hops = {(at[t.sender], "omega" if t.receiver < 0 else at[t.receiver])
            for t in res.plan.transfers if t.amount > 1e-9}
    assert {("A", "R1"), ("R1", "R2"), ("R2", "omega")} <= hops


def _bound_above(res: Result, optimum: float) -> None:
    # the root LP's value (within lp_tol of its bound) and the tree's bound below it
    assert res.lp_converged and res.lp_value is not None and res.bound is not None
    assert res.lp_value >= optimum - 1e-6
    assert res.bound <= res.lp_value + 1e-4
    assert res.status == "feasible"          # a gap is left here (measured)


def test_sf_micro_plan_below_and_bound_above_the_compact_optimum() -> None:
    # two UAVs here; three in the next test, whose solve checks the same and more. The tree
    # stops at its node limit at the latest (its bound still above the optimum)
    inst = instances.load("sf-micro")
    res = solve(inst, 2, params=FAST)
    _valid(res, inst, SF_MICRO_OPTIMUM[2])
    _bound_above(res, SF_MICRO_OPTIMUM[2])
    assert 1 <= res.counts["bp_nodes"] <= 10
    print(f"sf-micro 2 UAVs: J {res.objective:.6f}, bound {res.bound:.6f}, "
          f"optimum {SF_MICRO_OPTIMUM[2]:.6f}, {res.timings['total']:.1f} s")


def test_sf_micro_three_uavs_reaches_the_compact_optimum() -> None:
    # No time limit on the solve (ten nodes of the tree; the integer masters end well within
    # their own limits: 9-15 s of 60, about 1 s of 10 in fix-and-reprice). Which phase finds
    # the optimum depends on the machine and on ties in the LPs: on some the dive's integral
    # paths, completed by SCIP, are optimal; on an AMD EPYC with the same library versions the
    # dive's plan is 0.4048 and fix-and-reprice reaches 0.566216 from the integer master's
    # plan, but not always from the weaker one of a single-node integer master (0.5289 there).
    inst = instances.load("sf-micro")
    res = solve(inst, 3, params=SolveParams(bp_node_limit=10))
    _valid(res, inst, SF_MICRO_OPTIMUM[3])
    _bound_above(res, SF_MICRO_OPTIMUM[3])
    assert res.objective == pytest.approx(SF_MICRO_OPTIMUM[3], abs=1e-6)
    assert res.counts["dive_steps"] > 0
    assert res.source in {"integer-master", "fix-and-reprice", "concurrent-integer-master",
                          "branch-and-price"}


@pytest.mark.slow
def test_sf_micro_two_uavs_branch_and_price_reaches_the_optimum_and_nearly_proves_it() -> None:
    # Measured (docs/benchmarks.md, "The tree's pace"): without the concurrent master and
    # fix-and-reprice the tree is searched to the end in 112 s (475 nodes; 225 s with nodes
    # started from the node solved before, 272 s also with the periodic integer masters at a
    # fixed interval); a leaf with integral visits stays unresolved at 0.346801, so the
    # proven gap is 0.002%, not 0.
    inst = instances.load("sf-micro")
    res = solve(inst, 2, params=SolveParams(bp_time_limit=1800))
    _valid(res, inst, SF_MICRO_OPTIMUM[2])
    assert res.objective == pytest.approx(SF_MICRO_OPTIMUM[2], abs=1e-6)
    assert res.counts["bp_complete"] and res.bound is not None
    assert res.bound - SF_MICRO_OPTIMUM[2] <= 1e-4


@pytest.mark.slow
def test_sf_micro_three_uavs_proven_optimal_with_the_offload_rows_in_the_tree() -> None:
    # Measured 2026-12-22 (docs/benchmarks.md, "Offload rows"): with the offload rows in the
    # tree, and without the concurrent master, the tree is searched to the end (1185 nodes,
    # 322 s with other work beside it) and the solve ends optimal at the compact optimum;
    # without the rows the tree's bound stops at 0.569835 (six leaves with integral paths
    # whose LP value no plan reaches).
    inst = instances.load("sf-micro")
    res = solve(inst, 3, params=SolveParams(bp_time_limit=900, concurrent=False,
                                            offload_rows="tree"))
    _valid(res, inst, SF_MICRO_OPTIMUM[3])
    assert res.status == "optimal"
    assert res.objective == pytest.approx(SF_MICRO_OPTIMUM[3], abs=1e-6)
    assert res.bound is not None and res.bound - SF_MICRO_OPTIMUM[3] <= 1e-6


def test_full_policy_plan_carries_both_and_is_bounded_by_flexible() -> None:
    inst = instances.parse(instance_doc("tiny-delivery"))
    # full: the pack carrier must carry radio and camera too, so 2 UAVs cannot both deliver the
    # pack (68.75 Wh > 60 with the radio alone) -- the delivery is infeasible under full.
    res = solve(inst, 2, policy="full", params=FAST)
    assert res.status == "infeasible" and "p0" in res.message
    inst = instances.parse(instance_doc("tiny-hover"))
    full = solve(inst, 1, policy="full", params=FAST)
    flex = solve(inst, 1, params=FAST)
    assert full.plan is not None and full.plan.policy == "full"
    assert check(inst, full.plan).feasible
    assert all(s.equipment == ("radio", "camera") for u in full.plan.uavs for s in u.sorties
               if s.path)
    assert full.bound is not None and flex.bound is not None
    assert full.bound <= flex.bound + 1e-9


def test_infeasible_delivery_is_reported_by_name() -> None:
    doc = instance_doc("tiny-delivery")
    doc["fleet"]["battery"] = 50.0       # the pack alone needs 56.25 Wh
    res = solve(instances.parse(doc), 1, params=FAST)
    assert res.status == "infeasible" and res.plan is None and "p0" in res.message


def test_zero_time_limit_returns_the_best_start() -> None:
    inst = instances.load("sf-micro")
    res = solve(inst, 2, time_limit=0.0, params=dataclasses.replace(FAST, use_heuristic=False))
    assert res.stopped_by == "time_limit" and res.source == "greedy"
    assert res.plan is not None and res.bound is None and res.status == "feasible"
    assert res.objective == pytest.approx(0.112079, abs=1e-6)
    # with the insertion heuristic too: its best setting (privilege-monitoring, J = 0.172241,
    # above the constructive plan's 0.112079) is the start, as a flexible plan
    res = solve(inst, 2, time_limit=0.0, params=FAST)
    assert res.source == "heuristic:privilege-monitoring" and res.plan is not None
    assert res.plan.policy == "flexible"
    assert res.objective == pytest.approx(heuristic(inst, 2, setting="privilege-monitoring")
                                          .objective, abs=1e-12)
    assert res.objective == pytest.approx(0.172241, abs=1e-6)


def test_interrupt_returns_the_best_plan_and_bound_so_far() -> None:
    inst = instances.load("sf-micro")
    calls = {"n": 0}

    def pricer(*args: Any, **kw: Any) -> Any:
        calls["n"] += 1
        if calls["n"] > 30:
            raise KeyboardInterrupt
        return price(*args, **kw)

    res = solve(inst, 2, pricer=pricer, params=FAST)
    assert res.stopped_by == "interrupt" and "interrupted" in res.message
    assert res.plan is not None and check(inst, res.plan).feasible
    assert res.bound is None or res.bound >= SF_MICRO_OPTIMUM[2] - 1e-6


def test_bound_found_in_the_dive_is_reported() -> None:
    # measured: after 12 root iterations the bound is 0.4786; the dive's unrestricted first
    # rounds reach 0.40304, which the result must report
    inst = instances.load("sf-micro")
    res = solve(inst, 2, stop=MaxIterations(12),
                params=SolveParams(lns_rounds=0, bp_node_limit=10, integer_node_limit=1))
    _valid(res, inst, SF_MICRO_OPTIMUM[2])
    root = [it.upper_bound for it in res.iterations if it.phase == "root" and it.upper_bound]
    assert res.bound is not None and res.bound < min(root) - 1e-3


def test_stopping_criterion_and_statistics_table(tmp_path: Any) -> None:
    inst = instances.load("sf-micro")
    res = solve(inst, 2, stop=MaxIterations(5),
                params=SolveParams(dive=False, lns_rounds=0, bp_node_limit=10,
                                   integer_time_limit=10))
    assert res.stopped_by == "criterion" and not res.lp_converged and res.lp_value is None
    root = [it for it in res.iterations if it.phase in ("root", "phase-one")]
    assert len(root) == 5
    res.to_csv(tmp_path / "stats.csv")
    frame = res.stats_frame()
    assert list(frame["iteration"]) == list(range(1, len(res.iterations) + 1))
    assert (tmp_path / "stats.csv").read_text().splitlines()[0].startswith("iteration,phase")
    # the incumbent's J and the gap of each iteration, as the progress line has them: a
    # start plan comes before the first iteration; a row has an incumbent's J exactly when
    # the row ended after the incumbent was taken (J rises strictly)
    import pandas as pd

    assert list(frame.columns[-2:]) == ["best_objective", "gap"]
    best = list(frame["best_objective"])
    assert not pd.isna(best[0]) and best == sorted(best)
    assert set(best) <= {inc.objective for inc in res.incumbents}
    for inc in res.incumbents:
        after = frame["time_s"] >= inc.time_s
        assert (frame["best_objective"][after] >= inc.objective).all()
        assert (frame["best_objective"][~after] < inc.objective).all()
    for row in frame.itertuples():
        if pd.isna(row.upper_bound):
            assert pd.isna(row.gap)
        else:
            assert row.gap == relative_gap(row.upper_bound, row.best_objective)
            assert row.gap == pytest.approx((row.upper_bound - row.best_objective)
                                            / row.upper_bound, abs=1e-9)   # (an open gap)
    back = pd.read_csv(tmp_path / "stats.csv")
    pd.testing.assert_frame_equal(back[["best_objective", "gap"]],
                                  frame[["best_objective", "gap"]], check_exact=False)


@pytest.mark.parametrize(("kw", "field"), [({"uavs": 0}, "uavs"), ({"policy": "odd"}, "policy"),
                                           ({"classes": [(UavClass("r", ("radio",)), 2)]},
                                            "classes"),
                                           ({"time_limit": -1.0}, "time_limit")])
def test_bad_input_names_the_field(kw: dict[str, Any], field: str) -> None:
    inst = instances.parse(instance_doc("tiny-hover"))
    uavs = kw.pop("uavs", 1)
    if "classes" in kw:
        kw["policy"] = "fixed"
    with pytest.raises(InputError) as err:
        solve(inst, uavs, **kw)
    assert err.value.field == field


def test_result_refuses_an_invalid_bound() -> None:
    inst = instances.parse(instance_doc("tiny-hover"))
    res = solve(inst, 1, params=FAST)
    assert res.objective is not None
    with pytest.raises(ValueError, match="bound"):
        Result("feasible", res.plan, res.objective, res.objective - 0.1, None, None, True,
               "converged", "cg", res.report)
    with pytest.raises(ValueError, match="optimal"):
        Result("optimal", res.plan, res.objective, res.objective + 0.1, 0.2, None, True,
               "converged", "cg", res.report)


def test_the_incumbents_rise_to_the_plan() -> None:
    inst = instances.parse(instance_doc("tiny-relay"))
    res = solve(inst, 2, params=FAST)
    assert res.objective == pytest.approx(0.25025, abs=1e-6)
    inc = res.incumbents
    assert inc, "a solve with a plan records where it came from"
    assert inc[-1].objective == res.objective and inc[-1].source == res.source
    assert all(b.objective > a.objective and b.time_s >= a.time_s
               for a, b in zip(inc, inc[1:], strict=False))
    assert 0.0 <= inc[0].time_s <= inc[-1].time_s <= res.timings["total"]
    # (the first plan is the constructive one or the heuristic's, before any master)
    assert inc[0].source == "greedy" or inc[0].source.startswith("heuristic:")
    summary = res.summary()["incumbents"]
    assert [(d["time_s"], d["objective"], d["source"]) for d in summary] == \
        [tuple(i) for i in inc]


def test_result_refuses_incumbents_that_do_not_end_at_its_plan() -> None:
    inst = instances.parse(instance_doc("tiny-hover"))
    res = solve(inst, 1, params=FAST)
    assert res.objective is not None and res.objective > 0
    j, src = res.objective, res.source
    base = dataclasses.replace(res, incumbents=[])
    with pytest.raises(ValueError, match="rise"):
        dataclasses.replace(base, incumbents=[Incumbent(0.1, j, "greedy"),
                                              Incumbent(0.2, j, src)])
    with pytest.raises(ValueError, match="rise"):
        dataclasses.replace(base, incumbents=[Incumbent(0.2, j / 2, "greedy"),
                                              Incumbent(0.1, j, src)])
    with pytest.raises(ValueError, match="last incumbent"):
        dataclasses.replace(base, incumbents=[Incumbent(0.1, j / 2, src)])
    with pytest.raises(ValueError, match="last incumbent"):
        dataclasses.replace(base, incumbents=[Incumbent(0.1, j, "not-" + src)])
    assert dataclasses.replace(base, incumbents=[Incumbent(0.1, j / 2, "greedy"),
                                                 Incumbent(0.2, j, src)]).incumbents


@pytest.mark.parametrize(("classes", "optimum"), [
    ("radio+camera=1,radio=1", 0.25025),                       # the hand-optimal plan's kit
    ("radio+camera:monitoring=1,radio:coverage/relay=1", 0.25025),  # sends its own video
    ("radio+camera:monitoring=1,radio:coverage=1", 0.0),       # nobody may relay: nothing out
    ("camera=1,radio=1", 0.0),                                 # a camera alone cannot send
    ("radio+camera:monitoring=1,radio+camera=1", 0.25025),     # two classes, one kit
])
def test_fixed_classes_on_tiny_relay(classes: str, optimum: float) -> None:
    inst = instances.parse(instance_doc("tiny-relay"))
    res = solve(inst, 2, policy="fixed", classes=parse_classes(classes, 2), params=FAST)
    _valid(res, inst, optimum)
    assert res.objective == pytest.approx(optimum, abs=1e-6)
    assert res.plan is not None and res.plan.policy == "fixed"
    assert sorted(u.uav_class or "" for u in res.plan.uavs) == sorted(
        c.name for c, k in parse_classes(classes, 2) for _ in range(k))


@pytest.mark.parametrize(("uavs", "classes"), [
    (2, {"radio", "radio+camera"}), (3, {"radio", "camera", "radio+camera"})])
def test_sf_micro_fixed_policy(uavs: int, classes: set[str]) -> None:
    # the default classes (formulations.policy.default_classes) have the equipment of
    # tests/formulations/optima.py's SF_MICRO_FIXED_CLASSES_BY_N, under other names
    inst = instances.load("sf-micro")
    res = solve(inst, uavs, policy="fixed", params=FAST)
    _valid(res, inst, SF_MICRO_FIXED_OPTIMUM[uavs])
    assert res.plan is not None
    assert {u.uav_class for u in res.plan.uavs} == classes


def test_fixed_policy_starts_from_the_heuristic_on_its_radio_camera_class() -> None:
    # sf-small, 9 UAVs in thirds: the insertion heuristic plans for the 3 radio+camera UAVs
    # (the constructive plan is switched off), the 6 others start idle
    inst = instances.load("sf-small")
    res = solve(inst, 9, policy="fixed", time_limit=6.0,
                params=SolveParams(use_greedy=False, branching=False, lns_rounds=0))
    assert res.plan is not None and res.objective is not None
    rep = check(inst, res.plan)
    assert rep.feasible and rep.objective == pytest.approx(res.objective, abs=1e-9)
    assert res.plan.policy == "fixed"
    assert [u.uav_class for u in res.plan.uavs].count("radio+camera") == 3
    if res.source.startswith("heuristic"):
        flying = [u for u in res.plan.uavs if u.sorties]
        assert flying and all(u.uav_class == "radio+camera" for u in flying)
    assert res.bound is None or res.bound >= res.objective - 1e-9


@pytest.mark.parametrize(("name", "uavs"), CASES)
@pytest.mark.parametrize("policy", ["full", "fixed"])
def test_tiny_other_policies_against_the_compact_optimum(name: str, uavs: int,
                                                         policy: str) -> None:
    # the compact MILP proves the optimum of these tiny cases in well under a second
    from formulations.compact import solve_compact
    from formulations.policy import default_classes

    inst = instances.parse(instance_doc(name))
    classes = default_classes(uavs) if policy == "fixed" else None
    ref = solve_compact(inst, uavs, policy=policy, classes=classes, time_limit=60)
    res = solve(inst, uavs, policy=policy, classes=classes, params=FAST)
    if ref.status == "infeasible":
        assert res.status == "infeasible" and res.plan is None
        return
    assert ref.status == "optimal" and ref.objective is not None
    _valid(res, inst, ref.objective)
    assert res.plan is not None and res.plan.policy == policy
    assert res.objective == pytest.approx(ref.objective, abs=1e-6)


@pytest.mark.parametrize("uavs", sorted(SF_MICRO_FULL_OPTIMUM))
def test_sf_micro_full_policy(uavs: int) -> None:
    inst = instances.load("sf-micro")
    res = solve(inst, uavs, policy="full",
                params=SolveParams(integer_node_limit=1, bp_node_limit=10, lns_rounds=0))
    _valid(res, inst, SF_MICRO_FULL_OPTIMUM[uavs])
    assert res.plan is not None and res.plan.policy == "full"


@pytest.mark.parametrize(("field", "value", "message"), [
    ("bp_min_nodes", -1, "bp_min_nodes must be >= 0"),
    ("integer_rounding_free", -1, "integer_rounding_free must be >= 0"),
    ("integer_rounding_root_lp", -1, "integer_rounding_root_lp must be >= 0"),
    ("concurrent_max_paths", -1, "concurrent_max_paths must be >= 0"),
    ("integer_rens_nodes", -1, "integer_rens_nodes must be >= 0"),
    ("concurrent_rens_nodes", -2, "concurrent_rens_nodes must be >= 0"),
    ("integer_rounding", 1.5, "integer_rounding must be None or in"),
    ("lp_share", 0.9, "with a sum of at most 1"),
])
def test_solve_params_refuse_bad_values(field: str, value: float, message: str) -> None:
    kwargs: dict[str, Any] = {field: value}
    with pytest.raises(ValueError, match=message):
        SolveParams(**kwargs)


@pytest.mark.parametrize("where", ["integer", "lns", "tree"])
def test_ctrl_c_that_scip_caught_ends_the_solve(
        sf_micro: instances.Instance, monkeypatch: pytest.MonkeyPatch, where: str) -> None:
    # SCIP catches SIGINT itself: a Ctrl-C ends its search with status userinterrupt and no
    # KeyboardInterrupt follows, so repair says so (meta["interrupted"]). Before, the solve went
    # on to the tree and fix-and-reprice (measured: a Ctrl-C 18 s into sf-small's 30 s solve
    # ended it 5.1 s later, reported as not interrupted). Here the first repair call of the
    # phase ``where`` says it was interrupted: the solve stops there, with its plan so far.
    real = SOLVE_MODULE.repair
    calls: list[str] = []

    def phase(kw: dict[str, Any]) -> str:
        if "floor" in kw:
            return "lns"
        return "integer" if "rounding_lp_paths" in kw else "tree"

    def interrupting(*a: Any, **kw: Any) -> Any:
        r = real(*a, **kw)
        calls.append(phase(kw))
        if calls[-1] == where:
            return dataclasses.replace(r, meta={**r.meta, "interrupted": True})
        return r

    monkeypatch.setattr(SOLVE_MODULE, "repair", interrupting)
    params = dataclasses.replace(FAST, concurrent=False, dive=False)
    if where == "lns":      # the tree left out: fix-and-reprice follows the integer master
        params = dataclasses.replace(params, branching=False)
    res = solve(sf_micro, 2, time_limit=60, params=params)
    assert calls.count(where) == 1 and calls[-1] == where     # nothing after it
    assert res.message is not None and "interrupted" in res.message
    assert res.plan is not None and check(inst := sf_micro, res.plan).feasible
    assert res.objective is not None and res.objective <= SF_MICRO_OPTIMUM[2] + 1e-6
    assert res.bound is not None and res.bound >= SF_MICRO_OPTIMUM[2] - 1e-6
    assert check(inst, res.plan).objective == pytest.approx(res.objective, abs=1e-9)
    assert res.timings["total"] < 55


@pytest.mark.parametrize("level", [0.1, None])
def test_fix_and_reprice_gets_the_plateau_level_from_the_bound(
        sf_micro: instances.Instance, monkeypatch: pytest.MonkeyPatch,
        level: float | None) -> None:
    # lns_zero_level is a fraction of the bound on J when fix-and-reprice starts (without a
    # tree the bound does not change after it); None passes None. Only the call is looked
    # at: fix-and-reprice itself is left out (the plan it is given comes back, no step tried)
    seen: list[dict[str, Any]] = []

    def recording(cg: Any, plan: Any, j: float, *a: Any, **kw: Any) -> Any:
        seen.append(kw)
        return plan, j, {"tried": 0, "improved": 0}

    monkeypatch.setattr(SOLVE_MODULE, "improve", recording)
    params = dataclasses.replace(FAST, concurrent=False, dive=False, branching=False,
                                 lns_zero_level=level)
    res = solve(sf_micro, 2, time_limit=30, params=params)
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert len(seen) == 1
    if level is None:
        assert seen[0]["zero_level"] is None
    else:
        assert res.bound is not None
        assert seen[0]["zero_level"] == pytest.approx(0.1 * res.bound, abs=1e-12)


@pytest.mark.parametrize(("zero_theta", "level"), [(None, 0.1), (1.0, 0.1), (1.0, None)])
def test_the_integer_master_lifts_the_pairs_while_the_best_plan_has_theta_zero(
        sf_micro: instances.Instance, monkeypatch: pytest.MonkeyPatch,
        zero_theta: float | None, level: float | None) -> None:
    # integer_zero_level: the in-process integer master gets floor=(level * bound,
    # LIFT_WEIGHT) only while the best plan's θ is at most ZERO_THETA. sf-micro's start plans
    # have θ > 0, so a ZERO_THETA of 1 stands for a start plan with θ = 0; the plan the
    # master returns with the floor is still judged by its J (the checker's)
    calls: list[dict[str, Any]] = []
    real = SOLVE_MODULE.repair

    def recording(*a: Any, **kw: Any) -> Any:
        if "rounding_lp_paths" in kw:
            calls.append(kw)
        return real(*a, **kw)

    monkeypatch.setattr(SOLVE_MODULE, "repair", recording)
    if zero_theta is not None:
        monkeypatch.setattr(SOLVE_MODULE, "ZERO_THETA", zero_theta)
    params = dataclasses.replace(FAST, concurrent=False, dive=False, branching=False,
                                 lns_rounds=0, integer_zero_level=level)
    res = solve(sf_micro, 2, time_limit=30, params=params)
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert len(calls) == 1
    if zero_theta is None or level is None:
        assert calls[0].get("floor") is None
    else:
        assert res.bound is not None
        assert calls[0]["floor"] == (pytest.approx(0.1 * res.bound, abs=1e-12), LIFT_WEIGHT)


def test_fix_and_reprice_gets_the_other_phases_plans_to_start_again_from(
        sf_micro: instances.Instance, monkeypatch: pytest.MonkeyPatch) -> None:
    # lns_restarts: the other phases' checked plans below the start plan, best first, at most
    # that many, each with its checked J. Fix-and-reprice itself is left out
    seen: list[tuple[float, dict[str, Any]]] = []

    def recording(cg: Any, plan: Any, j: float, *a: Any, **kw: Any) -> Any:
        seen.append((j, kw))
        return plan, j, {"tried": 0, "improved": 0}

    monkeypatch.setattr(SOLVE_MODULE, "improve", recording)
    params = dataclasses.replace(FAST, concurrent=False, dive=False, branching=False,
                                 lns_restarts=2)
    res = solve(sf_micro, 2, time_limit=30, params=params)
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert len(seen) == 1
    start, kw = seen[0]
    js = [j for _, j in kw["restarts"]]
    assert len(js) == 2 and js == sorted(js, reverse=True) and js[0] < start
    for plan, j in kw["restarts"]:
        rep = check(sf_micro, plan)
        assert rep.feasible and rep.objective == pytest.approx(j, abs=1e-9)
    seen.clear()
    solve(sf_micro, 2, time_limit=30, params=dataclasses.replace(params, lns_restarts=0))
    assert seen[0][1]["restarts"] == []


@pytest.mark.parametrize("threads", [1, 2])
def test_the_pricing_runs_on_the_threads_asked_for(
        monkeypatch: pytest.MonkeyPatch, threads: int) -> None:
    # pricing_threads reaches every compiled pricing call, and the solve ends where it ends
    # with one thread: the columns do not depend on the threads
    from decomp.pricing import fast

    real, seen = fast.price_fast, set()

    inst = instances.parse(instance_doc("tiny-relay"))

    def recording(*a: Any, **kw: Any) -> Any:
        if a[0] is inst:                  # (not the warm-up's, on sf-micro)
            seen.add(kw.get("threads"))
        return real(*a, **kw)

    monkeypatch.setattr(fast, "price_fast", recording)
    params = dataclasses.replace(FAST, concurrent=False, pricing_threads=threads)
    res = solve(inst, 2, params=params)
    assert seen == {threads}
    assert res.objective == pytest.approx(TINY["tiny-relay"][1][2][2], abs=1e-6)
    one = solve(inst, 2, params=dataclasses.replace(params, pricing_threads=1))
    assert res.bound == one.bound and res.lp_value == one.lp_value
    assert res.counts["columns"] == one.counts["columns"]
    with pytest.raises(ValueError, match="pricing_threads"):
        SolveParams(pricing_threads=0)


def test_the_pricing_has_one_thread_while_a_child_process_searches() -> None:
    # a running child search has the other core; one that has ended, or whose result was
    # taken, does not
    from decomp.solve import ChildSearches

    class Child:
        def __init__(self) -> None:
            self.collected, self.finished = False, False

        def done(self) -> bool:
            return self.finished

    cores = ChildSearches(None)
    assert cores.pricing_threads() is None
    a, b = Child(), Child()
    cores.add(a)  # type: ignore[arg-type]
    cores.add(b)  # type: ignore[arg-type]
    assert cores.pricing_threads() == 1
    a.finished = True
    assert cores.pricing_threads() == 1
    b.collected = True
    assert cores.pricing_threads() is None
    assert ChildSearches(2).pricing_threads() == 2


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the concurrent master needs two cores")
def test_the_solve_prices_on_one_thread_while_the_concurrent_master_runs(
        sf_micro: instances.Instance, monkeypatch: pytest.MonkeyPatch) -> None:
    # the concurrent master is held "running" until its result is collected: the dive's
    # pricing then has one thread; the root's, before it starts, has the two asked for
    from decomp.pricing import fast
    from formulations.background import BackgroundRepair

    started: list[Any] = []

    class Held(BackgroundRepair):
        def __init__(self, *a: Any, **kw: Any) -> None:
            super().__init__(*a, **kw)
            started.append(self)

        def done(self) -> bool:
            return bool(self.collected)

    real, calls = fast.price_fast, []

    def recording(*a: Any, **kw: Any) -> Any:
        if a[0] is sf_micro:
            calls.append((kw.get("threads"), bool(started) and not started[0].collected))
        return real(*a, **kw)

    monkeypatch.setattr(SOLVE_MODULE, "BackgroundRepair", Held)
    monkeypatch.setattr(fast, "price_fast", recording)
    res = solve(sf_micro, 2, params=dataclasses.replace(FAST, pricing_threads=2,
                                                         branching=False, lns_rounds=0))
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert started and res.counts["dive_steps"] > 0
    assert {t for t, running in calls if not running} == {2}
    assert {t for t, running in calls if running} == {1}


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the concurrent master needs two cores")
@pytest.mark.parametrize(("into_lns", "age", "poll"), [
    (100.0, "fresh", True), (100.0, "none", True), (100.0, "fresh", False),
    (None, "fresh", False), (100.0, "old", False), (100.0, "theta", False)])
def test_a_concurrent_master_near_its_end_searches_on_beside_fix_and_reprice(
        monkeypatch: pytest.MonkeyPatch, into_lns: float | None, age: str,
        poll: bool) -> None:
    # tiny-relay with 2 UAVs, the tree left out (its share goes to fix-and-reprice), the
    # in-process integer masters finding nothing (the start plan, θ = 0, is the incumbent);
    # the concurrent master is held "running" until fix-and-reprice has started. Within
    # concurrent_into_lns steps of its end, with its latest plan just found ("fresh") or none
    # yet ("none"), it is not asked for its plan: fix-and-reprice is given ``arrivals``,
    # which answers with the master's plan once it has ended (here the optimum 0.25025), and
    # adopting it makes it the result; when fix-and-reprice ends without asking (poll off),
    # the solve still waits for that plan. With None, or with its latest plan older than
    # INTO_LNS_QUIET_STEPS steps ("old"), or with a fresh plan that cannot have θ = 0 while
    # the incumbent has θ = 0 ("theta"), it is asked at once and fix-and-reprice gets no
    # ``arrivals`` (this fake master holds its plan back then: nothing is asserted of J).
    # (The fake's latest plans other than "theta" score 0: θ = 0.)
    from formulations.background import BackgroundRepair

    released = [False]
    interrupted: list[bool] = []

    class Late(BackgroundRepair):
        def done(self) -> bool:
            return self.collected or (released[0] and super().done())

        def result(self, timeout: float | None = 0.0) -> Any:
            return super().result(None) if released[0] else None

        def interrupt(self) -> None:
            interrupted.append(True)
            super().interrupt()

        def since_last_plan(self) -> float | None:
            return {"fresh": 0.0, "old": 1e6, "none": None, "theta": 0.0}[age]

        def latest_objective(self) -> float | None:
            return {"fresh": 0.0, "old": 0.0, "none": None, "theta": 0.25}[age]

    real = SOLVE_MODULE.repair
    inst = instances.parse(instance_doc("tiny-relay"))
    optimum = TINY["tiny-relay"][1][2][2]
    got: list[Any] = []

    def nothing(*a: Any, **kw: Any) -> Any:
        return dataclasses.replace(real(*a, **kw), plan=None, objective=None)

    def reprice(cg: Any, start: Any, start_j: float, *a: Any, **kw: Any) -> Any:
        arrivals = kw.get("arrivals")
        got.append(arrivals)
        released[0] = True
        if arrivals is None or not poll:
            return start, start_j, {"tried": 0, "improved": 0}
        t0 = time.perf_counter()
        while (came := arrivals()) is None and time.perf_counter() - t0 < 30:
            time.sleep(0.05)
        assert came is not None
        return came[0], came[1], {"tried": 0, "improved": 0, "adopted": 1}

    monkeypatch.setattr(SOLVE_MODULE, "BackgroundRepair", Late)
    monkeypatch.setattr(SOLVE_MODULE, "repair", nothing)
    monkeypatch.setattr(SOLVE_MODULE, "improve", reprice)
    params = dataclasses.replace(FAST, bp_min_nodes=10**9, concurrent_into_lns=into_lns)
    res = solve(inst, 2, time_limit=60, params=params)
    assert res.counts["bp_to_lns"] == 1 and len(got) == 1
    if into_lns is None or age in ("old", "theta"):
        assert got == [None] and interrupted == [True]
        assert res.counts["concurrent_into_lns"] == 0
        return
    assert got[0] is not None and interrupted == []
    assert res.counts["concurrent_into_lns"] == 1
    _valid(res, inst, optimum)
    assert res.objective == pytest.approx(optimum, abs=1e-6)
    assert res.source == "concurrent-integer-master"
    assert res.counts["lns_adopted"] == int(poll)


def test_fix_and_reprice_improvements_become_the_incumbent_as_they_come(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # tiny-relay with 2 UAVs, every integer master finding nothing: the start plan is the
    # incumbent when fix-and-reprice starts. Its improvement (here the hand optimum) is the
    # solve's incumbent as soon as it is reported, so the progress lines show it, and a Ctrl-C
    # that comes after it (here, raised past fix-and-reprice's own handler) keeps it.
    from formulations.plan import plan_from_dict
    from tests.tiny import plan_doc

    inst = instances.parse(instance_doc("tiny-relay"))
    optimum = TINY["tiny-relay"][1][2][2]
    best = plan_from_dict(plan_doc("tiny-relay", 2, inst.content_hash), inst)
    assert check(inst, best).objective == pytest.approx(optimum, abs=1e-9)
    real = SOLVE_MODULE.repair
    started: list[float] = []

    def nothing(*a: Any, **kw: Any) -> Any:
        return dataclasses.replace(real(*a, **kw), plan=None, objective=None)

    def reprice(cg: Any, start: Any, start_j: float, *a: Any, **kw: Any) -> Any:
        started.append(start_j)
        kw["on_improve"](best, check(inst, best).objective)
        raise KeyboardInterrupt

    monkeypatch.setattr(SOLVE_MODULE, "repair", nothing)
    monkeypatch.setattr(SOLVE_MODULE, "improve", reprice)
    res = solve(inst, 2, params=dataclasses.replace(FAST, concurrent=False, branching=False))
    assert len(started) == 1 and started[0] < optimum - 1e-3
    assert res.objective == pytest.approx(optimum, abs=1e-9)
    assert res.source == "fix-and-reprice"
    assert res.message is not None and "interrupted" in res.message
    assert res.plan is not None and check(inst, res.plan).feasible


class _Ready:
    """A concurrent integer master that has the plan of sf-micro's optimal sorties (2 UAVs)
    and says it has ended once ``ready()`` does."""

    def __init__(self, inst: instances.Instance, n: int, sorties: Any, *,
                 ready: Any, ctrl_c: bool = False, **kw: Any) -> None:
        from formulations.plan import Sortie
        from formulations.repair import repair

        best = [Sortie(*t) for t in SF_MICRO_2_OPTIMAL_SORTIES]
        self.res = repair(inst, n, best, required=best, time_limit=30, method="cg",
                          policy=kw["policy"])
        if ctrl_c:          # what a child that Ctrl-C ended with a plan returns
            self.res = dataclasses.replace(self.res, meta={**self.res.meta,
                                                           "interrupted": True})
        self.ready, self.collected, self.interrupted = ready, False, False
        self.wall_s, self.error = 0.1, None

    def done(self) -> bool:
        return bool(self.ready())

    def result(self, timeout: float | None = 0.0) -> Any:
        if not self.done():
            return None
        self.collected = True
        return self.res

    def interrupt(self) -> None:
        pass

    def cancel(self) -> None:
        pass


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the concurrent master needs two cores")
@pytest.mark.parametrize("yields", [True, False])
def test_the_integer_master_stops_when_the_concurrent_master_ends_with_a_better_plan(
        sf_micro: instances.Instance, monkeypatch: pytest.MonkeyPatch, yields: bool) -> None:
    # the concurrent master ends while the in-process integer master searches (it finds
    # 0.314170 on sf-micro with 2 UAVs), with the optimum: the in-process master stops for
    # it (its selection "stopped", in far less than its 20 s), and the solve has that plan;
    # with integer_yields off it searches on
    started: list[bool] = []
    real = SOLVE_MODULE.repair
    runs: list[Any] = []

    def in_process(*a: Any, **kw: Any) -> Any:
        if "stop_when" in kw:        # (the in-process integer master's call)
            started.append(True)
            runs.append(real(*a, **kw))
            return runs[-1]
        return real(*a, **kw)

    import formulations.scip as scip

    monkeypatch.setattr(scip, "STOP_POLL_S", 0.0)    # (asked at SCIP's first LP already)
    monkeypatch.setattr(SOLVE_MODULE, "repair", in_process)
    monkeypatch.setattr(SOLVE_MODULE, "BackgroundRepair",
                        lambda *a, **kw: _Ready(*a, ready=lambda: bool(started), **kw))
    params = dataclasses.replace(FAST, branching=False, lns_rounds=0, dive=False,
                                 integer_stall_s=None, integer_yields=yields,
                                 integer_max_s=8.0)
    res = solve(sf_micro, 2, time_limit=60, params=params)
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert res.objective == pytest.approx(SF_MICRO_OPTIMUM[2], abs=1e-6)
    assert res.source == "concurrent-integer-master"
    assert len(runs) == 1
    status = runs[0].meta.get("selection_status", runs[0].status)
    if yields:
        assert status == "stopped" and res.timings["integer"] < 4.0
        assert runs[0].objective is not None and res.objective is not None
        assert runs[0].objective < res.objective - 1e-6
    else:
        assert status != "stopped"


@pytest.mark.parametrize(("time_limit", "share", "stall"), [
    (20.0, 0.1, 2.0), (20.0, None, 30.0), (600.0, 0.1, 30.0), (None, 0.1, None)])
def test_the_integer_masters_stall_is_a_share_of_the_time_limit(
        monkeypatch: pytest.MonkeyPatch, time_limit: float | None, share: float | None,
        stall: float | None) -> None:
    # tiny-split (its root gap keeps the integer master in the solve): the in-process
    # integer master's stall is integer_stall_s (30 s) capped at integer_stall_share of the
    # time limit, and none without a time limit
    from tests.decomp.test_branching import _split_doc

    inst = instances.parse(_split_doc())
    real, stalls = SOLVE_MODULE.repair, []

    def recording(*a: Any, **kw: Any) -> Any:
        if "stop_when" in kw:        # (the in-process integer master's call)
            stalls.append(kw["stall_s"])
        return real(*a, **kw)

    monkeypatch.setattr(SOLVE_MODULE, "repair", recording)
    res = solve(inst, 1, time_limit=time_limit,
                params=dataclasses.replace(FAST, integer_stall_share=share, branching=False,
                                           lns_rounds=0, concurrent=False))
    assert res.plan is not None and stalls == [stall]


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="the concurrent master needs two cores")
def test_a_concurrent_master_ended_by_ctrl_c_ends_the_solve_with_its_plan(
        sf_micro: instances.Instance, monkeypatch: pytest.MonkeyPatch) -> None:
    # the concurrent master reports a Ctrl-C (with its plan, the optimum) while the in-process
    # master searches: the Ctrl-C reached the solve too, so it stops there with the best plan
    # so far, as after a Ctrl-C of its own (no tree, no fix-and-reprice after it)
    import formulations.scip as scip

    started: list[bool] = []
    real = SOLVE_MODULE.repair

    def in_process(*a: Any, **kw: Any) -> Any:
        if "stop_when" in kw:
            started.append(True)
        return real(*a, **kw)

    monkeypatch.setattr(scip, "STOP_POLL_S", 0.0)
    monkeypatch.setattr(SOLVE_MODULE, "repair", in_process)
    monkeypatch.setattr(SOLVE_MODULE, "BackgroundRepair",
                        lambda *a, **kw: _Ready(*a, ready=lambda: bool(started), ctrl_c=True,
                                                **kw))
    res = solve(sf_micro, 2, time_limit=60, params=dataclasses.replace(
        FAST, dive=False, integer_stall_s=None, integer_max_s=8.0))
    _valid(res, sf_micro, SF_MICRO_OPTIMUM[2])
    assert res.objective == pytest.approx(SF_MICRO_OPTIMUM[2], abs=1e-6)
    assert "interrupted" in res.message and res.counts["lns_tried"] == 0
    assert "bp_nodes" not in res.counts
