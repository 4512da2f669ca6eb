"""The dual vector of the master LP, as pricing reads it (DECOMPOSITION.md, "Master LP")."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from instances import Instance

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Duals:
    """Duals of the master's rows, with the signs of a maximisation.

    Attributes
    ----------
    service
        γ(k, m, z) >= 0 of the service rows ``y − Σ_s a_s x_s <= 0``, shape ``(T, 2, Z)``.
    window
        π(k, m, z) >= 0 of the window rows ``N·θ − Σ_{h∈W(k)} y <= 0``, shape
        ``(len(K_eval), 2, Z)`` (row ``i`` is epoch ``H + i``).
    delivery
        α_p >= 0 of the covering rows ``Σ_s δ_s(p) x_s >= 1``, shape ``(P,)``.
    flow
        ψ(c, b, k), free, of the fleet-flow rows of class ``c`` at depot ``b`` (the position of
        the depot in ``Instance.depots``) in epoch ``k``, shape ``(n_classes, n_depots, T)``.
    fleet
        κ_c >= 0 of the fleet-size rows, shape ``(n_classes,)``.
    omega
        ω(k) >= 0 of the Ω-capacity rows ``Σ_s (g_s(k) − c_s(k)) x_s <= 0`` (all data made in
        epoch k must reach Ω in k), shape ``(T,)``; None means all 0 (a master without them).
    visit
        The reward per airborne visit of ``(k, l)`` by a sortie of class ``c``, shape
        ``(n_classes, T, L)``: minus the duals of the branching rows on the number of UAVs at a
        node (:meth:`decomp.master.MasterLP.branch_row`); None means all 0 (no branching).
    start, end
        The reward of a sortie of class ``c`` departing from (landing at) depot ``b`` in epoch
        ``k``, shape ``(n_classes, n_depots, T)``: minus the duals of the branching rows on the
        departures (landings) there; None means all 0.
    turn
        The reward of a sortie of class ``c`` that is at ``l1`` in epoch ``k − 1``, airborne at
        ``l2`` in ``k`` and at ``l3`` in ``k + 1`` (``l1``/``l3`` may be its depots), keyed
        ``(c, k, l1, l2, l3)``: minus the duals of the branching rows on those turns
        (:meth:`decomp.master.MasterLP.branch_row`); None or a missing key means 0. Sparse,
        since only the turns branched on have rows.
    offload
        λ(k, l) >= 0 of the offload rows ``Σ_s (g_s(k) − t̃(l)·(1 − cov_s(k))) x_s <= 0`` at
        the locations ``l`` without a ground link (data made there leaves for another
        location within the radio time of the UAVs there), shape ``(T, L)``; None means all 0.
    """

    service: FloatArray
    window: FloatArray
    delivery: FloatArray
    flow: FloatArray
    fleet: FloatArray
    omega: FloatArray | None = None
    visit: FloatArray | None = None
    start: FloatArray | None = None
    end: FloatArray | None = None
    turn: dict[tuple[int, int, int, int, int], float] | None = None
    offload: FloatArray | None = None

    @classmethod
    def zeros(cls, inst: Instance, n_classes: int = 1) -> Duals:
        """All duals 0 (pricing then only looks for served work)."""
        T, Z, P = inst.n_epochs, inst.n_zones, inst.n_deliveries
        return cls(np.zeros((T, 2, Z)), np.zeros((len(inst.eval_epochs), 2, Z)), np.zeros(P),
                   np.zeros((n_classes, len(inst.depots), T)), np.zeros(n_classes), np.zeros(T))

    def omega_at(self, k: int) -> float:
        """ω(k), 0 without Ω-capacity rows."""
        return 0.0 if self.omega is None else float(self.omega[k])

    def node_omega(self, k: int, loc: int, inst: Instance) -> tuple[float, float]:
        """``(ω', t')`` for the node LP at ``(k, l)``: the Ω-capacity dual and ``t(l, Ω)``, or,
        with an offload dual λ there (only locations without a ground link have offload rows;
        λ elsewhere is ignored, as by the master and :meth:`Column.reduced_cost`),
        ``ω' = ω + λ`` and ``t' = λ·t̃(l)/ω'``, which give the
        node LP the offload row's terms (a unit of data pays ω + λ, the radio λ·t̃(l) less
        λ·t̃(l) per unit of coverage time; ``t(l, Ω) = 0`` there)."""
        omega = self.omega_at(k)
        lam = 0.0 if self.offload is None or inst.ground_rate[loc] > 0 or inst.is_depot[loc] \
            else float(self.offload[k, loc])
        if lam == 0.0:
            return omega, float(inst.ground_rate[loc])
        from .columns import rate_out

        total = omega + lam
        return total, lam * rate_out(inst, loc) / total

    def turns_of(self, uav_class: int) -> dict[tuple[int, int], dict[tuple[int, int], float]]:
        """The nonzero turn rewards of class ``uav_class`` by their middle node:
        ``(k, l2) -> {(l1, l3): reward}`` (empty without turn rows)."""
        out: dict[tuple[int, int], dict[tuple[int, int], float]] = {}
        for (c, k, l1, l2, l3), v in (self.turn or {}).items():
            if c == uav_class and v != 0.0:
                out.setdefault((k, l2), {})[l1, l3] = float(v)
        return out

    def smoothed(self, center: Duals, beta: float) -> Duals:
        """Wentges smoothing ``β·center + (1 − β)·self``."""
        def mix(a: FloatArray, b: FloatArray) -> FloatArray:
            return beta * b + (1.0 - beta) * a

        def mix_optional(a: FloatArray | None, b: FloatArray | None) -> FloatArray | None:
            if a is None and b is None:
                return None
            zero = np.zeros_like(a if a is not None else b)
            return mix(a if a is not None else zero, b if b is not None else zero)

        return Duals(mix(self.service, center.service), mix(self.window, center.window),
                     mix(self.delivery, center.delivery), mix(self.flow, center.flow),
                     mix(self.fleet, center.fleet), mix_optional(self.omega, center.omega),
                     mix_optional(self.visit, center.visit),
                     mix_optional(self.start, center.start), mix_optional(self.end, center.end),
                     _mix_sparse(self.turn, center.turn, beta),
                     mix_optional(self.offload, center.offload))


def _mix_sparse(a: dict[tuple[int, int, int, int, int], float] | None,
                b: dict[tuple[int, int, int, int, int], float] | None,
                beta: float) -> dict[tuple[int, int, int, int, int], float] | None:
    """``β·b + (1 − β)·a`` of two sparse duals (a missing key is 0)."""
    if a is None and b is None:
        return None
    a, b = a or {}, b or {}
    return {key: beta * b.get(key, 0.0) + (1.0 - beta) * a.get(key, 0.0)
            for key in dict.fromkeys([*a, *b])}
