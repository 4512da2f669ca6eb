"""The referee: judge a plan against MODEL.md section 3 and compute the metrics of sections 4-5.

:func:`check` re-derives everything from the plan alone (where every UAV is in every epoch, what it
carries, its battery) and reports every violated constraint by its MODEL.md number. It imports no
solver and shares no code with any formulation: only numpy, :class:`instances.Instance` and the
plan types.

Conventions (the per-epoch view of a plan)
------------------------------------------
* Before its first sortie a UAV is at ``schedule.start``, carrying the first sortie's payload; a
  UAV without sorties stays at ``schedule.start`` carrying nothing.
* A sortie occupies epochs ``start_epoch .. end_epoch`` (epochs ``>= T`` are ignored) and carries
  its payload in all of them. Between sorties the UAV stays where the previous sortie landed with
  the previous payload.
* In an epoch where one sortie lands and the next departs, the UAV is at one place and its payload
  for capacity and energy is the departing sortie's (the leg ``k -> k+1`` uses it); the leg
  ``k-1 -> k`` uses the payload of epoch ``k-1`` (MODEL 3.6).
* The schedule's start acts as a landing in epoch 0: a first sortie departing in epoch 0 from
  elsewhere puts the UAV in two places at once (constraint 1). If sorties overlap in time, the
  earlier sortie keeps the epochs both claim (except the later one's from the earlier's landing
  epoch on), and constraint 1 is reported.

Tolerance: ``lhs <= rhs`` holds when ``lhs <= rhs + 1e-6 * max(1, |rhs|)``; an equality holds when
the difference is within ``1e-6 * max(1, |magnitude|)``.

Resolutions of points MODEL.md leaves open
------------------------------------------
* A mission or relay at a depot epoch is reported under constraint 3 (grounded depot epochs),
  not under 8 ("μ = 0 at depots"), so that one fault gives one violation number.
* Under the ``fixed`` policy a class without ``relay`` may still hold a relay fraction μ(relay):
  MODEL 3.12 makes every transmission, a UAV's own data included, use radio time, and MODEL 1 says
  such a class "may still send its own data". What it may not do is *receive* data from other
  UAVs. Coverage or monitoring outside the class's missions must be 0.
* Served work ``y`` uses the μ values as given (no clipping), so the metrics of an infeasible plan
  are what the plan claims.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from instances import MISSIONS, Instance

from .plan import OMEGA, RELAY, SERVICE_MISSIONS, Plan, PlanError

#: Relative tolerance of every comparison.
TOL = 1e-6

#: The constraint labels, in report order, with a short description.
CONSTRAINTS: dict[str, str] = {
    "1": "one location per epoch, moves within V",
    "2": "start and end at a depot",
    "3": "depot epochs are grounded",
    "4": "payload capacity",
    "5": "payload changes only at depots",
    "6": "energy",
    "7": "deliveries",
    "8": "missions need their equipment",
    "9": "time sharing of radio and camera",
    "10": "needs",
    "11": "data flow",
    "12": "relay capacity",
    "domain": "variable domains",
    "policy": "equipment policy",
}
_ORDER = {c: i for i, c in enumerate(CONSTRAINTS)}

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
IntArray = npt.NDArray[np.int64]


def _slack(rhs: Any) -> Any:
    """The tolerance allowed above ``rhs``."""
    return TOL * np.maximum(1.0, np.abs(rhs))


def _exceeds(lhs: Any, rhs: Any) -> Any:
    """True where ``lhs <= rhs`` is violated beyond the tolerance."""
    return lhs > rhs + _slack(rhs)


def _num(x: Any) -> float | None:
    """A JSON-ready float (None for NaN or infinity)."""
    v = float(x)
    return v if math.isfinite(v) else None


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class Violation:
    """One violated constraint.

    Attributes
    ----------
    constraint
        MODEL.md section 3 number (``"1"`` .. ``"12"``), ``"domain"`` or ``"policy"``.
    uav, epoch
        The UAV and epoch concerned, or None when the violation is not tied to one.
    message
        Readable explanation naming locations, zones and deliveries.
    amount, limit
        The offending quantity and the bound it broke (for an equality: the two sides).
    """

    constraint: str
    uav: int | None
    epoch: int | None
    message: str
    amount: float = 0.0
    limit: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        """The violation as a JSON-ready dict."""
        return {
            "constraint": self.constraint,
            "uav": None if self.uav is None else int(self.uav),
            "epoch": None if self.epoch is None else int(self.epoch),
            "message": self.message,
            "amount": _num(self.amount),
            "limit": _num(self.limit),
        }


@dataclass(eq=False)
class CheckReport:
    """Everything :func:`check` found: feasibility, violations and the metrics of MODEL.md 4-5.

    Attributes
    ----------
    feasible
        True when there is no violation.
    violations
        Sorted by constraint, then UAV, then epoch.
    objective
        J = θ + ε_tb · mean_m φ(m).
    theta
        θ = min over missions of σ̄(m); 1.0 when no mission has a (window, zone) pair with
        positive demand.
    sigma_bar, phi
        σ̄(m) and φ(m) per mission name; None when the mission has no pair with demand (σ̄) or
        no demand at all (φ).
    deliveries_served, deliveries_total
        Deliveries some UAV carries at their target within their window, and their number.
    uavs_used, sorties
        UAVs airborne in at least one epoch, and the number of sorties in the plan.
    energy_used, energy_charges
        Total energy of all legs (Wh) and the same in battery charges (divided by E).
    payload
        Mean payload while airborne (non-depot UAV-epochs) as a fraction of C, split into
        ``"radio"``, ``"camera"`` and ``"deliveries"``; 0 when no UAV is ever airborne.
    battery
        β(d, k), the battery on arrival, shape ``(D, T)``.
    served
        y(k, m, z), the served work, shape ``(T, 2, Z)``.
    location
        L(d, k) of the per-epoch view, shape ``(D, T)``.
    satisfaction
        σ(k, m, z) of every window (MODEL 4), shape ``(len(K_eval), 2, Z)``; NaN where the
        window's demand N(k, m, z) is 0 (a pair left out of θ).
    """

    feasible: bool
    violations: list[Violation]
    objective: float
    theta: float
    sigma_bar: dict[str, float | None]
    phi: dict[str, float | None]
    deliveries_served: int
    deliveries_total: int
    uavs_used: int
    sorties: int
    energy_used: float
    energy_charges: float
    payload: dict[str, float]
    battery: FloatArray
    served: FloatArray
    location: IntArray = field(default_factory=lambda: np.zeros((0, 0), dtype=np.int64))
    satisfaction: FloatArray = field(default_factory=lambda: np.zeros((0, 2, 0)))

    @property
    def kinds(self) -> set[str]:
        """The constraint labels that are violated."""
        return {v.constraint for v in self.violations}

    def by_constraint(self) -> dict[str, list[Violation]]:
        """Violations grouped by constraint label, in report order."""
        out: dict[str, list[Violation]] = {}
        for v in self.violations:
            out.setdefault(v.constraint, []).append(v)
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict of the whole report (plain Python types only)."""

        def opt(d: dict[str, float | None]) -> dict[str, float | None]:
            return {k: None if v is None else _num(v) for k, v in d.items()}

        return {
            "feasible": bool(self.feasible),
            "violations": [v.to_dict() for v in self.violations],
            "violation_counts": {k: len(v) for k, v in self.by_constraint().items()},
            "objective": _num(self.objective),
            "theta": _num(self.theta),
            "sigma_bar": opt(self.sigma_bar),
            "phi": opt(self.phi),
            "deliveries_served": int(self.deliveries_served),
            "deliveries_total": int(self.deliveries_total),
            "uavs_used": int(self.uavs_used),
            "sorties": int(self.sorties),
            "energy_used": _num(self.energy_used),
            "energy_charges": _num(self.energy_charges),
            "payload": {k: _num(v) for k, v in self.payload.items()},
            "battery": [[_num(x) for x in row] for row in self.battery],
            "served": [[[_num(x) for x in row] for row in mat] for mat in self.served],
        }

    def summary(self, max_lines: int = 20) -> str:
        """A short readable text: status, metrics, then the violations grouped by constraint.

        Parameters
        ----------
        max_lines
            At most this many violation lines; the rest are counted in a "... and N more" tail.
        """

        def fmt(x: float | None) -> str:
            return "-" if x is None else f"{x:.4f}"

        groups = self.by_constraint()
        if self.feasible:
            status = "FEASIBLE"
        else:
            counts = ", ".join(f"{k}: {len(v)}" for k, v in groups.items())
            status = f"INFEASIBLE ({len(self.violations)} violations; {counts})"
        lines = [
            status,
            f"J = {self.objective:.6f}   theta = {self.theta:.4f}",
            "sigma_bar: " + ", ".join(f"{m} {fmt(v)}" for m, v in self.sigma_bar.items()),
            "phi:       " + ", ".join(f"{m} {fmt(v)}" for m, v in self.phi.items()),
            f"deliveries {self.deliveries_served}/{self.deliveries_total}, UAVs used "
            f"{self.uavs_used}, sorties {self.sorties}",
            f"energy {self.energy_used:.2f} Wh = {self.energy_charges:.3f} charges",
            "payload/C while airborne: "
            + ", ".join(f"{k} {v:.3f}" for k, v in self.payload.items()),
        ]
        shown = 0
        for c, vs in groups.items():
            if shown >= max_lines:
                break
            lines.append(f"[{c}] {CONSTRAINTS.get(c, c)}: {len(vs)}")
            for v in vs:
                if shown >= max_lines:
                    break
                lines.append(f"  - {v.message}")
                shown += 1
        if len(self.violations) > shown:
            lines.append(f"  ... and {len(self.violations) - shown} more")
        return "\n".join(lines)


