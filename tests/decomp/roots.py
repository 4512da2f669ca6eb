"""A converged root column generation, shared by the tests that start from one."""

from __future__ import annotations

from typing import Any

import instances
from decomp.generation import ColumnGeneration
from decomp.master import MasterLP
from decomp.pricing.labeling import ALL_EQUIPMENT_SETS


def converged_root(inst: instances.Instance, n: int, **kw: Any) -> ColumnGeneration:
    """The column generation of ``n`` UAVs (flexible policy, no smoothing) run to convergence;
    ``kw`` goes to :class:`~decomp.generation.ColumnGeneration`."""
    cg = ColumnGeneration(inst, MasterLP(inst, n), [list(ALL_EQUIPMENT_SETS)], beta=0.0, **kw)
    for _ in range(500):
        if cg.iterate().converged:
            return cg
    raise AssertionError("the root column generation did not converge in 500 iterations")
