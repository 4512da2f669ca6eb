"""Equipment classes of the ``fixed`` policy: parsing ``--classes`` and the paper's default.

A class is an equipment set and, optionally, the missions its UAVs may perform; the syntax is
``EQUIPMENT[:MISSIONS]=COUNT`` joined by commas, with ``+`` between equipment items and ``/``
between missions, e.g. ``radio=2,camera=2,radio+camera=2`` (the paper's thirds for six UAVs) or
``radio:coverage/relay=3,radio+camera:monitoring=3`` (a single-service fleet: coverage UAVs, and
monitoring UAVs that carry a radio only to send their own video).
"""

from __future__ import annotations

from instances import EQUIPMENT, InputError

from .plan import SERVICE_MISSIONS, UavClass

ClassCounts = list[tuple[UavClass, int]]


def default_classes(n_uavs: int) -> ClassCounts:
    """The paper's ``fixed`` fleet: a third radio only, a third camera only, a third both.

    Rounding rule for a fleet that is not a multiple of three, ``n = 3q + r``: every class gets
    ``q`` UAVs, and the ``r`` extra UAVs go first to radio + camera, then to radio (so 4 UAVs
    are radio 1, camera 1, both 2, and 5 UAVs are radio 2, camera 1, both 2). Classes with no UAV
    are left out.
    """
    q, r = divmod(n_uavs, 3)
    counts = {"radio": q + (1 if r >= 2 else 0), "camera": q, "radio+camera": q + (1 if r else 0)}
    return [(UavClass(name, tuple(name.split("+"))), c) for name, c in counts.items() if c > 0]


def parse_classes(text: str, n_uavs: int, field: str = "--classes") -> ClassCounts:
    """Parse ``EQUIPMENT[:MISSIONS]=COUNT,...`` into (class, count) pairs summing to ``n_uavs``.

    Raises
    ------
    InputError
        Naming ``field`` and the part that is wrong.
    """
    out: ClassCounts = []
    seen: set[str] = set()
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        if "=" not in part:
            raise InputError(field, f"{part!r} is not EQUIPMENT[:MISSIONS]=COUNT")
        spec, count_text = part.rsplit("=", 1)
        try:
            count = int(count_text)
        except ValueError:
            raise InputError(field, f"{count_text!r} in {part!r} is not a count") from None
        if count < 0:
            raise InputError(field, f"negative count in {part!r}")
        eq_text, _, mis_text = spec.partition(":")
        equipment = tuple(e.strip() for e in eq_text.split("+") if e.strip())
        for e in equipment:
            if e not in EQUIPMENT:
                raise InputError(field, f"unknown equipment {e!r} in {part!r} "
                                 f"(radio, camera)")
        missions = tuple(m.strip() for m in mis_text.split("/") if m.strip()) or SERVICE_MISSIONS
        for m in missions:
            if m not in SERVICE_MISSIONS:
                raise InputError(field, f"unknown mission {m!r} in {part!r} "
                                 f"({', '.join(SERVICE_MISSIONS)})")
        name = spec.strip() or "none"
        if name in seen:
            raise InputError(field, f"class {name!r} given twice")
        seen.add(name)
        if count:
            out.append((UavClass(name, equipment, missions), count))
    total = sum(c for _, c in out)
    if total != n_uavs:
        raise InputError(field, f"class counts sum to {total}, but the fleet has {n_uavs} UAVs")
    return out