# --------------------------------------------------------------------------- the view
@dataclass
class _View:
    """The per-epoch view of a plan: location and payload of every UAV in every epoch."""

    loc: IntArray  # (D, T)
    radio: BoolArray  # (D, T)
    camera: BoolArray  # (D, T)
    items: BoolArray  # (D, T, P)
    weight: FloatArray  # (D, T)
    depot: BoolArray  # (D, T): at a depot (grounded)


def _validate(inst: Instance, plan: Plan) -> None:
    """Raise :class:`PlanError` for a plan that does not fit the instance structurally."""
    if plan.instance_hash != inst.content_hash:
        raise PlanError(
            "instance.hash",
            f"plan was made for instance {plan.instance_name!r} with hash {plan.instance_hash}, "
            f"not for {inst.name!r} (hash {inst.content_hash})",
        )
    if plan.policy not in ("flexible", "fixed", "full"):
        raise PlanError("policy", f"unknown policy {plan.policy!r}")
    T, L, P, Z, D = inst.n_epochs, inst.n_locations, inst.n_deliveries, inst.n_zones, plan.n_uavs

    def loc_ok(v: int, f: str) -> None:
        if not 0 <= v < L:
            raise PlanError(f, f"location id {v} outside 0..{L - 1}")

    for d, u in enumerate(plan.uavs):
        loc_ok(u.start, f"uavs[{d}].start")
        for j, s in enumerate(u.sorties):
            f = f"uavs[{d}].sorties[{j}]"
            if not 0 <= s.start_epoch < s.end_epoch <= T:
                raise PlanError(f, f"depart {s.start_epoch} and land {s.end_epoch} are not "
                                f"0 <= depart < land <= {T}")
            if len(s.path) != s.end_epoch - s.start_epoch - 1:
                raise PlanError(f"{f}.path", f"has {len(s.path)} locations, expected "
                                f"{s.end_epoch - s.start_epoch - 1}")
            loc_ok(s.start_depot, f"{f}.from")
            loc_ok(s.end_depot, f"{f}.to")
            for i, v in enumerate(s.path):
                loc_ok(v, f"{f}.path[{i}]")
            for i, p in enumerate(s.items):
                if not 0 <= p < P:
                    raise PlanError(f"{f}.items[{i}]", f"delivery id {p} outside 0..{P - 1}")
            for i, (p, k) in enumerate(s.serves):
                if not 0 <= p < P or not 0 <= k <= T:
                    raise PlanError(f"{f}.serves[{i}]", f"({p}, {k}) is not a delivery id and "
                                    f"an epoch 0..{T}")
    for i, e in enumerate(plan.service):
        f = f"service[{i}]"
        if not 0 <= e.uav < D:
            raise PlanError(f"{f}.uav", f"UAV {e.uav} outside 0..{D - 1}")
        if not 0 <= e.epoch < T:
            raise PlanError(f"{f}.epoch", f"epoch {e.epoch} outside 0..{T - 1}")
        if e.mission not in SERVICE_MISSIONS:
            raise PlanError(f"{f}.mission", f"unknown mission {e.mission!r}")
        if e.mission != RELAY and not 0 <= e.zone < Z:
            raise PlanError(f"{f}.zone", f"zone id {e.zone} outside 0..{Z - 1}")
    for i, t in enumerate(plan.transfers):
        f = f"transfers[{i}]"
        if not 0 <= t.sender < D:
            raise PlanError(f"{f}.from", f"UAV {t.sender} outside 0..{D - 1}")
        if t.receiver != OMEGA and not 0 <= t.receiver < D:
            raise PlanError(f"{f}.to", f"UAV {t.receiver} outside 0..{D - 1} and not Ω")
        if t.receiver == t.sender:
            raise PlanError(f"{f}.to", f"UAV {t.sender} cannot send to itself")
        if not 0 <= t.epoch < T:
            raise PlanError(f"{f}.epoch", f"epoch {t.epoch} outside 0..{T - 1}")


