"""Constructive UAV routes: the schedules behind the greedy plan and the scenario generator.

Every UAV flies sorties with radio and camera on board (the ``full`` equipment, which leaves room
for exactly one pack in the reference scenario). The fleet is planned one UAV at a time, each
UAV's whole-horizon schedule by one dynamic programme over the time-expanded graph
(epoch x location x energy used since the last depot), in which a depot epoch recharges the
battery, so that the programme itself chooses how many sorties to fly, when to land, at which
depot and how long to hover where. Its value of being at a location in an epoch is the service a
UAV there adds to what the UAVs planned so far leave open, weighted by the softmin gradient of
the max-min objective: a (mission, zone) whose worst window is lowest weighs most, so the next
UAV goes where the minimum is decided. Deliveries enter the programme as a large bonus on a
sortie that carries a pack and is at a pending target within its window (earliest deadline first
among the targets reached). After the first pass, each UAV is re-planned in turn against the
others (coordinate ascent), and the new schedule is kept only when the estimated objective (all
deliveries first, then θ plus a small share of φ) improves.

The scenario generator draws each delivery's window around the epoch at which these routes reach
its target, which makes the generated instances feasible by construction for their default fleet.

Only routes (epochs and locations) are decided here; mission fractions and transfers are the
greedy plan's job (``formulations.greedy``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .instance import Instance

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

#: Energy buckets per battery: each leg is charged its energy rounded *up* to a bucket, so a
#: schedule the programme accepts is always within the battery (at most one bucket lost per leg).
ENERGY_BUCKETS = 200
#: Softmin temperature of the weights (in satisfaction units): small enough that the lowest
#: windows dominate, large enough that the next-lowest still pull a little.
TEMPERATURE = 0.05
#: Weight of the served fraction φ in the route score, beside θ (larger than the objective's
#: tie-break, so that UAVs that cannot move θ still do useful work).
PHI_WEIGHT = 0.02
#: Value of one delivery in the programme: far above any service value, so that deliveries are
#: served whenever the schedule can reach them.
DELIVERY_BONUS = 1.0e4
_NEG = -1.0e18
_STAY = -1  # depot state: stayed grounded since the epoch before
_DELIVER = 10**6  # air state in mode 2: delivered here, in this epoch (from mode 1)


@dataclass(frozen=True)
class Route:
    """One sortie of the constructive plan.

    ``path`` holds the locations of the airborne epochs ``depart + 1 .. land - 1``;
    ``delivery`` is the delivery carried (or None) and ``deliver_epoch`` the epoch at which the
    route is at its target.
    """

    uav: int
    depot_from: int
    depart: int
    depot_to: int
    land: int
    path: tuple[int, ...]
    delivery: int | None = None
    deliver_epoch: int | None = None


@dataclass
class _Schedule:
    """One UAV's planned schedule: its routes, delivery events and estimated service."""

    routes: list[Route]
    events: list[tuple[int, int]]  # (epoch, location) where a loaded sortie delivers
    work: FloatArray  # estimated work per (epoch, mission, zone) this UAV adds


