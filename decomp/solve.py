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
from dataclasses import dataclass
from typing import Any

from formulations.background import BackgroundRepair
from formulations.check import CheckReport, check
from formulations.greedy import greedy_plan
from formulations.heuristic import heuristic
from formulations.insertion import SETTINGS
from formulations.plan import SERVICE_MISSIONS, Plan, Sortie, UavClass, UavSchedule
from formulations.policy import default_classes
from formulations.repair import RepairResult, path_key, repair
from formulations.route_graph import RouteGraph
from instances import InputError, Instance

from .branching import BranchAndPrice, TreeResult
from .dive import DiveResult, dive
from .generation import ColumnGeneration, Iteration, Pricer, default_pricer
from .lns import Outcome, improve
from .master import MasterLP
from .pricing.labeling import ALL_EQUIPMENT_SETS
from .result import GAP_CLOSED, Result
from .stop import Progress, StoppingCriterion, relative_gap

log = logging.getLogger("uavdecomp")

#: Policies column generation supports.
POLICIES = ("flexible", "full", "fixed")

#: SCIP parameters of the concurrent integer master (:attr:`SolveParams.concurrent`). Without
#: root cuts, SCIP reached its first plans sooner on sf-small's root pool with 9 UAVs (J 0.5431
#: and 0.5472 in 15 and 20 s, against 0.3593 and 0.4392 with five rounds), though not with 6
#: (0.3096 against 0.3633 in 30 s): a second search unlike the first (docs/benchmarks.md).
CONCURRENT_PARAMS: dict[str, Any] = {"separating/maxroundsroot": 0}

#: A tree left out beside the concurrent integer master gives its share to fix-and-reprice
#: when that share holds this many of its small integer masters (``lns_repair_s`` each, or
#: ``lns_step_share`` of the time limit when that is less; with the default shares the
#: second never decides it, since bp_share < 3 × lns_step_share).
LNS_MIN_UAVS = 3

#: Without a concurrent integer master too, when the integer master's own share is at least
#: this many seconds (45 s on sf-large at 300 s, where it found 0.3153 and fix-and-reprice
#: took that to 0.4898; at 60 s on sf-small the integer master's 9 s would be too short).
INTEGER_ALONE_S = 30.0

#: SCIP parameters of fix-and-reprice's second search of each integer master (another seed).
LNS_SECOND_PARAMS: dict[str, Any] = {"randomization/randomseedshift": 1}

#: A tree stopped for fix-and-reprice resumes when that leaves at least this many seconds.
RESUME_MIN_S = 10.0


