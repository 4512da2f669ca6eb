"""Pricing by labeling: longest paths over the DAG of airborne nodes (DECOMPOSITION.md, "Pricing").

One run per start ``(b0, k0)`` and equipment set ``Q``. A label at airborne node ``(k, l)`` holds
the reward so far ``R`` (ψ(b0, k0) + node values + α of the packs taken), ``E0 = Σ e0`` and
``E1 = Σ e1`` over the legs so far, the load ``w`` and the set ``C`` of packs taken (a bitmask over
the deliveries with α > 0). Packs are decided at ``(k, f(p))`` with ``a(p) ≤ k ≤ b(p)``; their
energy is paid retroactively, since a label's energy is always ``E0 + E1·w``. Labels are pruned when
``E0 + E1·w + back(l, w) > E`` or when no depot can be reached by ``T − 1``, and by dominance
(R ≥, E0 ≤, E1 ≤, C ⊆) at the same ``(k, l)``. Closing into depot ``b1`` at ``k1`` subtracts
ψ(b1, k1). This is the plain-Python reference implementation: readable first, fast second.

Turn rewards (the duals of branching rows on turns, :attr:`Duals.turn`) depend on where a label
came from: a label at ``(k, l2)`` whose parent was at ``l1`` gets ``t(k, l1, l2, l3)`` when it moves
on to ``l3`` (or lands there). So at a node with turn rewards, dominance compares only labels
with the same previous location; elsewhere the previous location no longer matters and
dominance is as above.
"""

from __future__ import annotations

import dataclasses
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from formulations.plan import Sortie
from instances import Instance

from ..columns import Column
from ..duals import Duals
from .node_value import NodeValue, node_value

#: The four equipment sets of the flexible policy.
ALL_EQUIPMENT_SETS: tuple[tuple[str, ...], ...] = ((), ("radio",), ("camera",), ("radio", "camera"))

#: Dominance uses E1 (only switched off by the test that shows why it is needed).
DOMINANCE_USES_E1 = True

_EPS = 1e-12
#: Columns are returned when their reduced cost exceeds this.
POSITIVE = 1e-9


class Label:
    """A partial sortie ending at airborne node (k, l)."""

    __slots__ = ("R", "S", "E0", "E1", "w", "C", "loc", "k", "parent", "served")

    def __init__(self, R: float, S: float, E0: float, E1: float, w: float, C: int, loc: int,
                 k: int, parent: Label | None, served: tuple[tuple[int, int], ...]) -> None:
        # S = Σ q·μ, the served work: the tie-break, compared after R (lexicographically).
        self.R, self.S, self.E0, self.E1, self.w, self.C = R, S, E0, E1, w, C
        self.loc, self.k, self.parent, self.served = loc, k, parent, served

    def better(self, o: Label) -> bool:
        """(R, S) at least o's, lexicographically (R within _EPS)."""
        return self.R > o.R + _EPS or (self.R >= o.R - _EPS and self.S >= o.S - _EPS)

    def dominates(self, o: Label) -> bool:
        return (self.better(o) and self.E0 <= o.E0 + _EPS
                and (not DOMINANCE_USES_E1 or self.E1 <= o.E1 + _EPS)
                and (self.C & ~o.C) == 0)


@dataclass
class PricingResult:
    """What one pricing call found.

    Attributes
    ----------
    columns
        Columns with reduced cost > ``min_reduced_cost``: the best per ``(b0, k0, Q, k1)``, best
        first (ties towards more served work).
    best_by_interval
        (k0, k1) -> best reduced cost over all sorties from k0 to k1 (any depots, any Q); only the
        intervals with a feasible sortie appear. Exact when ``exact``.
    best_by_arc
        (b0, k0, b1, k1) -> best reduced cost (depots as location ids), for the tighter bound DP.
    exact
        True when no label was dropped heuristically (``max_labels`` is None).
    n_labels
        Labels kept over all runs (a size measure).
    """

    columns: list[Column]
    best_by_interval: dict[tuple[int, int], float]
    best_by_arc: dict[tuple[int, int, int, int], float] = field(default_factory=dict)
    exact: bool = True
    n_labels: int = 0
    reduced_costs: list[float] = field(default_factory=list)
    """The label reward of each column (equal to ``Column.reduced_cost``), parallel to columns."""


