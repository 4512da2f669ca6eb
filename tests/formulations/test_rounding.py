"""LP rounding: the HiGHS relaxation of a SCIP model and the floor/ceiling restriction."""

from __future__ import annotations

import pytest
from pyscipopt import Model

import instances
from decomp.lp_bound import lp_bound
from formulations.check import check
from formulations.repair import repair
from formulations.rounding import lp_relaxation, restore_bounds, restrict_to_rounding
from tests.tiny import TINY, instance_doc


def _model() -> tuple[Model, list]:
    # max 3x + 2y + z  s.t.  x <= 1.5, y <= 2.2, x + y + z <= 10, integers in [0, 10]:
    # the LP optimum is x = 1.5, y = 2.2, z = 6.3 (unique), the integer one x = 1, y = 2, z = 7
    m = Model()
    m.hideOutput()
    x = m.addVar("x", vtype="I", lb=0, ub=10)
    y = m.addVar("y", vtype="I", lb=0, ub=10)
    z = m.addVar("z", vtype="I", lb=0, ub=10)
    m.addCons(x <= 1.5)
    m.addCons(y <= 2.2)
    m.addCons(x + y + z <= 10)
    m.setObjective(3 * x + 2 * y + z, sense="maximize")
    return m, [x, y, z]


def test_lp_relaxation_value_and_columns() -> None:
    m, _ = _model()
    res = lp_relaxation(m)
    assert res is not None
    value, cols = res
    assert value == pytest.approx(3 * 1.5 + 2 * 2.2 + 6.3, abs=1e-7)
    assert cols["x"] == pytest.approx(1.5, abs=1e-7)
    assert cols["y"] == pytest.approx(2.2, abs=1e-7)
    assert cols["z"] == pytest.approx(6.3, abs=1e-7)


def test_columns_fixed_at_zero_in_the_relaxation_only() -> None:
    # z at 0: x = 1.5, y = 2.2 stay, the value drops by 6.3; the model keeps z's bounds
    m, v = _model()
    res = lp_relaxation(m, zero=["z"])
    assert res is not None
    assert res[0] == pytest.approx(3 * 1.5 + 2 * 2.2, abs=1e-7)
    assert res[1]["z"] == pytest.approx(0.0, abs=1e-9)
    assert (v[2].getLbOriginal(), v[2].getUbOriginal()) == (0, 10)
    r = restrict_to_rounding(m, v, lp_zero=["z"])
    assert [(x.getLbOriginal(), x.getUbOriginal()) for x in v] == [(1, 2), (2, 3), (0, 0)]
    assert (r.fixed, r.free) == (1, 2)


def test_restriction_is_floor_and_ceiling_and_is_undone() -> None:
    m, v = _model()
    r = restrict_to_rounding(m, v[:2])              # z is not restricted
    assert (r.fixed, r.free) == (0, 2)
    assert [(x.getLbOriginal(), x.getUbOriginal()) for x in v] == [(1, 2), (2, 3), (0, 10)]
    assert r.bounds == {"x": (0, 10), "y": (0, 10)}
    m.optimize()
    assert m.getObjVal() == pytest.approx(3 + 4 + 7)   # the integer optimum is in the range
    m.freeTransform()
    restore_bounds(m, v, r.bounds)
    assert [(x.getLbOriginal(), x.getUbOriginal()) for x in v] == [(0, 10)] * 3


def test_kept_values_widen_the_range() -> None:
    m, v = _model()
    r = restrict_to_rounding(m, v, keep={"y": 0.0, "z": 6.0})
    # y: [2, 3] widened to 0; z: [6, 7] holds 6 already
    assert [(x.getLbOriginal(), x.getUbOriginal()) for x in v] == [(1, 2), (0, 3), (6, 7)]
    assert (r.fixed, r.free) == (0, 3)


