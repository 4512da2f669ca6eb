"""The restricted master LP of the column generation (DECOMPOSITION.md, "Master LP").

One :class:`MasterLP` is built once on highspy and grown in place by :meth:`MasterLP.add_columns`;
highspy keeps the basis when columns are added (new columns enter non-basic at 0), so every
re-solve is warm started and uses the primal simplex (``simplex_strategy=4``).

Rows (a maximisation; a ``≤`` row has a dual >= 0):

- service ``(k, m, z)`` with ``n > 0``: ``y − Σ_s a_s x_s ≤ 0`` (γ >= 0);
- window ``(k ∈ K_eval, m, z)`` with ``N > 0``: ``N·θ − Σ_{h∈W(k)} y ≤ 0`` (π >= 0);
- delivery ``p``: ``Σ_s δ_s(p) x_s (+ s_p) ≥ 1`` (α = −row_dual >= 0);
- flow ``(c, b, k)``: ``[k=0]u + I_{k-1} + Σ F_in + Σ_{ends} x − Σ_{starts} x − Σ F_out − I_k = 0``
  (ψ free);
- fleet ``c``: ``Σ_b u_{c,b} ≤ |D_c|`` (κ >= 0);
- Ω capacity ``k`` (airborne epochs, when some mission makes data):
  ``Σ_s (g_s(k) − c_s(k)) x_s ≤ 0`` (ω >= 0), with ``g_s(k) = Σ s(m)·a_s(k,m,z)`` the data the
  sortie makes and ``c_s(k) = t(l_s(k), Ω)·(1 − Σ_z μ_s(k,cov,z))`` (radio only) what it can
  send to Ω with the radio time its coverage leaves. Every feasible plan satisfies it (all data
  made in an epoch reaches Ω in that epoch, MODEL 3.11-3.12, and only a UAV's spare radio time
  sends it), so the master stays a relaxation; it tightens the optimistic offload rate ``t̂`` of
  pricing, which counts UAV partners that may not be there.
- offload ``(k, l)`` at each airborne location ``l`` without a ground link (where data can be
  made): ``Σ_s (g_s(k) − t̃(l)·(1 − cov_s(k))·[radio ∈ s]) x_s ≤ 0`` over the sorties at ``l``
  in ``k`` (λ >= 0), with ``t̃(l) = max t(l, l')`` over the other locations ``l'`` that are
  not depots (a grounded UAV relays nothing, 3.3) and ``cov_s(k) = Σ_z μ_s(k,cov,z)``.
  Valid for every plan: nobody at ``l`` can send to Ω, so the data made there (by MODEL 3.11,
  summed over the UAVs at ``l``) leaves for UAVs at other locations, at a rate of at most
  ``t̃(l)``, within the relay time (3.12) the UAVs at ``l`` have left after coverage (3.9). The
  Ω row lets a UAV there offload at ``t̂(l)`` (a partner at the same location) and any spare
  ground capacity take the data; this row does not. Measured: the root LP of sf-micro with
  3 UAVs 0.5955 → 0.5913 (the compact optimum 0.5662), sf-small 0.2-0.5% lower.

Objective ``θ + ε_tb · mean_m Σ y(·,m,·) / Σ n(·,m,·)`` over the missions with demand.

**Phase one (no big-M).** Every delivery row has a slack ``s_p ∈ [0, 1]``. While the pool does not
cover all deliveries the master is in phase one: it maximises ``−Σ_p s_p`` (coverage) with every
other cost 0; :meth:`MasterLP.solve` then returns status ``"infeasible_deliveries"``, the
``uncovered`` deliveries and the phase-one duals. The sorties' cost is 0 in both phases, so
:meth:`Column.reduced_cost` is the reduced cost of either phase, and pricing at phase-one duals
finds the columns that raise coverage. As soon as phase one reaches 0 the slacks are fixed at 0 for
good, the true objective is restored and the LP is re-solved warm in the same call (status
``"optimal"``). Adding columns never makes a feasible master infeasible, so phase two is final.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import highspy
import numpy as np
import numpy.typing as npt

from formulations.plan import Sortie
from instances import Instance

from .columns import Column, offload_entries, omega_entries, turns
from .duals import Duals
from .pool import ColumnPool

FloatArray = npt.NDArray[np.float64]
INF = highspy.kHighsInf
TOL = 1e-9
#: Kinds of branching rows (:meth:`MasterLP.branch_row`).
VISIT, START, END, TURN = "visit", "start", "end", "turn"
BRANCH_KINDS = (VISIT, START, END, TURN)


@dataclass(frozen=True)
class SavedBasis:
    """A basis of the master (:meth:`MasterLP.save_basis`).

    Attributes
    ----------
    rows
        highspy's status of every row then.
    other
        The status of every column that is not a sortie, in highspy's order.
    basic_pool
        Pool indices of the basic sortie columns (the others were non-basic at 0).
    """

    rows: npt.NDArray[np.int8]
    other: npt.NDArray[np.int8]
    basic_pool: npt.NDArray[np.int64]


@dataclass(frozen=True)
class MasterSolution:
    """The result of one :meth:`MasterLP.solve`.

    Attributes
    ----------
    status
        ``"optimal"`` (phase two solved), ``"infeasible_deliveries"`` (phase one: the pool cannot
        cover every delivery yet; ``objective`` is ``−Σ s_p``) or highspy's model status otherwise.
    objective
        The RMP value (phase two) or the phase-one value ``−Σ_p s_p`` (<= 0).
    x
        Value of every pool column, in pool order.
    theta
        θ.
    y
        y(k, m, z), shape ``(T, 2, Z)`` (0 where there is no demand).
    uncovered
        Deliveries whose slack is positive (phase one only).
    iterations
        Simplex iterations of the highspy runs of this call.
    """

    status: str
    objective: float
    x: FloatArray
    theta: float
    y: FloatArray
    uncovered: tuple[int, ...]
    iterations: int
    dual_values: Duals = field(repr=False)

    @property
    def optimal(self) -> bool:
        """Whether phase two was solved to optimality."""
        return self.status == "optimal"

    def duals(self) -> Duals:
        """The duals of this solve, with the signs of :class:`Duals`."""
        return self.dual_values


class MasterLP:
    """Restricted master LP over a growing pool of :class:`Column`.

    Parameters
    ----------
    inst
        The instance.
    n_uavs
        |D|, the fleet size.
    n_classes
        Equipment classes (one flow and one fleet row each; 1 unless the policy is ``fixed``).
    class_sizes
        |D_c| per class, summing to ``n_uavs``; required when ``n_classes > 1``.
    ferry_loads
        The least load (kg) a UAV of each class carries on a ferry hop (its fixed equipment
        weight under ``fixed``); 0 by default (``flexible``: a ferry hop may fly empty). Using 0
        for every class is always valid (more arcs only relax the master).
    omega_rows
        Add the Ω-capacity rows (module doc); False gives the master of DECOMPOSITION.md alone.
    offload_rows
        Add the offload rows at the locations without a ground link (module doc) from the
        start (off by default, as in :class:`decomp.params.SolveParams`; see also
        :meth:`add_offload_rows`).
    """

    def __init__(self, inst: Instance, n_uavs: int, *, n_classes: int = 1,
                 class_sizes: Sequence[int] | None = None,
                 ferry_loads: Sequence[float] | None = None, omega_rows: bool = True,
                 offload_rows: bool = False) -> None:
        if n_classes < 1:
            raise ValueError("n_classes must be >= 1")
        if class_sizes is None:
            if n_classes != 1:
                raise ValueError("class_sizes is required when n_classes > 1")
            class_sizes = (n_uavs,)
        if len(class_sizes) != n_classes or sum(class_sizes) != n_uavs:
            raise ValueError(f"class_sizes {tuple(class_sizes)} must have {n_classes} entries "
                             f"summing to n_uavs = {n_uavs}")
        loads = tuple(ferry_loads) if ferry_loads is not None else (0.0,) * n_classes
        if len(loads) != n_classes:
            raise ValueError("ferry_loads needs one entry per class")
        self.inst = inst
        self.omega_rows = bool(omega_rows)
        self.offload_rows = bool(offload_rows)
        self.n_uavs = int(n_uavs)
        self.n_classes = int(n_classes)
        self.class_sizes = tuple(int(c) for c in class_sizes)
        self.pool = ColumnPool(inst)
        self._col_index: list[int] = []          # highspy column of each pool column
        self._dep = {int(b): i for i, b in enumerate(inst.depots)}
        self._phase = 1 if inst.n_deliveries > 0 else 2
        self._solved = False
        self._last: MasterSolution | None = None
        self._lower: dict[int, float] = {}
        # branching rows: (kind, class, i, k) -> row (a visit keyed by (k·L + l, 0)), and
        # each row's two penalised slacks
        self._branch_rows: dict[tuple[str, int, int, int], int] = {}
        self._branch_slacks: dict[int, tuple[int, int]] = {}
        self._penalty: float | None = None
        self._dual_next = False
        #: When set (a :func:`time.perf_counter` time), no LP solve runs past it: HiGHS stops
        #: at its time limit and the solution's status says so (``"Time limit reached"``).
        self.deadline: float | None = None

        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("presolve", "off")       # keeps bases and duals of the RMP itself
        h.changeObjectiveSense(highspy.ObjSense.kMaximize)
        self._h = h
        self._build_rows()
        self._build_structural(loads)

    # ------------------------------------------------------------------ building
    def _build_rows(self) -> None:
        inst = self.inst
        T, Z, P = inst.n_epochs, inst.n_zones, inst.n_deliveries
        n, N = np.asarray(inst.demand), np.asarray(inst.window_demand)
        lo: list[float] = []
        up: list[float] = []

        def row(lower: float, upper: float) -> int:
            lo.append(lower)
            up.append(upper)
            return len(lo) - 1

        self._svc = -np.ones((T, 2, Z), dtype=np.int64)
        for k, m, z in zip(*np.nonzero(n > 0)):
            self._svc[k, m, z] = row(-INF, 0.0)
        self._win = -np.ones(N.shape, dtype=np.int64)
        for i, m, z in zip(*np.nonzero(N > 0)):
            self._win[i, m, z] = row(-INF, 0.0)
        self._del = np.array([row(1.0, INF) for _ in range(P)], dtype=np.int64)
        nb = len(inst.depots)
        self._flow = np.array([[[row(0.0, 0.0) for _ in range(T)] for _ in range(nb)]
                               for _ in range(self.n_classes)], dtype=np.int64).reshape(
                                   self.n_classes, nb, T)
        self._fleet = np.array([row(-INF, float(s)) for s in self.class_sizes], dtype=np.int64)
        # Ω capacity per epoch where a UAV can be airborne and data is made at all
        self._omega = -np.ones(T, dtype=np.int64)
        if float(np.max(inst.data_per_work)) > 0 and self.omega_rows:
            for k in range(1, T - 1):
                self._omega[k] = row(-INF, 0.0)
        # offload at every airborne (k, l) without a ground link where data can be made
        self._offl = -np.ones((T, inst.n_locations), dtype=np.int64)
        if self.offload_rows:
            for k, loc in self._offload_cells():
                self._offl[k, loc] = row(-INF, 0.0)
        m_rows = len(lo)
        self._row_lo, self._row_up = np.array(lo), np.array(up)
        self._h.addRows(m_rows, np.array(lo), np.array(up), 0, np.zeros(m_rows, np.int32),
                        np.zeros(0, np.int32), np.zeros(0))

    def _offload_cells(self) -> list[tuple[int, int]]:
        """The ``(k, l)`` of the offload rows: airborne epochs at locations without a ground
        link where some data-making mission has demand and quality."""
        inst = self.inst
        n = np.asarray(inst.demand)
        makes = (np.asarray(inst.quality) > 0) & (np.asarray(inst.data_per_work) > 0)[
            None, :, None]                                       # (L, 2, Z)
        return [(k, loc) for loc in range(inst.n_locations)
                if not inst.is_depot[loc] and inst.ground_rate[loc] <= 0
                for k in range(1, inst.n_epochs - 1) if (makes[loc] & (n[k] > 0)).any()]

    @property
    def n_offload_rows(self) -> int:
        """The offload rows the master has."""
        return int(np.count_nonzero(self._offl >= 0))

    def add_offload_rows(self) -> int:
        """Add the offload rows (module doc) to a master built without them, with the entries
        of every column in the LP (purged ones get theirs when they come back); the number of
        rows added (0 when the master has them). The master stays a relaxation; its next
        solve starts from the current basis, the new rows basic (the dual simplex)."""
        if self.offload_rows:
            return 0
        self.offload_rows = True
        cells = self._offload_cells()
        if not cells:
            return 0
        first = self._h.getNumRow()
        for i, (k, loc) in enumerate(cells):
            self._offl[k, loc] = first + i
        entries: list[list[tuple[int, float]]] = [[] for _ in cells]
        for j, col in enumerate(self.pool):
            cj = self._col_index[j]
            if cj < 0:
                continue
            for k, loc, a in offload_entries(self.inst, col):
                r = int(self._offl[k, loc])
                if r >= 0:
                    entries[r - first].append((cj, a))
        for es in entries:
            idx = np.array([c for c, _ in es], np.int32)
            val = np.array([a for _, a in es], np.float64)
            self._h.addRow(-INF, 0.0, len(idx), idx, val)
        self._row_lo = np.append(self._row_lo, np.full(len(cells), -INF))
        self._row_up = np.append(self._row_up, np.zeros(len(cells)))
        self._dual_next = True          # rows that cut the optimum off: dual simplex
        return len(cells)

    def set_offload_active(self, active: bool) -> None:
        """Bound the offload rows (``≤ 0``) or free them: a free row has dual 0, so the master
        and pricing are then those without the rows (e.g. the restricted masters of
        fix-and-reprice, which bound nothing)."""
        rows = self._offl[self._offl >= 0]
        up = 0.0 if active else INF
        for r in rows:
            if self._row_up[r] != up:
                self._h.changeRowBounds(int(r), -INF, up)
                self._row_up[r] = up
                # bound rows may cut the optimum off (dual simplex); freed ones only relax
                self._dual_next = self._dual_next or active

    def _add(self, cost: float, lb: float, ub: float, entries: dict[int, float],
             implied_ub: float | None = None) -> int:
        idx = np.fromiter(entries.keys(), dtype=np.int32, count=len(entries))
        val = np.fromiter(entries.values(), dtype=np.float64, count=len(entries))
        self._h.addCol(cost, lb, ub, len(idx), idx, val)
        j = self._h.getNumCol() - 1
        if implied_ub is not None:      # a structural column: kept for the Lagrangian bound
            self._struct.append((j, min(ub, implied_ub), idx, val))
        return j

    def _build_structural(self, loads: Sequence[float]) -> None:
        inst = self.inst
        self._struct: list[tuple[int, float, npt.NDArray[np.int32], FloatArray]] = []
        self._cost: dict[int, float] = {}
        T, H = inst.n_epochs, inst.horizon
        n, N = np.asarray(inst.demand), np.asarray(inst.window_demand)
        # y costs: ε_tb / (#missions with demand · Σ n of the mission)
        total = n.sum(axis=(0, 2))
        missions = [m for m in range(2) if total[m] > 0]
        self._y_cost = np.zeros(2)
        for m in missions:
            self._y_cost[m] = inst.tie_break / (len(missions) * total[m])
        self._y: dict[tuple[int, int, int], int] = {}
        for k, m, z in zip(*np.nonzero(n > 0)):
            k, m, z = int(k), int(m), int(z)
            e = {int(self._svc[k, m, z]): 1.0}
            for i in range(max(0, k - H), min(k, T - 1 - H) + 1):
                if self._win[i, m, z] >= 0:
                    e[int(self._win[i, m, z])] = -1.0
            self._y[k, m, z] = self._add(0.0, 0.0, float(n[k, m, z]), e, float(n[k, m, z]))
        self._theta = self._add(0.0, 0.0, 1.0, {int(r): float(N[i, m, z]) for (i, m, z), r in
                                                 np.ndenumerate(self._win) if r >= 0}, 1.0)
        # u, I and F are at most the class size (flow conservation and the fleet row)
        self._u = np.array([[self._add(0.0, 0.0, INF, {int(self._flow[c, b, 0]): 1.0,
                                                          int(self._fleet[c]): 1.0},
                                       float(self.class_sizes[c]))
                             for b in range(len(inst.depots))] for c in range(self.n_classes)])
        self._stay: list[int] = []
        self._ferry: list[tuple[int, int, int, int, int]] = []   # (c, b, b', k, col)
        for c in range(self.n_classes):
            for b in range(len(inst.depots)):
                for k in range(T):
                    e = {int(self._flow[c, b, k]): -1.0}
                    if k + 1 < T:
                        e[int(self._flow[c, b, k + 1])] = 1.0
                    self._stay.append(self._add(0.0, 0.0, INF, e, float(self.class_sizes[c])))
            for b, lb in enumerate(inst.depots):
                for b2, lb2 in enumerate(inst.depots):
                    if b == b2 or not inst.can_move[lb, lb2]:
                        continue
                    if inst.move_energy(int(lb), int(lb2), loads[c]) > inst.battery + 1e-9:
                        continue
                    for k in range(T - 1):
                        col = self._add(0.0, 0.0, INF, {int(self._flow[c, b, k]): -1.0,
                                                         int(self._flow[c, b2, k + 1]): 1.0},
                                        float(self.class_sizes[c]))
                        self._ferry.append((c, b, b2, k, col))
        self._slack = [self._add(0.0, 0.0, 1.0, {int(r): 1.0}, 1.0) for r in self._del]
        self._set_phase_costs()

    def _set_phase_costs(self) -> None:
        idx, cost = [], []
        for (_, m, _), j in self._y.items():
            idx.append(j)
            cost.append(self._y_cost[m] if self._phase == 2 else 0.0)
        idx.append(self._theta)
        cost.append(1.0 if self._phase == 2 else 0.0)
        for j in self._slack:
            idx.append(j)
            cost.append(-1.0 if self._phase == 1 else 0.0)
        self._h.changeColsCost(len(idx), np.array(idx, np.int32), np.array(cost))
        self._cost = dict(zip(idx, cost))
        if self._phase == 2 and self._slack:
            self._struct = [t for t in self._struct if t[0] not in set(self._slack)]
            s = np.array(self._slack, np.int32)
            self._h.changeColsBounds(len(s), s, np.zeros(len(s)), np.zeros(len(s)))

    # ------------------------------------------------------------------ the pool
    @property
    def columns(self) -> ColumnPool:
        """The pool (indexable: ``columns[j]`` is column ``j``; ``pool.sorties[j]`` its sortie)."""
        return self.pool

    @property
    def n_columns(self) -> int:
        """Number of columns in the pool."""
        return len(self.pool)

    @property
    def phase(self) -> int:
        """1 while the pool does not yet cover every delivery, then 2 for good."""
        return self._phase

    @property
    def ferry_arcs(self) -> tuple[tuple[int, int, int, int], ...]:
        """The ferry arcs ``(class, depot b, depot b', epoch k)`` of the master."""
        return tuple(f[:4] for f in self._ferry)

    def contains(self, col: Column) -> bool:
        """Whether an equal column (:meth:`Column.key`) is in the master LP: in the pool and
        not purged (:meth:`purge`)."""
        j = self.pool.index(col)
        return j is not None and self._col_index[j] >= 0

    @property
    def n_active(self) -> int:
        """Pool columns in the LP (the others were purged, :meth:`purge`)."""
        return int(np.count_nonzero(np.asarray(self._col_index) >= 0)) if self._col_index else 0

    def _entries(self, col: Column) -> dict[int, float]:
        """The LP coefficients of ``col`` (rows -> value)."""
        inst = self.inst
        s = col.sortie
        e: dict[int, float] = {}
        for k, m, z, a in col.capacity:
            r = int(self._svc[k, m, z])
            if r >= 0 and a != 0.0:
                e[r] = e.get(r, 0.0) - float(a)
        for p in col.covers:
            e[int(self._del[p])] = 1.0
        for k, spare in omega_entries(inst, col):
            if self._omega[k] >= 0:
                e[int(self._omega[k])] = -spare
        for k, loc, a in offload_entries(inst, col):
            if self._offl[k, loc] >= 0:
                e[int(self._offl[k, loc])] = a
        c = col.uav_class
        if self._branch_rows:
            for hit in self._branch_keys(c, s):
                br = self._branch_rows.get(hit)
                if br is not None:
                    e[br] = 1.0
        r0 = int(self._flow[c, self._dep[s.start_depot], s.start_epoch])
        r1 = int(self._flow[c, self._dep[s.end_depot], s.end_epoch])
        e[r0] = e.get(r0, 0.0) - 1.0
        e[r1] = e.get(r1, 0.0) + 1.0
        return e

    def purge(self, keep: int) -> int:
        """Take the sortie columns with the most negative reduced cost at the last solve out of
        the LP until at most ``keep`` are left (never a basic one, nor one with a lower bound).

        They stay in the pool, and the integer master sees them; pricing finds such a column
        again when its reduced cost turns positive, and :meth:`add_columns` puts it back. The
        simplex works on every column in the LP, fixed or not: on sf-micro's root master (737
        columns) a dual re-solve took 16 ms, with 20 000 more columns fixed at 0 100 ms, with
        them free 154 ms. The LP's optimum over the pool is unchanged once pricing finds
        nothing (a purged column then has a non-positive reduced cost), and so is every bound.

        Returns the number of columns taken out.
        """
        sol = self._require()
        ci = np.asarray(self._col_index, dtype=np.int64)
        active = np.flatnonzero(ci >= 0)
        excess = len(active) - max(0, int(keep))
        if excess <= 0:
            return 0
        status = self._h.getBasis().col_status
        basic = highspy.HighsBasisStatus.kBasic
        rc = self.pool.reduced_costs(sol.duals())
        cand = [int(j) for j in active if j not in self._lower and status[ci[j]] != basic]
        if not cand:
            return 0
        cand.sort(key=lambda j: (rc[j], j))
        drop = np.array(sorted(cand[:excess]), dtype=np.int64)
        gone = np.sort(ci[drop]).astype(np.int32)
        ncol = self._h.getNumCol()
        self._h.deleteCols(len(gone), gone)
        shift = np.zeros(ncol + 1, dtype=np.int64)
        shift[gone + 1] = 1
        new_of = np.arange(ncol) - np.cumsum(shift)[:ncol]      # old highspy column -> new

        def f(j: int) -> int:
            return int(new_of[j])

        ci[drop] = -1
        ok = ci >= 0
        ci[ok] = new_of[ci[ok]]
        self._col_index = [int(v) for v in ci]
        self._struct = [(f(j), ub, idx, val) for j, ub, idx, val in self._struct]
        self._cost = {f(j): c for j, c in self._cost.items()}
        self._y = {key: f(j) for key, j in self._y.items()}
        self._theta = f(self._theta)
        self._u = new_of[self._u]
        self._stay = [f(j) for j in self._stay]
        self._ferry = [(c, b, b2, k, f(j)) for c, b, b2, k, j in self._ferry]
        self._slack = [f(j) for j in self._slack]
        self._branch_slacks = {r: (f(a), f(b)) for r, (a, b) in self._branch_slacks.items()}
        return len(drop)

    def add_columns(self, cols: Sequence[Column]) -> list[int]:
        """Add columns to the pool in place; returns their pool indices.

        A column equal (by :meth:`Column.key`) to one already in the pool is not added again:
        its existing index is returned (``x`` is continuous, so a copy adds nothing). A bad
        column (a class or epochs out of range) raises before any is added. The pool and
        HiGHS get the new columns in one call each.
        """
        T = self.inst.n_epochs
        for col in cols:
            s = col.sortie
            if not 0 <= col.uav_class < self.n_classes:
                raise ValueError(f"column of class {col.uav_class}, master has {self.n_classes}")
            if not (0 <= s.start_epoch < s.end_epoch <= T - 1):
                raise ValueError(f"sortie epochs {s.start_epoch}..{s.end_epoch} out of 0..{T - 1}")
        j0 = self._h.getNumCol()
        batch: list[dict[int, float]] = []
        out: list[int] = []
        for col, (i, new) in zip(cols, self.pool.add_many(cols)):
            if new:
                self._col_index.append(j0 + len(batch))
            elif self._col_index[i] >= 0:
                out.append(i)
                continue
            else:                                   # purged: back into the LP
                self._col_index[i] = j0 + len(batch)
            batch.append(self._entries(col))
            out.append(i)
        self._add_sorties(batch)
        return out

    def _add_sorties(self, batch: Sequence[dict[int, float]]) -> None:
        """Append sortie columns (cost 0, bounds [0, ∞)) with these entries to the LP."""
        if not batch:
            return
        n = len(batch)
        starts = np.zeros(n, dtype=np.int32)
        np.cumsum([len(e) for e in batch[:-1]], out=starts[1:])
        idx = np.fromiter((r for e in batch for r in e), dtype=np.int32)
        val = np.fromiter((v for e in batch for v in e.values()), dtype=np.float64)
        self._h.addCols(n, np.zeros(n), np.zeros(n), np.full(n, INF), len(idx), starts, idx,
                        val)

    # ------------------------------------------------------------------ bases
    def save_basis(self) -> SavedBasis:
        """The current basis, in terms that survive :meth:`purge` and later columns and rows
        (:meth:`restore_basis`): a branch-and-price node's children start from it."""
        b = self._h.getBasis()
        cs = np.fromiter((int(v) for v in b.col_status), np.int8, self._h.getNumCol())
        rs = np.fromiter((int(v) for v in b.row_status), np.int8, self._h.getNumRow())
        ci, sortie = self._sortie_columns()
        active = np.flatnonzero(ci >= 0)
        basic = active[cs[ci[active]] == int(highspy.HighsBasisStatus.kBasic)]
        return SavedBasis(rs, cs[~sortie], basic.astype(np.int64))

    def restore_basis(self, saved: SavedBasis) -> bool:
        """Make ``saved`` (:meth:`save_basis`) the basis of the next solve, which then uses the
        dual simplex. Sortie columns basic in it that were purged since come back into the LP;
        columns added since are non-basic at 0, rows added since basic. Returns whether highspy
        took the basis (if not, the current one stays)."""
        self.add_columns([self.pool.column(int(j)) for j in saved.basic_pool
                          if self._col_index[j] < 0])       # (purged ones come back)
        ncol, nrow = self._h.getNumCol(), self._h.getNumRow()
        ci, sortie = self._sortie_columns()
        cs = np.full(ncol, int(highspy.HighsBasisStatus.kLower), dtype=np.int8)
        other = np.flatnonzero(~sortie)
        # the other columns are never deleted and new ones are appended: the k-th is the k-th
        cs[other[:len(saved.other)]] = saved.other[:len(other)]
        cs[ci[saved.basic_pool]] = int(highspy.HighsBasisStatus.kBasic)
        rs = np.full(nrow, int(highspy.HighsBasisStatus.kBasic), dtype=np.int8)
        rs[:len(saved.rows)] = saved.rows[:nrow]
        basis = highspy.HighsBasis()
        status = highspy.HighsBasisStatus
        basis.col_status = [status(int(v)) for v in cs]
        basis.row_status = [status(int(v)) for v in rs]
        basis.valid = True
        ok = self._h.setBasis(basis) == highspy.HighsStatus.kOk
        if ok:
            self._dual_next = True
        return ok

    def _sortie_columns(self) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.bool_]]:
        """The highspy column of each pool column (-1: purged) and, per highspy column,
        whether it is a sortie's."""
        ci = np.asarray(self._col_index, dtype=np.int64)
        sortie = np.zeros(self._h.getNumCol(), dtype=bool)
        sortie[ci[ci >= 0]] = True
        return ci, sortie

    # ------------------------------------------------------------------ branching
    def enable_penalties(self, penalty: float = 10.0) -> None:
        """Let the delivery rows and every branching row be violated at ``penalty`` per unit.

        Branching can make a restricted master infeasible (a node asks for a UAV at a node no
        pool column visits, or forbids every column covering a delivery). With a penalised slack
        the master stays feasible, and it is still a relaxation of the node: every solution of the
        node is a solution with slack 0 and the same value, so the master's value and its
        Lagrangian bound still bound the node's J from above. J is at most ``1 + ε_tb``, so a
        penalty of 10 only loosens the bound when a dual would exceed it (a node with no plan,
        which the bound then prunes once the slack exceeds about 0.1). Phase two only.
        """
        if self._phase != 2:
            raise RuntimeError("penalties are for phase two (after every delivery is covered)")
        if penalty <= 1.0 + self.inst.tie_break:
            raise ValueError("the penalty must exceed the largest J, 1 + ε_tb")
        self._penalty = float(penalty)
        if self._slack:
            s = np.array(self._slack, np.int32)
            self._h.changeColsBounds(len(s), s, np.zeros(len(s)), np.ones(len(s)))
            self._h.changeColsCost(len(s), s, np.full(len(s), -self._penalty))
            known = {t[0] for t in self._struct}
            for j, r in zip(self._slack, self._del):
                self._cost[j] = -self._penalty
                if j not in known:
                    self._struct.append((j, 1.0, np.array([int(r)], np.int32), np.ones(1)))
        for j0, j1 in self._branch_slacks.values():
            self._h.changeColsCost(2, np.array([j0, j1], np.int32),
                                   np.full(2, -self._penalty))
            self._cost[j0] = self._cost[j1] = -self._penalty

    def _branch_keys(self, uav_class: int, s: Sortie) -> list[tuple[str, int, int, int]]:
        """The keys of every branching row a sortie of class ``uav_class`` enters (whether the
        row exists or not): its visits, its departure, its landing and its turns."""
        L = self.inst.n_locations
        keys = [(VISIT, uav_class, k * L + loc, 0) for k, loc in zip(s.airborne_epochs, s.path)]
        keys += [(START, uav_class, self._dep[s.start_depot], s.start_epoch),
                 (END, uav_class, self._dep[s.end_depot], s.end_epoch)]
        keys += [(TURN, uav_class, k * L + l2, l1 * L + l3) for k, l1, l2, l3 in turns(s)]
        return keys

    def branch_row(self, kind: str, uav_class: int, i: int, k: int) -> int:
        """A branching row over the sortie columns (created free on first use, with
        coefficients for every pool column and every column added later):

        - ``"visit"``, ``(i, k) = (epoch, location)``: sorties of class ``c`` airborne at
          location ``k`` in epoch ``i``;
        - ``"start"`` / ``"end"``, ``(i, k) = (depot index, epoch)``: sorties of class ``c``
          departing from (landing at) the ``i``-th depot in epoch ``k``;
        - ``"turn"``, ``(i, k) = (epoch·L + l2, l1·L + l3)``: sorties of class ``c`` at ``l1``
          in the epoch before ``epoch``, airborne at ``l2`` in it and at ``l3`` in the next
          (``l1``/``l3`` a depot at a departure or landing; :func:`turns`).

        Its bounds are set by :meth:`set_branch_bounds`; its dual enters pricing as a reward
        (:attr:`Duals.visit`, :attr:`Duals.start`, :attr:`Duals.end`, :attr:`Duals.turn`). Two
        slacks, penalised by :meth:`enable_penalties`, keep the master feasible when the bounds
        cannot be met.
        """
        if kind not in BRANCH_KINDS:
            raise ValueError(f"unknown branching row kind {kind!r}")
        if self._penalty is None:
            raise RuntimeError("enable_penalties() before adding branching rows")
        L = self.inst.n_locations
        sub = (int(i) * L + int(k), 0) if kind == VISIT else (int(i), int(k))
        key = (kind, int(uav_class), *sub)
        if kind == TURN and not (0 <= sub[0] < self.inst.n_epochs * L and 0 <= sub[1] < L * L):
            raise ValueError(f"turn row (epoch·L + l2, l1·L + l3) = {sub} out of range")
        r = self._branch_rows.get(key)
        if r is not None:
            return r
        cls = self.pool.uav_class
        # purged columns get their coefficient when they come back (_entries)
        idx = [self._col_index[j] for j in range(len(self.pool)) if int(cls[j]) == key[1]
               and self._col_index[j] >= 0
               and key in self._branch_keys(key[1], self.pool.sorties[j])]
        self._h.addRow(-INF, INF, len(idx), np.array(idx, np.int32), np.ones(len(idx)))
        r = self._h.getNumRow() - 1
        self._row_lo = np.append(self._row_lo, -INF)
        self._row_up = np.append(self._row_up, INF)
        self._branch_rows[key] = r
        cap = float(self.class_sizes[key[1]])
        # +s lets the row fall short of its lower bound, −s exceed its upper bound
        j0 = self._add(-self._penalty, 0.0, cap, {r: 1.0}, cap)
        j1 = self._add(-self._penalty, 0.0, cap, {r: -1.0}, cap)
        self._cost[j0] = self._cost[j1] = -self._penalty
        self._branch_slacks[r] = (j0, j1)
        return r

    def set_branch_bounds(self, kind: str, uav_class: int, i: int, k: int, lower: float,
                          upper: float) -> None:
        """Bound a branching row (:meth:`branch_row`; -inf/inf: no bound)."""
        r = self.branch_row(kind, uav_class, i, k)
        self._h.changeRowBounds(r, float(lower), float(upper))
        self._row_lo[r], self._row_up[r] = float(lower), float(upper)
        self._dual_next = True

    def clear_branch_bounds(self) -> None:
        """Make every branching row free again (the root master)."""
        for r in self._branch_rows.values():
            if self._row_lo[r] != -INF or self._row_up[r] != INF:
                self._h.changeRowBounds(r, -INF, INF)
                self._row_lo[r], self._row_up[r] = -INF, INF
                self._dual_next = True

    @property
    def branch_bounds(self) -> dict[tuple[str, int, int, int], tuple[float, float]]:
        """The bounded branching rows: ``(kind, class, i, k) -> (lower, upper)``."""
        L = self.inst.n_locations
        out = {}
        for (kind, c, a, b), r in self._branch_rows.items():
            if self._row_lo[r] != -INF or self._row_up[r] != INF:
                key = (kind, c, a // L, a % L) if kind == VISIT else (kind, c, a, b)
                out[key] = (float(self._row_lo[r]), float(self._row_up[r]))
        return out

    def slack_violation(self) -> float:
        """The penalised slack of the last solve (delivery and branching rows; 0: the master
        meets every row)."""
        self._require()
        cv = np.asarray(self._h.getSolution().col_value)
        js = list(self._slack) + [j for pair in self._branch_slacks.values() for j in pair]
        return float(cv[js].sum()) if js else 0.0

    def set_lower(self, index: int, lower: float, *, dual: bool = False) -> None:
        """Fix ``x ≥ lower`` on pool column ``index`` (a dive; 0 releases it).

        A master with lower bounds is a restriction: its value and duals no longer bound J.
        A purged column (:meth:`purge`) must be added again first. With ``dual`` the next
        solve uses the dual simplex (the basis stays dual feasible, not primal): for many
        fixings at once, as in fix-and-reprice, where a primal re-solve on sf-large ran for
        over 10 minutes. The dive's few fixings keep the primal simplex: on sf-large with
        5 UAVs the dual one took 10-18 s for a re-solve the primal one did in 3-4 s.
        """
        j = self._col_index[index]
        if j < 0:
            raise ValueError(f"pool column {index} is not in the LP (purged): add it again")
        self._h.changeColBounds(j, float(lower), INF)
        if dual:
            self._dual_next = True
        if lower > 0:
            self._lower[index] = float(lower)
        else:
            self._lower.pop(index, None)

    @property
    def lower_bounds(self) -> dict[int, float]:
        """Pool columns with a positive lower bound (``index -> lower``)."""
        return dict(self._lower)

    def clear_lower(self) -> None:
        """Release every lower bound set by :meth:`set_lower`."""
        for index in list(self._lower):
            self.set_lower(index, 0.0)

    def row_duals(self, duals: Duals) -> FloatArray:
        """``duals`` as highspy row duals (the delivery rows' sign flipped back)."""
        rd = np.zeros(len(self._row_lo))
        mask = self._svc >= 0
        rd[self._svc[mask]] = duals.service[mask]
        mask = self._win >= 0
        rd[self._win[mask]] = duals.window[mask]
        if len(self._del):
            rd[self._del] = -duals.delivery
        rd[self._flow] = duals.flow
        rd[self._fleet] = duals.fleet
        mask1 = self._omega >= 0
        if duals.omega is not None:
            rd[self._omega[mask1]] = duals.omega[mask1]
        mask2 = self._offl >= 0
        if duals.offload is not None:
            rd[self._offl[mask2]] = duals.offload[mask2]
        flat = {VISIT: None if duals.visit is None else
                duals.visit.reshape(duals.visit.shape[0], -1),
                START: duals.start, END: duals.end, TURN: None}
        for (kind, c, a, b), r in self._branch_rows.items():
            arr = flat[kind]
            if arr is not None:
                rd[r] = -(arr[c, a] if kind == VISIT else arr[c, a, b])
            elif kind == TURN and duals.turn is not None:
                L = self.inst.n_locations
                rd[r] = -duals.turn.get((c, a // L, b // L, a % L, b % L), 0.0)
        return rd

    def lagrangian_part(self, duals: Duals) -> float:
        """``λᵀb + Σ_j ub_j·max(0, c̄_j(λ))`` over the rows and the non-sortie columns.

        With ``|D_c|·F_c(0)`` of exact pricing at the same duals added, this is the Lagrangian
        bound ``L(λ)`` of DECOMPOSITION.md ("Bounds"): an upper bound on J for any duals of the
        right signs (phase two only; u, I and F use their implied bound ``|D_c|``). At the
        master's own optimal duals it equals the master's value.
        """
        if self._phase != 2:
            raise RuntimeError("the Lagrangian bound is defined in phase two only")
        rd = self.row_duals(duals)
        bnd = np.where(rd > 0, self._row_up, self._row_lo)
        total = float(np.dot(rd[rd != 0], bnd[rd != 0]))
        for j, ub, idx, val in self._struct:
            red = self._cost.get(j, 0.0) - float(np.dot(rd[idx], val))
            if red > 0:
                total += ub * red
        return total

    # ------------------------------------------------------------------ solving
    def _run(self) -> int:
        if self._solved:
            # primal simplex from the warm basis after new columns; dual simplex after bounds
            # changed by branching (the basis stays dual feasible then)
            self._h.setOptionValue("simplex_strategy", 1 if self._dual_next else 4)
            self._dual_next = False
        if self.deadline is not None:
            # HiGHS' clock runs over all the runs of one Highs object (1.16)
            left = max(0.0, self.deadline - time.perf_counter())
            self._h.setOptionValue("time_limit", float(self._h.getRunTime()) + left)
        self._h.run()
        self._solved = True
        return int(self._h.getInfo().simplex_iteration_count)

    def solve(self) -> MasterSolution:
        """Solve the RMP (phase one first while deliveries are uncovered; see the module doc)."""
        iters = self._run()
        status = self._h.getModelStatus()
        if self._phase == 1 and status == highspy.HighsModelStatus.kOptimal:
            if self._h.getInfo().objective_function_value >= -TOL:
                self._phase = 2
                self._set_phase_costs()
                iters += self._run()
                status = self._h.getModelStatus()
        sol = self._h.getSolution()
        cv = np.asarray(sol.col_value)
        obj = float(self._h.getInfo().objective_function_value)
        uncovered: tuple[int, ...] = ()
        if status != highspy.HighsModelStatus.kOptimal:
            name = self._h.modelStatusToString(status)
        elif self._phase == 1:
            name = "infeasible_deliveries"
            uncovered = tuple(p for p, j in enumerate(self._slack) if cv[j] > TOL)
        else:
            name = "optimal"
        y = np.zeros_like(np.asarray(self.inst.demand), dtype=np.float64)
        for (k, m, z), j in self._y.items():
            y[k, m, z] = cv[j]
        x = self._pool_values(cv)
        self._last = MasterSolution(name, obj, np.array(x), float(cv[self._theta]), y, uncovered,
                                    iters, self._map_duals(np.asarray(sol.row_dual)))
        return self._last

    def _pool_values(self, values: FloatArray, fill: float = 0.0) -> FloatArray:
        """A per-column highspy vector in pool order (``fill`` for purged columns)."""
        ci = np.asarray(self._col_index, dtype=np.int64)
        out = np.full(len(ci), fill, dtype=np.float64)
        ok = ci >= 0
        out[ok] = np.asarray(values)[ci[ok]]
        return out

    def _map_duals(self, rd: FloatArray) -> Duals:
        # The solver's duals can carry round-off of the wrong sign (-3e-14 on a ≤ row); the
        # Lagrangian bound needs signs exactly right, so γ, π, α, κ, ω are projected on ≥ 0
        # here, and pricing and the bound both use the projected vector.
        rd = np.array(rd, dtype=np.float64)
        le = np.concatenate([self._svc[self._svc >= 0], self._win[self._win >= 0],
                             self._fleet.ravel(), self._omega[self._omega >= 0],
                             self._offl[self._offl >= 0]]).astype(np.int64)
        rd[le] = np.maximum(rd[le], 0.0)
        offl = self._offl[self._offl >= 0]
        rd[offl[self._row_up[offl] == INF]] = 0.0    # freed offload rows (set_offload_active)
        if len(self._del):
            rd[self._del] = np.minimum(rd[self._del], 0.0)     # α = −row_dual ≥ 0
        for r in self._branch_rows.values():
            # a branching row's dual takes the sign its finite bounds allow (0 when free)
            if self._row_up[r] == INF:
                rd[r] = min(rd[r], 0.0)
            if self._row_lo[r] == -INF:
                rd[r] = max(rd[r], 0.0)
        d = Duals.zeros(self.inst, self.n_classes)
        mask = self._svc >= 0
        d.service[mask] = rd[self._svc[mask]]
        mask = self._win >= 0
        d.window[mask] = rd[self._win[mask]]
        if len(self._del):
            d.delivery[:] = -rd[self._del]              # ≥ row of a maximisation
        d.flow[:] = rd[self._flow]
        d.fleet[:] = rd[self._fleet]
        assert d.omega is not None
        mask1 = self._omega >= 0
        d.omega[mask1] = rd[self._omega[mask1]]
        mask2 = self._offl >= 0
        if mask2.any():
            off = np.zeros((self.inst.n_epochs, self.inst.n_locations))
            off[mask2] = rd[self._offl[mask2]]
            d = dataclasses.replace(d, offload=off)
        if self._branch_rows:
            T, L, nb = self.inst.n_epochs, self.inst.n_locations, len(self.inst.depots)
            vis = np.zeros((self.n_classes, T * L))
            start = np.zeros((self.n_classes, nb, T))
            end = np.zeros((self.n_classes, nb, T))
            turn: dict[tuple[int, int, int, int, int], float] = {}
            for (kind, c, a, b), r in self._branch_rows.items():
                if kind == VISIT:
                    vis[c, a] = -rd[r]
                elif kind == START:
                    start[c, a, b] = -rd[r]
                elif kind == END:
                    end[c, a, b] = -rd[r]
                elif rd[r] != 0.0:
                    turn[c, a // L, b // L, a % L, b % L] = -float(rd[r])
            d = dataclasses.replace(d, visit=vis.reshape(self.n_classes, T, L), start=start,
                                    end=end, turn=turn or None)
        return d

    # ------------------------------------------------------------------ after a solve
    def _require(self) -> MasterSolution:
        if self._last is None:
            raise RuntimeError("solve() the master first")
        return self._last

    @property
    def solution(self) -> MasterSolution:
        """The last solve's result."""
        return self._require()

    def duals(self) -> Duals:
        """Duals of the last solve, with the signs of :class:`Duals`."""
        return self._require().duals()

    def reduced_costs(self, duals: Duals | None = None) -> FloatArray:
        """c̄_s of every pool column (:meth:`Column.reduced_cost`) at ``duals`` (default: last)."""
        return self.pool.reduced_costs(self.duals() if duals is None else duals)

    def solver_reduced_costs(self) -> FloatArray:
        """highspy's own column duals of the pool columns at the last solve (NaN for purged
        columns)."""
        self._require()
        return self._pool_values(np.asarray(self._h.getSolution().col_dual), np.nan)

    def basic(self) -> npt.NDArray[np.bool_]:
        """Whether each pool column is basic in the last solve's basis (purged: False)."""
        self._require()
        st = self._h.getBasis().col_status
        return np.array([j >= 0 and st[j] == highspy.HighsBasisStatus.kBasic
                         for j in self._col_index], dtype=bool)

    def ferry_values(self) -> dict[tuple[int, int, int, int], float]:
        """Positive ferry-arc values ``(c, b, b', k) -> F`` of the last solve."""
        self._require()
        cv = self._h.getSolution().col_value
        return {f[:4]: float(cv[f[4]]) for f in self._ferry if cv[f[4]] > TOL}
