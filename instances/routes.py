"""Constructive UAV routes: the time-stepped builder behind the greedy plan and the generator.

Every UAV flies sorties with radio and camera on board (the ``full`` equipment, which leaves room
for exactly one pack in the reference scenario). A sortie takes off from a depot, flies to the
target of the most urgent pending delivery (earliest deadline first), waits there for the window
to open if it must, then roams for service: each epoch it moves to (or stays at) the neighbouring
location that covers the zones that have waited longest for service, weighted by their demand,
as long as it can still get back to a depot in time and within its battery. The scenario
generator draws each delivery's window around the epoch at which these routes reach its target,
which makes the generated instances feasible by construction for their default fleet.

Only routes (epochs and locations) are decided here; mission fractions and transfers are the
greedy plan's job (``formulations.greedy``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from .instance import Instance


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
class _Uav:
    loc: int
    ready: int  # first epoch at which the UAV may start its next sortie (grounded there)
    airborne: bool = False
    depot_from: int = 0
    depart: int = 0
    path: list[int] = field(default_factory=list)
    load: float = 0.0
    energy: float = 0.0
    delivery: int | None = None
    deliver_epoch: int | None = None
    plan: list[int] = field(default_factory=list)  # locations to visit next, one per epoch
    returning: bool = False
    goal: int = -1  # the location the UAV is roaming towards


class _Graph:
    """Airborne moves between non-depot locations, plus take-off and landing arcs."""

    def __init__(self, inst: Instance) -> None:
        self.inst = inst
        L = inst.n_locations
        self.air = ~inst.is_depot
        # A UAV flies through non-depot locations only: a depot on the way is a landing.
        allowed = inst.can_move.copy()
        dep = inst.is_depot
        allowed[np.ix_(dep, dep)] = False
        np.fill_diagonal(allowed, False)
        self.allowed = allowed
        self.neighbours = [np.flatnonzero(inst.can_move[i] & self.air) for i in range(L)]
        self._energy: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    def energy_paths(self, load: float) -> tuple[np.ndarray, np.ndarray]:
        """Least-energy distances and predecessors between all locations at ``load`` kg."""
        key = round(load, 9)
        if key not in self._energy:
            inst = self.inst
            w = inst.e0 + inst.e1 * load
            # Interior nodes must be airborne; depots may only end a path, so arcs out of a
            # depot exist only as the first leg (handled by the callers via take-off arcs).
            arcs = self.allowed & self.air[:, None]
            weights = np.where(arcs, np.maximum(w, 1e-12), 0.0)
            dist, pred = shortest_path(
                csr_matrix(weights), method="D", directed=True, return_predecessors=True
            )
            self._energy[key] = (dist, pred)
        return self._energy[key]

    def path_to(self, src: int, dst: int, load: float) -> list[int]:
        """Locations after ``src`` up to ``dst`` along the least-energy airborne path."""
        _, pred = self.energy_paths(load)
        out = [dst]
        while out[-1] != src:
            p = int(pred[src, out[-1]])
            if p < 0:
                return []
            out.append(p)
        return out[::-1][1:]

    def route(self, src: int, dst: int, load: float) -> tuple[int, float, int] | None:
        """Moves, energy and first step from ``src`` (airborne, or a depot taking off) to the
        airborne location ``dst`` (staying is one hovering move); None if unreachable."""
        if src == dst:
            # Staying airborne where it is for one more epoch: a hover.
            return 1, _leg(self.inst, src, src, load), src
        dist, _ = self.energy_paths(load)
        inst = self.inst
        if not inst.is_depot[src]:
            if not np.isfinite(dist[src, dst]):
                return None
            path = self.path_to(src, dst, load)
            return len(path), float(dist[src, dst]), path[0]
        best: tuple[int, float, int] | None = None
        for v in self.neighbours[src]:
            v = int(v)
            e = _leg(inst, src, v, load) + (0.0 if v == dst else float(dist[v, dst]))
            if not np.isfinite(e):
                continue
            h = 1 + (0 if v == dst else len(self.path_to(v, dst, load)))
            if best is None or (h, e) < (best[0], best[1]):
                best = (h, e, v)
        return best

    def back(self, loc: int, load: float) -> tuple[float, int, list[int]]:
        """Least energy from airborne ``loc`` to any depot, the depot, and the path to it."""
        dist, _ = self.energy_paths(load)
        deps = self.inst.depots
        j = int(np.argmin(dist[loc, deps]))
        b = int(deps[j])
        return float(dist[loc, b]), b, self.path_to(loc, b, load)


def _leg(inst: Instance, a: int, b: int, load: float) -> float:
    return float(inst.e0[a, b] + inst.e1[a, b] * load)


def build_routes(
    inst: Instance,
    n_uavs: int,
    *,
    max_airborne: int = 8,
    open_windows: bool = False,
    stagger: int = 3,
) -> list[Route]:
    """Build constructive sorties for ``n_uavs`` UAVs with radio and camera on board.

    Parameters
    ----------
    inst
        The instance; its deliveries are served earliest deadline first.
    n_uavs
        Fleet size.
    max_airborne
        Longest sortie in airborne epochs (so that UAVs take turns and sorties stay short).
    open_windows
        Ignore the windows' bounds (used by the generator, which draws windows afterwards
        around the epochs at which the routes reach the targets).
    stagger
        UAV ``d``'s first sortie is shorter by ``(d % stagger) * max_airborne // (2 * stagger)``
        epochs, so that the fleet does not land all at once.

    Returns
    -------
    list of Route
        Sorties in order of take-off; a delivery that could not be placed is absent.
    """
    T = inst.n_epochs
    g = _Graph(inst)
    equip = inst.radio_weight + inst.camera_weight
    pending = sorted(
        range(inst.n_deliveries),
        key=lambda p: (int(inst.delivery_end[p]), int(inst.delivery_start[p]), p),
    )
    # Depot of every UAV: spread the fleet over the depots, round robin.
    uavs = [_Uav(loc=int(inst.depots[d % len(inst.depots)]), ready=0) for d in range(n_uavs)]
    first_cut = [(d % max(stagger, 1)) * max_airborne // (2 * max(stagger, 1))
                 for d in range(n_uavs)]
    # Urgency of (mission, zone): epochs since it was last served.
    last = np.full((2, inst.n_zones), -1.0)
    routes: list[Route] = []

    def start_sortie(u: _Uav, k: int) -> None:
        """Try to take off from u.loc at epoch k (first airborne epoch k + 1)."""
        b = u.loc
        for p in list(pending):
            f = int(inst.delivery_target[p])
            load = equip + float(inst.delivery_weight[p])
            if load > inst.capacity + 1e-9:
                continue
            # Path from the depot: take off to a neighbour, then the least-energy path.
            best: tuple[float, list[int]] | None = None
            for v in g.neighbours[b]:
                rest = [] if v == f else g.path_to(v, f, load)
                if v != f and not rest:
                    continue
                path = [v, *rest]
                e = _leg(inst, b, v, load) + sum(
                    _leg(inst, a, c, load) for a, c in zip(path[:-1], path[1:])
                )
                if best is None or (len(path), e) < (len(best[1]), best[0]):
                    best = (e, path)
            if best is None:
                continue
            e_out, path = best
            arrive = k + len(path)
            lo, hi = int(inst.delivery_start[p]), int(inst.delivery_end[p])
            if open_windows:
                lo, hi = 1, T - 2
            wait = max(0, lo - arrive)
            if arrive + wait > hi:
                continue
            e_wait = wait * _leg(inst, f, f, load)
            e_back, _, back_path = g.back(f, load)
            land = arrive + wait + len(back_path)
            if land > T - 1 or e_out + e_wait + e_back > inst.battery + 1e-9:
                continue
            pending.remove(p)
            u.delivery, u.deliver_epoch = p, arrive + wait
            u.load = load
            u.plan = path + [f] * wait
            break
        else:
            u.delivery, u.deliver_epoch = None, None
            u.load = equip
            u.plan = []
        u.airborne, u.returning = True, False
        u.depot_from, u.depart = b, k
        u.path, u.energy = [], 0.0

    def service_score(loc: int, k: int, claimed: np.ndarray) -> float:
        if k >= T:
            return 0.0
        # A zone last served at epoch `last` fails the window ending at last + H + 1 unless it
        # is served again by then: the less slack, the more urgent.
        slack = (last + inst.horizon + 1 - k).clip(min=0.0)
        urgency = 1.0 / (1.0 + slack) ** 2
        need = inst.demand[k]  # (2, Z)
        s = inst.quality[loc] * (need > 0) * urgency * ~claimed
        return float(s.sum())

    for k in range(T):
        # Who is where at epoch k: decide moves from k - 1 to k for airborne UAVs, and
        # take-offs at k (first airborne epoch k + 1) for grounded ones.
        claimed = np.zeros((2, inst.n_zones), dtype=bool)
        for d, u in enumerate(uavs):
            if not u.airborne:
                continue
            here = u.path[-1] if u.path else u.depot_from
            if u.plan:
                nxt = u.plan.pop(0)
            else:
                # Zones another UAV is heading for count as taken, so UAVs spread out.
                others = [w.goal for w in uavs if w is not u and w.airborne and w.goal >= 0]
                taken = claimed | (inst.quality[others] > 0).any(axis=0) if others else claimed
                cap = max_airborne - (first_cut[d] if u.depart == 0 else 0)
                nxt = _choose_next(inst, g, u, here, k, cap, taken, service_score)
            u.energy += _leg(inst, here, nxt, u.load)
            if inst.is_depot[nxt]:
                routes.append(Route(d, u.depot_from, u.depart, nxt, k, tuple(u.path),
                                    u.delivery, u.deliver_epoch))
                u.airborne, u.loc, u.ready, u.goal = False, nxt, k, -1
                continue
            u.path.append(nxt)
            served = (inst.quality[nxt] > 0) & (inst.demand[k] > 0)
            last[served] = k
            claimed |= served
        for u in uavs:
            if not u.airborne and k >= u.ready and k + 2 <= T - 1:
                start_sortie(u, k)
    routes.sort(key=lambda r: (r.depart, r.uav))
    return routes


def _choose_next(
    inst: Instance,
    g: _Graph,
    u: _Uav,
    here: int,
    k: int,
    max_airborne: int,
    claimed: np.ndarray,
    score: object,
) -> int:
    """The next location of an airborne UAV roaming for service (or on its way back)."""
    T = inst.n_epochs
    airborne_so_far = len(u.path)
    if not u.returning:
        # Head for the location with the best service score per epoch of travel, among those
        # from which the UAV can still get home in time and within its battery.
        best, best_s, best_step = -1, -1.0, -1
        for v in np.flatnonzero(g.air):
            v = int(v)
            go = g.route(here, v, u.load)
            if go is None:
                continue
            h, e_go, step = go
            if h > max_airborne:
                continue
            e_back, _, back_path = g.back(v, u.load)
            arrive = k + max(h - 1, 0)
            land = arrive + len(back_path)
            if land > T - 1 or u.energy + e_go + e_back > inst.battery + 1e-9:
                continue
            if airborne_so_far + max(h, 1) + len(back_path) - 1 > max_airborne:
                continue
            s = score(v, arrive, claimed) / (1.0 + max(h - 1, 0))  # type: ignore[operator]
            if s > best_s + 1e-12:
                best, best_s, best_step = v, s, step
        if best >= 0:
            u.goal = best
            return best_step
        u.goal = -1
        u.returning = True
    _, _, back_path = g.back(here, u.load)
    if not back_path:
        raise RuntimeError(f"no way back to a depot from location {here}")
    u.plan = back_path[1:]
    return back_path[0]
