# ruff: noqa: E741  (``l`` is the location index of MODEL.md throughout)
"""The relay repair MILP's model: its candidate paths and its rows (:mod:`formulations.repair`
has the formulation in its module doc, and searches the model built here).

:func:`build_model` adds, in this order: the sortie variables ``x``, the fleet flow per class
and the delivery rows, the service with the exact or the optimistic relay, and the windows and
objective; :meth:`RepairModel.add_hint` gives SCIP the hint's ``x``. The order of the variables
and rows is SCIP's order, so it is kept as it was when the model was one function.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from instances import Instance

from .plan import RELAY, SERVICE_MISSIONS, Sortie, UavClass
from .scip import StallWatch, configure

#: SCIP parameters of the repair MILP (``params`` overrides them).
DEFAULT_PARAMS: dict[str, Any] = {"separating/maxrounds": 0, "separating/maxroundsroot": 5}

#: Added to :func:`zero_theta_objective` for the stall: SCIP's objective of a plan with θ = 0
#: carries round-off (6.9e-18 with ε_tb = 0 on tiny-relay2, which then stalled), and with the
#: feasibility tolerance 1e-7 θ itself can be about 1e-7 with nothing served.
ZERO_OBJECTIVE_TOL = 1e-6

#: A class of the MILP: its name (``fixed``), its exact equipment (None: any), its missions
#: and its size.
Class = tuple[str | None, tuple[str, ...] | None, set[str], int]


def path_key(s: Sortie) -> tuple[object, ...]:
    """A sortie's path identity: depots, epochs, path, equipment and packs (not its claims)."""
    return (s.start_depot, s.start_epoch, s.end_depot, s.end_epoch, s.path, s.equipment, s.items)


def covers(inst: Instance, s: Sortie) -> tuple[tuple[int, ...], tuple[tuple[int, int], ...]]:
    """Deliveries the sortie serves and the (delivery, epoch) claims (first epoch at target)."""
    cov, serves = [], []
    for p in s.items:
        for k in s.airborne_epochs:
            if (s.location(k) == int(inst.delivery_target[p])
                    and int(inst.delivery_start[p]) <= k <= int(inst.delivery_end[p])):
                cov.append(p)
                serves.append((p, k))
                break
    return tuple(cov), tuple(serves)


def _energy_ok(inst: Instance, s: Sortie) -> bool:
    locs = s.locations()
    if any(not inst.can_move[a, b] for a, b in zip(locs[:-1], locs[1:])):
        return False
    return s.energy(inst) <= inst.battery + 1e-9 and s.load(inst) <= inst.capacity + 1e-9


def relay_sorties(inst: Instance, sorties: Iterable[Sortie],
                  equipment: tuple[str, ...] = ("radio",)) -> list[Sortie]:
    """Relay candidates: a copy of every sortie with ``equipment`` only (radio, or radio and
    camera under the ``full`` policy) and no packs, and such sorties hovering at relay locations
    (an incoming UAV link and a way on: to Ω or to another UAV) for every (b0, k0, b1, k1)
    seen; only those the battery allows."""
    out: list[Sortie] = []
    depots = {int(b) for b in inst.depots}
    L = len(inst.location_names)
    link = np.asarray(inst.link_rate)
    # a relay receives from a UAV and sends on, to Ω or to a further UAV (multi-hop)
    relay_locs = [l for l in range(L) if l not in depots and (link[:, l] > 0).any()
                  and (inst.ground_rate[l] > 0 or (link[l, :] > 0).any())]
    spans = set()
    for s in sorties:
        if s.path:
            c = Sortie(s.start_depot, s.start_epoch, s.end_depot, s.end_epoch, s.path, equipment)
            if _energy_ok(inst, c):
                out.append(c)
            spans.add((s.start_depot, s.start_epoch, s.end_depot, s.end_epoch))
    for b0, k0, b1, k1 in spans:
        for l in relay_locs:
            s = Sortie(b0, k0, b1, k1, (l,) * (k1 - k0 - 1), equipment)
            if _energy_ok(inst, s):
                out.append(s)
    return out


