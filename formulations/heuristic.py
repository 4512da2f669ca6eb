"""The paper's insertion heuristic, end to end: route graph, Solomon insertion of the
deliveries, packing onto UAVs, service tours, then the shared relay repair MILP for μ and τ
(``docs/heuristic.md``).

Every UAV carries radio and camera (the ``full`` policy, as in the paper). The tours are fixed
before the repair: :func:`~formulations.repair.repair` receives every sortie as required and only
sets service, offload and relay, so the plan is complete and the checker judges it like any other.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Any

from instances import Instance

from .check import CheckReport, check
from .insertion import SETTINGS, Inserter, Unplaceable, Weights
from .packing import PackingError, pack
from .plan import Plan, Sortie
from .repair import RepairResult, repair
from .route_graph import RouteGraph
from .schedules import Scheduler
from .tour import FULL_KIT, Tour

log = logging.getLogger("uavdecomp")
DEFAULT_SETTING = "privilege-coverage"


@dataclass
class HeuristicResult:
    """The outcome of :func:`heuristic`.

    Attributes
    ----------
    status
        ``"feasible"`` (a checker-accepted plan) or ``"no_plan"`` (``message`` says why).
    objective
        The checker's J of the plan, or None.
    plan, report
        The plan and the checker's report, or None.
    weights
        α1 and α2; ``setting`` their name when they are a named setting.
    tours
        The delivery tours, in the order insertion built them.
    schedules
        Per UAV, the sorties the heuristic planned (delivery, transit and service tours).
    delivery_uavs
        UAVs the delivery tours need (the packing's count).
    heuristic_s, repair_s
        Wall time of the construction (route graph to schedules) and of the repair MILP.
    repair
        The repair's result (its status, SCIP bound over the fixed tours, timing).
    """

    status: str
    objective: float | None
    plan: Plan | None
    report: CheckReport | None
    weights: Weights
    setting: str | None
    tours: list[Tour] = field(default_factory=list)
    schedules: list[list[Sortie]] = field(default_factory=list)
    delivery_uavs: int = 0
    heuristic_s: float = 0.0
    repair_s: float = 0.0
    repair: RepairResult | None = None
    message: str = ""
    meta: dict[str, Any] = field(default_factory=dict)


def resolve_weights(setting: str | None = None, alpha1: float | None = None,
                    alpha2: float | None = None) -> tuple[Weights, str | None]:
    """The weights of a named setting or of explicit α1, α2 (the other α defaults to 0).

    Raises
    ------
    ValueError
        An unknown setting, both a setting and alphas, or alphas out of range.
    """
    if setting is not None and (alpha1 is not None or alpha2 is not None):
        raise ValueError("give a setting or alpha1/alpha2, not both")
    if alpha1 is None and alpha2 is None:
        name = DEFAULT_SETTING if setting is None else setting
        if name not in SETTINGS:
            raise ValueError(f"unknown setting {name!r} ({', '.join(SETTINGS)})")
        return Weights(*SETTINGS[name]), name
    w = Weights(float(alpha1 or 0.0), float(alpha2 or 0.0))
    named = [k for k, v in SETTINGS.items() if v == (w.alpha1, w.alpha2)]
    return w, (named[0] if named else None)


def extend_schedules(inst: Instance, n_uavs: int, weights: Weights,
                     base: list[list[Sortie]], *, graph: RouteGraph | None = None
                     ) -> list[list[Sortie]]:
    """``base`` (a plan's schedules for fewer UAVs) kept as it is, and service tours for the
    UAVs added to reach ``n_uavs``: the repair over these sorties can only do better than over
    ``base``, which makes J non-decreasing along a fleet sweep."""
    g = graph if graph is not None else RouteGraph(inst)
    sch = Scheduler(inst, g, weights, FULL_KIT)
    for ss in base:
        for s in ss:
            sch.serve(s)
    return [list(ss) for ss in base] + sch.fill([], n_uavs - len(base))


def build_schedules(inst: Instance, n_uavs: int, weights: Weights, *,
                    service: bool = True, graph: RouteGraph | None = None,
                    timings: dict[str, Any] | None = None
                    ) -> tuple[list[Tour], list[list[Sortie]], int]:
    """The heuristic's construction: delivery tours, their packing and the service tours.

    timings
        Filled with the seconds of insertion (route graph included), packing and service
        tours, the number of substituted tours and whether the packing was proven.

    Returns
    -------
    tours, schedules, delivery_uavs

    Raises
    ------
    Unplaceable
        A delivery no tour can serve.
    PackingError
        The delivery tours need more UAVs than ``n_uavs`` (or cannot be flown).
    """
    t = [time.perf_counter()]
    g = graph if graph is not None else RouteGraph(inst)
    ins = Inserter(inst, g, weights, FULL_KIT)
    tours = ins.build()
    t.append(time.perf_counter())
    sch = Scheduler(inst, g, weights, FULL_KIT)
    packing = pack(inst, tours, ins.reroot, sch.transit, n_uavs=n_uavs,
                   substitute=ins.fastest)
    t.append(time.perf_counter())
    used = len(packing.uavs)
    for u in packing.uavs:
        for s in u:
            sch.serve(s)
    out = sch.fill(packing.uavs, n_uavs) if service else [list(u) for u in packing.uavs]
    out += [[] for _ in range(n_uavs - len(out))]
    t.append(time.perf_counter())
    if timings is not None:
        timings.update(insertion_s=t[1] - t[0], packing_s=t[2] - t[1], service_s=t[3] - t[2],
                       substituted=packing.substituted, packing_proven=packing.proven,
                       packing_nodes=packing.nodes)
    return tours, out, used


def heuristic(inst: Instance, n_uavs: int, *, setting: str | None = None,
              alpha1: float | None = None, alpha2: float | None = None,
              service: bool = True, repair_time_limit: float | None = None,
              repair_gap: float | None = None, relay_columns: bool = False,
              graph: RouteGraph | None = None,
              base: HeuristicResult | None = None) -> HeuristicResult:
    """Plan with the insertion heuristic (module doc).

    Parameters
    ----------
    inst, n_uavs
        The instance and the fleet size.
    setting
        ``save-time``, ``privilege-coverage`` (default) or ``privilege-monitoring``.
    alpha1, alpha2
        Explicit weights instead of a setting (``α1 + α2 ≤ 1``).
    service
        Build service tours in the time the deliveries leave (the extension of
        ``docs/heuristic.md``); without, only the delivery tours fly.
    repair_time_limit, repair_gap
        Limits of the repair MILP (default: solved to optimality over the fixed tours).
    relay_columns
        Let the repair add radio-only relay sorties in UAV time the tours leave free.
    graph
        A route graph to reuse across calls on the same instance.
    base
        A feasible result for fewer UAVs with the same weights: its sorties are kept and only
        the added UAVs get (service) tours (:func:`extend_schedules`).

    Raises
    ------
    ValueError
        Bad setting or weights, a fleet size below 1, or a ``base`` that does not fit.
    """
    if n_uavs < 1:
        raise ValueError(f"the fleet needs at least one UAV, got {n_uavs}")
    weights, name = resolve_weights(setting, alpha1, alpha2)
    t0 = time.perf_counter()
    phases: dict[str, Any] = {}
    try:
        if base is not None:
            if base.status != "feasible" or len(base.schedules) > n_uavs:
                raise ValueError("base must be a feasible result for at most n_uavs UAVs")
            tours, used = base.tours, base.delivery_uavs
            schedules = extend_schedules(inst, n_uavs, weights, base.schedules, graph=graph)
        else:
            tours, schedules, used = build_schedules(inst, n_uavs, weights, service=service,
                                                     graph=graph, timings=phases)
    except (Unplaceable, PackingError) as e:
        return HeuristicResult("no_plan", None, None, None, weights, name,
                               heuristic_s=time.perf_counter() - t0, message=str(e))
    t1 = time.perf_counter()
    log.info("heuristic: %d delivery tours on %d UAVs, %d sorties in all, %.2f s",
             len(tours), used, sum(len(s) for s in schedules), t1 - t0)
    required = [s for ss in schedules for s in ss]
    rep = repair(inst, n_uavs, [], required=required, time_limit=repair_time_limit,
                 gap=repair_gap, relay_columns=relay_columns, policy="full",
                 method="heuristic")
    t2 = time.perf_counter()
    info: dict[str, Any] = dict(weights=weights, setting=name, tours=tours,
                                schedules=schedules, delivery_uavs=used, heuristic_s=t1 - t0,
                                repair_s=t2 - t1, repair=rep, meta=dict(phases))
    if rep.plan is None:
        return HeuristicResult("no_plan", None, None, None,
                               message=f"the repair MILP found no plan ({rep.status})", **info)
    report = check(inst, rep.plan)
    if not report.feasible:
        raise RuntimeError("the repaired heuristic plan fails the checker: "
                           + "; ".join(v.message for v in report.violations[:3]))
    if rep.objective is None or abs(rep.objective - report.objective) > 1e-6:
        raise RuntimeError(f"the repair's J {rep.objective} differs from the checker's "
                           f"{report.objective}")
    return HeuristicResult("feasible", report.objective, rep.plan, report, **info)


def heuristic_fleets(inst: Instance, fleets: list[int], **kwargs: Any) -> list[HeuristicResult]:
    """:func:`heuristic` for each fleet size (ascending), J non-decreasing by construction: each
    fleet's plan is the better of its own and the previous fleet's plan extended by service tours
    for the added UAVs (the repair over a superset of sorties cannot do worse).

    Parameters
    ----------
    fleets
        Fleet sizes, ascending.
    kwargs
        Passed to :func:`heuristic` (setting, alphas, repair limits).
    """
    if sorted(fleets) != list(fleets):
        raise ValueError("fleet sizes must be ascending")
    graph = kwargs.pop("graph", None) or RouteGraph(inst)
    out: list[HeuristicResult] = []
    prev: HeuristicResult | None = None
    for n in fleets:
        own = heuristic(inst, n, graph=graph, **kwargs)
        if prev is not None and prev.status == "feasible":
            ext = heuristic(inst, n, graph=graph, base=prev, **kwargs)
            if own.objective is None or (ext.objective is not None
                                         and ext.objective > own.objective):
                ext.meta["extended_from"] = len(prev.schedules)
                own = ext
        out.append(own)
        prev = own
    return out
