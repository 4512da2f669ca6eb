# ruff: noqa: E741  (``l`` is the location index of MODEL.md throughout)
"""The heuristic's route graph: alternative routes between locations (paper, "Heuristic
Algorithm"; ``docs/heuristic.md``).

A :class:`Route` from ``l1`` to ``l2`` is a walk over the location graph (one move per epoch
between locations within ``V``): the shortest path, every path through one intermediate
location ``l3`` (shortest ``l1 → l3`` then shortest ``l3 → l2``), and every path through two
(``l1 → l3 → l4 → l2``), each at most twice as long (km) as the shortest. Its weights are

- ``epochs`` ψ, the number of moves (one epoch each);
- ``e0``, ``e1``: the energy at load ``w`` is ``e0 + e1·w`` (the sum of the instance's tables over
  the moves), so the energy at the tour's load is exact;
- ``coverage`` c and ``monitoring`` ν: the service a UAV can do along the route, as the sum over
  the locations it is at after each move of :meth:`RouteGraph.location_value` (the best use of
  one epoch of radio, resp. camera, time, normalised by the zones' mean demand).

Walks never pass through a depot: a UAV at a depot is grounded (MODEL 3.3), so a depot can only
be a route's end. Routes no better than another on every one of ψ, e (both e0 and e1, hence at
every load), c and ν are dropped (Pareto filtering), which keeps insertion fast.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import numpy.typing as npt
from numba import njit
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from instances import Instance

FloatArray = npt.NDArray[np.float64]
#: Longest alternative route, as a multiple of the shortest (the paper's "twice").
STRETCH = 2.0
_TOL = 1e-9


@dataclass(frozen=True)
class Route:
    """A walk from ``path[0]`` to ``path[-1]``, one move per epoch, with its weights."""

    path: tuple[int, ...]
    epochs: int
    e0: float
    e1: float
    coverage: float
    monitoring: float

    def energy(self, load: float) -> float:
        """Energy (Wh) of the route's moves carrying ``load`` kg."""
        return self.e0 + self.e1 * load

    def weights(self) -> tuple[float, float, float, float, float]:
        """(ψ, e0, e1, c, ν), the criteria of the Pareto filter."""
        return (float(self.epochs), self.e0, self.e1, self.coverage, self.monitoring)


def mission_value(quality: FloatArray, demand: FloatArray) -> float:
    """The best normalised work of one epoch of one item's time at one location: a fractional
    knapsack ``max Σ_z μ_z q_z / n_z`` with ``Σ μ_z ≤ 1`` and ``μ_z q_z ≤ n_z`` (zones with
    ``n_z = 0`` or ``q_z = 0`` give nothing)."""
    ok = (quality > 0) & (demand > 0)
    if not ok.any():
        return 0.0
    q, n = quality[ok], demand[ok]
    order = np.argsort(-(q / n), kind="stable")
    left, value = 1.0, 0.0
    for j in order:
        mu = min(left, n[j] / q[j])
        value += mu * q[j] / n[j]
        left -= mu
        if left <= _TOL:
            break
    return float(value)


