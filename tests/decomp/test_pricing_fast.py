"""The compiled pricing against the reference labeling: same bounds, columns and reduced costs.

The reference (:func:`decomp.pricing.price`) is checked against brute force and hand derivations
in ``test_pricing.py``; here :func:`decomp.pricing.fast.price_fast` only has to agree with it, on
the bundled instances and the tiny ones, under random duals and the master's own.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import pytest

import instances
from decomp.duals import Duals
from decomp.master import MasterLP
from decomp.pricing import fast, labeling, price
from decomp.pricing.fast import price_fast
from tests.decomp.test_pricing import _brute_doc, _check_columns, _dominance_doc
from tests.tiny import TINY, instance_doc

TOL = 1e-9


def _random_duals(inst: instances.Instance, rng: np.random.Generator, density: float = 0.6,
                  n_classes: int = 1) -> Duals:
    """Non-negative service and delivery duals (a share ``density`` non-zero), free flow duals."""
    d = Duals.zeros(inst, n_classes)
    service = rng.random(d.service.shape) * (rng.random(d.service.shape) < density)
    delivery = rng.random(d.delivery.shape) * (rng.random(d.delivery.shape) < 0.7)
    return Duals(service, d.window, delivery, rng.normal(0.0, 0.5, d.flow.shape), d.fleet)


def _master_duals(inst: instances.Instance, n_uavs: int, iterations: int) -> list[Duals]:
    """The duals of the first ``iterations`` master LPs of column generation (phase one too)."""
    master = MasterLP(inst, n_uavs)
    out = []
    for _ in range(iterations):
        duals = master.solve().duals()
        out.append(duals)
        master.add_columns(price_fast(inst, duals).columns)
    return out


def _assert_same(inst: instances.Instance, duals: Duals, **kw: Any) -> labeling.PricingResult:
    """price_fast and price agree; returns the fast result."""
    ref = price(inst, duals, **kw)
    got = price_fast(inst, duals, **kw)
    assert got.exact == ref.exact == (kw.get("max_labels") is None)
    assert got.best_by_interval.keys() == ref.best_by_interval.keys()
    for key, v in ref.best_by_interval.items():
        assert got.best_by_interval[key] == pytest.approx(v, abs=TOL), key
    assert got.best_by_arc.keys() == ref.best_by_arc.keys()
    for arc, v in ref.best_by_arc.items():
        assert got.best_by_arc[arc] == pytest.approx(v, abs=TOL), arc
    assert len(got.reduced_costs) == len(ref.reduced_costs) == len(got.columns)
    assert sorted(got.reduced_costs) == pytest.approx(sorted(ref.reduced_costs), abs=TOL)
    for col, rc in zip(got.columns, got.reduced_costs, strict=True):
        assert col.reduced_cost(inst, duals) == pytest.approx(rc, abs=TOL)
    # Stronger than the above, and what the kernel is built for: the reference's tie-breaks are
    # reproduced, so even the columns (and their order) and the label count are the same.
    assert got.columns == ref.columns
    assert got.n_labels == ref.n_labels
    return got


def _check_heuristic(inst: instances.Instance, duals: Duals, max_labels: int) -> None:
    """With max_labels: the same as the reference, feasible columns, never above exact."""
    heur = _assert_same(inst, duals, max_labels=max_labels)
    _check_columns(inst, duals, heur)
    exact = price_fast(inst, duals)
    for key, v in heur.best_by_interval.items():
        assert v <= exact.best_by_interval[key] + TOL


# ----------------------------------------------------------------------------- bundled
@pytest.fixture(scope="module")
def micro_duals(sf_micro: instances.Instance) -> list[Duals]:
    rng = np.random.default_rng(11)
    return _master_duals(sf_micro, 3, 4) + [_random_duals(sf_micro, rng) for _ in range(3)]


def test_sf_micro_matches_reference(sf_micro: instances.Instance,
                                    micro_duals: list[Duals]) -> None:
    for duals in micro_duals:
        _check_columns(sf_micro, duals, _assert_same(sf_micro, duals))
        _check_heuristic(sf_micro, duals, 8)
        _check_heuristic(sf_micro, duals, 1)


def test_offload_duals_match_reference(sf_micro: instances.Instance) -> None:
    # λ(k, l) at sf-micro's two locations without a ground link (L31, L32): the kernel's node
    # LPs there take the offload terms (ω', t') per node, as the reference's LP does.
    rng = np.random.default_rng(8)
    nog = [loc for loc in range(sf_micro.n_locations)
           if sf_micro.ground_rate[loc] <= 0 and not sf_micro.is_depot[loc]]
    assert len(nog) == 2
    grounded = [loc for loc in range(sf_micro.n_locations)
                if sf_micro.ground_rate[loc] > 0 and not sf_micro.is_depot[loc]][:2]
    assert grounded
    seen = 0
    for _ in range(4):
        d = _random_duals(sf_micro, rng)
        off = np.zeros((sf_micro.n_epochs, sf_micro.n_locations))
        off[:, nog] = rng.random((sf_micro.n_epochs, len(nog))) * 0.5
        off[:, grounded] = 0.4        # ignored where there is a ground link (no row there)
        d = Duals(d.service, d.window, d.delivery, d.flow, d.fleet,
                  rng.random(sf_micro.n_epochs) * 0.3, offload=off)
        res = _assert_same(sf_micro, d)
        _check_columns(sf_micro, d, res)
        seen += sum(1 for c in res.columns if any(loc in nog for loc in c.sortie.path))
    assert seen > 0


def test_sf_micro_zero_duals_ties(sf_micro: instances.Instance) -> None:
    # Every sortie has reduced cost 0: which one is returned is decided by the tie-break on
    # served work alone, over every start and equipment set.
    res = _assert_same(sf_micro, Duals.zeros(sf_micro), min_reduced_cost=-np.inf)
    assert res.columns and all(rc == 0 for rc in res.reduced_costs)


def test_sf_small_matches_reference(sf_small: instances.Instance) -> None:
    # The master's duals after three rounds (phase two, a few packs with α > 0), and random ones.
    duals = _master_duals(sf_small, 6, 4)[-1]
    _check_columns(sf_small, duals, _assert_same(sf_small, duals))
    _check_heuristic(sf_small, duals, 8)
    # (Seeded for 3 packs with α > 0: the reference's time grows quickly with their number.)
    _assert_same(sf_small, _random_duals(sf_small, np.random.default_rng(2), density=0.3))


# -------------------------------------------------------------------------------- tiny
@pytest.mark.parametrize("name", [*sorted(TINY), "brute", "dominance"])
def test_tiny_matches_reference(name: str) -> None:
    doc = {"brute": _brute_doc, "dominance": _dominance_doc}.get(name, lambda: instance_doc(name))()
    inst = instances.parse(doc)
    rng = np.random.default_rng(3)
    for _ in range(5):
        duals = _random_duals(inst, rng)
        _assert_same(inst, duals)
        _check_heuristic(inst, duals, 1)
    _assert_same(inst, Duals.zeros(inst), min_reduced_cost=-np.inf)


def test_dominance_flag_is_honoured(monkeypatch: pytest.MonkeyPatch) -> None:
    # The E1 test of test_pricing: without E1 in the rule the optimum 5 is lost, here too.
    inst = instances.parse(_dominance_doc())
    duals = Duals.zeros(inst)
    duals.delivery[0] = 5.0
    assert price_fast(inst, duals, equipment_sets=[()]).best_by_interval[(0, 4)] == \
        pytest.approx(5.0)
    monkeypatch.setattr(labeling, "DOMINANCE_USES_E1", False)
    weak = _assert_same(inst, duals, equipment_sets=[()])
    assert weak.best_by_interval[(0, 4)] == pytest.approx(0.0)


def test_options_match_reference() -> None:
    inst = instances.parse(_brute_doc())
    rng = np.random.default_rng(8)
    duals = _random_duals(inst, rng, n_classes=2)
    # Sets in any order and repeated; a second class's flow duals; everything; no labels at all.
    for kw in ({"equipment_sets": [("camera",), ("camera", "radio"), ("radio", "camera")]},
               {"uav_class": 1}, {"min_reduced_cost": -np.inf}, {"max_labels": 0}):
        _assert_same(inst, duals, **kw)
    assert {c.uav_class for c in price_fast(inst, duals, uav_class=1).columns} == {1}


# --------------------------------------------------------------------------- internals
def test_growing_buffers_gives_the_same_result(monkeypatch: pytest.MonkeyPatch,
                                               sf_micro: instances.Instance,
                                               micro_duals: list[Duals]) -> None:
    # Start with room for two labels per run, one per bucket and one load: every buffer fills
    # up, is grown and the equipment set is priced again from scratch.
    monkeypatch.setattr(fast, "INITIAL_CAPACITY", (2, 1, 1))
    phase_one = micro_duals[0]
    assert (phase_one.delivery > 0).any()  # packs, so the back cache sees several loads
    _assert_same(sf_micro, phase_one)
    _assert_same(sf_micro, phase_one, max_labels=2)


@pytest.mark.parametrize("capacity", [None, (2, 1, 1)])
def test_threads_do_not_change_the_result(monkeypatch: pytest.MonkeyPatch,
                                          sf_micro: instances.Instance,
                                          micro_duals: list[Duals],
                                          capacity: tuple[int, int, int] | None) -> None:
    # The equipment sets run on two threads with their own accumulators, merged in set order:
    # the same columns in the same order, the same dictionaries in the same insertion order
    # (the reference's, which fixes the order of ties), as one thread. With tiny buffers the
    # sets grow the shared room while the other runs.
    if capacity is not None:
        monkeypatch.setattr(fast, "INITIAL_CAPACITY", capacity)
    for duals in (micro_duals[0], micro_duals[-1]):
        for labels in (None, 2):
            kw: dict[str, Any] = {"max_labels": labels}
            one = price_fast(sf_micro, duals, threads=1, **kw)
            two = price_fast(sf_micro, duals, threads=2, **kw)
            assert two.columns == one.columns
            assert list(two.best_by_interval.items()) == list(one.best_by_interval.items())
            assert list(two.best_by_arc.items()) == list(one.best_by_arc.items())
            assert two.n_labels == one.n_labels
            assert two.reduced_costs == one.reduced_costs
            ref = price(sf_micro, duals, **kw)
            assert list(ref.best_by_interval) == list(one.best_by_interval)
            assert list(ref.best_by_arc) == list(one.best_by_arc)


def test_later_calls_start_with_the_grown_room(monkeypatch: pytest.MonkeyPatch,
                                               micro_duals: list[Duals]) -> None:
    # the first call on an instance grows its buffers from (2, 1, 1) by running sets again; the
    # next call starts with that room: one kernel run per set, and the same result
    inst = instances.load("sf-micro")            # (its own instance: the room is per instance)
    monkeypatch.setattr(fast, "INITIAL_CAPACITY", (2, 1, 1))
    real, runs = fast._price_q, []

    def counting(*a: Any) -> Any:
        status = real(*a)
        runs.append(int(status))
        return status

    monkeypatch.setattr(fast, "_price_q", counting)
    first = price_fast(inst, micro_duals[0], threads=1)
    assert min(runs) < 0 and len(runs) > 4           # grown (four equipment sets)
    runs.clear()
    again = price_fast(inst, micro_duals[0], threads=1)
    assert len(runs) == 4 and min(runs) >= 0
    assert again.columns == first.columns and again.n_labels == first.n_labels


@pytest.mark.parametrize("threshold", [0.0, 1e9])
def test_default_threads_follow_the_work_of_the_last_call(
        monkeypatch: pytest.MonkeyPatch, micro_duals: list[Duals], threshold: float) -> None:
    # threads=None: the first call on an instance runs on one thread (nothing measured yet);
    # later ones on one per core when the last call's kernel time reached the threshold
    inst = instances.load("sf-micro")
    monkeypatch.setattr(fast, "THREADS_MIN_WORK_S", threshold)
    pools: list[int] = []
    real = fast._executor

    def recording(n: int) -> Any:
        pools.append(n)
        return real(n)

    monkeypatch.setattr(fast, "_executor", recording)
    monkeypatch.setattr(fast.os, "cpu_count", lambda: 2)
    first = price_fast(inst, micro_duals[0])
    assert pools == []
    again = price_fast(inst, micro_duals[0])
    assert pools == ([2] if threshold == 0.0 else [])
    assert again.columns == first.columns


def _price_in_child(inst: instances.Instance, duals: Duals, out: Any) -> None:
    out.put(len(price_fast(inst, duals, threads=2).columns))


@pytest.mark.skipif(not hasattr(os, "register_at_fork"), reason="no fork here")
def test_a_forked_child_prices_on_threads_of_its_own(sf_micro: instances.Instance,
                                                     micro_duals: list[Duals]) -> None:
    # the parent's pool of pricing threads does not exist in a forked child (a process pool
    # of the experiment runner): without new pools there, its first threaded call hung
    import multiprocessing

    want = len(price_fast(sf_micro, micro_duals[-1], threads=2).columns)
    ctx = multiprocessing.get_context("fork")
    out = ctx.Queue()
    child = ctx.Process(target=_price_in_child, args=(sf_micro, micro_duals[-1], out))
    child.start()
    child.join(60)
    alive = child.is_alive()
    if alive:
        child.kill()
    assert not alive and child.exitcode == 0
    assert out.get(timeout=5) == want > 0


def test_threads_must_be_positive(sf_micro: instances.Instance,
                                  micro_duals: list[Duals]) -> None:
    with pytest.raises(ValueError, match="threads must be >= 1"):
        price_fast(sf_micro, micro_duals[0], threads=0)


def test_many_packs_fall_back_to_reference(monkeypatch: pytest.MonkeyPatch) -> None:
    inst = instances.parse(_brute_doc())
    duals = _random_duals(inst, np.random.default_rng(2))
    duals.delivery[:] = 1.0
    calls = []

    def spy(*args: Any, **kw: Any) -> labeling.PricingResult:
        calls.append(1)
        return price(*args, **kw)

    monkeypatch.setattr(fast, "price", spy)
    monkeypatch.setattr(fast, "MAX_PACKS", 1)
    _assert_same(inst, duals)
    assert calls == [1]


def test_warm_up_compiles_the_kernels_once(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(fast, "_warm", False)
    secs = fast.warm_up()
    assert secs > 0.0
    # compiled (or loaded from the cache) for the types a solve passes, and not again
    assert fast._price_q.signatures
    assert fast.warm_up() == 0.0


def test_solve_warms_up_before_its_clock(monkeypatch: pytest.MonkeyPatch) -> None:
    import importlib

    import decomp

    calls: list[int] = []

    def fake_warm_up() -> float:
        calls.append(1)
        return 12.5

    # (``decomp.solve`` is the function; the module holds _warm_up)
    monkeypatch.setattr(importlib.import_module("decomp.solve"), "_warm_up", fake_warm_up)
    tiny = instances.parse(instance_doc("tiny-hover"))
    res = decomp.solve(tiny, 1, time_limit=5)
    assert calls == [1] and res.timings["compile"] == 12.5
    assert res.timings["total"] < 5.5            # the 12.5 s are not on the clock
    res = decomp.solve(tiny, 1, time_limit=5, pricer=price)
    assert calls == [1] and res.timings["compile"] == 0.0   # the reference needs no compiling