@dataclass(frozen=True)
class _Graph:
    """What pricing needs of an instance's graph whatever the duals (built once per instance:
    the fewest-hops loop alone took about 13 ms of every pricing call on sf-large)."""

    air: list[int]
    succ: dict[int, list[int]]
    close: dict[int, list[int]]
    hops: np.ndarray


_GRAPHS: weakref.WeakKeyDictionary[Instance, _Graph] = weakref.WeakKeyDictionary()


def _graph(inst: Instance) -> _Graph:
    """The instance's airborne locations, their successors and close depots, and the fewest
    moves to a depot (to prune labels that cannot land by T - 1); shared, never modified."""
    g = _GRAPHS.get(inst)
    if g is not None:
        return g
    L = inst.n_locations
    depots = [int(b) for b in inst.depots]
    air = [loc for loc in range(L) if not inst.is_depot[loc]]
    mv = inst.can_move
    succ = {loc: [m for m in air if mv[loc, m]] for loc in range(L)}
    close = {loc: [b for b in depots if mv[loc, b]] for loc in air}
    hops = np.full(L, np.inf)
    hops[depots] = 0
    for _ in range(L):
        for loc in air:
            for m in range(L):
                if mv[loc, m] and m != loc and hops[m] + 1 < hops[loc]:
                    hops[loc] = hops[m] + 1
    g = _GRAPHS[inst] = _Graph(air, succ, close, hops)
    return g