def classes_of(policy: str, classes: Sequence[tuple[UavClass, int]] | None,
               n_uavs: int) -> list[Class]:
    """The MILP's classes: one per ``fixed`` class, else one of the whole fleet."""
    if policy == "fixed":
        if not classes or sum(c for _, c in classes) != n_uavs:
            raise ValueError("policy fixed needs classes whose counts sum to n_uavs")
        return [(c.name, tuple(c.equipment), set(c.missions), int(k)) for c, k in classes]
    if policy == "full":
        return [(None, ("radio", "camera"), set(SERVICE_MISSIONS), n_uavs)]
    return [(None, None, set(SERVICE_MISSIONS), n_uavs)]


def _kit(cls: Class) -> tuple[str, ...]:
    """What relay candidates and ferries of the class carry."""
    return ("radio",) if cls[1] is None else cls[1]


def _flies(cls: Class, s: Sortie) -> bool:
    return cls[1] is None or tuple(s.equipment) == cls[1]


@dataclass
class Candidates:
    """The MILP's distinct paths, each with its class (a path flown by two classes is two)."""

    paths: list[Sortie]
    pcls: list[int]
    keys: list[tuple[object, ...]]       # (class, *path_key)
    need: dict[tuple[object, ...], int]  # UAVs that must fly each key (the required sorties)
    relays: list[Sortie]                 # the relay candidates of every class
    relay_path: list[bool]               # a relay candidate that is no candidate of its own


def candidates(inst: Instance, cls: list[Class], sorties: Sequence[Sortie],
               required: Sequence[Sortie], hint: Sequence[Sortie],
               required_classes: Sequence[int] | None, relay_columns: bool,
               policy: str) -> Candidates:
    """The distinct paths of ``required``, ``sorties`` and ``hint`` per class, with the relay
    candidates when ``relay_columns`` (module doc of :mod:`formulations.repair`)."""
    T, C = inst.n_epochs, len(cls)
    need: dict[tuple[object, ...], int] = defaultdict(int)
    need_list: list[int] = []
    for s in required:
        if s.end_epoch <= s.start_epoch + 1 or s.end_epoch > T - 1 or s.start_epoch < 0:
            raise ValueError(f"required sortie {s.start_epoch}..{s.end_epoch} is not a sortie "
                             f"within 0..{T - 1}")
        match = [c for c in range(C) if _flies(cls[c], s)]
        if required_classes is not None and C > 1:
            c_req = int(required_classes[len(need_list)])
            if c_req not in match:
                raise ValueError(f"policy {policy}: a required sortie carrying "
                                 f"{{{', '.join(s.equipment)}}} cannot fly in class {c_req}")
            match = [c_req]
        if len(match) != 1:
            raise ValueError(f"policy {policy}: a required sortie carrying "
                             f"{{{', '.join(s.equipment)}}} matches {len(match)} classes "
                             "(give required_classes)")
        need_list.append(match[0])
        need[(match[0], *path_key(s))] += 1
    base = list(required) + list(sorties) + list(hint)
    paths: list[Sortie] = []
    pcls: list[int] = []
    seen: set[tuple[object, ...]] = set()
    relays: list[Sortie] = []
    relay_path: list[bool] = []
    for c in range(C):
        cand = [s for s in base if _flies(cls[c], s)]
        n_own = len(cand)
        if relay_columns and "radio" in _kit(cls[c]) and \
                (RELAY in cls[c][2] or cls[c][1] is None):
            extra = relay_sorties(inst, cand, _kit(cls[c]))
            relays += extra
            cand += extra
        for j, s in enumerate(cand):
            if s.end_epoch <= s.start_epoch + 1 or s.end_epoch > T - 1 or s.start_epoch < 0:
                continue
            key = (c, *path_key(s))
            if key in seen:
                continue
            seen.add(key)
            relay_path.append(j >= n_own)
            _cov, serves = covers(inst, s)
            paths.append(Sortie(s.start_depot, s.start_epoch, s.end_depot, s.end_epoch, s.path,
                                s.equipment, s.items, serves))
            pcls.append(c)
    keys = [(pcls[i], *path_key(s)) for i, s in enumerate(paths)]
    return Candidates(paths, pcls, keys, need, relays, relay_path)