@dataclass(frozen=True)
class SolveParams:
    """Options of :func:`solve` (the defaults are the measured ones, docs/benchmarks.md).

    Attributes
    ----------
    lp_share, dive_share, integer_share, bp_share
        Fractions of ``time_limit`` for the root column generation, the dive, the integer
        master (at least ``min_integer_s``) and branch-and-price; fix-and-reprice gets the
        rest. The dive's share is 0.1: on sf-small its dive ends by itself in 17-29 s of a
        300 s solve, and on sf-large with 15 UAVs the time a longer dive took (75 s, not
        integral) did more in fix-and-reprice (J 0.4051 and 0.4290 against 0.3656-0.3974 at
        300 s; 0.3842 against 0.3633 on sf-small with 6 UAVs at 60 s; docs/benchmarks.md).
    lp_tol
        The root column generation stops once the least bound is within this (relative) of the
        master's value: the LP is solved to that precision (the integrality gap is far larger).
    beta
        Wentges smoothing weight (0: no stabilisation). It slows the root LP (docs/benchmarks.md),
        but changes the dive's path: the end-to-end runs measured used 0.5.
    heuristic_labels
        Labels per node of heuristic pricing (None: always exact).
    max_active
        Sortie columns kept in the master LP (:meth:`MasterLP.purge`: the most negative ones
        leave the LP, never the pool, once it holds 1.5 times as many; None: never). With 3000
        the root on sf-large takes 9-14% less CPU time and the branch-and-price tree on
        sf-micro with 2 UAVs solved its first 340 nodes in 241 s instead of about 570 s
        (docs/benchmarks.md).
    dive
        Run the dive.
    max_dive_steps
        Fixings of the dive.
    dive_batch
        The dive also fixes, in one step, the fractional sorties whose fractional part is at
        least this (None: one per step; :func:`decomp.dive.dive`).
    integer_time_limit
        Seconds for the integer master when the solve has no ``time_limit``.
    min_integer_s
        The integer master always gets at least this.
    integer_stall_s
        With a ``time_limit``, the integer master and the concurrent one stop once SCIP has
        a plan and has not improved it for this many seconds
        (:class:`formulations.scip.StallWatch`); the time goes to the phases after them
        (None: each runs to its share's end). On sf-small with 9 UAVs at 300 s the integer
        master found its last plan at 64 s of its 160 s, and fix-and-reprice was still
        improving J when the time ran out.
    integer_gap
        SCIP's relative gap limit on the integer master (None: 0).
    integer_node_limit
        A deterministic work limit on the integer master (SCIP nodes; with it and a root
        iteration limit the result does not depend on the machine's speed).
    relay_columns
        Relay candidates in the integer master (:func:`formulations.repair.relay_sorties`;
        fix-and-reprice's: ``lns_relay_columns``).
    integer_relay
        ``optimistic`` (default): the integer master selects the sorties with the master's
        optimistic offload, and the selection is completed with the exact relay (:func:`repair`
        with ``relay="optimistic"``); ``exact``: one MILP with the exact relay, whose LP SCIP
        could not solve on sf-small (docs/benchmarks.md). Tree nodes' plans use it too.
    integer_rounding
        The share of the integer master's SCIP time spent first on the rounding of its LP
        relaxation (solved by HiGHS; :func:`formulations.repair.repair`'s ``rounding``; None:
        off). With 1, the whole model is searched only when the rounding is solved with time
        left: on sf-small's root pools that found better plans within 30 and 60 s than 0.5 or
        SCIP alone in 3 of 4 cases, and end to end at 300 s it raised J from 0.3878 to 0.6032
        (9 UAVs) and from 0.2908 to 0.3633 (6 UAVs) (docs/benchmarks.md). When HiGHS does not
        solve that LP in time, the root master LP's path values are rounded instead.
    integer_rounding_root_lp
        With more candidate paths than this, the LP the integer master rounds holds only the
        root LP's paths (and the hint's and the start plan's; the dive's others are 0 in it;
        None: always every candidate). On sf-large (412-601 candidates) HiGHS did not solve
        the LP over all 508 candidates of 15 UAVs in 57 s, over the root's in 37 s, and J
        rose from 0.2846 to 0.3491 at 300 s. On sf-small (141-239) the LP over every
        candidate fits, and with 3 UAVs the root's alone lost the plan, twice: 0.0824 against
        0.1338 (its LP value 0.2456 against 0.2525); in single runs it was better with 6 UAVs
        at 300 s (0.3777 against 0.3633) and 9 at 60 s (0.4342 against 0.3956)
        (docs/benchmarks.md).
    integer_rounding_free
        At most this many path variables keep a range in the rounding (the others are rounded:
        ``rounding_max_free`` of :func:`formulations.repair.repair`). sf-small's roundings
        have 66-90 free; on sf-large with 15 UAVs, 198-239 free gave nothing beyond the hint
        in 120 s and the 146 with an LP value of at least 0.1 gave J = 0.3499.
    use_greedy
        Start from the constructive plan.
    use_heuristic
        Also start from the insertion heuristic's plans (:mod:`formulations.heuristic`, its three
        settings), keeping the best start; under ``fixed``, a plan of the radio+camera class
        alone with the other classes idle. Its sorties then seed the integer master like the
        constructive plan's.
    branching
        Run branch-and-price (:mod:`decomp.branching`) after the integer master: its tree bound
        replaces the root's, and its nodes' integer masters may improve the plan.
    bp_time_limit
        Seconds for branch-and-price when the solve has no ``time_limit``.
    bp_node_limit
        At most this many branch-and-price nodes (a deterministic work limit).
    bp_min_nodes
        With a ``time_limit``, branch-and-price is left out when its share would not solve
        this many nodes at the dive's pace (seconds per re-optimisation round), and the
        integer master gets its share (and fix-and-reprice's, when that could not start a UAV
        in it). At 60 s on sf-small the tree solved 1-3 nodes in 16 s; left out, the integer
        master raised J from 0.2395 to 0.3690 (6 UAVs) and from 0.3593 to 0.3956 (9 UAVs).
        At 300 s on sf-large with 15 UAVs it solved 1 node (docs/benchmarks.md; None: always
        run it). Beside the concurrent integer master, or when the integer master's own share
        is at least :data:`INTEGER_ALONE_S`, a tree left out gives its share to
        fix-and-reprice instead, when that share holds :data:`LNS_MIN_UAVS` of its integer
        masters. A tree that runs stops, too, once its measured pace (checked between nodes
        after a tenth of its share and three nodes, the first node left out) would solve
        fewer nodes than this; fix-and-reprice then gets the rest of the time. Either way the
        concurrent integer master is asked for its plan so far
        (:meth:`~formulations.background.BackgroundRepair.interrupt`). At 300 s on sf-small
        that raised J from 0.6181 to 0.6366 (9 UAVs, three runs each) and to 0.4043 against
        0.3633-0.3869 (6 UAVs; docs/benchmarks.md).
    bp_min_progress
        With a ``time_limit``, a running branch-and-price tree also stops (checked with the
        pace, above) once the bound's fall since its first node, projected linearly over its
        share, would close less than this fraction of the gap left (bound minus J); None:
        never on progress. On sf-small with 9 UAVs at 300 s the tree lowered the bound by
        0.0011 in 75 s against a gap of 0.096, while on sf-micro with 2 UAVs at 30 s it
        lowered it by 0.0135 in 15 s against 0.089 (and found the compact optimum).
    bp_resume
        A tree stopped for its pace or progress, or at the end of its share, goes on from its
        open nodes when fix-and-reprice ends with at least :data:`RESUME_MIN_S` left (its
        neighbourhoods found nothing more: 77 s of 300 were left on sf-small with 3 UAVs, and
        11 s of 60 on sf-micro with 2 after a tree that had used its whole share).
    node_repair_s
        Time limit of the integer master at each branch-and-price node.
    bp_warm_children
        Each branch-and-price node starts from its parent's last basis
        (:class:`~decomp.branching.BranchAndPrice`, ``warm_children``), not from the basis of
        the node solved before it.
    bp_plan_backoff
        The tree's periodic integer masters (every 10th node at first) come at an interval
        multiplied by this after each that does not raise the incumbent, and back at every
        10th after one that does (:class:`~decomp.branching.BranchAndPrice`, ``plan_backoff``;
        1: a fixed interval). Masters at nodes with integral visits always run.
    lns_rounds
        Fix-and-reprice after the integer master (:mod:`decomp.lns`; 0: none): at most this
        many single-UAV passes in a row, and passes over the pairs of UAVs in all (each ends
        early when it gains less than :data:`decomp.lns.MIN_GAIN` of J). It shares the integer
        master's time, and it stops when the time is used.
    lns_pairs
        Free two UAVs at once in fix-and-reprice once single UAVs no longer improve J.
    lns_lift
        Fix-and-reprice's moves on a plateau of θ (:func:`decomp.lns.improve` ``lift``): its
        integer masters also reward lifting the (window, zone) pairs towards
        ``θ·(1 + lns_lift)``, and a plan of the same θ that lifts them more replaces the
        current one. None: only a higher J moves the plan.
    lns_zero_level
        Fix-and-reprice's moves on the plateau at θ = 0 (:func:`decomp.lns.improve`
        ``zero_level``): while the plan's θ is 0, its integer masters also reward lifting the
        (window, zone) pairs towards this fraction of the bound on J, and a plan that lifts
        them more replaces the current one. None: only a higher J moves the plan. Only while θ
        is 0, where plain steps cannot raise θ and trade tie-break alone: on sf-large with 5
        UAVs, from a solve's end plan with θ = 0 (27 of 580 pairs unserved), 0.1 reached
        J = 0.0547 in 150 s where plain steps stayed at 0.0002 (docs/benchmarks.md).
    lns_stall
        Fix-and-reprice ends each re-pricing once its master's value rose by at most this
        fraction of its rise so far in the last three iterations (:func:`decomp.lns.improve`
        ``stall``). None: it runs to convergence or 50 iterations.
    lns_near
        Fix-and-reprice's integer masters also get up to this many paths of the pool of highest
        reduced cost at the restricted master's duals (:func:`decomp.lns.improve` ``near``),
        beside its positive columns.
    lns_second_search
        On a machine with at least two cores, search each fix-and-reprice integer master a
        second time at once, in a child process with another seed
        (:data:`LNS_SECOND_PARAMS`), and keep the better plan. Off by default: at 300 s on
        sf-small both searches found the same J at nearly every step, the steps took longer
        (8-14 s against about 10 s) and the solves ended lower (9 UAVs 0.6331 against
        0.6368, 6 UAVs 0.4043 against 0.4089; single runs, docs/benchmarks.md).
    lns_repair_s
        Time limit of each of its small integer masters (at most; see ``lns_step_share``).
    lns_step_share
        With a time limit, each of those integer masters also gets at most this share of it
        (None: ``lns_repair_s`` alone). With 0.1, solves of 100 s and more are unchanged, a
        30 s solve's steps get 3 s: on sf-small fix-and-reprice then tries a UAV in the time
        the integer master would otherwise have taken to the end, and a 60 s solve leaves
        less of its end idle (docs/benchmarks.md, "Fix-and-reprice in short solves").
    lns_relay_columns
        ``relay_columns`` of those integer masters. Off by default: re-pricing already offers
        the free UAVs relay sorties where the master's duals ask for them, and without the
        pool's radio-only candidates the integer masters take about half as long (from the
        same start plans and in the same 150 s, 21-22 steps instead of 13 on sf-small, J
        0.4339 against 0.3820 with 6 UAVs and 0.6386 against 0.6386 with 9: docs/benchmarks.md).
    lns_pipeline
        On a machine with at least two cores (and without ``lns_second_search``), pipeline
        fix-and-reprice's single passes: each UAV's integer master runs in a child process
        while the next UAV is re-priced (:func:`decomp.lns.improve`, ``ahead``). Off: more
        steps fit (18 against 16 on sf-large with 15 UAVs in 300 s), but each is priced
        against a plan one step old, and whole solves did not end higher (sf-large 15 0.4292
        against 0.4457; sf-small 3 and 6 the same J; docs/benchmarks.md).
    concurrent
        On a machine with at least two cores, run a second integer master in a separate
        process (:class:`formulations.background.BackgroundRepair`) from the end of the root
        column generation to the end of branch-and-price's share (with no ``time_limit``: for
        ``integer_time_limit``), on the root LP's paths and the start plan, with SCIP's root
        cuts off (:data:`CONCURRENT_PARAMS`); its plan, checked, replaces the incumbent when
        it is better. SCIP and the labeling use one core each, so the second one otherwise
        idles (docs/benchmarks.md, "A concurrent integer master").
    concurrent_max_paths
        The concurrent integer master is not started when the root LP has more paths than
        this (None: any number). At 300 s on sf-large with 15 UAVs (272-293 root paths, more
        than ``integer_rounding_root_lp`` candidates, so the in-process integer master rounds
        nearly the same LP) the in-process plans were worse beside the second process in
        three runs of three (J 0.2846-0.2991 against 0.3462 and 0.4203 alone), and so were the
        results (0.3646-0.3949 against 0.4084 and 0.4268); with 10 UAVs (207 root paths) the
        result was better (0.2409 against 0.1363), as on sf-small (84-125; single runs,
        docs/benchmarks.md).
    pricing_threads
        Threads of the compiled pricing (:func:`decomp.pricing.fast.price_fast` ``threads``;
        None: one per core where a pricing call is long enough to gain from them, as on
        sf-large, else one). One while a search runs in a child process (the concurrent
        integer master, fix-and-reprice's pipelined or second searches), which has the other
        core. The columns do not depend on it. On sf-large with 5 UAVs the
        default took the root from 40-44 s to 31-32 s and fix-and-reprice's re-pricings from
        12-18 s to 11-14 s against one thread (docs/benchmarks.md).
    log_every_s
        Progress lines at most this often.
    """

    lp_share: float = 0.25
    dive_share: float = 0.1
    integer_share: float = 0.15
    bp_share: float = 0.25
    lp_tol: float = 1e-4
    beta: float = 0.5
    heuristic_labels: int | None = 8
    max_active: int | None = 3000
    dive: bool = True
    max_dive_steps: int = 100
    dive_batch: float | None = 0.3
    integer_time_limit: float = 60.0
    min_integer_s: float = 2.0
    integer_stall_s: float | None = 30.0
    integer_gap: float | None = None
    integer_node_limit: int | None = None
    relay_columns: bool = True
    integer_relay: str = "optimistic"
    integer_rounding: float | None = 1.0
    integer_rounding_free: int | None = 150
    integer_rounding_root_lp: int | None = 300
    use_greedy: bool = True
    use_heuristic: bool = True
    branching: bool = True
    bp_time_limit: float = 60.0
    bp_node_limit: int | None = None
    bp_min_nodes: int | None = 20
    bp_min_progress: float | None = 0.1
    bp_resume: bool = True
    node_repair_s: float = 2.0
    bp_plan_backoff: float = 2.0
    bp_warm_children: bool = True
    lns_rounds: int = 10
    lns_pairs: bool = True
    lns_lift: float | None = None
    lns_zero_level: float | None = 0.1
    lns_stall: float | None = None
    lns_near: int = 0
    lns_second_search: bool = False
    lns_repair_s: float = 10.0
    lns_step_share: float | None = 0.1
    lns_relay_columns: bool = False
    lns_pipeline: bool = False
    concurrent: bool = True
    concurrent_max_paths: int | None = 250
    pricing_threads: int | None = None
    log_every_s: float = 1.0

    def __post_init__(self) -> None:
        shares = (self.lp_share, self.dive_share, self.integer_share, self.bp_share)
        if min(shares) < 0 or sum(shares) > 1:
            raise ValueError("lp_share, dive_share, integer_share and bp_share must be >= 0 "
                             "with a sum of at most 1")
        if not 0 <= self.beta < 1:
            raise ValueError(f"beta must be in [0, 1), got {self.beta}")
        if self.heuristic_labels is not None and self.heuristic_labels < 1:
            raise ValueError("heuristic_labels must be >= 1 or None")
        if self.max_active is not None and self.max_active < 1:
            raise ValueError("max_active must be >= 1 or None")
        if self.integer_rounding is not None and not 0 < self.integer_rounding <= 1:
            raise ValueError("integer_rounding must be None or in (0, 1]")
        if self.integer_rounding_free is not None and self.integer_rounding_free < 0:
            raise ValueError("integer_rounding_free must be >= 0 or None")
        if self.lns_lift is not None and self.lns_lift < 0:
            raise ValueError("lns_lift must be >= 0 or None")
        if self.lns_zero_level is not None and not 0 < self.lns_zero_level <= 1:
            raise ValueError("lns_zero_level must be in (0, 1] or None")
        if self.lns_stall is not None and self.lns_stall < 0:
            raise ValueError("lns_stall must be >= 0 or None")
        if self.lns_near < 0:
            raise ValueError("lns_near must be >= 0")
        if not self.lns_repair_s > 0:
            raise ValueError("lns_repair_s must be > 0")
        if self.lns_step_share is not None and not 0 < self.lns_step_share <= 1:
            raise ValueError("lns_step_share must be in (0, 1] or None")
        if self.integer_rounding_root_lp is not None and self.integer_rounding_root_lp < 0:
            raise ValueError("integer_rounding_root_lp must be >= 0 or None")
        if self.bp_min_nodes is not None and self.bp_min_nodes < 0:
            raise ValueError("bp_min_nodes must be >= 0 or None")
        if not (math.isfinite(self.bp_plan_backoff) and self.bp_plan_backoff >= 1):
            raise ValueError("bp_plan_backoff must be finite and >= 1")
        if self.bp_min_progress is not None and self.bp_min_progress < 0:
            raise ValueError("bp_min_progress must be >= 0 or None")
        if self.pricing_threads is not None and self.pricing_threads < 1:
            raise ValueError("pricing_threads must be >= 1 or None")
        if self.concurrent_max_paths is not None and self.concurrent_max_paths < 0:
            raise ValueError("concurrent_max_paths must be >= 0 or None")
        if self.integer_relay not in ("exact", "optimistic"):
            raise ValueError(f"integer_relay must be exact or optimistic, not "
                             f"{self.integer_relay!r}")


