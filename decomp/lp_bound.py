"""The column generation loop for the master LP: its value and a valid upper bound on J.

``Instance`` → master LP (phase one until every delivery is covered) → duals → exact pricing →
new sorties → master … until no sortie has a positive reduced cost. After every exact pricing
round the Lagrangian bound ``z_RMP + |D|·F(0)`` (:mod:`decomp.bounds`) is an upper bound on J;
at convergence it equals the master LP's value. The integer master and the relay repair (which
turn the pool into a plan) are the next step of the issue and not here yet.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

from instances import Instance

from .bounds import lagrangian_upper_bound
from .master import MasterLP
from .pricing.labeling import price

log = logging.getLogger("uavdecomp")


@dataclass(frozen=True)
class Iteration:
    """Statistics of one column generation iteration."""

    iteration: int
    phase: int
    columns: int
    new_columns: int
    lp_value: float | None
    upper_bound: float | None
    time_s: float


@dataclass
class LPBound:
    """The outcome of :func:`lp_bound`.

    Attributes
    ----------
    status
        ``converged`` (no improving sortie: ``upper_bound == lp_value`` is the LP bound),
        ``infeasible`` (some delivery no sortie can serve), ``time_limit`` or
        ``iteration_limit`` (``upper_bound`` is then the least valid bound seen, or None).
    lp_value
        The restricted master's value at the end (phase two), else None.
    upper_bound
        The least valid upper bound on J seen (capped at ``1 + ε_tb``), or None.
    iterations
        Per-iteration statistics.
    uncovered
        Deliveries no sortie covers (status ``infeasible``).
    """

    status: str
    lp_value: float | None
    upper_bound: float | None
    iterations: list[Iteration] = field(default_factory=list)
    uncovered: list[int] = field(default_factory=list)
    master: MasterLP | None = None


def lp_bound(inst: Instance, n_uavs: int, *, time_limit: float | None = None,
             max_iterations: int = 500, tol: float = 1e-9) -> LPBound:
    """Column generation on the master LP of ``inst`` with ``n_uavs`` UAVs (flexible policy).

    Parameters
    ----------
    time_limit
        Seconds; the loop stops before a new iteration once it is exceeded.
    max_iterations
        At most this many master solves.
    tol
        A sortie improves when its reduced cost exceeds ``tol``.
    """
    t0 = time.perf_counter()
    master = MasterLP(inst, n_uavs)
    cap = 1.0 + inst.tie_break
    best_ub: float | None = None
    stats: list[Iteration] = []
    status = "iteration_limit"
    sol = None
    for it in range(max_iterations):
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            status = "time_limit"
            break
        sol = master.solve()
        phase = 1 if sol.status == "infeasible_deliveries" else 2
        duals = sol.duals()
        res = price(inst, duals)
        improving = [c for c in res.columns if c.reduced_cost(inst, duals) > tol]
        ub = None
        if phase == 2:
            ub = lagrangian_upper_bound(sol.objective, res.best_by_interval, n_uavs,
                                        inst.n_epochs, cap)
            best_ub = ub if best_ub is None else min(best_ub, ub)
        added = master.add_columns(improving) if improving else []
        stats.append(Iteration(it, phase, master.n_columns, len(improving),
                               sol.objective if phase == 2 else None, ub,
                               time.perf_counter() - t0))
        log.info("cg %3d  phase %d  columns %5d  new %4d  lp %s  ub %s  %.1f s", it, phase,
                 master.n_columns, len(added),
                 "-" if phase == 1 else f"{sol.objective:.6f}",
                 "-" if ub is None else f"{ub:.6f}", time.perf_counter() - t0)
        if not improving:
            if phase == 1:
                return LPBound("infeasible", None, None, stats, list(sol.uncovered), master)
            status = "converged"
            break
    lp_value = sol.objective if sol is not None and sol.status != "infeasible_deliveries" \
        else None
    if status == "converged" and lp_value is not None:
        best_ub = min(best_ub, lp_value) if best_ub is not None else lp_value
    return LPBound(status, lp_value, best_ub, stats, [], master)
