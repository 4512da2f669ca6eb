# ruff: noqa: E741  (``l`` is the location index of MODEL.md)
"""Fix-and-reprice: improve an integer plan one UAV at a time.

The integer master over a large pool is a hard MILP (its LP relaxation is weak: θ is a max-min),
while over a few dozen paths SCIP solves it in seconds. So, for each UAV ``d`` of the incumbent:

1. the other UAVs' sorties enter the master as columns with the service they actually give in the
   plan, fixed at ``x ≥ 1`` (a restriction of the master);
2. column generation re-optimises the free UAV against them: the restricted master's duals price
   exactly the sorties that complement the others;
3. the integer master (:func:`formulations.repair.repair`) gets the other UAVs' sorties as required
   paths (their service still re-optimised) and the positive columns of step 2 as candidates;
4. a plan with a higher J replaces the incumbent.

Lower bounds are released after each UAV, so the master is the root master again.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from typing import Any

import numpy as np

from formulations.plan import RELAY, Plan, Sortie
from formulations.repair import path_key
from instances import MISSIONS, Instance

from .columns import Column
from .generation import ColumnGeneration


def plan_columns(inst: Instance, plan: Plan, skip: int | None = None) -> list[Column]:
    """One column per sortie of ``plan`` (UAV ``skip`` left out) with the plan's own service as
    its capacity (and the UAV's class index under ``fixed``)."""
    cls_index = {c.name: i for i, c in enumerate(plan.classes)}
    q = np.asarray(inst.quality)
    mu: dict[tuple[int, int], list[tuple[int, int, float]]] = {}
    for e in plan.service:
        if e.mission != RELAY and e.value > 0:
            mu.setdefault((e.uav, e.epoch), []).append((MISSIONS.index(e.mission), e.zone,
                                                       e.value))
    out: list[Column] = []
    for d, u in enumerate(plan.uavs):
        if d == skip:
            continue
        for s in u.sorties:
            if not s.path:
                continue      # a ferry hop: the master's ferry arcs cover it
            cap = []
            for k in s.airborne_epochs:
                l = s.location(k)
                for m, z, v in mu.get((d, k), ()):
                    cap.append((k, m, z, float(q[l, m, z] * v)))
            covers = tuple(sorted({p for p, _ in s.serves}))
            out.append(Column(s, covers, tuple(cap), float(s.energy(inst)),
                              cls_index.get(u.uav_class, 0) if u.uav_class else 0))
    return out


def improve(cg: ColumnGeneration, plan: Plan, objective: float,
            solve_paths: Callable[[list[Sortie], list[Sortie], list[int], list[Sortie],
                                   list[int]], tuple[Plan | None, float | None]],
            *, deadline: Callable[[], bool], rounds: int = 1,
            max_inner: int = 50, remaining: Callable[[], float] | None = None,
            first_step: float = 0.0) -> tuple[Plan, float, dict[str, Any]]:
    """Fix-and-reprice every UAV of ``plan`` in turn (module doc).

    Parameters
    ----------
    cg
        The column generation (its master gets the plan's columns and temporary fixings).
    plan, objective
        The incumbent and its checked J.
    solve_paths
        ``(candidates, required, required_classes, hint, hint_classes) -> (plan, J)``: the
        integer master, returning a checked plan and its J, or ``(None, None)``.
    deadline
        True when the time share is used.
    remaining
        Seconds left in the share: a UAV is not started when the previous one took longer
        (one step is a column generation and an integer master, neither cut short midway).
    first_step
        The time expected of the first UAV (e.g. the integer master's).
    rounds
        Passes over the UAVs; a pass without improvement ends early.

    Returns
    -------
    tuple
        The best plan, its J and counts: ``tried`` (UAVs re-optimised) and ``improved`` (of
        them, those that raised J).
    """
    master = cg.master
    tried = improved = 0
    step = first_step              # seconds the last UAV took
    for _ in range(rounds):
        better = False
        for d in range(plan.n_uavs):
            if deadline() or (remaining is not None and remaining() < step):
                return plan, objective, {"tried": tried, "improved": improved}
            t_step = time.perf_counter()
            others = plan_columns(inst=cg.inst, plan=plan, skip=d)
            idx = master.add_columns(others)
            try:
                for j, c in Counter(idx).items():
                    master.set_lower(j, float(c))
                sol = cg.reoptimise("lns", max_inner, deadline)
            finally:
                master.clear_lower()
            if sol is None or sol.status != "optimal" or deadline():
                continue          # (past the deadline the loop ends at the next UAV)
            fixed = set(idx)
            cand = {path_key(master.pool.sorties[j]): master.pool.sorties[j]
                    for j, v in enumerate(sol.x) if v > 1e-9 and j not in fixed}
            required = [c.sortie for c in others]
            req_cls = [c.uav_class for c in others]
            hint = [s for s in plan.uavs[d].sorties if s.path]
            d_cls = {c.name: i for i, c in enumerate(plan.classes)}.get(plan.uavs[d].uav_class
                                                                       or "", 0)
            tried += 1
            new_plan, new_j = solve_paths(list(cand.values()) + hint, required, req_cls, hint,
                                          [d_cls] * len(hint))
            if new_plan is not None and new_j is not None and new_j > objective + 1e-9:
                plan, objective, better = new_plan, new_j, True
                improved += 1
            step = time.perf_counter() - t_step
        if not better:
            break
    return plan, objective, {"tried": tried, "improved": improved}


__all__ = ["improve", "plan_columns"]
