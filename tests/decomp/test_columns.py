"""Columns: their Ω and offload entries are computed once per instance and never pickled."""

from __future__ import annotations

import dataclasses
import pickle

import pytest

import instances
from decomp.columns import Column, offload_entries, omega_entries
from decomp.lns import plan_columns
from formulations.heuristic import heuristic
from instances import Instance


def fresh(c: Column) -> Column:
    return Column(c.sortie, c.covers, c.capacity, c.energy, c.uav_class)


@pytest.fixture(scope="module")
def columns() -> tuple[Instance, list[Column]]:
    inst = instances.load("sf-small")          # it has locations without a ground link
    plan = heuristic(inst, 3).plan
    assert plan is not None
    return inst, plan_columns(inst, plan)


def test_entries_are_kept_and_equal_a_fresh_computation(
        columns: tuple[Instance, list[Column]]) -> None:
    inst, cols = columns
    assert any(offload_entries(inst, c) for c in cols)
    for c in cols:
        om, of = omega_entries(inst, c), offload_entries(inst, c)
        assert omega_entries(inst, c) is om and offload_entries(inst, c) is of
        assert om == omega_entries(inst, fresh(c)) and of == offload_entries(inst, fresh(c))
        assert c.key() is c.key() and c.key() == fresh(c).key()


def test_another_instance_gets_its_own_entries(columns: tuple[Instance, list[Column]]) -> None:
    inst, cols = columns
    twice = dataclasses.replace(inst, ground_rate=2.0 * inst.ground_rate)
    c = next(c for c in cols if "radio" in c.sortie.equipment and omega_entries(inst, c))
    mine = omega_entries(inst, c)
    theirs = omega_entries(twice, c)
    assert theirs == omega_entries(twice, fresh(c)) and theirs != mine
    assert omega_entries(inst, c) == mine        # and back: recomputed for the first one


def test_a_pickled_column_carries_its_fields_alone(
        columns: tuple[Instance, list[Column]]) -> None:
    inst, cols = columns
    c = cols[0]
    omega_entries(inst, c), offload_entries(inst, c), c.key()
    back = pickle.loads(pickle.dumps(c))
    assert back == c and not [k for k in vars(back) if k.startswith("_")]
    assert omega_entries(inst, back) == omega_entries(inst, c)