class _Pricer:
    def __init__(self, inst: Instance, duals: Duals, uav_class: int) -> None:
        self.inst, self.duals, self.uav_class = inst, duals, uav_class
        T = inst.n_epochs
        self.T = T
        self.depots = [int(b) for b in inst.depots]
        self.dep_idx = {b: i for i, b in enumerate(self.depots)}
        self.psi = duals.flow[uav_class]
        # branching rows on departures and landings: rewards of the start and of the end
        self.psi_start = self.psi if duals.start is None else self.psi + duals.start[uav_class]
        self.psi_end = self.psi if duals.end is None else self.psi - duals.end[uav_class]
        g = _graph(inst)
        self.air, self.succ, self.close = g.air, g.succ, g.close
        # Packs worth carrying, as bits.
        alpha = duals.delivery
        self.packs = [p for p in range(inst.n_deliveries)
                      if alpha[p] > 0 and inst.delivery_weight[p] <= inst.capacity + _EPS]
        self.bit = {p: 1 << i for i, p in enumerate(self.packs)}
        self.packs_at: dict[tuple[int, int], list[int]] = {}
        for p in self.packs:
            for k in range(int(inst.delivery_start[p]), int(inst.delivery_end[p]) + 1):
                self.packs_at.setdefault((k, int(inst.delivery_target[p])), []).append(p)
        self.hops = g.hops
        # turn rewards by their middle node (k, l2): {(l1, l3): reward}
        self.turn = duals.turns_of(uav_class)
        self._back: dict[float, np.ndarray] = {}
        self._nv: dict[tuple[int, int, tuple[str, ...]], NodeValue] = {}

    def back(self, w: float) -> np.ndarray:
        """Least energy from every location to any depot at load ``w`` (0 at depots)."""
        key = round(w, 9)
        d = self._back.get(key)
        if d is None:
            inst = self.inst
            cost = inst.e0 + inst.e1 * w
            cost = np.where(inst.can_move, cost, np.inf)
            np.fill_diagonal(cost, np.inf)
            d = np.full(inst.n_locations, np.inf)
            d[self.depots] = 0.0
            for _ in range(inst.n_locations):
                nd = np.minimum(d, (cost + d[None, :]).min(axis=1))
                nd[self.depots] = 0.0
                if np.array_equal(nd, d):
                    break
                d = nd
            self._back[key] = d
        return d

    def nv(self, k: int, loc: int, Q: tuple[str, ...]) -> NodeValue:
        key = (k, loc, Q)
        v = self._nv.get(key)
        if v is None:
            omega, t_omega = self.duals.node_omega(k, loc, self.inst)
            v = node_value(self.inst, k, loc, Q, self.duals.service[k], omega_k=omega,
                           t_omega=t_omega)
            if self.duals.visit is not None:
                # a branching row's reward per visit is a constant of the node: μ is unchanged
                bonus = float(self.duals.visit[self.uav_class, k, loc])
                if bonus != 0.0:
                    v = dataclasses.replace(v, value=v.value + bonus,
                                            objective=v.objective + bonus)
            self._nv[key] = v
        return v

    def _decide(self, lab: Label) -> list[Label]:
        """The label with every subset of the packs it may take at its node, feasible ones only."""
        inst = self.inst
        avail = [p for p in self.packs_at.get((lab.k, lab.loc), ()) if not lab.C & self.bit[p]]
        out = []
        for r in range(len(avail) + 1):
            for sub in combinations(avail, r):
                w = lab.w + sum(float(inst.delivery_weight[p]) for p in sub)
                if w > inst.capacity + _EPS:
                    continue
                if lab.E0 + lab.E1 * w + self.back(w)[lab.loc] > inst.battery + 1e-9:
                    continue
                if not sub:
                    out.append(lab)
                    continue
                C = lab.C
                for p in sub:
                    C |= self.bit[p]
                R = lab.R + sum(float(self.duals.delivery[p]) for p in sub)
                out.append(Label(R, lab.S, lab.E0, lab.E1, w, C, lab.loc, lab.k, lab.parent,
                                 lab.served + tuple((p, lab.k) for p in sub)))
        return out

    @staticmethod
    def _insert(bucket: list[Label], lab: Label, by_prev: bool = False) -> None:
        """Insert ``lab`` unless a label dominates it, dropping those it dominates; with
        ``by_prev`` (a node with turn rewards) only among labels from the same location."""
        def comparable(o: Label) -> bool:
            return not by_prev or _prev_loc(o) == _prev_loc(lab)

        for o in bucket:
            if comparable(o) and o.dominates(lab):
                return
        bucket[:] = [o for o in bucket if not (comparable(o) and lab.dominates(o))]
        bucket.append(lab)

    def run(self, b0: int, k0: int, Q: tuple[str, ...], max_labels: int | None, min_rc: float,
            best: dict[tuple[int, int, tuple[str, ...], int], tuple[float, Label, int, float]],
            by_interval: dict[tuple[int, int], float],
            by_arc: dict[tuple[int, int, int, int], float]) -> int:
        inst, T = self.inst, self.T
        wQ = sum(inst.equipment_weight[e] for e in Q)
        psi0 = float(self.psi_start[self.dep_idx[b0], k0])
        e0, e1 = inst.e0, inst.e1
        k = k0 + 1
        buckets: dict[int, list[Label]] = {}
        for loc in self.succ[b0]:
            if k + self.hops[loc] > T - 1:
                continue
            v = self.nv(k, loc, Q)
            lab = Label(psi0 + v.value, v.work, float(e0[b0, loc]), float(e1[b0, loc]), wQ, 0,
                        loc, k, None, ())
            for d in self._decide(lab):
                self._insert(buckets.setdefault(loc, []), d)
        n_labels = 0
        while buckets:
            if max_labels is not None:
                for bl in buckets.values():
                    if len(bl) > max_labels:
                        bl.sort(key=lambda x: (-x.R, -x.S))
                        del bl[max_labels:]
            n_labels += sum(len(b) for b in buckets.values())
            nxt: dict[int, list[Label]] = {}
            k1 = k + 1
            for loc, bl in buckets.items():
                for lab in bl:
                    turn = self.turn.get((k, loc))
                    prev = b0 if lab.parent is None else lab.parent.loc
                    for b1 in self.close[loc]:
                        energy = lab.E0 + e0[loc, b1] + (lab.E1 + e1[loc, b1]) * lab.w
                        if energy > inst.battery + 1e-9:
                            continue
                        val = lab.R - float(self.psi_end[self.dep_idx[b1], k1])
                        if turn:
                            val += turn.get((prev, b1), 0.0)
                        if val > by_interval.get((k0, k1), -np.inf):
                            by_interval[(k0, k1)] = val
                        if val > by_arc.get((b0, k0, b1, k1), -np.inf):
                            by_arc[(b0, k0, b1, k1)] = val
                        key = (b0, k0, Q, k1)
                        old = best.get(key)
                        if val > min_rc and (old is None or val > old[0] + _EPS or (
                                val >= old[0] - _EPS and lab.S > old[1].S + _EPS)):
                            best[key] = (val, lab, b1, float(energy))
                    if k1 > T - 2:
                        continue
                    for l2 in self.succ[loc]:
                        if k1 + self.hops[l2] > T - 1:
                            continue
                        v = self.nv(k1, l2, Q)
                        R = lab.R + v.value + (turn.get((prev, l2), 0.0) if turn else 0.0)
                        new = Label(R, lab.S + v.work, lab.E0 + e0[loc, l2],
                                    lab.E1 + e1[loc, l2], lab.w, lab.C, l2, k1, lab, ())
                        by_prev = (k1, l2) in self.turn
                        for d in self._decide(new):
                            self._insert(nxt.setdefault(l2, []), d, by_prev)
            buckets = {loc: bl for loc, bl in nxt.items() if bl}
            k = k1
        return n_labels

    def column(self, b0: int, k0: int, Q: tuple[str, ...], lab: Label, b1: int,
               energy: float) -> Column:
        nodes: list[Label] = []
        x: Label | None = lab
        while x is not None:
            nodes.append(x)
            x = x.parent
        nodes.reverse()
        path = tuple(n.loc for n in nodes)
        serves = tuple(s for n in nodes for s in n.served)
        items = tuple(sorted(p for p, _ in serves))
        cap = tuple((n.k, m, z, a) for n in nodes for m, z, a in self.nv(n.k, n.loc, Q).capacity)
        sortie = Sortie(start_depot=b0, start_epoch=k0, end_depot=b1, end_epoch=lab.k + 1,
                        path=path, equipment=Q, items=items, serves=serves)
        return Column(sortie=sortie, covers=items, capacity=cap, energy=energy,
                      uav_class=self.uav_class)


