"""Packing the heuristic's delivery tours onto as few UAVs as possible: a small time-space flow
MILP (SCIP) over depot epochs (``docs/heuristic.md``).

Nodes are ``(depot, epoch)``: a UAV there is grounded and may depart. Arcs: staying grounded
(``k → k + 1``), a *variant* of a tour (the tour as built, or re-rooted at another depot, departing
at any feasible epoch: ``(b, k0) → (b, land)``), and a transit between depots along the fastest
route. UAVs enter at epoch 0 at any depot; every tour is flown by exactly one variant. The
objective is the number of UAVs, then the number of re-rooted tours (the setting's own routes are
preferred). The packing does not depend on the fleet size, so the heuristic's plan for ``N + 1``
UAVs extends its plan for ``N``.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from instances import Instance

from .plan import Sortie
from .tour import Tour

#: SCIP node limit of the packing MILP: a deterministic work limit, so that the heuristic gives
#: the same plan on every machine (sf-large takes at most a few hundred nodes).
PACK_NODE_LIMIT = 2000
#: A safety net only (s): reaching it makes the packing depend on the machine's speed.
PACK_TIME_LIMIT = 60.0


class PackingError(Exception):
    """The delivery tours need more UAVs than the fleet has, or cannot be flown at all."""


@dataclass(frozen=True)
class Packing:
    """Per UAV its sorties in time order; ``proven`` when SCIP proved the packing optimal (fewest
    substitutes, then fewest UAVs); ``substituted`` tours fly their faster routes."""

    uavs: list[list[Sortie]]
    proven: bool
    substituted: int
    nodes: int = 0


def pack(inst: Instance, tours: Sequence[Tour],
         reroot: Callable[[Tour, int], Tour | None],
         transit: Callable[[int, int, int], Sortie | None], *,
         n_uavs: int | None = None,
         substitute: Callable[[Tour, int], Tour | None] | None = None,
         node_limit: int = PACK_NODE_LIMIT, time_limit: float = PACK_TIME_LIMIT,
         params: dict[str, Any] | None = None, verbose: bool = False) -> Packing:
    """The delivery tours on the fewest UAVs (module doc).

    Parameters
    ----------
    inst, tours
        The instance and the delivery tours.
    reroot
        ``reroot(tour, depot)``: the tour from another depot, or None.
    transit
        ``transit(a, b, depart)``: a sortie from depot ``a`` to depot ``b``, or None.
    n_uavs
        The fleet: at most this many UAVs (no limit by default).
    substitute
        ``substitute(tour, depot)``: the same stops from ``depot`` along faster routes (or
        None), used only where the fleet is too small for the tours as built (each substitute
        costs more than any number of UAVs).
    node_limit, time_limit
        SCIP's node limit (the work limit that keeps the packing the same on every machine)
        and a time limit (s) as a safety net.
    params
        Extra SCIP parameters, set last.

    Raises
    ------
    PackingError
        A tour with no feasible departure from any depot, or no packing within the limit.
    """
    from pyscipopt import Model, quicksum

    if not tours:
        return Packing([], True, 0)
    T = inst.n_epochs
    depots = [int(b) for b in inst.depots]
    m = Model("packing")
    m.hideOutput(not verbose)
    m.setParam("limits/time", float(time_limit))
    out_arcs: dict[tuple[int, int], list[Any]] = defaultdict(list)
    in_arcs: dict[tuple[int, int], list[Any]] = defaultdict(list)
    arcs: list[tuple[Any, tuple[int, int], Sortie | None]] = []  # (var, tail, sortie or stay)

    def arc(v: Any, tail: tuple[int, int], head: tuple[int, int], s: Sortie | None) -> None:
        out_arcs[tail].append(v)
        in_arcs[head].append(v)
        arcs.append((v, tail, s))

    starts = {b: m.addVar(f"u_{b}", vtype="I", lb=0) for b in depots}
    for b in depots:
        in_arcs[(b, 0)].append(starts[b])
        for k in range(T - 1):
            arc(m.addVar(f"stay_{b}_{k}", vtype="I", lb=0), (b, k), (b, k + 1), None)
    for a in depots:
        for b in depots:
            for k in range(T - 1):
                s = transit(a, b, k) if a != b else None
                if s is not None:
                    arc(m.addVar(f"hop_{a}_{b}_{k}", vtype="I", lb=0), (a, k),
                        (b, s.end_epoch), s)
    moved_cost = []
    subbed = []
    for j, t in enumerate(tours):
        xs = []
        options = [(b, t if b == t.depot else reroot(t, b), False) for b in depots]
        if substitute is not None:
            for b in depots:
                sub = substitute(t, b)
                if sub is not None and sub != options[depots.index(b)][1]:
                    options.append((b, sub, True))
        for b, tt, is_sub in options:
            if tt is None:
                continue
            dep = tt.departures(inst)
            if dep is None:
                continue
            for k0 in range(dep[0], dep[1] + 1):
                s = tt.sortie(inst, k0)
                v = m.addVar(f"tour_{j}_{b}_{k0}", vtype="B")
                arc(v, (b, k0), (b, s.end_epoch), s)
                xs.append(v)
                if b != t.depot:
                    moved_cost.append(v)
                if is_sub:
                    subbed.append(v)
        if not xs:
            raise PackingError(f"delivery tour {j} (deliveries "
                               f"{', '.join(inst.delivery_names[p] for p in t.deliveries)}) "
                               "has no feasible departure from any depot")
        m.addCons(quicksum(xs) == 1)
    for b in depots:
        for k in range(T - 1):
            m.addCons(quicksum(in_arcs[(b, k)]) == quicksum(out_arcs[(b, k)]))
    n_used = quicksum(starts.values())
    if n_uavs is not None:
        m.addCons(n_used <= n_uavs)
    unit = 10 * len(tours)          # one UAV outweighs every re-rooting
    big = unit * (len(depots) * max(1, len(tours)) + 1)  # one substitute outweighs every UAV
    m.setObjective(big * quicksum(subbed) + unit * n_used + quicksum(moved_cost), "minimize")
    # stop once substitutes and UAVs are proven fewest: the re-rootings only break ties
    m.setParam("limits/absgap", unit - 0.5)
    m.setParam("limits/nodes", int(node_limit))
    # cuts do not move the UAV count's bound here and cost most of the root's time
    m.setParam("separating/maxrounds", 0)
    m.setParam("separating/maxroundsroot", 0)
    for name, value in (params or {}).items():
        m.setParam(name, value)
    m.optimize()
    if m.getNSols() == 0:
        fleet = "" if n_uavs is None else f" on {n_uavs} UAVs"
        why = ("proven impossible" if m.getStatus() == "infeasible"
               else f"none found within {node_limit} nodes / {time_limit:g} s")
        raise PackingError(f"no packing of the {len(tours)} delivery tours{fleet}: {why}")
    sol = m.getBestSol()
    proven = m.getStatus() in ("optimal", "gaplimit")

    def val(v: Any) -> int:
        return int(round(m.getSolVal(sol, v)))

    # decompose the integral flow into UAV paths, using up each arc's flow
    left: dict[tuple[int, int], list[list[Any]]] = defaultdict(list)
    for v, tail, srt in arcs:
        n = val(v)
        if n > 0:
            left[tail].append([n, srt])
    for lst in left.values():  # sorties before stays, then by landing: deterministic
        lst.sort(key=lambda e: (e[1] is None, 0 if e[1] is None else e[1].end_epoch,
                                () if e[1] is None else e[1].path))
    uavs: list[list[Sortie]] = []
    for b in depots:
        for _ in range(val(starts[b])):
            here, k, seq = b, 0, []
            while k < T - 1:
                e = next(e for e in left[(here, k)] if e[0] > 0)
                e[0] -= 1
                if e[1] is None:
                    k += 1
                else:
                    seq.append(e[1])
                    here, k = e[1].end_depot, e[1].end_epoch
            uavs.append(seq)
    uavs = [u for u in uavs if u]
    uavs.sort(key=lambda u: (u[0].start_epoch, u[0].start_depot))
    n_sub = sum(val(v) for v in subbed)
    return Packing(uavs, proven, n_sub, int(m.getNNodes()))
