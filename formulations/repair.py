# ruff: noqa: E741  (``l`` is the location index of MODEL.md throughout)
"""The relay repair MILP: a complete plan from candidate sorties (DECOMPOSITION.md, "Integer
master — do not freeze μ" and "Relay repair MILP").

:func:`repair` selects sorties from a candidate list and computes exact service, offload and relay
with one SCIP MILP. Column generation calls it on its pool (the integer master of
price-and-branch); the insertion heuristic calls it on its own tours with every tour required.

- **paths**: the candidates are deduplicated to distinct
  ``(b0, k0, b1, k1, equipment, path, items)`` (columns that differ only in their frozen
  capacity are one path); ``x_s ∈ {0, …, n_uavs}`` is
  the number of UAVs flying path ``s`` (general integer: ``x_s = 2`` is two UAVs on one path).
- **fleet**: the master's time-space flow (starts ``u_b``, grounded stays ``I_{b,k}``, ferry arcs
  between depots within ``V`` whose hop fits the battery at load 0, ``Σ u_b ≤ n_uavs``) and the
  delivery rows ``Σ δ_s x_s ≥ 1``.
- **service, re-optimised** (μ is *not* frozen): per path and airborne epoch ``μ(s,k,m,z) ≥ 0``
  where ``q > 0`` and ``n > 0``, ``ρ(s,k) ≥ 0``; radio ``Σ_z μ_cov + ρ ≤ x_s`` (no radio: both 0),
  camera ``Σ_z μ_mon ≤ x_s``; needs ``Σ_s q μ ≤ n``; windows ``N θ ≤ Σ_h y``; objective
  ``J = θ + ε_tb · mean_m φ(m)``.
- **exact data flow and relay** (MODEL 3.11, 3.12). Since a link's rate depends only on the two
  locations, transfers between paths go through a *location node* ``(l, k)``: path ``s1`` sends
  ``τ(s1, l, k)`` (``t(l1, l) > 0``) to the node, the node hands ``r(s2, k)`` to the paths at
  ``l`` in epoch ``k`` (``Σ_{s1} τ(s1,l,k) = Σ_{s2 at l} r(s2,k)``); conservation per ``(s, k)``:
  ``r + Σ s(m) q μ = Σ_l τ(s,l,k) + τ(s,Ω,k)``; link time ``Σ_l τ(s,l,k)/t(l_s,l) + τ(s,Ω,k)/
  t(l_s,Ω) ≤ ρ(s,k)``; receiver gating ``r(s,k) ≤ t̂(l_s)·x_s``. This is the pairwise model of
  DECOMPOSITION.md with far fewer variables: any node solution splits proportionally into pairwise
  ``τ(s1, s2, k)`` (after cancelling what a path would send to itself, which only frees radio
  time), and every pairwise solution aggregates into a node solution.

With ``x_s`` copies the path's μ, ρ, τ, r are totals over its copies; every row is linear in
those totals and scales with ``x_s``, so an equal split (copy gets ``μ/x_s``; copy ``i`` of ``s1``
sends ``τ(s1,s2)/(x_{s1} x_{s2})`` to copy ``j`` of ``s2``) is a feasible per-UAV plan with the
same ``y``. Transfers between two copies of one path are not modelled (a restriction, never
needed when ``t(l,l) ≤ t(l,Ω)``).

**Relay columns.** LP pricing values offload with the optimistic ``t̂(l)``, so the LP pool rarely
holds a pure relay sortie (radio only, no service value of its own). With ``relay_columns=True``
(default) the pool is augmented with radio-only copies of every pool path and with radio-only
hovering sorties at every location that has a ground link and an incoming UAV link, for every
``(b0, k0, b1, k1)`` of the pool whose energy allows it.

The model is built by :func:`formulations.repair_model.build_model`; this module searches it
and extracts the plan. The plan: the integral fleet flow is decomposed into one schedule per
UAV (stays, sorties and ferries; a ferry is a sortie with an empty path from ``b`` at ``k`` to
``b'`` at ``k+1`` and no equipment); UAVs the flow leaves unused stay grounded at the first
depot.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from instances import MISSIONS, Instance

from .plan import (
    OMEGA,
    RELAY,
    Plan,
    Service,
    Sortie,
    Transfer,
    UavClass,
    UavSchedule,
)
from .repair_model import (
    DEFAULT_PARAMS,
    build_model,
    candidates,
    classes_of,
    path_key,
    relay_sorties,
)
from .rounding import Rounding, restore_bounds, restrict_to_rounding

EPS = 1e-9

#: Seconds the exact completion of an optimistic selection gets after a Ctrl-C (or
#: ``stop_when``) ended the selection (it starts from the selection, which SCIP completes at
#: once): enough to return the plan found so far, short enough that an interrupt ends the
#: call promptly.
INTERRUPT_COMPLETION_S = 2.0
#: seconds a completion after a resumed search needs at least (it is skipped with less)
MIN_RESUMED_COMPLETION_S = 0.1


@dataclass
class RepairResult:
    """The outcome of :func:`repair`.

    Attributes
    ----------
    status
        SCIP's status (``"optimal"``, ``"timelimit"``, ``"gaplimit"``, ``"infeasible"``, ...);
        ``"rounding_optimal"`` when ``rounding`` left no time after solving the rounding.
    objective
        J of the plan (θ + ε_tb·mean φ recomputed from the extracted μ; equals the checker's J),
        or None without a solution.
    milp_objective
        SCIP's objective value of the incumbent, or None.
    bound
        SCIP's dual bound on the MILP (a bound over this pool only), or None (also when the
        search ended inside the rounding).
    plan
        The plan, or None without a solution.
    wall_time_s
        Wall time of the whole call.
    n_paths
        Distinct paths in the MILP (relay columns included).
    meta
        Details: the optimistic selection's status and objective, the exact completion's
        seconds (``completion_s``), ``paths_used``, and with
        ``rounding`` the LP value, fixed and free ``x``, seconds, what was rounded
        (``rounding_source``: ``lp``, ``fallback`` or ``none``), whether the rounding was solved
        and whether the whole model was searched after it; ``interrupted`` (True) when a
        Ctrl-C ended SCIP's search: SCIP catches SIGINT, so no KeyboardInterrupt follows and
        the caller must stop as after one (the plan is the best found before it); also when,
        under the optimistic relay, a KeyboardInterrupt came in Python around the exact
        completions (the best completion is then returned, not the exception; before the
        first one, the selection is completed in ``INTERRUPT_COMPLETION_S``).
    """

    status: str
    objective: float | None
    plan: Plan | None
    wall_time_s: float
    n_paths: int
    milp_objective: float | None = None
    bound: float | None = None
    meta: dict[str, Any] = field(default_factory=dict)


def spare_relays(relays: Sequence[Sortie], flown: Sequence[tuple[Sortie, int]],
                 sizes: Sequence[int], n_epochs: int,
                 equipment: Sequence[tuple[str, ...] | None] | None = None) -> list[Sortie]:
    """The relay candidates a UAV left over by ``flown`` could still fly.

    A UAV is airborne on one sortie at a time, so a candidate cannot fly when in one of its
    airborne epochs the sorties ``flown`` keep every UAV of each class that could fly it
    airborne. A necessary condition only: the candidates kept may still not fit a schedule.

    Parameters
    ----------
    relays
        The candidates.
    flown
        ``(sortie, class)`` pairs, one per UAV flying it.
    sizes
        UAVs per class.
    n_epochs
        T.
    equipment
        Per class, the equipment a sortie must carry exactly to fly in it (None: any; the
        default for every class).
    """
    C = len(sizes)
    kits = list(equipment) if equipment is not None else [None] * C
    airborne = np.zeros((C, n_epochs), dtype=np.int64)
    for s, c in flown:
        for k in s.airborne_epochs:
            airborne[c, k] += 1
    return [s for s in relays if any(
        (kits[c] is None or tuple(s.equipment) == kits[c])
        and all(airborne[c, k] < sizes[c] for k in s.airborne_epochs) for c in range(C))]


def repair(inst: Instance, n_uavs: int, sorties: Sequence[Sortie], *,
           required: Sequence[Sortie] = (), hint: Sequence[Sortie] = (),
           time_limit: float | None = None, gap: float | None = None,
           relay_columns: bool = True, verbose: bool = False,
           aggressive_heuristics: bool = True,
           params: dict[str, Any] | None = None, method: str = "repair",
           policy: str = "flexible",
           classes: Sequence[tuple[UavClass, int]] | None = None,
           required_classes: Sequence[int] | None = None,
           hint_classes: Sequence[int] | None = None, relay: str = "exact",
           rounding: float | None = None,
           rounding_max_free: int | None = None,
           rounding_fallback: Mapping[tuple[object, ...], float] | None = None,
           rounding_lp_paths: Collection[tuple[object, ...]] | None = None,
           stall_s: float | None = None,
           floor: tuple[float, float] | None = None,
           stop_when: Callable[[float | None], bool] | None = None,
           stop_above: float | None = None,
           on_best: Callable[[float], None] | None = None) -> RepairResult:
    """Select sorties from ``sorties`` and compute exact service and relay (module doc).

    Parameters
    ----------
    inst, n_uavs
        The instance and the fleet size (the plan's equipment is the sorties' own).
    sorties
        The candidates (e.g. the paths of a column generation pool); a sortie may be listed
        more than once (duplicates are one path).
    required
        Sorties that must be flown, each as often as it is listed here (e.g. the heuristic's
        tours); they join the candidates.
    hint
        A plan's sorties (with repetition for several UAVs on one path) passed to SCIP as a
        partial start: SCIP completes and uses it when it is feasible.
    time_limit, gap
        Wall-clock seconds for the whole call (model building included: SCIP gets what is left,
        and at least a quarter of it) and SCIP's ``limits/gap``.
    relay_columns
        Add radio-only relay candidates (see the module doc).
    aggressive_heuristics
        SCIP's aggressive primal heuristics (finds plans earlier on pools of a few hundred paths).
    params
        Extra SCIP parameters, set last.
    method
        The ``method`` recorded in the plan.
    policy
        ``flexible``, ``full`` or ``fixed``. Under ``full`` candidates without radio and camera
        are dropped and relay candidates carry both (a depot-to-depot hop is never airborne, so
        it flies empty, as the checker allows). Under ``fixed`` (with
        ``classes``) a candidate is flown by the classes whose equipment it carries, each class
        has its own fleet flow and size, its UAVs serve only its missions and, without
        ``relay``, receive no data; a required sortie must match exactly one class.
    classes
        The ``fixed`` policy's (class, count) pairs, counts summing to ``n_uavs``.
    required_classes, hint_classes
        ``fixed``: the class (an index into ``classes``) of each required / hinted sortie, for
        classes that share their equipment; by default a sortie goes to the one class carrying
        its equipment (required) or the first (hint).
    relay
        ``exact`` (MODEL 3.11–3.12: transfers through location nodes) or ``optimistic``: the
        sorties are selected with the master's optimistic offload instead (a UAV's data leaves
        at ``t̂(l)`` within its radio time; the data of an epoch is at most what the UAVs
        with a ground link could send to Ω with the radio time coverage leaves them; and the
        data made where there is no ground link is at most ``t̂(l')`` per UAV that could relay
        it at a linked location ``l'``), without transfers. That MILP is smaller, and its LP
        is easier: on sf-small SCIP cannot finish the exact model's root LP in 90 s. The
        selected sorties are then completed exactly: a second call with ``relay="exact"``,
        the selection required and the relay candidates allowed, which returns the plan. It
        gets what is left of the time limit and at least a quarter of it; a tenth of the limit
        (at most 10 s) is held back for it (it took 0.2-0.4 s on sf-small and 6.6 s on
        sf-large with 15 UAVs: ``meta["completion_s"]``).
    rounding
        None: off. Else search first over the rounding of the LP relaxation
        (:mod:`formulations.rounding`: each ``x_s`` between the floor and the ceiling of its LP
        value, or its hint value; the LP solved by HiGHS) for this share of SCIP's time (in
        ``(0, 1]``), then over the whole model from its best plan in the time left (with 1,
        only when the rounding is solved with a tenth of the time left).
    rounding_max_free
        At most this many ``x`` keep a range in the rounding (those of smallest fractional LP
        value are rounded down; :func:`formulations.rounding.restrict_to_rounding`).
    rounding_fallback
        Values to round when the LP relaxation is not solved in its time (half of what is
        left): ``x`` of each path by ``(class index, *path_key(sortie))``, e.g. the column
        generation master's LP solution summed over the columns of a path. The paths it does
        not name (relay candidates among them) are rounded from 0.
    rounding_lp_paths
        Only these candidates (by ``(class index, *path_key(sortie))``) and the relay
        candidates are in the rounding's LP; the others are 0 there (a smaller LP, whose
        solution is one of the whole relaxation). None: all.
    stall_s
        Stop SCIP's search once it has a plan and has not improved it for this many seconds
        (:class:`formulations.scip.StallWatch`; the status is then ``stalled``). None: never.
        Plans that may have θ = 0 (an objective of at most
        :func:`formulations.repair_model.zero_theta_objective`) do not start the clock, in
        the optimistic selection and in its exact completion alike: a completion whose plans
        all have θ = 0 runs to its time limit or its optimum.
    stop_when
        Asked now and then during SCIP's search of the selection (every
        :data:`formulations.scip.STOP_POLL_S` seconds) with its best objective so far (None
        without a plan); True stops the search, as a stall would (the status is then
        ``stopped``; the plan is the best found, completed). E.g. a plan better than it found
        arrived from another search. Not asked in the completion.
    stop_above
        Stop the search at its first plan whose MILP objective (the selection's, under the
        optimistic relay: the floor's lift included) is above this; the status is then
        ``reached`` (``meta["selection_status"]`` under the optimistic relay). E.g.
        :func:`formulations.repair_model.theta_zero_threshold` when the caller's best plan
        has θ = 0: the first plan that cannot have θ = 0 goes on at once. Under the
        optimistic relay with a time limit, the completion of such a selection gets the time
        held back for it, and when its MILP objective is not above ``stop_above`` (the exact
        relay cannot carry what the optimistic one did: θ = 0 again) SCIP's search of the
        selection resumes where it stopped, to its next plan above it, and so on until a
        completion is above it or the time is out; the best completed plan is returned
        (``meta["completions"]``: how many were made). Not used in the completion.
    on_best
        Called with the MILP objective of each new plan of SCIP's search of the selection
        (:class:`formulations.scip.StallWatch`); not in the completion. E.g. a child
        process telling its parent that it still finds plans
        (:meth:`formulations.background.BackgroundRepair.since_last_plan`).
    floor
        ``(level, weight)``: the MILP maximises ``J + weight · mean_p min(σ_p, level)`` over
        the (window, zone) pairs ``p`` with demand instead of J, so that among plans of one θ
        it prefers those that lift more pairs towards ``level`` (fix-and-reprice's moves on a
        plateau of θ: :mod:`decomp.lns`). The result's ``objective`` is still the plan's J.

    Raises
    ------
    ValueError
        A required sortie that breaks the horizon.
    """
    import pyscipopt  # noqa: F401  (loaded before the clock starts, as the time limit assumes)

    t0 = time.perf_counter()
    if policy not in ("flexible", "full", "fixed"):
        raise ValueError(f"unknown policy {policy!r}")
    if relay not in ("exact", "optimistic"):
        raise ValueError(f"relay must be exact or optimistic, not {relay!r}")
    if rounding is not None and not 0 < rounding <= 1:
        raise ValueError(f"rounding must be None or in (0, 1], not {rounding!r}")
    if floor is not None and (floor[0] < 0 or floor[1] < 0):
        raise ValueError(f"floor must be (level >= 0, weight >= 0), not {floor!r}")
    optimistic = relay == "optimistic"
    cls = classes_of(policy, classes, n_uavs)
    C = len(cls)
    cand = candidates(inst, cls, sorties, required, hint, required_classes, relay_columns,
                      policy)
    paths, pcls, keys = cand.paths, cand.pcls, cand.keys
    S = len(paths)
    rm = build_model(inst, n_uavs, cls, cand, policy=policy, optimistic=optimistic, hint=hint,
                     hint_classes=hint_classes, floor=floor, time_limit=time_limit, gap=gap,
                     verbose=verbose, stall_s=stall_s,
                     aggressive_heuristics=aggressive_heuristics, params=params,
                     stop_when=stop_when, stop_above=stop_above, on_best=on_best)
    m, x, watch, hint_x = rm.m, rm.x, rm.watch, rm.hint_x
    rm.add_hint()
    held = 0.0 if not optimistic or time_limit is None else min(10.0, 0.1 * float(time_limit))

    def left() -> float:
        return 0.0 if time_limit is None else \
            float(time_limit) - held - (time.perf_counter() - t0)

    rounded: Rounding | None = None
    if rounding is not None and S:
        lp_budget = None if time_limit is None else 0.5 * max(0.0, left())
        given = None if rounding_fallback is None else \
            {x[i].name: float(rounding_fallback.get(keys[i], 0.0)) for i in range(S)}
        zero = [] if rounding_lp_paths is None else \
            [x[i].name for i in range(S)
             if not cand.relay_path[i] and keys[i] not in rounding_lp_paths]
        rounded = restrict_to_rounding(m, x, keep=hint_x, time_limit=lp_budget,
                                       max_free=rounding_max_free, fallback=given, lp_zero=zero)
    narrowed_bounds = {} if rounded is None else rounded.bounds
    narrowed = bool(narrowed_bounds)
    # the rounding gets part of the search: it finds plans early, SCIP's own search of the
    # whole model (its RENS on its own LP) can find better ones later
    share = rounding if narrowed and rounding is not None else 1.0
    widened = restricted_solved = False

    def search() -> None:
        """SCIP's search (or its resumption), and the whole model's once the rounding's
        is done."""
        nonlocal widened, restricted_solved
        m.optimize()
        if not narrowed or widened:
            return
        restricted_solved = str(m.getStatus()) == "optimal"
        if (restricted_solved or (str(m.getStatus()) == "timelimit" and share < 1)) \
                and (time_limit is None or left() > 0.1 * float(time_limit)):
            # the whole model, from the rounding's plan
            widened = True
            values = []
            if m.getNSols():
                best = m.getBestSol()
                values = [(v, m.getSolVal(best, v)) for v in m.getVars()]
            m.freeTransform()
            restore_bounds(m, x, narrowed_bounds)
            if values:
                full = m.createSol()
                for v, value in values:
                    m.setSolVal(full, v, value)
                m.addSol(full)
            else:
                rm.add_hint()
            if time_limit is not None:
                m.setParam("limits/time", left())
            m.optimize()

    def selection_status() -> str:
        if watch is not None and watch.error is not None:
            raise watch.error             # (raised in stop_when, inside SCIP's search)
        st = str(m.getStatus())
        if watch is not None and watch.fired and st == "userinterrupt":   # (of the last solve)
            st = watch.reason
        if narrowed and not widened and st == "optimal":
            st = "rounding_optimal"       # optimal over the rounding only
        return st

    if time_limit is not None:
        # the limit is on the whole call: building the model took part of it; SCIP keeps at
        # least a quarter of it, so that a slow build still leaves the search some time
        m.setParam("limits/time", share * max(0.25 * float(time_limit), left()))
    search()
    status = selection_status()
    # SCIP catches SIGINT itself: a Ctrl-C ends its solve, and no KeyboardInterrupt follows,
    # so the caller is told (meta["interrupted"]) and must stop as after one
    user_stop = status == "userinterrupt"
    stop_meta = {"interrupted": True} if user_stop else {}
    rmeta: dict[str, Any] = {} if rounded is None else {
        "rounding_lp": rounded.lp_value, "rounding_fixed": rounded.fixed,
        "rounding_free": rounded.free, "rounding_changed": len(rounded.bounds),
        "rounding_s": rounded.lp_s, "rounding_source": rounded.source}

    def rounding_meta() -> dict[str, Any]:
        return rmeta if rounded is None else \
            {**rmeta, "rounding_solved": restricted_solved, "rounding_widened": widened}

    if m.getNSols() == 0:
        return RepairResult(status, None, None, time.perf_counter() - t0, S,
                            meta={**rounding_meta(), **stop_meta})
    if optimistic:
        # the selection's plan, completed exactly; with stop_above, until one completes above
        # it: a selection above it can still complete to θ = 0 (its optimistic relay carried
        # data that no transfer can), and its search then resumes where it stopped
        best_done: tuple[RepairResult, list[int], float, str] | None = None
        completed: list[list[int]] = []
        interrupted = user_stop

        def resumable() -> bool:
            return status == "reached" and stop_above is not None and watch is not None \
                and time_limit is not None and not interrupted

        def resume() -> str:
            # SCIP goes on where it stopped, its solving time counting on; the status
            assert watch is not None
            watch.rearm()
            m.setParam("limits/time", float(m.getSolvingTime()) + max(0.0, left()) *
                       (share if narrowed and not widened else 1.0))
            search()
            return selection_status()

        def selected(sol: Any) -> list[int]:
            return [int(round(float(m.getSolVal(sol, v)))) for v in x]

        def complete(xv: list[int], rest: float | None) -> RepairResult:
            """The exact completion of the selection ``xv`` in ``rest`` seconds."""
            chosen = [(paths[i], pcls[i]) for i in range(S) for _ in range(xv[i])]
            # the relays the optimistic selection did not need: the relay candidates of the
            # whole pool, so that a spare UAV can still close a multi-hop chain (those of the
            # chosen sorties are among them, so the completion derives none of its own), but
            # only those a spare UAV could fly: where the chosen sorties keep a whole class
            # airborne, no UAV of it is left for a relay (on sf-large with 15 UAVs this left
            # the completion's presolve to fix all 2290 candidates to 0, in 13 s)
            spare = spare_relays(cand.relays, chosen, [c_[3] for c_ in cls],
                                 inst.n_epochs, [c_[1] for c_ in cls])
            # the selection itself, no relay flown, is the completion's start: SCIP
            # completes it at once, where on a large pool (sf-large) its own search found
            # only J = 0
            return repair(inst, n_uavs, spare, required=[s_ for s_, _ in chosen],
                          required_classes=[c_ for _, c_ in chosen] if C > 1 else None,
                          hint=[s_ for s_, _ in chosen],
                          hint_classes=[c_ for _, c_ in chosen] if C > 1 else None,
                          time_limit=rest, relay_columns=False, verbose=verbose,
                          method=method, policy=policy, classes=classes,
                          stall_s=stall_s, floor=floor)

        try:
            while True:
                sol = m.getBestSol()
                xv = selected(sol)
                rest = None
                if time_limit is not None:
                    rest = float(time_limit) - (time.perf_counter() - t0)
                    if not completed:
                        rest = max(0.25 * float(time_limit), rest)
                if completed and (xv in completed or (
                        rest is not None and rest < MIN_RESUMED_COMPLETION_S)):
                    # a selection completed before (a new incumbent can keep x and change only
                    # the other variables), or no time to complete one after a resumed search
                    if xv in completed and resumable() and left() > 0.0:
                        status = resume()
                        interrupted = interrupted or status == "userinterrupt"
                        continue
                    break
                if interrupted or status == "stopped":
                    # (after stop_when, e.g. a better plan from elsewhere, the completion only
                    # makes this selection's plan: it gets as little time as after a Ctrl-C)
                    rest = INTERRUPT_COMPLETION_S if rest is None else \
                        min(rest, INTERRUPT_COMPLETION_S)
                if resumable() and rest is not None:
                    # (a search may follow: the completion gets the time held back for it)
                    rest = min(rest, held)
                done = complete(xv, rest)
                completed.append(xv)
                if best_done is None or (done.objective is not None and (
                        best_done[0].objective is None or done.objective > best_done[0].objective)):
                    best_done = (done, xv, float(m.getSolObjVal(sol)), status)
                # a Ctrl-C (or the caller's interrupt) that SCIP caught in the completion ends it
                interrupted = interrupted or bool(done.meta.get("interrupted"))
                if not resumable() or stop_above is None or left() <= 0.0 or (
                        done.milp_objective is not None and done.milp_objective > stop_above):
                    break
                status = resume()
                interrupted = interrupted or status == "userinterrupt"
        except KeyboardInterrupt:
            # (in Python, outside SCIP's calls, which catch SIGINT themselves: in a completion
            # or in the loop around them) the best completion so far; before the first one
            # (e.g. while its model is built) the selection is still completed, with as
            # little time as after a Ctrl-C that SCIP caught (a second Ctrl-C ends the call)
            interrupted = True
            if best_done is None:
                sol = m.getBestSol()
                xv = selected(sol)
                done = complete(xv, INTERRUPT_COMPLETION_S)
                completed.append(xv)
                best_done = (done, xv, float(m.getSolObjVal(sol)), status)
        assert best_done is not None      # (the first selection is always completed)
        done, xv, sel_objective, sel_status = best_done
        return RepairResult(done.status, done.objective, done.plan, time.perf_counter() - t0, S,
                            milp_objective=done.milp_objective, bound=None,
                            meta={**done.meta, **rounding_meta(),
                                  **({"interrupted": True} if interrupted else {}),
                                  "selection_status": sel_status,
                                  "completion_s": done.wall_time_s,
                                  "completions": len(completed),
                                  "selection_objective": sel_objective,
                                  "paths_used": sum(1 for v in xv if v > 0)})
    restricted = narrowed and not widened
    sol = m.getBestSol()

    def val(v: Any) -> float:
        return float(m.getSolVal(sol, v))

    xv = [int(round(val(v))) for v in x]
    plan = _extract(inst, paths, pcls, cls, xv,
                    {a: int(round(val(v))) for a, v in rm.u.items()},
                    {a: int(round(val(v))) for a, v in rm.stay.items()},
                    {a: int(round(val(v))) for a, v in rm.ferry.items()},
                    {a: val(v) for a, v in rm.mu.items()}, {a: val(v) for a, v in rm.rho.items()},
                    {a: val(v) for a, v in rm.tau_node.items()},
                    {a: val(v) for a, v in rm.tau_om.items()},
                    {a: val(v) for a, v in rm.recv.items()},
                    method, policy, tuple(c for c, _ in classes or ()))
    J = _objective(inst, plan)
    try:
        # a bound of the rounding is none of the whole model
        bound = None if restricted else float(m.getDualbound())
    except Exception:  # pragma: no cover - SCIP without a bound
        bound = None
    return RepairResult(status, J, plan, time.perf_counter() - t0, S,
                         milp_objective=float(m.getSolObjVal(sol)), bound=bound,
                         meta={**rounding_meta(), **stop_meta,
                               "paths_used": sum(1 for v in xv if v > 0)})


def _extract(inst: Instance, paths: list[Sortie], pcls: list[int],
             cls: list[tuple[str | None, tuple[str, ...] | None, set[str], int]], xv: list[int],
             uv: dict[tuple[int, int], int], stay: dict[tuple[int, int, int], int],
             ferry: dict[tuple[int, int, int, int], int],
             mu: dict[tuple[int, int, int, int], float], rho: dict[tuple[int, int], float],
             tau_node: dict[tuple[int, int, int], float], tau_om: dict[tuple[int, int], float],
             recv: dict[tuple[int, int], float], method: str, policy: str,
             classes: tuple[UavClass, ...]) -> Plan:
    T = inst.n_epochs
    depots = [int(b) for b in inst.depots]
    nb = len(depots)
    # remaining arc counts out of each depot node (c, b, k)
    arcs: dict[tuple[int, int, int], list[list[Any]]] = defaultdict(list)
    for i, s in enumerate(paths):
        if xv[i] > 0:
            arcs[pcls[i], depots.index(s.start_depot), s.start_epoch].append(
                [xv[i], ("sortie", i, depots.index(s.end_depot), s.end_epoch)])
    for (c, b, b2, k), n_f in ferry.items():
        if n_f > 0:
            arcs[c, b, k].append([n_f, ("ferry", b2)])
    for (c, b, k), n_s in stay.items():
        if n_s > 0 and k + 1 < T:
            arcs[c, b, k].append([n_s, ("stay", b)])
    schedules: list[UavSchedule] = []
    copies: dict[int, list[int]] = defaultdict(list)   # path -> UAVs flying it
    for c, (name, eq, _missions, count) in enumerate(cls):
        kit = eq if eq is not None and policy == "fixed" else ()   # fixed: kept on a hop too
        used = 0
        for b in range(nb):
            for _ in range(uv.get((c, b), 0)):
                d = len(schedules)
                cur, k, sorties = b, 0, []
                while k < T - 1:
                    opts = [a for a in arcs.get((c, cur, k), []) if a[0] > 0]
                    if not opts:
                        break      # terminal stay (sink)
                    # sorties first, then ferries, then stays (any order is a decomposition)
                    opts.sort(key=lambda a: {"sortie": 0, "ferry": 1, "stay": 2}[a[1][0]])
                    a = opts[0]
                    a[0] -= 1
                    kind = a[1]
                    if kind[0] == "sortie":
                        i = kind[1]
                        sorties.append(paths[i])
                        copies[i].append(d)
                        cur, k = kind[2], kind[3]
                    elif kind[0] == "ferry":
                        sorties.append(Sortie(depots[cur], k, depots[kind[1]], k + 1, (), kit))
                        cur, k = kind[1], k + 1
                    else:
                        k += 1
                schedules.append(UavSchedule(depots[b], tuple(sorties), name))
                used += 1
        for _ in range(count - used):      # UAVs the flow leaves unused stay grounded
            schedules.append(UavSchedule(depots[0], (), name))

    service: list[Service] = []
    for (i, k, mi, z), v in mu.items():
        if v > EPS and copies.get(i):
            for d in copies[i]:
                service.append(Service(d, k, MISSIONS[mi], z, v / len(copies[i])))
    # radio time actually needed: recompute from the transfers kept (after cancelling self-sends)
    transfers: list[Transfer] = []
    usage: dict[tuple[int, int], float] = defaultdict(float)
    link = np.asarray(inst.link_rate)
    ground = np.asarray(inst.ground_rate)
    for (i, k), v in tau_om.items():
        if v > EPS and copies.get(i):
            for d in copies[i]:
                transfers.append(Transfer(k, d, OMEGA, v / len(copies[i])))
            usage[i, k] += v / ground[paths[i].location(k)]
    nodes: dict[tuple[int, int], tuple[dict[int, float], dict[int, float]]] = {}
    for (i, l, k), v in tau_node.items():
        if v > EPS:
            nodes.setdefault((l, k), ({}, {}))[0][i] = v
    for (i, k), v in recv.items():
        if v > EPS:
            nodes.setdefault((paths[i].location(k), k), ({}, {}))[1][i] = v
    for (l, k), (snd, rcv) in nodes.items():
        for i in set(snd) & set(rcv):       # a path sending to itself: cancel it
            c_self = min(snd[i], rcv[i])
            snd[i] -= c_self
            rcv[i] -= c_self
        tot = sum(rcv.values())
        if tot <= EPS:
            continue
        for i1, a_snd in snd.items():
            if a_snd <= EPS:
                continue
            usage[i1, k] += a_snd / link[paths[i1].location(k), l]
            for i2, b_rcv in rcv.items():
                if b_rcv <= EPS:
                    continue
                amt = a_snd * b_rcv / tot
                for d1 in copies[i1]:
                    for d2 in copies[i2]:
                        transfers.append(Transfer(k, d1, d2,
                                                  amt / (len(copies[i1]) * len(copies[i2]))))
    for (i, k), v in rho.items():
        if copies.get(i):
            # keep ρ as solved (≥ the usage of the transfers kept); never below the usage
            r = max(v, usage.get((i, k), 0.0))
            if r > EPS:
                for d in copies[i]:
                    service.append(Service(d, k, RELAY, -1, r / len(copies[i])))
    return Plan(inst.name, inst.content_hash, tuple(schedules), tuple(service),
                tuple(transfers), method=method, policy=policy, classes=classes)


def _objective(inst: Instance, plan: Plan) -> float:
    """J = θ + ε_tb·mean φ of the plan's μ (MODEL 4), the way the checker computes it."""
    T, Z, H = inst.n_epochs, inst.n_zones, inst.horizon
    y = np.zeros((T, 2, Z))
    loc = np.full((plan.n_uavs, T), -1, dtype=np.int64)
    for d, u in enumerate(plan.uavs):
        for s in u.sorties:
            for k in s.airborne_epochs:
                loc[d, k] = s.location(k)
    q = np.asarray(inst.quality)
    for e in plan.service:
        if e.mission != RELAY:
            mi = MISSIONS.index(e.mission)
            y[e.epoch, mi, e.zone] += e.value * q[loc[e.uav, e.epoch], mi, e.zone]
    N = np.asarray(inst.window_demand)
    n = np.asarray(inst.demand)
    cy = np.concatenate([np.zeros((1, 2, Z)), np.cumsum(y, axis=0)])
    ke = np.arange(H, T)
    wy = cy[ke + 1] - cy[ke - H]
    sig = [float((wy[:, mi, :][N[:, mi, :] > 0] / N[:, mi, :][N[:, mi, :] > 0]).min())
           for mi in range(2) if (N[:, mi, :] > 0).any()]
    theta = min(sig) if sig else 1.0
    phis = [float(y[:, mi, :].sum()) / float(n[:, mi, :].sum()) for mi in range(2)
            if n[:, mi, :].sum() > 0]
    return theta + (inst.tie_break * float(np.mean(phis)) if phis else 0.0)


__all__ = ["DEFAULT_PARAMS", "RepairResult", "path_key", "relay_sorties", "repair",
           "spare_relays"]
