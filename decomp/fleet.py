"""What an equipment policy means for the master, and the fleet's plans under it."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

from formulations.plan import SERVICE_MISSIONS, Plan, Sortie, UavClass
from formulations.policy import default_classes
from instances import InputError, Instance

from .pricing.labeling import ALL_EQUIPMENT_SETS

#: Policies column generation supports.
POLICIES = ("flexible", "full", "fixed")


@dataclass(frozen=True)
class Fleet:
    """What the policy means for the master: classes, their sizes, equipment and missions."""

    sizes: list[int]
    equipment_sets: list[list[tuple[str, ...]]]
    ferry_loads: list[float]
    missions: list[tuple[str, ...]] | None
    classes: list[tuple[UavClass, int]] | None


def policy_setup(inst: Instance, n: int, policy: str,
                 classes: Sequence[tuple[UavClass, int]] | None) -> Fleet:
    """The fleet of ``n`` UAVs under ``policy`` (``classes``: the ``fixed`` policy's
    (class, count) pairs, by default the paper's thirds). Raises InputError for an unknown
    policy, classes without ``fixed`` or counts that do not sum to ``n``."""
    if policy not in POLICIES:
        raise InputError("policy", f"unknown policy {policy!r} ({', '.join(POLICIES)})")
    if classes is not None and policy != "fixed":
        raise InputError("classes", "only the fixed policy takes classes")
    if policy == "full":
        # a depot-to-depot hop is never airborne in an epoch, so the policy does not make it
        # carry the kit (the checker agrees): the master's ferry arcs fly empty
        return Fleet([n], [[("radio", "camera")]], [0.0], None, None)
    if policy == "flexible":
        return Fleet([n], [list(ALL_EQUIPMENT_SETS)], [0.0], None, None)
    cl = list(classes) if classes is not None else default_classes(n)
    if sum(c for _, c in cl) != n:
        raise InputError("classes", f"class counts sum to {sum(c for _, c in cl)}, but the "
                         f"fleet has {n} UAVs")
    cl = [(c, k) for c, k in cl if k > 0]
    return Fleet([k for _, k in cl], [[tuple(c.equipment)] for c, _ in cl],
                  [float(sum(inst.equipment_weight[e] for e in c.equipment)) for c, _ in cl],
                  [tuple(c.missions) for c, _ in cl], cl)


def as_fixed(plan: Plan, classes: Sequence[tuple[UavClass, int]]) -> Plan:
    """The constructive plan (radio and camera on every sortie) as a ``fixed`` plan: its flying
    UAVs go to a radio+camera class that does every mission, the idle ones fill the other
    classes; without room for that, the plan is left without classes (the checker rejects it)."""
    both = [(c, k) for c, k in classes if tuple(c.equipment) == ("radio", "camera")
            and set(c.missions) == set(SERVICE_MISSIONS)]
    flying = [d for d, u in enumerate(plan.uavs) if u.sorties]
    names: list[str | None] = [None] * plan.n_uavs
    if both and len(flying) <= both[0][1]:
        slots = [c.name for c, k in classes for _ in range(k if c is not both[0][0]
                                                            else k - len(flying))]
        for d in flying:
            names[d] = both[0][0].name
        for d in (d for d in range(plan.n_uavs) if d not in flying):
            names[d] = slots.pop(0)
    return dataclasses.replace(plan, policy="fixed", classes=tuple(c for c, _ in classes),
                               uavs=tuple(dataclasses.replace(u, uav_class=names[d])
                                          for d, u in enumerate(plan.uavs)))


def both_class_size(classes: Sequence[tuple[UavClass, int]]) -> int:
    """UAVs of the radio+camera class that may do every mission (0 without one)."""
    return next((k for c, k in classes if tuple(c.equipment) == ("radio", "camera")
                 and set(c.missions) == set(SERVICE_MISSIONS)), 0)


def plan_sorties(plan: Plan | None, fleet: Fleet) -> tuple[list[Sortie], list[int]]:
    """The sorties of ``plan`` that fly a path (ferry hops are the master's arcs) and the class
    index of each (0 unless the policy is ``fixed``)."""
    if plan is None:
        return [], []
    by_name = {c.name: i for i, (c, _) in enumerate(fleet.classes or ())}
    pairs = [(s, by_name.get(u.uav_class or "", 0)) for u in plan.uavs for s in u.sorties
             if s.path]
    return [s for s, _ in pairs], [c for _, c in pairs]


__all__ = ["POLICIES", "Fleet", "as_fixed", "both_class_size", "plan_sorties", "policy_setup"]
