"""Solve options shared by the SCIP models (the compact MILP, the integer master)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any


def configure(model: Any, *, verbose: bool = False, time_limit: float | None = None,
              gap: float | None = None, node_limit: int | None = None, threads: int = 1,
              params: Mapping[str, Any] | None = None) -> None:
    """Set log, limits, threads and extra parameters on a pyscipopt ``model``.

    ``numerics/feastol`` is always 1e-7, so that the plans SCIP returns pass the checker's
    relative tolerance of 1e-6.
    """
    if not verbose:
        model.hideOutput()
    model.setParam("numerics/feastol", 1e-7)
    if time_limit is not None:
        model.setParam("limits/time", float(time_limit))
    if gap is not None:
        model.setParam("limits/gap", float(gap))
    if node_limit is not None:
        model.setParam("limits/nodes", int(node_limit))
    if threads > 1:
        model.setParam("lp/threads", int(threads))
    for name, value in (params or {}).items():
        model.setParam(name, value)