class _Builder:
    """Tables shared by every UAV's dynamic programme (arcs, bucketed energy, service entries)."""

    def __init__(self, inst: Instance, max_airborne: int | None, open_windows: bool) -> None:
        self.inst = inst
        T, L = inst.n_epochs, inst.n_locations
        self.T = T
        self.B = ENERGY_BUCKETS
        unit = inst.battery / self.B
        self.air = np.flatnonzero(~inst.is_depot)
        self.deps = np.asarray(inst.depots, dtype=np.int64)
        La = len(self.air)
        self.La = La
        pos = np.full(L, -1, dtype=np.int64)
        pos[self.air] = np.arange(La)
        self.equip = float(inst.radio_weight + inst.camera_weight)
        room = inst.capacity - self.equip
        w = np.asarray(inst.delivery_weight, dtype=float)
        # Deliveries that fit beside radio and camera; a loaded sortie is costed with the heaviest.
        self.fits = w <= room + 1e-9
        self.pack = float(w[self.fits].max()) if self.fits.any() else 0.0
        lo = np.asarray(inst.delivery_start, dtype=np.int64)
        hi = np.asarray(inst.delivery_end, dtype=np.int64)
        if open_windows:
            lo, hi = np.ones_like(lo), np.full_like(hi, T - 2)
        self.lo, self.hi = lo, hi
        # A minimum charge per leg caps the airborne epochs of a sortie at max_airborne.
        floor = 0 if max_airborne is None else math.ceil(self.B / (max_airborne + 1) - 1e-9)

        def buckets(load: float) -> IntArray:
            e = (inst.e0 + inst.e1 * load) / unit
            c = np.ceil(e - 1e-9).astype(np.int64)
            c = np.maximum(c, floor)
            return np.where(inst.can_move, c, self.B + 1)

        self.cost = [buckets(self.equip), buckets(self.equip + self.pack)]
        # In-arcs of every airborne location (hovering included), padded to the same width;
        # the padding points at a dummy row that is always unreachable. ``flat[mode][j]`` indexes
        # the flattened padded values of epoch k-1 (columns 0..B unreachable, then energy used
        # 0..B) for arriving at each location with each energy used through in-arc slot j.
        preds = [self.air[inst.can_move[self.air, a]] for a in self.air]
        G = max(len(p) for p in preds) if La else 1
        self.src = np.full((La, G), La, dtype=np.int64)
        self.arc_cost = np.full((2, La, G), self.B + 1, dtype=np.int64)
        for i, p in enumerate(preds):
            self.src[i, : len(p)] = pos[p]
            for mode in (0, 1):
                self.arc_cost[mode, i, : len(p)] = self.cost[mode][p, self.air[i]]
        e = np.arange(self.B + 1)
        width = 2 * self.B + 2
        self.flat = [
            np.stack([self.src[:, j: j + 1] * width
                      + np.clip(e[None, :] + self.B + 1 - self.arc_cost[mode, :, j: j + 1], 0,
                                width - 1) for j in range(G)])
            for mode in (0, 1)
        ]
        self.take = [(bi, int(pos[a])) for bi, b in enumerate(self.deps) for a in self.air
                     if inst.can_move[b, a]]
        self.land = [(bi, int(pos[a])) for bi, b in enumerate(self.deps) for a in self.air
                     if inst.can_move[a, b]]
        self.land_b = np.array([bi for bi, _ in self.land], dtype=np.int64)
        self.land_l = np.array([li for _, li in self.land], dtype=np.int64)
        self.land_e = [np.array([self.B - self.cost[mode][self.air[li], self.deps[bi]]
                                 for bi, li in self.land], dtype=np.int64) for mode in (0, 1)]
        # Service entries: (mission, zone) a UAV at each airborne location can serve, with its
        # quality and the radio and camera time per unit of μ. Data-generating missions need
        # the ground network there (this plan never relays).
        s = inst.data_per_work
        ents: list[list[tuple[int, int, float, float, float]]] = []
        for a in self.air:
            up = float(inst.ground_rate[a])
            row = []
            for m in (0, 1):
                for z in np.flatnonzero(inst.quality[a, m] > 0):
                    q = float(inst.quality[a, m, z])
                    if s[m] > 0 and up <= 0:
                        continue
                    off = s[m] * q / up if s[m] > 0 else 0.0
                    row.append((m, int(z), q, (1.0 if m == 0 else 0.0) + off,
                                0.0 if m == 0 else 1.0))
            ents.append(row)
        E = max([len(r) for r in ents] + [1])
        self.em = np.zeros((La, E), dtype=np.int64)
        self.ez = np.zeros((La, E), dtype=np.int64)
        self.eq = np.zeros((La, E))
        self.erc = np.zeros((La, E))
        self.ecc = np.zeros((La, E))
        for i, row in enumerate(ents):
            for j, (mi, zi, q, rc, cc) in enumerate(row):
                self.em[i, j], self.ez[i, j], self.eq[i, j] = mi, zi, q
                self.erc[i, j], self.ecc[i, j] = rc, cc
        self.servable = np.zeros((2, inst.n_zones), dtype=bool)
        self.servable[self.em[self.eq > 0], self.ez[self.eq > 0]] = True
        N = inst.window_demand
        self.N = N
        tot = inst.demand.sum(axis=0)
        self.total = np.where(tot > 0, tot, 1.0)

    # ----------------------------------------------------------------- service value
    def weights(self, y: FloatArray) -> FloatArray:
        """Value of one unit of work per (epoch, mission, zone): softmin gradient of θ + φ."""
        inst, T, H = self.inst, self.T, self.inst.horizon
        w = PHI_WEIGHT / self.total[None] * (inst.demand > 0)
        K = T - H
        if K <= 0:
            return np.broadcast_to(w, (T, 2, inst.n_zones)).copy()
        c = np.concatenate([np.zeros((1, 2, inst.n_zones)), np.cumsum(y, axis=0)])
        ks = np.arange(H, T)
        S = c[ks + 1] - c[ks - H]
        ok = (self.N > 0) & self.servable[None]
        sig = np.where(ok, S / np.where(ok, self.N, 1.0), np.inf)
        smin = float(sig.min()) if ok.any() else 0.0
        e = np.where(ok, np.exp(-(sig - smin) / TEMPERATURE) / np.where(ok, self.N, 1.0), 0.0)
        # Epoch h lies in the windows k = max(H, h) .. min(T-1, h+H): a cumulative sum over k.
        ce = np.concatenate([np.zeros((1, 2, inst.n_zones)), np.cumsum(e, axis=0)])
        h = np.arange(T)
        a = np.maximum(h, H) - H
        b = np.minimum(h + H, T - 1) - H + 1
        return w + (ce[np.maximum(b, a)] - ce[a])

    def serve(self, w: FloatArray, resid: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Estimated value and work of one UAV at every (epoch, airborne location).

        A fractional greedy: the entries at a location go by value per unit of radio and camera
        time, each up to the need still open, within one radio and one camera.
        """
        T = self.T
        wq = w[:, self.em, self.ez] * self.eq[None]  # value per unit of μ, (T, La, E)
        cap = np.where(self.eq > 0, resid[:, self.em, self.ez] / np.where(self.eq > 0, self.eq,
                                                                           1.0), 0.0)
        cap = np.maximum(cap, 0.0)
        order = np.argsort(-wq / (self.erc + self.ecc + 1e-12)[None], axis=2, kind="stable")
        radio = np.ones((T, self.La))
        camera = np.ones((T, self.La))
        mu = np.zeros_like(wq)
        rc = np.broadcast_to(self.erc, wq.shape)
        cc = np.broadcast_to(self.ecc, wq.shape)
        for j in range(wq.shape[2]):
            idx = order[:, :, j: j + 1]
            r = np.take_along_axis(rc, idx, 2)[:, :, 0]
            c = np.take_along_axis(cc, idx, 2)[:, :, 0]
            u = np.take_along_axis(cap, idx, 2)[:, :, 0]
            u = np.minimum(u, np.where(r > 0, radio / np.where(r > 0, r, 1.0), np.inf))
            u = np.minimum(u, np.where(c > 0, camera / np.where(c > 0, c, 1.0), np.inf))
            u = np.maximum(u, 0.0)
            radio -= u * r
            camera -= u * c
            np.put_along_axis(mu, idx, u[:, :, None], 2)
        work = mu * self.eq[None]
        return (wq * mu).sum(axis=2), work

    # ----------------------------------------------------------------- one UAV
    def plan_uav(self, uav: int, w: FloatArray, resid: FloatArray, pending: list[int],
                 narrow: dict[int, tuple[int, int]] | None = None) -> _Schedule:
        """The best whole-horizon schedule of one UAV against the weights ``w``.

        Air states are (mode, location, energy used since the depot), with "at most that
        energy" semantics, so values are non-decreasing in the energy index; modes are 0 (no
        pack), 1 (a pack not yet delivered) and 2 (delivered). Depot states recharge. Only the
        values are kept; the backtrack re-derives the argmax, which is cheaper than storing it.
        """
        T, B, La, nD = self.T, self.B, self.La, len(self.deps)
        gain, work = self.serve(w, resid)
        bonus = np.zeros((T, La))
        for p in pending:
            f = int(self.inst.delivery_target[p])
            if self.inst.is_depot[f] or not self.fits[p]:
                continue
            i = int(np.searchsorted(self.air, f))
            lo, hi = max(int(self.lo[p]), 1), min(int(self.hi[p]), T - 2)
            if narrow and p in narrow:
                lo, hi = max(lo, narrow[p][0]), min(hi, narrow[p][1])
            if lo <= hi:
                bonus[lo: hi + 1, i] = DELIVERY_BONUS
        modes = (0, 1, 2) if bonus.any() else (0,)
        Vs = np.full((T, 3, La, B + 1), _NEG)
        Ds = np.full((T, nD), _NEG)
        Ds[0] = 0.0
        pad = np.full((La + 1, 2 * B + 2), _NEG)
        for k in range(1, T):
            V = Vs[k - 1]
            D = Ds[k - 1].copy()
            # Landing at a depot in epoch k from an airborne state of epoch k-1.
            if k >= 2 and len(self.land):
                for mode in modes:
                    vals = V[mode, self.land_l, self.land_e[min(mode, 1)]]
                    np.maximum.at(D, self.land_b, vals)
            Ds[k] = D
            if k > T - 2:
                continue
            for mode in modes:
                cm = min(mode, 1)
                pad[:La, B + 1:] = V[mode]
                best = pad.ravel()[self.flat[cm]].max(axis=0)
                if mode < 2:
                    # Take-off from a depot grounded in epoch k-1.
                    for bi, li in self.take:
                        c = int(self.cost[cm][self.deps[bi], self.air[li]])
                        if c <= B:
                            np.maximum(best[li, c:], Ds[k - 1, bi], out=best[li, c:])
                Vs[k, mode] = np.where(best > _NEG / 2, best + gain[k][:, None], _NEG)
            if 2 in modes:
                has = bonus[k] > 0
                v = Vs[k, 1, has] + DELIVERY_BONUS
                Vs[k, 2, has] = np.maximum(Vs[k, 2, has], np.where(v > _NEG / 2, v, _NEG))
        return self._backtrack(uav, Vs, Ds, bonus, gain, work)

    def _backtrack(self, uav: int, Vs: FloatArray, Ds: FloatArray, bonus: FloatArray,
                   gain: FloatArray, work: FloatArray) -> _Schedule:
        """Recover the schedule behind the best final depot value (ties: lowest ids)."""
        T = self.T
        k = T - 1
        b = int(np.argmax(Ds[k]))
        routes: list[Route] = []
        events: list[tuple[int, int]] = []
        served = np.zeros((T, 2, self.inst.n_zones))
        path: list[int] = []
        land_k, land_b = -1, -1
        at_depot, li, mode, e = True, -1, 0, 0
        tol = 1e-9
        while k > 0:
            if at_depot:
                target = Ds[k, b]
                if Ds[k - 1, b] >= target - tol * max(1.0, abs(target)):
                    k -= 1
                    continue
                found = False
                for j, (bi, lj) in enumerate(self.land):
                    if bi != b:
                        continue
                    for md in (0, 1, 2):
                        ej = int(self.land_e[min(md, 1)][j])
                        if ej < 0:
                            continue
                        v = Vs[k - 1, md, lj, ej]
                        if v > _NEG / 2 and v >= target - tol * max(1.0, abs(target)):
                            li, mode, e, found = lj, md, ej, True
                            break
                    if found:
                        break
                assert found, "backtrack lost the landing"
                land_k, land_b, path = k, b, []
                at_depot = False
                k -= 1
                continue
            target = Vs[k, mode, li, e]
            slack = tol * max(1.0, abs(target))
            if mode == 2 and bonus[k, li] > 0 and \
                    Vs[k, 1, li, e] + DELIVERY_BONUS >= target - slack:
                events.append((k, int(self.air[li])))
                mode = 1
                continue
            path.append(int(self.air[li]))
            np.add.at(served, (k, self.em[li], self.ez[li]), work[k, li])
            want = target - gain[k, li]
            slack = tol * max(1.0, abs(target))
            cm = min(mode, 1)
            nxt: tuple[int, int] | None = None
            for j in range(self.src.shape[1]):
                src = int(self.src[li, j])
                c = int(self.arc_cost[cm, li, j])
                if src >= self.La or c > e:
                    continue
                if Vs[k - 1, mode, src, e - c] >= want - slack:
                    nxt = (src, e - c)
                    break
            if nxt is not None:
                li, e = nxt
                k -= 1
                continue
            for bi, lj in self.take:
                c = int(self.cost[cm][self.deps[bi], self.air[lj]])
                if lj == li and mode < 2 and c <= e and Ds[k - 1, bi] >= want - slack:
                    routes.append(Route(uav, int(self.deps[bi]), k - 1, int(self.deps[land_b]),
                                        land_k, tuple(path[::-1])))
                    b, at_depot = bi, True
                    break
            else:
                raise AssertionError("backtrack lost the take-off")
            k -= 1
        routes.reverse()
        return _Schedule(routes, sorted(events), served)

    # ----------------------------------------------------------------- estimates
    def score(self, y: FloatArray) -> float:
        """Route score of the served work ``y``: θ plus a softmin of all window satisfactions
        (which rewards lifting *some* of the lowest windows even when θ cannot move yet) plus
        PHI_WEIGHT · mean φ."""
        inst, T, H = self.inst, self.T, self.inst.horizon
        c = np.concatenate([np.zeros((1, 2, inst.n_zones)), np.cumsum(y, axis=0)])
        ks = np.arange(H, T)
        S = c[ks + 1] - c[ks - H] if len(ks) else np.zeros((0, 2, inst.n_zones))
        ok = self.N > 0
        sig = S[ok] / self.N[ok]
        theta, soft = 1.0, 1.0
        if len(sig):
            theta = float(sig.min())
            soft = theta - TEMPERATURE * math.log(float(np.exp(-(sig - theta) / TEMPERATURE)
                                                         .sum()))
        has = inst.demand.sum(axis=0).sum(axis=1) > 0
        phi = y.sum(axis=(0, 2))[has] / inst.demand.sum(axis=(0, 2))[has]
        return theta + soft + PHI_WEIGHT * (float(phi.mean()) if len(phi) else 0.0)


def _assign(b: _Builder, sched: _Schedule, pending: list[int]) -> list[Route]:
    """Give every delivering sortie the most urgent pending delivery it reaches (EDF)."""
    inst = b.inst
    out = []
    for r in sched.routes:
        ev = [(k, loc) for k, loc in sched.events if r.depart < k < r.land]
        pick: tuple[int, int] | None = None
        for k, loc in ev:
            cands = [p for p in pending if int(inst.delivery_target[p]) == loc and b.fits[p]
                     and b.lo[p] <= k <= b.hi[p]]
            if cands:
                p = min(cands, key=lambda p: (int(b.hi[p]), int(b.lo[p]), p))
                pick = (p, k)
                break
        if pick is None:
            out.append(r)
        else:
            pending.remove(pick[0])
            out.append(Route(r.uav, r.depot_from, r.depart, r.depot_to, r.land, r.path,
                             pick[0], pick[1]))
    return out


def _plan_one(b: _Builder, uav: int, y: FloatArray, pending: list[int]) -> _Schedule:
    """Plan one UAV against the served work ``y`` of the others; ``pending`` loses what it
    delivers.

    The programme cannot remember which deliveries it already collected, so it may visit one
    target twice in two sorties. Each delivery then gets its window narrowed to the sortie it
    was assigned to and the UAV is planned again (a few times at most), which leaves the
    duplicate's time to service.
    """
    w = b.weights(y)
    resid = b.inst.demand - y
    narrow: dict[int, tuple[int, int]] = {}
    for _ in range(3):
        left = list(pending)
        s = b.plan_uav(uav, w, resid, left, narrow)
        s.routes = _assign(b, s, left)
        got = [r for r in s.routes if r.delivery is not None]
        if len(got) == len(s.events):
            break
        for r in got:
            narrow[r.delivery] = (r.depart + 1, r.land - 1)  # type: ignore[index]
    pending[:] = left
    return s


def build_routes(
    inst: Instance,
    n_uavs: int,
    *,
    max_airborne: int | None = None,
    open_windows: bool = False,
    rounds: int = 1,
) -> list[Route]:
    """Build constructive sorties for ``n_uavs`` UAVs with radio and camera on board.

    Parameters
    ----------
    inst
        The instance.
    n_uavs
        Fleet size.
    max_airborne
        Longest sortie in airborne epochs (None: only the battery limits it). It is enforced by
        charging every leg at least ``1 / (max_airborne + 1)`` of the battery.
    open_windows
        Ignore the windows' bounds (used by the generator, which draws windows afterwards
        around the epochs at which the routes reach the targets).
    rounds
        Rounds of re-planning every UAV against the others after the first pass.

    Returns
    -------
    list of Route
        Sorties in order of take-off (ties by UAV); a delivery that could not be placed is
        absent.
    """
    b = _Builder(inst, max_airborne, open_windows)
    T, Z = inst.n_epochs, inst.n_zones
    pending = sorted(range(inst.n_deliveries),
                     key=lambda p: (int(b.hi[p]), int(b.lo[p]), p))
    scheds: list[_Schedule] = []
    y = np.zeros((T, 2, Z))
    for d in range(n_uavs):
        s = _plan_one(b, d, y, pending)
        scheds.append(s)
        y = y + s.work
    for _ in range(rounds):
        changed = False
        for d in range(n_uavs):
            old = scheds[d]
            mine = [r.delivery for r in old.routes if r.delivery is not None]
            rest = y - old.work
            trial = sorted(pending + mine, key=lambda p: (int(b.hi[p]), int(b.lo[p]), p))
            s = _plan_one(b, d, rest, trial)
            # Keep the new schedule only if it serves as many deliveries and scores better.
            if len(trial) <= len(pending) and b.score(rest + s.work) > b.score(y) + 1e-9:
                scheds[d] = s
                pending = trial
                y = rest + s.work
                changed = True
        if not changed:
            break
    routes = [r for s in scheds for r in s.routes]
    routes.sort(key=lambda r: (r.depart, r.uav))
    return routes