class RouteGraph:
    """Alternative routes between the locations of an instance, computed on demand and cached.

    Parameters
    ----------
    inst
        The instance (its ``can_move``, ``distance``, ``e0``, ``e1``, ``quality``, ``demand``).
    stretch
        A route is kept when its length is at most ``stretch`` times the shortest.
    """

    def __init__(self, inst: Instance, stretch: float = STRETCH) -> None:
        self.inst = inst
        self.stretch = float(stretch)
        L = inst.n_locations
        depots = [int(b) for b in inst.depots]
        self._depot = np.zeros(L, dtype=bool)
        self._depot[depots] = True
        # Depots are split into a source (index b) and a sink (index L + i) so that no
        # shortest path runs through a depot.
        self._sink = {b: L + i for i, b in enumerate(depots)}
        dist = np.asarray(inst.distance, dtype=float)
        move = np.asarray(inst.can_move) & ~np.eye(L, dtype=bool)
        rows, cols, w = [], [], []
        for a, b in zip(*np.nonzero(move)):
            a, b = int(a), int(b)
            head = self._sink.get(b, b)
            rows.append(a)
            cols.append(head)
            w.append(max(float(dist[a, b]), _TOL))  # csgraph reads 0 as "no edge"
        n = L + len(depots)
        g = csr_matrix((w, (rows, cols)), shape=(n, n))
        self._dist, self._pred = shortest_path(g, method="D", directed=True,
                                               return_predecessors=True)
        self._cache: dict[tuple[int, int], tuple[Route, ...]] = {}
        self._wcache: dict[tuple[int, int], FloatArray] = {}
        self._walks: dict[tuple[int, int], tuple[int, ...] | None] = {}

    # ------------------------------------------------------------------ location values
    @cached_property
    def mean_demand(self) -> FloatArray:
        """n̄(m, z): mean demand per epoch over the horizon, shape ``(2, Z)``."""
        return np.asarray(self.inst.demand, dtype=float).mean(axis=0)

    @cached_property
    def location_value(self) -> FloatArray:
        """v(l, m): the normalised work of one epoch at ``l`` (:func:`mission_value` against the
        mean demand), shape ``(L, 2)``; zero at depots (grounded)."""
        q = np.asarray(self.inst.quality, dtype=float)
        nb = self.mean_demand
        out = np.zeros((self.inst.n_locations, 2))
        for l in range(self.inst.n_locations):
            if not self._depot[l]:
                for m in range(2):
                    out[l, m] = mission_value(q[l, m], nb[m])
        return out

    # ------------------------------------------------------------------ shortest paths
    def _to(self, l: int) -> int:
        return self._sink.get(l, l)

    def length(self, l1: int, l2: int) -> float:
        """Shortest length (km) from ``l1`` to ``l2`` avoiding depots inside; inf if none."""
        if l1 == l2:
            return 0.0
        return float(self._dist[l1, self._to(l2)])

    def shortest_walk(self, l1: int, l2: int) -> tuple[int, ...] | None:
        """The shortest walk ``(l1, …, l2)`` (avoiding depots inside), or None."""
        key = (l1, l2)
        if key not in self._walks:
            self._walks[key] = self._walk(l1, l2)
        return self._walks[key]

    def _walk(self, l1: int, l2: int) -> tuple[int, ...] | None:
        if l1 == l2:
            return (l1,)
        t = self._to(l2)
        if not np.isfinite(self._dist[l1, t]):
            return None
        out = [l2]
        v = int(self._pred[l1, t])
        while v != l1:
            out.append(v)
            v = int(self._pred[l1, v])
        out.append(l1)
        return tuple(reversed(out))

    # ------------------------------------------------------------------ routes
    @cached_property
    def _segments(self) -> FloatArray:
        """Weights (ψ, e0, e1, c, ν) of every shortest walk, shape ``(5, L, L + |depots|)``
        (target index: a depot's sink), inf where unreachable: alternative routes are sums of
        two or three of them."""
        L = self.inst.n_locations
        n = self._dist.shape[1]
        e0 = np.asarray(self.inst.e0, dtype=float)
        e1 = np.asarray(self.inst.e1, dtype=float)
        val = self.location_value
        seg = np.full((5, L, n), np.inf)
        for s in range(L):
            for t in range(n):
                real = t if t < L else int(self.inst.depots[t - L])
                if s == t or not np.isfinite(self._dist[s, t]):
                    continue
                w = self.shortest_walk(s, real)
                assert w is not None
                a = np.asarray(w[:-1], dtype=np.int64)
                b = np.asarray(w[1:], dtype=np.int64)
                seg[:, s, t] = (len(b), e0[a, b].sum(), e1[a, b].sum(), val[b, 0].sum(),
                                val[b, 1].sum())
        return seg

    def routes(self, l1: int, l2: int) -> tuple[Route, ...]:
        """The Pareto-filtered alternative routes from ``l1`` to ``l2``, shortest first (fewest
        epochs, then least energy); empty when ``l2`` cannot be reached. ``l1 == l2`` gives the
        single route that stays (ψ = 0)."""
        key = (int(l1), int(l2))
        if key not in self._cache:
            self._cache[key] = self._build(*key)
        return self._cache[key]

    def weights(self, l1: int, l2: int) -> FloatArray:
        """:meth:`Route.weights` of :meth:`routes` ``(l1, l2)`` as an array ``(n, 5)`` (cached)."""
        key = (int(l1), int(l2))
        w = self._wcache.get(key)
        if w is None:
            rs = self.routes(*key)
            w = np.array([r.weights() for r in rs]) if rs else np.zeros((0, 5))
            self._wcache[key] = w
        return w

    def _route(self, walk: tuple[int, ...]) -> Route:
        inst = self.inst
        a = np.asarray(walk[:-1], dtype=np.int64)
        b = np.asarray(walk[1:], dtype=np.int64)
        v = self.location_value[b] if len(b) else np.zeros((0, 2))
        return Route(walk, len(b), float(np.asarray(inst.e0)[a, b].sum()),
                     float(np.asarray(inst.e1)[a, b].sum()), float(v[:, 0].sum()),
                     float(v[:, 1].sum()))

    def _build(self, l1: int, l2: int) -> tuple[Route, ...]:
        if l1 == l2:
            return (self._route((l1,)),)
        t = self._to(l2)
        if not np.isfinite(self._dist[l1, t]):
            return ()
        limit = self.stretch * self._dist[l1, t] + 1e-7
        L = self.inst.n_locations
        mid = np.array([l for l in range(L) if not self._depot[l] and l not in (l1, l2)],
                       dtype=np.int64)
        d, seg = self._dist, self._segments
        vias = [np.full((1, 2), -1, dtype=np.int64)]   # intermediate stops, -1: none
        weights = [seg[:, l1, t][None, :]]
        if len(mid):
            one = mid[d[l1, mid] + d[mid, t] <= limit]
            vias.append(np.column_stack([one, np.full(len(one), -1)]))
            weights.append((seg[:, l1, one] + seg[:, one, t]).T)
            two = d[l1, mid][:, None] + d[np.ix_(mid, mid)] + d[mid, t][None, :]
            np.fill_diagonal(two, np.inf)
            ii, jj = np.nonzero(two <= limit)
            a, b = mid[ii], mid[jj]
            vias.append(np.column_stack([a, b]))
            weights.append((seg[:, l1, a] + seg[:, a, b] + seg[:, b, t]).T)
        w = np.vstack(weights)
        via = np.vstack(vias)
        routes: dict[tuple[int, ...], Route] = {}
        for i in np.flatnonzero(pareto_mask(w)):
            walk = self._join(l1, *(int(x) for x in via[i] if x >= 0), l2)
            if walk is not None and walk not in routes:
                psi, e0, e1, c, nu = (float(x) for x in w[i])
                routes[walk] = Route(walk, int(round(psi)), e0, e1, c, nu)
        return tuple(sorted(routes.values(), key=lambda r: (r.epochs, r.e0, r.e1, r.path)))

    def _join(self, *stops: int) -> tuple[int, ...] | None:
        out: list[int] = [stops[0]]
        for a, b in zip(stops[:-1], stops[1:]):
            w = self.shortest_walk(a, b)
            if w is None:
                return None
            out.extend(w[1:])
        return tuple(out)