@dataclass
class RepairModel:
    """The SCIP model of :func:`build_model` and its variables by index (module doc of
    :mod:`formulations.repair` for their meaning)."""

    m: Any
    cls: list[Class]
    cand: Candidates
    watch: StallWatch | None
    x: list[Any]
    u: dict[tuple[int, int], Any] = field(default_factory=dict)
    stay: dict[tuple[int, int, int], Any] = field(default_factory=dict)
    ferry: dict[tuple[int, int, int, int], Any] = field(default_factory=dict)
    mu: dict[tuple[int, int, int, int], Any] = field(default_factory=dict)
    rho: dict[tuple[int, int], Any] = field(default_factory=dict)
    tau_node: dict[tuple[int, int, int], Any] = field(default_factory=dict)
    tau_om: dict[tuple[int, int], Any] = field(default_factory=dict)
    recv: dict[tuple[int, int], Any] = field(default_factory=dict)
    y_terms: dict[tuple[int, int, int], list[Any]] = field(
        default_factory=lambda: defaultdict(list))
    hint_x: dict[str, float] = field(default_factory=dict)

    def add_hint(self) -> None:
        """Give SCIP the hint's ``x`` as a partial solution (SCIP completes it)."""
        if self.hint_x:
            start = self.m.createPartialSol()
            for xi in self.x:
                self.m.setSolVal(start, xi, self.hint_x[xi.name])
            self.m.addSol(start)


def build_model(inst: Instance, n_uavs: int, cls: list[Class], cand: Candidates, *,
                policy: str, optimistic: bool, hint: Sequence[Sortie],
                hint_classes: Sequence[int] | None, floor: tuple[float, float] | None,
                time_limit: float | None, gap: float | None, verbose: bool,
                stall_s: float | None, aggressive_heuristics: bool,
                params: dict[str, Any] | None,
                stop_when: Callable[[float | None], bool] | None = None,
                stop_above: float | None = None,
                on_best: Callable[[float], None] | None = None) -> RepairModel:
    """The repair MILP over ``cand`` (module doc), with the hint's ``x`` recorded (not yet
    given to SCIP: :meth:`RepairModel.add_hint`)."""
    from pyscipopt import Model

    m = Model(f"integer-master-{inst.name}-{n_uavs}")
    configure(m, verbose=verbose, time_limit=time_limit, gap=gap)
    # a plan with θ = 0 is what a search holds before its first real plan: the stall's
    # clock starts at the first plan that cannot have θ = 0 (on sf-small with 3 UAVs at 30 s
    # the concurrent master held J = 0.00025 for its 3 s stall and stopped; now its first plan
    # with θ > 0, J = 0.058, reaches the solve 16-21 s into it)
    watch = None if stall_s is None and stop_when is None and stop_above is None and \
        on_best is None else \
        StallWatch(m, stall_s, stop_when, stall_above=theta_zero_threshold(inst, floor),
                   stop_above=stop_above, on_best=on_best)
    if aggressive_heuristics:
        from pyscipopt import SCIP_PARAMSETTING
        m.setHeuristics(SCIP_PARAMSETTING.AGGRESSIVE)
    # cut rounds at the root took most of the time on pools of ~100 paths, for little bound
    for pname, pval in {**DEFAULT_PARAMS, **(params or {})}.items():  # after the heuristics
        m.setParam(pname, pval)
    x = [m.addVar(name=f"x[{i}]", vtype="I", lb=cand.need.get(cand.keys[i], 0),
                  ub=cls[cand.pcls[i]][3]) for i in range(len(cand.paths))]
    rm = RepairModel(m, cls, cand, watch, x)
    _add_fleet(inst, rm, policy)
    _add_service(inst, rm, optimistic)
    _add_objective(inst, rm, floor)
    if hint:
        _record_hint(rm, hint, hint_classes)
    return rm


def zero_theta_objective(inst: Instance, floor: tuple[float, float] | None) -> float | None:
    """The largest objective a plan with θ = 0 can have in the MILP (:func:`_add_objective`):
    the tie-break ``ε_tb`` (``Σ y`` is at most the needs) plus the floor's lift, at most
    ``level · weight``. None when no window has demand (θ is then 1 in every plan)."""
    if not np.any(np.asarray(inst.window_demand) > 0):
        return None
    return float(inst.tie_break) + (0.0 if floor is None else float(floor[0]) * float(floor[1]))


