"""One call from an instance to a checked plan and a proven bound: column generation, an
integer master over its pool, then branch-and-price.

:func:`solve` runs, each phase with its own share of the time limit:

1. **start**: the constructive plan (:func:`formulations.greedy.greedy_plan`), checked; it is the
   incumbent and its sorties go to the integer master;
2. **root column generation** (:class:`~decomp.generation.ColumnGeneration`): phase one until
   every delivery is covered, then the master LP with heuristic and exact pricing and Wentges
   smoothing, until no sortie improves, a stopping criterion fires or its time share is used;
   every exact pricing round gives a valid upper bound on J;
3. **dive** (:func:`decomp.dive.dive`): integer-friendly columns;
4. **integer master** (:func:`formulations.repair.repair`): integer sortie paths from the pool
   with service, offload and relay re-optimised exactly (MODEL 3.8-3.12);
5. **branch-and-price** (:class:`~decomp.branching.BranchAndPrice`): a best-bound tree over the
   master whose bound replaces the root's, with the integer master at its nodes; with a time
   limit it is left out when its share would hold only a few nodes, and the integer master
   gets that share;
6. **fix-and-reprice** (:func:`decomp.lns.improve`) in the time left.

From the end of the root to the end of the tree's share, on a machine with two or more cores, a
**concurrent integer master** (:class:`formulations.background.BackgroundRepair`) searches the
root LP's paths in a second process; its plan replaces the incumbent when it is better.

The plan is run through the checker; J is the checker's. The gap is proven against the least
upper bound (the root's, then the tree's), and the result is called ``optimal`` only when that
gap closes. Ctrl-C stops the current phase and returns the best plan
and bound so far.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import time
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from formulations.background import BackgroundRepair
from formulations.check import CheckReport, check
from formulations.greedy import greedy_plan
from formulations.heuristic import heuristic
from formulations.insertion import SETTINGS
from formulations.plan import Plan, Sortie, UavClass, UavSchedule
from formulations.repair import RepairResult, path_key, repair
from formulations.repair_model import theta_zero_threshold
from formulations.route_graph import RouteGraph
from instances import InputError, Instance

from .branching import BranchAndPrice, TreeResult
from .dive import DiveResult, dive
from .fleet import POLICIES, Fleet, as_fixed, both_class_size, plan_sorties, policy_setup
from .generation import ColumnGeneration, Iteration, Pricer, default_pricer
from .lns import LIFT_WEIGHT, MIN_SEARCH_S, ZERO_THETA, Outcome, improve
from .master import MasterLP
from .params import SolveParams
from .result import GAP_CLOSED, Incumbent, Result
from .stop import Progress, StoppingCriterion, relative_gap

log = logging.getLogger("uavdecomp")

#: SCIP parameters of the concurrent integer master (:attr:`SolveParams.concurrent`). Without
#: root cuts, SCIP reached its first plans sooner on sf-small's root pool with 9 UAVs (J 0.5431
#: and 0.5472 in 15 and 20 s, against 0.3593 and 0.4392 with five rounds), though not with 6
#: (0.3096 against 0.3633 in 30 s): a second search unlike the first (docs/benchmarks.md).
CONCURRENT_PARAMS: dict[str, Any] = {"separating/maxroundsroot": 0}

#: SCIP parameters of the integer master's twin (:attr:`SolveParams.integer_twin`), beside
#: the in-process master's own: a different search of the same selection.
TWIN_PARAMS: dict[str, Any] = {**CONCURRENT_PARAMS, "randomization/randomseedshift": 1}

#: Seconds the twin has to write its plan once asked for it (SCIP stops after its current LP).
TWIN_GRACE_S = 3.0

#: A tree left out beside the concurrent integer master gives its share to fix-and-reprice
#: when that share holds this many of its small integer masters (``lns_repair_s`` each, or
#: ``lns_step_share`` of the time limit when that is less; with the default shares the
#: second never decides it, since bp_share < 3 × lns_step_share). With 2, 30 s and 60 s
#: solves too give it to fix-and-reprice: on sf-small at 30 s that was level in 12–16 runs
#: of each with 3 and 9 UAVs (docs/benchmarks.md, "Fix-and-reprice after the tree's share
#: at 30 s"). With at most 3 UAVs it is 2, together with the rule that asks the concurrent
#: master for its plan with θ > 0 at once (:func:`lns_min_steps`).
LNS_MIN_UAVS = 3


#: In a fleet of at most :data:`SMALL_FLEET_UAVS` UAVs the share needs only this many steps
#: (:func:`lns_min_steps`).
SMALL_FLEET_STEPS = 2
SMALL_FLEET_UAVS = 3


def lns_min_steps(n_uavs: int) -> int:
    """The steps of fix-and-reprice that a left-out tree's share must hold to go to it:
    :data:`LNS_MIN_UAVS`, and :data:`SMALL_FLEET_STEPS` (2) with at most
    :data:`SMALL_FLEET_UAVS` (3) UAVs, so at 30 s and 60 s too: with 3 UAVs on sf-small the
    in-process integer master that the share went to found nothing, and fix-and-reprice
    with it raised the median J at 30 s from 0.1056 to 0.1093 (docs/benchmarks.md, "The
    concurrent master's plan with θ > 0 handed on at once")."""
    return SMALL_FLEET_STEPS if int(n_uavs) <= SMALL_FLEET_UAVS else LNS_MIN_UAVS


#: The concurrent master searches on beside fix-and-reprice
#: (:attr:`SolveParams.concurrent_into_lns`) only when its latest plan is at most this many
#: of fix-and-reprice's steps old.
INTO_LNS_QUIET_STEPS = 1.0

#: SCIP parameters of fix-and-reprice's second search of each integer master (another seed).
LNS_SECOND_PARAMS: dict[str, Any] = {"randomization/randomseedshift": 1}

#: A tree stopped for fix-and-reprice resumes when that leaves at least this many seconds,
#: or time for :data:`RESUME_MIN_NODES` nodes at the tree's pace so far when that is less.
RESUME_MIN_S = 10.0

#: Nodes at the tree's pace that are worth resuming it for: on sf-micro with 2 UAVs a node
#: takes about 0.13 s, and 9.6 s of 60 were left idle below RESUME_MIN_S; on sf-small and
#: sf-large a node takes seconds, and RESUME_MIN_S decides.
RESUME_MIN_NODES = 20


def _rens(nodes: int | None) -> dict[str, Any]:
    """SCIP's parameter for a node limit on its RENS heuristic (none for None)."""
    return {} if nodes is None else {"heuristics/rens/maxnodes": nodes}


def _status(r: RepairResult) -> str:
    """An integer master's status for the log: its selection's beside its completion's when
    it had two stages."""
    sel = r.meta.get("selection_status")
    return r.status if sel is None else f"selection {sel}, completion {r.status}"


def _distinct_paths(sorties: Sequence[Sortie], idx: Iterable[int]) -> list[Sortie]:
    """The first sortie of each path among ``sorties[j]`` for ``j`` in ``idx`` (columns that
    differ only in their service are one path: the integer master re-optimises it)."""
    out: dict[tuple[object, ...], Sortie] = {}
    for j in idx:
        out.setdefault(path_key(sorties[j]), sorties[j])
    return list(out.values())


def _agreeing(inst: Instance, plan: Plan | None, objective: float | None
              ) -> tuple[Plan | None, CheckReport | None]:
    """``plan`` and its report when the checker accepts it with the MILP's own J (else None)."""
    plan_, rep_ = _checked(inst, plan)
    if plan_ is None or rep_ is None or objective is None or \
            abs(rep_.objective - objective) > 1e-6:
        return None, None
    return plan_, rep_


class ChildSearches:
    """The searches a solve runs in child processes, for the pricing's threads: one while any
    of them runs (it has the other core), else ``threads`` (:attr:`SolveParams.pricing_threads`).
    """

    def __init__(self, threads: int | None) -> None:
        self.threads = threads
        self._running: list[BackgroundRepair] = []

    def add(self, search: BackgroundRepair) -> None:
        """A search started in a child process."""
        self._running.append(search)

    def pricing_threads(self) -> int | None:
        """The pricing's ``threads`` now."""
        self._running = [c for c in self._running if not c.collected and not c.done()]
        return 1 if self._running else self.threads


def _warm_up() -> float:
    """Compile the default pricing's kernels before the clock starts: the first run after an
    installation takes about 15 s for it, which would otherwise be the root's share of a
    60 s solve (seen on sf-small: phase one alone, no bound). The seconds it took."""
    try:
        from .pricing.fast import warm_up
    except ImportError:  # pragma: no cover - numba missing: the reference needs no compiling
        return 0.0
    secs = warm_up()
    if secs > 2.0:
        log.info("compiled the pricing kernels in %.1f s (the first run after an installation; "
                 "numba caches them for later runs; not counted in the time limit)", secs)
    return secs


def _log_tree(tree: TreeResult, bound: float, seconds: float) -> None:
    """The tree's summary line: the solve's bound and the tree's own (which the tests read)."""
    log.info("branch-and-price: %d nodes, %d open, %d unresolved, bound %.6f (the tree's "
             "%.6f), %s, %.1f s", tree.nodes, tree.open_nodes, tree.unresolved, bound,
             math.inf if tree.bound is None else tree.bound, tree.stopped_by, seconds)


def _checked(inst: Instance, plan: Plan | None) -> tuple[Plan | None, CheckReport | None]:
    if plan is None:
        return None, None
    rep = check(inst, plan)
    return (plan, rep) if rep.feasible else (None, rep)


class _Solve:
    """One solve's state as it goes through the phases (module doc), one method per phase.

    The incumbent (``best_plan``, ``best_rep``, ``source``) and the bound only ever improve;
    ``interrupted`` (Ctrl-C) makes every later phase a no-op, so the result is the best plan
    and bound so far.
    """

    def __init__(self, inst: Instance, n: int, policy: str, fleet: Fleet, p: SolveParams,
                 stop: StoppingCriterion | None, time_limit: float | None,
                 pricer: Pricer | None, callback: Callable[[dict[str, Any]], None] | None,
                 verbose: bool, compile_s: float) -> None:
        self.inst, self.n, self.policy, self.fleet, self.p = inst, n, policy, fleet, p
        self.stop, self.time_limit, self.callback, self.verbose = stop, time_limit, callback, \
            verbose
        self.t0 = time.perf_counter()
        self.timings: dict[str, float] = {"compile": compile_s}
        self.interrupted = False
        self.best_plan: Plan | None = None
        self.best_rep: CheckReport | None = None
        self.source = "none"
        self.incumbents: list[Incumbent] = []     # each rise of the incumbent
        self.children = ChildSearches(p.pricing_threads)
        self.pricer = pricer
        self.master: MasterLP           # built by root()
        self.cg: ColumnGeneration
        # each of fix-and-reprice's integer masters: lns_repair_s, and a share of a time limit
        # (at least the 0.5 s a step's integer master always gets)
        self.step_s = p.lns_repair_s if time_limit is None or p.lns_step_share is None else \
            max(0.5, min(p.lns_repair_s, p.lns_step_share * time_limit))
        self.stopped_by = "converged"
        self.lp_value: float | None = None
        self.converged = False
        self.root_x: dict[int, float] = {}     # the last optimal root LP's positive columns
        self.last_log = -1e9
        self.message = ""
        self.bound: float | None = None
        self.root_paths: dict[tuple[object, ...], float] = defaultdict(float)
        self.int_kwargs: dict[str, Any] = {}
        self.scip_params: dict[str, Any] = {}
        self.bg_params: dict[str, Any] = dict(CONCURRENT_PARAMS)
        self.bg: BackgroundRepair | None = None
        self.bg_end: float | None = None      # the concurrent master's end (s into the solve)
        self.bg_into_lns = False              # it searches on beside fix-and-reprice
        self.twins = 0                          # integer masters' twins run
        self.dres = DiveResult()
        self.skip_bp = self.bp_to_lns = False
        self.n_paths = 0
        self.tree: TreeResult | None = None
        self.bp: BranchAndPrice | None = None
        self.slow: str | None = None         # why the tree stopped early: pace or progress
        self.t_bp = self.bp_end = 0.0
        self.first_node_at: float | None = None
        self.first_bound = math.inf
        self.last_bp = -1e9
        self.resumed = False
        self.lns_info: dict[str, Any] = {"tried": 0, "improved": 0}
        self.plans: dict[float, Plan] = {}   # every checked plan of the phases, by its J
        self.deferred = False           # fix-and-reprice's restarts wait for the resumed tree
        self.resume_stalled = False     # the resumed tree stopped for its progress
        self.lns_starts: set[float] = set()   # J of the plans fix-and-reprice started from
        self.node_bound = math.inf      # the tree's bound after its last node

    # ---------------------------------------------------------------- shared
    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def best_j(self) -> float | None:
        return None if self.best_rep is None or self.best_plan is None \
            else self.best_rep.objective

    def closed(self) -> bool:
        """The gap between the bound and the incumbent is closed."""
        return self.bound is not None and self.best_rep is not None and \
            relative_gap(self.bound, self.best_rep.objective) <= GAP_CLOSED

    def offer(self, plan: Plan | None, rep: CheckReport | None, source: str) -> bool:
        """A checked plan becomes the incumbent when its J is higher (every one is kept for
        fix-and-reprice's restarts)."""
        if plan is None or rep is None:
            return False
        self.plans.setdefault(round(rep.objective, 9), plan)
        if self.best_rep is not None and rep.objective <= self.best_rep.objective + 1e-12:
            return False
        self.take(plan, rep, source)
        return True

    def take(self, plan: Plan, rep: CheckReport, source: str) -> None:
        """The incumbent becomes ``plan``, a checked plan of higher J."""
        self.best_plan, self.best_rep, self.source = plan, rep, source
        self.incumbents.append(Incumbent(self.elapsed(), rep.objective, source))

    def report(self, it: Iteration, force: bool = False) -> None:
        if not force and it.time_s - self.last_log < self.p.log_every_s:
            return
        self.last_log = it.time_s
        bj = self.best_j()
        gap = None if it.upper_bound is None or bj is None else relative_gap(it.upper_bound, bj)
        log.info("cg %4d %-9s columns %6d  lp %s  bound %s  best %s  gap %s  %.1f s",
                 it.iteration, it.phase, it.columns,
                 "-" if it.lp_value is None else f"{it.lp_value:.6f}",
                 "-" if it.upper_bound is None else f"{it.upper_bound:.6f}",
                 "-" if bj is None else f"{bj:.6f}",
                 "-" if gap is None else f"{100 * gap:.3f}%", it.time_s)
        if self.callback is not None:
            self.callback({"iteration": it.iteration, "phase": it.phase, "columns": it.columns,
                           "lp": it.lp_value, "bound": it.upper_bound, "best": bj, "gap": gap,
                           "time_s": it.time_s})

    def phase_event(self, name: str) -> None:
        if self.callback is None:
            return
        bj = self.best_j()
        ub = self.cg.upper_bound
        self.callback({"iteration": len(self.cg.stats), "phase": name,
                       "columns": self.master.n_columns, "lp": None, "bound": ub, "best": bj,
                       "gap": None if ub is None or bj is None else relative_gap(ub, bj),
                       "time_s": self.elapsed()})

    def share_end(self, *shares: float) -> float:
        """The end, in seconds from the start, of the phases with these shares (a time limit
        is set)."""
        assert self.time_limit is not None
        return sum(shares) * self.time_limit

    # ---------------------------------------------------------------- 1. start
    def start(self) -> None:
        """The constructive plan and the insertion heuristic's: the first incumbent."""
        inst, n, p, fleet = self.inst, self.n, self.p, self.fleet
        if p.use_greedy:
            g = greedy_plan(inst, n)
            if fleet.classes is not None:
                g = as_fixed(g, fleet.classes)
            else:
                g = dataclasses.replace(g, policy=self.policy)
            # (the constructive plan may be rejected, e.g. for a missed delivery)
            self.offer(*_checked(inst, g), "greedy")
        # the insertion heuristic flies radio and camera everywhere: a plan for full, and for
        # flexible too (any equipment is allowed there); under fixed, a plan of the
        # radio+camera class alone (the other classes idle); its three settings are cheap
        k_heur = n if fleet.classes is None else both_class_size(fleet.classes)
        if p.use_heuristic and k_heur > 0:
            graph = RouteGraph(inst)      # the three settings share the routes
            for setting in SETTINGS:
                try:
                    h = heuristic(inst, k_heur, setting=setting, graph=graph)
                except KeyboardInterrupt:
                    self.interrupted = True
                    break
                if h.plan is None:
                    continue
                if fleet.classes is None:
                    hplan = dataclasses.replace(h.plan, policy=self.policy)
                else:
                    idle = tuple(UavSchedule(start=int(inst.depots[0]))
                                 for _ in range(n - k_heur))
                    hplan = as_fixed(dataclasses.replace(h.plan, uavs=h.plan.uavs + idle),
                                     fleet.classes)
                self.offer(*_checked(inst, hplan), f"heuristic:{setting}")
        self.timings["start"] = self.elapsed()

    # ---------------------------------------------------------------- 2. root
    def root(self) -> Result | None:
        """The root column generation; the result when the instance is infeasible."""
        p, inst, fleet = self.p, self.inst, self.fleet
        self.master = MasterLP(inst, self.n, n_classes=len(fleet.sizes),
                               class_sizes=fleet.sizes, ferry_loads=fleet.ferry_loads,
                               offload_rows=p.offload_rows == "start")
        if self.time_limit is not None:    # no LP solve of any phase runs past the end
            self.master.deadline = self.t0 + self.time_limit
        cg = self.cg = ColumnGeneration(
            inst, self.master, fleet.equipment_sets, beta=p.beta,
            class_missions=fleet.missions, heuristic_labels=p.heuristic_labels,
            pricer=self.pricer or default_pricer(self.children.pricing_threads),
            clock=self.elapsed, lp_tol=p.lp_tol, max_active=p.max_active)
        lp_deadline = None if self.time_limit is None else p.lp_share * self.time_limit
        uncovered: tuple[int, ...] = ()
        cg.on_iteration = self.report     # progress through the dive and fix-and-reprice too
        if self.interrupted:              # Ctrl-C while the heuristic started the incumbent
            self.stopped_by = "interrupt"
        try:
            while not self.interrupted:
                if lp_deadline is not None and self.elapsed() >= lp_deadline:
                    self.stopped_by = "time_limit"
                    break
                oc = cg.iterate("root")
                if oc.infeasible:
                    self.stopped_by = "infeasible"
                    uncovered = oc.solution.uncovered
                    break
                if oc.failed:
                    self.stopped_by = "lp_error"
                    self.message = f"the master LP ended with status {oc.solution.status}"
                    break
                if oc.solution.status == "optimal":
                    self.root_x = {j: float(v) for j, v in enumerate(oc.solution.x) if v > 1e-9}
                    self.lp_value = oc.solution.objective
                if oc.converged:
                    if p.offload_rows == "converged" and self.master.add_offload_rows():
                        # the LP without them is solved: tighten it and go on (module doc)
                        log.info("root LP %.6f: %d offload rows added", oc.solution.objective,
                                 self.master.n_offload_rows)
                        continue
                    self.converged = True
                    break
                if self.stop is not None and self.stop(Progress(
                        oc.stats.iteration, self.elapsed(), cg.upper_bound, self.best_j(),
                        self.lp_value)):
                    self.stopped_by = "criterion"
                    break
        except KeyboardInterrupt:
            self.interrupted, self.stopped_by = True, "interrupt"
        if cg.stats:
            self.report(cg.stats[-1], force=True)
        self.timings["lp"] = self.elapsed() - self.timings["start"]
        self.bound = cg.upper_bound
        if self.stopped_by == "infeasible":
            self.timings["total"] = self.elapsed()
            names = ", ".join(self.inst.delivery_names[q] for q in uncovered)
            return Result("infeasible", None, None, None, None, None, False, self.stopped_by,
                          "none", None, cg.stats, self.timings,
                          {"columns": self.master.n_columns},
                          f"no sortie can serve delivery {names}: the instance is infeasible "
                          f"with {self.n} UAVs")
        # the root LP's paths: with many candidates the only ones (with the hint's and the
        # start plan's) in the LP the integer master rounds (integer_rounding_root_lp); their
        # root LP values are rounded when that LP is out of time
        for j, v in self.root_x.items():
            self.root_paths[self.master.pool.path_key(j)] += v
        self.int_kwargs = dict(
            gap=p.integer_gap, relay_columns=p.relay_columns, verbose=self.verbose,
            method="cg", policy=self.policy, classes=self.fleet.classes,
            relay=p.integer_relay, rounding=p.integer_rounding,
            rounding_max_free=p.integer_rounding_free, rounding_fallback=self.root_paths,
            stall_s=self.stall_s())
        # SCIP parameters of the integer master and of the concurrent one
        limits = {} if p.integer_node_limit is None else {"limits/nodes": p.integer_node_limit}
        self.scip_params = {**limits, **_rens(p.integer_rens_nodes)}
        self.bg_params = {**CONCURRENT_PARAMS, **limits, **_rens(p.concurrent_rens_nodes)}
        self.twin_params = {**TWIN_PARAMS, **limits, **_rens(p.integer_rens_nodes)}
        return None

    def stall_s(self) -> float | None:
        """The integer masters' stall (:attr:`SolveParams.integer_stall_s`, at most
        ``integer_stall_share`` of the time limit); None without a time limit."""
        p, tl = self.p, self.time_limit
        if tl is None or p.integer_stall_s is None:
            return None
        return p.integer_stall_s if p.integer_stall_share is None else \
            min(p.integer_stall_s, p.integer_stall_share * tl)

    def usable(self) -> bool:
        """The later phases can run: no Ctrl-C, and the master is past phase one."""
        return not self.interrupted and self.master.phase == 2

    # ---------------------------------------------------------------- concurrent master
    def start_concurrent(self) -> None:
        """The integer master over the root LP's paths in a second process."""
        p, tl = self.p, self.time_limit
        if not (p.concurrent and self.usable() and self.root_x
                and (os.cpu_count() or 1) >= 2 and not self.closed()):
            return
        bg_limit = p.integer_time_limit if tl is None else \
            self.share_end(p.lp_share, p.dive_share, p.integer_share, p.bp_share) \
            - self.elapsed()
        root_cand = _distinct_paths(self.master.pool.sorties, sorted(self.root_x))
        if p.concurrent_max_paths is not None and len(root_cand) > p.concurrent_max_paths:
            log.info("no concurrent integer master: %d root paths (more than %d)",
                     len(root_cand), p.concurrent_max_paths)
        elif bg_limit >= p.min_integer_s:
            start_sorties, start_cls = plan_sorties(self.best_plan, self.fleet)
            first = self.first_theta()
            self.bg = BackgroundRepair(self.inst, self.n, root_cand + start_sorties,
                                       hint=start_sorties, hint_classes=start_cls,
                                       time_limit=bg_limit, stop_above=first, progress=True,
                                       **{**self.int_kwargs, "verbose": False,
                                          "params": self.bg_params})
            self.children.add(self.bg)
            self.bg_end = self.elapsed() + bg_limit
            log.info("concurrent integer master: %d root paths in another process, %.0f s%s",
                     len(root_cand), bg_limit,
                     "" if first is None else ", until its first plan with θ > 0")

    def first_theta(self) -> float | None:
        """The concurrent master's ``stop_above`` (:attr:`SolveParams.concurrent_first_theta`):
        the most a plan with θ = 0 can score, while the best plan has θ = 0; else None, and
        None without a time limit (its plan is then taken after the tree only)."""
        if not self.p.concurrent_first_theta or self.time_limit is None:
            return None
        return self.zero_threshold()

    def zero_threshold(self) -> float | None:
        """While the best plan has θ = 0, the most a θ = 0 plan can score in the concurrent
        master's MILP (an objective above it cannot be one); else None."""
        rep = self.best_rep
        if rep is None or rep.theta > ZERO_THETA:
            return None
        return theta_zero_threshold(self.inst, self.int_kwargs.get("floor"))

    def take_background(self, timeout: float | None, poll: bool = False
                        ) -> RepairResult | None:
        """The concurrent integer master's plan, if it has ended (waiting ``timeout`` s);
        its result when it was collected now. Polls between phases only with a time limit:
        without one, its plan is taken at one point (after the tree), so that the result
        does not depend on the machine's speed."""
        bg = self.bg
        if bg is None or bg.collected or (poll and self.time_limit is None):
            return None
        r = bg.result(timeout)
        if not bg.collected:
            return None
        if r is None:
            (log.info if bg.interrupted else log.warning)("%s", bg.error)
            return None
        self.offer_child(r, "concurrent integer master", "concurrent-integer-master",
                         "concurrent", bg.wall_s)
        return r

    def offer_child(self, r: RepairResult, name: str, source: str, event: str,
                    wall_s: float | None) -> None:
        """A child process's integer master result, checked and offered as ``source``."""
        plan_, rep_ = _agreeing(self.inst, r.plan, r.objective)
        if r.plan is not None and plan_ is None:
            log.warning("the %s's plan was discarded: the checker rejected it or its J "
                        "differs from the MILP's", name)
        if self.offer(plan_, rep_, source):
            self.phase_event(event)
        log.info("%s: %s, J %s, %.1f s", name, _status(r),
                 "-" if r.objective is None else f"{r.objective:.6f}", wall_s or 0.0)

    def end_concurrent(self) -> None:
        """The concurrent master ends with the tree's share: fix-and-reprice starts from the
        better of the two plans."""
        if self.bg is None or self.interrupted:
            return
        p, tl, tree = self.p, self.time_limit, self.tree
        closed = self.closed()
        if (self.bp_to_lns or (tree is not None and tree.stopped_by in ("pace", "progress"))) \
                and not closed:
            if self.into_lns():
                self.bg_into_lns = True
                log.info("concurrent integer master: searches on beside fix-and-reprice "
                         "(%.1f s left)", (self.bg_end or 0.0) - self.elapsed())
                self.take_background(0.0, poll=True)
                return
            self.bg.interrupt()        # its plan so far: fix-and-reprice needs it now
        try:
            self.take_background(0.0 if closed else None if tl is None else
                                 max(0.0, tl - p.min_integer_s - self.elapsed()))
        except KeyboardInterrupt:
            self.interrupted = True

    def into_lns(self) -> bool:
        """Whether the concurrent master, not ended, searches on beside fix-and-reprice
        (:attr:`SolveParams.concurrent_into_lns`) instead of being asked for its plan."""
        p, bg = self.p, self.bg
        if p.concurrent_into_lns is None or bg is None or bg.collected or bg.done() or \
                self.bg_end is None or p.lns_rounds == 0 or p.lns_second_search or \
                p.lns_pipeline:
            return False
        if self.bg_end - self.elapsed() > p.concurrent_into_lns * self.step_s:
            return False
        # one with a plan that cannot have θ = 0 (its selection's objective: the exact
        # completion may still fall back) hands it on now when the solve's best has θ = 0:
        # fix-and-reprice from a plan with θ = 0 would wait for it (sf-small with 3 UAVs:
        # its 0.0579 came just before fix-and-reprice started)
        threshold, latest = self.zero_threshold(), bg.latest_objective()
        if threshold is not None and latest is not None and latest > threshold:
            return False
        # one that has stopped finding plans hands on its plan now (sf-small with 3 UAVs,
        # where fix-and-reprice needs the time); one still finding them searches on (9 UAVs),
        # and so does one without a plan yet (it would hand on nothing)
        quiet = bg.since_last_plan()
        return quiet is None or quiet <= INTO_LNS_QUIET_STEPS * self.step_s

    def end_into_lns(self) -> None:
        """A concurrent master left searching beside fix-and-reprice and not collected when
        that ended (a local optimum, or a last step past the master's end): its plan is
        waited for, not thrown away. Until ``min_integer_s`` before the limit when no tree
        would resume (the master ends by itself, its completion can take it past its
        nominal end); else until a second after that end (it started up to a second later),
        and then it is asked for its plan, with the time to the limit to hand it on."""
        bg, tl = self.bg, self.time_limit
        if not self.bg_into_lns or bg is None or bg.collected or self.interrupted or \
                tl is None or self.closed():
            return
        try:
            end = tl - self.p.min_integer_s
            if self.tree_resumes():
                end = min(end, (self.bg_end or 0.0) + 1.0)
            self.take_background(max(0.0, end - self.elapsed()))
            if not bg.collected:
                bg.interrupt()
                self.take_background(max(0.0, tl - self.elapsed()))
        except KeyboardInterrupt:
            self.interrupted = True

    def arrival(self) -> tuple[Plan, float] | None:
        """Fix-and-reprice's ``arrivals``: the concurrent master's plan, once it has ended,
        when it is the incumbent (it beat fix-and-reprice's best so far)."""
        r = self.take_background(0.0, poll=True)
        if r is None or self.source != "concurrent-integer-master" or \
                self.best_plan is None or self.best_rep is None:
            return None
        return self.best_plan, self.best_rep.objective

    # ---------------------------------------------------------------- 3. dive
    def dive(self) -> None:
        """Integer-friendly columns, and the dive's integral paths as the integer master's
        hint."""
        p = self.p
        if p.dive and self.usable():
            dive_end = None if self.time_limit is None else self.share_end(p.lp_share,
                                                                            p.dive_share)
            if dive_end is not None and p.dive_max_s is not None:
                dive_end = min(dive_end, self.elapsed() + p.dive_max_s)

            def deadline() -> bool:
                return dive_end is not None and self.elapsed() >= dive_end

            t_dive = self.elapsed()
            try:
                self.dres = dive(self.cg, deadline=deadline, max_steps=p.max_dive_steps,
                                 batch_threshold=p.dive_batch)
            except KeyboardInterrupt:
                self.interrupted = True
            self.timings["dive"] = self.elapsed() - t_dive
            self.phase_event("dive")
            log.info("dive: %d fixings in %d rounds, %s, %d columns, %.1f s", self.dres.steps,
                     self.dres.rounds, "integral" if self.dres.integral else "not integral",
                     self.master.n_columns, self.timings["dive"])
        self.take_background(0.0, poll=True)
        # the dive's first iterations (before any fixing) may have tightened the bound
        self.bound = self.cg.upper_bound

    def plan_tree(self) -> None:
        """Leave the tree out when its share would hold only a few nodes: such a tree cannot
        move a wide gap, and the integer master (or fix-and-reprice) gets its time. A dive
        round, one re-optimisation after bound changes, is the nearest measure of a node's
        cost at hand."""
        p, tl, dres = self.p, self.time_limit, self.dres
        if tl is None or not p.branching or p.bp_min_nodes is None or not dres.rounds:
            return
        expected = p.bp_share * tl / max(1e-9, self.timings["dive"] / dres.rounds)
        self.skip_bp = expected < p.bp_min_nodes
        # its share goes to fix-and-reprice instead when that can try a few UAVs in it beside
        # the concurrent master (the in-process integer master found less than the concurrent
        # one on sf-large with 10 UAVs in every run); without one, the in-process master is
        # the only search from the root paths and needs the time (on sf-large with 15 UAVs at
        # 300 s its 45 s found a plan above the start plan in 3 of 11 runs, 110 s in 4 of 4,
        # and J was 0.4268 against 0.3806 at the median of four runs; docs/benchmarks.md)
        self.bp_to_lns = self.skip_bp and p.lns_rounds > 0 and self.bg is not None and \
            p.bp_share * tl >= lns_min_steps(self.n) * self.step_s
        if self.skip_bp:
            log.info("branch-and-price left out: about %.0f nodes in its share (fewer than "
                     "%d); %s gets its time", expected, p.bp_min_nodes,
                     "fix-and-reprice" if self.bp_to_lns else "the integer master")

    # ---------------------------------------------------------------- 4. integer master
    def integer(self) -> None:
        """The integer master over the pool's root and dive paths and the start plan's."""
        p, tl, dres, fleet = self.p, self.time_limit, self.dres, self.fleet
        if not self.usable():
            self.take_background(0.0, poll=True)
            return
        cand = _distinct_paths(self.master.pool.sorties, sorted(set(self.root_x)
                                                                | dres.positive))
        greedy_sorties, greedy_cls = plan_sorties(self.best_plan, fleet)
        if dres.hint:
            hint, hint_cls = list(dres.hint), list(dres.hint_classes)
        else:
            hint, hint_cls = greedy_sorties, greedy_cls
        lp_paths = None
        if p.integer_rounding_root_lp is not None and len(cand) > p.integer_rounding_root_lp:
            lp_paths = set(self.root_paths) | {(c, *path_key(s)) for s, c in zip(
                hint + greedy_sorties, hint_cls + greedy_cls, strict=True)}
        if tl is None:
            limit = p.integer_time_limit
        else:
            end_int = self.share_end(p.lp_share, p.dive_share, p.integer_share,
                                     p.bp_share if self.skip_bp and not self.bp_to_lns
                                     else 0.0)
            # fix-and-reprice does not start a UAV in less time than the integer master
            # took (capped at its step's limit), nor in less than min_integer_s (where its
            # re-pricings end): when it would not start, its time is the integer master's
            # too, not idle at the end (6 s of 60 on sf-small)
            if self.skip_bp and not self.bp_to_lns and (
                    p.lns_rounds == 0 or tl - end_int
                    < max(p.min_integer_s, min(self.step_s, end_int - self.elapsed()))):
                end_int = tl - p.min_integer_s
            limit = max(p.min_integer_s, end_int - self.elapsed())
            if p.integer_max_s is not None:
                limit = max(p.min_integer_s, min(limit, p.integer_max_s))
        t_int = self.elapsed()
        log.info("integer master: %d candidate paths (%s in the rounding's LP), %.0f s",
                 len(cand), "all" if lp_paths is None else len(lp_paths), limit)
        kwargs = dict(hint=hint, hint_classes=hint_cls, time_limit=limit,
                      rounding_lp_paths=lp_paths, **self.int_kwargs)
        stop_when = self.yielding()
        floor = self.zero_floor()
        if floor is not None:
            kwargs["floor"] = floor
            log.info("integer master: the best plan has theta = 0, so it also lifts the "
                     "pairs towards %.4f", floor[0])
        twin = self.start_twin(cand + greedy_sorties, kwargs)
        try:
            res = repair(self.inst, self.n, cand + greedy_sorties,
                         params=self.scip_params or None, stop_when=stop_when, **kwargs)
        except KeyboardInterrupt:  # pragma: no cover - SCIP normally catches SIGINT itself
            self.interrupted, res = True, None
        if res is not None:
            self.n_paths = res.n_paths
            plan, rep = _checked(self.inst, res.plan)
            if plan is not None and rep is not None and res.objective is not None and \
                    abs(rep.objective - res.objective) > 1e-6:
                self.message = (f"integer master J {res.objective:.9f} differs from the "
                                f"checker's {rep.objective:.9f}: its plan was discarded")
                plan = None
            elif res.plan is not None and plan is None:
                self.message = "the integer master's plan was rejected by the checker"
            self.offer(plan, rep, "integer-master")
            if res.meta.get("interrupted"):
                self.interrupted = True        # Ctrl-C in SCIP's search (SCIP caught it)
        # the twin searches the same MILP: nothing to wait for once it is solved
        sel = None if res is None else res.meta.get("selection_status")
        self.take_twin(twin, t_int + limit, solved=res is not None and res.status == "optimal"
                       and sel in (None, "optimal"))
        self.timings["integer"] = self.elapsed() - t_int
        if res is not None:
            self.phase_event("integer")
            log.info("integer master: %s, J %s, %d paths, %.1f s",
                     _status(res),
                     "-" if res.objective is None else f"{res.objective:.6f}", res.n_paths,
                     self.timings["integer"])
        self.take_background(0.0, poll=True)

    def yielding(self) -> Callable[[float | None], bool] | None:
        """The in-process integer master's ``stop_when`` (:attr:`SolveParams.integer_yields`):
        True once the concurrent master has ended (its plan is then taken, if it was not
        before) with the incumbent, and that plan's J is above the in-process master's
        objective so far. None with ``integer_yields`` off, or without a concurrent master
        or a time limit (without one, the concurrent master's plan is taken after the tree
        only: :meth:`take_background`).
        """
        bg = self.bg
        if not self.p.integer_yields or bg is None or self.time_limit is None:
            return None

        def stop_when(best: float | None) -> bool:
            if not bg.collected:
                if not bg.done():
                    return False
                r = self.take_background(0.0)
                if bg.interrupted or (r is not None and r.meta.get("interrupted")):
                    # nothing but a Ctrl-C stops the concurrent master while this one
                    # searches: it reached this process too, and SCIP may not have seen it
                    self.interrupted = True
                    return True
            bj = self.best_j()
            yielded = self.source == "concurrent-integer-master" and bj is not None and \
                (best is None or bj > best + 1e-9)
            if yielded:
                log.info("integer master: stopped for the concurrent master's plan (J %.6f "
                         "against %s), %.1f s", bj, "-" if best is None else f"{best:.6f}",
                         self.elapsed())
            return yielded
        return stop_when

    def zero_floor(self) -> tuple[float, float] | None:
        """The integer master's ``floor`` while the best plan has θ = 0
        (:attr:`SolveParams.integer_zero_level`), else None."""
        level, rep = self.p.integer_zero_level, self.best_rep
        if level is None or rep is None or self.bound is None or self.bound <= 0 or \
                rep.theta > ZERO_THETA:
            return None
        return (level * self.bound, LIFT_WEIGHT)

    def start_twin(self, sorties: list[Sortie],
                   kwargs: dict[str, Any]) -> BackgroundRepair | None:
        """The integer master's twin in a child process (:attr:`SolveParams.integer_twin`),
        when the second core would idle: no concurrent master was started. One that ended
        early leaves it idle too (on sf-large with 5 UAVs), but a twin then gained nothing
        there (docs/benchmarks.md, "the twin after an early concurrent master")."""
        p = self.p
        if not (p.integer_twin and p.concurrent and self.bg is None
                and (os.cpu_count() or 1) >= 2 and not self.closed()):
            return None
        twin = BackgroundRepair(self.inst, self.n, sorties,
                                **{**kwargs, "verbose": False, "params": self.twin_params})
        self.children.add(twin)
        log.info("integer master's twin: the same %d candidates in another process",
                 len(sorties))
        return twin

    def take_twin(self, twin: BackgroundRepair | None, end: float, solved: bool) -> None:
        """The twin's plan, offered after the in-process master's: it may run to ``end`` (s
        from the start; the in-process master's limit, and at most the time limit) unless
        that master ``solved`` the MILP or Ctrl-C came; then it is asked for its plan so far
        and given a few seconds to write it."""
        if twin is None:
            return
        r: RepairResult | None = None
        try:
            if not (self.interrupted or solved):
                wait_end = end + 1.0           # it started up to a second later
                if self.time_limit is not None:
                    wait_end = min(wait_end, self.time_limit)
                r = twin.result(max(0.0, wait_end - self.elapsed()))
            if not twin.collected:
                twin.interrupt()
                r = twin.result(TWIN_GRACE_S)
        except KeyboardInterrupt:
            # Ctrl-C reached the child too: it writes its best plan so far
            self.interrupted = True
            try:
                r = twin.result(TWIN_GRACE_S)
            except KeyboardInterrupt:
                pass
        if not twin.collected:
            log.info("integer master's twin: stopped without a plan")
        twin.cancel()
        self.twins += 1
        if twin.wall_s is not None:             # set only when its result was collected
            self.timings["twin"] = twin.wall_s
        if r is None:
            if twin.error is not None:
                (log.info if twin.interrupted else log.warning)("twin: %s", twin.error)
            return
        self.offer_child(r, "integer master's twin", "integer-twin", "twin", twin.wall_s)

    # ---------------------------------------------------------------- 5. branch-and-price
    def try_plan(self, pos: Sequence[int]) -> float | None:
        """A tree node's integer master over its LP's positive paths and the incumbent's."""
        p = self.p
        if self.elapsed() >= self.bp_end:
            return None          # (the tree ends at its next check: no search past its end)
        cands = _distinct_paths(self.master.pool.sorties, pos)
        inc, inc_cls = plan_sorties(self.best_plan, self.fleet)
        lim = min(p.node_repair_s, max(MIN_SEARCH_S, self.bp_end - self.elapsed()))
        r = repair(self.inst, self.n, cands + inc, hint=inc, hint_classes=inc_cls,
                   time_limit=lim, relay_columns=p.relay_columns, method="cg",
                   policy=self.policy, classes=self.fleet.classes, relay=p.integer_relay)
        plan_, rep_ = _agreeing(self.inst, r.plan, r.objective)
        self.offer(plan_, rep_, "branch-and-price")
        if r.meta.get("interrupted"):
            raise KeyboardInterrupt   # Ctrl-C in SCIP's search: the tree stops as after one
        return None if rep_ is None else rep_.objective

    def on_node(self, tr: TreeResult) -> None:
        """After each node: the concurrent master's plan, the tree's pace and progress checks
        (module doc of :class:`SolveParams`, ``bp_min_nodes``, ``bp_min_progress``), and a
        throttled progress line."""
        p = self.p
        self.take_background(0.0, poll=True)    # a better incumbent prunes sooner
        if tr.bound is not None:
            self.node_bound = tr.bound
        now = self.elapsed()
        # the tree stops once its measured pace would solve fewer than bp_min_nodes nodes in
        # its share (a check between nodes, after a tenth of the share and three nodes): like
        # a tree left out, it would not move the bound, and fix-and-reprice gets the rest.
        # The first node is left out of the pace: it took 1.9 s where the next ones took
        # about 0.35 s on sf-micro with 2 UAVs
        if self.first_node_at is None:
            self.first_node_at = now
            self.first_bound = math.inf if tr.bound is None else tr.bound
        elif self.time_limit is not None and self.slow is None and tr.nodes >= 3 and \
                now - self.t_bp >= 0.1 * (self.bp_end - self.t_bp):
            # both projections are linear in the time since the first node
            ahead = (self.bp_end - self.first_node_at) / max(1e-9, now - self.first_node_at)
            bj = self.best_j()
            if p.bp_min_nodes is not None and 1 + (tr.nodes - 1) * ahead < p.bp_min_nodes:
                self.slow = "pace"
            elif p.bp_min_progress is not None and bj is not None and \
                    tr.bound is not None and math.isfinite(self.first_bound) and \
                    (self.first_bound - tr.bound) * ahead < p.bp_min_progress * (tr.bound - bj):
                self.slow = "progress"
        if self.elapsed() - self.last_bp < p.log_every_s:
            return
        self.last_bp = self.elapsed()
        bj = self.best_j()
        log.info("b&p nodes %5d  open %5d  bound %.6f  best %s  gap %s  %.1f s", tr.nodes,
                 tr.open_nodes, tr.bound, "-" if bj is None else f"{bj:.6f}",
                 "-" if bj is None or tr.bound is None else
                 f"{100 * relative_gap(tr.bound, bj):.3f}%", self.elapsed())

    def search_tree(self, deadline: Callable[[], bool]) -> TreeResult:
        """Search the tree (on from its open nodes), its bound into ``bound``."""
        assert self.bp is not None and self.bound is not None
        tree_rows = self.p.offload_rows == "tree"
        if tree_rows:
            self.master.set_offload_active(True)
        try:
            tr = self.bp.run(deadline, max_nodes=self.p.bp_node_limit, on_node=self.on_node)
        except KeyboardInterrupt:
            self.interrupted = True
            tr = self.bp.result
            tr.bound = self.bp.bound()
        finally:
            if tree_rows:          # fix-and-reprice's masters bound nothing: without them
                self.master.set_offload_active(False)
        if tr.bound is not None and math.isfinite(tr.bound):
            self.bound = min(self.bound, tr.bound)
        return tr

    def branch(self) -> None:
        """Branch-and-price in its share, unless it is left out or the gap is closed."""
        p = self.p
        if not (p.branching and not self.skip_bp and self.usable() and self.bound is not None
                and not self.closed()):
            return
        self.t_bp = self.elapsed()
        self.bp_end = self.t_bp + p.bp_time_limit if self.time_limit is None else \
            self.share_end(p.lp_share, p.dive_share, p.integer_share, p.bp_share)
        if p.offload_rows == "tree" and self.master.add_offload_rows():
            # a tighter master for the tree's bounds; the tree's root node re-solves it
            log.info("branch-and-price: %d offload rows added", self.master.n_offload_rows)
        self.bp = BranchAndPrice(self.cg, self.bound, self.best_j, self.try_plan,
                                 plan_backoff=p.bp_plan_backoff,
                                 warm_children=p.bp_warm_children,
                                 branch_turns=p.bp_turns)
        tree = self.tree = self.search_tree(
            lambda: self.slow is not None or self.elapsed() >= self.bp_end)
        self.timings["branch"] = self.elapsed() - self.t_bp
        if self.slow == "pace":
            log.info("branch-and-price stopped: %d nodes in %.0f s, fewer than %d in its "
                     "share at this pace; fix-and-reprice gets the rest", tree.nodes,
                     self.timings["branch"], p.bp_min_nodes)
        elif self.slow == "progress":
            log.info("branch-and-price stopped: %d nodes in %.0f s lowered the bound to %.6f, "
                     "less than %.0f%% of the gap in its share at this rate; fix-and-reprice "
                     "gets the rest", tree.nodes, self.timings["branch"], tree.bound,
                     100 * (p.bp_min_progress or 0.0))
        if self.slow is not None:
            tree.stopped_by = self.slow
        self.phase_event("branch")
        _log_tree(tree, self.bound, self.timings["branch"])

    def tree_resumes(self) -> bool:
        """A tree stopped for its pace or progress, or at its share's end, with open nodes,
        which :meth:`resume_tree` would search on (time permitting)."""
        tree = self.tree
        return self.p.bp_resume and self.bp is not None and tree is not None \
            and (self.slow is not None or tree.stopped_by == "time_limit") \
            and self.time_limit is not None and tree.open_nodes > 0

    def resume_tree(self) -> None:
        """Fix-and-reprice ended with time left (no neighbourhood improved J any more): a tree
        stopped for its pace or progress, or at its share's end, goes on from its open nodes,
        its bound still valid (a node limit is the tree's in all: it stays). It resumes when
        the time left holds :data:`RESUME_MIN_S`, or :data:`RESUME_MIN_NODES` nodes at its
        pace so far, and runs nearly to the limit (to ``min_integer_s`` before it when
        restarts of fix-and-reprice wait for it)."""
        p, tl, tree = self.p, self.time_limit, self.tree
        if not (self.tree_resumes() and tl is not None and tree is not None
                and not self.interrupted and self.bound is not None and not self.closed()):
            return
        # the end: before deferred restarts, their integer master's min_integer_s; else the
        # limit, less what the tree may run past its end (checked between its column
        # generation iterations): the half second of a node's integer master and two
        # iterations at the tree's pace so far (~0.01 s on sf-micro, seconds on sf-large),
        # at most min_integer_s
        branch_s = self.timings.get("branch", 0.0)
        it_s = branch_s / max(1, sum(it.phase == "node" for it in self.cg.stats))
        end = tl - (p.min_integer_s if self.deferred
                    else min(p.min_integer_s, MIN_SEARCH_S + 2 * it_s))
        pace = branch_s / max(1, tree.nodes)
        if end - self.elapsed() < min(RESUME_MIN_S, RESUME_MIN_NODES * pace):
            return
        self.resumed = True
        if self.slow is None:
            self.slow = "share"      # (the pace and progress checks are for the tree's share)
        t_re = self.elapsed()
        self.bp_end = end
        log.info("branch-and-price resumed: %.0f s left after fix-and-reprice",
                 self.bp_end - t_re)
        level = p.bp_min_progress      # (branch_s: the tree's time before it resumes)
        stalled = False

        def deadline() -> bool:
            """The end, or (with restarts waiting) a bound that falls too slowly: at the
            tree's own rate so far (the fall of its bound since its first node over all its
            time), it would close less than ``bp_min_progress`` of the gap left in the time
            left. A rate over the whole tree, not the last nodes: a best-first tree's bound
            falls in steps, and the first seconds of a resume said little (sf-micro with 2
            UAVs under ``full`` lost its proof that way)."""
            nonlocal stalled
            now = self.elapsed()
            if now >= self.bp_end:
                return True
            bj = self.best_j()
            if not self.deferred or level is None or bj is None or \
                    not math.isfinite(self.first_bound):
                return False
            rate = (self.first_bound - self.node_bound) / max(1e-9, branch_s + now - t_re)
            stalled = rate * (self.bp_end - now) < level * (self.node_bound - bj)
            return stalled

        self.tree = self.search_tree(deadline)
        if stalled and self.tree.stopped_by == "time_limit":
            self.tree.stopped_by = "progress"
            self.resume_stalled = True
        self.timings["branch"] = self.timings.get("branch", 0.0) + self.elapsed() - t_re
        _log_tree(self.tree, self.bound, self.elapsed() - t_re)

    # ---------------------------------------------------------------- 6. fix-and-reprice
    def alternatives(self) -> list[tuple[Plan, float]]:
        """The other phases' checked plans below the incumbent, best first, at most
        ``lns_restarts`` (fix-and-reprice's start plans after a local optimum)."""
        top = math.inf if self.best_rep is None else round(self.best_rep.objective, 9)
        return [(self.plans[j], j) for j in sorted(self.plans, reverse=True)
                if j < top and j not in self.lns_starts][:self.p.lns_restarts]

    def reprice(self, again: bool = False) -> bool:
        """Fix-and-reprice (:func:`decomp.lns.improve`) from the incumbent in the time left,
        starting again from the other phases' plans at a local optimum (``lns_restarts``);
        when a stopped tree would resume, its restarts wait until the resumed tree's bound
        falls too slowly (:meth:`resume_tree`), and ``again`` runs them then. Whether it
        ran."""
        p, inst, n, fleet = self.p, self.inst, self.n, self.fleet
        if not (p.lns_rounds > 0 and self.usable() and self.best_plan is not None
                and self.best_rep is not None and not self.closed()):
            return False
        end = self.time_limit
        restarts = self.alternatives()
        if again:
            # (at least one step's time: the deferred restarts get what a resume would not)
            if not (self.deferred and end is not None
                    and end - self.elapsed() >= max(self.step_s, p.min_integer_s)):
                return False
            self.deferred = False
            if round(self.best_rep.objective, 9) not in self.lns_starts:
                # the resumed tree found the incumbent: it is searched first
                start, start_j = self.best_plan, self.best_rep.objective
            elif restarts:
                (start, start_j), restarts = restarts[0], restarts[1:]
            else:
                return False
            log.info("fix-and-reprice again, from a plan with J %.6f (the resumed tree's bound "
                     "fell too slowly, or it ended)", start_j)
        else:
            start, start_j = self.best_plan, self.best_rep.objective
            if restarts and self.tree_resumes():
                self.deferred, restarts = True, []
        self.lns_starts.add(round(start_j, 9))
        self.lns_starts.update(round(j, 9) for _, j in restarts)
        t_lns = self.elapsed()
        step_s, children = self.step_s, self.children

        def lns_deadline() -> bool:
            return end is not None and self.elapsed() >= end - p.min_integer_s

        def lns_kwargs(required: list[Sortie], req_cls: list[int], hint: list[Sortie],
                       hint_cls: list[int], floor: tuple[float, float] | None = None
                       ) -> dict[str, Any]:
            lim = step_s if end is None else max(0.5, min(step_s, end - self.elapsed()))
            return {"required": required, "hint": required + hint, "time_limit": lim,
                    "relay_columns": p.lns_relay_columns, "method": "cg",
                    "policy": self.policy, "classes": fleet.classes,
                    "required_classes": req_cls, "hint_classes": req_cls + hint_cls,
                    "floor": floor}

        def outcome(r: RepairResult | None) -> Outcome:
            plan_, rep_ = (None, None) if r is None else _agreeing(inst, r.plan, r.objective)
            return (None, None) if plan_ is None or rep_ is None else (plan_, rep_.objective)

        def improved(plan_: Plan, j_: float) -> None:
            # the incumbent while the search goes on (the progress lines show it; Ctrl-C in
            # the middle of a step keeps it); not one of the plans restarts start from. Checked
            # again for its report (2 ms on sf-large, a dozen times a solve)
            plan_c, rep_ = _checked(inst, plan_)
            if plan_c is None or rep_ is None:
                return
            if self.best_rep is None or rep_.objective > self.best_rep.objective + 1e-12:
                self.take(plan_c, rep_, "fix-and-reprice")
                log.info("fix-and-reprice: J %.6f, %.1f s", rep_.objective, self.elapsed())

        stopped_at: list[Outcome] = []    # the plan of a step that Ctrl-C ended in SCIP

        def solve_paths(cands: list[Sortie], *args: Any, **kw: Any) -> Outcome:
            r = repair(inst, n, cands, **lns_kwargs(*args, **kw))
            if r.meta.get("interrupted"):
                stopped_at.append(outcome(r))
                raise KeyboardInterrupt   # SCIP caught the Ctrl-C: fix-and-reprice stops too
            return outcome(r)

        class Launched:
            """A fix-and-reprice integer master in a child process, with another seed."""

            params: dict[str, Any] | None = LNS_SECOND_PARAMS

            def __init__(self, cands: list[Sortie], *args: Any, **kw: Any) -> None:
                self.bg = BackgroundRepair(inst, n, cands, **lns_kwargs(*args, **kw),
                                           params=self.params)
                children.add(self.bg)

            def result(self) -> Outcome:
                return outcome(self.bg.result(None))

            def cancel(self) -> None:
                self.bg.cancel()

        class Ahead(Launched):
            """The same, pipelined (``improve(ahead=…)``): the step's only search."""

            params = None

        # the second core idles here (the concurrent master has ended); pipelined passes
        # (SolveParams.lns_pipeline) or searching each step's integer master a second time
        # (SolveParams.lns_second_search) can use it: options, not defaults (neither raised
        # J in whole solves)
        two = p.lns_second_search and (os.cpu_count() or 1) >= 2
        pipe = p.lns_pipeline and not two and (os.cpu_count() or 1) >= 2
        bound = self.bound
        assert self.best_plan is not None and self.best_rep is not None
        try:
            new_plan, new_j, info = improve(
                self.cg, start, start_j, solve_paths,
                deadline=lns_deadline, rounds=p.lns_rounds,
                remaining=None if end is None else lambda: end - self.elapsed(),
                first_step=min(step_s, self.timings.get("integer", 0.0)),
                launch=Launched if two else None, pairs=p.lns_pairs, lift=p.lns_lift,
                near=p.lns_near, ahead=Ahead if pipe else None,
                zero_level=None if p.lns_zero_level is None or bound is None or bound <= 0
                else p.lns_zero_level * bound, stall=p.lns_stall, restarts=restarts,
                on_improve=improved, order=p.lns_order,
                arrivals=self.arrival if self.bg_into_lns else None)
            self.interrupted = bool(info.pop("interrupted", False))
            if again:
                info["restarted"] = info.get("restarted", 0) + 1
            for key, v in info.items():
                self.lns_info[key] = self.lns_info.get(key, 0) + v
            for plan_, j_ in stopped_at:
                if plan_ is not None and j_ is not None and j_ > new_j:
                    new_plan, new_j = plan_, j_
            self.lns_starts.add(round(new_j, 9))      # a local optimum (or the deadline's)
            if new_j > self.best_rep.objective + 1e-12:     # (a step Ctrl-C ended in SCIP)
                improved(new_plan, new_j)
            self.phase_event("reprice")
            log.info("fix-and-reprice: %d steps tried, %d improvements, %d moves on a plateau, "
                     "%d restarts, J %.6f, %.1f s", info["tried"], info["improved"],
                     info.get("lifted", 0), info.get("restarted", 0), new_j,
                     self.elapsed() - t_lns)
        except KeyboardInterrupt:
            self.interrupted = True
        self.timings["lns"] = self.timings.get("lns", 0.0) + self.elapsed() - t_lns
        ub = self.cg.upper_bound
        if ub is not None:
            self.bound = ub if self.bound is None else min(self.bound, ub)
        return True

    # ---------------------------------------------------------------- the end
    def result(self) -> Result:
        """Stop the concurrent master and report the best plan and bound."""
        bg, tree = self.bg, self.tree
        if self.interrupted:
            self.message = (self.message + "; " if self.message else "") + \
                "interrupted: best plan and bound so far"
        if bg is not None:
            if self.interrupted:      # Ctrl-C reached the child too: its best plan so far
                try:
                    self.take_background(2.0)
                except KeyboardInterrupt:
                    pass
            if not bg.collected:
                log.info("concurrent integer master: stopped before it ended")
            bg.cancel()
            if bg.wall_s is not None:           # set only when its result was collected
                self.timings["concurrent"] = bg.wall_s
        self.timings["total"] = self.elapsed()
        best_plan, best_rep, bound = self.best_plan, self.best_rep, self.bound
        objective = best_rep.objective if best_plan is not None and best_rep is not None \
            else None
        gap = None if bound is None or objective is None else relative_gap(bound, objective)
        if best_plan is None:
            status = "no_plan"
        elif gap is not None and gap <= GAP_CLOSED:
            status = "optimal"
        else:
            status = "feasible"
        if best_plan is not None:
            best_plan = dataclasses.replace(best_plan, method="cg")
        dres, info = self.dres, self.lns_info
        return Result(status, best_plan, objective, bound, gap,
                      self.lp_value if self.converged else None, self.converged,
                      self.stopped_by, self.source,
                      best_rep if best_plan is not None else None, self.cg.stats, self.timings,
                      {"columns": self.master.n_columns, "paths": self.n_paths,
                       "dive_steps": dres.steps, "dive_rounds": dres.rounds,
                       "bp_skipped": int(self.skip_bp), "bp_to_lns": int(self.bp_to_lns),
                       "concurrent": int(bg is not None), "twin": self.twins,
                       "lns_tried": info["tried"], "lns_improved": info["improved"],
                       "lns_lifted": info.get("lifted", 0),
                       "lns_restarted": info.get("restarted", 0),
                       "lns_adopted": info.get("adopted", 0),
                       "concurrent_into_lns": int(self.bg_into_lns),
                       **({} if tree is None else {
                           "bp_nodes": tree.nodes, "bp_open": tree.open_nodes,
                           "bp_unresolved": tree.unresolved, "bp_complete": tree.complete,
                           "bp_paced": int(self.slow == "pace"),
                           "bp_stalled": int(self.slow == "progress" or self.resume_stalled),
                           "bp_resumed": int(self.resumed)})},
                      self.message, self.incumbents)


def solve(inst: Instance, uavs: int | None = None, *, policy: str = "flexible",
          classes: Sequence[tuple[UavClass, int]] | None = None,
          stop: StoppingCriterion | None = None, time_limit: float | None = None,
          params: SolveParams | None = None, pricer: Pricer | None = None,
          callback: Callable[[dict[str, Any]], None] | None = None,
          verbose: bool = False) -> Result:
    """Plan a mission by column generation and branch-and-price (module doc).

    Parameters
    ----------
    inst
        The instance.
    uavs
        Fleet size (default: the instance's).
    policy
        ``flexible`` (each sortie picks its equipment), ``full`` (radio and camera always) or
        ``fixed`` (equipment classes: one master flow, fleet row and pricing per class).
    classes
        ``fixed``: (class, count) pairs (default: the paper's thirds,
        :func:`formulations.policy.default_classes`).
    stop
        A stopping criterion of the root column generation (:mod:`decomp.stop`), e.g.
        ``GapReached(0.005) | MaxIterations(200)``; by default it runs to convergence.
    time_limit
        Seconds for the whole solve, shared by the phases (:class:`SolveParams`). Compiling
        the pricing kernels first, on the first run after an installation (about 15 s;
        ``Result.timings["compile"]``), is not counted.
    params
        Options (:class:`SolveParams`).
    pricer
        The pricing function (default: compiled when available).
    callback
        Called with a dict per progress line (``iteration``, ``phase``, ``columns``, ``lp``,
        ``bound``, ``best``, ``gap``, ``time_s``).
    verbose
        Show SCIP's log of the integer master.

    Raises
    ------
    InputError
        A fleet size below 1, a negative time limit or an unsupported policy.
    """
    p = params or SolveParams()
    n = inst.default_uavs if uavs is None else int(uavs)
    if n < 1:
        raise InputError("uavs", f"need at least one UAV, got {n}")
    if time_limit is not None and not time_limit >= 0:
        raise InputError("time_limit", f"must be >= 0, got {time_limit}")
    fleet = policy_setup(inst, n, policy, classes)
    compile_s = _warm_up() if pricer is None else 0.0
    run = _Solve(inst, n, policy, fleet, p, stop, time_limit, pricer, callback, verbose,
                 compile_s)
    run.start()
    infeasible = run.root()
    if infeasible is not None:
        return infeasible
    run.start_concurrent()
    run.dive()
    run.plan_tree()
    run.integer()
    run.branch()
    run.end_concurrent()
    run.reprice()
    run.end_into_lns()
    run.resume_tree()
    if run.reprice(again=True):
        run.resume_tree()      # what the restarts leave goes to the tree again
    return run.result()


__all__ = ["POLICIES", "SolveParams", "solve"]