@dataclass(frozen=True)
class _Fleet:
    """What the policy means for the master: classes, their sizes, equipment and missions."""

    sizes: list[int]
    equipment_sets: list[list[tuple[str, ...]]]
    ferry_loads: list[float]
    missions: list[tuple[str, ...]] | None
    classes: list[tuple[UavClass, int]] | None


def _policy_setup(inst: Instance, n: int, policy: str,
                  classes: Sequence[tuple[UavClass, int]] | None) -> _Fleet:
    if policy not in POLICIES:
        raise InputError("policy", f"unknown policy {policy!r} ({', '.join(POLICIES)})")
    if classes is not None and policy != "fixed":
        raise InputError("classes", "only the fixed policy takes classes")
    if policy == "full":
        # a depot-to-depot hop is never airborne in an epoch, so the policy does not make it
        # carry the kit (the checker agrees): the master's ferry arcs fly empty
        return _Fleet([n], [[("radio", "camera")]], [0.0], None, None)
    if policy == "flexible":
        return _Fleet([n], [list(ALL_EQUIPMENT_SETS)], [0.0], None, None)
    cl = list(classes) if classes is not None else default_classes(n)
    if sum(c for _, c in cl) != n:
        raise InputError("classes", f"class counts sum to {sum(c for _, c in cl)}, but the "
                         f"fleet has {n} UAVs")
    cl = [(c, k) for c, k in cl if k > 0]
    return _Fleet([k for _, k in cl], [[tuple(c.equipment)] for c, _ in cl],
                  [float(sum(inst.equipment_weight[e] for e in c.equipment)) for c, _ in cl],
                  [tuple(c.missions) for c, _ in cl], cl)


