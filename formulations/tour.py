"""A tour of the insertion heuristic and its timing: depot, deliveries in visiting order, the
route taken between consecutive stops, and when it can depart (``docs/heuristic.md``).

Timing, for a departure epoch ``k0`` (grounded at the depot in ``k0``, airborne from ``k0 + 1``):
the UAV reaches stop ``i`` at ``A_i = S_{i-1} + ψ_i`` (``S_0 = k0``), hovers there until the
window opens, ``S_i = max(A_i, a_i)``, and needs ``S_i ≤ b_i``; it lands at
``S_m + ψ_{m+1} ≤ T - 1``. Energy is every move at the tour's load (equipment plus all its packs,
kept until the depot) plus one hover per waiting epoch. A later departure never arrives earlier
and never waits longer, so the departures that meet every window form ``0..hi`` and those within
the battery ``lo..``: the tour is feasible when ``lo ≤ hi``.
"""

from __future__ import annotations

from dataclasses import dataclass

from instances import Instance

from .plan import Sortie
from .route_graph import Route

FULL_KIT = ("radio", "camera")


@dataclass(frozen=True)
class Timing:
    """A tour flown from departure ``depart``: service epochs per stop, landing, energy."""

    depart: int
    serve: tuple[int, ...]
    land: int
    energy: float


@dataclass(frozen=True)
class Tour:
    """Depot, deliveries in visiting order and the ``len(deliveries) + 1`` routes between the
    depot, the stops and the depot; ``equipment`` is carried throughout."""

    depot: int
    deliveries: tuple[int, ...]
    routes: tuple[Route, ...]
    equipment: tuple[str, ...] = FULL_KIT

    def load(self, inst: Instance) -> float:
        """Payload weight (kg): equipment and every pack of the tour."""
        w = sum(inst.equipment_weight[e] for e in self.equipment)
        return float(w + sum(float(inst.delivery_weight[p]) for p in self.deliveries))

    @property
    def epochs(self) -> int:
        """Σ ψ, the epochs spent moving (waits excluded)."""
        return sum(r.epochs for r in self.routes)

    def timing(self, inst: Instance, depart: int) -> Timing:
        """The timing of a departure at ``depart`` (module doc); feasibility is not checked."""
        load = self.load(inst)
        energy = sum(r.energy(load) for r in self.routes)
        t = depart
        serve = []
        for p, r in zip(self.deliveries, self.routes):
            t += r.epochs
            start = int(inst.delivery_start[p])
            if t < start:
                at = int(inst.delivery_target[p])
                energy += (start - t) * inst.move_energy(at, at, load)
                t = start
            serve.append(t)
        land = t + self.routes[-1].epochs
        return Timing(depart, tuple(serve), land, float(energy))

    def latest_departure(self, inst: Instance) -> int:
        """``hi``: no departure after it meets every deadline and lands by ``T - 1`` (negative
        when none does); waits forced by later window starts are checked by :meth:`feasible`."""
        t = inst.n_epochs - 1 - self.routes[-1].epochs
        for p, r in zip(reversed(self.deliveries), reversed(self.routes[:-1])):
            t = min(t, int(inst.delivery_end[p])) - r.epochs
        return t

    def feasible(self, inst: Instance) -> bool:
        """Whether some departure meets capacity, windows, horizon and battery (the latest
        departure waits least, so it is the one to check)."""
        if self.load(inst) > inst.capacity + 1e-9:
            return False
        hi = self.latest_departure(inst)
        if hi < 0:
            return False
        tm = self.timing(inst, hi)  # a window's start can force a wait past a later deadline
        return (tm.energy <= inst.battery + 1e-9 and tm.land <= inst.n_epochs - 1
                and all(k <= int(inst.delivery_end[p]) for p, k in zip(self.deliveries, tm.serve)))

    def departures(self, inst: Instance) -> tuple[int, int] | None:
        """``(lo, hi)``: the feasible departures (windows, horizon, battery, capacity), or None."""
        if not self.feasible(inst):
            return None
        hi = self.latest_departure(inst)
        lo = hi
        while lo > 0 and self.timing(inst, lo - 1).energy <= inst.battery + 1e-9:
            lo -= 1
        return lo, hi

    def sortie(self, inst: Instance, depart: int) -> Sortie:
        """The tour flown from ``depart`` as a :class:`Sortie` (hovering while it waits)."""
        tm = self.timing(inst, depart)
        path: list[int] = []
        t = depart
        for i, r in enumerate(self.routes):
            path.extend(r.path[1:])
            t += r.epochs
            if i < len(self.deliveries):
                wait = tm.serve[i] - t
                path.extend([r.path[-1]] * wait)
                t = tm.serve[i]
        path = path[:-1]  # the last move lands at the depot
        return Sortie(self.depot, depart, self.depot, tm.land, tuple(path), self.equipment,
                      self.deliveries, tuple(zip(self.deliveries, tm.serve)))
