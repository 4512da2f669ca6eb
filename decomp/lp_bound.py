"""The column generation loop for the master LP: its value and a valid upper bound on J.

``Instance`` → master LP (phase one until every delivery is covered) → duals → exact pricing →
new sorties → master … until no sortie has a positive reduced cost. After every exact pricing
round the Lagrangian bound ``z_RMP + |D|·F(0)`` (:mod:`decomp.bounds`) is an upper bound on J;
at convergence it equals the master LP's value. :func:`decomp.solve` goes on from here to a plan.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

from instances import Instance

from .generation import ColumnGeneration, Iteration, Pricer
from .master import MasterLP
from .pricing.labeling import ALL_EQUIPMENT_SETS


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
             max_iterations: int = 500, beta: float = 0.0,
             heuristic_labels: int | None = None, pricer: Pricer | None = None,
             policy: str = "flexible",
             progress: Callable[[Iteration], None] | None = None,
             max_active: int | None = 3000) -> LPBound:
    """Column generation on the master LP of ``inst`` with ``n_uavs`` UAVs.

    Parameters
    ----------
    policy
        ``flexible`` (any equipment per sortie) or ``full`` (radio and camera on every sortie,
        the heuristic's policy); the bound is valid for that policy.
    progress
        Called with every iteration's statistics (e.g. for progress lines).
    time_limit
        Seconds; the loop stops before a new iteration once it is exceeded.
    max_iterations
        At most this many master solves.
    beta, heuristic_labels, pricer, max_active
        Stabilisation, heuristic pricing, the pricing function and the columns kept in the LP
        (:class:`~decomp.generation.ColumnGeneration`); by default plain exact pricing.
    """
    if policy not in ("flexible", "full"):
        raise ValueError(f"lp_bound takes the flexible or full policy, not {policy!r}")
    t0 = time.perf_counter()
    master = MasterLP(inst, n_uavs)
    sets = [("radio", "camera")] if policy == "full" else list(ALL_EQUIPMENT_SETS)
    cg = ColumnGeneration(inst, master, [sets], beta=beta,
                          heuristic_labels=heuristic_labels, pricer=pricer,
                          max_active=max_active)
    cg.on_iteration = progress
    status = "iteration_limit"
    lp_value = None
    for _ in range(max_iterations):
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            status = "time_limit"
            break
        oc = cg.iterate()
        if oc.infeasible:
            return LPBound("infeasible", None, None, cg.stats, list(oc.solution.uncovered),
                           master)
        if oc.solution.status == "optimal":
            lp_value = oc.solution.objective
        if oc.converged:
            status = "converged"
            break
    return LPBound(status, lp_value, cg.upper_bound, cg.stats, [], master)