def _as_fixed(plan: Plan, classes: Sequence[tuple[UavClass, int]]) -> Plan:
    """The constructive plan (radio and camera on every sortie) as a ``fixed`` plan: its flying
    UAVs go to a radio+camera class that does every mission, the idle ones fill the other
    classes; without room for that, the plan is left without classes (the checker rejects it)."""
    both = [(c, k) for c, k in classes if tuple(c.equipment) == ("radio", "camera")
            and set(c.missions) == set(SERVICE_MISSIONS)]
    flying = [d for d, u in enumerate(plan.uavs) if u.sorties]
    names: list[str | None] = [None] * plan.n_uavs
    if both and len(flying) <= both[0][1]:
        slots = [c.name for c, k in classes for _ in range(k if c is not both[0][0]
                                                            else k - len(flying))]
        for d in flying:
            names[d] = both[0][0].name
        for d in (d for d in range(plan.n_uavs) if d not in flying):
            names[d] = slots.pop(0)
    return dataclasses.replace(plan, policy="fixed", classes=tuple(c for c, _ in classes),
                               uavs=tuple(dataclasses.replace(u, uav_class=names[d])
                                          for d, u in enumerate(plan.uavs)))


def _both_class_size(classes: Sequence[tuple[UavClass, int]]) -> int:
    """UAVs of the radio+camera class that may do every mission (0 without one)."""
    return next((k for c, k in classes if tuple(c.equipment) == ("radio", "camera")
                 and set(c.missions) == set(SERVICE_MISSIONS)), 0)


