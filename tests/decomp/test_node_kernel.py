"""The compiled node values against the reference node LP, bit for bit.

:func:`decomp.pricing.node_value.solve_node` is checked against an LP solver and by hand in
``test_pricing.py``; :func:`decomp.pricing.node_kernel.node_values` has to give exactly its numbers
(``==``, not approx), because the compiled pricing must return the reference's columns.
"""

from __future__ import annotations

import numpy as np
import pytest

import instances
from decomp.pricing.node_kernel import node_values
from decomp.pricing.node_value import solve_node, t_hat
from tests.tiny import TINY, instance_doc

SETS = [(), ("radio",), ("camera",), ("radio", "camera")]


def _compare(inst: instances.Instance, gamma: np.ndarray, omega: np.ndarray | None,
             bonus: np.ndarray | None) -> int:
    """Every airborne node under every equipment set; returns how many had a binding radio."""
    air = [loc for loc in range(inst.n_locations) if not inst.is_depot[loc]]
    nodes = [(k, loc) for k in range(inst.n_epochs) for loc in air]
    nk = np.array([k for k, _ in nodes], np.int64)
    nl = np.array([loc for _, loc in nodes], np.int64)
    that = np.array([t_hat(inst, loc) for loc in range(inst.n_locations)])
    binding = 0
    for Q in SETS:
        value, work, mu = node_values(inst, nk, nl, Q, gamma, omega, bonus, that)
        for r, (k, loc) in enumerate(nodes):
            ref = solve_node(gamma[k], inst.demand[k], inst.quality[loc], inst.data_per_work,
                             that[loc], "radio" in Q, "camera" in Q,
                             omega=0.0 if omega is None else float(omega[k]),
                             t_omega=float(inst.ground_rate[loc]))
            b = 0.0 if bonus is None else float(bonus[k, loc])
            assert value[r] == (ref.value + b if b != 0.0 else ref.value), (Q, k, loc)
            assert work[r] == ref.work, (Q, k, loc)
            grid = np.zeros_like(mu[r])
            for (m, z), x in ref.mu.items():
                grid[m, z] = x
            assert np.array_equal(mu[r], grid), (Q, k, loc)
            radio_use = sum(x for (m, _z), x in ref.mu.items() if m == 0) + ref.rho
            binding += radio_use > 1.0 - 1e-9
    return binding


@pytest.mark.parametrize("name", ["sf-micro", "sf-small"])
def test_bundled_random_duals(name: str) -> None:
    inst = instances.load(name)
    rng = np.random.default_rng(5)
    T, L, Z = inst.n_epochs, inst.n_locations, inst.n_zones
    binding = 0
    for density in (0.2, 0.8):
        gamma = rng.random((T, 2, Z)) * (rng.random((T, 2, Z)) < density)
        binding += _compare(inst, gamma, None, None)
        binding += _compare(inst, gamma, 0.1 * rng.random(T), rng.normal(0, 0.1, (T, L)))
    # the breakpoint search (radio row binding) was exercised, not only the plain greedy
    assert binding > 0


def test_ties_are_broken_like_the_reference() -> None:
    # Equal duals make equal profits: the group ordering by radio weight decides.
    inst = instances.load("sf-micro")
    T, Z = inst.n_epochs, inst.n_zones
    for g in (0.0, 1.0, 3.0):
        _compare(inst, np.full((T, 2, Z), g), None, None)
        _compare(inst, np.full((T, 2, Z), g), np.full(T, 0.5), None)


@pytest.mark.parametrize("name", sorted(TINY))
def test_tiny(name: str) -> None:
    inst = instances.parse(instance_doc(name))
    rng = np.random.default_rng(7)
    T, L, Z = inst.n_epochs, inst.n_locations, inst.n_zones
    for _ in range(3):
        _compare(inst, rng.random((T, 2, Z)), rng.random(T), rng.normal(0, 1, (T, L)))


def test_per_node_omega_terms() -> None:
    # (ω', t') per node, as the offload rows give them (Duals.node_omega), instead of ω(k) and
    # t(l, Ω): the reference's LP with the same two numbers, bit for bit
    inst = instances.load("sf-micro")
    rng = np.random.default_rng(11)
    T, Z = inst.n_epochs, inst.n_zones
    air = [loc for loc in range(inst.n_locations) if not inst.is_depot[loc]]
    nodes = [(k, loc) for k in range(1, T - 1) for loc in air]
    nk = np.array([k for k, _ in nodes], np.int64)
    nl = np.array([loc for _, loc in nodes], np.int64)
    that = np.array([t_hat(inst, loc) for loc in range(inst.n_locations)])
    om = rng.random(len(nodes)) * 0.5
    tom = rng.random(len(nodes)) * (rng.random(len(nodes)) < 0.5)
    gamma = rng.random((T, 2, Z)) * (rng.random((T, 2, Z)) < 0.5)
    for Q in SETS:
        value, work, mu = node_values(inst, nk, nl, Q, gamma, np.full(T, 9.0), None, that,
                                      node_omega=(om, tom))
        for r, (k, loc) in enumerate(nodes):
            ref = solve_node(gamma[k], inst.demand[k], inst.quality[loc], inst.data_per_work,
                             that[loc], "radio" in Q, "camera" in Q, omega=float(om[r]),
                             t_omega=float(tom[r]))
            assert value[r] == ref.value and work[r] == ref.work, (Q, k, loc)
            grid = np.zeros_like(mu[r])
            for (m, z), x in ref.mu.items():
                grid[m, z] = x
            assert np.array_equal(mu[r], grid), (Q, k, loc)


def test_no_nodes() -> None:
    inst = instances.load("sf-micro")
    empty = np.zeros(0, np.int64)
    value, work, mu = node_values(inst, empty, empty, ("radio",),
                                  np.zeros((inst.n_epochs, 2, inst.n_zones)), None, None,
                                  np.ones(inst.n_locations))
    assert value.shape == work.shape == (0,) and mu.shape == (0, 2, inst.n_zones)