def _fractions() -> tuple[Model, list]:
    # max Σ x_i  s.t.  x_i <= c_i with c = 0.2, 0.9, 0.5, 1.7: the LP is x = c, unique
    m = Model()
    m.hideOutput()
    caps = [0.2, 0.9, 0.5, 1.7]
    xs = [m.addVar(f"x{i}", vtype="I", lb=0, ub=5) for i in range(len(caps))]
    for x, c in zip(xs, caps, strict=True):
        m.addCons(x <= c)
    m.setObjective(sum(xs), sense="maximize")
    return m, xs


def test_max_free_rounds_down_the_smallest_fractions() -> None:
    # fractional parts 0.2, 0.9, 0.5, 0.7: with two left free, x0 (0.2) and x2 (0.5) go down
    m, xs = _fractions()
    r = restrict_to_rounding(m, xs, max_free=2)
    assert (r.fixed, r.free) == (2, 2)
    assert [(x.getLbOriginal(), x.getUbOriginal()) for x in xs] == [(0, 0), (0, 1), (0, 0),
                                                                    (1, 2)]


def test_max_free_never_drops_a_kept_ceiling() -> None:
    # the hint needs x0 = 1 (its ceiling): x2, x3 and x1 are rounded down instead, in the
    # order of their fractions, until x0 alone is free
    m, xs = _fractions()
    r = restrict_to_rounding(m, xs, keep={"x0": 1.0}, max_free=1)
    assert (r.fixed, r.free) == (3, 1)
    assert [(x.getLbOriginal(), x.getUbOriginal()) for x in xs] == [(0, 1), (0, 0), (0, 0),
                                                                    (1, 1)]


def test_an_lp_out_of_time_changes_nothing() -> None:
    m, v = _model()
    r = restrict_to_rounding(m, v, time_limit=0.0)
    assert r.lp_value is None and r.bounds == {}
    assert [(x.getLbOriginal(), x.getUbOriginal()) for x in v] == [(0, 10)] * 3


def test_an_lp_out_of_time_rounds_the_fallback() -> None:
    # the LP gets no time: the given values are rounded instead, z (not given) is left alone
    m, v = _model()
    r = restrict_to_rounding(m, v, time_limit=0.0, fallback={"x": 0.4, "y": 3.0},
                             keep={"y": 1.0})
    assert r.lp_value is None and r.source == "fallback"
    # x: [0, 1]; y: 3 widened to hold the kept 1
    assert [(x.getLbOriginal(), x.getUbOriginal()) for x in v] == [(0, 1), (1, 3), (0, 10)]
    assert (r.fixed, r.free) == (0, 2)
    assert restrict_to_rounding(_model()[0], v, time_limit=0.0).source == "none"
    assert restrict_to_rounding(_model()[0], _model()[1]).source == "lp"


@pytest.mark.parametrize(("name", "uavs"), [("tiny-hover", 2), ("tiny-relay", 2),
                                            ("tiny-relay2", 3)])
@pytest.mark.parametrize("share", [0.5, 1.0])
def test_integer_master_with_rounding_keeps_the_optimum(name: str, uavs: int,
                                                        share: float) -> None:
    # the rounding is solved first, then the whole model from its plan: the optimum is kept
    inst = instances.parse(instance_doc(name))
    master = lp_bound(inst, uavs).master
    assert master is not None
    pool = [c.sortie for c in master.columns]
    res = repair(inst, uavs, pool, time_limit=20, relay="optimistic", rounding=share)
    assert res.meta["rounding_lp"] is not None
    # the rounding of a tiny model is solved at once, and the whole model searched after it
    assert res.meta["rounding_solved"] == (res.meta["rounding_changed"] > 0)
    assert res.meta["rounding_widened"] == (res.meta["rounding_changed"] > 0)
    assert res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(res.objective, abs=1e-6)
    assert rep.objective == pytest.approx(TINY[name][1][uavs][2], abs=1e-6)


def test_rounding_share_out_of_range_is_refused() -> None:
    inst = instances.parse(instance_doc("tiny-hover"))
    with pytest.raises(ValueError, match="rounding must be None or in"):
        repair(inst, 1, [], rounding=0.0)


