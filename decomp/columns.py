"""Columns of the master: sorties with what they can serve (DECOMPOSITION.md, "Sorties")."""

from __future__ import annotations

from dataclasses import dataclass

from formulations.plan import Sortie
from instances import Instance

from .duals import Duals


def omega_entries(inst: Instance, col: Column) -> list[tuple[int, float]]:
    """``(k, c_s(k) − g_s(k))`` per airborne epoch: the sortie's spare capacity to Ω (its ground
    rate times the radio time coverage leaves) minus the data it makes (Σ s(m)·a_s(k, m, z))."""
    s = col.sortie
    spw = inst.data_per_work
    gen: dict[int, float] = {}
    cov: dict[int, float] = {}
    for k, m, z, a in col.capacity:
        gen[k] = gen.get(k, 0.0) + float(spw[m]) * a
        if m == 0:
            q = float(inst.quality[s.location(k), 0, z])
            cov[k] = cov.get(k, 0.0) + (a / q if q > 0 else 0.0)
    radio = "radio" in s.equipment
    out = []
    for k in s.airborne_epochs:
        cap = float(inst.ground_rate[s.location(k)]) * max(0.0, 1.0 - cov.get(k, 0.0)) \
            if radio else 0.0
        r = cap - gen.get(k, 0.0)
        if r != 0.0:
            out.append((k, r))
    return out


@dataclass(frozen=True)
class Column:
    """One sortie as a master column.

    Attributes
    ----------
    sortie
        Depots, epochs, path, equipment and delivery items (the plan's :class:`Sortie`).
    covers
        δ_s: the deliveries the sortie serves (at the target, carrying the pack, in the window).
    capacity
        a_s(k, m, z) = q(l(k), m, z)·μ_s(k, m, z) as sparse ``(k, m, z, a)`` entries: the work the
        sortie offers the service rows.
    energy
        Σ legs e0 + e1·load (Wh), the leg into the end depot included.
    uav_class
        Index of the equipment class whose fleet flies it (0 unless the policy is ``fixed``).
    """

    sortie: Sortie
    covers: tuple[int, ...]
    capacity: tuple[tuple[int, int, int, float], ...]
    energy: float
    uav_class: int = 0

    def key(self) -> tuple[object, ...]:
        """Identity for deduplication: the route, payload and class (capacity aside)."""
        s = self.sortie
        return (self.uav_class, s.start_depot, s.start_epoch, s.end_depot, s.end_epoch, s.path,
                s.equipment, s.items, self.covers, self.capacity)

    def reduced_cost(self, inst: Instance, duals: Duals) -> float:
        """c̄_s = Σ γ·a_s + Σ_p α_p·δ_s(p) + Σ ω·(c_s − g_s) + Σ_k v(k, l_s(k)) + ψ(b0, k0)
        − ψ(b1, k1) + σ(b0, k0) + η(b1, k1) (improving when > 0; v, σ and η are the branching
        rows' rewards of visits, departures and landings)."""
        s = self.sortie
        dep = {int(b): i for i, b in enumerate(inst.depots)}
        value = sum(duals.service[k, m, z] * a for k, m, z, a in self.capacity)
        value += sum(duals.delivery[p] for p in self.covers)
        if duals.omega is not None:
            value += sum(float(duals.omega[k]) * r for k, r in omega_entries(inst, self))
        if duals.visit is not None:
            vis = duals.visit[self.uav_class]
            value += sum(float(vis[k, s.location(k)]) for k in s.airborne_epochs)
        flow = duals.flow[self.uav_class]
        b0, b1 = dep[s.start_depot], dep[s.end_depot]
        if duals.start is not None:
            value += float(duals.start[self.uav_class, b0, s.start_epoch])
        if duals.end is not None:
            value += float(duals.end[self.uav_class, b1, s.end_epoch])
        return float(value + flow[b0, s.start_epoch] - flow[b1, s.end_epoch])
