"""The immutable problem data of MODEL.md section 1."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

#: The non-delivery missions, in the order used by every array axis named ``mission``.
MISSIONS: tuple[str, ...] = ("coverage", "monitoring")
COVERAGE, MONITORING = 0, 1

#: The equipment items, in the order used everywhere (bit 0 radio, bit 1 camera).
EQUIPMENT: tuple[str, ...] = ("radio", "camera")

#: Which equipment item each mission needs: r(m, p) of MODEL.md (relay needs the radio).
MISSION_EQUIPMENT: dict[str, str] = {
    "coverage": "radio",
    "monitoring": "camera",
    "relay": "radio",
}

#: Kilometres per degree of latitude, for the km-plane to lat/lon conversion.
KM_PER_DEG_LAT = 111.32

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]


def _frozen(a: npt.ArrayLike, dtype: Any) -> Any:
    arr = np.array(a, dtype=dtype, copy=True)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Instance:
    """One problem instance: space, time, fleet, deliveries, demand, links and energy.

    Everything is indexed by integer ids (locations ``0..L-1``, zones ``0..Z-1``, deliveries
    ``0..P-1``, epochs ``0..T-1``); names are kept only for input and output. The arrays are
    read-only. Build one with :func:`instances.load`, :func:`instances.parse` or the scenario
    generator; the constructor assumes validated data.

    Attributes
    ----------
    name
        Instance name, e.g. ``"sf-small"``.
    n_epochs
        T, the number of epochs.
    epoch_minutes
        Δ, the length of one epoch in minutes.
    horizon
        H, the satisfaction window is the ``H + 1`` epochs ``k - H .. k``.
    tie_break
        ε_tb, the weight of the mean served fraction in J.
    location_names, coords
        Location names and planar coordinates in km, shape ``(L, 2)``.
    depots
        Location ids hosting a depot, sorted.
    zone_names, zone_coords
        Zone names and planar coordinates in km, shape ``(Z, 2)``.
    max_move_km
        V, the largest distance a UAV covers between two consecutive epochs.
    empty_weight, capacity, battery
        W (kg), C (kg) and E (Wh) of every UAV.
    default_uavs
        The fleet size solvers use when none is given.
    radio_weight, camera_weight
        Weights of the equipment items (kg).
    delivery_names, delivery_kinds
        Names and kinds (``"blood"``, ``"medicine"``, ...) of the deliveries.
    delivery_target, delivery_start, delivery_end, delivery_weight
        f(p), a(p), b(p) (inclusive epochs) and w(p) (kg).
    data_per_work
        s(m) for each mission, shape ``(2,)``.
    demand
        n(k, m, z), shape ``(T, 2, Z)``.
    quality
        q(l, m, z), shape ``(L, 2, Z)``.
    link_rate
        t(l1, l2), shape ``(L, L)``: data one UAV at l1 sends to one at l2 in an epoch.
    ground_rate
        t(l, Ω), shape ``(L,)``; 0 where the ground network is down.
    e0, e1
        Energy of one epoch's move (or hover) from l1 to l2 is ``e0 + e1 * load`` Wh, shape
        ``(L, L)``; zero on a depot's diagonal (grounded).
    energy_model
        Where e0 and e1 came from (model name and parameters); provenance only.
    geo_origin
        Latitude and longitude of the km plane's origin.
    description
        Free text, not part of the content hash.
    """

    name: str
    n_epochs: int
    epoch_minutes: float
    horizon: int
    tie_break: float
    location_names: tuple[str, ...]
    coords: FloatArray
    depots: IntArray
    zone_names: tuple[str, ...]
    zone_coords: FloatArray
    max_move_km: float
    empty_weight: float
    capacity: float
    battery: float
    default_uavs: int
    radio_weight: float
    camera_weight: float
    delivery_names: tuple[str, ...]
    delivery_kinds: tuple[str, ...]
    delivery_target: IntArray
    delivery_start: IntArray
    delivery_end: IntArray
    delivery_weight: FloatArray
    data_per_work: FloatArray
    demand: FloatArray
    quality: FloatArray
    link_rate: FloatArray
    ground_rate: FloatArray
    e0: FloatArray
    e1: FloatArray
    energy_model: dict[str, Any] = field(default_factory=lambda: {"model": "tables"})
    geo_origin: tuple[float, float] = (37.708, -122.514)
    description: str = ""

    def __post_init__(self) -> None:
        for name, dtype in (
            ("coords", np.float64),
            ("depots", np.int64),
            ("zone_coords", np.float64),
            ("delivery_target", np.int64),
            ("delivery_start", np.int64),
            ("delivery_end", np.int64),
            ("delivery_weight", np.float64),
            ("data_per_work", np.float64),
            ("demand", np.float64),
            ("quality", np.float64),
            ("link_rate", np.float64),
            ("ground_rate", np.float64),
            ("e0", np.float64),
            ("e1", np.float64),
        ):
            object.__setattr__(self, name, _frozen(getattr(self, name), dtype))
        object.__setattr__(self, "depots", _frozen(np.sort(self.depots), np.int64))

    # ----------------------------------------------------------------- sizes
    @property
    def n_locations(self) -> int:
        """L, the number of locations."""
        return len(self.location_names)

    @property
    def n_zones(self) -> int:
        """Z, the number of zones."""
        return len(self.zone_names)

    @property
    def n_deliveries(self) -> int:
        """P̂, the number of deliveries."""
        return len(self.delivery_names)

    # ------------------------------------------------------------- geometry
    @cached_property
    def distance(self) -> FloatArray:
        """v(l1, l2) in km, Euclidean in the km plane, shape ``(L, L)``."""
        d = np.sqrt(((self.coords[:, None, :] - self.coords[None, :, :]) ** 2).sum(axis=2))
        d.setflags(write=False)
        return d

    @cached_property
    def can_move(self) -> BoolArray:
        """Whether a UAV may go from l1 (epoch k-1) to l2 (epoch k): ``v <= V`` (MODEL 3.1)."""
        m = self.distance <= self.max_move_km + 1e-9
        np.fill_diagonal(m, True)
        m.setflags(write=False)
        return m

    @cached_property
    def is_depot(self) -> BoolArray:
        """Boolean mask over locations, true at depots."""
        m = np.zeros(self.n_locations, dtype=bool)
        m[self.depots] = True
        m.setflags(write=False)
        return m

    @cached_property
    def latlon(self) -> FloatArray:
        """Latitude and longitude of every location, shape ``(L, 2)``."""
        return self._to_latlon(self.coords)

    @cached_property
    def zone_latlon(self) -> FloatArray:
        """Latitude and longitude of every zone, shape ``(Z, 2)``."""
        return self._to_latlon(self.zone_coords)

    def _to_latlon(self, xy: FloatArray) -> FloatArray:
        lat0, lon0 = self.geo_origin
        km_per_deg_lon = KM_PER_DEG_LAT * math.cos(math.radians(lat0))
        out = np.column_stack([lat0 + xy[:, 1] / KM_PER_DEG_LAT, lon0 + xy[:, 0] / km_per_deg_lon])
        out.setflags(write=False)
        return out

    # ---------------------------------------------------------------- energy
    def move_energy(self, l1: int, l2: int, load: float) -> float:
        """Energy (Wh) of the epoch that goes from ``l1`` to ``l2`` carrying ``load`` kg."""
        return float(self.e0[l1, l2] + self.e1[l1, l2] * load)

    @property
    def equipment_weight(self) -> dict[str, float]:
        """Weight of each equipment item by name."""
        return {"radio": self.radio_weight, "camera": self.camera_weight}

    # ------------------------------------------------------------- objective
    @property
    def eval_epochs(self) -> range:
        """K_eval = ``H .. T-1``: the epochs whose full window enters the objective."""
        return range(self.horizon, self.n_epochs)

    @cached_property
    def window_demand(self) -> FloatArray:
        """N(k, m, z) = Σ_{h=k-H..k} n(h, m, z) for k in K_eval, shape ``(len(K_eval), 2, Z)``."""
        c = np.concatenate([np.zeros((1, 2, self.n_zones)), np.cumsum(self.demand, axis=0)])
        ks = np.arange(self.horizon, self.n_epochs)
        out = c[ks + 1] - c[ks - self.horizon]
        out[np.abs(out) < 1e-12] = 0.0
        out.setflags(write=False)
        return out

    # ------------------------------------------------------------------ names
    def location_id(self, name: str) -> int:
        """The id of the location called ``name`` (KeyError if unknown)."""
        return self._location_index[name]

    def zone_id(self, name: str) -> int:
        """The id of the zone called ``name`` (KeyError if unknown)."""
        return self._zone_index[name]

    def delivery_id(self, name: str) -> int:
        """The id of the delivery called ``name`` (KeyError if unknown)."""
        return self._delivery_index[name]

    @cached_property
    def _location_index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.location_names)}

    @cached_property
    def _zone_index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.zone_names)}

    @cached_property
    def _delivery_index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.delivery_names)}

    @cached_property
    def content_hash(self) -> str:
        """SHA-256 (first 16 hex digits) of the canonical content; ignores name and description."""
        from .io import content_hash

        return content_hash(self)

    def __repr__(self) -> str:
        return (
            f"Instance({self.name!r}, L={self.n_locations}, depots={len(self.depots)}, "
            f"Z={self.n_zones}, P={self.n_deliveries}, T={self.n_epochs}, H={self.horizon})"
        )