def _plan_sorties(plan: Plan | None, fleet: _Fleet) -> tuple[list[Sortie], list[int]]:
    """The sorties of ``plan`` that fly a path (ferry hops are the master's arcs) and the class
    index of each (0 unless the policy is ``fixed``)."""
    if plan is None:
        return [], []
    by_name = {c.name: i for i, (c, _) in enumerate(fleet.classes or ())}
    pairs = [(s, by_name.get(u.uav_class or "", 0)) for u in plan.uavs for s in u.sorties
             if s.path]
    return [s for s, _ in pairs], [c for _, c in pairs]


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
    fleet = _policy_setup(inst, n, policy, classes)
    compile_s = _warm_up() if pricer is None else 0.0
    t0 = time.perf_counter()

    def elapsed() -> float:
        return time.perf_counter() - t0

    timings: dict[str, float] = {"compile": compile_s}
    interrupted = False
    # ------------------------------------------------------------------ start
    best_plan: Plan | None = None
    best_rep: CheckReport | None = None
    source = "none"
    if p.use_greedy:
        g = greedy_plan(inst, n)
        if fleet.classes is not None:
            g = _as_fixed(g, fleet.classes)
        else:
            g = dataclasses.replace(g, policy=policy)
        best_plan, best_rep = _checked(inst, g)
        if best_plan is not None:
            source = "greedy"
        else:
            best_rep = None       # the constructive plan is rejected (e.g. a missed delivery)
    # the insertion heuristic flies radio and camera everywhere: a plan for full, and for
    # flexible too (any equipment is allowed there); under fixed, a plan of the radio+camera
    # class alone (the other classes idle); its three settings are cheap
    k_heur = n if fleet.classes is None else _both_class_size(fleet.classes)
    if p.use_heuristic and k_heur > 0:
        graph = RouteGraph(inst)      # the three settings share the routes
        for setting in SETTINGS:
            try:
                h = heuristic(inst, k_heur, setting=setting, graph=graph)
            except KeyboardInterrupt:
                interrupted = True
                break
            if h.plan is None:
                continue
            if fleet.classes is None:
                hplan = dataclasses.replace(h.plan, policy=policy)
            else:
                idle = tuple(UavSchedule(start=int(inst.depots[0])) for _ in range(n - k_heur))
                hplan = _as_fixed(dataclasses.replace(h.plan, uavs=h.plan.uavs + idle),
                                  fleet.classes)
            hp, hr = _checked(inst, hplan)
            if hp is not None and hr is not None and (
                    best_rep is None or hr.objective > best_rep.objective + 1e-12):
                best_plan, best_rep, source = hp, hr, f"heuristic:{setting}"
    timings["start"] = elapsed()

    def best_j() -> float | None:
        return None if best_rep is None or best_plan is None else best_rep.objective

    # ------------------------------------------------------------------ root CG
    children = ChildSearches(p.pricing_threads)
    master = MasterLP(inst, n, n_classes=len(fleet.sizes), class_sizes=fleet.sizes,
                      ferry_loads=fleet.ferry_loads)
    if time_limit is not None:
        master.deadline = t0 + time_limit     # no LP solve of any phase runs past the end
    cg = ColumnGeneration(inst, master, fleet.equipment_sets, beta=p.beta,
                          class_missions=fleet.missions,
                          heuristic_labels=p.heuristic_labels,
                          pricer=pricer or default_pricer(children.pricing_threads), clock=elapsed,
                          lp_tol=p.lp_tol, max_active=p.max_active)
    lp_deadline = None if time_limit is None else p.lp_share * time_limit
    # each of fix-and-reprice's integer masters: lns_repair_s, and a share of a time limit
    # (at least the 0.5 s a step's integer master always gets)
    step_s = p.lns_repair_s if time_limit is None or p.lns_step_share is None else \
        max(0.5, min(p.lns_repair_s, p.lns_step_share * time_limit))
    stopped_by = "converged"
    lp_value: float | None = None
    converged = False
    root_x: dict[int, float] = {}      # the last optimal root LP's positive columns
    last_log = -1e9
    uncovered: tuple[int, ...] = ()
    lp_message = ""

    def report(it: Iteration, force: bool = False) -> None:
        nonlocal last_log
        if not force and it.time_s - last_log < p.log_every_s:
            return
        last_log = it.time_s
        bj = best_j()
        gap = None if it.upper_bound is None or bj is None else relative_gap(it.upper_bound, bj)
        log.info("cg %4d %-9s columns %6d  lp %s  bound %s  best %s  gap %s  %.1f s",
                 it.iteration, it.phase, it.columns,
                 "-" if it.lp_value is None else f"{it.lp_value:.6f}",
                 "-" if it.upper_bound is None else f"{it.upper_bound:.6f}",
                 "-" if bj is None else f"{bj:.6f}",
                 "-" if gap is None else f"{100 * gap:.3f}%", it.time_s)
        if callback is not None:
            callback({"iteration": it.iteration, "phase": it.phase, "columns": it.columns,
                      "lp": it.lp_value, "bound": it.upper_bound, "best": bj, "gap": gap,
                      "time_s": it.time_s})

    def phase_event(name: str) -> None:
        if callback is None:
            return
        bj = best_j()
        ub = cg.upper_bound
        callback({"iteration": len(cg.stats), "phase": name, "columns": master.n_columns,
                  "lp": None, "bound": ub, "best": bj,
                  "gap": None if ub is None or bj is None else relative_gap(ub, bj),
                  "time_s": elapsed()})

    cg.on_iteration = report          # progress through the dive and fix-and-reprice too
    if interrupted:                   # Ctrl-C while the heuristic started the incumbent
        stopped_by = "interrupt"
    try:
        while not interrupted:
            if lp_deadline is not None and elapsed() >= lp_deadline:
                stopped_by = "time_limit"
                break
            oc = cg.iterate("root")
            if oc.infeasible:
                stopped_by = "infeasible"
                uncovered = oc.solution.uncovered
                break
            if oc.failed:
                stopped_by = "lp_error"
                lp_message = f"the master LP ended with status {oc.solution.status}"
                break
            if oc.solution.status == "optimal":
                root_x = {j: float(v) for j, v in enumerate(oc.solution.x) if v > 1e-9}
                lp_value = oc.solution.objective
            if oc.converged:
                converged = True
                break
            if stop is not None and stop(Progress(oc.stats.iteration, elapsed(),
                                                  cg.upper_bound, best_j(), lp_value)):
                stopped_by = "criterion"
                break
    except KeyboardInterrupt:
        interrupted, stopped_by = True, "interrupt"
    if cg.stats:
        report(cg.stats[-1], force=True)
    timings["lp"] = elapsed() - timings["start"]
    bound = cg.upper_bound

    if stopped_by == "infeasible":
        timings["total"] = elapsed()
        names = ", ".join(inst.delivery_names[q] for q in uncovered)
        return Result("infeasible", None, None, None, None, None, False, stopped_by, "none",
                      None, cg.stats, timings, {"columns": master.n_columns},
                      f"no sortie can serve delivery {names}: the instance is infeasible "
                      f"with {n} UAVs")

    # the root LP's paths: with many candidates the only ones (with the hint's and the start
    # plan's) in the LP the integer master rounds (integer_rounding_root_lp); their root LP
    # values are rounded when that LP is out of time
    root_paths: dict[tuple[object, ...], float] = defaultdict(float)
    for j, v in root_x.items():
        root_paths[master.pool.path_key(j)] += v
    int_kwargs: dict[str, Any] = dict(
        gap=p.integer_gap, relay_columns=p.relay_columns, verbose=verbose, method="cg",
        policy=policy, classes=fleet.classes, relay=p.integer_relay,
        rounding=p.integer_rounding, rounding_max_free=p.integer_rounding_free,
        rounding_fallback=root_paths,
        stall_s=None if time_limit is None else p.integer_stall_s)
    node_params = {} if p.integer_node_limit is None else {"limits/nodes": p.integer_node_limit}
    # ------------------------------------------------------------------ concurrent master
    bg: BackgroundRepair | None = None
    if p.concurrent and not interrupted and master.phase == 2 and root_x and \
            (os.cpu_count() or 1) >= 2 and not (bound is not None and best_rep is not None
                                                 and relative_gap(bound, best_rep.objective)
                                                 <= GAP_CLOSED):
        bg_limit = p.integer_time_limit if time_limit is None else \
            (p.lp_share + p.dive_share + p.integer_share + p.bp_share) * time_limit - elapsed()
        root_cand = _distinct_paths(master.pool.sorties, sorted(root_x))
        if p.concurrent_max_paths is not None and len(root_cand) > p.concurrent_max_paths:
            log.info("no concurrent integer master: %d root paths (more than %d)",
                     len(root_cand), p.concurrent_max_paths)
        elif bg_limit >= p.min_integer_s:
            start_sorties, start_cls = _plan_sorties(best_plan, fleet)
            bg = BackgroundRepair(inst, n, root_cand + start_sorties,
                                  hint=start_sorties, hint_classes=start_cls,
                                  time_limit=bg_limit,
                                  **{**int_kwargs, "verbose": False,
                                     "params": {**CONCURRENT_PARAMS, **node_params}})
            children.add(bg)
            log.info("concurrent integer master: %d root paths in another process, %.0f s",
                     len(root_cand), bg_limit)

    def take_background(timeout: float | None, poll: bool = False) -> None:
        """The concurrent integer master's plan, if it has ended (waiting ``timeout`` s).
        Polls between phases only with a time limit: without one, its plan is taken at one
        point (after the tree), so that the result does not depend on the machine's speed."""
        nonlocal best_plan, best_rep, source
        if bg is None or bg.collected or (poll and time_limit is None):
            return
        r = bg.result(timeout)
        if not bg.collected:
            return
        if r is None:
            (log.info if bg.interrupted else log.warning)("%s", bg.error)
            return
        plan_, rep_ = _agreeing(inst, r.plan, r.objective)
        if r.plan is not None and plan_ is None:
            log.warning("the concurrent integer master's plan was discarded: the checker "
                        "rejected it or its J differs from the MILP's")
        if plan_ is not None and rep_ is not None and (
                best_rep is None or rep_.objective > best_rep.objective + 1e-12):
            best_plan, best_rep, source = plan_, rep_, "concurrent-integer-master"
            phase_event("concurrent")
        sel = r.meta.get("selection_status")
        log.info("concurrent integer master: %s, J %s, %.1f s",
                 r.status if sel is None else f"selection {sel}, completion {r.status}",
                 "-" if r.objective is None else f"{r.objective:.6f}", bg.wall_s or 0.0)

    # ------------------------------------------------------------------ dive
    dres = DiveResult()
    if p.dive and not interrupted and master.phase == 2:
        dive_end = None if time_limit is None else (p.lp_share + p.dive_share) * time_limit
        flag = {"int": False}

        def deadline() -> bool:
            return flag["int"] or (dive_end is not None and elapsed() >= dive_end)

        t_dive = elapsed()
        try:
            dres = dive(cg, deadline=deadline, max_steps=p.max_dive_steps,
                        batch_threshold=p.dive_batch)
        except KeyboardInterrupt:
            interrupted = True
        timings["dive"] = elapsed() - t_dive
        phase_event("dive")
        log.info("dive: %d fixings in %d rounds, %s, %d columns, %.1f s", dres.steps,
                 dres.rounds, "integral" if dres.integral else "not integral",
                 master.n_columns, timings["dive"])
    take_background(0.0, poll=True)

    # the dive's first iterations (before any fixing) may have tightened the bound
    bound = cg.upper_bound
    # a tree that would solve only a few nodes cannot move a wide gap: the integer master
    # gets its time instead (a dive round, one re-optimisation after bound changes, is the
    # nearest measure of a node's cost at hand)
    skip_bp = bp_to_lns = False
    if time_limit is not None and p.branching and p.bp_min_nodes is not None and dres.rounds:
        bp_nodes_expected = p.bp_share * time_limit / max(1e-9, timings["dive"] / dres.rounds)
        skip_bp = bp_nodes_expected < p.bp_min_nodes
        # its share goes to fix-and-reprice instead when that can try a few UAVs in it,
        # beside the concurrent master (the in-process integer master found less than the
        # concurrent one on sf-large with 10 UAVs in every run) or when the integer master's
        # own share is long (on sf-large with 15 UAVs, without a concurrent master: J 0.4898
        # against 0.4051 with the tree's share in the integer master; docs/benchmarks.md)
        bp_to_lns = skip_bp and p.lns_rounds > 0 and \
            p.bp_share * time_limit >= LNS_MIN_UAVS * step_s and \
            (bg is not None or p.integer_share * time_limit >= INTEGER_ALONE_S)
        if skip_bp:
            log.info("branch-and-price left out: about %.0f nodes in its share (fewer than "
                     "%d); %s gets its time", bp_nodes_expected, p.bp_min_nodes,
                     "fix-and-reprice" if bp_to_lns else "the integer master")
    # ------------------------------------------------------------------ integer master
    n_paths = 0
    message = lp_message
    if not interrupted and master.phase == 2:
        cand = _distinct_paths(master.pool.sorties, sorted(set(root_x) | dres.positive))
        greedy_sorties, greedy_cls = _plan_sorties(best_plan, fleet)
        if dres.hint:
            hint, hint_cls = list(dres.hint), list(dres.hint_classes)
        else:
            hint, hint_cls = greedy_sorties, greedy_cls
        lp_paths = None
        if p.integer_rounding_root_lp is not None and len(cand) > p.integer_rounding_root_lp:
            lp_paths = set(root_paths) | {(c, *path_key(s)) for s, c in zip(
                hint + greedy_sorties, hint_cls + greedy_cls, strict=True)}
        if time_limit is None:
            limit = p.integer_time_limit
        else:
            end_int = (p.lp_share + p.dive_share + p.integer_share
                       + (p.bp_share if skip_bp and not bp_to_lns else 0.0)) * time_limit
            # fix-and-reprice does not start a UAV in less time than the integer master
            # took (capped at its step's limit): when it would not start, its time is the integer
            # master's too, not idle at the end (6 s of 60 on sf-small)
            if skip_bp and not bp_to_lns and (
                    p.lns_rounds == 0 or time_limit - p.min_integer_s - end_int
                    < min(step_s, end_int - elapsed())):
                end_int = time_limit - p.min_integer_s
            limit = max(p.min_integer_s, end_int - elapsed())
        t_int = elapsed()
        log.info("integer master: %d candidate paths (%s in the rounding's LP), %.0f s",
                 len(cand), "all" if lp_paths is None else len(lp_paths), limit)
        try:
            res = repair(inst, n, cand + greedy_sorties, hint=hint,
                         hint_classes=hint_cls, time_limit=limit,
                         params=node_params or None, rounding_lp_paths=lp_paths, **int_kwargs)
        except KeyboardInterrupt:  # pragma: no cover - SCIP normally catches SIGINT itself
            interrupted, res = True, None
        timings["integer"] = elapsed() - t_int
        if res is not None:
            n_paths = res.n_paths
            plan, rep = _checked(inst, res.plan)
            if plan is not None and rep is not None and res.objective is not None and \
                    abs(rep.objective - res.objective) > 1e-6:
                message = (f"integer master J {res.objective:.9f} differs from the checker's "
                           f"{rep.objective:.9f}: its plan was discarded")
                plan = None
            elif res.plan is not None and plan is None:
                message = "the integer master's plan was rejected by the checker"
            if plan is not None and rep is not None and (
                    best_rep is None or rep.objective > best_rep.objective + 1e-12):
                best_plan, best_rep, source = plan, rep, "integer-master"
            if res.meta.get("interrupted"):
                interrupted = True        # Ctrl-C in SCIP's search (SCIP caught it)
            phase_event("integer")
            sel = res.meta.get("selection_status")
            log.info("integer master: %s, J %s, %d paths, %.1f s",
                     res.status if sel is None else f"selection {sel}, completion {res.status}",
                     "-" if res.objective is None else f"{res.objective:.6f}", res.n_paths,
                     timings["integer"])
    take_background(0.0, poll=True)
    # ------------------------------------------------------------------ branch-and-price
    tree: TreeResult | None = None
    bp: BranchAndPrice | None = None
    slow: str | None = None            # why the tree stopped early: pace or progress
    if p.branching and not skip_bp and not interrupted and master.phase == 2 and \
            bound is not None and not (best_rep is not None and relative_gap(
                bound, best_rep.objective) <= GAP_CLOSED):
        t_bp = elapsed()
        if time_limit is None:
            bp_end = t_bp + p.bp_time_limit
        else:
            bp_end = (p.lp_share + p.dive_share + p.integer_share + p.bp_share) * time_limit

        # the tree stops once its measured pace would solve fewer than bp_min_nodes nodes in
        # its share (a check between nodes, after a tenth of the share and three nodes): like
        # a tree left out, it would not move the bound, and fix-and-reprice gets the rest. The
        # first node is left out of the pace: it took 1.9 s where the next ones took about
        # 0.35 s on sf-micro with 2 UAVs
        first_node_at: float | None = None
        first_bound = math.inf

        def bp_deadline() -> bool:
            return slow is not None or elapsed() >= bp_end

        def try_plan(pos: Sequence[int]) -> float | None:
            nonlocal best_plan, best_rep, source
            cands = _distinct_paths(master.pool.sorties, pos)
            inc, inc_cls = _plan_sorties(best_plan, fleet)
            lim = min(p.node_repair_s, max(0.5, bp_end - elapsed()))
            r = repair(inst, n, cands + inc, hint=inc, hint_classes=inc_cls,
                       time_limit=lim, relay_columns=p.relay_columns, method="cg",
                       policy=policy, classes=fleet.classes, relay=p.integer_relay)
            plan_, rep_ = _agreeing(inst, r.plan, r.objective)
            if plan_ is not None and rep_ is not None and (
                    best_rep is None or rep_.objective > best_rep.objective + 1e-12):
                best_plan, best_rep, source = plan_, rep_, "branch-and-price"
            if r.meta.get("interrupted"):
                raise KeyboardInterrupt   # Ctrl-C in SCIP's search: the tree stops as after one
            return None if rep_ is None else rep_.objective

        last_bp = -1e9

        def on_node(tr: TreeResult) -> None:
            nonlocal last_bp, slow, first_node_at, first_bound
            take_background(0.0, poll=True)    # a better incumbent prunes sooner
            now = elapsed()
            if first_node_at is None:
                first_node_at = now
                first_bound = math.inf if tr.bound is None else tr.bound
            elif time_limit is not None and slow is None and tr.nodes >= 3 and \
                    now - t_bp >= 0.1 * (bp_end - t_bp):
                # both projections are linear in the time since the first node
                ahead = (bp_end - first_node_at) / max(1e-9, now - first_node_at)
                bj = best_j()
                if p.bp_min_nodes is not None and 1 + (tr.nodes - 1) * ahead < p.bp_min_nodes:
                    slow = "pace"
                elif p.bp_min_progress is not None and bj is not None and \
                        tr.bound is not None and math.isfinite(first_bound) and \
                        (first_bound - tr.bound) * ahead < p.bp_min_progress * (tr.bound - bj):
                    slow = "progress"
            if elapsed() - last_bp < p.log_every_s:
                return
            last_bp = elapsed()
            bj = best_j()
            log.info("b&p nodes %5d  open %5d  bound %.6f  best %s  gap %s  %.1f s", tr.nodes,
                     tr.open_nodes, tr.bound, "-" if bj is None else f"{bj:.6f}",
                     "-" if bj is None or tr.bound is None else
                     f"{100 * relative_gap(tr.bound, bj):.3f}%", elapsed())

        bp = BranchAndPrice(cg, bound, best_j, try_plan, plan_backoff=p.bp_plan_backoff,
                            warm_children=p.bp_warm_children)

        def run_tree(deadline: Callable[[], bool]) -> TreeResult:
            """Search the tree (on from its open nodes), its bound into ``bound``."""
            nonlocal interrupted, bound
            assert bp is not None and bound is not None
            try:
                tr = bp.run(deadline, max_nodes=p.bp_node_limit, on_node=on_node)
            except KeyboardInterrupt:
                interrupted = True
                tr = bp.result
                tr.bound = bp.bound()
            if tr.bound is not None and math.isfinite(tr.bound):
                bound = min(bound, tr.bound)
            return tr

        tree = run_tree(bp_deadline)
        timings["branch"] = elapsed() - t_bp
        if slow == "pace":
            log.info("branch-and-price stopped: %d nodes in %.0f s, fewer than %d in its "
                     "share at this pace; fix-and-reprice gets the rest", tree.nodes,
                     timings["branch"], p.bp_min_nodes)
        elif slow == "progress":
            log.info("branch-and-price stopped: %d nodes in %.0f s lowered the bound to %.6f, "
                     "less than %.0f%% of the gap in its share at this rate; fix-and-reprice "
                     "gets the rest", tree.nodes, timings["branch"], tree.bound,
                     100 * (p.bp_min_progress or 0.0))
        if slow is not None:
            tree.stopped_by = slow
        phase_event("branch")
        _log_tree(tree, bound, timings["branch"])
    # ------------------------------------------------------------------ concurrent master
    # it ends with the tree's share: fix-and-reprice starts from the better of the two plans
    if bg is not None and not interrupted:
        closed = bound is not None and best_rep is not None and \
            relative_gap(bound, best_rep.objective) <= GAP_CLOSED
        if (bp_to_lns or (tree is not None and tree.stopped_by in ("pace", "progress"))) \
                and not closed:
            bg.interrupt()        # its plan so far: fix-and-reprice needs it now
        try:
            take_background(0.0 if closed else None if time_limit is None else
                            max(0.0, time_limit - p.min_integer_s - elapsed()))
        except KeyboardInterrupt:
            interrupted = True
    # ------------------------------------------------------------------ fix-and-reprice
    lns_info = {"tried": 0, "improved": 0}
    if p.lns_rounds > 0 and not interrupted and master.phase == 2 and best_plan is not None \
            and best_rep is not None and not (bound is not None and relative_gap(
                bound, best_rep.objective) <= GAP_CLOSED):
        end = None if time_limit is None else time_limit
        t_lns = elapsed()

        def lns_deadline() -> bool:
            return end is not None and elapsed() >= end - p.min_integer_s

        def lns_kwargs(required: list[Sortie], req_cls: list[int], hint: list[Sortie],
                       hint_cls: list[int], floor: tuple[float, float] | None = None
                       ) -> dict[str, Any]:
            lim = step_s if end is None else max(0.5, min(step_s, end - elapsed()))
            return {"required": required, "hint": required + hint, "time_limit": lim,
                    "relay_columns": p.lns_relay_columns, "method": "cg", "policy": policy,
                    "classes": fleet.classes, "required_classes": req_cls,
                    "hint_classes": req_cls + hint_cls, "floor": floor}

        def outcome(r: RepairResult | None) -> Outcome:
            plan_, rep_ = (None, None) if r is None else _agreeing(inst, r.plan, r.objective)
            return (None, None) if plan_ is None or rep_ is None else (plan_, rep_.objective)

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

        try:
            new_plan, new_j, lns_info = improve(
                cg, best_plan, best_rep.objective, solve_paths, deadline=lns_deadline,
                rounds=p.lns_rounds,
                remaining=None if end is None else lambda: end - p.min_integer_s - elapsed(),
                first_step=min(step_s, timings.get("integer", 0.0)),
                launch=Launched if two else None, pairs=p.lns_pairs, lift=p.lns_lift,
                near=p.lns_near, ahead=Ahead if pipe else None,
                zero_level=None if p.lns_zero_level is None or bound is None or bound <= 0
                else p.lns_zero_level * bound, stall=p.lns_stall)
            interrupted = bool(lns_info.pop("interrupted", False))
            for plan_, j_ in stopped_at:
                if plan_ is not None and j_ is not None and j_ > new_j:
                    new_plan, new_j = plan_, j_
            if new_j > best_rep.objective + 1e-12:
                best_plan, best_rep = _checked(inst, new_plan)
                source = "fix-and-reprice"
            phase_event("reprice")
            log.info("fix-and-reprice: %d steps tried, %d improvements, %d moves on a plateau, "
                     "J %.6f, %.1f s", lns_info["tried"], lns_info["improved"],
                     lns_info.get("lifted", 0), new_j, elapsed() - t_lns)
        except KeyboardInterrupt:
            interrupted = True
        timings["lns"] = elapsed() - t_lns
        if cg.upper_bound is not None:
            bound = cg.upper_bound if bound is None else min(bound, cg.upper_bound)
    # ------------------------------------------------------------------ the tree again
    # fix-and-reprice ended with time left (no neighbourhood improved J any more): a tree
    # stopped for its pace or progress, or at its share's end, goes on from its open nodes,
    # its bound still valid (a node limit is the tree's in all: it stays)
    resumed = False
    if p.bp_resume and bp is not None and tree is not None \
            and (slow is not None or tree.stopped_by == "time_limit") \
            and time_limit is not None and not interrupted and tree.open_nodes \
            and bound is not None \
            and time_limit - p.min_integer_s - elapsed() >= RESUME_MIN_S \
            and not (best_rep is not None
                     and relative_gap(bound, best_rep.objective) <= GAP_CLOSED):
        resumed = True
        if slow is None:
            slow = "share"        # (the pace and progress checks are for the tree's share)
        t_re = elapsed()
        bp_end = time_limit - p.min_integer_s
        log.info("branch-and-price resumed: %.0f s left after fix-and-reprice", bp_end - t_re)
        tree = run_tree(lambda: elapsed() >= bp_end)
        timings["branch"] = timings.get("branch", 0.0) + elapsed() - t_re
        _log_tree(tree, bound, elapsed() - t_re)
    if interrupted:
        message = (message + "; " if message else "") + "interrupted: best plan and bound so far"
    if bg is not None:
        if interrupted:           # Ctrl-C reached the child too: its best plan so far
            try:
                take_background(2.0)
            except KeyboardInterrupt:
                pass
        if not bg.collected:
            log.info("concurrent integer master: stopped before it ended")
        bg.cancel()
        if bg.wall_s is not None:           # set only when its result was collected
            timings["concurrent"] = bg.wall_s
    timings["total"] = elapsed()

    objective = best_rep.objective if best_plan is not None and best_rep is not None else None
    gap = None if bound is None or objective is None else relative_gap(bound, objective)
    if best_plan is None:
        status = "no_plan"
    elif gap is not None and gap <= GAP_CLOSED:
        status = "optimal"
    else:
        status = "feasible"
    if best_plan is not None:
        best_plan = dataclasses.replace(best_plan, method="cg")
    return Result(status, best_plan, objective, bound, gap, lp_value if converged else None,
                  converged, stopped_by, source, best_rep if best_plan is not None else None,
                  cg.stats, timings,
                  {"columns": master.n_columns, "paths": n_paths, "dive_steps": dres.steps,
                   "dive_rounds": dres.rounds, "bp_skipped": int(skip_bp),
                   "bp_to_lns": int(bp_to_lns),
                   "concurrent": int(bg is not None),
                   "lns_tried": lns_info["tried"], "lns_improved": lns_info["improved"],
                   "lns_lifted": lns_info.get("lifted", 0),
                   **({} if tree is None else {
                       "bp_nodes": tree.nodes, "bp_open": tree.open_nodes,
                       "bp_unresolved": tree.unresolved, "bp_complete": tree.complete,
                       "bp_paced": int(slow == "pace"),
                       "bp_stalled": int(slow == "progress"), "bp_resumed": int(resumed)})},
                  message)


__all__ = ["POLICIES", "SolveParams", "solve"]
