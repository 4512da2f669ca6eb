# ruff: noqa: E741  (``l`` is the location index of MODEL.md throughout)
"""The compact MILP of MODEL.md sections 3 and 4, solved by SCIP (pyscipopt).

One model for an instance, a fleet size ``N`` and an equipment policy. Every constraint is named
after its MODEL.md section 3 number (``c06_energy[d,k]``, ...) so that a model dump
(``uavdecomp model``, :func:`formulations.export.write_model`) reads against the page; rows that
are not in MODEL.md but are valid for it (tightenings, symmetry breaking) start with ``v`` (valid
inequality), ``sym`` or ``pol`` (equipment policy).

Variables (UAV ``d``, epoch ``k``; only where the node (k, l) is *useful*, see below)

* ``lam[d,k,l]`` binary: L(d,k) = l [MODEL 3.1];
* ``x[d,k,l1,l2]`` in [0,1]: the move (k-1, l1) -> (k, l2); integral once ``lam`` is (a
  transportation problem with one unit of supply and one of demand);
* ``om[d,k,p]`` binary: ω(d,k,p) for ``p`` in radio, camera and every delivery pack;
* ``ld[d,k,l1,l2]`` >= 0: the load on the move (k-1, l1) -> (k, l2), ``Σ ld = load(k-1)`` and
  ``ld <= C x`` (the product e1(L(k-1), L(k)) · load, linearised exactly);
* ``beta[d,k]`` in [0, E]: battery on arrival [MODEL 3.6];
* ``mu[d,k,l,m,z]`` in [0, 1]: μ(d,k,m,z) while at l, only for q(l,m,z) > 0 and n(k,m,z) > 0
  (the product μ · q(L(d,k)) is then linear); ``rho[d,k,l]``: relay fraction at l;
* ``tau[d,d2,k,l1,l2]`` >= 0: τ(d,d2,k) with d at l1 and d2 at l2 (only t(l1,l2) > 0);
  ``tauO[d,k,l]``: τ(d,Ω,k) from l (only t(l,Ω) > 0); all gated by the locations;
* ``srv[d,k,p]`` in [0,1]: UAV d serves delivery p in epoch k (<= ω, <= λ(f(p)));
* ``y[k,m,z]`` in [0, n(k,m,z)]: served work; ``theta``: θ.

Pruning (exact): a non-depot node (k, l) is kept only if it can be reached from a depot and a
depot can be reached from it in time, and the cheapest sortie through it (energy with the least
load the UAV's equipment rule allows) fits in E; an arc only if the cheapest sortie using it fits.
Depot epochs are grounded (MODEL 3.3): no μ, ρ or τ variable exists at a depot.

Interpretations (see the report of :func:`solve_compact`)

* Time sharing [MODEL 3.9] and equipment [3.8] are one row per item: ``Σ_{l,z} μ_cov + Σ_l ρ <=
  ω(radio)`` and ``Σ_{l,z} μ_mon <= ω(camera)`` (which implies μ <= ω and Σ <= 1, and is implied
  by them since ω is binary).
* The flow [3.11] and relay capacity [3.12] are written per location of the UAV (all terms at
  another location are 0), which is equivalent and tighter.
* Battery [3.6]: ``β(k) <= E - leg(k)`` always (β⁺ <= E) and ``β(k) <= β(k-1) - leg(k) +
  E·[L(k-1) depot]``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pyscipopt import SCIP_EVENTTYPE, Eventhdlr

from instances import MISSIONS, Instance

from .plan import OMEGA, RELAY, Plan, Service, Sortie, Transfer, UavClass, UavSchedule
from .scip import configure

EQUIP = ("radio", "camera")
RADIO, CAMERA = 0, 1
#: Values below this are written as 0 in the extracted plan.
ZERO = 1e-9
#: SCIP parameters used unless overridden: fewer cutting-plane rounds. Measured on sf-micro with
#: 2 UAVs: 134 s instead of 267 s to proven optimality (the root LP is degenerate and the cuts
#: barely move the max-min bound).
DEFAULT_PARAMS: dict[str, Any] = {"separating/maxrounds": 0, "separating/maxroundsroot": 5}


# --------------------------------------------------------------------------- equipment rules
@dataclass(frozen=True)
class EquipmentRule:
    """What one UAV may carry and do: the per-UAV hook of the equipment policies.

    Attributes
    ----------
    forced
        Equipment items (``"radio"``, ``"camera"``) the UAV must carry whenever airborne.
    forbidden
        Equipment items it never carries.
    missions
        The missions it may perform (``coverage``, ``monitoring``, ``relay``); without ``relay``
        it may still send its own data but receives none from other UAVs (MODEL 1).
    group
        UAVs with the same group are interchangeable (symmetry breaking works within a group).
    uav_class
        The class name written into the plan (policy ``fixed``), else None.
    """

    forced: tuple[str, ...] = ()
    forbidden: tuple[str, ...] = ()
    missions: tuple[str, ...] = ("coverage", "monitoring", RELAY)
    group: str = "all"
    uav_class: str | None = None


def equipment_rules(
    policy: str, n_uavs: int, classes: Sequence[tuple[UavClass, int]] | None = None
) -> list[EquipmentRule]:
    """One :class:`EquipmentRule` per UAV for ``policy``.

    ``flexible``: no restriction; ``full``: radio and camera forced whenever airborne;
    ``fixed``: ``classes`` lists (class, count) with counts summing to ``n_uavs``; the class's
    equipment is forced and every other item forbidden.
    """
    if policy == "flexible":
        return [EquipmentRule() for _ in range(n_uavs)]
    if policy == "full":
        return [EquipmentRule(forced=EQUIP) for _ in range(n_uavs)]
    if policy == "fixed":
        if not classes:
            raise ValueError("policy 'fixed' needs classes=[(UavClass, count), ...]")
        if sum(c for _, c in classes) != n_uavs:
            raise ValueError(f"class counts sum to {sum(c for _, c in classes)}, not {n_uavs}")
        out = []
        for cls, cnt in classes:
            rule = EquipmentRule(
                forced=tuple(cls.equipment),
                forbidden=tuple(e for e in EQUIP if e not in cls.equipment),
                missions=tuple(cls.missions), group=cls.name, uav_class=cls.name)
            out += [rule] * cnt
        return out
    raise ValueError(f"unknown policy {policy!r} (flexible, fixed, full)")


# --------------------------------------------------------------------------- results
@dataclass
class CompactResult:
    """The outcome of :func:`solve_compact`.

    Attributes
    ----------
    status
        ``optimal`` (proven: gap 0), ``feasible`` (a solution, stopped by a node limit or by
        reaching the requested ``gap``), ``infeasible``, ``time_limit`` (stopped by the time
        limit, with or without a solution) or ``error``.
    objective
        J of the returned plan (SCIP's value, after re-solving the LP with the integer decisions
        fixed, which makes θ tight and the continuous values clean); None without a solution.
    bound
        SCIP's dual bound on J.
    gap
        ``(bound - objective) / |bound|``; None without a solution.
    wall_time_s, build_time_s
        Solve time (including the polishing LP) and model-building time, in seconds.
    nodes
        Branch-and-bound nodes.
    plan
        The extracted plan, or None.
    root_bound
        The dual bound at the root node.
    n_rows, n_cols, n_nonzeros, n_binaries
        The size of the model as built (before SCIP's presolve).
    message
        Why the model is infeasible when the pruning can tell (which delivery and why), or the
        error; empty otherwise.
    scip_status
        SCIP's own status string.
    """

    status: str
    objective: float | None
    bound: float | None
    gap: float | None
    wall_time_s: float
    nodes: int
    plan: Plan | None
    root_bound: float | None = None
    n_rows: int = 0
    n_cols: int = 0
    n_nonzeros: int = 0
    n_binaries: int = 0
    build_time_s: float = 0.0
    message: str = ""
    scip_status: str = ""
    meta: dict[str, Any] = field(default_factory=dict)


# --------------------------------------------------------------------------- pruning
@dataclass
class _Graph:
    """Useful nodes and arcs of the time-expanded graph for one equipment rule."""

    nodes: list[list[int]]  # nodes[k] = sorted useful locations at epoch k
    arcs: list[list[tuple[int, int]]]  # arcs[k] = moves (k-1, l1) -> (k, l2), k >= 1
    f: dict[tuple[int, int], float]  # least energy used since the last depot, arriving at (k,l)
    g: dict[tuple[int, int], float]  # least energy to reach a depot from (k, l)


def _graph(inst: Instance, min_load: float) -> _Graph:
    T, L = inst.n_epochs, inst.n_locations
    dep = inst.is_depot
    E = inst.battery
    e = inst.e0 + inst.e1 * min_load
    mv = inst.can_move
    INF = math.inf
    # forward: least energy of a sortie prefix ending at (k, l); depots reset to 0
    f = np.full((T, L), INF)
    f[0, dep] = 0.0
    for k in range(1, T):
        for l2 in range(L):
            best = INF
            for l1 in np.flatnonzero(mv[:, l2]).tolist():
                if not math.isfinite(f[k - 1, l1]):
                    continue
                base = 0.0 if dep[l1] else f[k - 1, l1]
                best = min(best, base + e[l1, l2])
            if dep[l2]:
                f[k, l2] = 0.0 if best <= E + 1e-9 else INF
            else:
                f[k, l2] = best if best <= E + 1e-9 else INF
    g = np.full((T, L), INF)
    g[T - 1, dep] = 0.0
    for k in range(T - 2, -1, -1):
        for l1 in range(L):
            best = INF
            for l2 in np.flatnonzero(mv[l1, :]).tolist():
                if not math.isfinite(g[k + 1, l2]):
                    continue
                best = min(best, e[l1, l2] + (0.0 if dep[l2] else g[k + 1, l2]))
            if dep[l1]:
                g[k, l1] = 0.0 if best <= E + 1e-9 else INF
            else:
                g[k, l1] = best if best <= E + 1e-9 else INF
    ok = np.zeros((T, L), dtype=bool)
    for k in range(T):
        for l in range(L):
            if not (math.isfinite(f[k, l]) and math.isfinite(g[k, l])):
                continue
            ok[k, l] = True if dep[l] else f[k, l] + g[k, l] <= E + 1e-9
    nodes = [[int(l) for l in np.flatnonzero(ok[k])] for k in range(T)]
    arcs: list[list[tuple[int, int]]] = [[]]
    for k in range(1, T):
        ak = []
        for l1 in nodes[k - 1]:
            for l2 in nodes[k]:
                if not mv[l1, l2]:
                    continue
                pre = 0.0 if dep[l1] else f[k - 1, l1]
                post = 0.0 if dep[l2] else g[k, l2]
                if pre + e[l1, l2] + post <= E + 1e-9:
                    ak.append((l1, l2))
        arcs.append(ak)
    fd = {(k, l): float(f[k, l]) for k in range(T) for l in nodes[k]}
    gd = {(k, l): float(g[k, l]) for k in range(T) for l in nodes[k]}
    return _Graph(nodes, arcs, fd, gd)


def _hop_reason(inst: Instance, p: int) -> str:
    """A short reason why delivery ``p`` cannot be reached (for the infeasibility message)."""
    L = inst.n_locations
    mv = inst.can_move
    hop = np.full(L, 10**9)
    hop[inst.depots] = 0
    frontier = list(inst.depots)
    while frontier:
        nxt = []
        for a in frontier:
            for b in np.flatnonzero(mv[a]).tolist():
                if hop[b] > hop[a] + 1:
                    hop[b] = hop[a] + 1
                    nxt.append(int(b))
        frontier = nxt
    t = int(inst.delivery_target[p])
    a, b = int(inst.delivery_start[p]), int(inst.delivery_end[p])
    if hop[t] >= 10**9:
        return f"its target {inst.location_names[t]} cannot be reached from any depot"
    if b < hop[t]:
        return (f"its window {a}..{b} ends before epoch {hop[t]}, the earliest a UAV can reach "
                f"{inst.location_names[t]}")
    if a > inst.n_epochs - 1 - hop[t]:
        return (f"its window {a}..{b} starts after the last epoch from which a UAV can still "
                f"return to a depot")
    return (f"no sortie through {inst.location_names[t]} within epochs {a}..{b} fits in the "
            f"battery E = {inst.battery:g} Wh with the payload")


# --------------------------------------------------------------------------- the model
class CompactModel:
    """The pyscipopt model and its variable maps (see the module docstring)."""

    def __init__(self, inst: Instance, n_uavs: int, rules: list[EquipmentRule],
                 symmetry: bool | str = True, energy: str = "bigm") -> None:
        from pyscipopt import Model, quicksum

        self.inst, self.N, self.rules = inst, n_uavs, rules
        self.symmetry = symmetry
        self.energy = energy
        self.model = Model(f"compact-{inst.name}-{n_uavs}")
        self.n_rows = self.n_nonzeros = 0
        self.n_cols = self.n_bin = 0
        self.infeasible_reason = ""
        self._qs = quicksum
        self._w_item = ([inst.radio_weight, inst.camera_weight]
                        + list(inst.delivery_weight))
        self.items = list(EQUIP) + [f"pack{p}" for p in range(inst.n_deliveries)]
        # the largest load a move can carry (the gate of ld)
        self._cmax = min(inst.capacity, float(sum(self._w_item)))
        self._graphs: dict[float, _Graph] = {}

        self.graph: list[_Graph] = []
        self._min_load: list[float] = []
        for r in rules:
            self._min_load.append(sum(self._w_item[EQUIP.index(e)] for e in r.forced))
            self.graph.append(self._graph_at(self._min_load[-1]))
        if n_uavs == 0 and inst.n_deliveries:
            self.infeasible_reason = "no UAV, but there are deliveries"

        self.lam: dict[tuple[int, int, int], Any] = {}
        self.x: dict[tuple[int, int, int, int], Any] = {}
        self.ld: dict[tuple[int, int, int, int], Any] = {}
        self.om: dict[tuple[int, int, int], Any] = {}
        self.beta: dict[tuple[int, int], Any] = {}
        self.bb: dict[tuple[int, int, int, int], Any] = {}
        self.mu: dict[tuple[int, int, int, int, int], Any] = {}
        self.rho: dict[tuple[int, int, int], Any] = {}
        self.tau: dict[tuple[int, int, int, int, int], Any] = {}
        self.tauO: dict[tuple[int, int, int], Any] = {}
        self.srv: dict[tuple[int, int, int], Any] = {}
        self.y: dict[tuple[int, int, int], Any] = {}
        for d in range(n_uavs):
            self._uav_variables(d)
        self._transfer_variables()
        self._served_variables()
        for p in range(inst.n_deliveries):
            if not any(key[2] == p for key in self.srv):
                self.infeasible_reason = (
                    f"delivery {inst.delivery_names[p]} cannot be served: "
                    + _hop_reason(inst, p))
                break

        for d in range(n_uavs):
            self._uav_rows(d)
        self._delivery_rows()
        self._needs_rows()
        self._objective()
        if symmetry is True or symmetry == "takeoff":
            self._takeoff_order()
        if symmetry is False or symmetry in (True, "takeoff"):
            self.model.setParam("misc/usesymmetry", 0)
        # symmetry == "scip": SCIP's own symmetry detection (its default)

    # ------------------------------------------------------------------ variables
    def _graph_at(self, load: float) -> _Graph:
        """The useful graph for a least load (shared by the rules and packs with that load)."""
        if load not in self._graphs:
            self._graphs[load] = _graph(self.inst, load)
        return self._graphs[load]

    def _var(self, name: str, vtype: str = "C", lb: float = 0.0,
             ub: float | None = 1.0) -> Any:
        self.n_cols += 1
        if vtype == "B":
            self.n_bin += 1
        return self.model.addVar(name=name, vtype=vtype, lb=lb, ub=ub)

    def _uav_variables(self, d: int) -> None:
        """UAV ``d``'s location, battery, payload, moves, service and relay variables."""
        inst, var = self.inst, self._var
        G, rule = self.graph[d], self.rules[d]
        E, dep = inst.battery, inst.is_depot
        q, n = inst.quality, inst.demand
        for k in range(inst.n_epochs):
            for l in G.nodes[k]:
                self.lam[d, k, l] = var(f"lam[{d},{k},{l}]", "B")
            self.beta[d, k] = var(f"beta[{d},{k}]", ub=E)
            for i in range(len(self.items)):
                lb, ub = 0.0, 1.0
                if i < 2 and EQUIP[i] in rule.forbidden:
                    ub = 0.0
                if i < 2 and EQUIP[i] in rule.forced and rule.uav_class is not None:
                    lb = 1.0  # fixed equipment: carried in every epoch, grounded or not
                self.om[d, k, i] = var(f"om[{d},{k},{self.items[i]}]", "B", lb=lb, ub=ub)
            if k >= 1:
                for l1, l2 in G.arcs[k]:
                    self.x[d, k, l1, l2] = var(f"x[{d},{k},{l1},{l2}]")
                    self.ld[d, k, l1, l2] = var(f"ld[{d},{k},{l1},{l2}]", ub=self._cmax)
                    if self.energy == "flow":
                        self.bb[d, k, l1, l2] = var(f"bb[{d},{k},{l1},{l2}]", ub=E)
            for l in G.nodes[k]:
                if dep[l]:
                    continue
                self.rho[d, k, l] = var(f"rho[{d},{k},{l}]")
                if inst.ground_rate[l] > 0:
                    self.tauO[d, k, l] = var(f"tauO[{d},{k},{l}]", ub=None)
                for mi, mname in enumerate(MISSIONS):
                    if mname not in rule.missions:
                        continue
                    for z in range(inst.n_zones):
                        if q[l, mi, z] > 0 and n[k, mi, z] > 0:
                            self.mu[d, k, l, mi, z] = var(
                                f"mu[{d},{k},{l},{mname},{z}]",
                                ub=min(1.0, n[k, mi, z] / q[l, mi, z]))
        for p in range(inst.n_deliveries):
            t = int(inst.delivery_target[p])
            # A sortie that serves p carries it from take-off to landing: it must fit in the
            # battery with the pack on board (exact; it also names the culprit below).
            Gp = self._graph_at(self._min_load[d] + float(inst.delivery_weight[p]))
            for k in range(int(inst.delivery_start[p]), int(inst.delivery_end[p]) + 1):
                if t in G.nodes[k] and t in Gp.nodes[k]:
                    self.srv[d, k, p] = self._var(f"srv[{d},{k},{p}]")

    def _transfer_variables(self) -> None:
        """τ between UAVs at airborne locations with a link, to receivers that relay."""
        inst, dep = self.inst, self.inst.is_depot
        for d in range(self.N):
            for d2 in range(self.N):
                if d2 == d or RELAY not in self.rules[d2].missions:
                    continue
                for k in range(inst.n_epochs):
                    for l1 in self.graph[d].nodes[k]:
                        if dep[l1]:
                            continue
                        for l2 in self.graph[d2].nodes[k]:
                            if dep[l2] or inst.link_rate[l1, l2] <= 0:
                                continue
                            self.tau[d, d2, k, l1, l2] = self._var(
                                f"tau[{d},{d2},{k},{l1},{l2}]", ub=None)

    def _served_variables(self) -> None:
        """The served work y where there is a need, and θ."""
        n = self.inst.demand
        for k in range(self.inst.n_epochs):
            for mi in range(2):
                for z in range(self.inst.n_zones):
                    if n[k, mi, z] > 0:
                        self.y[k, mi, z] = self._var(f"y[{k},{MISSIONS[mi]},{z}]",
                                                     ub=n[k, mi, z])
        self.theta = self._var("theta", ub=1.0)

    # ------------------------------------------------------------------ rows
    def _uav_rows(self, d: int) -> None:
        """Constraints 1-12 and the policy's rows of UAV ``d``."""
        inst, add, qs = self.inst, self._add, self._qs
        T, dep = inst.n_epochs, inst.is_depot
        G = self.graph[d]
        delta = {k: qs(self.lam[d, k, l] for l in G.nodes[k] if dep[l]) for k in range(T)}
        for k in range(T):
            # 1: one location per epoch
            add(qs(self.lam[d, k, l] for l in G.nodes[k]) == 1, f"c01_one_location[{d},{k}]")
            if k >= 1:
                # 1: moves within V, as flow between consecutive epochs
                for l1 in G.nodes[k - 1]:
                    add(qs(self.x[d, k, a, b] for a, b in G.arcs[k] if a == l1)
                        == self.lam[d, k - 1, l1], f"c01_move_out[{d},{k},{l1}]")
                for l2 in G.nodes[k]:
                    add(qs(self.x[d, k, a, b] for a, b in G.arcs[k] if b == l2)
                        == self.lam[d, k, l2], f"c01_move_in[{d},{k},{l2}]")
        # 2: start and end at a depot (also implied by the pruning)
        add(qs(self.lam[d, 0, l] for l in G.nodes[0] if dep[l]) == 1, f"c02_start[{d}]")
        add(qs(self.lam[d, T - 1, l] for l in G.nodes[T - 1] if dep[l]) == 1, f"c02_end[{d}]")
        for k in range(T):
            self._payload_rows(d, k, delta)
            if k >= 1:
                if self.energy == "bigm":
                    self._energy_rows(d, k, delta)
                else:
                    self._energy_flow_rows(d, k)
            if self.energy == "bigm":
                gl = [(l, G.g[k, l]) for l in G.nodes[k] if not dep[l] and G.g[k, l] > 0]
                if gl:
                    add(self.beta[d, k] - qs(v * self.lam[d, k, l] for l, v in gl) >= 0,
                        f"v06_return[{d},{k}]")
            self._service_rows(d, k)
        # valid: a pack loaded at a depot at or after the end of its window serves nothing
        for p in range(inst.n_deliveries):
            for k in range(int(inst.delivery_end[p]), T):
                if any(dep[l] for l in G.nodes[k]):
                    add(self.om[d, k, 2 + p] + delta[k] <= 1, f"v07_pack_late[{d},{k},{p}]")
        # 7: serving a delivery needs the pack and the location
        for (dd, k, p), v in self.srv.items():
            if dd != d:
                continue
            add(v <= self.om[d, k, 2 + p], f"c07_item[{d},{k},{p}]")
            add(v <= self.lam[d, k, int(inst.delivery_target[p])], f"c07_at[{d},{k},{p}]")

    def _load(self, d: int, k: int) -> Any:
        return self._qs(w * self.om[d, k, i] for i, w in enumerate(self._w_item))

    def _payload_rows(self, d: int, k: int, delta: dict[int, Any]) -> None:
        """4 (capacity), 5 (payload changes at depots) and the forced items of UAV ``d``."""
        add = self._add
        add(self._load(d, k) <= self.inst.capacity, f"c04_capacity[{d},{k}]")
        if k >= 1:
            for i in range(len(self.items)):
                add(self.om[d, k, i] - self.om[d, k - 1, i] <= delta[k],
                    f"c05_payload_up[{d},{k},{self.items[i]}]")
                add(self.om[d, k - 1, i] - self.om[d, k, i] <= delta[k],
                    f"c05_payload_down[{d},{k},{self.items[i]}]")
        # policy: forced items whenever airborne
        for e_ in self.rules[d].forced:
            add(self.om[d, k, EQUIP.index(e_)] + delta[k] >= 1, f"pol_forced[{d},{k},{e_}]")

    def _leg_load_rows(self, d: int, k: int) -> None:
        """The load on the moves into epoch ``k``: Σ ld = load(k-1), ld ≤ C·x."""
        add, qs = self._add, self._qs
        arcs = self.graph[d].arcs[k]
        add(qs(self.ld[d, k, a, b] for a, b in arcs) == self._load(d, k - 1),
            f"c06_load[{d},{k}]")
        for a, b in arcs:
            add(self.ld[d, k, a, b] <= self._cmax * self.x[d, k, a, b],
                f"c06_load_gate[{d},{k},{a},{b}]")

    def _energy_rows(self, d: int, k: int, delta: dict[int, Any]) -> None:
        """6 with a big-M on the depot: β(k) ≤ E - leg and β(k) ≤ β(k-1) - leg + E·δ(k-1)."""
        inst, add, qs = self.inst, self._add, self._qs
        G, E, dep = self.graph[d], inst.battery, inst.is_depot
        self._leg_load_rows(d, k)
        arcs = G.arcs[k]
        leg = qs(inst.e0[a, b] * self.x[d, k, a, b] + inst.e1[a, b] * self.ld[d, k, a, b]
                 for a, b in arcs if inst.e0[a, b] > 0 or inst.e1[a, b] > 0)
        add(self.beta[d, k] + leg <= E, f"c06_energy_full[{d},{k}]")
        add(self.beta[d, k] - self.beta[d, k - 1] + leg - E * delta[k - 1] <= 0,
            f"c06_energy[{d},{k}]")
        # valid: energy already used since the depot
        fl = [(l, G.f[k, l]) for l in G.nodes[k] if not dep[l] and G.f[k, l] > 0]
        if fl:
            add(self.beta[d, k] + qs(v * self.lam[d, k, l] for l, v in fl) <= E,
                f"v06_used[{d},{k}]")

    def _energy_flow_rows(self, d: int, k: int) -> None:
        """6 as a battery flow: bb[arc] is the battery on arrival along the move; a node's
        battery is split among the moves out of it, each paying its leg; a depot gives E per
        unit of UAV (β⁺ = E)."""
        inst, add, qs = self.inst, self._add, self._qs
        G, E, dep = self.graph[d], inst.battery, inst.is_depot
        self._leg_load_rows(d, k)
        arcs = G.arcs[k]
        add(self.beta[d, k] - qs(self.bb[d, k, a, b] for a, b in arcs) == 0,
            f"c06_beta[{d},{k}]")
        for a, b in arcs:
            xv = self.x[d, k, a, b]
            lo = 0.0 if dep[b] else G.g[k, b]
            hi = E - (0.0 if dep[b] else G.f[k, b])
            add(self.bb[d, k, a, b] - hi * xv <= 0, f"c06_gate[{d},{k},{a},{b}]")
            if lo > 0:
                add(self.bb[d, k, a, b] - lo * xv >= 0, f"v06_return[{d},{k},{a},{b}]")
        for l1 in G.nodes[k - 1]:
            outs = [(a, b) for a, b in arcs if a == l1]
            spend = qs(self.bb[d, k, a, b] + inst.e0[a, b] * self.x[d, k, a, b]
                       + inst.e1[a, b] * self.ld[d, k, a, b] for a, b in outs)
            if dep[l1]:
                have = E * self.lam[d, k - 1, l1]
            else:
                have = qs(self.bb[d, k - 1, a, b] for a, b in G.arcs[k - 1] if b == l1)
            add(spend - have <= 0, f"c06_energy[{d},{k},{l1}]")

    def _service_rows(self, d: int, k: int) -> None:
        """8 + 9 (equipment and time sharing, per item) and, per airborne location, the gating
        of μ and ρ by the location, 11 (data flow) and 12 (relay capacity)."""
        inst, add, qs = self.inst, self._add, self._qs
        q, n, s = inst.quality, inst.demand, inst.data_per_work
        air = [l for l in self.graph[d].nodes[k] if not inst.is_depot[l]]
        mu_r = [self.mu[key] for key in self._mu_at(d, k, 0)]
        rho_k = [self.rho[d, k, l] for l in air]
        if mu_r or rho_k:
            add(qs(mu_r) + qs(rho_k) <= self.om[d, k, RADIO], f"c08_09_radio[{d},{k}]")
        mu_c = [self.mu[key] for key in self._mu_at(d, k, 1)]
        if mu_c:
            add(qs(mu_c) <= self.om[d, k, CAMERA], f"c08_09_camera[{d},{k}]")
        for l in air:
            lam = self.lam[d, k, l]
            # gating by the location (the linearisation of μ · q(L(d,k)))
            ml = [self.mu[key] for key in self._mu_at(d, k, 0, l)]
            add(qs(ml) + self.rho[d, k, l] <= lam, f"c09_radio_at[{d},{k},{l}]")
            ml = [self.mu[key] for key in self._mu_at(d, k, 1, l)]
            if ml:
                add(qs(ml) <= lam, f"c09_camera_at[{d},{k},{l}]")
            for key in self._mu_at(d, k, None, l):
                cap = n[k, key[3], key[4]] / q[l, key[3], key[4]]
                if cap < 1.0 - 1e-12:
                    dd, kk, ll, mi, z = key
                    add(self.mu[key] <= cap * lam,
                        f"v10_mu_cap[{dd},{kk},{ll},{MISSIONS[mi]},{z}]")
            # 11: data flow at l
            gen = qs(s[key[3]] * q[l, key[3], key[4]] * self.mu[key]
                     for key in self._mu_at(d, k, None, l) if s[key[3]] > 0)
            inflow = qs(v for _, v in self._tau_to(d, k, l))
            out = qs(v for _, v in self._tau_from(d, k, l))
            o = self.tauO.get((d, k, l))
            add(inflow + gen - out - (o if o is not None else 0.0) == 0,
                f"c11_flow[{d},{k},{l}]")
            # 12: relay capacity at l
            use = qs(v / inst.link_rate[key[3], key[4]] for key, v in self._tau_from(d, k, l))
            if o is not None:
                use = use + o / inst.ground_rate[l]
            add(use - self.rho[d, k, l] <= 0, f"c12_relay[{d},{k},{l}]")
            # 12: a receiver must be where the link assumes
            for d1 in range(self.N):
                terms = [(key, v) for key, v in self._tau_to(d, k, l) if key[0] == d1]
                if terms:
                    add(qs(v / inst.link_rate[key[3], key[4]] for key, v in terms) <= lam,
                        f"c12_receiver[{d1},{d},{k},{l}]")

    def _delivery_rows(self) -> None:
        """7: every delivery served once by some UAV in its window."""
        for p in range(self.inst.n_deliveries):
            terms = [v for (d, k, pp), v in self.srv.items() if pp == p]
            self._add(self._qs(terms) >= 1, f"c07_delivery[{p}]")

    def _needs_rows(self) -> None:
        """10: y = Σ μ·q (y ≤ n is y's upper bound)."""
        q = self.inst.quality
        by_kmz: dict[tuple[int, int, int], list[Any]] = {}
        for key, v in self.mu.items():
            by_kmz.setdefault((key[1], key[3], key[4]), []).append((q[key[2], key[3], key[4]], v))
        for (k, mi, z), yv in self.y.items():
            terms = by_kmz.get((k, mi, z), [])
            self._add(yv - self._qs(c * v for c, v in terms) == 0,
                      f"c10_needs[{k},{MISSIONS[mi]},{z}]")

    def _objective(self) -> None:
        """MODEL 4: J = θ + ε_tb · mean φ, θ below every (window, zone) satisfaction."""
        inst, add, qs = self.inst, self._add, self._qs
        n, H, Nw = inst.demand, inst.horizon, inst.window_demand
        obj = self.theta
        phis = []
        any_pair = False
        for mi in range(2):
            tot = float(n[:, mi, :].sum())
            if tot > 0:
                phis.append(qs(v for (k, mm, z), v in self.y.items() if mm == mi) / tot)
            for j, k in enumerate(inst.eval_epochs):
                for z in range(inst.n_zones):
                    if Nw[j, mi, z] > 0:
                        any_pair = True
                        ys = [self.y[h, mi, z] for h in range(k - H, k + 1) if (h, mi, z) in self.y]
                        add(Nw[j, mi, z] * self.theta - qs(ys) <= 0,
                            f"obj_theta[{k},{MISSIONS[mi]},{z}]")
        if not any_pair:
            self.model.chgVarLb(self.theta, 1.0)
        if phis:
            obj = obj + inst.tie_break / len(phis) * qs(phis)
        # SCIP's dual tolerances are absolute: with the tie-break's tiny coefficients
        # (ε_tb / (|M| Σ n)) they let it prune the optimum by ~1e-5 in J. The objective is
        # therefore J · scale (scale = 1/ε_tb, at most 1e4); J is reported unscaled.
        self.scale = min(1e4, 1.0 / inst.tie_break) if inst.tie_break > 0 else 1.0
        self.model.setObjective(self.scale * obj, "maximize")

    def _takeoff_order(self) -> None:
        """Symmetry breaking: interchangeable UAVs (one equipment group) take off in order."""
        add, qs, dep = self._add, self._qs, self.inst.is_depot
        T = self.inst.n_epochs
        groups: dict[str, list[int]] = {}
        for d, r in enumerate(self.rules):
            groups.setdefault(r.group, []).append(d)
        started: dict[tuple[int, int], Any] = {}
        for ds in groups.values():
            if len(ds) < 2:
                continue
            for d in ds:
                G = self.graph[d]
                for k in range(T):
                    started[d, k] = self._var(f"started[{d},{k}]")
                    airborne = qs(self.lam[d, k, l] for l in G.nodes[k] if not dep[l])
                    add(started[d, k] - airborne >= 0, f"sym_started_lb[{d},{k}]")
                    if k >= 1:
                        add(started[d, k] - started[d, k - 1] >= 0,
                            f"sym_started_mono[{d},{k}]")
                    sofar = qs(self.lam[d, kk, l] for kk in range(k + 1)
                               for l in G.nodes[kk] if not dep[l])
                    add(started[d, k] - sofar <= 0, f"sym_started_ub[{d},{k}]")
            for a, b in zip(ds[:-1], ds[1:]):
                for k in range(T):
                    add(started[a, k] - started[b, k] >= 0, f"sym_order[{a},{b},{k}]")

    # ------------------------------------------------------------------ helpers
    def _add(self, cons: Any, name: str) -> None:
        from pyscipopt.scip import ExprCons

        if isinstance(cons, ExprCons):
            expr = cons.expr
            terms = getattr(expr, "terms", {})
            nvars = sum(1 for t in terms if len(t) > 0)
            if nvars == 0:
                return
            self.n_nonzeros += nvars
        self.n_rows += 1
        self.model.addCons(cons, name=name)

    def _index(self) -> None:
        if hasattr(self, "_mu_idx"):
            return
        self._mu_idx: dict[tuple[int, int], list[tuple[int, int, int, int, int]]] = {}
        for key in self.mu:
            self._mu_idx.setdefault((key[0], key[1]), []).append(key)
        self._tau_out: dict[tuple[int, int, int], list[Any]] = {}
        self._tau_in: dict[tuple[int, int, int], list[Any]] = {}
        for key, v in self.tau.items():
            d, d2, k, l1, l2 = key
            self._tau_out.setdefault((d, k, l1), []).append((key, v))
            self._tau_in.setdefault((d2, k, l2), []).append((key, v))

    def _mu_at(self, d: int, k: int, mi: int | None, l: int | None = None) -> list[Any]:
        self._index()
        return [key for key in self._mu_idx.get((d, k), [])
                if (mi is None or key[3] == mi) and (l is None or key[2] == l)]

    def _tau_from(self, d: int, k: int, l: int) -> list[Any]:
        self._index()
        return self._tau_out.get((d, k, l), [])

    def _tau_to(self, d: int, k: int, l: int) -> list[Any]:
        self._index()
        return self._tau_in.get((d, k, l), [])

    # ------------------------------------------------------------------ warm start
    def _assignment(self, plan: Plan) -> list[tuple[Any, float]] | None:
        """The location and payload binaries of ``plan`` (UAVs reordered to satisfy the
        symmetry breaking), or None if the plan does not fit the model."""
        inst, T = self.inst, self.inst.n_epochs
        if plan.n_uavs != self.N:
            return None
        views = [_plan_view(inst, u) for u in plan.uavs]
        order = list(range(self.N))
        if self.symmetry is True or self.symmetry == "takeoff":
            def first(dd: int) -> int:
                loc = views[dd][0]
                ks = [k for k in range(T) if not inst.is_depot[loc[k]]]
                return ks[0] if ks else T
            order.sort(key=lambda dd: (self.rules[dd].group, first(dd)))
            # keep groups in their rule positions
            by_group: dict[str, list[int]] = {}
            for dd in order:
                by_group.setdefault(self.rules[dd].group, []).append(dd)
            order = [by_group[self.rules[d].group].pop(0) for d in range(self.N)]
        out: list[tuple[Any, float]] = []
        for d, src in enumerate(order):
            loc, pay = views[src]
            for k in range(T):
                if loc[k] not in self.graph[d].nodes[k]:
                    return None
                for l in self.graph[d].nodes[k]:
                    out.append((self.lam[d, k, l], 1.0 if loc[k] == l else 0.0))
                for i in range(len(self.items)):
                    out.append((self.om[d, k, i], 1.0 if i in pay[k] else 0.0))
        return out

    def warm_start(self, plan: Plan, values: dict[str, float] | None = None) -> bool:
        """Give SCIP ``plan`` as a start: a complete solution when ``values`` (every variable's
        value by name, see :func:`_complete`) is given, else the plan's binaries as a partial
        solution. Returns False if the plan does not fit the model or SCIP rejects it."""
        m = self.model
        if values is not None:
            sol = m.createSol()
            for v in m.getVars():
                m.setSolVal(sol, v, values.get(v.name, 0.0))
            return bool(m.addSol(sol))
        assignment = self._assignment(plan)
        if assignment is None:
            return False
        sol = m.createPartialSol()
        for var, x in assignment:
            m.setSolVal(sol, var, x)
        m.addSol(sol)
        return True


def _complete(inst: Instance, n_uavs: int, plan: Plan, **build: Any) -> dict[str, float] | None:
    """Every variable's value for ``plan``: its binaries fixed, the rest from the LP that is
    left (so μ, ρ and τ are the best for those routes). None if that LP is infeasible."""
    cm = build_compact(inst, n_uavs, **build)
    assignment = cm._assignment(plan)
    if assignment is None or cm.infeasible_reason:
        return None
    m = cm.model
    m.hideOutput()
    for var, x in assignment:
        m.chgVarLb(var, x)
        m.chgVarUb(var, x)
    m.optimize()
    if m.getNSols() == 0:
        return None
    best = m.getBestSol()
    return {v.name: float(m.getSolVal(best, v)) for v in m.getVars()}


def _plan_view(inst: Instance, u: UavSchedule) -> tuple[list[int], list[set[int]]]:
    """Per-epoch location and payload item indices (0 radio, 1 camera, 2+p packs) of a
    schedule, as the warm start gives them to SCIP."""
    T = inst.n_epochs
    loc = [u.start] * T
    pay: list[set[int]] = [set() for _ in range(T)]

    def items(s: Sortie) -> set[int]:
        return {EQUIP.index(e) for e in s.equipment} | {2 + p for p in s.items}

    def equipment(s: Sortie) -> set[int]:
        return {EQUIP.index(e) for e in s.equipment}

    # Packs are on board from the departure epoch to the last airborne one; a grounded UAV
    # keeps only its equipment (the model forbids a pack on the ground once it is useless).
    if u.sorties:
        for k in range(T):
            pay[k] = equipment(u.sorties[0])
    for s in u.sorties:
        it, eq = items(s), equipment(s)
        for k in range(s.start_epoch, T):
            loc[k] = s.location(k) if k <= s.end_epoch else s.end_depot
            pay[k] = set(it) if k < s.end_epoch else set(eq)
    return loc, pay


# --------------------------------------------------------------------------- extraction
def _extract(cm: CompactModel, vals: dict[Any, float], policy: str) -> Plan:
    inst, N, T = cm.inst, cm.N, cm.inst.n_epochs
    dep = inst.is_depot
    P = inst.n_deliveries

    def val(v: Any) -> float:
        return vals[v.name]

    loc = np.zeros((N, T), dtype=np.int64)
    pay: list[list[set[int]]] = []
    for d in range(N):
        pay.append([])
        for k in range(T):
            cand = [(val(cm.lam[d, k, l]), l) for l in cm.graph[d].nodes[k]]
            loc[d, k] = max(cand)[1]
            pay[d].append({i for i in range(len(cm.items)) if val(cm.om[d, k, i]) > 0.5})
    # claim, per delivery, the (UAV, epoch) with the largest serving value among those where
    # the UAV is at the target carrying the pack (the checker verifies every claim)
    best: dict[int, tuple[float, int, int]] = {}
    for (d, k, p), v in cm.srv.items():
        if loc[d, k] == inst.delivery_target[p] and (2 + p) in pay[d][k]:
            key = (val(v), -d, -k)
            if p not in best or key > best[p]:
                best[p] = key
    served = {(-d, -k, p) for p, (_, d, k) in best.items()}
    schedules = []
    for d in range(N):
        sorties = []
        k = 0
        while k < T - 1:
            a, b = int(loc[d, k]), int(loc[d, k + 1])
            if dep[a] and (not dep[b] or a != b):
                k1 = k + 1
                while not dep[loc[d, k1]]:
                    k1 += 1
                it = pay[d][k]
                eq = tuple(EQUIP[i] for i in (0, 1) if i in it)
                packs = tuple(i - 2 for i in sorted(it) if i >= 2)
                serves = tuple((p, kk) for (dd, kk, p) in sorted(served)
                               if dd == d and k < kk < k1)
                sorties.append(Sortie(a, k, int(loc[d, k1]), k1,
                                      tuple(int(v) for v in loc[d, k + 1:k1]), eq, packs, serves))
                k = k1
            else:
                k += 1
        schedules.append(UavSchedule(int(loc[d, 0]), tuple(sorties), cm.rules[d].uav_class))
    service = []
    for (d, k, l, mi, z), v in cm.mu.items():
        x = min(1.0, val(v))
        if l == loc[d, k] and x > ZERO:
            service.append(Service(d, k, MISSIONS[mi], z, x))
    for (d, k, l), v in cm.rho.items():
        x = min(1.0, val(v))
        if l == loc[d, k] and x > ZERO:
            service.append(Service(d, k, RELAY, -1, x))
    transfers = []
    for (d, d2, k, l1, l2), v in cm.tau.items():
        x = val(v)
        if l1 == loc[d, k] and l2 == loc[d2, k] and x > ZERO:
            transfers.append(Transfer(k, d, d2, x))
    for (d, k, l), v in cm.tauO.items():
        x = val(v)
        if l == loc[d, k] and x > ZERO:
            transfers.append(Transfer(k, d, OMEGA, x))
    service.sort(key=lambda e: (e.uav, e.epoch, e.mission, e.zone))
    transfers.sort(key=lambda t: (t.epoch, t.sender, t.receiver))
    classes: tuple[UavClass, ...] = ()
    if policy == "fixed":
        seen: dict[str, UavClass] = {}
        for r in cm.rules:
            if r.uav_class and r.uav_class not in seen:
                seen[r.uav_class] = UavClass(r.uav_class, r.forced, r.missions)
        classes = tuple(seen.values())
    del P
    return Plan(instance_name=inst.name, instance_hash=inst.content_hash,
                uavs=tuple(schedules), service=tuple(service), transfers=tuple(transfers),
                policy=policy, classes=classes, method="compact")


# --------------------------------------------------------------------------- solving
def build_compact(inst: Instance, n_uavs: int, *, policy: str = "flexible",
                  classes: Sequence[tuple[UavClass, int]] | None = None,
                  symmetry: bool | str = True, energy: str = "bigm") -> CompactModel:
    """Build the model without solving it (``.model`` is the pyscipopt Model)."""
    return CompactModel(inst, n_uavs, equipment_rules(policy, n_uavs, classes), symmetry,
                        energy)


def _values(cm: CompactModel, sol: Any = None) -> dict[str, float]:
    m = cm.model
    out = {}
    for v in m.getVars():
        out[v.name] = m.getSolVal(sol, v) if sol is not None else m.getVal(v)
    return out


def solve_compact(
    inst: Instance,
    n_uavs: int,
    *,
    policy: str = "flexible",
    time_limit: float | None = None,
    gap: float | None = None,
    node_limit: int | None = None,
    threads: int = 1,
    verbose: bool = False,
    symmetry: bool | str = True,
    warm_start: Plan | None = None,
    classes: Sequence[tuple[UavClass, int]] | None = None,
    polish: bool = True,
    energy: str = "bigm",
    params: dict[str, Any] | None = None,
    progress: Callable[[dict[str, Any]], None] | None = None,
    progress_every_s: float = 2.0,
) -> CompactResult:
    """Solve the compact MILP of MODEL.md sections 3-4 for ``n_uavs`` UAVs.

    Parameters
    ----------
    inst, n_uavs
        The instance and the fleet size.
    policy
        ``flexible``, ``full`` or ``fixed`` (the latter with ``classes``).
    time_limit, gap, node_limit
        SCIP limits (seconds, relative gap, nodes); None for SCIP's defaults (no limit, gap 0).
    threads
        LP threads (SCIP's branch and bound itself runs single-threaded).
    verbose
        Show SCIP's log.
    symmetry
        True: order interchangeable UAVs by their first take-off epoch (SCIP's own symmetry
        handling off); False: no symmetry handling at all; ``"scip"``: SCIP's automatic
        symmetry detection only.
    warm_start
        A plan for the same instance and fleet size whose routes and payloads are passed to
        SCIP as a partial solution (SCIP completes the continuous values).
    polish
        Re-solve the LP with the integer decisions of the best solution fixed, so that θ is
        tight and μ and τ are clean (the returned ``objective`` is that LP's J).
    params
        SCIP parameters, on top of :data:`DEFAULT_PARAMS`.
    progress
        Called at most every ``progress_every_s`` seconds while SCIP runs (and on every new best
        solution) with ``{"time_s", "nodes", "objective", "bound", "gap"}`` (J units; None
        before the first solution).
    """
    t0 = time.perf_counter()
    cm = build_compact(inst, n_uavs, policy=policy, classes=classes, symmetry=symmetry,
                       energy=energy)
    build = time.perf_counter() - t0
    m = cm.model
    sizes: dict[str, Any] = dict(n_rows=cm.n_rows, n_cols=cm.n_cols, n_nonzeros=cm.n_nonzeros,
                 n_binaries=cm.n_bin, build_time_s=build)
    if cm.infeasible_reason:
        return CompactResult("infeasible", None, None, None, 0.0, 0, None,
                             message=cm.infeasible_reason, **sizes)
    configure(m, verbose=verbose, time_limit=time_limit, gap=gap, node_limit=node_limit,
              threads=threads, params={**DEFAULT_PARAMS, **(params or {})})
    if warm_start is not None:
        values = _complete(inst, n_uavs, warm_start, policy=policy, classes=classes,
                           symmetry=symmetry, energy=energy)
        if not cm.warm_start(warm_start, values):
            cm.warm_start(warm_start)
    if progress is not None:
        m.includeEventhdlr(_Progress(progress, cm.scale, progress_every_s), "uavdecomp_progress",
                           "reports the solve's progress")
    t1 = time.perf_counter()
    try:
        m.optimize()
    except Exception as exc:  # pragma: no cover - SCIP errors
        return CompactResult("error", None, None, None, time.perf_counter() - t1, 0, None,
                             message=str(exc), **sizes)
    st = m.getStatus()
    nsols = m.getNSols()
    nodes = int(m.getNNodes())
    sc = cm.scale
    raw = float(m.getDualbound())
    # SCIP's infinity (no LP solved within the limit) is no bound
    bound = raw / sc if st != "infeasible" and not m.isInfinity(abs(raw)) else None
    try:
        raw_root = float(m.getDualboundRoot())
        root = None if m.isInfinity(abs(raw_root)) else raw_root / sc
    except Exception:  # pragma: no cover
        root = None
    status = {"optimal": "optimal", "gaplimit": "feasible", "infeasible": "infeasible",
              "timelimit": "time_limit", "nodelimit": "feasible", "totalnodelimit": "feasible",
              "stallnodelimit": "feasible", "sollimit": "feasible",
              "bestsollimit": "feasible", "userinterrupt": "feasible"}.get(st, "error")
    if status == "feasible" and nsols == 0:
        status = "error"
    plan = None
    obj = None
    meta: dict[str, Any] = {}
    if nsols > 0 and status != "infeasible":
        best = m.getBestSol()
        obj = float(m.getSolObjVal(best)) / sc
        vals = _values(cm, best)
        meta["scip_objective"] = obj
        if polish:
            pol = _polish(cm, vals)
            if pol is not None:
                vals, pobj = pol
                meta["polished_objective"] = pobj
                obj = pobj  # the plan is extracted from the polished values
        plan = _extract(cm, vals, policy)
        if obj is not None and bound is not None and obj > bound:
            bound = max(bound, obj)
    if warm_start is not None and status not in ("infeasible", "error"):
        # The warm start is a plan the caller trusts; SCIP may not have used it (a partial
        # solution it could not complete). Never return less than it.
        from .check import check

        rep = check(inst, warm_start)
        if rep.feasible and (obj is None or rep.objective > obj + 1e-9):
            plan, obj = warm_start, rep.objective
            meta["from_warm_start"] = True
            if bound is not None:
                bound = max(bound, obj)
    if status == "infeasible":
        msg = "SCIP proved the model infeasible (deliveries cannot all be served with " \
              f"{n_uavs} UAV(s))"
    else:
        msg = ""
    g = None
    if obj is not None and bound is not None:
        g = _gap(obj, bound)
    wall = time.perf_counter() - t1
    meta.update(policy=policy, symmetry=symmetry)
    plan = None if plan is None else Plan(**{**plan.__dict__, "meta": {
        "solver": "scip", "objective": obj, "bound": bound, "status": status, "n_uavs": n_uavs,
        "wall_time_s": wall}})
    return CompactResult(status, obj, bound, g, wall, nodes, plan, root_bound=root,
                         message=msg, scip_status=st, meta=meta, **sizes)


def _gap(objective: float, bound: float) -> float:
    """The relative gap ``(bound - J) / bound`` (0 when both are 0)."""
    return max(0.0, (bound - objective) / max(abs(bound), 1e-9))


class _Progress(Eventhdlr):
    """A SCIP event handler that reports nodes, best J and bound at a throttled rate."""

    EVENTS = SCIP_EVENTTYPE.NODESOLVED | SCIP_EVENTTYPE.BESTSOLFOUND | SCIP_EVENTTYPE.LPSOLVED

    def __init__(self, report: Callable[[dict[str, Any]], None], scale: float,
                 every_s: float) -> None:
        self.report, self.scale, self.every_s = report, scale, every_s
        self.last = -math.inf

    def eventinit(self) -> None:
        self.model.catchEvent(self.EVENTS, self)

    def eventexit(self) -> None:
        self.model.dropEvent(self.EVENTS, self)

    def eventexec(self, event: Any) -> None:
        m = self.model
        now = time.perf_counter()
        new_best = event.getType() == SCIP_EVENTTYPE.BESTSOLFOUND
        if not new_best and now - self.last < self.every_s:
            return
        self.last = now
        primal = float(m.getPrimalbound())
        obj = primal / self.scale if abs(primal) < 1e19 else None
        bound = float(m.getDualbound()) / self.scale
        gap = None if obj is None else _gap(obj, bound)
        self.report({"time_s": float(m.getSolvingTime()), "nodes": int(m.getNNodes()),
                     "objective": obj, "bound": bound if abs(bound) < 1e19 else None,
                     "gap": gap})


def _polish(cm: CompactModel, vals: dict[str, float]) -> tuple[dict[str, float], float] | None:
    """Fix the binaries at their values in ``vals`` and re-solve the LP; None on failure."""
    m = cm.model
    try:
        m.freeTransform()
        for v in m.getVars():
            if v.vtype() == "BINARY":
                x = float(round(vals[v.name]))
                m.chgVarLb(v, x)
                m.chgVarUb(v, x)
        m.setParam("limits/time", 1e20)
        m.setParam("limits/nodes", -1)
        m.optimize()
        if m.getNSols() == 0 or m.getStatus() != "optimal":
            return None
        best = m.getBestSol()
        return _values(cm, best), float(m.getSolObjVal(best)) / cm.scale
    except Exception:  # pragma: no cover
        return None


__all__ = ["CompactModel", "CompactResult", "EquipmentRule", "build_compact",
           "equipment_rules", "solve_compact"]
