# ruff: noqa: E741  (``l`` is the location index of MODEL.md throughout)
"""Service tours in the time the heuristic's delivery tours leave, and transits between depots
(``docs/heuristic.md``; the packing of the delivery tours is :mod:`formulations.packing`).

**Service tours** (an extension: the paper stops once every delivery is placed). UAVs are
filled in index order, each free slot (before, between and after its sorties; the whole horizon
for an unused UAV, at the depot where the first service tour is best) with tours depot → x →
depot. For each location ``x`` the routes out and back are the :data:`SERVICE_PAIRS` pairs of
least insertion cost ``f`` within the battery plus the one of least energy; the UAV may depart at
any epoch of the slot and hovers at ``x`` as long as the battery and the slot allow. Each
location's tour of greatest linear value (the best radio and camera time of a UAV at ``(k, l)``
against the open demand, at the gradient of a softmin of the windows' estimated satisfaction) is
then scored by the gain it brings to that smooth objective (:meth:`Scheduler.estimate`), and the
best is kept while the gain is positive. A mission whose data cannot leave ``l`` (no ground link,
``s(m) > 0``) is worth nothing there.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from instances import Instance

from .insertion import Weights
from .plan import Sortie
from .route_graph import RouteGraph
from .tour import FULL_KIT

FloatArray = npt.NDArray[np.float64]
#: Route pairs (out, back) tried per service location, the cheapest under the weights.
SERVICE_PAIRS = 3
#: Softmin temperature (satisfaction units) of the service value: the lowest windows dominate.
TEMPERATURE = 0.05
#: Weight of the served fraction φ beside the softmin, so that UAVs that cannot move the
#: minimum still serve.
PHI_WEIGHT = 0.02
_TOL = 1e-9


class Scheduler:
    """Transits between depots and service tours (module doc).

    Parameters
    ----------
    inst, graph, weights
        The instance, its route graph and the setting's weights (they choose the routes of a
        service tour; its location and length follow the objective).
    equipment
        The kit of every sortie (radio and camera).
    """

    def __init__(self, inst: Instance, graph: RouteGraph, weights: Weights,
                 equipment: tuple[str, ...] = FULL_KIT) -> None:
        self.inst = inst
        self.graph = graph
        self.weights = weights
        self.equipment = equipment
        self.kit = float(sum(inst.equipment_weight[e] for e in equipment))
        T, H = inst.n_epochs, inst.horizon
        self._q = np.asarray(inst.quality, dtype=float)              # (L, 2, Z)
        self._n = np.asarray(inst.demand, dtype=float)               # (T, 2, Z)
        s = np.asarray(inst.data_per_work, dtype=float)
        up = np.asarray(inst.ground_rate, dtype=float) > 0
        useful = np.ones((inst.n_locations, 2), dtype=bool)
        useful[~up] = s <= 0
        useful[np.asarray(inst.is_depot)] = False
        self._q = self._q * useful[:, :, None]
        # window membership: epoch h lies in the windows of the evaluation epochs k - H .. k
        ev = np.asarray(list(inst.eval_epochs), dtype=np.int64)
        self._member = np.zeros((len(ev), T))
        for i, k in enumerate(ev):
            self._member[i, k - H:k + 1] = 1.0
        self._N = np.asarray(inst.window_demand, dtype=float)       # (K, 2, Z), K = eval epochs
        total = self._n.sum(axis=(0, 2))                            # (2,)
        self._phi = np.where(total > 0, PHI_WEIGHT / np.where(total > 0, total, 1.0), 0.0)
        self.residual = self._n.copy()
        self._pairs: dict[tuple[int, int], list[tuple[int, int]]] = {}
        self._cands: dict[int, dict[str, npt.NDArray[Any]]] = {}

    # ------------------------------------------------------------------ transits
    def transit(self, a: int, b: int, depart: int) -> Sortie | None:
        """A sortie from depot ``a`` to depot ``b`` along the fastest route, or None."""
        routes = self.graph.routes(a, b)
        if not routes:
            return None
        r = routes[0]
        path = r.path[1:-1]
        eq = self.equipment if path else ()
        load = self.kit if path else 0.0
        if r.energy(load) > self.inst.battery + 1e-9 or depart + r.epochs > self.inst.n_epochs - 1:
            return None
        return Sortie(a, depart, b, depart + r.epochs, path, eq)

    # ------------------------------------------------------------------ service estimate
    def gradient(self) -> FloatArray:
        """Value of one unit of work per (epoch, mission, zone), shape ``(T, 2, Z)``: the
        gradient of a softmin of the windows' satisfaction (estimated from the open demand)
        plus a small share of the served fraction."""
        served = self._n - self.residual
        ok = self._N > 0
        sig = np.where(ok, np.einsum("kt,tmz->kmz", self._member, served)
                       / np.where(ok, self._N, 1.0), np.inf)
        low = float(sig[ok].min()) if ok.any() else 0.0
        e = np.where(ok, np.exp(-(sig - low) / TEMPERATURE), 0.0)
        e /= max(float(e.sum()), _TOL)
        g = np.einsum("kt,kmz->tmz", self._member, e / np.where(ok, self._N, 1.0))
        return g + self._phi[None, :, None] * (self._n > 0)

    def _work(self, ks: npt.NDArray[np.int64], ls: npt.NDArray[np.int64],
              grad: FloatArray) -> tuple[FloatArray, FloatArray]:
        """For UAVs at ``(ks[i], ls[i])``: the value of their best radio and camera time against
        the open demand (a fractional knapsack per mission, by value per unit of time) and the
        work per (mission, zone) it does, shapes ``(n,)`` and ``(n, 2, Z)``."""
        q = self._q[ls]                                      # (n, 2, Z)
        r = self.residual[ks]                                # (n, 2, Z)
        g = grad[ks]
        cap = np.where(q > 0, np.minimum(r / np.where(q > 0, q, 1.0), 1.0), 0.0)
        rate = q * g
        order = np.argsort(-rate, axis=2, kind="stable")
        cs = np.take_along_axis(cap, order, axis=2)
        mu_s = np.clip(1.0 - (np.cumsum(cs, axis=2) - cs), 0.0, cs)
        mu = np.zeros_like(mu_s)
        np.put_along_axis(mu, order, mu_s, axis=2)
        return (mu * rate).sum(axis=(1, 2)), mu * q

    def value(self) -> FloatArray:
        """Value of a UAV per (epoch, location) against the open demand, shape ``(T, L)``."""
        T, L = self.inst.n_epochs, self.inst.n_locations
        kk, ll = np.meshgrid(np.arange(T), np.arange(L), indexing="ij")
        v, _ = self._work(kk.ravel(), ll.ravel(), self.gradient())
        return v.reshape(T, L)

    def estimate(self, residual: FloatArray | None = None) -> float:
        """The smooth objective the service tours raise: a softmin (temperature
        :data:`TEMPERATURE`) of the windows' estimated satisfaction plus :data:`PHI_WEIGHT`
        times the estimated served fraction."""
        r = self.residual if residual is None else residual
        return float(self._estimates(r[None])[0])

    def _estimates(self, residuals: FloatArray) -> FloatArray:
        """:meth:`estimate` of each of a stack of open demands, shape ``(C, T, 2, Z)``."""
        served = self._n[None] - residuals
        ok = self._N > 0
        if not ok.any():
            return np.zeros(len(residuals))
        sig = np.einsum("kt,ctmz->ckmz", self._member, served)[:, ok] / self._N[ok]
        low = sig.min(axis=1)
        # the sum (not the mean) keeps the softmin below the minimum: one window left at zero
        # weighs as much as it does in θ
        soft = low - TEMPERATURE * np.log(np.exp(-(sig - low[:, None]) / TEMPERATURE).sum(axis=1))
        return soft + (self._phi[None, None, :, None] * served).sum(axis=(1, 2, 3))

    def _after_many(self, sorties: list[Sortie], grad: FloatArray) -> FloatArray:
        """The open demand once each sortie's estimated work is done, shape ``(C, T, 2, Z)``
        (zones served in the order of ``grad``)."""
        T = self.inst.n_epochs
        ks, ls, cs = [], [], []
        for c, s in enumerate(sorties):
            for k in s.airborne_epochs:
                if k < T:
                    ks.append(k)
                    ls.append(s.location(k))
                    cs.append(c)
        r = np.repeat(self.residual[None], len(sorties), axis=0)
        if ks:
            k_ = np.asarray(ks, dtype=np.int64)
            _, work = self._work(k_, np.asarray(ls, dtype=np.int64), grad)
            np.subtract.at(r, (np.asarray(cs, dtype=np.int64), k_), work)
            np.maximum(r, 0.0, out=r)
        return r

    def _after(self, s: Sortie, grad: FloatArray | None = None) -> FloatArray:
        """The open demand once ``s``'s estimated work is done."""
        return self._after_many([s], self.gradient() if grad is None else grad)[0]

    def serve(self, s: Sortie) -> None:
        """Take the estimated work of ``s``'s airborne epochs off the open demand."""
        self.residual = self._after(s)

    # ------------------------------------------------------------------ service tours
    def _service_pairs(self, depot: int, x: int) -> list[tuple[int, int]]:
        """The :data:`SERVICE_PAIRS` route pairs ``depot → x → depot`` of least cost (ties:
        fewer epochs, less energy) within the battery, and the one of least energy, as indices
        into the route lists (cached)."""
        key = (depot, x)
        if key not in self._pairs:
            wo, wb = self.graph.weights(depot, x), self.graph.weights(x, depot)
            cost = (self.weights.costs(wo)[:, None] + self.weights.costs(wb)[None, :]).ravel()
            psi = (wo[:, 0][:, None] + wb[:, 0][None, :]).ravel()
            en = (wo[:, 1] + wo[:, 2] * self.kit)[:, None] + (wb[:, 1] + wb[:, 2] * self.kit)
            en = en.ravel()
            i, j = (a.ravel() for a in np.meshgrid(np.arange(len(wo)), np.arange(len(wb)),
                                                   indexing="ij"))
            fits = np.flatnonzero(en <= self.inst.battery + 1e-9)
            order = fits[np.lexsort((j[fits], i[fits], en[fits], psi[fits], cost[fits]))]
            pick = list(order[:SERVICE_PAIRS])
            if len(fits):  # and the pair that leaves the most battery to hover
                frugal = int(fits[np.lexsort((j[fits], i[fits], psi[fits], en[fits]))[0]])
                if frugal not in pick:
                    pick.append(frugal)
            self._pairs[key] = [(int(i[k]), int(j[k])) for k in pick]
        return self._pairs[key]

    def _candidates(self, depot: int) -> dict[str, npt.NDArray[Any]]:
        """Every service tour shape from ``depot`` (location, route pair) as padded arrays:
        ``x``, ``go`` (locations after each move out, -1 padded), ``back`` (locations before
        landing), ``psi`` (moves out and back), ``wmax`` (hover epochs the battery allows)
        (cached)."""
        if depot in self._cands:
            return self._cands[depot]
        inst = self.inst
        rows: list[tuple[int, tuple[int, ...], tuple[int, ...], int, int, int, int]] = []
        for x in range(inst.n_locations):
            if inst.is_depot[x]:
                continue
            outs, backs = self.graph.routes(depot, x), self.graph.routes(x, depot)
            if not outs or not backs:
                continue
            hover = inst.move_energy(x, x, self.kit)
            for i, j in self._service_pairs(depot, x):
                g, h = outs[i], backs[j]
                spare = inst.battery - g.energy(self.kit) - h.energy(self.kit)
                wmax = inst.n_epochs if hover <= 0 else int(np.floor(spare / hover + 1e-9))
                rows.append((x, g.path[1:], h.path[1:-1], g.epochs, h.epochs, wmax, len(rows)))
        n = len(rows)
        lg = max((len(r[1]) for r in rows), default=0)
        lb = max((len(r[2]) for r in rows), default=0)
        go = np.full((n, max(lg, 1)), -1, dtype=np.int64)
        back = np.full((n, max(lb, 1)), -1, dtype=np.int64)
        for c, r in enumerate(rows):
            go[c, :len(r[1])] = r[1]
            back[c, :len(r[2])] = r[2]
        out = {"x": np.array([r[0] for r in rows], dtype=np.int64), "go": go, "back": back,
               "pg": np.array([r[3] for r in rows], dtype=np.int64),
               "ph": np.array([r[4] for r in rows], dtype=np.int64),
               "wmax": np.array([r[5] for r in rows], dtype=np.int64)}
        self._cands[depot] = out
        return out

    def service_tour(self, depot: int, start: int, end: int,
                     val: FloatArray) -> tuple[float, Sortie] | None:
        """The best service tour from ``depot`` departing in ``start .. end - 2`` and landing by
        ``end`` (module doc), with its gain in :meth:`estimate`, or None. Each location's tour
        is the one of greatest value ``val``; the location is the one whose tour raises the
        estimate most."""
        cd = self._candidates(depot)
        if not len(cd["x"]) or end - start < 2:
            return None
        T, L = val.shape
        # pad: location -1 and epochs past the horizon read a zero
        vp = np.zeros((T + 1, L + 1))
        vp[:T, :L] = val
        cum = np.vstack([np.zeros((1, L)), np.cumsum(val, axis=0)])   # cum[k] = Σ_{<k}
        x, go, back, pg, ph = cd["x"], cd["go"], cd["back"], cd["pg"], cd["ph"]
        k0 = np.arange(start, end - 1)                                  # (S,)
        w = np.minimum(end - k0[None, :] - (pg + ph)[:, None], cd["wmax"][:, None])  # (C, S)
        ok = w >= 0
        w = np.maximum(w, 0)
        ep = np.minimum(k0[None, :, None] + 1 + np.arange(go.shape[1]), T)   # (1, S, Lg)
        v = vp[ep, go[:, None, :]].sum(axis=2)                             # (C, S)
        a = k0[None, :] + pg[:, None] + 1                                  # first hover epoch
        v += cum[np.minimum(a + w, T), x[:, None]] - cum[np.minimum(a, T), x[:, None]]
        eb = np.minimum((a + w)[:, :, None] + np.arange(back.shape[1]), T)
        v += vp[eb, back[:, None, :]].sum(axis=2)
        v = np.where(ok, v, -np.inf)
        flat = v.argmax(axis=1)
        vb = v[np.arange(len(x)), flat]
        shortlist: list[Sortie] = []
        for loc in np.unique(x):
            rows = np.flatnonzero(x == loc)
            c = int(rows[np.argmax(vb[rows])])      # first of equal values: cheapest pair
            if vb[c] <= _TOL:
                continue
            kb, wb = int(k0[flat[c]]), int(w[c, flat[c]])
            path = (*(int(y) for y in go[c] if y >= 0), *([int(loc)] * wb),
                    *(int(y) for y in back[c] if y >= 0))
            shortlist.append(Sortie(depot, kb, depot, kb + len(path) + 1, path, self.equipment))
        # the linear value picks each location's tour; the smooth objective picks among them,
        # since it sees that work on zones already served is worth less and less
        if not shortlist:
            return None
        gain = self._estimates(self._after_many(shortlist, self.gradient())) - self.estimate()
        b = int(np.argmax(gain))
        return (float(gain[b]), shortlist[b]) if gain[b] > _TOL else None

    def fill(self, schedules: list[list[Sortie]], n_uavs: int) -> list[list[Sortie]]:
        """Service tours in every free slot of ``n_uavs`` UAVs, in index order (the UAVs of
        ``schedules``, each a list of sorties in time order, first); returns new lists."""
        T = self.inst.n_epochs
        out = [list(u) for u in schedules] + [[] for _ in range(n_uavs - len(schedules))]
        for d, sorties in enumerate(out):
            slots: list[tuple[int | None, int, int]]
            if sorties:
                slots = [(sorties[0].start_depot, 0, sorties[0].start_epoch)]
                slots += [(a.end_depot, a.end_epoch, b.start_epoch)
                          for a, b in zip(sorties[:-1], sorties[1:])]
                slots.append((sorties[-1].end_depot, sorties[-1].end_epoch, T - 1))
            else:
                slots = [(None, 0, T - 1)]
            new: list[Sortie] = []
            while slots:
                depot, f, g = slots.pop(0)
                if g - f < 2:
                    continue
                val = self.value()
                depots = [depot] if depot is not None else [int(b) for b in self.inst.depots]
                found = [t for b in depots if (t := self.service_tour(b, f, g, val))]
                if not found:
                    continue
                _, s = max(found, key=lambda vt: vt[0])
                new.append(s)
                self.serve(s)
                slots[:0] = [(s.start_depot, f, s.start_epoch), (s.end_depot, s.end_epoch, g)]
            out[d] = sorted(sorties + new, key=lambda s: s.start_epoch)
        return out