def _view(inst: Instance, plan: Plan, out: list[Violation]) -> _View:
    """Build the per-epoch view; report overlapping sorties (constraint 1) into ``out``."""
    T, P, D = inst.n_epochs, inst.n_deliveries, plan.n_uavs
    names = inst.location_names
    loc = np.zeros((D, T), dtype=np.int64)
    radio = np.zeros((D, T), dtype=bool)
    camera = np.zeros((D, T), dtype=bool)
    items = np.zeros((D, T, P), dtype=bool)
    for d, u in enumerate(plan.uavs):
        loc[d, :] = u.start
        if not u.sorties:
            continue

        def carry(a: int, s_eq: tuple[str, ...], s_items: tuple[int, ...], d: int = d) -> None:
            radio[d, a:] = "radio" in s_eq
            camera[d, a:] = "camera" in s_eq
            items[d, a:, :] = False
            if s_items:
                items[d, a:, list(s_items)] = True

        first = u.sorties[0]
        carry(0, first.equipment, first.items)
        prev_end, prev_loc, prev_what = 0, u.start, "starts"
        for j, s in enumerate(u.sorties):
            k0, k1 = s.start_epoch, s.end_epoch
            if k0 < prev_end:
                out.append(Violation(
                    "1", d, k0,
                    f"UAV {d}: sortie {j} departs from {names[s.start_depot]} in epoch {k0} "
                    f"before sortie {j - 1} lands in epoch {prev_end}: two places at once in "
                    f"epochs {k0}..{min(prev_end, k1, T - 1)}",
                    float(prev_end - k0), 0.0,
                ))
            elif k0 == prev_end and s.start_depot != prev_loc:
                out.append(Violation(
                    "1", d, k0,
                    f"UAV {d} {prev_what} at {names[prev_loc]} in epoch {k0} and sortie {j} "
                    f"departs from {names[s.start_depot]} in the same epoch: two places at once",
                    1.0, 0.0,
                ))
            if k1 <= prev_end and j > 0:
                continue  # entirely inside the previous sortie: the earlier one keeps the epochs
            a = max(k0, prev_end)
            locs = np.array(s.locations(), dtype=np.int64)  # epochs k0 .. k1
            hi = min(k1, T - 1)
            loc[d, a:hi + 1] = locs[a - k0:hi - k0 + 1]
            loc[d, hi + 1:] = s.end_depot
            carry(a, s.equipment, s.items)
            prev_end, prev_loc, prev_what = k1, s.end_depot, f"lands (sortie {j})"
    weight = (
        radio * inst.radio_weight
        + camera * inst.camera_weight
        + (items.astype(np.float64) @ inst.delivery_weight if P else np.zeros((D, T)))
    )
    return _View(loc, radio, camera, items, weight, inst.is_depot[loc])


