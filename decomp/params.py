"""The options of :func:`decomp.solve.solve`, with the measurements behind their defaults."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from instances import InputError

from .lns import ORDERS


@dataclass(frozen=True)
class SolveParams:
    """Options of :func:`decomp.solve.solve` (the defaults are the measured ones,
    docs/benchmarks.md).

    Attributes
    ----------
    lp_share, dive_share, integer_share, bp_share
        Fractions of ``time_limit`` for the root column generation, the dive, the integer
        master (at least ``min_integer_s``) and branch-and-price; fix-and-reprice gets the
        rest. The dive's share is 0.1: on sf-small its dive ends by itself in 17-29 s of a
        300 s solve, and on sf-large with 15 UAVs the time a longer dive took (75 s, not
        integral) did more in fix-and-reprice (J 0.4051 and 0.4290 against 0.3656-0.3974 at
        300 s; 0.3842 against 0.3633 on sf-small with 6 UAVs at 60 s; docs/benchmarks.md).
    dive_max_s, integer_max_s
        With a ``time_limit``, at most this many seconds for the dive and for the integer
        master (None: their shares alone; the integer master still gets ``min_integer_s``).
        The time the dive leaves goes to the integer master, whose share ends where it did;
        with both caps it goes on to the phases after them, in the end to fix-and-reprice.
        The shares scale with the limit, but on sf-large with 15 UAVs a 600 s solve's dive
        (144 s) and integer master (231 s) did no better than a 300 s solve's (44 s and
        110 s), while fix-and-reprice, left 155 s, was still improving J; with
        ``dive_max_s=60, integer_max_s=120`` three 600 s solves ended at median J 0.4969
        against 0.4859 without (0.4861-0.5388 against 0.4521-0.4972; one-sided Mann-Whitney
        p 0.20, not significant; docs/benchmarks.md, "Fix-and-reprice on sf-large 15" and
        "The caps repeated at 600 s").
    lp_tol
        The root column generation stops once the least bound is within this (relative) of the
        master's value: the LP is solved to that precision (the integrality gap is far larger).
    offload_rows
        When the master has its offload rows at the locations without a ground link
        (:class:`~decomp.master.MasterLP`, a valid tightening): ``"tree"`` in the
        branch-and-price tree only (added when it starts; free, so without effect, while
        fix-and-reprice runs between its searches), ``"converged"`` once the root LP has
        converged without them (the root then goes on until it converges again, in its
        share, and every later phase has them), ``"start"`` from the first iteration, ``"off"``
        never (the default). They lower the LP bound (sf-micro with 3 UAVs: 0.5955 → 0.5913
        at the root, and its tree searched to the end proves the compact optimum 0.566216
        with them, 0.569835 without), but they change the path of the whole solve: from the
        start they cost 40-55% more root iterations on sf-small and, at 30 s, a worse bound
        and plan, and with any of the three the solve of sf-micro with 3 UAVs in ten nodes
        ended at a local optimum 0.562693 instead of the compact optimum (docs/benchmarks.md).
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
        improving J when the time ran out. Plans that may have θ = 0 (an objective of at
        most ε_tb, plus the floor's lift) do not start the stall's clock: SCIP can hold one
        for seconds before its first plan with θ > 0 (on sf-small with 3 UAVs at 30 s it
        stalled on J = 0.00025 in two of eight runs before this rule).
    integer_stall_share
        The stall is at most this share of the time limit (None: ``integer_stall_s``
        alone): 3 s at 30 s, and ``integer_stall_s`` from 300 s on. On sf-small with 3 UAVs
        at 30 s the concurrent master found its plan 4-7 s into its search and searched on
        to its limit, and so did the in-process master; with 3 s the in-process master
        stalled after 3.8-5.9 s in 3 of 8 runs and fix-and-reprice started at 14.6-16.6 s
        instead of 21.4 s (median J 0.1066 against 0.1056 in 8 runs each; level on sf-small
        6 and 9; docs/benchmarks.md, "Seconds left idle").
    integer_yields
        With a concurrent integer master and a time limit: the in-process integer master
        stops once the concurrent one has ended (before it or during its search) with a plan
        above every plan before it and above the in-process master's own so far (SCIP's
        objective, which is at least its plan's J), and the phases after it start from that
        plan with the time left (``repair(stop_when=…)``). On sf-small with 3 UAVs at 30 s
        the concurrent master found its plan (J 0.0579) 4-7 s into its search and ended at
        21.6 s, while the in-process master searched to 21.4 s for 0.0491. Cautious, as
        SCIP's objective under the optimistic offload is above its plan's J: it did not fire
        on sf-small; on sf-large with 10 UAVs at 300 s it stopped the in-process master 3-8
        s early in three runs, J level (median 0.2928 against 0.2929 without it).
    integer_zero_level
        While the best plan so far has θ = 0 (no plan has served every (window, zone) pair
        yet), the in-process integer master (and its twin, which searches the same MILP; not
        the concurrent master) maximises ``J + LIFT_WEIGHT · mean_p min(σ_p, level)`` with
        ``level`` this fraction of the bound on J (:func:`formulations.repair.repair`
        ``floor``; the objective of fix-and-reprice's plateau at zero,
        :attr:`lns_zero_level`), so that SCIP's search is led by the pairs it lifts, not by
        the tie-break alone. Its plan is still judged by its J. None (the default): J alone.
        Measured on sf-large with 5 UAVs (docs/benchmarks.md): one solve's integer master
        replayed at its 120 s with six SCIP seeds found θ > 0 with five of them at 0.1 and
        with three without; but in whole 300 s solves, where that master gets about 40 s
        beside the concurrent one, it found θ > 0 in none of three with 0.1 and in one of
        three without (J 0.0547 and 0.0510 at the medians), so it is not the default.
    integer_gap
        SCIP's relative gap limit on the integer master (None: 0).
    integer_node_limit
        A deterministic work limit on the integer master (SCIP nodes; with it and a root
        iteration limit the result does not depend on the machine's speed).
    integer_rens_nodes
        A node limit on SCIP's RENS heuristic in the in-process integer master
        (``heuristics/rens/maxnodes``; None: SCIP's, 5000 under its aggressive heuristics).
        On sf-large with 15 UAVs (no concurrent master, this master alone) six runs each at
        300 s ended at median J 0.4294 with SCIP's limit against 0.4055 with 200 nodes
        (0.3931-0.4597 against 0.3804-0.4272); the master found a plan above the
        heuristic's start plan in three of five runs with SCIP's limit that recorded it and
        in none of four with 200. Where the concurrent master's plan is the phases' best
        (sf-small with 6 and 9 UAVs at 30 s, sf-large with 10 at 300 s) the limit changed
        nothing measurable (docs/benchmarks.md, "The RENS cap in the concurrent master
        only").
    concurrent_rens_nodes
        The same limit in the concurrent integer master. On sf-large with 10 UAVs its
        first plan beyond the start plan is RENS's, found after 90 s of its search with
        SCIP's limit and after 38 s with 200 (0.2183 at 100 s against 0.1929); whole solves
        at 300 s with 200 in both masters ended at J 0.2816-0.2950 (median 0.2950) against
        0.2330-0.2829 (median 0.2397) in four runs each, and at 30 s on sf-small the median
        rose with 9 UAVs (0.6040 against 0.5832, three runs each; the least fell, 0.5481
        against 0.5693) and with 6 (0.3820 in all three, against 0.3732 once).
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
        run it). Beside the concurrent integer master, a tree left out gives its share to
        fix-and-reprice instead, when that share holds :data:`decomp.solve.LNS_MIN_UAVS` of
        its integer masters (2 with at most 3 UAVs: :func:`decomp.solve.lns_min_steps`); without
        one, the integer master keeps it (at 300 s on sf-large,
        J 0.4268 against 0.3806 with 15 UAVs and 0.2504 against 0.2286 with 10 under
        ``concurrent=False``, medians; docs/benchmarks.md). A tree that runs stops, too, once
        its measured pace (checked between nodes after a tenth of its share and three nodes,
        the first node left out) would solve fewer nodes than this; fix-and-reprice then gets
        the rest of the time.
        Either way the concurrent integer master is asked for its plan so far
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
        open nodes when fix-and-reprice ends with at least :data:`decomp.solve.RESUME_MIN_S`
        left, or time for :data:`decomp.solve.RESUME_MIN_NODES` nodes at the tree's pace when
        that is less (its neighbourhoods found nothing more: 77 s of 300 were left on
        sf-small with 3 UAVs, and 11 s of 60 on sf-micro with 2 after a tree that had used
        its whole share).
    node_repair_s
        Time limit of the integer master at each branch-and-price node.
    bp_warm_children
        Each branch-and-price node starts from its parent's last basis
        (:class:`~decomp.branching.BranchAndPrice`, ``warm_children``), not from the basis of
        the node solved before it.
    bp_turns
        Branch on the turns of the sorties (:class:`~decomp.branching.BranchAndPrice`,
        ``branch_turns``) once every visit count of a node is integral, instead of leaving it
        unresolved. Off by default: on sf-micro with 3 UAVs the tree searched to its end
        reached the same bound with and without them (0.569835 before the offload rows,
        0.566216 with them) and left more leaves unresolved (docs/benchmarks.md).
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
    lns_order
        The order fix-and-reprice's single passes free the UAVs in
        (:func:`decomp.lns.uav_order`): ``index``, ``most_dependents`` (first the UAV without
        whose service the most (window, zone) pairs would fall below θ) or
        ``fewest_dependents`` (the default). It matters where fix-and-reprice's time holds
        few passes (sf-large; sf-small at 30 s). In whole 300 s solves ``fewest_dependents``
        ended at a higher median J than ``index`` with every sf-large fleet: 15 UAVs 0.4572
        against 0.4249 (four runs each, one-sided p 0.057), 10 UAVs 0.3066 against 0.2950
        (three, 9 of 9 pairs), 5 UAVs 0.0915 against 0.0790 (three). On sf-small at 30 s (one
        to three steps) it was ahead with 9 UAVs, level with 6 and behind with 3 (0.0824
        against 0.0973; since fix-and-reprice uses the time to the limit, ahead at the median:
        0.1056 in 5 of 7 runs against 0.0973 in 3, behind in two of three alternating pairs);
        docs/benchmarks.md, "The order of the UAVs in every case"
        and "Fix-and-reprice to the time limit".
    lns_second_search
        On a machine with at least two cores, search each fix-and-reprice integer master a
        second time at once, in a child process with another seed
        (:data:`decomp.solve.LNS_SECOND_PARAMS`), and keep the better plan. Off by default: at
        300 s on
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
    lns_restarts
        When fix-and-reprice ends at a local optimum with time left, start it again from the
        next best of the other phases' checked plans (the constructive plans, the integer
        masters', the tree's), up to this many times (:func:`decomp.lns.improve`
        ``restarts``). When a stopped tree would resume after fix-and-reprice, it resumes
        first, and the restarts take the rest of the time (at least one step's) once its
        bound falls too slowly (at the tree's own rate so far, the fall since its first node
        over all its time, it would close less than ``bp_min_progress`` of the gap in the
        time left; with ``bp_min_progress=None`` only once the tree ends); what they leave
        goes to the tree again. Off by default: it trades bound for plans, and the plans'
        gain is within the noise but on sf-micro. Measured (single runs, 2026-12-22,
        docs/benchmarks.md): sf-micro with 3 UAVs at 60 s under ``flexible`` the optimum
        0.566216 against 0.565189 (three runs), but a gap of 4.9% against 3.4% (the tree
        stopped after 11 nodes); sf-small with 3 UAVs at 300 s J 0.1317 and 0.1650 against
        0.1317 (the same start plan twice, with the pool grown between); sf-micro with 2 UAVs
        under ``full`` unchanged (the tree to its end, the optimum).
    concurrent
        On a machine with at least two cores, run a second integer master in a separate
        process (:class:`formulations.background.BackgroundRepair`) from the end of the root
        column generation to the end of branch-and-price's share (with no ``time_limit``: for
        ``integer_time_limit``), on the root LP's paths and the start plan, with SCIP's root
        cuts off (:data:`decomp.solve.CONCURRENT_PARAMS`); its plan, checked, replaces the
        incumbent when it is better. SCIP and the labeling use one core each, so the second
        one otherwise idles (docs/benchmarks.md, "A concurrent integer master").
    concurrent_max_paths
        The concurrent integer master is not started when the root LP has more paths than
        this (None: any number). At 300 s on sf-large with 15 UAVs (272-293 root paths, more
        than ``integer_rounding_root_lp`` candidates, so the in-process integer master rounds
        nearly the same LP) the in-process plans were worse beside the second process in
        three runs of three (J 0.2846-0.2991 against 0.3462 and 0.4203 alone), and so were the
        results (0.3646-0.3949 against 0.4084 and 0.4268); with 10 UAVs (207 root paths) the
        result was better (0.2409 against 0.1363), as on sf-small (84-125; single runs,
        docs/benchmarks.md).
    concurrent_first_theta
        With a time limit, when the start plan of the concurrent integer master has θ = 0,
        its search ends at its first selection that cannot have θ = 0 whose exact
        completion has θ > 0 too (:func:`formulations.repair.repair` ``stop_above``: a
        selection that completes to θ = 0 lets the search resume), and its plan is taken at
        the solve's next poll instead of after the stall. On sf-large with 5 UAVs at 300 s
        it found its first such plan (J 0.0518) 74 s into its search and held it for the
        30 s stall, while fix-and-reprice, which took it from there, gained about 0.01 per
        13 s step. Off by default: whole solves did not show a gain. On sf-small with 3 UAVs
        at 30 s the median J was 0.0950 against 0.1066 (six runs each); on sf-large with 5
        at 300 s, 0.0839 against 0.0915 (one run each). The concurrent master's search is
        cut short and the second core then idles (docs/benchmarks.md, "A concurrent master
        from θ = 0" and "The concurrent master's first completed plan with θ > 0").
    concurrent_into_lns
        When fix-and-reprice starts before the concurrent integer master's time is up (the
        tree's share goes to it, or a tree stopped early), that master is asked for its plan
        so far; unless at most this many of fix-and-reprice's steps (``lns_step_share`` of
        the time limit, at most ``lns_repair_s``) are left of its time and it found its
        latest plan at most :data:`decomp.solve.INTO_LNS_QUIET_STEPS` steps ago (or has
        none yet): then it searches on beside fix-and-reprice, which is asked before each
        step whether it has ended with a better plan, and then goes on from that plan
        (:func:`decomp.lns.improve` ``arrivals``; when fix-and-reprice ends first, the solve
        waits for the master's end, then asks). But a master whose latest selection cannot
        have θ = 0 (:meth:`~formulations.background.BackgroundRepair.latest_objective`; its
        exact completion may still fall back to θ = 0) is asked at once while the solve's
        best plan has θ = 0: fix-and-reprice would only wait for it.
        None: always asked. Not with ``lns_second_search`` or ``lns_pipeline`` (they use the
        second core). With the defaults it acts only after a tree stopped early, while the
        concurrent master is near its end and still finding plans (at 120 s on sf-small that
        master had ended long before fix-and-reprice started). Measured at 30 s with
        ``LNS_MIN_UAVS = 2`` on sf-small with 9 UAVs: asking at once lost 0.076 of J at the
        median (0.5250 in 8 runs against 0.6006 in 16 of the defaults); with this rule 0.5919
        (16 runs). With 3 UAVs, asking at once for the master's plan with θ > 0 raised the
        median from 0.1056 to 0.1093 in 12 runs each (docs/benchmarks.md, "The concurrent
        master's plan with θ > 0 handed on at once").
    integer_twin
        With ``concurrent`` on and no concurrent integer master started (too many root paths,
        ``concurrent_max_paths``), a second search of the in-process integer master's own
        selection runs in a child process beside it, with the same candidates, hint, time
        limit and ``integer_rens_nodes`` but SCIP's root cuts off and another seed
        (:data:`decomp.solve.TWIN_PARAMS`): the second core otherwise idles while SCIP
        searches. The in-process master's plan is offered first, then the twin's (asked for
        its plan so far at the end of the master's limit, or at once when the master proved
        its MILP optimal), each checked. On sf-large with 15 UAVs at 300 s the twin's plan
        was the better one in 3 of 3 runs (0.4137-0.4204 against the in-process masters'
        0.3358-0.4106 of the runs without it) and J 0.4638 against 0.4335 at the median
        (docs/benchmarks.md).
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
    dive_max_s: float | None = None
    integer_max_s: float | None = None
    bp_share: float = 0.25
    lp_tol: float = 1e-4
    offload_rows: str = "off"
    beta: float = 0.5
    heuristic_labels: int | None = 8
    max_active: int | None = 3000
    dive: bool = True
    max_dive_steps: int = 100
    dive_batch: float | None = 0.3
    integer_time_limit: float = 60.0
    min_integer_s: float = 2.0
    integer_stall_s: float | None = 30.0
    integer_stall_share: float | None = 0.1
    integer_yields: bool = True
    integer_zero_level: float | None = None
    integer_gap: float | None = None
    integer_node_limit: int | None = None
    integer_rens_nodes: int | None = None
    concurrent_rens_nodes: int | None = 200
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
    bp_turns: bool = False
    lns_rounds: int = 10
    lns_pairs: bool = True
    lns_lift: float | None = None
    lns_zero_level: float | None = 0.1
    lns_stall: float | None = None
    lns_near: int = 0
    lns_order: str = "fewest_dependents"
    lns_second_search: bool = False
    lns_repair_s: float = 10.0
    lns_step_share: float | None = 0.1
    lns_relay_columns: bool = False
    lns_pipeline: bool = False
    lns_restarts: int = 0
    concurrent: bool = True
    concurrent_max_paths: int | None = 250
    concurrent_first_theta: bool = False
    concurrent_into_lns: float | None = 3.0
    integer_twin: bool = True
    pricing_threads: int | None = None
    log_every_s: float = 1.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and math.isnan(v):
                raise ValueError(f"{f.name} must be a number, not nan")
        shares = (self.lp_share, self.dive_share, self.integer_share, self.bp_share)
        if min(shares) < 0 or sum(shares) > 1:
            raise ValueError("lp_share, dive_share, integer_share and bp_share must be >= 0 "
                             "with a sum of at most 1")
        for name in ("dive_max_s", "integer_max_s"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be > 0 and finite, or None")
        if not 0 <= self.beta < 1:
            raise ValueError(f"beta must be in [0, 1), got {self.beta}")
        if self.heuristic_labels is not None and self.heuristic_labels < 1:
            raise ValueError("heuristic_labels must be >= 1 or None")
        if self.max_active is not None and self.max_active < 1:
            raise ValueError("max_active must be >= 1 or None")
        if self.concurrent_into_lns is not None and not self.concurrent_into_lns >= 0:
            raise ValueError("concurrent_into_lns must be >= 0 or None")
        if self.integer_rounding is not None and not 0 < self.integer_rounding <= 1:
            raise ValueError("integer_rounding must be None or in (0, 1]")
        if self.integer_rounding_free is not None and self.integer_rounding_free < 0:
            raise ValueError("integer_rounding_free must be >= 0 or None")
        if self.lns_lift is not None and self.lns_lift < 0:
            raise ValueError("lns_lift must be >= 0 or None")
        if self.lns_zero_level is not None and not 0 < self.lns_zero_level <= 1:
            raise ValueError("lns_zero_level must be in (0, 1] or None")
        if self.integer_zero_level is not None and not 0 < self.integer_zero_level <= 1:
            raise ValueError("integer_zero_level must be in (0, 1] or None")
        if self.lns_stall is not None and self.lns_stall < 0:
            raise ValueError("lns_stall must be >= 0 or None")
        if self.lns_near < 0:
            raise ValueError("lns_near must be >= 0")
        if self.lns_restarts < 0:
            raise ValueError("lns_restarts must be >= 0")
        if self.integer_stall_share is not None and not self.integer_stall_share > 0:
            raise ValueError("integer_stall_share must be > 0 or None")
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
        for name in ("integer_rens_nodes", "concurrent_rens_nodes"):
            if getattr(self, name) is not None and getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0 or None")
        if self.concurrent_max_paths is not None and self.concurrent_max_paths < 0:
            raise ValueError("concurrent_max_paths must be >= 0 or None")
        if self.offload_rows not in ("tree", "converged", "start", "off"):
            raise ValueError(f"offload_rows must be tree, converged, start or off, not "
                             f"{self.offload_rows!r}")
        if self.integer_relay not in ("exact", "optimistic"):
            raise ValueError(f"integer_relay must be exact or optimistic, not "
                             f"{self.integer_relay!r}")
        if self.lns_order not in ORDERS:
            raise ValueError(f"lns_order must be one of {', '.join(ORDERS)}, "
                             f"not {self.lns_order!r}")



_TRUE, _FALSE = ("true", "yes", "on", "1"), ("false", "no", "off", "0")


def _parse_value(name: str, kind: str, text: str, option: str) -> Any:
    """``text`` as a value of the field ``name``, whose annotation is ``kind``."""
    t = text.strip()
    if t.lower() == "none":
        if "None" not in kind:
            raise InputError(f"{option} {name}", f"cannot be None (it is a {kind})")
        return None
    base = kind.replace("| None", "").strip()
    if base == "bool":
        if t.lower() in _TRUE:
            return True
        if t.lower() in _FALSE:
            return False
        raise InputError(f"{option} {name}", f"expected true or false, got {text!r}")
    if base in ("int", "float"):
        try:
            return int(t) if base == "int" else float(t)
        except ValueError:
            what = "an integer" if base == "int" else "a number"
            orn = " or none" if "None" in kind else ""
            raise InputError(f"{option} {name}", f"expected {what}{orn}, got {text!r}") from None
    return t


def parse_params(items: Iterable[str], base: SolveParams | None = None,
                 option: str = "param") -> SolveParams:
    """``base`` (default: the defaults) with ``FIELD=VALUE`` items applied, e.g.
    ``["bp_time_limit=300", "concurrent=false", "lns_stall=none"]``; ``option`` names the
    items in error messages (e.g. the command line's ``--param``).

    Raises
    ------
    InputError
        An item that is not ``FIELD=VALUE``, an unknown field, a value of the wrong type, or
        options that :class:`SolveParams` rejects (its reason is kept).
    """
    fields = {f.name: str(f.type) for f in dataclasses.fields(SolveParams)}
    changes: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise InputError(option, f"expected FIELD=VALUE, got {item!r}")
        if name not in fields:
            raise InputError(f"{option} {name}", "not an option of SolveParams (see "
                             "`python -c 'import decomp; help(decomp.SolveParams)'`)")
        changes[name] = _parse_value(name, fields[name], text, option)
    try:
        return dataclasses.replace(base or SolveParams(), **changes)
    except ValueError as e:
        raise InputError(option, str(e)) from None


__all__ = ["SolveParams", "parse_params"]
