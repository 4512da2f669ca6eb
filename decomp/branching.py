"""Branch-and-price over the master: branching on the number of UAVs at an airborne node.

Price-and-branch cannot close more than the root LP's integrality gap. :class:`BranchAndPrice`
searches a tree of restricted masters instead, each node solved by column generation to its own
Lagrangian bound:

- **Branching object**: ``v(c, k, l) = Σ_s [s of class c airborne at (k, l)]·x_s``, the UAVs of
  class ``c`` at location ``l`` in epoch ``k``. Every plan has integral ``v``, so the children
  ``v ≤ ⌊v*⌋`` and ``v ≥ ⌈v*⌉`` split the plans of a node between them. The rows are robust: their
  dual is a reward per visit of ``(k, l)`` (:attr:`Duals.visit`), a constant of the node that the
  labeling adds to the node value, so pricing, dominance and the bound are unchanged.
- **Why this object**: with ``v`` integral the service a node's columns offer is achievable by
  that many UAVs there (the node LP's polytope is convex, so a fractional mix of ``c`` UAVs'
  service is ``c`` UAVs' service); what the LP still relaxes is the split of the visits into
  battery-feasible sorties and the relay, which the integer master settles.
- **Turns, once the visits are integral**: ``t(c, k, l1, l2, l3)``, the sorties of class ``c``
  at ``l1``, ``l2``, ``l3`` in epochs ``k − 1``, ``k``, ``k + 1`` (a depot at either end). Where
  two paths meet the LP can pair their halves both ways at once, with every visit count
  integral; the turn counts split that (:meth:`BranchAndPrice._turn_candidate`). Their dual
  depends on where a label came from, so dominance compares only labels from the same
  location at the nodes they touch, and pricing runs the reference labeling below them
  (:mod:`decomp.pricing.labeling`). An option (``branch_turns``), off by default: on sf-micro
  the unresolved leaves were the master's relaxed offload, which the offload rows of
  :class:`~decomp.master.MasterLP` remove, not the pairing.
- **Bounds**: a node's Lagrangian bound (any exact pricing round of its column generation, with
  its branching rows dualised) bounds J over the node's plans. The branching rows and the
  delivery rows carry penalised slacks (:meth:`MasterLP.enable_penalties`), so a node's master is
  never infeasible and stays a relaxation. The tree's bound is the largest bound of the open nodes,
  of the *unresolved* leaves (integral ``v`` (and turns, with ``branch_turns``) but no plan
  reaching their bound: no object is left to branch on) and of the incumbent; it only falls.
- **Search**: best bound first (ties: deeper first), pruning a node once its bound is within
  :data:`~decomp.result.GAP_CLOSED` of the incumbent, during its column generation as well.
- **Plans**: at every node whose positive paths were not tried yet, ``try_plan`` (the integer
  master on those paths, in :func:`decomp.solve.solve`) may find a better incumbent; a node whose
  plan reaches its bound is closed.

The plan is proven optimal only when the tree's bound meets the incumbent.
"""

from __future__ import annotations

import heapq
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .columns import turns
from .generation import ColumnGeneration
from .master import END, START, TURN, VISIT, SavedBasis
from .result import GAP_CLOSED

log = logging.getLogger("uavdecomp")

_FRAC = 1e-6

#: A branching decision: the row (:meth:`MasterLP.branch_row`: kind, class, i, k) and the
#: lower and upper bound it gets.
Decision = tuple[str, int, int, int, float, float]


@dataclass
class Node:
    """An open node of the tree.

    Attributes
    ----------
    bound
        A valid upper bound on J over the node's plans (its parent's until it is solved).
    depth
        Decisions from the root.
    decisions
        The branching decisions on the path from the root.
    ident
        Creation order (the heap's last tie-break).
    basis
        The parent's last basis, which the node's first solve starts from unless the parent
        was the node solved just before (None: the basis the master has).
    parent
        The parent's ``ident`` (-1 for the root).
    """

    bound: float
    depth: int
    decisions: tuple[Decision, ...]
    ident: int
    basis: SavedBasis | None = field(default=None, repr=False, compare=False)
    parent: int = -1

    def sort_key(self) -> tuple[float, int, int]:
        return (-self.bound, -self.depth, self.ident)

    def limits(self) -> dict[tuple[str, int, int, int], tuple[float, float]]:
        """The bounds on each branched row (the tightest along the path)."""
        out: dict[tuple[str, int, int, int], tuple[float, float]] = {}
        for kind, c, i, k, lo, up in self.decisions:
            a, b = out.get((kind, c, i, k), (-math.inf, math.inf))
            out[(kind, c, i, k)] = (max(a, lo), min(b, up))
        return out