@njit(cache=True)
def _sweep(w: FloatArray) -> npt.NDArray[np.bool_]:  # pragma: no cover - compiled
    # rows sorted lexicographically: a row's dominators all come before it, and a dominated
    # row's dominator is dominated by (or is) a front row, so comparing with the front suffices
    n, m = w.shape
    front = np.empty(n, np.int64)
    nf = 0
    keep = np.zeros(n, np.bool_)
    for i in range(n):
        beaten = False
        for f in range(nf):
            j = front[f]
            le = True
            for c in range(m):
                if w[j, c] > w[i, c]:
                    le = False
                    break
            if le:  # no worse everywhere: better somewhere, or identical (earlier wins)
                beaten = True
                break
        if not beaten:
            front[nf] = i
            nf += 1
            keep[i] = True
    return keep


def pareto_mask(weights: FloatArray) -> npt.NDArray[np.bool_]:
    """Rows of ``weights`` (ψ, e0, e1, c, ν) that no other row dominates (no worse on every
    criterion, better on one: ψ, e0, e1 minimised, c, ν maximised, compared to 1e-9); of
    identical rows the first is kept."""
    w = np.array(weights, dtype=float)
    w[:, 3:] *= -1.0
    w = np.round(w / _TOL) * _TOL
    order = np.lexsort(w.T[::-1])  # stable: identical rows keep their order
    keep = np.zeros(len(w), dtype=bool)
    keep[order[_sweep(np.ascontiguousarray(w[order]))]] = True
    return keep
