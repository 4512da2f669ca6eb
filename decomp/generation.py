"""The column generation loop on the master LP: pricing, stabilisation and the bound.

:class:`ColumnGeneration` owns one :class:`~decomp.master.MasterLP` and grows it. One
:meth:`ColumnGeneration.iterate` is one master solve followed by pricing:

1. **Heuristic pricing** (at most ``heuristic_labels`` labels per node) at the stabilised duals;
   its columns are added when they improve at the master's own duals.
2. When it finds nothing, **exact pricing** at the stabilised duals: it gives the Lagrangian bound
   ``L(π̃) = λ̃ᵀb + Σ ub·max(0, c̄) + Σ_c |D_c|·F_c(0)`` (:meth:`MasterLP.lagrangian_part`,
   :mod:`decomp.bounds`), valid for any duals of the right signs.
3. When that finds nothing improving at the master's duals either (a *mispricing* of the
   smoothed duals), exact pricing at the master's own duals: if it finds nothing the master LP is
   optimal over all sorties, and its value is the LP bound.

**Stabilisation** is Wentges smoothing ``π̃ = β·π_center + (1 − β)·π_RMP``, the center being the
duals of the least Lagrangian bound seen. ``β = 0`` switches it off. The master is a max-min
(θ is the worst window), so its duals jump between bottleneck windows; smoothing damps that.

Bounds are recorded only from exact pricing in phase two, so every ``upper_bound`` in the
statistics is a valid upper bound on J. Lower bounds on the master's columns (a dive, see
:mod:`decomp.dive`) make the master a restriction: :meth:`iterate` then reports no bound.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from instances import MISSIONS, Instance

from .bounds import best_schedule_value
from .columns import Column
from .duals import Duals
from .master import MasterLP, MasterSolution
from .pricing.labeling import PricingResult, price
from .pricing.node_value import TIE_BREAK

log = logging.getLogger("uavdecomp")

#: Iterations over which :meth:`ColumnGeneration.reoptimise` judges a stall.
STALL_WINDOW = 3

Pricer = Callable[..., PricingResult]


def default_pricer(threads: int | None | Callable[[], int | None] = None) -> Pricer:
    """The compiled pricing when it is importable, else the plain-Python reference.

    ``threads`` is :func:`~decomp.pricing.fast.price_fast`'s (None: its default), or a function
    asked for it at every call (e.g. one thread while a child process has the other core)."""
    try:
        from .pricing.fast import price_fast
    except ImportError:  # pragma: no cover - numba missing
        return price
    if callable(threads):
        ask = threads

        def pricer(*args: Any, **kw: Any) -> PricingResult:
            return price_fast(*args, threads=ask(), **kw)

        return pricer
    return price_fast if threads is None else functools.partial(price_fast, threads=threads)


@dataclass(frozen=True)
class Iteration:
    """Statistics of one iteration (one master solve and its pricing).

    Attributes
    ----------
    iteration
        Counter over the whole solve (root and dive).
    phase
        ``"phase-one"`` (deliveries not all covered yet), ``"root"``, ``"dive"``, ``"node"``
        (a branch-and-price node), ``"tree"`` (the tree's bound fell; no master solve) or
        ``"reprice"``.
    columns, new_columns
        Pool size after the iteration, columns added by it.
    lp_value
        The restricted master's value (None in phase one).
    lagrangian
        The Lagrangian bound of this iteration's exact pricing, or None.
    upper_bound
        The least valid upper bound on J so far, or None.
    pricing
        ``"heuristic"``, ``"exact-smoothed"`` or ``"exact"``: the last pricing of the iteration
        (``"none"`` without pricing).
    beta
        The smoothing weight used.
    time_s
        Seconds since the solve started.
    lp_s, pricing_s
        Seconds of this iteration in the master LP's solve and in pricing (the rest is
        adding columns, purging and bookkeeping).
    simplex_iterations
        The master LP's simplex iterations in this iteration.
    """

    iteration: int
    phase: str
    columns: int
    new_columns: int
    lp_value: float | None
    lagrangian: float | None
    upper_bound: float | None
    pricing: str
    beta: float
    time_s: float
    lp_s: float = 0.0
    pricing_s: float = 0.0
    simplex_iterations: int = 0


@dataclass(frozen=True)
class Outcome:
    """What one :meth:`ColumnGeneration.iterate` did."""

    solution: MasterSolution
    added: int
    converged: bool
    infeasible: bool
    stats: Iteration
    failed: bool = False
    """The LP solver returned no optimum (a restricted master made infeasible by a fixing, or
    a numerical failure): not a proof about the instance."""


class ColumnGeneration:
    """Column generation over ``master`` (see the module doc).

    Parameters
    ----------
    inst, master
        The instance and its master LP (grown in place).
    equipment_sets
        Per class, the equipment sets pricing may choose from.
    beta
        Wentges smoothing weight in [0, 1).
    heuristic_labels
        Labels kept per node by heuristic pricing; None prices exactly every time.
    pricer
        The pricing function (the signature of :func:`decomp.pricing.labeling.price`).
    tol
        A column improves when its reduced cost exceeds this.
    class_missions
        Per class, the service missions its UAVs may perform (``fixed`` policy); pricing for a
        class gives the others a negative dual so they are never chosen. None: all.
    lp_tol
        Converged once the least bound is within this (relative) of the master's value.
    exact_every
        Price exactly at least every this many iterations (for the bound), even while the
        heuristic finds columns; None: only when it finds none.
    max_active
        Keep the master LP at about this many sortie columns: once it holds 1.5 times as many,
        the most negative ones at the last duals are purged down to it
        (:meth:`MasterLP.purge`; they stay in the pool). None: never purge.
    """

    def __init__(self, inst: Instance, master: MasterLP,
                 equipment_sets: Sequence[Sequence[tuple[str, ...]]], *, beta: float = 0.5,
                 heuristic_labels: int | None = 8, pricer: Pricer | None = None,
                 tol: float = 1e-9, exact_every: int | None = 10, lp_tol: float = 1e-7,
                 class_missions: Sequence[Sequence[str]] | None = None,
                 clock: Callable[[], float] | None = None,
                 max_active: int | None = None) -> None:
        if not 0.0 <= beta < 1.0:
            raise ValueError(f"beta must be in [0, 1), got {beta}")
        if len(equipment_sets) != master.n_classes:
            raise ValueError("one list of equipment sets per class of the master")
        self.inst, self.master = inst, master
        self.equipment_sets = [list(q) for q in equipment_sets]
        self.beta, self.heuristic_labels = beta, heuristic_labels
        self.pricer = pricer or default_pricer()
        self.tol = tol
        self.exact_every = exact_every
        self.class_missions = None if class_missions is None else [set(m) for m in class_missions]
        if self.class_missions is not None and len(self.class_missions) != master.n_classes:
            raise ValueError("one set of missions per class of the master")
        self.lp_tol = lp_tol
        if max_active is not None and max_active < 1:
            raise ValueError("max_active must be >= 1 or None")
        self.max_active = max_active
        self.purged = 0
        self._since_exact = 0
        self.center: Duals | None = None
        self.best_lagrangian: float | None = None
        self.upper_bound: float | None = None
        #: Branch-and-price: the master carries a node's branching rows, so a Lagrangian bound
        #: bounds that node's subtree only; it goes to ``node_bound``, never to ``upper_bound``.
        self.node_mode = False
        self.node_bound: float | None = None
        self.stats: list[Iteration] = []
        #: Called with every iteration's statistics (root, dive and fix-and-reprice alike).
        self.on_iteration: Callable[[Iteration], None] | None = None
        self._t0 = time.perf_counter()
        self._clock = clock or (lambda: time.perf_counter() - self._t0)
        self._lp_s = self._pricing_s = 0.0        # of the current iteration
        self.cap = 1.0 + inst.tie_break

    # ------------------------------------------------------------------ pricing
    def _class_duals(self, duals: Duals, c: int) -> Duals:
        """``duals`` with γ < 0 on the missions class ``c`` may not perform: the node LP then
        never serves them, so its columns are the class's own (their reduced cost at the true
        duals is the same, as they hold no capacity of those missions)."""
        if self.class_missions is None:
            return duals
        banned = [m for m, name in enumerate(MISSIONS) if name not in self.class_missions[c]]
        if not banned:
            return duals
        service = duals.service.copy()
        service[:, banned, :] = -1.0
        return dataclasses.replace(duals, service=service)

    def _price(self, duals: Duals, exact: bool) -> list[PricingResult]:
        t0 = time.perf_counter()
        res = [self.pricer(self.inst, self._class_duals(duals, c), equipment_sets=sets,
                           uav_class=c, max_labels=None if exact else self.heuristic_labels)
               for c, sets in enumerate(self.equipment_sets)]
        self._pricing_s += time.perf_counter() - t0
        return res

    def _improving(self, results: list[PricingResult], duals: Duals) -> list[Column]:
        """Columns improving at ``duals`` that are not in the pool yet (a pool column can price
        at up to the LP solver's dual tolerance, ~1e-7, above 0: re-adding it would loop)."""
        return [col for r in results for col in r.columns
                if col.reduced_cost(self.inst, duals) > self.tol and not self.master.contains(col)]

    def _bound(self, results: list[PricingResult], duals: Duals) -> float:
        """L(duals): valid after exact pricing at ``duals`` in phase two.

        The node LPs maximise value + 1e-9·work (the tie-break), so a node's value can fall
        short of its maximum by 1e-9 times the work it gives up, at most 2·max q (two devices):
        each UAV's F(0) gets that slack for every airborne epoch (about 1e-7 in all).
        """
        total = self.master.lagrangian_part(duals)
        qmax = float(np.max(self.inst.quality)) if self.inst.quality.size else 0.0
        slack = 2.0 * qmax * TIE_BREAK * max(0, self.inst.n_epochs - 2)
        for c, r in enumerate(results):
            total += self.master.class_sizes[c] * (best_schedule_value(
                r.best_by_interval, self.inst.n_epochs) + slack)
        return float(min(self.cap, total))

    # ------------------------------------------------------------------ one iteration
    def iterate(self, phase_name: str = "root") -> Outcome:
        """Solve the master, price, add columns (see the module doc)."""
        t0 = time.perf_counter()
        sol = self.master.solve()
        self._lp_s = time.perf_counter() - t0
        self._pricing_s = 0.0
        if sol.status not in ("optimal", "infeasible_deliveries"):
            stats = self._record(phase_name, sol, 0, None, "none", 0.0)
            return Outcome(sol, 0, False, False, stats, failed=True)
        phase_one = sol.status == "infeasible_deliveries"
        if self.max_active is not None and self.master.n_active > 1.5 * self.max_active:
            self.purged += self.master.purge(self.max_active)
        restricted = bool(self.master.lower_bounds)
        rmp = sol.duals()
        bounds_ok = not phase_one and not restricted
        beta = self.beta if (self.center is not None and bounds_ok) else 0.0
        duals = rmp.smoothed(self.center, beta) if beta > 0 and self.center is not None else rmp
        lagr: float | None = None
        kind = "heuristic"
        cols: list[Column] = []
        # exact pricing now and then even while the heuristic finds columns: it gives the bound
        due = self.exact_every is not None and self._since_exact >= self.exact_every
        if self.heuristic_labels is not None and not due:
            cols = self._improving(self._price(duals, exact=False), rmp)
        if not cols:
            kind = "exact-smoothed" if beta > 0 else "exact"
            self._since_exact = 0
            res = self._price(duals, exact=True)
            if bounds_ok:
                lagr = self._note_bound(res, duals)
            cols = self._improving(res, rmp)
            if not cols and beta > 0:
                kind = "exact"
                res = self._price(rmp, exact=True)
                if bounds_ok:
                    lb = self._note_bound(res, rmp)
                    lagr = lb if lagr is None else min(lagr, lb)
                cols = self._improving(res, rmp)
        else:
            self._since_exact += 1
        added = len(self.master.add_columns(cols)) if cols else 0
        # exact pricing at the master's own duals found nothing new: the master LP is optimal
        # over all sorties, and the bound just noted (z_RMP plus what the columns within the
        # tolerance could add) is the LP bound
        converged = not cols and not phase_one
        ref = self.node_bound if self.node_mode else self.upper_bound
        if bounds_ok and ref is not None and \
                ref - sol.objective <= self.lp_tol * max(1.0, abs(ref)):
            converged = True        # the bound meets the master's value: the LP is solved
        infeasible = phase_one and not cols
        stats = self._record(phase_name if not phase_one else "phase-one", sol, added, lagr,
                             kind, beta)
        return Outcome(sol, added, converged, infeasible, stats)

    def note_upper_bound(self, bound: float, phase_name: str) -> None:
        """Lower the valid upper bound to ``bound`` (one proven elsewhere, e.g. by the
        branch-and-price tree) and record it as an iteration without a master solve."""
        if self.upper_bound is not None and bound >= self.upper_bound:
            return
        self.upper_bound = float(bound)
        it = Iteration(len(self.stats) + 1, phase_name, self.master.n_columns, 0, None, None,
                       self.upper_bound, "none", 0.0, self._clock())
        self.stats.append(it)
        if self.on_iteration is not None:
            self.on_iteration(it)

    def begin_node(self) -> None:
        """Start a branch-and-price node: its bound and its stabilisation center are its own."""
        self.node_mode = True
        self.node_bound = None
        self.center = None
        self.best_lagrangian = None
        self._since_exact = 0

    def end_nodes(self) -> None:
        """Back to the root master's bookkeeping (after branch-and-price)."""
        self.node_mode = False
        self.node_bound = None
        self.center = None
        self.best_lagrangian = None

    def reoptimise(self, phase_name: str, max_iterations: int,
                   deadline: Callable[[], bool], stall: float | None = None,
                   window: int = STALL_WINDOW) -> MasterSolution | None:
        """Iterate until the master converges, fails, is infeasible, ``max_iterations`` pass or
        ``deadline()`` is True; the last master solution (None without an iteration).

        With ``stall``, also stop once the master's value rose by at most ``stall`` times its
        rise since the first iteration over the last ``window`` iterations (a tail of
        degenerate iterations that add columns and barely move the value; never while
        nothing has risen yet). The solution is then not converged: a heuristic's master
        (fix-and-reprice), never a bound's.
        """
        sol = None
        values: list[float] = []
        for _ in range(max_iterations):
            oc = self.iterate(phase_name)
            sol = oc.solution
            if oc.infeasible or oc.failed or oc.converged or deadline():
                break
            if stall is not None and sol.status == "optimal":
                values.append(sol.objective)
                rise = values[-1] - values[0]
                if len(values) > window and rise > 0 and \
                        values[-1] - values[-1 - window] <= stall * rise:
                    break
        return sol

    def _note_bound(self, res: list[PricingResult], duals: Duals) -> float:
        lb = self._bound(res, duals)
        if self.best_lagrangian is None or lb < self.best_lagrangian:
            self.best_lagrangian = lb
            self.center = duals           # Wentges: the center is the best dual point
        if self.node_mode:
            if self.node_bound is None or lb < self.node_bound:
                self.node_bound = lb
        elif self.upper_bound is None or lb < self.upper_bound:
            self.upper_bound = lb
        return lb

    def _record(self, phase: str, sol: MasterSolution, added: int, lagr: float | None,
                kind: str, beta: float) -> Iteration:
        lp = sol.objective if sol.status == "optimal" else None
        it = Iteration(len(self.stats) + 1, phase, self.master.n_columns, added, lp, lagr,
                       self.upper_bound, kind, beta, self._clock(), self._lp_s,
                       self._pricing_s, int(sol.iterations))
        self.stats.append(it)
        if self.on_iteration is not None:
            self.on_iteration(it)
        return it


__all__ = ["STALL_WINDOW", "ColumnGeneration", "Iteration", "Outcome", "Pricer",
           "default_pricer"]