def _prev_loc(lab: Label) -> int:
    """The location before ``lab``'s node (-1 at the first airborne node: the start depot,
    the same for every label of a run)."""
    return -1 if lab.parent is None else lab.parent.loc


def price(inst: Instance, duals: Duals, *,
          equipment_sets: Sequence[Sequence[str]] | None = None, uav_class: int = 0,
          max_labels: int | None = None, min_reduced_cost: float = POSITIVE) -> PricingResult:
    """Price all sorties: every start (b0, k0), every equipment set Q.

    Parameters
    ----------
    equipment_sets
        The sets Q to try (default: the four subsets of {radio, camera}).
    uav_class
        Which class's flow duals ψ to use; stamped on the columns.
    max_labels
        Heuristic: keep at most this many labels (highest R) per node; None is exact.
    min_reduced_cost
        Return the columns whose reduced cost exceeds this (pass e.g. -inf with zero duals to get
        starting columns: ties in R go to the most served work, the tie-break of the node LP).
    """
    pr = _Pricer(inst, duals, uav_class)
    sets = [tuple(e for e in ("radio", "camera") if e in set(Q))
            for Q in (ALL_EQUIPMENT_SETS if equipment_sets is None else equipment_sets)]
    best: dict[tuple[int, int, tuple[str, ...], int], tuple[float, Label, int, float]] = {}
    by_interval: dict[tuple[int, int], float] = {}
    by_arc: dict[tuple[int, int, int, int], float] = {}
    n_labels = 0
    for Q in dict.fromkeys(sets):
        if sum(inst.equipment_weight[e] for e in Q) > inst.capacity + _EPS:
            continue
        for b0 in pr.depots:
            for k0 in range(0, inst.n_epochs - 2):
                n_labels += pr.run(b0, k0, Q, max_labels, min_reduced_cost, best,
                                   by_interval, by_arc)
    ranked = sorted(best.items(), key=lambda kv: -kv[1][0])
    columns = [pr.column(b0, k0, Q, lab, b1, energy)
               for (b0, k0, Q, _k1), (_v, lab, b1, energy) in ranked]
    return PricingResult(columns, by_interval, by_arc, max_labels is None, n_labels,
                         [v for _key, (v, *_rest) in ranked])