def _runs(mask: BoolArray) -> list[tuple[int, int]]:
    """Maximal runs ``(first, last)`` of true entries of a 1-d mask."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    ends = np.concatenate([idx[breaks], [idx[-1]]])
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def _span(a: int, b: int) -> str:
    return f"epoch {a}" if a == b else f"epochs {a}..{b}"


# --------------------------------------------------------------------------- checking
def check(instance: Instance, plan: Plan) -> CheckReport:
    """Judge ``plan`` on ``instance``: every violated constraint and the metrics.

    Parameters
    ----------
    instance
        The instance the plan was made for.
    plan
        The plan to judge.

    Returns
    -------
    CheckReport
        Violations by MODEL.md section 3 number (plus ``"domain"`` and ``"policy"``) and the
        metrics of sections 4-5, computed whether or not the plan is feasible. θ is 1.0 when no
        mission has a (window, zone) pair with positive demand (nothing to satisfy); J then is
        ``1 + ε_tb · mean φ`` over the missions with demand (no term if none).

    Raises
    ------
    PlanError
        ``instance.hash`` when the plan was made for another instance; another field when the
        plan does not fit the instance structurally (ids out of range, a path of the wrong
        length, a UAV sending to itself, an unknown policy).
    """
    inst = instance
    _validate(inst, plan)
    out: list[Violation] = []
    view = _view(inst, plan, out)
    mu, relay, tau = _decisions(inst, plan, out)
    out += _domains(inst, mu, relay)
    out += _moves(inst, view)
    out += _ends(inst, view)
    out += _grounded(inst, view, mu, relay, tau)
    out += _capacity(inst, view)
    out += _payload_changes(inst, view)
    energy, beta, energy_used = _energy(inst, view)
    out += energy
    deliveries, served_p = _deliveries(inst, plan, view)
    out += deliveries
    out += _equipment(inst, view, mu, relay)
    out += _time_sharing(mu, relay)
    needs, work, y = _needs(inst, view, mu)
    out += needs
    out += _data_flow(inst, view, work, tau)
    out += _relay_capacity(inst, view, relay, tau)
    out += _policy(plan, view, mu, tau)
    sigma, sigma_bar, phi, theta, objective = _metrics(inst, y)

    out.sort(key=lambda v: (_ORDER.get(v.constraint, len(_ORDER)),
                            -1 if v.uav is None else v.uav, -1 if v.epoch is None else v.epoch))
    air = ~view.depot
    return CheckReport(
        feasible=not out,
        violations=out,
        objective=float(objective),
        theta=float(theta),
        sigma_bar=sigma_bar,
        phi=phi,
        deliveries_served=int(served_p.sum()),
        deliveries_total=inst.n_deliveries,
        uavs_used=int(air.any(axis=1).sum()),
        sorties=sum(len(u.sorties) for u in plan.uavs),
        energy_used=energy_used,
        energy_charges=energy_used / inst.battery,
        payload=_payload_shares(inst, view),
        battery=beta,
        served=y,
        location=view.loc,
        satisfaction=sigma,
    )


def _decisions(inst: Instance, plan: Plan,
               out: list[Violation]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """μ ``(D, T, 2, Z)``, μ(relay) ``(D, T)`` and τ ``(D, D + 1, T)`` (receiver ``D`` is Ω),
    duplicates summed; non-finite values and negative transfers are reported into ``out``."""
    T, Z, D = inst.n_epochs, inst.n_zones, plan.n_uavs
    mu = np.zeros((D, T, 2, Z))
    relay = np.zeros((D, T))
    for e in plan.service:
        v = float(e.value)
        if not math.isfinite(v):
            out.append(Violation("domain", e.uav, e.epoch, f"UAV {e.uav}: μ of {e.mission} in "
                                 f"epoch {e.epoch} is {v}", v, 1.0))
            continue
        if e.mission == RELAY:
            relay[e.uav, e.epoch] += v
        else:
            mu[e.uav, e.epoch, MISSIONS.index(e.mission), e.zone] += v
    tau = np.zeros((D, D + 1, T))
    for t in plan.transfers:
        a = float(t.amount)
        r = D if t.receiver == OMEGA else t.receiver
        rname = "Ω" if t.receiver == OMEGA else f"UAV {t.receiver}"
        if not math.isfinite(a) or a < -TOL:
            out.append(Violation("domain", t.sender, t.epoch, f"UAV {t.sender}: transfer to "
                                 f"{rname} in epoch {t.epoch} has amount {a} < 0", a, 0.0))
            if not math.isfinite(a):
                continue
        tau[t.sender, r, t.epoch] += a
    return mu, relay, tau


def _domains(inst: Instance, mu: FloatArray, relay: FloatArray) -> list[Violation]:
    """μ outside [0, 1] (duplicates summed)."""
    out: list[Violation] = []
    zn = inst.zone_names
    for d, k, m, z in zip(*np.nonzero((mu < -TOL) | (mu > 1 + TOL)), strict=True):
        out.append(Violation("domain", int(d), int(k), f"UAV {d}: μ({MISSIONS[m]}, zone "
                             f"{zn[z]}) = {mu[d, k, m, z]:.6g} in epoch {k} is outside [0, 1]",
                             float(mu[d, k, m, z]), 1.0))
    for d, k in zip(*np.nonzero((relay < -TOL) | (relay > 1 + TOL)), strict=True):
        out.append(Violation("domain", int(d), int(k), f"UAV {d}: μ(relay) = "
                             f"{relay[d, k]:.6g} in epoch {k} is outside [0, 1]",
                             float(relay[d, k]), 1.0))
    return out


def _moves(inst: Instance, view: _View) -> list[Violation]:
    """Constraint 1: each epoch-to-epoch move within V."""
    out: list[Violation] = []
    if inst.n_epochs <= 1:
        return out
    ln, loc = inst.location_names, view.loc
    l1, l2 = loc[:, :-1], loc[:, 1:]
    for d, k in zip(*np.nonzero(~inst.can_move[l1, l2]), strict=True):
        a, b = int(l1[d, k]), int(l2[d, k])
        dist = float(inst.distance[a, b])
        out.append(Violation(
            "1", int(d), int(k) + 1,
            f"UAV {d} moves from {ln[a]} (epoch {k}) to {ln[b]} (epoch {k + 1}): "
            f"{dist:.3f} km > V = {inst.max_move_km:g} km", dist, inst.max_move_km,
        ))
    return out


def _ends(inst: Instance, view: _View) -> list[Violation]:
    """Constraint 2: at a depot in the first and the last epoch."""
    out: list[Violation] = []
    T, ln = inst.n_epochs, inst.location_names
    for k in sorted({0, T - 1}):
        for d in np.flatnonzero(~view.depot[:, k]):
            which = "starts" if k == 0 else "ends"
            out.append(Violation("2", int(d), k, f"UAV {d} {which} the horizon at "
                                 f"{ln[view.loc[d, k]]} (epoch {k}), not at a depot", 1.0, 0.0))
    return out


def _grounded(inst: Instance, view: _View, mu: FloatArray, relay: FloatArray,
              tau: FloatArray) -> list[Violation]:
    """Constraint 3: no mission, relay or transfer in an epoch at a depot."""
    out: list[Violation] = []
    D = view.loc.shape[0]
    ln, zn = inst.location_names, inst.zone_names
    sent, recv = _sent(tau), _received(tau)
    act_mu = (np.abs(mu) > TOL).any(axis=(2, 3)) | (np.abs(relay) > TOL)
    act_tau = (np.abs(tau) > TOL).any(axis=1) | (np.abs(tau[:, :D, :]) > TOL).any(axis=0)
    for d, k in zip(*np.nonzero(view.depot & (act_mu | act_tau)), strict=True):
        what = []
        for m in range(2):
            for z in np.flatnonzero(np.abs(mu[d, k, m]) > TOL):
                what.append(f"{MISSIONS[m]} of {zn[z]} ({mu[d, k, m, z]:.4g})")
        if abs(relay[d, k]) > TOL:
            what.append(f"relay ({relay[d, k]:.4g})")
        if np.abs(tau[d, :, k]).max(initial=0.0) > TOL:
            what.append(f"sends {sent[d, k]:.4g}")
        if np.abs(tau[:D, d, k]).max(initial=0.0) > TOL:
            what.append(f"receives {recv[d, k]:.4g}")
        amount = max(float(np.abs(mu[d, k]).max(initial=0.0)), abs(float(relay[d, k])),
                     float(np.abs(tau[d, :, k]).max(initial=0.0)),
                     float(np.abs(tau[:D, d, k]).max(initial=0.0)))
        out.append(Violation("3", int(d), int(k), f"UAV {d} is grounded at depot "
                             f"{ln[view.loc[d, k]]} in epoch {k} but has " + ", ".join(what),
                             amount, 0.0))
    return out


def _sent(tau: FloatArray) -> FloatArray:
    """``(D, T)``: what each UAV sends, to UAVs and Ω."""
    return tau.sum(axis=1)


def _received(tau: FloatArray) -> FloatArray:
    """``(D, T)``: what each UAV receives from other UAVs."""
    return tau[:, :tau.shape[0], :].sum(axis=0)


def _capacity(inst: Instance, view: _View) -> list[Violation]:
    """Constraint 4: the payload's weight within C (one violation per run of epochs)."""
    out: list[Violation] = []
    C = inst.capacity
    over = _exceeds(view.weight, C)
    for d in range(view.loc.shape[0]):
        for a, b in _runs(over[d]):
            w = float(view.weight[d, a:b + 1].max())
            out.append(Violation("4", d, a, f"UAV {d} carries {w:g} kg > C = {C:g} kg in "
                                 f"{_span(a, b)}", w, C))
    return out


