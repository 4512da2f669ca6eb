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

Lower bounds are released after each UAV, so the master is the root master again. Once a pass
over the UAVs gains less than :data:`MIN_GAIN` of J, the incumbent is nearly a local optimum
for one free UAV, and the same steps free two UAVs at once (every pair, in the order of a
round-robin tournament); a pair that improves J starts single passes again.

**Pipelined passes** (``improve(ahead=…)``). A step is two halves of about equal length on
sf-small (re-pricing 2.7 s, the integer master 2.2 s, at 9 UAVs), each on one core, so on a
machine with two the second core idles. With ``ahead`` the integer master of UAV d runs in a
child process while UAV d + 1 is re-priced against the same plan; when d's step changes the
plan, d + 1's request is rebased on it (:func:`rebase`: the required sorties become the new
plan's, less those d + 1 flies), so its candidates were priced against a plan that differs
in one UAV. Every plan is still a checked integer master's.

**Moves on a plateau** (``improve(lift=…)``). θ is a min over hundreds of (window, zone) pairs,
and in a local optimum many of them sit at θ together (19 on sf-large with 15 UAVs): freeing one
UAV can lift some of them but not all, so no single step raises J. With ``lift``, once a single
pass gains less than :data:`MIN_GAIN`, a pass of single steps whose integer masters maximise
``J + LIFT_WEIGHT · mean_p min(σ_p, θ·(1 + lift))`` (θ the current plan's) comes before the
pairs: a plan whose θ is no lower and whose score is higher replaces the current one even when
its J is not higher, so the pairs at θ can thin out step by step until a step raises θ. The
score rises at every such move, and θ never falls, so these passes cannot cycle; the best J seen
is kept, and once it rises plain passes start again.

**The plateau at zero** (``improve(zero_level=…)``). With few UAVs for the zones (sf-large with
5 UAVs) the plans have θ = 0: some (window, zone) pairs get no service at all (127 of 580 in the
insertion heuristic's plan there), J is the tie-break alone, and one free UAV can serve some of
them but never all, so plain steps only trade tie-break. The level θ·(1 + lift) is then 0 too.
With ``zero_level``, every step while the current plan's θ is 0 is a move on a plateau
towards that level (a fixed positive one, e.g. a fraction of the bound on J), so the plans
that serve more of the pairs replace the current one until a step serves them all.
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from formulations.check import check
from formulations.plan import RELAY, Plan, Sortie
from formulations.repair import path_key
from instances import MISSIONS, Instance

from .columns import Column
from .generation import ColumnGeneration

log = logging.getLogger("uavdecomp")

#: A pass whose improvements add up to less than this fraction of J ends the single-UAV
#: passes. On sf-small with 9 UAVs at 300 s the passes gained 0.011, then 0.00023, then 2e-6
#: (the tie-break's order) from J = 0.618: two passes nearly reach the local optimum, and the
#: third would only take the pairs' time.
MIN_GAIN = 1e-3

#: The weight of the lift term (``improve(lift=…)``): J + LIFT_WEIGHT · mean_p min(σ_p, level).
#: Small enough that no integer master trades θ for it (θ falling by Δ would have to lift the
#: mean of all pairs by 10Δ), large enough to outweigh the tie-break ε_tb·mean φ (0.001) for
#: pairs below the level.
LIFT_WEIGHT = 0.1

#: A plan whose θ is at most this is on the plateau at zero (``improve(zero_level=…)``).
ZERO_THETA = 1e-9

#: A step whose re-pricing leaves less than this many seconds of ``improve``'s ``remaining``
#: gives up: its integer master would end past the time the steps have (a re-pricing
#: iteration that starts just before the deadline can end after the limit).
MIN_SEARCH_S = 0.5

#: A step starts when ``remaining`` holds the last step or, when that is more, this many
#: seconds: the seconds a step of the usual length would not fit in were idle at the end
#: (2-3.5 s of 30 on sf-small with 9 UAVs, 10.8 s of 300 on sf-large with 15). A shorter
#: step's re-pricing is cut short by ``improve``'s deadline and still goes to its integer
#: master, which starts from the current plan, so the step cannot lower J. Under
#: :func:`decomp.solve.solve` that deadline (``min_integer_s``, 2 s, before the limit) comes
#: first: steps start until it.
MIN_STEP_S = 1.5


def plan_columns(inst: Instance, plan: Plan,
                 skip: int | Collection[int] | None = None) -> list[Column]:
    """One column per sortie of ``plan`` (UAV or UAVs ``skip`` left out) with the plan's own
    service as its capacity (and the UAV's class index under ``fixed``)."""
    skipped = set() if skip is None else {skip} if isinstance(skip, int) else set(skip)
    cls_index = {c.name: i for i, c in enumerate(plan.classes)}
    q = np.asarray(inst.quality)
    mu: dict[tuple[int, int], list[tuple[int, int, float]]] = {}
    for e in plan.service:
        if e.mission != RELAY and e.value > 0:
            mu.setdefault((e.uav, e.epoch), []).append((MISSIONS.index(e.mission), e.zone,
                                                       e.value))
    out: list[Column] = []
    for d, u in enumerate(plan.uavs):
        if d in skipped:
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


#: The integer master's arguments: ``(candidates, required, required_classes, hint,
#: hint_classes)``.
Request = tuple[list[Sortie], list[Sortie], list[int], list[Sortie], list[int]]
#: A checked plan and its J, or ``(None, None)``.
Outcome = tuple[Plan | None, float | None]


class Pending(Protocol):
    """An integer master solving elsewhere (e.g. in another process)."""

    def result(self) -> Outcome:
        """Wait for it and return its checked plan and J, or ``(None, None)``."""

    def cancel(self) -> None:
        """Stop it and discard its result."""


def round_robin(n: int) -> list[tuple[int, int]]:
    """Every pair of ``n`` items, in the rounds of a round-robin tournament (the circle
    method): each round of ``n // 2`` pairs is disjoint."""
    items: list[int | None] = list(range(n)) + ([None] if n % 2 else [])
    m = len(items)
    out: list[tuple[int, int]] = []
    for _ in range(m - 1):
        for i in range(m // 2):
            a, b = items[i], items[m - 1 - i]
            if a is not None and b is not None:
                out.append((min(a, b), max(a, b)))
        items = [items[0], items[-1], *items[1:-1]]
    return out


def _request(cg: ColumnGeneration, plan: Plan, free: tuple[int, ...], max_inner: int,
             deadline: Callable[[], bool], near: int = 0,
             stall: float | None = None) -> Request | None:
    """Re-price the UAVs ``free`` of ``plan`` against the others fixed in the master (module
    doc, steps 1-2); the integer master's request, or None when the restricted master has
    no optimum. Besides the positive columns of the restricted master, up to ``near`` more
    paths of the pool join the candidates: those of highest reduced cost at its duals;
    ``stall`` ends the re-optimisation on a stall (:meth:`ColumnGeneration.reoptimise`).
    When ``deadline`` ends the re-optimisation, the request has the positive columns of its
    last master solve (not those of the last pricing): the integer master cannot do worse
    than the plan with them (its hint), where a request given up left the time to the end
    of the solve idle."""
    master = cg.master
    others = plan_columns(inst=cg.inst, plan=plan, skip=free)
    idx = master.add_columns(others)
    # The freed UAVs' own sorties, with the plan's service, keep the plan itself a point of
    # the restricted master: without them, freeing a UAV that relays the others' data left
    # the Ω-capacity rows infeasible (the other UAVs' data made, no radio time to send it).
    master.add_columns(plan_columns(inst=cg.inst, plan=plan,
                                    skip=[d for d in range(plan.n_uavs) if d not in free]))
    try:
        for j, c in Counter(idx).items():
            master.set_lower(j, float(c), dual=True)
        sol = cg.reoptimise("lns", max_inner, deadline, stall)
    finally:
        master.clear_lower()
    if sol is None or sol.status != "optimal":
        return None
    fixed = set(idx)
    cand = {path_key(master.pool.sorties[j]): master.pool.sorties[j]
            for j, v in enumerate(sol.x) if v > 1e-9 and j not in fixed}
    if near > 0:
        rc = master.pool.reduced_costs(sol.duals())
        wanted = len(cand) + near
        for j in np.argsort(-rc, kind="stable"):
            if len(cand) >= wanted:
                break
            if int(j) not in fixed:
                cand.setdefault(path_key(master.pool.sorties[j]), master.pool.sorties[j])
    cls_index = {c.name: i for i, c in enumerate(plan.classes)}
    hint = [(s, cls_index.get(plan.uavs[d].uav_class or "", 0))
            for d in free for s in plan.uavs[d].sorties if s.path]
    return (list(cand.values()) + [s for s, _ in hint], [c.sortie for c in others],
            [c.uav_class for c in others], [s for s, _ in hint], [c for _, c in hint])


def rebase(request: Request, before: Plan, after: Plan, free: tuple[int, ...]) -> Request | None:
    """``request``, made for the UAVs ``free`` of ``before``, for the plan ``after``.

    Its candidates stay; the required sorties become ``after``'s with those the freed UAVs fly
    in ``before`` taken out (by class and path), and these are the hint, as before. Valid for
    any ``after`` (the integer master's rows hold whatever the candidates are); useful when
    ``after`` is ``before`` with other UAVs' sorties changed, as in a pipelined pass. None when
    ``after`` no longer flies one of the freed sorties.
    """
    if after is before:
        return request
    left: Counter[tuple[int, tuple[object, ...]]] = Counter()
    before_index = {k.name: i for i, k in enumerate(before.classes)}
    for d in free:
        u = before.uavs[d]
        c = before_index.get(u.uav_class or "", 0)
        left.update((c, path_key(s)) for s in u.sorties if s.path)
    cls_index = {k.name: i for i, k in enumerate(after.classes)}
    required: list[Sortie] = []
    req_cls: list[int] = []
    for u in after.uavs:
        c = cls_index.get(u.uav_class or "", 0)
        for s in u.sorties:
            if not s.path:
                continue
            key = (c, path_key(s))
            if left[key] > 0:
                left[key] -= 1
            else:
                required.append(s)
                req_cls.append(c)
    if any(v > 0 for v in left.values()):
        return None
    return request[0], required, req_cls, request[3], request[4]


def _levels(inst: Instance, plan: Plan) -> tuple[float, float, np.ndarray]:
    """``(J, θ, σ)`` of ``plan`` from one check: σ of every (window, zone) pair with demand."""
    rep = check(inst, plan)
    return rep.objective, rep.theta, rep.satisfaction[~np.isnan(rep.satisfaction)]


#: The orders a single pass may free the UAVs in (``improve(order=…)``).
ORDERS = ("index", "most_dependents", "fewest_dependents")


def _check_order(how: str) -> None:
    if how not in ORDERS:
        raise ValueError(f"order must be one of {', '.join(ORDERS)}, not {how!r}")


def dependents(inst: Instance, plan: Plan) -> list[int]:
    """Per UAV of ``plan``, its dependent (window, zone) pairs: those whose σ would fall below
    θ without that UAV's service, the others' unchanged (on the plateau at zero, where no σ
    can fall below θ, the pairs it alone serves). The plan need not be feasible: only its
    service counts."""
    rep = check(inst, plan)
    sigma = rep.satisfaction
    out = []
    for d in range(plan.n_uavs):
        without = check(inst, replace(plan, service=tuple(s for s in plan.service
                                                          if s.uav != d))).satisfaction
        with np.errstate(invalid="ignore"):        # (NaN: a pair without demand)
            lost = without < rep.theta - 1e-9 if rep.theta > ZERO_THETA else \
                (sigma > ZERO_THETA) & (without <= ZERO_THETA)
        out.append(int(lost.sum()))
    return out


def uav_order(inst: Instance, plan: Plan, how: str = "index") -> list[int]:
    """The UAVs of ``plan`` in the order a single pass frees them: ``index`` (0, 1, …),
    ``most_dependents`` or ``fewest_dependents`` (by :func:`dependents`; ties by index).

    The order matters where a pass does not end in its time share: on sf-large with 15 UAVs a
    300 s solve has time for 6-11 steps.
    """
    _check_order(how)
    if how == "index":
        return list(range(plan.n_uavs))
    dep = dependents(inst, plan)
    sign = -1 if how == "most_dependents" else 1
    return sorted(range(plan.n_uavs), key=lambda d: (sign * dep[d], d))


def _score(objective: float, sigma: np.ndarray, level: float) -> float:
    """J plus ``LIFT_WEIGHT`` times the mean of ``min(σ_p, level)`` over the pairs: the
    objective of :func:`formulations.repair.repair` with ``floor=(level, LIFT_WEIGHT)``."""
    if not sigma.size:
        return objective
    return objective + LIFT_WEIGHT * float(np.minimum(sigma, level).mean())


def improve(cg: ColumnGeneration, plan: Plan, objective: float,
            solve_paths: Callable[..., Outcome], *, deadline: Callable[[], bool],
            rounds: int = 1, max_inner: int = 50, remaining: Callable[[], float] | None = None,
            first_step: float = 0.0, launch: Callable[..., Pending] | None = None,
            pairs: bool = True, lift: float | None = None, near: int = 0,
            ahead: Callable[..., Pending] | None = None, zero_level: float | None = None,
            stall: float | None = None,
            restarts: Sequence[tuple[Plan, float]] = (),
            on_improve: Callable[[Plan, float], None] | None = None,
            order: str = "index",
            arrivals: Callable[[], tuple[Plan, float] | None] | None = None
            ) -> tuple[Plan, float, dict[str, Any]]:
    """Fix-and-reprice every UAV of ``plan`` in turn (module doc).

    Parameters
    ----------
    cg
        The column generation (its master gets the plan's columns and temporary fixings).
    plan, objective
        The incumbent and its checked J.
    solve_paths
        ``(candidates, required, required_classes, hint, hint_classes) -> (plan, J)``: the
        integer master, returning a checked plan and its J, or ``(None, None)``; with ``lift``
        it is also passed ``floor=(level, LIFT_WEIGHT)`` (:func:`formulations.repair.repair`).
    deadline
        True when the time share of the re-pricings is used: no step starts after it, and a
        re-pricing it ends midway still goes to the integer master, so ``solve_paths`` may
        be called after it and must keep to the time its caller has left (unless less than
        :data:`MIN_SEARCH_S` of ``remaining`` is left; a pipelined pass drops such a
        re-pricing instead).
    remaining
        Seconds left for the steps: a step is not started when the previous one took longer
        and less than :data:`MIN_STEP_S` is left (one step is a column generation and an
        integer master per UAV).
    first_step
        The time expected of the first step (e.g. the integer master's).
    rounds
        Single-UAV passes in a row (a pass that gains less than :data:`MIN_GAIN` of J ends
        them early), and passes over the pairs of UAVs in all.
    pairs
        Free two UAVs at once when single UAVs no longer improve J (module doc).
    lift
        None: a step's plan replaces the current one when its J is higher. Else passes with
        moves on a plateau of θ come between the single passes and the pairs (module doc):
        their integer masters also reward lifting the (window, zone) pairs towards
        ``θ·(1 + lift)``, and a plan replaces the current one when its θ does not fall and
        that score rises; the best J seen is returned.
    near
        Up to this many more candidates per step: the pool's paths of highest reduced cost at
        the restricted master's duals, beside its positive columns.
    launch
        The same integer master started elsewhere (another process, another random seed),
        returning a :class:`Pending`. Given, each step's integer master runs twice at once,
        through ``launch`` and through ``solve_paths``, and the better plan is kept (the
        integer masters often end at their 10 s limit on sf-small). Measured on sf-small, the
        two searches found the same J at nearly every step, so :func:`decomp.solve` passes
        one only with ``SolveParams.lns_second_search``. (Two UAVs' steps at once, each
        against the same incumbent, lost more than they gained: sf-small 9 ended at 0.6295 in
        two runs against 0.6368 one step at a time.)

    ahead
        The integer master started elsewhere (another process), like ``launch`` but instead
        of ``solve_paths``. Given, the single passes are pipelined (module doc): UAV d + 1 is
        re-priced while UAV d's integer master searches, and its request is then rebased on
        the plan that step left (:func:`rebase`). Not with ``launch``.
    zero_level
        None, or the level of the moves on the plateau at θ = 0 (module doc): while the
        current plan's θ is 0, every step (single UAVs and pairs, never pipelined) is a move
        on a plateau towards this level, whatever ``lift`` is.
    stall
        None, or end each re-pricing once its master's value rose by at most this fraction
        of its rise so far over the last iterations (:meth:`ColumnGeneration.reoptimise`);
        ``max_inner`` still caps it.
    restarts
        Other checked plans and their J (e.g. the other phases' plans, best first): when the
        passes end at a local optimum with time left (or have used their ``rounds`` of
        pairs), they start again from the next of them (the best J seen is kept).
    on_improve
        Called with the plan and its J each time the best J seen rises (e.g. to report
        progress while the search goes on); the search does not wait for anything it does.
    order
        The order a single pass frees the UAVs in (:func:`uav_order`), fixed at the start of
        each pass from the plan it starts from. ``index`` here; :func:`decomp.solve.solve`
        passes ``SolveParams.lns_order``, ``fewest_dependents`` by default.
    arrivals
        Asked before each step (not within a pipelined pass) for a checked plan and its J
        found elsewhere meanwhile (e.g. by a concurrent integer master still searching), or
        None: one above the best J seen becomes the current plan, and the single passes
        start again from it.

    Returns
    -------
    tuple
        The best plan, its J and counts: ``tried`` (steps: single UAVs or pairs re-optimised),
        ``improved`` (of them, those that raised the best J), with ``restarts``
        ``restarted`` (the start plans taken after local optima), with ``arrivals``
        ``adopted`` (the plans taken from it) and, with ``lift`` or
        ``zero_level``, ``lifted``
        (those that moved the current plan without raising the best J); ``interrupted``
        (True) when Ctrl-C ended the search: the plan is then the best one found before.
    """
    inst = cg.inst
    if lift is not None and lift < 0:
        raise ValueError(f"lift must be None or >= 0, not {lift!r}")
    if stall is not None and not stall >= 0:
        raise ValueError(f"stall must be None or >= 0, not {stall!r}")
    if zero_level is not None and not zero_level > 0:
        raise ValueError(f"zero_level must be None or > 0, not {zero_level!r}")
    if ahead is not None and launch is not None:
        raise ValueError("ahead and launch both use the other core: pass one of them")
    _check_order(order)
    run = _Passes(cg, inst, plan, objective, solve_paths, deadline=deadline, rounds=rounds,
                  max_inner=max_inner, remaining=remaining, step=first_step, launch=launch,
                  pairs=pairs, lift=lift, near=near, ahead=ahead, zero_level=zero_level,
                  stall=stall, with_restarts=bool(restarts), on_improve=on_improve,
                  order=order, arrivals=arrivals)
    others = list(restarts)
    try:
        while run.search() and others and not deadline() and not run.short_of_time():
            # a local optimum with time left: the same passes from the next start plan
            run.plan, run.current = others.pop(0)
            run.stage = "single"
            run.restarted += 1
            log.info("fix-and-reprice: a local optimum (best J %.6f); again from a plan with "
                     "J %.6f", run.best, run.current)
    except KeyboardInterrupt:     # Ctrl-C: the best plan so far, and say so
        return run.best_plan, run.best, {**run.counts(), "interrupted": True}
    return run.best_plan, run.best, run.counts()


@dataclass
class _Passes:
    """The state of one :func:`improve`: the current plan the steps start from, the best seen,
    the stage of the passes and the counts (the arguments are :func:`improve`'s)."""

    cg: ColumnGeneration
    inst: Instance
    plan: Plan                     # the plan the steps start from
    current: float                 # its J
    solve_paths: Callable[..., Outcome]
    deadline: Callable[[], bool]
    rounds: int
    max_inner: int
    remaining: Callable[[], float] | None
    step: float                    # seconds the last step took
    launch: Callable[..., Pending] | None
    pairs: bool
    lift: float | None
    near: int
    ahead: Callable[..., Pending] | None
    zero_level: float | None
    stall: float | None
    with_restarts: bool
    on_improve: Callable[[Plan, float], None] | None = None
    order: str = "index"
    arrivals: Callable[[], tuple[Plan, float] | None] | None = None
    # "single": one free UAV per step; "lift": the same, with moves on a plateau; "pairs"
    stage: str = "single"
    tried: int = 0
    improved: int = 0
    lifted: int = 0
    restarted: int = 0
    adopted: int = 0
    best_plan: Plan = field(init=False)
    best: float = field(init=False)

    def __post_init__(self) -> None:
        self.best_plan, self.best = self.plan, self.current

    def counts(self) -> dict[str, Any]:
        out = {"tried": self.tried, "improved": self.improved}
        if self.with_restarts:
            out["restarted"] = self.restarted
        if self.arrivals is not None:
            out["adopted"] = self.adopted
        if self.lift is None and self.zero_level is None:
            return out
        return {**out, "lifted": self.lifted}

    def short_of_time(self) -> bool:
        """Less time left than the last step took (before the first, the one expected) and
        than :data:`MIN_STEP_S`."""
        return self.remaining is not None and self.remaining() < min(self.step, MIN_STEP_S)

    def on_zero(self) -> bool:
        return self.zero_level is not None and _levels(self.inst, self.plan)[1] <= ZERO_THETA

    def moved(self, gain: float) -> bool:
        return gain > 1e-9 and gain >= MIN_GAIN * self.best

    def request(self, plan: Plan, free: tuple[int, ...]) -> Request | None:
        return _request(self.cg, plan, free, self.max_inner, self.deadline, self.near,
                        self.stall)

    def settle(self, outcomes: list[Outcome], lifting: bool, theta: float, score: float,
               level: float) -> tuple[float, float]:
        """Take a step's plans: the best J seen, and the move of the current plan; the gains
        (of the current plan's J or score, of the best J)."""
        moves = []
        before = self.best
        for p, j in outcomes:
            if p is None or j is None:
                continue
            if j > self.best + 1e-9:   # kept even when it does not become the current plan
                self.best_plan, self.best = p, j
            if not lifting:
                if j > self.current + 1e-9:
                    moves.append((j, j, p))
                continue
            j_p, th, sigma = _levels(self.inst, p)
            sc = _score(j_p, sigma, level)
            if th >= theta - 1e-9 and sc > score + 1e-9:
                moves.append((sc, j, p))
                log.debug("fix-and-reprice: a move on a plateau, θ %.6f, score %.6f -> %.6f, "
                          "%d of %d pairs below the level %.4f", th, score, sc,
                          int((sigma < level - 1e-9).sum()), sigma.size, level)
        if self.best > before:
            self.improved += 1
            if self.on_improve is not None:
                self.on_improve(self.best_plan, self.best)
        gain = 0.0
        if moves:
            sc, j, p = max(moves, key=lambda m_: m_[0])
            gain = sc - score if lifting else j - self.current
            if lifting and p is not self.best_plan:
                self.lifted += 1
            self.plan, self.current = p, j
        return gain, self.best - before

    def pipelined_pass(self) -> tuple[float, float, bool]:
        """A single pass with ``ahead``: the next UAV in the pass's order is re-priced while
        the last one's integer master searches elsewhere; its request is then rebased on the
        plan that step left. The gains, and whether the deadline ended the pass."""
        assert self.ahead is not None
        gain = best_gain = 0.0
        pending: tuple[Pending, float] | None = None
        stopped = False

        def collect() -> None:
            """Wait for the step elsewhere and take its plan."""
            nonlocal pending, gain, best_gain
            if pending is not None:
                g, bg = self.settle([pending[0].result()], False, 0.0, 0.0, 0.0)
                gain, best_gain = gain + g, best_gain + bg
                self.step = time.perf_counter() - pending[1]
                pending = None

        try:
            for d in uav_order(self.inst, self.plan, self.order):
                if self.deadline() or self.short_of_time():
                    stopped = True
                    break
                base = self.plan
                request = self.request(base, (d,))
                collect()
                if request is None or self.deadline():
                    continue       # (not measured pipelined: dropped, as before)
                rebased = rebase(request, base, self.plan, (d,))
                if rebased is None:        # the step before changed this UAV's sorties: again
                    rebased = self.request(self.plan, (d,))
                    if rebased is None or self.deadline():
                        continue
                self.tried += 1
                pending = (self.ahead(*rebased), time.perf_counter())
            collect()
        finally:
            if pending is not None:     # (Ctrl-C: stop the search elsewhere too)
                pending[0].cancel()
        return gain, best_gain, stopped

    def one_step(self, group: tuple[int, ...], lifting: bool) -> tuple[float, float] | None:
        """Free the UAVs ``group`` of the current plan and take the integer master's plan
        (with a second search through ``launch``); the gains, or None when the restricted
        master had no optimum or the re-pricing left less than :data:`MIN_SEARCH_S` (a
        re-pricing the deadline ended midway still gives its columns: :func:`_request`)."""
        t_step = time.perf_counter()
        request = self.request(self.plan, group)
        if request is None or (self.remaining is not None
                               and self.remaining() < MIN_SEARCH_S):
            return None
        self.tried += 1
        level = theta = score = 0.0
        extra: dict[str, Any] = {}
        moving = lifting
        if lifting or self.zero_level is not None:
            j_cur, theta, sigma = _levels(self.inst, self.plan)
            if self.zero_level is not None and theta <= ZERO_THETA:
                moving, level = True, self.zero_level
            else:
                level = theta * (1.0 + float(self.lift or 0.0))
            if moving:
                score = _score(j_cur, sigma, level)
                extra = {"floor": (level, LIFT_WEIGHT)}
        pending = None if self.launch is None else self.launch(*request, **extra)
        try:
            outcomes = [self.solve_paths(*request, **extra)]
            if pending is not None:
                outcomes.append(pending.result())
        finally:
            if pending is not None:
                pending.cancel()       # (a no-op once its result is in)
        gains = self.settle(outcomes, moving, theta, score, level)
        self.step = time.perf_counter() - t_step
        return gains

    def adopt(self) -> bool:
        """Whether a plan from ``arrivals`` above the best J seen became the current one
        (the single passes then start again from it)."""
        got = None if self.arrivals is None else self.arrivals()
        if got is None or got[1] <= self.best + 1e-12:
            return False
        self.plan, self.current = got
        self.best_plan, self.best = got
        self.stage = "single"
        self.adopted += 1
        log.info("fix-and-reprice: from here on from a plan found elsewhere (J %.6f)", got[1])
        return True

    def search(self) -> bool:
        """The passes (module doc), until the deadline (False) or a local optimum (True)."""
        passes = cycles = 0
        while True:
            if self.adopt():
                passes = cycles = 0
            lifting = self.lift is not None and self.stage == "lift"
            if self.stage == "single" and self.ahead is not None and not self.on_zero():
                gain, best_gain, stopped = self.pipelined_pass()
                if stopped:
                    return False
            else:
                groups: list[tuple[int, ...]] = list(round_robin(self.plan.n_uavs)) \
                    if self.stage == "pairs" else \
                    [(d,) for d in uav_order(self.inst, self.plan, self.order)]
                gain = best_gain = 0.0
                adopted = False
                for group in groups:
                    if self.deadline() or self.short_of_time():
                        return False
                    if self.adopt():
                        adopted = True
                        break
                    gains = self.one_step(group, lifting)
                    if gains is None:
                        continue          # (past the deadline the loop ends at the next step)
                    gain, best_gain = gain + gains[0], best_gain + gains[1]
                    if self.stage == "pairs" and self.moved(gain):
                        break             # a pair moved the plan: single UAVs again
                if adopted:
                    passes = cycles = 0
                    continue
            passes += 1
            if self.stage == "pairs":
                cycles += 1
                if not self.moved(gain) or cycles >= self.rounds:
                    return True
                self.stage, passes = "single", 0
            elif lifting and self.moved(best_gain):
                self.stage, passes = "single", 0       # off the plateau: plain steps again
            elif self.moved(gain) and passes < self.rounds:
                continue
            else:
                self.stage = "lift" if self.stage == "single" and self.lift is not None \
                    else "pairs"
                passes = 0
                if self.stage == "pairs" and (not self.pairs or self.plan.n_uavs < 2):
                    return True                   # no pairs to try: done


__all__ = ["LIFT_WEIGHT", "MIN_GAIN", "MIN_SEARCH_S", "MIN_STEP_S", "ORDERS",
           "ZERO_THETA", "Outcome", "Pending", "Request", "dependents", "improve",
           "plan_columns", "rebase", "round_robin", "uav_order"]