def theta_zero_threshold(inst: Instance, floor: tuple[float, float] | None) -> float | None:
    """:func:`zero_theta_objective` plus :data:`ZERO_OBJECTIVE_TOL`: a MILP objective above
    it is a plan with θ > 0 (None when every plan has θ = 1)."""
    zero = zero_theta_objective(inst, floor)
    return None if zero is None else zero + ZERO_OBJECTIVE_TOL


def _add_fleet(inst: Instance, rm: RepairModel, policy: str) -> None:
    """The time-space flow of each class between depot epochs, its fleet row, and the
    delivery rows."""
    from pyscipopt import quicksum

    m, cls, x = rm.m, rm.cls, rm.x
    paths, pcls = rm.cand.paths, rm.cand.pcls
    T, C = inst.n_epochs, len(cls)
    depots = [int(b) for b in inst.depots]
    dep = {b: i for i, b in enumerate(depots)}
    nb = len(depots)
    rm.u = u = {(c, b): m.addVar(name=f"u[{c},{b}]", vtype="I", lb=0, ub=cls[c][3])
                for c in range(C) for b in range(nb)}
    rm.stay = stay = {(c, b, k): m.addVar(name=f"I[{c},{b},{k}]", vtype="I", lb=0,
                                          ub=cls[c][3])
                      for c in range(C) for b in range(nb) for k in range(T)}
    ferry = rm.ferry
    for c in range(C):
        w_kit = sum(inst.equipment_weight[e] for e in cls[c][1] or ()) if policy == "fixed" \
            else 0.0
        for b, lb in enumerate(depots):
            for b2, lb2 in enumerate(depots):
                if b != b2 and inst.can_move[lb, lb2] and \
                        inst.move_energy(lb, lb2, w_kit) <= inst.battery + 1e-9:
                    for k in range(T - 1):
                        ferry[c, b, b2, k] = m.addVar(name=f"F[{c},{b},{b2},{k}]", vtype="I",
                                                      lb=0, ub=cls[c][3])
    starts: dict[tuple[int, int, int], list[int]] = defaultdict(list)
    ends: dict[tuple[int, int, int], list[int]] = defaultdict(list)
    for i, s in enumerate(paths):
        starts[pcls[i], dep[s.start_depot], s.start_epoch].append(i)
        ends[pcls[i], dep[s.end_depot], s.end_epoch].append(i)
    f_in: dict[tuple[int, int, int], list[Any]] = defaultdict(list)
    f_out: dict[tuple[int, int, int], list[Any]] = defaultdict(list)
    for (c, b1, b2, k), v in ferry.items():
        f_out[c, b1, k].append(v)
        f_in[c, b2, k + 1].append(v)
    for c in range(C):
        for b in range(nb):
            for k in range(T):
                inflow = [x[i] for i in ends[c, b, k]] + f_in[c, b, k]
                inflow.append(u[c, b] if k == 0 else stay[c, b, k - 1])
                outflow = [x[i] for i in starts[c, b, k]] + f_out[c, b, k] + [stay[c, b, k]]
                m.addCons(quicksum(inflow) == quicksum(outflow), name=f"flow[{c},{b},{k}]")
        m.addCons(quicksum(u[c, b] for b in range(nb)) <= cls[c][3], name=f"fleet[{c}]")
    cov = [covers(inst, s)[0] for s in paths]
    for p in range(inst.n_deliveries):
        m.addCons(quicksum(x[i] for i in range(len(paths)) if p in cov[i]) >= 1,
                  name=f"deliv[{p}]")


