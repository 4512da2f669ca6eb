"""Tests of ``formulations.export``: model files (.lp, .mps, .cip) and GCG's .dec."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest

import instances
from formulations.compact import build_compact, solve_compact
from formulations.export import decompose, export_name, write_dec, write_model
from instances import InputError, Instance
from tests.tiny import instance_doc


def _read(path: Path) -> Any:
    from pyscipopt import Model

    m = Model()
    m.hideOutput()
    m.readProblem(str(path))
    return m


def _read_dec(path: Path) -> tuple[int, dict[int, list[str]], list[str]]:
    """(NBLOCKS, {block number: constraint names}, master constraint names)."""
    tokens = [t for line in path.read_text().splitlines()
              for t in line.split("\\", 1)[0].split()]
    nblocks = 0
    blocks: dict[int, list[str]] = {}
    master: list[str] = []
    cur: list[str] | None = None
    it = iter(tokens)
    for tok in it:
        if tok == "PRESOLVED":
            assert next(it) == "0"
        elif tok == "NBLOCKS":
            nblocks = int(next(it))
        elif tok == "BLOCK":
            cur = blocks.setdefault(int(next(it)), [])
        elif tok == "MASTERCONSS":
            cur = master
        else:
            assert cur is not None, f"constraint {tok} before any section"
            cur.append(tok)
    return nblocks, blocks, master


_VAR = re.compile(r"^(\w+)\((\d+),(\d+)")


def _uavs_of(var_name: str) -> set[int]:
    """The UAVs of an exported variable name, parsed from the name alone."""
    m = _VAR.match(var_name)
    if m is None or m.group(1) == "y":  # theta, y(k,mission,z)
        return set()
    if m.group(1) == "tau":
        return {int(m.group(2)), int(m.group(3))}
    return {int(m.group(2))}


@pytest.mark.parametrize("suffix", [".lp", ".mps", ".cip"])
def test_write_and_read_back_sf_micro(sf_micro: Instance, tmp_path: Path, suffix: str) -> None:
    path = tmp_path / f"micro{suffix}"
    cm = write_model(sf_micro, 2, path)
    text = path.read_text()
    assert "c06_energy(" in text and "lam(0," in text and "sym_order(" in text
    m = _read(path)
    assert m.getNConss() == cm.n_rows == cm.model.getNConss()
    assert m.getNVars() == cm.n_cols == cm.model.getNVars()
    assert m.getObjectiveSense() == "maximize"
    # the rows are the model's, coefficient by coefficient
    orig = {export_name(c.name): c for c in cm.model.getConss(transformed=False)}
    for c in m.getConss(transformed=False):
        o = orig[c.name]
        want = {export_name(v): a for v, a in cm.model.getValsLinear(o).items()}
        got = m.getValsLinear(c)
        assert set(got) == set(want), c.name
        assert all(got[v] == pytest.approx(want[v], rel=1e-12) for v in want), c.name
        assert m.getRhs(c) == pytest.approx(cm.model.getRhs(o))
        assert m.getLhs(c) == pytest.approx(cm.model.getLhs(o))


@pytest.mark.parametrize("suffix", [".lp", ".mps"])
def test_reread_optimum_tiny_hover(tmp_path: Path, suffix: str) -> None:
    inst = instances.parse(instance_doc("tiny-hover"))
    path = tmp_path / f"hover{suffix}"
    cm = write_model(inst, 1, path)
    m = _read(path)
    m.optimize()
    assert m.getStatus() == "optimal"
    res = solve_compact(inst, 1)
    assert res.status == "optimal" and res.objective is not None
    # the model maximises J * scale
    assert m.getObjVal() / cm.scale == pytest.approx(res.objective, abs=1e-6)
    assert res.objective == pytest.approx(0.5005, abs=1e-6)


def test_dec_sf_micro(sf_micro: Instance, tmp_path: Path) -> None:
    model_path, dec_path = tmp_path / "micro.lp", tmp_path / "micro.dec"
    cm = write_model(sf_micro, 2, model_path)
    summary = write_dec(cm, dec_path)
    nblocks, blocks, master = _read_dec(dec_path)
    assert nblocks == summary.n_blocks == 2
    assert sorted(blocks) == [1, 2]
    assert tuple(len(blocks[i + 1]) for i in range(2)) == summary.block_sizes
    assert len(master) == summary.n_master
    assert all(n > 0 for n in summary.block_sizes)
    # every constraint of the model file exactly once
    m = _read(model_path)
    names = [c.name for c in m.getConss(transformed=False)]
    listed = [n for b in blocks.values() for n in b] + master
    assert sorted(listed) == sorted(names)
    assert len(set(listed)) == len(listed)
    # a block's rows touch only its UAV's variables (read from the file's variable names)
    cons = {c.name: c for c in m.getConss(transformed=False)}
    for i, block in blocks.items():
        for n in block:
            for v in m.getValsLinear(cons[n]):
                assert _uavs_of(v) == {i - 1}, (n, v)
    # a master row links UAVs or touches a fleet-wide variable (y, theta)
    for n in master:
        owners = [_uavs_of(v) for v in m.getValsLinear(cons[n])]
        assert any(not o for o in owners) or len(set().union(*owners)) > 1, n
    fams = {re.sub(r"\(.*", "", n) for n in master}
    assert {"c10_needs", "obj_theta", "sym_order", "c07_delivery"} <= fams
    assert not any(n.startswith(("c01_", "c06_", "sym_started")) for n in master)


def test_dec_one_uav_no_symmetry() -> None:
    inst = instances.parse(instance_doc("tiny-hover"))
    cm = build_compact(inst, 1, symmetry=False)
    blocks, master = decompose(cm)
    assert len(blocks) == 1
    # with one UAV only the rows with y or theta are in the master
    assert {n.split("[")[0] for n in master} <= {"c10_needs", "obj_theta"}
    assert len(blocks[0]) + len(master) == cm.n_rows


@pytest.mark.parametrize("name", ["model.txt", "model", "model.LP", "model.json"])
def test_bad_suffix(sf_micro: Instance, tmp_path: Path, name: str) -> None:
    with pytest.raises(InputError) as err:
        write_model(sf_micro, 2, tmp_path / name)
    assert err.value.field == "output"
    assert ".lp" in err.value.reason and ".mps" in err.value.reason
    assert not (tmp_path / name).exists()


def test_missing_directory(sf_micro: Instance, tmp_path: Path) -> None:
    with pytest.raises(InputError) as err:
        write_model(sf_micro, 2, tmp_path / "no" / "such" / "model.lp")
    assert err.value.field == "output"
