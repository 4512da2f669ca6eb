"""The seeded, synthetic SF-like flood scenario of MODEL.md section 6.

``generate("large", seed)`` draws the reference area (40 locations, 50 zones, 20 deliveries,
20 epochs); ``"small"`` is a contiguous sub-area of the same draw (about a third) and ``"micro"``
a still smaller cut, both with their own deliveries. Explicit sizes draw a fresh area. Every
parameter is documented in ``docs/scenario.md`` (which numbers come from the paper, which are
chosen and why).

Determinism across machines: randomness comes only from :class:`random.Random` (Mersenne
Twister, ``random()`` only), arithmetic is plain Python floats with ``math`` functions, and every
number that goes into the file is rounded to :data:`DIGITS` decimals.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .energy import EnergyModel, PaperEnergy
from .errors import InstanceError
from .instance import Instance
from .io import parse, to_dict
from .routes import build_routes

DIGITS = 6


def _r(x: float) -> float:
    return round(float(x), DIGITS) + 0.0


@dataclass(frozen=True)
class ScenarioParams:
    """Everything the generator draws from; the defaults are the reference scenario.

    Paper values: ``epochs`` 20, ``epoch_minutes`` 10, ``horizon`` 10, ``empty_weight`` 4 kg,
    ``capacity`` 2.5 kg, ``battery`` 200 Wh, ``epsilon`` 3.125 Wh/km/kg, radio and camera 1 kg,
    windows 5 (blood) and 10 (medicine) epochs, 40 locations, 50 zones, 20 deliveries, about two
    locations per zone. Everything else is chosen (see ``docs/scenario.md``).
    """

    # space
    cols: int = 8
    rows: int = 5
    spacing_km: float = 1.2
    jitter_km: float = 0.25
    depot_cells: tuple[tuple[int, int], ...] = ((0, 4), (2, 0), (4, 4), (7, 0), (7, 4))
    n_zones: int = 50
    locations_per_zone: int = 2
    max_move_km: float = 1.6
    # flood and networks
    flood_center: tuple[float, float] = (3.5, 2.0)  # in grid cells
    flood_radius_km: float = 2.2
    network_down_km: float = 1.4
    ground_rate: float = 6.0
    link_rate: float = 6.0
    link_range_km: float = 2.6
    # missions
    monitored_zones: int = 8
    coverage_scale: float = 0.3
    coverage_base: float = 0.3
    wave_start: float = 2.0
    wave_speed_km: float = 0.6  # km per epoch
    wave_width: float = 3.0
    data_coverage: float = 1.0
    data_monitoring: float = 2.0
    # time
    epochs: int = 20
    epoch_minutes: float = 10.0
    horizon: int = 10
    # fleet and energy
    empty_weight: float = 4.0
    capacity: float = 2.5
    battery: float = 200.0
    epsilon: float = 3.125
    hover_km: float = 0.8
    radio_weight: float = 1.0
    camera_weight: float = 1.0
    # deliveries
    n_deliveries: int = 20
    pack_weight: float = 0.5
    blood_share: float = 0.5
    blood_window: int = 5
    medicine_window: int = 10
    default_uavs: int = 10
    # geography: the km plane's origin (south-west corner of San Francisco)
    origin_lat: float = 37.708
    origin_lon: float = -122.514
    offset_km: tuple[float, float] = (2.2, 3.6)


@dataclass(frozen=True)
class Cut:
    """A contiguous sub-area: grid columns and rows kept, epochs kept, and its own sizes."""

    cols: tuple[int, int]
    rows: tuple[int, int]
    epochs: tuple[int, int]
    horizon: int
    n_deliveries: int
    default_uavs: int
    depot_cells: tuple[tuple[int, int], ...] | None = None


#: The bundled cuts of the reference draw: ``small`` is the middle third (15 cells of 40),
#: ``micro`` a 6-cell corner of it around one depot with 9 epochs, sized so that the compact
#: MILP proves optimality for 2 and 3 UAVs in about a minute (docs/scenario.md).
CUTS: dict[str, Cut | None] = {
    "large": None,
    "small": Cut(cols=(2, 4), rows=(0, 4), epochs=(0, 20), horizon=10, n_deliveries=8,
                 default_uavs=6),
    "micro": Cut(cols=(2, 3), rows=(0, 2), epochs=(5, 14), horizon=4, n_deliveries=3,
                 default_uavs=3, depot_cells=((2, 0),)),
}
SIZES = tuple(CUTS)
DEFAULT_SEED = 2019


@dataclass
class _Area:
    """A drawn area before deliveries: cells, coordinates, zones and time series."""

    cells: list[tuple[int, int]]
    coords: list[tuple[float, float]]
    depots: list[int]
    zone_coords: list[tuple[float, float]]
    zone_locs: list[list[int]]
    zone_kind: list[bool]  # monitored?
    quality: np.ndarray  # (L, 2, Z)
    demand: np.ndarray  # (T, 2, Z)
    link: np.ndarray
    ground: np.ndarray


def _uniform(rng: random.Random, lo: float, hi: float) -> float:
    return lo + (hi - lo) * rng.random()


def _dist(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def _draw_area(p: ScenarioParams, rng: random.Random) -> _Area:
    cells = [(c, r) for r in range(p.rows) for c in range(p.cols)]
    ox, oy = p.offset_km
    coords = [
        (_r(ox + c * p.spacing_km + _uniform(rng, -p.jitter_km, p.jitter_km)),
         _r(oy + r * p.spacing_km + _uniform(rng, -p.jitter_km, p.jitter_km)))
        for c, r in cells
    ]
    depots = sorted(cells.index(dc) for dc in p.depot_cells)
    fc = (ox + p.flood_center[0] * p.spacing_km, oy + p.flood_center[1] * p.spacing_km)
    width, height = (p.cols - 1) * p.spacing_km, (p.rows - 1) * p.spacing_km
    air = [i for i in range(len(cells)) if i not in depots]
    # Zones: uniform in the area; served from their nearest non-depot locations.
    down = [_dist(xy, fc) <= p.network_down_km for xy in coords]
    if all(down[i] for i in air):
        raise InstanceError("network_down_km", f"{p.network_down_km} km takes the ground "
                            "network down at every non-depot location; make it smaller")
    zone_coords: list[tuple[float, float]] = []
    zone_locs: list[list[int]] = []
    for _ in range(p.n_zones):
        z = (_r(ox + _uniform(rng, -0.3, width + 0.3)), _r(oy + _uniform(rng, -0.3, height + 0.3)))
        by_distance = sorted(air, key=lambda i: (_dist(coords[i], z), i))
        near = by_distance[: p.locations_per_zone]
        if all(down[i] for i in near):
            # Every zone can be served, and its data sent, without relaying: the simple
            # constructive plans (which never relay) then give theta > 0 and calibrate demand.
            near.append(next(i for i in by_distance if not down[i]))
        zone_coords.append(z)
        zone_locs.append(near)
    # Monitored zones: a random subset of the zones in the flooded area.
    flooded = [j for j, z in enumerate(zone_coords) if _dist(z, fc) <= p.flood_radius_km]
    order = sorted(flooded, key=lambda j: rng.random())
    monitored = set(order[: p.monitored_zones])
    zone_kind = [j in monitored for j in range(p.n_zones)]
    L, Z, T = len(cells), p.n_zones, p.epochs
    quality = np.zeros((L, 2, Z))
    for j, z in enumerate(zone_coords):
        for i in zone_locs[j]:
            d = _dist(coords[i], z)
            q = _r(max(0.3, min(1.0, 1.0 - 0.35 * d)))
            quality[i, 0, j] = q
            if zone_kind[j]:
                quality[i, 1, j] = q
    demand = np.zeros((T, 2, Z))
    for j, z in enumerate(zone_coords):
        pop = _uniform(rng, 0.5, 1.5) * p.coverage_scale
        arrival = p.wave_start + _dist(z, fc) / p.wave_speed_km
        for k in range(T):
            bump = math.exp(-(((k - arrival) / p.wave_width) ** 2))
            demand[k, 0, j] = _r(pop * (p.coverage_base + (1 - p.coverage_base) * bump))
            if zone_kind[j]:
                demand[k, 1, j] = 1.0
    link = np.zeros((L, L))
    ground = np.zeros(L)
    for a in range(L):
        ground[a] = 0.0 if down[a] else p.ground_rate
        for b in range(L):
            d = _dist(coords[a], coords[b])
            if d <= p.link_range_km:
                link[a, b] = _r(p.link_rate * (1.0 - 0.5 * d / p.link_range_km))
    return _Area(cells, coords, depots, zone_coords, zone_locs, zone_kind, quality, demand,
                 link, ground)


def _cut_area(area: _Area, cut: Cut) -> _Area:
    (c0, c1), (r0, r1), (k0, k1) = cut.cols, cut.rows, cut.epochs
    keep = [i for i, (c, r) in enumerate(area.cells) if c0 <= c <= c1 and r0 <= r <= r1]
    depots = [keep.index(i) for i in area.depots if i in keep]
    if cut.depot_cells is not None:
        depots = [keep.index(area.cells.index(dc)) for dc in cut.depot_cells]
    # A zone stays when its nearest serving location and one with the ground network up stay;
    # it is then served from the locations of the cut only.
    zkeep = [j for j, locs in enumerate(area.zone_locs)
             if locs[0] in keep and any(i in keep and area.ground[i] > 0 for i in locs)]
    return _Area(
        cells=[area.cells[i] for i in keep],
        coords=[area.coords[i] for i in keep],
        depots=sorted(depots),
        zone_coords=[area.zone_coords[j] for j in zkeep],
        zone_locs=[[keep.index(i) for i in area.zone_locs[j] if i in keep] for j in zkeep],
        zone_kind=[area.zone_kind[j] for j in zkeep],
        quality=area.quality[np.ix_(keep, [0, 1], zkeep)],
        demand=area.demand[k0:k1][:, :, zkeep],
        link=area.link[np.ix_(keep, keep)],
        ground=area.ground[keep],
    )


def _instance(name: str, area: _Area, p: ScenarioParams, T: int, H: int, uavs: int,
              description: str, physics: EnergyModel | None = None) -> Instance:
    L = len(area.cells)
    coords = np.array(area.coords, dtype=float)
    is_depot = np.zeros(L, dtype=bool)
    is_depot[area.depots] = True
    dist = np.array([[_dist(a, b) for b in area.coords] for a in area.coords])
    energy: EnergyModel = physics or PaperEnergy(epsilon=p.epsilon, hover_km=p.hover_km)
    e0, e1 = energy.tables(dist, is_depot, p.empty_weight, p.capacity, p.epoch_minutes)
    if physics is None:
        e0 = np.vectorize(_r)(e0)
        e1 = np.vectorize(_r)(e1)
    else:
        # rounded up, so that the stored tables stay above the exact energy
        e0 = np.ceil(e0 * 10 ** DIGITS) / 10 ** DIGITS
        e1 = np.ceil(e1 * 10 ** DIGITS) / 10 ** DIGITS
    return Instance(
        name=name,
        n_epochs=T,
        epoch_minutes=p.epoch_minutes,
        horizon=H,
        tie_break=1e-3,
        location_names=tuple(
            ("D" if i in area.depots else "L") + f"{c}{r}" for i, (c, r) in enumerate(area.cells)
        ),
        coords=coords,
        depots=np.array(area.depots, dtype=np.int64),
        zone_names=tuple(f"Z{j:02d}" for j in range(len(area.zone_coords))),
        zone_coords=np.array(area.zone_coords, dtype=float).reshape(-1, 2),
        max_move_km=p.max_move_km,
        empty_weight=p.empty_weight,
        capacity=p.capacity,
        battery=p.battery,
        default_uavs=uavs,
        radio_weight=p.radio_weight,
        camera_weight=p.camera_weight,
        delivery_names=(),
        delivery_kinds=(),
        delivery_target=np.zeros(0, dtype=np.int64),
        delivery_start=np.zeros(0, dtype=np.int64),
        delivery_end=np.zeros(0, dtype=np.int64),
        delivery_weight=np.zeros(0),
        data_per_work=np.array([p.data_coverage, p.data_monitoring]),
        demand=area.demand,
        quality=area.quality,
        link_rate=area.link,
        ground_rate=area.ground,
        e0=e0,
        e1=e1,
        energy_model={"model": energy.name, "parameters": energy.parameters()},
        geo_origin=(p.origin_lat, p.origin_lon),
        description=description,
    )


def _with_deliveries(inst: Instance, p: ScenarioParams, n: int, rng: random.Random) -> Instance:
    """Draw ``n`` deliveries whose windows contain the epoch a constructive route is there."""
    air = [i for i in range(inst.n_locations) if not inst.is_depot[i]]
    T = inst.n_epochs
    for _attempt in range(50):
        kinds = ["blood" if rng.random() < p.blood_share else "medicine" for _ in range(n)]
        targets = [air[int(rng.random() * len(air))] for _ in range(n)]
        draft = replace(
            inst,
            delivery_names=tuple(f"P{i:02d}" for i in range(n)),
            delivery_kinds=tuple(kinds),
            delivery_target=np.array(targets, dtype=np.int64),
            delivery_start=np.ones(n, dtype=np.int64),
            delivery_end=np.full(n, T - 2, dtype=np.int64),
            delivery_weight=np.full(n, p.pack_weight),
        )
        routes = build_routes(draft, inst.default_uavs, open_windows=True)
        at = {r.delivery: r.deliver_epoch for r in routes if r.delivery is not None}
        if len(at) < n:
            continue
        start, end = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
        for i in range(n):
            width = p.blood_window if kinds[i] == "blood" else p.medicine_window
            k = int(at[i])  # type: ignore[arg-type]
            a = k - int(rng.random() * width)
            a = max(1, min(a, T - 1 - width))
            # A horizon shorter than the window clips it (the last airborne epoch is T - 2).
            start[i], end[i] = a, min(a + width - 1, T - 2)
        final = replace(draft, delivery_start=start, delivery_end=end)
        served = {r.delivery for r in build_routes(final, inst.default_uavs)}
        if len(served - {None}) == n:
            return final
    raise InstanceError(
        "deliveries", f"could not place {n} deliveries for {inst.default_uavs} UAVs; "
        "use fewer deliveries or more UAVs"
    )


def _fit_to_grid(p: ScenarioParams, given: set[str]) -> ScenarioParams:
    """Check explicit sizes, and scale the reference depots and flood to another grid."""
    ref = ScenarioParams()
    for key, lo in (("cols", 2), ("rows", 2), ("n_zones", 1), ("n_deliveries", 0),
                    ("epochs", 3), ("default_uavs", 1), ("monitored_zones", 0)):
        v = getattr(p, key)
        if not isinstance(v, int) or v < lo:
            raise InstanceError(key, f"expected an integer >= {lo}, got {v!r}")
    if not 0 <= p.horizon <= p.epochs - 1:
        raise InstanceError("horizon", f"H = {p.horizon} leaves no full window in "
                            f"T = {p.epochs}")
    sx, sy = (p.cols - 1) / (ref.cols - 1), (p.rows - 1) / (ref.rows - 1)
    if "depot_cells" not in given:
        cells = sorted({(round(c * sx), round(r * sy)) for c, r in ref.depot_cells})
        p = replace(p, depot_cells=tuple(cells))
    for c, r in p.depot_cells:
        if not (0 <= c < p.cols and 0 <= r < p.rows):
            raise InstanceError("depot_cells", f"cell ({c}, {r}) is outside the "
                                f"{p.cols} x {p.rows} grid")
    if "flood_center" not in given:
        p = replace(p, flood_center=(ref.flood_center[0] * sx, ref.flood_center[1] * sy))
    return p


def generate(
    size: str = "large",
    seed: int = DEFAULT_SEED,
    *,
    params: ScenarioParams | None = None,
    name: str | None = None,
    energy: EnergyModel | None = None,
    **sizes: Any,
) -> Instance:
    """Generate an SF-like flood instance.

    Parameters
    ----------
    size
        ``"large"``, ``"small"`` or ``"micro"`` (the bundled cuts of one draw), or ``"custom"``
        with explicit sizes in ``sizes``.
    seed
        Seed of the draw; the bundled instances use :data:`DEFAULT_SEED`.
    params
        Scenario parameters (defaults: the reference scenario).
    name
        Instance name (default ``sf-<size>``).
    energy
        The energy model of the e0/e1 tables, e.g. :class:`~instances.rotorcraft.RotorcraftEnergy`
        (its tables are rounded up, so they stay conservative); by default the paper's linear
        model with the scenario's ε and hover distance.
    **sizes
        For ``"custom"``: any :class:`ScenarioParams` field, e.g. ``cols``, ``rows``,
        ``n_zones``, ``n_deliveries``, ``epochs``, ``horizon``, ``default_uavs``.

    Raises
    ------
    InstanceError
        For an unknown size or parameter, or when the deliveries cannot be placed.
    """
    p = params or ScenarioParams()
    if size not in CUTS and size != "custom":
        raise InstanceError("size", f"unknown size {size!r} (one of {', '.join(SIZES)}, custom)")
    if sizes:
        if size != "custom":
            raise InstanceError("size", "explicit sizes need size='custom'")
        fields = set(ScenarioParams.__dataclass_fields__)
        for key in sizes:
            if key not in fields:
                raise InstanceError(key, "not a scenario parameter")
        p = replace(p, **sizes)
        p = _fit_to_grid(p, set(sizes))
    if not isinstance(seed, int) or seed < 0:
        raise InstanceError("seed", f"expected a non-negative integer, got {seed!r}")
    rng = random.Random(seed)
    area = _draw_area(p, rng)
    cut = CUTS.get(size)
    label = name or f"sf-{size}"
    if cut is None:
        T, H, n_del, uavs = p.epochs, p.horizon, p.n_deliveries, p.default_uavs
    else:
        area = _cut_area(area, cut)
        T, H, n_del, uavs = cut.epochs[1] - cut.epochs[0], cut.horizon, cut.n_deliveries, \
            cut.default_uavs
    desc = (f"Synthetic SF-like flood scenario, size {size}, seed {seed} "
            f"(uavdecomp generator; see docs/scenario.md)")
    inst = _instance(label, area, p, T, H, uavs, desc, energy)
    inst = _with_deliveries(inst, p, n_del, random.Random(seed * 7919 + len(area.cells)))
    # Through the loader once, so that a generated instance obeys every rule a file must.
    return parse(to_dict(inst))