@dataclass
class TreeResult:
    """What :meth:`BranchAndPrice.run` did.

    Attributes
    ----------
    bound
        The tree's upper bound on J (valid; None when not even the root node was solved).
    complete
        The tree was searched to the end: ``bound`` is the incumbent's J unless unresolved
        leaves remain.
    nodes, pruned, branched, unresolved
        Nodes solved, pruned by bound, branched on, and leaves left unresolved.
    open_nodes
        Nodes still open when the search stopped.
    stopped_by
        ``"complete"``, ``"time_limit"``, ``"node_limit"`` or ``"gap"`` (:func:`decomp.solve`
        sets ``"pace"`` or ``"progress"`` when it stopped the tree for its pace or for its
        bound's slow fall).
    positive
        Pool indices positive in some node LP (candidates for a later integer master).
    """

    bound: float | None = None
    complete: bool = False
    nodes: int = 0
    pruned: int = 0
    branched: int = 0
    unresolved: int = 0
    open_nodes: int = 0
    stopped_by: str = "complete"
    positive: set[int] = field(default_factory=set)


class BranchAndPrice:
    """Best-first branch-and-price on the master of ``cg`` (module doc).

    Parameters
    ----------
    cg
        The column generation whose root master has converged (phase two).
    root_bound
        The root's valid bound (the tree's starting bound).
    incumbent
        Returns the best J found so far (None without a plan).
    try_plan
        Called with the pool indices positive in a node LP; runs the integer master on them and
        returns the J of the plan it found (or None). It updates the incumbent itself.
    penalty
        The slack penalty of the branching and delivery rows (:meth:`MasterLP.enable_penalties`).
    max_node_iterations
        Column generation iterations per node (a node stopped by it stays open with the least
        bound it reached, and is not solved again: it is left unresolved).
    plan_every
        ``try_plan`` runs at every node whose visits are integral, and at the first node
        solved and then every ``plan_every``-th (None: only the integral ones); see
        ``plan_backoff``.
    plan_backoff
        After a periodic ``try_plan`` that does not raise the incumbent, the interval to the
        next one is multiplied by this (1: a fixed interval); a plan that raises it resets the
        interval to ``plan_every``. On sf-micro with 2 UAVs the 16 periodic integer masters
        of a 60 s tree took a third of its time and none raised the incumbent
        (docs/benchmarks.md).
    node_beta
        Wentges smoothing weight inside the nodes (a node starts near its parent's optimum, so
        smoothing mostly adds iterations there; measured in docs/benchmarks.md).
    node_lp_tol
        A node's column generation stops once its Lagrangian bound is within this (relative)
        of its LP value: the node is branched on with that bound, which is valid whatever the
        tolerance (tailing off is cut short). A node with nothing left to branch on goes on at
        the root's tolerance before it is left unresolved.
    warm_children
        A node's children start their first solve from its last basis (kept with them,
        :meth:`MasterLP.save_basis`), not from that of the node solved just before. Best-first
        search jumps across the tree: on sf-micro with 2 UAVs 115 of 119 nodes were not a child
        of the node before, and their first dual re-solve took about 720 iterations and 110 ms,
        more than the rest of their column generation (docs/benchmarks.md).
    branch_turns
        Once every visit count is integral, branch on the turn counts (:meth:`_turn_candidate`)
        before a leaf is left unresolved. Turn rows make pricing run the reference labeling
        (:func:`decomp.pricing.fast.price_fast`) in the nodes below them.
    """

    def __init__(self, cg: ColumnGeneration, root_bound: float,
                 incumbent: Callable[[], float | None],
                 try_plan: Callable[[Sequence[int]], float | None], *,
                 penalty: float = 10.0, max_node_iterations: int = 200,
                 plan_every: int | None = 10, plan_backoff: float = 2.0,
                 node_beta: float = 0.0, node_lp_tol: float = 1e-3,
                 warm_children: bool = True, branch_turns: bool = False) -> None:
        if cg.master.phase != 2:
            raise ValueError("branch-and-price starts from a phase-two master")
        self.cg, self.master = cg, cg.master
        self.incumbent, self.try_plan = incumbent, try_plan
        self.max_node_iterations = max_node_iterations
        if plan_every is not None and plan_every < 1:
            raise ValueError(f"plan_every must be None or >= 1, not {plan_every!r}")
        if not (math.isfinite(plan_backoff) and plan_backoff >= 1):
            raise ValueError(f"plan_backoff must be finite and >= 1, not {plan_backoff!r}")
        self.plan_every, self.plan_backoff = plan_every, plan_backoff
        # the periodic plans: the node count at which the next one runs, and the interval
        self._plan_at, self._plan_gap = 1, float(plan_every or 0)
        self.master.enable_penalties(penalty)
        self._node_beta, self._node_tol = node_beta, node_lp_tol
        self._warm = warm_children
        self.turns = branch_turns
        self._last_solved = -1          # ident of the node whose solve the master holds
        self._root_beta, self._root_tol = cg.beta, cg.lp_tol
        self._heap: list[tuple[tuple[float, int, int], Node]] = []
        self._next = 0
        self._unresolved: list[float] = []
        self._tried: set[frozenset[tuple[object, ...]]] = set()
        self._push(Node(root_bound, 0, (), self._new_id()))
        self.result = TreeResult(bound=root_bound)

    # ------------------------------------------------------------------ the tree
    def _new_id(self) -> int:
        self._next += 1
        return self._next - 1

    def _push(self, node: Node) -> None:
        heapq.heappush(self._heap, (node.sort_key(), node))

    def _closed(self, bound: float) -> bool:
        inc = self.incumbent()
        return inc is not None and bound - inc <= GAP_CLOSED * max(1.0, abs(bound))

    def bound(self) -> float:
        """The tree's bound now: the largest of the open nodes, unresolved leaves, incumbent."""
        vals = [n.bound for _, n in self._heap] + self._unresolved
        inc = self.incumbent()
        if inc is not None:
            vals.append(inc)
        return max(vals) if vals else -math.inf

    # ------------------------------------------------------------------ one node
    def _solve_node(self, node: Node, deadline: Callable[[], bool]) -> tuple[str, float]:
        """Column generation at ``node``: ("pruned" | "solved" | "stopped", bound)."""
        m, cg = self.master, self.cg
        m.clear_branch_bounds()
        for (kind, c, i, k), (lo, up) in node.limits().items():
            m.set_branch_bounds(kind, c, i, k, lo, up)
        if node.basis is not None and node.parent != self._last_solved:
            # (right after the parent the master still has that basis, and highspy its
            # factorisation and dual edge weights, which a basis set anew loses)
            m.restore_basis(node.basis)
        node.basis = None
        self._last_solved = node.ident
        cg.begin_node()
        return self._iterate(node.bound, deadline)

    def _iterate(self, bound: float, deadline: Callable[[], bool]) -> tuple[str, float]:
        """The node's column generation from where it is: ("pruned" | "solved" | "stopped",
        the least of ``bound`` and the node's Lagrangian bounds)."""
        cg = self.cg
        for _ in range(self.max_node_iterations):
            oc = cg.iterate("node")
            if cg.node_bound is not None:
                bound = min(bound, cg.node_bound)
            if oc.failed:
                # the penalised master cannot be infeasible: a numerical failure; keep the bound
                return "stopped", bound
            if self._closed(bound):
                return "pruned", bound
            if oc.converged:
                return "solved", bound
            if deadline():
                return "stopped", bound
        return "stopped", bound

    def _branch_candidate(self, x: np.ndarray) -> tuple[str, int, int, int, float] | None:
        """The row to branch on, or None when every departure, landing, visit and turn count is
        integral: the most fractional departure or landing count first (the coarsest decision:
        when a UAV takes off or lands), then the most fractional visit count (ties: earliest
        epoch), then the most fractional turn count (:meth:`_turn_candidate`)."""
        m = self.master
        dep, land = m.pool.departures(x, m.n_classes)
        for kind, arr in (("flow", np.stack([dep, land])), (VISIT, None)):
            if arr is None:
                arr = m.pool.occupancy(x, m.n_classes)
            frac = np.abs(arr - np.round(arr))
            if float(frac.max(initial=0.0)) <= _FRAC:
                continue
            score = np.where(frac > _FRAC, 0.5 - np.abs(arr - np.floor(arr) - 0.5), -1.0)
            if kind == VISIT:
                # (class, epoch, location) scanned epoch-major: the earliest of equal scores
                c, k, loc = np.unravel_index(int(np.argmax(score)), score.shape)
                return VISIT, int(c), int(k), int(loc), float(arr[c, k, loc])
            # (start|end, class, depot, epoch): order epoch-major for the tie-break
            order = np.moveaxis(score, 3, 0)
            k, side, c, b = np.unravel_index(int(np.argmax(order)), order.shape)
            return (START if side == 0 else END), int(c), int(b), int(k), \
                float(arr[side, c, b, k])
        return self._turn_candidate(x) if self.turns else None

    def _turn_candidate(self, x: np.ndarray) -> tuple[str, int, int, int, float] | None:
        """The most fractional turn count (ties: earliest epoch, then the smallest key), as
        ``("turn", class, k·L + l2, l1·L + l3, value)``; None when all are integral.

        With every visit integral the LP can still pair the UAVs' paths wrongly where they
        meet: two UAVs at ``(k, l2)``, one from ``a`` and one from ``b``, each going on to
        ``c`` or ``d``, mixed as half a→c, b→d and half a→d, b→c. Every visit and move count is
        then integral, while the sorties, with their batteries and packs, are not (seen at the
        unresolved leaves of sf-micro with 3 UAVs). The turn counts split them."""
        m = self.master
        L = self.cg.inst.n_locations
        acc: dict[tuple[int, int, int, int, int], float] = {}
        cls = m.pool.uav_class
        for j in np.flatnonzero(x > _FRAC):
            c = int(cls[j])
            for k, l1, l2, l3 in turns(m.pool.sorties[int(j)]):
                key = (k, c, l2, l1, l3)
                acc[key] = acc.get(key, 0.0) + float(x[j])
        best: tuple[float, tuple[int, int, int, int, int]] | None = None
        for key in sorted(acc):
            v = acc[key]
            frac = abs(v - round(v))
            if frac <= _FRAC:
                continue
            score = 0.5 - abs(v - math.floor(v) - 0.5)
            if best is None or score > best[0] + 1e-12:
                best = (score, key)
        if best is None:
            return None
        k, c, l2, l1, l3 = best[1]
        return TURN, c, k * L + l2, l1 * L + l3, acc[best[1]]

    def _plan(self, x: np.ndarray, periodic: bool = False) -> float | None:
        pos = [j for j in range(len(x)) if x[j] > _FRAC]
        self.result.positive.update(pos)
        key = frozenset(self.master.pool.path_key(j) for j in pos)
        if key in self._tried:
            return None
        self._tried.add(key)
        before = self.incumbent()
        j = self.try_plan(pos)
        if periodic and self.plan_every is not None:
            after = self.incumbent()
            raised = after is not None and (before is None or after > before + 1e-12)
            # (capped: a large factor must not overflow round() after a few plans)
            self._plan_gap = float(self.plan_every) if raised else \
                min(self._plan_gap * self.plan_backoff, 1e15)
            self._plan_at = self.result.nodes + max(1, round(self._plan_gap))
        return j

    # ------------------------------------------------------------------ the search
    def run(self, deadline: Callable[[], bool], max_nodes: int | None = None,
            on_node: Callable[[TreeResult], None] | None = None) -> TreeResult:
        """Search until the tree is done, ``deadline()`` or ``max_nodes`` nodes (in all).

        The master is left with its branching rows free (the root master, with more columns).
        A later call goes on with the open nodes: columns added to the master meanwhile are
        sorties like any other, so the nodes' bounds stay valid."""
        res = self.result
        cg = self.cg
        self._last_solved = -1          # the master may have changed since an earlier call
        self._root_beta, self._root_tol = cg.beta, cg.lp_tol
        cg.beta, cg.lp_tol = self._node_beta, self._node_tol
        try:
            while self._heap:
                if deadline():
                    res.stopped_by = "time_limit"
                    break
                if max_nodes is not None and res.nodes >= max_nodes:
                    res.stopped_by = "node_limit"
                    break
                _, node = heapq.heappop(self._heap)
                if self._closed(node.bound):
                    res.pruned += 1
                    continue
                try:
                    state, bound = self._solve_node(node, deadline)
                    res.nodes += 1
                    if state == "solved":
                        self._expand(node, bound, deadline)
                except BaseException:
                    # Ctrl-C inside the node (its pricing, its plan's MILP): it is open again
                    # with the bound it had, or the tree's bound would lose it (measured: the
                    # incumbent became the bound, below the optimum, and "optimal" followed)
                    self._push(node)
                    raise
                if state == "pruned":
                    res.pruned += 1
                elif state == "stopped":
                    # out of time (or iterations) inside the node: it stays open with its bound
                    node.bound = bound
                    if deadline():
                        self._push(node)
                        res.stopped_by = "time_limit"
                        break
                    self._unresolved.append(bound)
                    res.unresolved += 1
                res.bound = self.bound()
                res.open_nodes = len(self._heap)
                if math.isfinite(res.bound):
                    self.cg.note_upper_bound(res.bound, "tree")
                if on_node is not None:
                    on_node(res)
                if res.bound is not None and self._closed(res.bound):
                    res.stopped_by = "gap" if self._heap or self._unresolved else "complete"
                    break
        finally:
            self.master.clear_branch_bounds()
            self.cg.end_nodes()
            self.cg.beta, self.cg.lp_tol = self._root_beta, self._root_tol
        res.bound = self.bound()
        if math.isfinite(res.bound):
            self.cg.note_upper_bound(res.bound, "tree")
        res.open_nodes = len(self._heap)
        res.complete = not self._heap
        if res.complete and res.stopped_by != "gap":
            res.stopped_by = "complete"
        return res

    def _refine(self, bound: float, deadline: Callable[[], bool]) -> float:
        """Go on with the node's column generation at the root's LP tolerance (a leaf whose
        bound, at the nodes' looser tolerance, is not yet met by a plan)."""
        cg = self.cg
        tol, cg.lp_tol = cg.lp_tol, self._root_tol
        try:
            return self._iterate(bound, deadline)[1]
        finally:
            cg.lp_tol = tol

    def _lp_point(self) -> np.ndarray:
        sol = self.master.solution            # the node's last master solution
        x = np.zeros(len(self.master.pool))   # columns priced after that solve are at 0
        x[:len(sol.x)] = sol.x
        return x

    def _expand(self, node: Node, bound: float, deadline: Callable[[], bool]) -> None:
        x = self._lp_point()
        cand = self._branch_candidate(x)
        if cand is None and self._root_tol < self.cg.lp_tol and not self._closed(bound):
            bound = self._refine(bound, deadline)
            if self._closed(bound):
                self.result.pruned += 1
                return
            x = self._lp_point()
            cand = self._branch_candidate(x)
        # the first node solved, then at the (backed-off) interval; nodes counts this one
        periodic = self.plan_every is not None and self.result.nodes >= self._plan_at
        j = self._plan(x, periodic) if cand is None or periodic else None
        if j is not None and bound - j <= GAP_CLOSED * max(1.0, abs(bound)):
            self.result.pruned += 1           # its plan reaches its bound: the node is closed
            return
        if self._closed(bound):
            self.result.pruned += 1
            return
        if cand is None:
            # integral visits and no plan reaching the bound (at the root's tolerance): nothing
            # left to branch on
            self._unresolved.append(bound)
            self.result.unresolved += 1
            log.debug("b&p node %d unresolved at %.6f", node.ident, bound)
            return
        kind, c, i, k, v = cand
        self.result.branched += 1
        lo, up = math.floor(v), math.ceil(v)
        basis = self.master.save_basis() if self._warm else None
        for dec in ((kind, c, i, k, -math.inf, float(lo)), (kind, c, i, k, float(up), math.inf)):
            self._push(Node(bound, node.depth + 1, (*node.decisions, dec), self._new_id(),
                            basis, node.ident))


__all__ = ["BranchAndPrice", "Node", "TreeResult"]