def _payload_changes(inst: Instance, view: _View) -> list[Violation]:
    """Constraint 5: the payload changes only at a depot."""
    out: list[Violation] = []
    if inst.n_epochs <= 1:
        return out
    ln, pn = inst.location_names, inst.delivery_names

    def payload_text(d: int, k: int) -> str:
        parts = [e for e, on in (("radio", view.radio[d, k]), ("camera", view.camera[d, k])) if on]
        parts += [pn[p] for p in np.flatnonzero(view.items[d, k])]
        return "{" + ", ".join(parts) + "}"

    change = (
        (view.radio[:, 1:] != view.radio[:, :-1])
        | (view.camera[:, 1:] != view.camera[:, :-1])
        | (view.items[:, 1:, :] != view.items[:, :-1, :]).any(axis=2)
    )
    for d, k in zip(*np.nonzero(change & ~view.depot[:, 1:]), strict=True):
        k1 = int(k) + 1
        out.append(Violation(
            "5", int(d), k1,
            f"UAV {d} changes its payload at {ln[view.loc[d, k1]]} (not a depot) in epoch {k1}: "
            f"{payload_text(int(d), k1 - 1)} -> {payload_text(int(d), k1)}", 1.0, 0.0,
        ))
    return out


def _energy(inst: Instance, view: _View) -> tuple[list[Violation], FloatArray, float]:
    """Constraint 6: the violations, the battery β ``(D, T)`` and the energy the legs use."""
    out: list[Violation] = []
    T, E, ln = inst.n_epochs, inst.battery, inst.location_names
    loc, dep = view.loc, view.depot
    D = loc.shape[0]
    beta = np.zeros((D, T))
    beta[:, 0] = E
    if T > 1:
        l1, l2 = loc[:, :-1], loc[:, 1:]
        leg = inst.e0[l1, l2] + inst.e1[l1, l2] * view.weight[:, :-1]  # (D, T-1)
    else:
        leg = np.zeros((D, 0))
    for k in range(1, T):
        plus = np.where(dep[:, k - 1], E, beta[:, k - 1])
        beta[:, k] = plus - leg[:, k - 1]
    # β(k) <= β⁺(k-1) - leg with β⁺ = E at a depot: the tolerance is relative to that
    # right-hand side. One violation per battery (the first epoch it is short), since a battery
    # that is short stays short until the next depot.
    short = beta < -TOL * max(1.0, E)
    for d in range(D):
        for kk in np.flatnonzero(short[d]):
            k = int(kk)
            if short[d, k - 1] and not dep[d, k - 1]:
                continue
            out.append(Violation(
                "6", d, k,
                f"UAV {d} runs out of battery arriving at {ln[loc[d, k]]} in epoch {k} (from "
                f"{ln[loc[d, k - 1]]}): the leg needs {leg[d, k - 1]:.4f} Wh, "
                f"{-beta[d, k]:.4f} Wh more than it has", float(-beta[d, k]), 0.0,
            ))
    return out, beta, float(leg.sum())


