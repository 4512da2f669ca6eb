"""Solomon insertion of the deliveries into tours (paper, "Heuristic Algorithm";
``docs/heuristic.md`` states the formulas as implemented).

The cost of a route under the weights ``α1, α2`` (α1 + α2 ≤ 1) is
``f(g) = (1 - α1 - α2)·ψ(g) - α1·c(g) - α2·ν(g)``. Inserting delivery ``p`` between consecutive
stops ``u, w`` of a tour, whose route between them is ``ĝ``, along routes ``g: u → f(p)`` and
``g': f(p) → w`` costs ``φ1 = f(g) + f(g') - f(ĝ)``; the best insertion of ``p`` minimises φ1
over positions and route pairs among those that keep the tour feasible (capacity, battery,
windows, horizon: :meth:`Tour.departures`). Its saving ``φ2 = φ_ded(p) - φ1`` compares it with
serving ``p`` in a dedicated tour from the tour's depot (``φ_ded`` = the best φ1 of inserting
``p`` into the empty tour). A tour is seeded with the unplaced delivery of earliest deadline,
at the nearest depot that can serve it alone; the delivery of largest saving is inserted while
some saving is ≥ 0, otherwise a new tour is started.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from instances import Instance

from .route_graph import Route, RouteGraph
from .tour import FULL_KIT, Tour

#: The paper's named settings: (α1, α2).
SETTINGS: dict[str, tuple[float, float]] = {
    "save-time": (0.0, 0.0),
    "privilege-coverage": (1.0, 0.0),
    "privilege-monitoring": (0.0, 1.0),
}
_TOL = 1e-9


class Unplaceable(Exception):
    """A delivery that no tour can serve; ``delivery`` and ``reason`` say which and why."""

    def __init__(self, delivery: int, reason: str) -> None:
        self.delivery = delivery
        self.reason = reason
        super().__init__(reason)


@dataclass(frozen=True)
class Weights:
    """The insertion weights α1 (coverage) and α2 (monitoring), ``α1, α2 ≥ 0``, ``α1 + α2 ≤ 1``."""

    alpha1: float
    alpha2: float

    def __post_init__(self) -> None:
        if self.alpha1 < 0 or self.alpha2 < 0 or self.alpha1 + self.alpha2 > 1 + _TOL:
            raise ValueError(f"α1 = {self.alpha1}, α2 = {self.alpha2}: need α1, α2 ≥ 0 and "
                             "α1 + α2 ≤ 1")

    def cost(self, r: Route) -> float:
        """``f(g)`` of the module doc."""
        a1, a2 = self.alpha1, self.alpha2
        return (1.0 - a1 - a2) * r.epochs - a1 * r.coverage - a2 * r.monitoring

    def costs(self, w: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """``f`` of routes given as :meth:`RouteGraph.weights` rows ``(ψ, e0, e1, c, ν)``."""
        a1, a2 = self.alpha1, self.alpha2
        return (1.0 - a1 - a2) * w[:, 0] - a1 * w[:, 3] - a2 * w[:, 4]


@dataclass(frozen=True)
class Insertion:
    """The best insertion of ``delivery``: its cost φ1 and the tour it makes."""

    delivery: int
    phi1: float
    tour: Tour


class Inserter:
    """Builds delivery tours by insertion (module doc).

    Parameters
    ----------
    inst, graph
        The instance and its route graph.
    weights
        α1 and α2.
    equipment
        Carried on every tour (radio and camera: the paper's heuristic, the ``full`` policy).
    """

    def __init__(self, inst: Instance, graph: RouteGraph, weights: Weights,
                 equipment: tuple[str, ...] = FULL_KIT) -> None:
        self.inst = inst
        self.graph = graph
        self.weights = weights
        self.equipment = equipment
        self._dedicated: dict[tuple[int, int], Insertion | None] = {}
        self._rerooted: dict[tuple[Tour, int], Tour | None] = {}

    # ------------------------------------------------------------------ insertions
    def empty(self, depot: int) -> Tour:
        """The tour that stays at ``depot`` (no stops)."""
        return Tour(depot, (), self.graph.routes(depot, depot), self.equipment)

    def costs(self, l1: int, l2: int) -> npt.NDArray[np.float64]:
        """``f(g)`` for every route of ``routes(l1, l2)``."""
        return self.weights.costs(self.graph.weights(l1, l2))

    def _pairs(self, a: int, x: int, b: int, load: float, base_cost: float, base_epochs: int,
               spare: float) -> tuple[npt.NDArray[np.float64], ...]:
        """Route pairs ``a → x → b`` within ``spare`` Wh (waits excluded): their φ1, added
        epochs, energy, and indices ``(i, j)``, as flat arrays."""
        wo, wb = self.graph.weights(a, x), self.graph.weights(x, b)
        if not len(wo) or not len(wb):
            return (np.zeros(0),) * 5
        eo = wo[:, 1] + wo[:, 2] * load
        eb = wb[:, 1] + wb[:, 2] * load
        energy = eo[:, None] + eb[None, :]
        phi = self.costs(a, x)[:, None] + self.costs(x, b)[None, :] - base_cost
        dpsi = wo[:, 0][:, None] + wb[:, 0][None, :] - base_epochs
        i, j = np.nonzero(energy <= spare + 1e-9)
        return phi[i, j], dpsi[i, j], energy[i, j], i.astype(float), j.astype(float)

    def best_insertion(self, tour: Tour, p: int) -> Insertion | None:
        """The feasible insertion of ``p`` into ``tour`` of least φ1 (ties: fewer epochs, less
        energy, earlier position), or None."""
        inst = self.inst
        target = int(inst.delivery_target[p])
        stops = [tour.depot, *(int(inst.delivery_target[d]) for d in tour.deliveries),
                 tour.depot]
        deliveries = (*tour.deliveries, p)
        load = float(sum(inst.equipment_weight[e] for e in self.equipment)
                     + sum(float(inst.delivery_weight[d]) for d in deliveries))
        if load > inst.capacity + 1e-9:
            return None
        rest = sum(r.energy(load) for r in tour.routes)
        parts = []
        for i in range(1, len(stops)):
            old = tour.routes[i - 1]
            outs = self.graph.routes(stops[i - 1], target)
            backs = self.graph.routes(target, stops[i])
            if not outs or not backs:
                continue
            # prune the position when even its fastest routes miss a deadline
            fast = Tour(tour.depot, (*tour.deliveries[:i - 1], p, *tour.deliveries[i - 1:]),
                        (*tour.routes[:i - 1], outs[0], backs[0], *tour.routes[i:]),
                        self.equipment)
            if fast.latest_departure(inst) < 0:
                continue
            phi, dpsi, en, gi, hj = self._pairs(stops[i - 1], target, stops[i], load,
                                                self.weights.cost(old), old.epochs,
                                                inst.battery - (rest - old.energy(load)))
            parts.append(np.column_stack([phi, dpsi, en, np.full(len(phi), i), gi, hj]))
        if not parts:
            return None
        c = np.vstack(parts)
        for row in c[np.lexsort(c[:, :4].T[::-1])]:
            i = int(row[3])
            g = self.graph.routes(stops[i - 1], target)[int(row[4])]
            h = self.graph.routes(target, stops[i])[int(row[5])]
            new = Tour(tour.depot, (*tour.deliveries[:i - 1], p, *tour.deliveries[i - 1:]),
                       (*tour.routes[:i - 1], g, h, *tour.routes[i:]), self.equipment)
            if new.feasible(inst):
                return Insertion(p, float(row[0]), new)
        return None

    def dedicated(self, p: int, depot: int) -> Insertion | None:
        """The best tour from ``depot`` serving ``p`` alone (cached)."""
        key = (p, depot)
        if key not in self._dedicated:
            self._dedicated[key] = self.best_insertion(self.empty(depot), p)
        return self._dedicated[key]

    def reroot(self, tour: Tour, depot: int) -> Tour | None:
        """``tour``'s stops in the same order from ``depot``: the routes to the first stop and
        back from the last are the feasible pair of least cost (ties: fewer epochs, less
        energy), or None (cached)."""
        if depot == tour.depot:
            return tour
        if not tour.deliveries:
            return self.empty(depot)
        key = (tour, depot)
        if key in self._rerooted:
            return self._rerooted[key]
        inst = self.inst
        first = int(inst.delivery_target[tour.deliveries[0]])
        last = int(inst.delivery_target[tour.deliveries[-1]])
        load = tour.load(inst)
        middle = tour.routes[1:-1]
        spare = inst.battery - sum(r.energy(load) for r in middle)
        # a pair a → first … last → a, scored like an insertion into the empty tour
        wo, wb = self.graph.weights(depot, first), self.graph.weights(last, depot)
        out: Tour | None = None
        if len(wo) and len(wb):
            eo = wo[:, 1] + wo[:, 2] * load
            eb = wb[:, 1] + wb[:, 2] * load
            en = eo[:, None] + eb[None, :]
            phi = self.costs(depot, first)[:, None] + self.costs(last, depot)[None, :]
            psi = wo[:, 0][:, None] + wb[:, 0][None, :]
            i, j = np.nonzero(en <= spare + 1e-9)
            order = np.lexsort((en[i, j], psi[i, j], phi[i, j]))
            outs, backs = self.graph.routes(depot, first), self.graph.routes(last, depot)
            for k in order:
                new = Tour(depot, tour.deliveries, (outs[i[k]], *middle, backs[j[k]]),
                           tour.equipment)
                if new.feasible(inst):
                    out = new
                    break
        self._rerooted[key] = out
        return out

    def fastest(self, tour: Tour, depot: int | None = None) -> Tour | None:
        """``tour``'s stops in the same order from ``depot`` (its own by default) along the
        fastest routes (fewest epochs, then least energy), or None when that is infeasible."""
        inst = self.inst
        b = tour.depot if depot is None else depot
        stops = [b, *(int(inst.delivery_target[p]) for p in tour.deliveries), b]
        routes = [self.graph.routes(x, y) for x, y in zip(stops[:-1], stops[1:])]
        if not all(routes):
            return None
        new = Tour(b, tour.deliveries, tuple(r[0] for r in routes), tour.equipment)
        return new if new.feasible(inst) else None

    def nearest_depot(self, p: int) -> int | None:
        """The depot of ``p``'s tour: the nearest (shortest round trip in km, then lowest id)
        among those from which a dedicated tour can serve ``p``."""
        target = int(self.inst.delivery_target[p])
        best: tuple[float, int] | None = None
        for b in (int(x) for x in self.inst.depots):
            if self.dedicated(p, b) is None:
                continue
            key = (self.graph.length(b, target) + self.graph.length(target, b), b)
            if best is None or key < best:
                best = key
        return None if best is None else best[1]

    # ------------------------------------------------------------------ construction
    def build(self, deliveries: list[int] | None = None) -> list[Tour]:
        """Tours serving every delivery (all of the instance's by default), in the order they
        were built.

        Raises
        ------
        Unplaceable
            A delivery no dedicated tour from any depot can serve (with the reason).
        """
        inst = self.inst
        todo = list(range(inst.n_deliveries)) if deliveries is None else list(deliveries)
        home: dict[int, int] = {}
        for p in todo:
            b = self.nearest_depot(p)
            if b is None:
                raise Unplaceable(p, self.why(p))
            home[p] = b
        tours: list[Tour] = []
        left = set(todo)
        while left:
            seed = min(left, key=lambda p: (int(inst.delivery_end[p]),
                                            int(inst.delivery_start[p]), p))
            first = self.dedicated(seed, home[seed])
            assert first is not None
            tour = first.tour
            left.discard(seed)
            while left:
                best: tuple[float, int, Insertion] | None = None
                for p in sorted(left):
                    ins = self.best_insertion(tour, p)
                    if ins is None:
                        continue
                    ded = self.dedicated(p, tour.depot) or self.dedicated(p, home[p])
                    assert ded is not None
                    phi2 = ded.phi1 - ins.phi1
                    if phi2 >= -_TOL and (best is None or phi2 > best[0] + _TOL):
                        best = (phi2, p, ins)
                if best is None:
                    break
                tour = best[2].tour
                left.discard(best[1])
            tours.append(tour)
        return tours

    def why(self, p: int) -> str:
        """Why no dedicated tour serves ``p``: capacity, reach, window or battery."""
        inst = self.inst
        name = inst.delivery_names[p]
        target = int(inst.delivery_target[p])
        where = inst.location_names[target]
        load = self.empty(int(inst.depots[0])).load(inst) + float(inst.delivery_weight[p])
        if load > inst.capacity + 1e-9:
            return (f"delivery {name}: {load:g} kg with the equipment {'+'.join(self.equipment)}"
                    f" exceeds the capacity {inst.capacity:g} kg")
        reach = [(b, self.graph.routes(b, target), self.graph.routes(target, b))
                 for b in (int(x) for x in inst.depots)]
        reach = [(b, out, back) for b, out, back in reach if out and back]
        if not reach:
            return f"delivery {name}: {where} cannot be reached from any depot"
        first = min(out[0].epochs for _, out, _ in reach)
        if first > int(inst.delivery_end[p]):
            return (f"delivery {name}: its window at {where} closes in epoch "
                    f"{int(inst.delivery_end[p])}, before the earliest arrival in epoch {first}")
        least = min(min(r.energy(load) for r in out) + min(r.energy(load) for r in back)
                    for _, out, back in reach)
        if least > inst.battery + 1e-9:
            return (f"delivery {name}: the round trip to {where} needs at least {least:.1f} Wh,"
                    f" more than the battery {inst.battery:g} Wh")
        return (f"delivery {name}: no round trip to {where} meets its window "
                f"{int(inst.delivery_start[p])}..{int(inst.delivery_end[p])} within the battery "
                "and the horizon")
