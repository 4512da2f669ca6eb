"""Export the compact MILP to model files and its per-UAV block structure to GCG's ``.dec``.

:func:`write_model` builds the compact model of :mod:`formulations.compact` and writes the
*original* problem (no presolve) to an ``.lp``, ``.mps`` or ``.cip`` file with readable names;
:func:`write_dec` writes the decomposition of that model into one block per UAV for GCG.

Export names
    The model's names (``lam[0,3,2]``, ``c06_energy[1,4]``, ``c11_flow[0,3,2]``) are
    not valid in every format: SCIP's LP reader takes ``[`` and ``]`` as quadratic brackets and
    MPS is whitespace separated. Every file written here therefore uses :func:`export_name`:
    ``[``/``]`` become ``(``/``)`` and blanks are dropped (``lam(0,3,2)``,
    ``c06_energy(1,4)``), the same in all formats, so that one ``.dec`` fits every model file.

Blocks
    A variable belongs to the UAVs in its index (``lam[d,...]``, ``om[d,...]``, ... to ``d``;
    a transfer ``tau[d,d2,...]`` to both ``d`` and ``d2``); ``y`` and ``theta`` belong to none.
    A constraint goes to block ``d`` when every variable it touches belongs to UAV ``d`` alone,
    otherwise to the master: the needs rows ``c10``, the window rows ``obj_theta``, the delivery
    rows ``c07_delivery`` (with two or more UAVs), the data flow and relay rows with transfers
    between UAVs and the symmetry rows ``sym_order`` that compare two UAVs.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from instances import InputError, Instance

from .compact import CompactModel, build_compact
from .plan import UavClass

#: Model file formats :func:`write_model` writes, by file suffix.
FORMATS = (".lp", ".mps", ".cip")

#: Per-UAV variables the :class:`CompactModel` keeps no dictionary for; their first index is
#: the UAV (``started[d,k]`` of the symmetry breaking).
_UNMAPPED_PER_UAV = re.compile(r"^(started)\[(\d+),")


def export_name(name: str) -> str:
    """The name a variable or constraint gets in exported files.

    Parameters
    ----------
    name
        The name in the pyscipopt model, e.g. ``c06_energy[0,3]``.

    Returns
    -------
    str
        ``[`` and ``]`` replaced by ``(`` and ``)``, blanks removed: ``c06_energy(0,3)``.
    """
    return name.replace("[", "(").replace("]", ")").replace(" ", "")


@dataclass(frozen=True)
class DecSummary:
    """What :func:`write_dec` wrote.

    Attributes
    ----------
    path
        The ``.dec`` file.
    n_blocks
        Number of blocks (one per UAV).
    block_sizes
        Constraints per block, block ``i`` (``BLOCK i+1`` in the file) being UAV ``i``.
    n_master
        Constraints in the master (``MASTERCONSS``).
    master_families
        Master constraints by family (the name up to the first bracket), e.g.
        ``{"c10_needs": 81, ...}``.
    """

    path: Path
    n_blocks: int
    block_sizes: tuple[int, ...]
    n_master: int
    master_families: dict[str, int] = field(default_factory=dict)

    @property
    def n_conss(self) -> int:
        """All constraints, blocks and master together."""
        return sum(self.block_sizes) + self.n_master


def _check_suffix(path: Path) -> str:
    suffix = path.suffix
    if suffix not in FORMATS:
        raise InputError("output", f"cannot write a model to {str(path)!r}: the suffix must be "
                                   f"one of {', '.join(FORMATS)} (got {suffix or 'none'!r})")
    if not path.parent.is_dir():
        raise InputError("output", f"cannot write {str(path)!r}: no directory "
                                   f"{str(path.parent)!r}")
    return suffix


def _renamed_copy(model: Any) -> Any:
    """A copy of the original problem of ``model`` with :func:`export_name` names.

    pyscipopt cannot rename variables or constraints, so the (linear) model is rebuilt.
    """
    from pyscipopt import Model, quicksum
    from pyscipopt.scip import ExprCons

    out = Model(model.getProbName())
    out.hideOutput()
    new: dict[str, Any] = {}
    vtypes = {"BINARY": "B", "INTEGER": "I", "IMPLINT": "I", "CONTINUOUS": "C"}
    for v in model.getVars(transformed=False):
        name = export_name(v.name)
        if name in new:
            raise ValueError(f"two variables are both exported as {name!r}")
        lb, ub = float(v.getLbOriginal()), float(v.getUbOriginal())
        vt = vtypes.get(str(v.vtype()), "C")
        new[v.name] = out.addVar(
            name=name, vtype=vt, lb=None if model.isInfinity(-lb) else lb,
            ub=None if model.isInfinity(ub) else ub, obj=float(v.getObj()))
    seen: set[str] = set()
    for c in model.getConss(transformed=False):
        if c.getConshdlrName() != "linear":
            raise ValueError(f"constraint {c.name!r} is not linear "
                             f"({c.getConshdlrName()}); cannot export it")
        name = export_name(c.name)
        if name in seen:
            raise ValueError(f"two constraints are both exported as {name!r}")
        seen.add(name)
        lhs, rhs = float(model.getLhs(c)), float(model.getRhs(c))
        expr = quicksum(coef * new[vn] for vn, coef in model.getValsLinear(c).items())
        out.addCons(ExprCons(expr, lhs=None if model.isInfinity(-lhs) else lhs,
                             rhs=None if model.isInfinity(rhs) else rhs), name=name)
    offset = float(model.getObjoffset(original=True))
    if offset != 0.0:
        out.addObjoffset(offset)
    sense = model.getObjectiveSense()
    if sense == "maximize":
        out.setMaximize()
    else:
        out.setMinimize()
    return out


def write_model(inst: Instance, n_uavs: int, path: str | Path, *, policy: str = "flexible",
                classes: Sequence[tuple[UavClass, int]] | None = None,
                symmetry: bool | str = True, energy: str = "bigm") -> CompactModel:
    """Build the compact model and write its original problem to ``path``.

    Parameters
    ----------
    inst, n_uavs
        The instance and the fleet size.
    path
        The model file; its suffix chooses the format: ``.lp``, ``.mps`` or ``.cip``.
    policy, classes, symmetry, energy
        As for :func:`formulations.compact.build_compact`.

    Returns
    -------
    CompactModel
        The built model (its own names are unchanged; the file has :func:`export_name` names).

    Raises
    ------
    instances.InputError
        With field ``output`` for an unknown suffix, a missing directory or a failed write.
    """
    path = Path(path)
    _check_suffix(path)
    cm = build_compact(inst, n_uavs, policy=policy, classes=classes, symmetry=symmetry,
                       energy=energy)
    out = _renamed_copy(cm.model)
    try:
        out.writeProblem(str(path), trans=False, genericnames=False, verbose=False)
    except Exception as exc:  # SCIP reports write errors as a plain Exception
        raise InputError("output", f"cannot write {str(path)!r}: {exc}") from exc
    if not path.is_file():
        raise InputError("output", f"SCIP wrote no file {str(path)!r}")
    return cm


def variable_uavs(cm: CompactModel) -> dict[str, frozenset[int]]:
    """The UAVs each variable of ``cm`` belongs to, by model name (not export name).

    Parameters
    ----------
    cm
        A built compact model.

    Returns
    -------
    dict[str, frozenset[int]]
        ``{d}`` for the per-UAV variables, ``{d, d2}`` for a transfer ``tau[d,d2,...]`` and the
        empty set for ``y`` and ``theta`` (and any variable of unknown owner).
    """
    owners: dict[str, frozenset[int]] = {}
    per_uav: list[dict[Any, Any]] = [cm.lam, cm.x, cm.ld, cm.om, cm.beta, cm.bb, cm.mu, cm.rho,
                                     cm.tauO, cm.srv]
    for table in per_uav:
        for key, v in table.items():
            owners[v.name] = frozenset((int(key[0]),))
    for key, v in cm.tau.items():
        owners[v.name] = frozenset((int(key[0]), int(key[1])))
    for v in cm.model.getVars(transformed=False):
        if v.name in owners:
            continue
        m = _UNMAPPED_PER_UAV.match(v.name)
        owners[v.name] = frozenset((int(m.group(2)),)) if m else frozenset()
    return owners


def decompose(cm: CompactModel) -> tuple[list[list[str]], list[str]]:
    """Split the constraints of ``cm`` into one block per UAV and the master.

    Parameters
    ----------
    cm
        A built compact model.

    Returns
    -------
    blocks, master
        ``blocks[d]`` lists the model names of the constraints that touch UAV ``d``'s variables
        only; ``master`` the rest (in model order).
    """
    m = cm.model
    owners = variable_uavs(cm)
    blocks: list[list[str]] = [[] for _ in range(cm.N)]
    master: list[str] = []
    for c in m.getConss(transformed=False):
        uavs: set[int] = set()
        global_var = False
        for vn in m.getValsLinear(c):
            own = owners.get(vn, frozenset())
            if not own:
                global_var = True
                break
            uavs |= own
        if not global_var and len(uavs) == 1:
            blocks[next(iter(uavs))].append(c.name)
        else:
            master.append(c.name)
    return blocks, master


def _family(name: str) -> str:
    return name.split("[", 1)[0]


def write_dec(cm: CompactModel, path: str | Path) -> DecSummary:
    """Write GCG's ``.dec`` file for ``cm``: one block per UAV, the linking rows in the master.

    The constraint names are the :func:`export_name` names of the model files written by
    :func:`write_model` (of the same instance, fleet size and options); the decomposition is
    for the original problem (``PRESOLVED 0``) and blocks are numbered from 1 (``BLOCK 1`` is
    UAV 0).

    Parameters
    ----------
    cm
        A built compact model.
    path
        The ``.dec`` file to write.

    Returns
    -------
    DecSummary
        Block and master sizes.

    Raises
    ------
    instances.InputError
        With field ``output`` when the file cannot be written.
    """
    path = Path(path)
    blocks, master = decompose(cm)
    fams = Counter(_family(n) for n in master)
    lines = [f"\\ decomposition of {cm.model.getProbName()}: one block per UAV",
             f"\\ blocks {' '.join(str(len(b)) for b in blocks)}, master {len(master)}",
             "PRESOLVED", "0", "NBLOCKS", str(cm.N)]
    for i, b in enumerate(blocks):
        lines.append(f"BLOCK {i + 1}")
        lines += [export_name(n) for n in b]
    lines.append("MASTERCONSS")
    lines += [export_name(n) for n in master]
    try:
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    except OSError as exc:
        raise InputError("output", f"cannot write {str(path)!r}: {exc.strerror or exc}") from exc
    return DecSummary(path, cm.N, tuple(len(b) for b in blocks), len(master),
                      dict(sorted(fams.items(), key=lambda kv: (-kv[1], kv[0]))))


__all__ = ["FORMATS", "DecSummary", "decompose", "export_name", "variable_uavs", "write_dec",
           "write_model"]