def _deliveries(inst: Instance, plan: Plan, view: _View) -> tuple[list[Violation], BoolArray]:
    """Constraint 7: the violations and which deliveries are served ``(P,)``.

    A delivery is served when some UAV is at its target carrying it in its window; a sortie's
    ``serves`` claims are checked too."""
    out: list[Violation] = []
    T, P, D = inst.n_epochs, inst.n_deliveries, plan.n_uavs
    ln, pn, loc = inst.location_names, inst.delivery_names, view.loc
    served_p = np.zeros(P, dtype=bool)
    if P and D:
        ks = np.arange(T)
        window = (ks[:, None] >= inst.delivery_start[None, :]) & (
            ks[:, None] <= inst.delivery_end[None, :])  # (T, P)
        there = loc[:, :, None] == inst.delivery_target[None, None, :]  # (D, T, P)
        served_p = (there & view.items & window[None]).any(axis=(0, 1))
    for pu in np.flatnonzero(~served_p):
        out.append(Violation(
            "7", None, None,
            f"delivery {pn[pu]} is not served: no UAV is at {ln[inst.delivery_target[pu]]} "
            f"carrying it in epochs {inst.delivery_start[pu]}..{inst.delivery_end[pu]}", 0.0, 1.0,
        ))
    for d, u in enumerate(plan.uavs):
        for j, s in enumerate(u.sorties):
            for p, k in s.serves:
                why = []
                if not inst.delivery_start[p] <= k <= inst.delivery_end[p]:
                    why.append(f"epoch {k} is outside its window "
                               f"{inst.delivery_start[p]}..{inst.delivery_end[p]}")
                if k >= T:
                    why.append("the epoch is past the horizon")
                else:
                    if loc[d, k] != inst.delivery_target[p]:
                        why.append(f"the UAV is at {ln[loc[d, k]]}, not at "
                                   f"{ln[inst.delivery_target[p]]}")
                    if not view.items[d, k, p]:
                        why.append("the UAV does not carry it")
                if why:
                    out.append(Violation(
                        "7", d, k, f"UAV {d} sortie {j} claims to serve {pn[p]} in epoch {k}, "
                        "but " + " and ".join(why), 0.0, 1.0,
                    ))
    return out, served_p