def test_integer_master_rounds_its_fallback_without_an_lp(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # HiGHS out of time: the master LP's paths are rounded instead (every other path, relay
    # candidates too, fixed at 0), then the whole model is searched: the optimum is kept
    import formulations.rounding as rounding_module
    from formulations.repair import path_key

    monkeypatch.setattr(rounding_module, "lp_relaxation", lambda *a, **k: None)
    inst = instances.parse(instance_doc("tiny-relay"))
    lp = lp_bound(inst, 2)
    assert lp.master is not None
    sol = lp.master.solve()
    values: dict[tuple[object, ...], float] = {}
    for col, v in zip(lp.master.columns, sol.x, strict=True):
        key = (0, *path_key(col.sortie))
        values[key] = values.get(key, 0.0) + float(v)
    pool = [c.sortie for c in lp.master.columns]
    res = repair(inst, 2, pool, time_limit=20, relay="optimistic", rounding=1.0,
                 rounding_fallback=values)
    assert res.meta["rounding_source"] == "fallback" and res.meta["rounding_lp"] is None
    assert res.meta["rounding_changed"] > 0 and res.meta["rounding_widened"]
    assert res.plan is not None
    rep = check(inst, res.plan)
    assert rep.feasible, rep.summary()
    assert rep.objective == pytest.approx(TINY["tiny-relay"][1][2][2], abs=1e-6)


def test_paths_left_out_of_the_lp_are_rounded_to_zero() -> None:
    # tiny-hover: with no path in the LP its value is 0 and every x is fixed at 0; the
    # restriction (no plan) is solved at once, the whole model searched: the optimum is kept
    inst = instances.parse(instance_doc("tiny-hover"))
    master = lp_bound(inst, 2).master
    assert master is not None
    pool = [c.sortie for c in master.columns]
    full = repair(inst, 2, pool, time_limit=20, relay="optimistic", rounding=1.0)
    none = repair(inst, 2, pool, time_limit=20, relay="optimistic", rounding=1.0,
                  rounding_lp_paths=set())
    assert full.meta["rounding_lp"] == pytest.approx(0.5005, abs=1e-6)
    assert none.meta["rounding_lp"] == pytest.approx(0.0, abs=1e-9)
    assert none.meta["rounding_free"] == 0 and none.meta["rounding_widened"]
    assert none.objective == pytest.approx(TINY["tiny-hover"][1][2][2], abs=1e-6)


def test_ctrl_c_stops_the_relaxation_lp_within_an_iteration() -> None:
    # SIGINT 0.3 s into an IPM solve of about 2 s: the LP stops at once and KeyboardInterrupt
    # follows, as after any Ctrl-C (it waited for the LP to end: 21.6 s in the concurrent
    # integer master's child on sf-small)
    import os
    import signal
    import threading
    import time

    import highspy
    import numpy as np

    from formulations.rounding import _run_interruptible

    rng = np.random.default_rng(1)
    m, n = 1500, 3000
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.addVars(n, np.zeros(n), np.full(n, 10.0))
    h.changeColsCost(n, np.arange(n, dtype=np.int32), -rng.random(n))
    a = rng.random((m, n)) * (rng.random((m, n)) < 0.05)
    for i in range(m):
        idx = np.nonzero(a[i])[0].astype(np.int32)
        h.addRow(-highspy.kHighsInf, 1.0 + rng.random(), len(idx), idx, a[i, idx])
    h.setOptionValue("solver", "ipm")
    # (a shell's background job starts with SIGINT ignored, which the LP then respects)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
        t0 = time.perf_counter()
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            _run_interruptible(h)
        assert time.perf_counter() - t0 < 1.5
        assert h.getModelStatus() != highspy.HighsModelStatus.kOptimal
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler   # restored
    finally:
        signal.signal(signal.SIGINT, before)