def _add_service(inst: Instance, rm: RepairModel, optimistic: bool) -> None:
    """Service μ and radio time ρ per path and airborne epoch, with the exact data flow
    through location nodes or, when ``optimistic``, the optimistic offload rows."""
    from pyscipopt import quicksum

    m, cls, x = rm.m, rm.cls, rm.x
    paths, pcls = rm.cand.paths, rm.cand.pcls
    Z = inst.n_zones
    n = np.asarray(inst.demand)
    qual = np.asarray(inst.quality)
    link = np.asarray(inst.link_rate)
    ground = np.asarray(inst.ground_rate)
    spw = np.asarray(inst.data_per_work)
    L = len(inst.location_names)
    # best outgoing rate per location (receiver gating)
    that = np.maximum(ground, link.max(axis=1) if L else 0.0)

    def cvar(name: str) -> Any:
        return m.addVar(name=name, vtype="C", lb=0.0, ub=None)

    mu, rho, tau_node, tau_om, recv = rm.mu, rm.rho, rm.tau_node, rm.tau_om, rm.recv
    y_terms = rm.y_terms
    at: dict[tuple[int, int], list[int]] = defaultdict(list)   # (l, k) -> paths there
    into: dict[tuple[int, int], list[Any]] = defaultdict(list)
    epoch_data: dict[int, list[Any]] = defaultdict(list)    # optimistic: data made in k
    epoch_cap: dict[int, list[Any]] = defaultdict(list)     # optimistic: ground capacity in k
    loc_data: dict[tuple[int, int], list[Any]] = defaultdict(list)   # made at l without Ω
    receivers: dict[tuple[int, int], list[Any]] = defaultdict(list)  # x of relays at (l, k)
    for i, s in enumerate(paths):
        for k in s.airborne_epochs:
            at[s.location(k), k].append(i)
    for i, s in enumerate(paths):
        radio = "radio" in s.equipment
        camera = "camera" in s.equipment
        allowed = cls[pcls[i]][2]
        for k in s.airborne_epochs:
            l = s.location(k)
            gen = []
            for mi, ok in ((0, radio and "coverage" in allowed),
                           (1, camera and "monitoring" in allowed)):
                if not ok:
                    continue
                for z in range(Z):
                    if qual[l, mi, z] > 0 and n[k, mi, z] > 0:
                        v = cvar(f"mu[{i},{k},{mi},{z}]")
                        mu[i, k, mi, z] = v
                        y_terms[k, mi, z].append(float(qual[l, mi, z]) * v)
                        if spw[mi] > 0:
                            gen.append(float(spw[mi] * qual[l, mi, z]) * v)
            if camera:
                mon = [mu[i, k, 1, z] for z in range(Z) if (i, k, 1, z) in mu]
                if mon:
                    m.addCons(quicksum(mon) <= x[i], name=f"cam[{i},{k}]")
            if not radio:
                if gen:   # no radio: cannot offload, so generate nothing
                    m.addCons(quicksum(gen) <= 0, name=f"nodata[{i},{k}]")
                continue
            r = rho[i, k] = cvar(f"rho[{i},{k}]")
            cov_mu = [mu[i, k, 0, z] for z in range(Z) if (i, k, 0, z) in mu]
            m.addCons(quicksum(cov_mu) + r <= x[i], name=f"radio[{i},{k}]")
            if optimistic:
                if gen:
                    m.addCons(quicksum(gen) <= float(that[l]) * r, name=f"offload[{i},{k}]")
                    epoch_data[k].extend(gen)
                    if ground[l] <= 0:
                        loc_data[l, k].extend(gen)
                if ground[l] > 0:
                    epoch_cap[k].append(float(ground[l]) * (x[i] - quicksum(cov_mu)))
                if RELAY in allowed:
                    receivers[l, k].append(x[i])
                continue
            out, usage = [], []
            for l2 in range(L):
                if link[l, l2] > 0 and at.get((l2, k)) and \
                        any(j != i for j in at[l2, k]):
                    v = tau_node[i, l2, k] = cvar(f"tau[{i},{l2},{k}]")
                    into[l2, k].append(v)
                    out.append(v)
                    usage.append(float(1.0 / link[l, l2]) * v)
            if ground[l] > 0:
                v = tau_om[i, k] = cvar(f"tauO[{i},{k}]")
                out.append(v)
                usage.append(float(1.0 / ground[l]) * v)
            inc = []
            if RELAY in allowed and any(link[l1, l] > 0 for l1 in range(L)):
                v = recv[i, k] = cvar(f"recv[{i},{k}]")
                inc.append(v)
                m.addCons(v <= float(that[l]) * x[i], name=f"gate[{i},{k}]")
            if gen or inc or out:
                m.addCons(quicksum(inc) + quicksum(gen) == quicksum(out), name=f"cons[{i},{k}]")
            if usage:
                m.addCons(quicksum(usage) <= r, name=f"link[{i},{k}]")
    for k, data in epoch_data.items():
        # all data of epoch k reaches Ω in k, through the UAVs that have a ground link there
        m.addCons(quicksum(data) <= quicksum(epoch_cap.get(k, [])), name=f"omega[{k}]")
    for (l, k), data in loc_data.items():
        # without a ground link the data made at l leaves to UAVs at linked locations, each
        # taking at most t̂ of its own location (the exact model's receiver gating)
        cap = [float(that[l2]) * v for l2 in range(L) if link[l, l2] > 0
               for v in receivers.get((l2, k), [])]
        m.addCons(quicksum(data) <= quicksum(cap), name=f"receivers[{l},{k}]")
    for (l2, k), here in at.items():
        snd = into.get((l2, k), [])
        rcv = [recv[j, k] for j in here if (j, k) in recv]
        if snd or rcv:
            m.addCons(quicksum(snd) == quicksum(rcv), name=f"node[{l2},{k}]")