def _equipment(inst: Instance, view: _View, mu: FloatArray,
               relay: FloatArray) -> list[Violation]:
    """Constraint 8: coverage and relay need a radio, monitoring a camera."""
    out: list[Violation] = []
    zn = inst.zone_names
    need = (
        (0, "coverage", "radio", view.radio),
        (1, "monitoring", "camera", view.camera),
    )
    for m, mname, item, has in need:
        act = mu[:, :, m, :] > TOL
        for d, k in zip(*np.nonzero(act.any(axis=2) & ~has), strict=True):
            zs = ", ".join(zn[z] for z in np.flatnonzero(act[d, k]))
            out.append(Violation("8", int(d), int(k), f"UAV {d} performs {mname} of {zs} in "
                                 f"epoch {k} without a {item}", float(mu[d, k, m].max()), 0.0))
    for d, k in zip(*np.nonzero((relay > TOL) & ~view.radio), strict=True):
        out.append(Violation("8", int(d), int(k), f"UAV {d} relays in epoch {k} without a radio",
                             float(relay[d, k]), 0.0))
    return out


def _time_sharing(mu: FloatArray, relay: FloatArray) -> list[Violation]:
    """Constraint 9: radio time (coverage + relay) and camera time within the epoch."""
    out: list[Violation] = []
    radio_time = mu[:, :, 0, :].sum(axis=2) + relay
    camera_time = mu[:, :, 1, :].sum(axis=2)
    for label, share in (("radio (coverage + relay)", radio_time),
                         ("camera (monitoring)", camera_time)):
        for d, k in zip(*np.nonzero(_exceeds(share, 1.0)), strict=True):
            out.append(Violation("9", int(d), int(k), f"UAV {d} uses its {label} "
                                 f"{share[d, k]:.6g} > 1 of epoch {k}", float(share[d, k]), 1.0))
    return out


def _needs(inst: Instance, view: _View,
           mu: FloatArray) -> tuple[list[Violation], FloatArray, FloatArray]:
    """Constraint 10: the violations, each UAV's work μ·q ``(D, T, 2, Z)`` and the served work
    y ``(T, 2, Z)``."""
    out: list[Violation] = []
    T, Z, zn = inst.n_epochs, inst.n_zones, inst.zone_names
    work = mu * inst.quality[view.loc]
    y = work.sum(axis=0) if view.loc.shape[0] else np.zeros((T, 2, Z))
    for k, m, z in zip(*np.nonzero(_exceeds(y, inst.demand)), strict=True):
        out.append(Violation("10", None, int(k), f"{MISSIONS[m]} of zone {zn[z]} in epoch {k}: "
                             f"served {y[k, m, z]:.6g} > need {inst.demand[k, m, z]:.6g}",
                             float(y[k, m, z]), float(inst.demand[k, m, z])))
    return out, work, y


def _data_flow(inst: Instance, view: _View, work: FloatArray,
               tau: FloatArray) -> list[Violation]:
    """Constraint 11: what a UAV generates and receives in an epoch it sends in that epoch."""
    out: list[Violation] = []
    ln = inst.location_names
    sent, recv = _sent(tau), _received(tau)
    gen = (work * inst.data_per_work[None, None, :, None]).sum(axis=(2, 3))  # (D, T)
    inflow = recv + gen
    diff = inflow - sent
    for d, k in zip(*np.nonzero(np.abs(diff) > _slack(inflow)), strict=True):
        out.append(Violation(
            "11", int(d), int(k),
            f"UAV {d} in epoch {k} at {ln[view.loc[d, k]]}: generates {gen[d, k]:.6g} and "
            f"receives {recv[d, k]:.6g} but sends {sent[d, k]:.6g} (no store-and-forward)",
            float(inflow[d, k]), float(sent[d, k]),
        ))
    return out


def _relay_capacity(inst: Instance, view: _View, relay: FloatArray,
                    tau: FloatArray) -> list[Violation]:
    """Constraint 12: transfers only over links of positive rate, their airtime within the
    sender's relay fraction."""
    out: list[Violation] = []
    ln, loc = inst.location_names, view.loc
    D = loc.shape[0]
    rate = np.concatenate(
        [inst.link_rate[loc[:, None, :], loc[None, :, :]], inst.ground_rate[loc][:, None, :]],
        axis=1,
    )  # (D, D+1, T), same layout as tau
    pos = rate > 0
    usage = np.where(pos, tau / np.where(pos, rate, 1.0), 0.0).sum(axis=1)  # (D, T)
    for d, r, k in zip(*np.nonzero(~pos & (tau > TOL)), strict=True):
        rname = "Ω" if r == D else f"UAV {r} at {ln[loc[r, k]]}"
        out.append(Violation("12", int(d), int(k), f"UAV {d} at {ln[loc[d, k]]} sends "
                             f"{tau[d, r, k]:.6g} to {rname} in epoch {k} over a link of rate 0",
                             float(tau[d, r, k]), 0.0))
    for d, k in zip(*np.nonzero(_exceeds(usage, relay)), strict=True):
        out.append(Violation("12", int(d), int(k), f"UAV {d} at {ln[loc[d, k]]} needs "
                             f"{usage[d, k]:.6g} of epoch {k} to transmit but its relay "
                             f"fraction is {relay[d, k]:.6g}", float(usage[d, k]),
                             float(relay[d, k])))
    return out


