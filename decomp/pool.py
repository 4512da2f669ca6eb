"""The column pool: deduplicated master columns stored as numpy arrays.

A :class:`ColumnPool` keeps, per column, its sortie (the plain list :attr:`ColumnPool.sorties`
that the repair MILP reads), its class, its depots and epochs, and its sparse coefficients — the
work it offers the service rows ``a_s(k, m, z)``, the deliveries it covers ``δ_s`` and its
Ω-capacity entries — in CSR form (one ``indptr`` per kind). The arrays give every pool column's
reduced cost at any duals in a few vectorised operations (:meth:`ColumnPool.reduced_costs`),
and :meth:`ColumnPool.column` rebuilds a :class:`~decomp.columns.Column` exactly.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from formulations.plan import Sortie
from formulations.repair import path_key
from instances import Instance

from .columns import Column, offload_entries, omega_entries
from .duals import Duals

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


class _Growing:
    """An append-only array: amortised O(1) appends, a view of the filled part."""

    def __init__(self, dtype: type, width: int = 0) -> None:
        self._shape_tail = (width,) if width else ()
        self._a = np.zeros((16, *self._shape_tail), dtype=dtype)
        self.n = 0

    def extend(self, rows: npt.ArrayLike) -> None:
        r = np.asarray(rows, dtype=self._a.dtype).reshape(-1, *self._shape_tail)
        need = self.n + len(r)
        if need > len(self._a):
            grown = np.zeros((max(need, 2 * len(self._a)), *self._shape_tail), self._a.dtype)
            grown[:self.n] = self._a[:self.n]
            self._a = grown
        self._a[self.n:need] = r
        self.n = need

    @property
    def view(self) -> npt.NDArray[Any]:
        return self._a[:self.n]


class ColumnPool:
    """Deduplicated columns (by :meth:`Column.key`) as arrays (module doc).

    Parameters
    ----------
    inst
        The instance (depot ids, the Ω-capacity entries' data).
    """

    def __init__(self, inst: Instance) -> None:
        self.inst = inst
        self._dep = {int(b): i for i, b in enumerate(inst.depots)}
        self._keys: dict[tuple[object, ...], int] = {}
        self.sorties: list[Sortie] = []
        self._head = _Growing(np.int64, 5)        # class, depot index and epoch at both ends
        self._energy = _Growing(np.float64)
        self._cap_ptr = _Growing(np.int64)
        self._cap_ptr.extend([0])
        self._cap_kmz = _Growing(np.int64, 3)
        self._cap_a = _Growing(np.float64)
        self._cov_ptr = _Growing(np.int64)
        self._cov_ptr.extend([0])
        self._cov = _Growing(np.int64)
        self._om_ptr = _Growing(np.int64)
        self._om_ptr.extend([0])
        self._om_k = _Growing(np.int64)
        self._om_r = _Growing(np.float64)
        # the airborne nodes (k, l) of every column, flattened as k·L + l (branching rows)
        self._vis_ptr = _Growing(np.int64)
        self._vis_ptr.extend([0])
        self._vis = _Growing(np.int64)
        # the entries of every column in the offload rows: (k·L + l, coefficient)
        self._of_ptr = _Growing(np.int64)
        self._of_ptr.extend([0])
        self._of_kl = _Growing(np.int64)
        self._of_a = _Growing(np.float64)

    def __len__(self) -> int:
        return len(self.sorties)

    def __iter__(self) -> Iterator[Column]:
        return (self.column(i) for i in range(len(self)))

    def __getitem__(self, i: int) -> Column:
        return self.column(i)

    def index(self, col: Column) -> int | None:
        """The pool index of a column equal to ``col``, or None."""
        return self._keys.get(col.key())

    def add(self, col: Column) -> tuple[int, bool]:
        """Add ``col`` unless an equal one is in the pool: its index, and whether it is new."""
        return self.add_many([col])[0]

    def add_many(self, cols: Sequence[Column]) -> list[tuple[int, bool]]:
        """:meth:`add` for each of ``cols`` in turn (a later copy of an earlier one is not
        new), each array extended once: per column, its dozen small extensions cost more than
        the rest of its addition."""
        out: list[tuple[int, bool]] = []
        new: list[Column] = []
        for col in cols:
            key = col.key()
            known = self._keys.get(key)
            if known is not None:
                out.append((known, False))
                continue
            i = len(self.sorties)
            self._keys[key] = i
            self.sorties.append(col.sortie)
            new.append(col)
            out.append((i, True))
        if new:
            self._extend(new)
        return out

    def _extend(self, cols: Sequence[Column]) -> None:
        """Append the arrays' rows of ``cols`` (new columns, in pool order)."""
        L = self.inst.n_locations
        head: list[tuple[int, int, int, int, int]] = []
        kmz: list[tuple[int, int, int]] = []
        energy: list[float] = []
        cap_a: list[float] = []
        om_r: list[float] = []
        of_a: list[float] = []
        cap_n: list[int] = []
        cov: list[int] = []
        cov_n: list[int] = []
        om_k: list[int] = []
        om_n: list[int] = []
        vis: list[int] = []
        vis_n: list[int] = []
        of_kl: list[int] = []
        of_n: list[int] = []
        for col in cols:
            s = col.sortie
            head.append((col.uav_class, self._dep[s.start_depot], s.start_epoch,
                         self._dep[s.end_depot], s.end_epoch))
            energy.append(col.energy)
            for k, m, z, a in col.capacity:
                kmz.append((k, m, z))
                cap_a.append(a)
            cap_n.append(len(col.capacity))
            cov.extend(col.covers)
            cov_n.append(len(col.covers))
            om = omega_entries(self.inst, col)
            om_k.extend(k for k, _ in om)
            om_r.extend(r for _, r in om)
            om_n.append(len(om))
            nodes = [k * L + loc for k, loc in zip(s.airborne_epochs, s.path)]
            vis.extend(nodes)
            vis_n.append(len(nodes))
            of = offload_entries(self.inst, col)
            of_kl.extend(k * L + loc for k, loc, _ in of)
            of_a.extend(a for *_, a in of)
            of_n.append(len(of))
        self._head.extend(head)
        self._energy.extend(energy)
        for arr, ptr, rows, counts in ((self._cap_a, self._cap_ptr, cap_a, cap_n),
                                       (self._cov, self._cov_ptr, cov, cov_n),
                                       (self._om_k, self._om_ptr, om_k, om_n),
                                       (self._vis, self._vis_ptr, vis, vis_n),
                                       (self._of_kl, self._of_ptr, of_kl, of_n)):
            ptr.extend(arr.n + np.cumsum(counts))
            arr.extend(rows)
        self._cap_kmz.extend(np.array(kmz, dtype=np.int64).reshape(-1, 3))
        self._om_r.extend(om_r)
        self._of_a.extend(of_a)

    # ------------------------------------------------------------------ arrays
    @property
    def uav_class(self) -> IntArray:
        """Class of every column, shape ``(n,)``."""
        return self._head.view[:, 0]

    @property
    def energy(self) -> FloatArray:
        """Energy (Wh) of every column, shape ``(n,)``."""
        return self._energy.view

    def path_key(self, i: int) -> tuple[object, ...]:
        """Column ``i``'s path with its class, ``(class, *path_key(sortie))``: the key of a
        path in the integer master (:func:`formulations.repair.repair`), shared by the columns
        that differ only in their service."""
        return (int(self.uav_class[i]), *path_key(self.sorties[i]))

    def column(self, i: int) -> Column:
        """Column ``i`` rebuilt from the arrays (equal to the column added)."""
        if not 0 <= i < len(self):
            raise IndexError(f"pool column {i} of {len(self)}")
        a, b = self._cap_ptr.view[i], self._cap_ptr.view[i + 1]
        kmz = self._cap_kmz.view[a:b]
        cap = tuple((int(k), int(m), int(z), float(x))
                    for (k, m, z), x in zip(kmz, self._cap_a.view[a:b]))
        c0, c1 = self._cov_ptr.view[i], self._cov_ptr.view[i + 1]
        covers = tuple(int(p) for p in self._cov.view[c0:c1])
        return Column(self.sorties[i], covers, cap, float(self._energy.view[i]),
                      int(self._head.view[i, 0]))

    def reduced_costs(self, duals: Duals) -> FloatArray:
        """c̄_s of every column at ``duals`` (:meth:`Column.reduced_cost`, vectorised)."""
        n = len(self)
        if n == 0:
            return np.zeros(0)
        out = np.zeros(n)
        cap_ptr = self._cap_ptr.view
        if self._cap_a.n:
            kmz = self._cap_kmz.view
            g = duals.service[kmz[:, 0], kmz[:, 1], kmz[:, 2]] * self._cap_a.view
            out += np.bincount(np.repeat(np.arange(n), np.diff(cap_ptr)), weights=g,
                               minlength=n)
        if self._cov.n:
            out += np.bincount(np.repeat(np.arange(n), np.diff(self._cov_ptr.view)),
                               weights=duals.delivery[self._cov.view], minlength=n)
        if duals.omega is not None and self._om_k.n:
            w = np.asarray(duals.omega)[self._om_k.view] * self._om_r.view
            out += np.bincount(np.repeat(np.arange(n), np.diff(self._om_ptr.view)), weights=w,
                               minlength=n)
        if duals.offload is not None and self._of_kl.n:
            w = np.asarray(duals.offload).ravel()[self._of_kl.view] * self._of_a.view
            out -= np.bincount(np.repeat(np.arange(n), np.diff(self._of_ptr.view)), weights=w,
                               minlength=n)
        h = self._head.view
        if duals.visit is not None and self._vis.n:
            rows = np.repeat(np.arange(n), np.diff(self._vis_ptr.view))
            vis = np.asarray(duals.visit).reshape(duals.visit.shape[0], -1)
            out += np.bincount(rows, weights=vis[h[rows, 0], self._vis.view], minlength=n)
        if duals.turn and self._vis.n:
            out += self._turn_values(duals.turn, n)
        flow = np.asarray(duals.flow)
        out += flow[h[:, 0], h[:, 1], h[:, 2]] - flow[h[:, 0], h[:, 3], h[:, 4]]
        if duals.start is not None:
            out += np.asarray(duals.start)[h[:, 0], h[:, 1], h[:, 2]]
        if duals.end is not None:
            out += np.asarray(duals.end)[h[:, 0], h[:, 3], h[:, 4]]
        return out

    def _turn_values(self, turn: dict[tuple[int, int, int, int, int], float],
                     n: int) -> FloatArray:
        """Σ over each column's turns of their reward (:func:`decomp.columns.turns`)."""
        L = self.inst.n_locations
        ptr = np.asarray(self._vis_ptr.view, dtype=np.int64)
        rows = np.repeat(np.arange(n), np.diff(ptr))
        vis = np.asarray(self._vis.view, dtype=np.int64)
        h = np.asarray(self._head.view, dtype=np.int64)
        depots = np.asarray(self.inst.depots, dtype=np.int64)
        loc = vis % L
        first = np.zeros(len(vis), dtype=bool)
        first[ptr[:-1][np.diff(ptr) > 0]] = True
        last = np.zeros(len(vis), dtype=bool)
        last[ptr[1:][np.diff(ptr) > 0] - 1] = True
        prev = np.where(first, depots[h[rows, 1]], np.roll(loc, 1))
        nxt = np.where(last, depots[h[rows, 3]], np.roll(loc, -1))
        out = np.zeros(n)
        for (c, k, l1, l2, l3), v in turn.items():
            hit = (vis == k * L + l2) & (prev == l1) & (nxt == l3) & (h[rows, 0] == c)
            if v != 0.0 and hit.any():
                out += np.bincount(rows[hit], minlength=n) * v
        return out

    def departures(self, x: FloatArray, n_classes: int = 1) -> tuple[FloatArray, FloatArray]:
        """Sorties departing from and landing at every depot epoch under column values ``x``:
        ``Σ_s x_s·[s leaves b at k]`` and ``Σ_s x_s·[s lands at b at k]`` per class, each of
        shape ``(n_classes, n_depots, T)``."""
        shape = (n_classes, len(self._dep), self.inst.n_epochs)
        out, land = np.zeros(shape), np.zeros(shape)
        h = np.asarray(self._head.view, dtype=np.int64)
        xv = np.asarray(x, np.float64)[:len(self)]
        np.add.at(out, (h[:, 0], h[:, 1], h[:, 2]), xv)
        np.add.at(land, (h[:, 0], h[:, 3], h[:, 4]), xv)
        return out, land

    def occupancy(self, x: FloatArray, n_classes: int = 1) -> FloatArray:
        """UAVs at every airborne node under column values ``x``: ``Σ_s x_s·[s at (k, l)]``
        per class, shape ``(n_classes, T, L)``."""
        T, L = self.inst.n_epochs, self.inst.n_locations
        out = np.zeros((n_classes, T * L))
        n = len(self)
        if n and self._vis.n:
            rows = np.repeat(np.arange(n), np.diff(self._vis_ptr.view))
            cls = np.asarray(self._head.view[rows, 0], dtype=np.int64)
            vis = np.asarray(self._vis.view, dtype=np.int64)
            np.add.at(out, (cls, vis), np.asarray(x, np.float64)[rows])
        return out.reshape(n_classes, T, L)