def _add_objective(inst: Instance, rm: RepairModel, floor: tuple[float, float] | None) -> None:
    """The needs, the windows' epigraph of θ and the objective J (plus the floor's lift)."""
    from pyscipopt import quicksum

    m, y_terms = rm.m, rm.y_terms
    H = inst.horizon
    n = np.asarray(inst.demand)
    N = np.asarray(inst.window_demand)
    total = n.sum(axis=(0, 2))
    missions = [mi for mi in range(2) if total[mi] > 0]
    ycost = {mi: inst.tie_break / (len(missions) * total[mi]) for mi in missions}
    for (k, mi, z), terms in y_terms.items():
        m.addCons(quicksum(terms) <= float(n[k, mi, z]), name=f"need[{k},{mi},{z}]")
    theta = m.addVar(name="theta", vtype="C", lb=0.0, ub=1.0)
    pairs = list(zip(*np.nonzero(N > 0)))
    lift = []
    for i_, mi, z in pairs:
        terms = [t for h in range(int(i_), int(i_) + H + 1) for t in y_terms.get((h, mi, z), [])]
        m.addCons(float(N[i_, mi, z]) * theta <= quicksum(terms), name=f"win[{i_},{mi},{z}]")
        if floor is not None:
            w = m.addVar(name=f"lift[{i_},{mi},{z}]", vtype="C", lb=0.0, ub=float(floor[0]))
            m.addCons(float(N[i_, mi, z]) * w <= quicksum(terms), name=f"lift[{i_},{mi},{z}]")
            lift.append(float(floor[1]) / len(pairs) * w)
    if not pairs:
        m.chgVarLb(theta, 1.0)
    m.setObjective(theta + quicksum(ycost[mi] * t for (k, mi, z), terms in y_terms.items()
                                    if mi in ycost for t in terms) + quicksum(lift),
                   sense="maximize")


def _record_hint(rm: RepairModel, hint: Sequence[Sortie],
                 hint_classes: Sequence[int] | None) -> None:
    """The hint's UAVs per path as values of ``x`` (without classes: the first class flying
    the path)."""
    C = len(rm.cls)
    counts: dict[tuple[object, ...], int] = defaultdict(int)
    for j, s in enumerate(hint):
        if hint_classes is not None and C > 1:
            counts[(int(hint_classes[j]), *path_key(s))] += 1
        else:
            counts[path_key(s)] += 1
    # the hint fixes x only; SCIP completes it (service, relay) by a sub-MIP, which it
    # skips by default when most variables are unknown
    rm.m.setParam("heuristics/completesol/maxunknownrate", 1.0)
    for i, key in enumerate(rm.cand.keys):
        v = counts.pop(key, 0) if hint_classes is not None and C > 1 else \
            counts.pop(tuple(key[1:]), 0)
        rm.hint_x[rm.x[i].name] = float(v)


__all__ = ["DEFAULT_PARAMS", "Candidates", "Class", "RepairModel", "build_model", "candidates",
           "classes_of", "covers", "path_key", "relay_sorties", "theta_zero_threshold",
           "zero_theta_objective"]
