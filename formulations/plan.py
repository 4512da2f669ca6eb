"""What a plan is (MODEL.md section 2) and its JSON format.

A :class:`Plan` holds, for every UAV, a :class:`UavSchedule`: where the UAV is at epoch 0 and the
sequence of :class:`Sortie` it flies. Mission and relay fractions μ are stored sparsely as
:class:`Service` entries keyed by (UAV, epoch, mission, zone); transfers τ as a sparse list of
:class:`Transfer` per epoch with Ω as the named sink ``"omega"``. Battery levels are not stored:
the checker derives them. The format is documented in ``docs/plan-format.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from instances import EQUIPMENT, InputError, Instance
from instances.jsonfmt import dumps, read_json

FORMAT = "uavdecomp-plan/1"
OMEGA = -1
"""Index that stands for Ω, the ground network, as a transfer's receiver."""
RELAY = "relay"
SERVICE_MISSIONS = ("coverage", "monitoring", RELAY)
POLICIES = ("flexible", "fixed", "full")


class PlanError(InputError):
    """A plan file that cannot be read against its instance (names the field and the reason)."""


def _equipment(items: Any) -> tuple[str, ...]:
    return tuple(e for e in EQUIPMENT if e in set(items))


@dataclass(frozen=True)
class Sortie:
    """One flight: grounded at ``start_depot`` in ``start_epoch``, airborne along ``path``
    in epochs ``start_epoch + 1 .. end_epoch - 1``, grounded at ``end_depot`` in ``end_epoch``.

    Equipment and delivery items are loaded at the start depot and kept for the whole flight
    (MODEL.md 3.5). ``serves`` lists the deliveries the sortie claims, as (delivery, epoch).
    """

    start_depot: int
    start_epoch: int
    end_depot: int
    end_epoch: int
    path: tuple[int, ...]
    equipment: tuple[str, ...] = ()
    items: tuple[int, ...] = ()
    serves: tuple[tuple[int, int], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", tuple(int(v) for v in self.path))
        object.__setattr__(self, "equipment", _equipment(self.equipment))
        object.__setattr__(self, "items", tuple(sorted({int(p) for p in self.items})))
        object.__setattr__(
            self, "serves", tuple(sorted((int(p), int(k)) for p, k in self.serves))
        )

    @property
    def airborne_epochs(self) -> range:
        """The epochs ``start_epoch + 1 .. end_epoch - 1``."""
        return range(self.start_epoch + 1, self.end_epoch)

    def location(self, k: int) -> int:
        """Where the sortie is at epoch ``k`` (``start_epoch <= k <= end_epoch``)."""
        if k <= self.start_epoch:
            return self.start_depot
        if k >= self.end_epoch:
            return self.end_depot
        return self.path[k - self.start_epoch - 1]

    def locations(self) -> tuple[int, ...]:
        """Locations from ``start_epoch`` to ``end_epoch`` inclusive."""
        return (self.start_depot, *self.path, self.end_depot)

    def load(self, inst: Instance) -> float:
        """Payload weight (kg): equipment plus delivery items."""
        w = sum(inst.equipment_weight[e] for e in self.equipment)
        return float(w + sum(inst.delivery_weight[p] for p in self.items))

    def energy(self, inst: Instance) -> float:
        """Energy (Wh) of all legs, the one into the end depot included."""
        locs = self.locations()
        w = self.load(inst)
        return sum(inst.move_energy(a, b, w) for a, b in zip(locs[:-1], locs[1:]))


@dataclass(frozen=True)
class UavSchedule:
    """One UAV's day: its location at epoch 0 and its sorties in time order.

    ``uav_class`` names an entry of :attr:`Plan.classes` under the ``fixed`` policy.
    """

    start: int
    sorties: tuple[Sortie, ...] = ()
    uav_class: str | None = None


@dataclass(frozen=True)
class UavClass:
    """An equipment class of the ``fixed`` policy: its fixed equipment and allowed missions."""

    name: str
    equipment: tuple[str, ...]
    missions: tuple[str, ...] = SERVICE_MISSIONS

    def __post_init__(self) -> None:
        object.__setattr__(self, "equipment", _equipment(self.equipment))
        object.__setattr__(self, "missions", tuple(m for m in SERVICE_MISSIONS
                                                   if m in set(self.missions)))


@dataclass(frozen=True)
class Service:
    """μ(uav, epoch, mission, zone) = ``value``; ``zone`` is -1 for the relay fraction."""

    uav: int
    epoch: int
    mission: str
    zone: int
    value: float


@dataclass(frozen=True)
class Transfer:
    """τ(sender, receiver, epoch) = ``amount``; ``receiver`` is :data:`OMEGA` for Ω."""

    epoch: int
    sender: int
    receiver: int
    amount: float


@dataclass(frozen=True)
class Plan:
    """A complete plan for one instance (MODEL.md section 2).

    Attributes
    ----------
    instance_name, instance_hash
        The instance the plan was made for; the checker refuses another.
    uavs
        One schedule per UAV; the fleet size is ``len(uavs)``.
    service, transfers
        Sparse μ and τ.
    policy
        ``flexible``, ``fixed`` or ``full``; ``classes`` lists the classes of ``fixed``.
    method
        Which method produced the plan (free text, e.g. ``"greedy"``).
    meta
        Free-form information (solver options, timings); not judged.
    """

    instance_name: str
    instance_hash: str
    uavs: tuple[UavSchedule, ...]
    service: tuple[Service, ...] = ()
    transfers: tuple[Transfer, ...] = ()
    policy: str = "flexible"
    classes: tuple[UavClass, ...] = ()
    method: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def n_uavs(self) -> int:
        """The fleet size."""
        return len(self.uavs)

    def sorties(self) -> list[tuple[int, Sortie]]:
        """All sorties as (uav, sortie) pairs."""
        return [(d, s) for d, u in enumerate(self.uavs) for s in u.sorties]

    # ----------------------------------------------------------------- JSON
    def to_dict(self, inst: Instance) -> dict[str, Any]:
        """The plan as a JSON-ready document with names instead of ids."""
        ln, zn, pn = inst.location_names, inst.zone_names, inst.delivery_names
        doc: dict[str, Any] = {
            "format": FORMAT,
            "instance": {"name": self.instance_name, "hash": self.instance_hash},
            "method": self.method,
            "policy": self.policy,
        }
        if self.classes:
            doc["classes"] = [
                {"name": c.name, "equipment": list(c.equipment), "missions": list(c.missions)}
                for c in self.classes
            ]
        doc["uavs"] = []
        for u in self.uavs:
            ud: dict[str, Any] = {"start": ln[u.start]}
            if u.uav_class is not None:
                ud["class"] = u.uav_class
            ud["sorties"] = [
                {
                    "from": ln[s.start_depot],
                    "depart": s.start_epoch,
                    "to": ln[s.end_depot],
                    "land": s.end_epoch,
                    "path": [ln[v] for v in s.path],
                    "equipment": list(s.equipment),
                    "items": [pn[p] for p in s.items],
                    "serves": [{"delivery": pn[p], "epoch": k} for p, k in s.serves],
                }
                for s in u.sorties
            ]
            doc["uavs"].append(ud)
        doc["service"] = [
            {"uav": e.uav, "epoch": e.epoch, "mission": e.mission,
             **({} if e.mission == RELAY else {"zone": zn[e.zone]}), "value": float(e.value)}
            for e in self.service
        ]
        doc["transfers"] = [
            {"epoch": t.epoch, "from": t.sender,
             "to": "omega" if t.receiver == OMEGA else t.receiver, "amount": float(t.amount)}
            for t in self.transfers
        ]
        if self.meta:
            doc["meta"] = self.meta
        return doc

    def dumps(self, inst: Instance) -> str:
        """The plan file's text."""
        return dumps(self.to_dict(inst))

    def save(self, inst: Instance, path: str | Path) -> None:
        """Write the plan to ``path``."""
        Path(path).write_text(self.dumps(inst), encoding="utf-8")


# --------------------------------------------------------------------------- reading
class _Reader:
    """Turns a plan document into a :class:`Plan`, naming the field of the first problem."""

    def __init__(self, inst: Instance, source: str | None) -> None:
        self.inst = inst
        self.src = source

    def fail(self, field: str, reason: str) -> PlanError:
        return PlanError(field, reason, self.src)

    def get(self, d: Any, key: str, field: str, kind: type | tuple[type, ...]) -> Any:
        if not isinstance(d, dict):
            raise self.fail(field, "expected an object")
        if key not in d:
            raise self.fail(f"{field}.{key}" if field else key, "is missing")
        v = d[key]
        if kind is float:
            kind = (int, float)
        if not isinstance(v, kind) or (isinstance(v, bool) and kind is not bool):
            names = kind.__name__ if isinstance(kind, type) else "number"
            raise self.fail(f"{field}.{key}" if field else key, f"expected {names}, got {v!r}")
        return v

    def opt_list(self, d: dict[str, Any], key: str, field: str) -> list[Any]:
        """An optional list field (absent: empty)."""
        v = d.get(key, [])
        if not isinstance(v, list):
            raise self.fail(f"{field}.{key}" if field else key, f"expected a list, got {v!r}")
        return v

    def name(self, value: Any, index: dict[str, int], what: str, field: str) -> int:
        if not isinstance(value, str) or value not in index:
            raise self.fail(field, f"unknown {what} {value!r}")
        return index[value]

    def epoch(self, value: Any, field: str, allow_end: bool = False) -> int:
        T = self.inst.n_epochs
        if not isinstance(value, int) or isinstance(value, bool):
            raise self.fail(field, f"expected an integer epoch, got {value!r}")
        hi = T if allow_end else T - 1
        if not 0 <= value <= hi:
            raise self.fail(field, f"epoch {value} outside 0..{hi}")
        return value

    def number(self, value: Any, field: str) -> float:
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise self.fail(field, f"expected a number, got {value!r}")
        return float(value)

    def _meta(self, doc: dict[str, Any]) -> dict[str, Any]:
        meta = doc.get("meta", {})
        if not isinstance(meta, dict):
            raise self.fail("meta", f"expected an object, got {meta!r}")
        return dict(meta)

    def plan(self, doc: Any) -> Plan:
        inst = self.inst
        if not isinstance(doc, dict):
            raise self.fail("(top level)", "expected a JSON object")
        if doc.get("format") != FORMAT:
            raise self.fail("format", f"expected {FORMAT!r}, got {doc.get('format')!r}")
        meta_inst = self.get(doc, "instance", "", dict)
        h = self.get(meta_inst, "hash", "instance", str)
        if h != inst.content_hash:
            raise self.fail(
                "instance.hash", f"plan was made for instance {meta_inst.get('name')!r} with "
                f"hash {h}, not for {inst.name!r} (hash {inst.content_hash})"
            )
        policy = doc.get("policy", "flexible")
        if policy not in POLICIES:
            raise self.fail("policy", f"unknown policy {policy!r} (one of {', '.join(POLICIES)})")
        classes = []
        for i, c in enumerate(self.opt_list(doc, "classes", "")):
            f = f"classes[{i}]"
            eq = self.get(c, "equipment", f, list)
            for j, e in enumerate(eq):
                if e not in EQUIPMENT:
                    raise self.fail(f"{f}.equipment[{j}]", f"unknown equipment {e!r}")
            ms = c.get("missions", list(SERVICE_MISSIONS))
            if not isinstance(ms, list):
                raise self.fail(f"{f}.missions", f"expected a list, got {ms!r}")
            for j, m in enumerate(ms):
                if m not in SERVICE_MISSIONS:
                    raise self.fail(f"{f}.missions[{j}]", f"unknown mission {m!r}")
            classes.append(UavClass(self.get(c, "name", f, str), tuple(eq), tuple(ms)))
        class_names = {c.name for c in classes}
        loc = {n: i for i, n in enumerate(inst.location_names)}
        dl = {n: i for i, n in enumerate(inst.delivery_names)}
        uavs = []
        for d, u in enumerate(self.get(doc, "uavs", "", list)):
            f = f"uavs[{d}]"
            start = self.name(self.get(u, "start", f, str), loc, "location", f"{f}.start")
            ucls = u.get("class")
            if ucls is not None and (not isinstance(ucls, str) or ucls not in class_names):
                raise self.fail(f"{f}.class", f"unknown class {ucls!r}")
            sorties = []
            for j, s in enumerate(self.get(u, "sorties", f, list)):
                fs = f"{f}.sorties[{j}]"
                k0 = self.epoch(self.get(s, "depart", fs, int), f"{fs}.depart")
                k1 = self.epoch(self.get(s, "land", fs, int), f"{fs}.land", allow_end=True)
                if k1 <= k0:
                    raise self.fail(f"{fs}.land", f"epoch {k1} is not after depart {k0}")
                path = self.get(s, "path", fs, list)
                if len(path) != k1 - k0 - 1:
                    raise self.fail(
                        f"{fs}.path", f"has {len(path)} locations, but depart {k0} and land "
                        f"{k1} need {k1 - k0 - 1} (one per airborne epoch)"
                    )
                eq = self.opt_list(s, "equipment", fs)
                for i, e in enumerate(eq):
                    if e not in EQUIPMENT:
                        raise self.fail(f"{fs}.equipment[{i}]", f"unknown equipment {e!r}")
                serves = []
                for i, sv in enumerate(self.opt_list(s, "serves", fs)):
                    p = self.name(self.get(sv, "delivery", f"{fs}.serves[{i}]", str), dl,
                                  "delivery", f"{fs}.serves[{i}].delivery")
                    serves.append((p, self.epoch(self.get(sv, "epoch", f"{fs}.serves[{i}]", int),
                                                 f"{fs}.serves[{i}].epoch", allow_end=True)))
                sorties.append(Sortie(
                    start_depot=self.name(self.get(s, "from", fs, str), loc, "location",
                                          f"{fs}.from"),
                    start_epoch=k0,
                    end_depot=self.name(self.get(s, "to", fs, str), loc, "location", f"{fs}.to"),
                    end_epoch=k1,
                    path=tuple(self.name(v, loc, "location", f"{fs}.path[{i}]")
                               for i, v in enumerate(path)),
                    equipment=tuple(eq),
                    items=tuple(self.name(v, dl, "delivery", f"{fs}.items[{i}]")
                                for i, v in enumerate(self.opt_list(s, "items", fs))),
                    serves=tuple(serves),
                ))
            uavs.append(UavSchedule(start, tuple(sorties), ucls))
        n_uavs = len(uavs)
        zones = {n: i for i, n in enumerate(inst.zone_names)}
        service = []
        for i, e in enumerate(self.opt_list(doc, "service", "")):
            f = f"service[{i}]"
            d = self.get(e, "uav", f, int)
            if not 0 <= d < n_uavs:
                raise self.fail(f"{f}.uav", f"UAV {d} outside 0..{n_uavs - 1}")
            m = self.get(e, "mission", f, str)
            if m not in SERVICE_MISSIONS:
                raise self.fail(f"{f}.mission", f"unknown mission {m!r}")
            z = -1 if m == RELAY else self.name(self.get(e, "zone", f, str), zones, "zone",
                                               f"{f}.zone")
            service.append(Service(d, self.epoch(self.get(e, "epoch", f, int), f"{f}.epoch"), m, z,
                                   self.number(self.get(e, "value", f, float), f"{f}.value")))
        transfers = []
        for i, t in enumerate(self.opt_list(doc, "transfers", "")):
            f = f"transfers[{i}]"
            a = self.get(t, "from", f, int)
            b = t.get("to") if isinstance(t, dict) and "to" in t else self.get(t, "to", f, str)
            if not 0 <= a < n_uavs:
                raise self.fail(f"{f}.from", f"UAV {a} outside 0..{n_uavs - 1}")
            if b == "omega":
                b = OMEGA
            elif not isinstance(b, int) or isinstance(b, bool) or not 0 <= b < n_uavs:
                raise self.fail(f"{f}.to", f"expected a UAV in 0..{n_uavs - 1} or 'omega', got "
                                f"{b!r}")
            if a == b:
                raise self.fail(f"{f}.to", f"UAV {a} cannot send to itself")
            transfers.append(Transfer(self.epoch(self.get(t, "epoch", f, int), f"{f}.epoch"), a,
                                      b, self.number(self.get(t, "amount", f, float),
                                                     f"{f}.amount")))
        return Plan(
            instance_name=str(meta_inst.get("name", "")),
            instance_hash=h,
            uavs=tuple(uavs),
            service=tuple(service),
            transfers=tuple(transfers),
            policy=policy,
            classes=tuple(classes),
            method=str(doc.get("method", "")),
            meta=self._meta(doc),
        )


def plan_from_dict(doc: Any, inst: Instance, source: str | None = None) -> Plan:
    """Build a :class:`Plan` from a decoded plan document for ``inst``.

    Raises
    ------
    PlanError
        On the first malformed field (unknown name, wrong type, epoch outside the horizon,
        path of the wrong length, plan made for another instance, ...).
    """
    return _Reader(inst, source).plan(doc)


def load_plan(path: str | Path, inst: Instance) -> Plan:
    """Read a plan file for ``inst``."""
    return plan_from_dict(read_json(path, PlanError), inst, str(path))
