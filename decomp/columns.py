"""Columns of the master: sorties with what they can serve (DECOMPOSITION.md, "Sorties")."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

from formulations.plan import Sortie
from instances import Instance

from .duals import Duals

T = TypeVar("T")


def _memo(col: Column, name: str, inst: Instance,
          compute: Callable[[Instance, Column], T]) -> T:
    """``compute(inst, col)``, kept on ``col`` for ``inst``: a column's Ω and offload entries
    are read at its reduced cost, when it enters the pool and when it enters the LP, so they
    were computed three or four times over for each of the ~190 columns of a re-pricing
    iteration on sf-large with 15 UAVs."""
    got = col.__dict__.get(name)
    if got is not None and got[0] is inst:
        return got[1]
    value = compute(inst, col)
    col.__dict__[name] = (inst, value)     # a frozen dataclass: its fields stay untouched
    return value


def _made_and_covering(inst: Instance, col: Column) -> tuple[list[float], list[float]]:
    """Per airborne epoch of the sortie: the data it makes (Σ s(m)·a_s(k, m, z)) and the radio
    time its coverage takes (Σ_z μ_s(k, cov, z))."""
    s = col.sortie
    path, k0 = s.path, s.start_epoch + 1
    spw = inst.data_per_work.tolist()
    gen = [0.0] * len(path)
    cov = [0.0] * len(path)
    quality = inst.quality
    for k, m, z, a in col.capacity:
        i = k - k0
        gen[i] += spw[m] * a
        if m == 0:
            q = float(quality[path[i], 0, z])
            cov[i] += a / q if q > 0 else 0.0
    return gen, cov


def omega_entries(inst: Instance, col: Column) -> tuple[tuple[int, float], ...]:
    """``(k, c_s(k) − g_s(k))`` per airborne epoch: the sortie's spare capacity to Ω (its ground
    rate times the radio time coverage leaves) minus the data it makes (Σ s(m)·a_s(k, m, z))."""
    return _memo(col, "_omega", inst, _omega_entries)


def _omega_entries(inst: Instance, col: Column) -> tuple[tuple[int, float], ...]:
    s = col.sortie
    path, k0 = s.path, s.start_epoch + 1
    gen, cov = _made_and_covering(inst, col)
    ground = inst.ground_rate.tolist() if "radio" in s.equipment else None
    out = []
    for i in range(len(path)):
        cap = ground[path[i]] * max(0.0, 1.0 - cov[i]) if ground is not None else 0.0
        r = cap - gen[i]
        if r != 0.0:
            out.append((k0 + i, r))
    return tuple(out)


def rate_out(inst: Instance, loc: int) -> float:
    """``t̃(l) = max_{l' ≠ l, l' ∉ L̄} t(l, l')``: the fastest link from ``l`` to another
    location that is not a depot (a UAV at a depot is grounded and relays nothing, MODEL 3.3,
    so by 3.11 it receives nothing either)."""
    depot = inst.is_depot
    rates = [float(inst.link_rate[loc, m]) for m in range(inst.n_locations)
             if m != loc and not depot[m]]
    return max(rates, default=0.0)


def offload_entries(inst: Instance, col: Column) -> tuple[tuple[int, int, float], ...]:
    """``(k, l, g_s(k) − t̃(l)·(1 − Σ_z μ_s(k, cov, z))·[radio])`` per airborne epoch at a
    location ``l`` without a ground link: the sortie's entry in the master's offload row of
    ``(k, l)`` (:class:`decomp.master.MasterLP`), the data it makes there less the most it
    could send to another location with the radio time its coverage leaves."""
    return _memo(col, "_offload", inst, _offload_entries)


def _offload_entries(inst: Instance, col: Column) -> tuple[tuple[int, int, float], ...]:
    s = col.sortie
    path, k0 = s.path, s.start_epoch + 1
    ground = inst.ground_rate
    if not any(ground[loc] <= 0 for loc in path):
        return ()
    gen, cov = _made_and_covering(inst, col)
    radio = "radio" in s.equipment
    out = []
    for i, loc in enumerate(path):
        if ground[loc] > 0:
            continue
        r = gen[i] - (rate_out(inst, loc) * max(0.0, 1.0 - cov[i]) if radio else 0.0)
        if r != 0.0:
            out.append((k0 + i, loc, r))
    return tuple(out)


def turns(s: Sortie) -> list[tuple[int, int, int, int]]:
    """``(k, l1, l2, l3)`` per airborne epoch ``k`` of ``s``: where it is in ``k − 1``, ``k`` and
    ``k + 1`` (its start depot before the first airborne epoch, its end depot after the last).
    The objects of the branching rows on turns (:meth:`decomp.master.MasterLP.branch_row`)."""
    locs = [s.start_depot, *s.path, s.end_depot]
    k0 = s.start_epoch
    return [(k0 + i, locs[i - 1], locs[i], locs[i + 1]) for i in range(1, len(locs) - 1)]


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

    def __getstate__(self) -> dict[str, Any]:
        # the memos (:func:`_memo`) hold the instance: a pickle carries the fields alone
        return {k: v for k, v in self.__dict__.items() if not k.startswith("_")}

    def key(self) -> tuple[object, ...]:
        """Identity for deduplication: the route, payload and class (capacity aside)."""
        got = self.__dict__.get("_key")
        if got is None:
            got = self.__dict__["_key"] = self._key()
        return got

    def _key(self) -> tuple[object, ...]:
        s = self.sortie
        return (self.uav_class, s.start_depot, s.start_epoch, s.end_depot, s.end_epoch, s.path,
                s.equipment, s.items, self.covers, self.capacity)

    def reduced_cost(self, inst: Instance, duals: Duals) -> float:
        """c̄_s = Σ γ·a_s + Σ_p α_p·δ_s(p) + Σ ω·(c_s − g_s) + Σ_k v(k, l_s(k)) + ψ(b0, k0)
        − ψ(b1, k1) + σ(b0, k0) + η(b1, k1) + Σ_k t(k, l_s(k−1), l_s(k), l_s(k+1))
        − Σ λ(k, l)·(g_s(k) − t̃(l)·(1 − cov_s(k))) (the offload rows; improving
        when > 0; v, σ, η and t are the branching rows' rewards of visits, departures, landings
        and turns)."""
        s = self.sortie
        dep = {int(b): i for i, b in enumerate(inst.depots)}
        value = sum(duals.service[k, m, z] * a for k, m, z, a in self.capacity)
        value += sum(duals.delivery[p] for p in self.covers)
        if duals.omega is not None:
            value += sum(float(duals.omega[k]) * r for k, r in omega_entries(inst, self))
        if duals.offload is not None:
            value -= sum(float(duals.offload[k, loc]) * a
                         for k, loc, a in offload_entries(inst, self))
        if duals.visit is not None:
            vis = duals.visit[self.uav_class]
            value += sum(float(vis[k, s.location(k)]) for k in s.airborne_epochs)
        if duals.turn:
            c = self.uav_class
            value += sum(duals.turn.get((c, k, l1, l2, l3), 0.0) for k, l1, l2, l3 in turns(s))
        flow = duals.flow[self.uav_class]
        b0, b1 = dep[s.start_depot], dep[s.end_depot]
        if duals.start is not None:
            value += float(duals.start[self.uav_class, b0, s.start_epoch])
        if duals.end is not None:
            value += float(duals.end[self.uav_class, b1, s.end_epoch])
        return float(value + flow[b0, s.start_epoch] - flow[b1, s.end_epoch])