def _metrics(inst: Instance, y: FloatArray) -> tuple[
        FloatArray, dict[str, float | None], dict[str, float | None], float, float]:
    """MODEL.md 4-5 from the served work: σ per (window, mission, zone), σ̄ and φ per mission,
    θ and J."""
    Z, T = inst.n_zones, inst.n_epochs
    N = inst.window_demand  # (K, 2, Z)
    cy = np.concatenate([np.zeros((1, 2, Z)), np.cumsum(y, axis=0)])
    ke = np.arange(inst.horizon, T)
    wy = cy[ke + 1] - cy[ke - inst.horizon]
    sigma = np.full(N.shape, np.nan)
    np.divide(wy, N, out=sigma, where=N > 0)
    sigma_bar: dict[str, float | None] = {}
    phi: dict[str, float | None] = {}
    for m, name in enumerate(MISSIONS):
        mask = N[:, m, :] > 0
        sigma_bar[name] = float(sigma[:, m, :][mask].min()) if mask.any() else None
        total = float(inst.demand[:, m, :].sum())
        phi[name] = float(y[:, m, :].sum()) / total if total > 0 else None
    present = [v for v in sigma_bar.values() if v is not None]
    theta = min(present) if present else 1.0
    phis = [v for v in phi.values() if v is not None]
    objective = theta + (inst.tie_break * float(np.mean(phis)) if phis else 0.0)
    return sigma, sigma_bar, phi, theta, objective


def _payload_shares(inst: Instance, view: _View) -> dict[str, float]:
    """The mean share of C that radios, cameras and deliveries take over airborne epochs."""
    air = ~view.depot
    n_air = int(air.sum())
    if not n_air:
        return {"radio": 0.0, "camera": 0.0, "deliveries": 0.0}
    C, P = inst.capacity, inst.n_deliveries
    dw = (view.items.astype(np.float64) @ inst.delivery_weight if P
          else np.zeros(view.loc.shape))
    return {
        "radio": float((view.radio & air).sum()) * inst.radio_weight / C / n_air,
        "camera": float((view.camera & air).sum()) * inst.camera_weight / C / n_air,
        "deliveries": float(dw[air].sum()) / C / n_air,
    }


def _policy(plan: Plan, view: _View, mu: FloatArray, tau: FloatArray) -> list[Violation]:
    """The equipment-policy violations (``full`` and ``fixed``; ``flexible`` has none)."""
    out: list[Violation] = []
    D = plan.n_uavs
    if plan.policy == "full":
        lacking = ~view.depot & ~(view.radio & view.camera)
        for d in range(D):
            for a, b in _runs(lacking[d]):
                missing = [e for e, has in (("radio", view.radio), ("camera", view.camera))
                           if not has[d, a:b + 1].all()]
                out.append(Violation("policy", d, a, f"UAV {d} flies without a "
                                     f"{' and a '.join(missing)} in {_span(a, b)} (policy full "
                                     "needs radio and camera while airborne)", 1.0, 0.0))
    elif plan.policy == "fixed":
        classes = {c.name: c for c in plan.classes}
        for d, u in enumerate(plan.uavs):
            cls = classes.get(u.uav_class) if u.uav_class is not None else None
            if cls is None:
                what = "has no class" if u.uav_class is None else (
                    f"has class {u.uav_class!r}, which the plan does not define")
                out.append(Violation("policy", d, None, f"UAV {d} {what} (policy fixed)",
                                     1.0, 0.0))
                continue
            for j, s in enumerate(u.sorties):
                if tuple(s.equipment) != tuple(cls.equipment):
                    out.append(Violation(
                        "policy", d, s.start_epoch,
                        f"UAV {d} sortie {j} carries {{{', '.join(s.equipment)}}}, class "
                        f"{cls.name!r} has {{{', '.join(cls.equipment)}}} (policy fixed)",
                        1.0, 0.0,
                    ))
            for m, name in enumerate(MISSIONS):
                if name in cls.missions:
                    continue
                for k in np.flatnonzero((mu[d, :, m, :] > TOL).any(axis=1)):
                    out.append(Violation(
                        "policy", d, int(k), f"UAV {d} of class {cls.name!r} performs {name} "
                        f"in epoch {k}, which its class does not do (policy fixed)",
                        float(mu[d, k, m].sum()), 0.0,
                    ))
            if RELAY not in cls.missions:
                for k in np.flatnonzero(tau[:D, d, :].sum(axis=0) > TOL):
                    out.append(Violation(
                        "policy", d, int(k), f"UAV {d} of class {cls.name!r} (no relay) "
                        f"receives {tau[:D, d, k].sum():.6g} from other UAVs in epoch {k} "
                        "(policy fixed)", float(tau[:D, d, k].sum()), 0.0,
                    ))
    return out


__all__ = ["CONSTRAINTS", "TOL", "CheckReport", "Violation", "check"]
