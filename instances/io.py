"""Load, validate and save instances; the content hash.

The file format is documented in ``docs/instance-format.md`` and its structure in
``instances/schema.json``. Every problem a user can put in a file is answered by one
:class:`InstanceError` whose message names the field and the reason.
"""

from __future__ import annotations

import hashlib
import json
import math
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .energy import PaperEnergy
from .errors import InstanceError
from .instance import MISSIONS, Instance
from .jsonfmt import canonical, dumps, read_json

FORMAT = "uavdecomp-instance/1"
DATA_DIR = Path(__file__).parent / "data"




# --------------------------------------------------------------------------- bundled data
def bundled_names() -> list[str]:
    """Names of the instances shipped with the package (``sf-micro``, ``sf-small``, ...)."""
    return sorted(p.stem for p in DATA_DIR.glob("*.json") if not p.stem.endswith(".plan"))


def resolve(name_or_path: str | Path) -> Path:
    """A path to an instance file from a path or a bundled instance name."""
    p = Path(name_or_path)
    if p.suffix == ".json" or p.exists():
        return p
    cand = DATA_DIR / f"{name_or_path}.json"
    if cand.exists():
        return cand
    known = ", ".join(bundled_names())
    raise InstanceError(
        "instance", f"{name_or_path!r} is neither a file nor a bundled instance ({known})"
    )


# --------------------------------------------------------------------------- loading
def load(name_or_path: str | Path) -> Instance:
    """Load and validate an instance from a JSON file or a bundled name."""
    path = resolve(name_or_path)
    return parse(read_json(path, InstanceError), source=str(path))


@lru_cache(maxsize=1)
def _schema_validator() -> Any:
    import jsonschema

    schema = json.loads(resources.files("instances").joinpath("schema.json").read_text())
    return jsonschema.Draft202012Validator(schema)


def _path_str(path: Any) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _finite_scalars(doc: Any, path: str, source: str | None) -> None:
    """Every number outside the tables must be finite (the schema lets NaN through)."""
    if isinstance(doc, dict):
        for k, v in doc.items():
            _finite_scalars(v, f"{path}.{k}" if path else str(k), source)
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            _finite_scalars(v, f"{path}[{i}]", source)
    elif isinstance(doc, (int, float)) and not isinstance(doc, bool):
        try:
            ok = math.isfinite(float(doc))
        except OverflowError:
            ok = False
        if not ok:
            raise InstanceError(path, f"{doc!r} is not a finite number", source)


def _schema_check(doc: Any, source: str | None) -> None:
    import jsonschema

    errors = list(_schema_validator().iter_errors(doc))
    if not errors:
        return
    err = jsonschema.exceptions.best_match(errors)
    field = _path_str(err.absolute_path)
    reason = err.message
    if err.validator == "required":
        reason = err.message.replace("is a required property", "is missing")
    elif err.validator == "additionalProperties":
        reason = err.message.replace("Additional properties are not allowed", "unknown key")
    elif err.validator == "minimum":
        reason = f"{err.instance!r} is negative" if err.validator_value == 0 else err.message
    raise InstanceError(field, reason, source)


#: The large numeric tables: checked with numpy rather than by the JSON Schema validator,
#: which is slow on them; (section, key) pairs.
_TABLES = (("demand", "coverage"), ("demand", "monitoring"), ("quality", "coverage"),
           ("quality", "monitoring"), ("links", "uav"), ("links", "ground"), ("energy", "e0"),
           ("energy", "e1"))


def _skeleton(doc: Any) -> Any:
    """The document with its numeric tables emptied, for the schema check."""
    if not isinstance(doc, dict):
        return doc
    out = dict(doc)
    for sec, key in _TABLES:
        if isinstance(out.get(sec), dict) and key in out[sec]:
            out[sec] = dict(out[sec])
            out[sec][key] = []
    return out


def _numbers(value: Any, field: str, depth: int, src: str | None) -> np.ndarray:
    """A list (depth 1) or list of lists (depth 2) of non-negative finite numbers."""
    shape = "a list of numbers" if depth == 1 else "a list of lists of numbers"
    rows = [value] if depth == 1 else value
    if not isinstance(value, list) or not all(isinstance(r, list) for r in rows):
        raise InstanceError(field, f"expected {shape}", src)
    for i, r in enumerate(rows):
        for j, v in enumerate(r):
            where = f"{field}[{j}]" if depth == 1 else f"{field}[{i}][{j}]"
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise InstanceError(where, f"{v!r} is not a number", src)
            if isinstance(v, int) and abs(v) > 2**53:
                raise InstanceError(where, f"{v!r} is too large", src)
    if depth == 1:
        arr = np.array(value, dtype=float)
    else:
        width = {len(r) for r in rows}
        arr = np.array(value, dtype=float) if len(width) <= 1 else np.zeros((0, 0))
    bad = np.argwhere(~np.isfinite(arr) | (arr < 0)) if arr.size else np.zeros((0, 2))
    if len(bad):
        idx = "".join(f"[{int(i)}]" for i in bad[0])
        v = float(arr[tuple(bad[0])])
        raise InstanceError(f"{field}{idx}", f"{v!r} is negative" if v < 0 else
                            f"{v!r} is not finite", src)
    return arr


def _matrix(doc: Any, field: str, rows: int, cols: int, rname: str, cname: str, src: Any) -> Any:
    _numbers(doc, field, 2, src)
    arr = doc
    if len(arr) != rows or any(len(r) != cols for r in arr):
        got = f"{len(arr)} rows" if len(arr) != rows else "rows of lengths " + ",".join(
            sorted({str(len(r)) for r in arr})
        )
        raise InstanceError(
            field, f"expected a {rows}x{cols} matrix (one row per {rname}, one column per "
            f"{cname}), got {got}", src
        )
    return np.array(arr, dtype=float).reshape(rows, cols)


def _unique(names: list[str], field: str, src: str | None) -> dict[str, int]:
    index: dict[str, int] = {}
    for i, n in enumerate(names):
        if n in index:
            raise InstanceError(f"{field}[{i}].name", f"duplicate name {n!r}", src)
        index[n] = i
    return index


def parse(doc: Any, source: str | None = None) -> Instance:
    """Validate a decoded instance document and build the :class:`Instance`.

    Raises
    ------
    InstanceError
        On the first problem found, naming the field and the reason.
    """
    src = source
    skeleton = _skeleton(doc)
    _schema_check(skeleton, src)
    _finite_scalars(skeleton, "", src)
    T = doc["epochs"]["count"]
    H = doc["objective"]["horizon"]
    if H > T - 1:
        raise InstanceError("objective.horizon", f"H = {H} leaves no full window in T = {T}", src)

    locs = doc["locations"]
    loc_index = _unique([p["name"] for p in locs], "locations", src)
    L = len(locs)
    zones = doc["zones"]
    _unique([z["name"] for z in zones], "zones", src)
    Z = len(zones)

    depots: list[int] = []
    for i, name in enumerate(doc["depots"]):
        if name not in loc_index:
            raise InstanceError(f"depots[{i}]", f"unknown location {name!r}", src)
        if loc_index[name] in depots:
            raise InstanceError(f"depots[{i}]", f"depot {name!r} listed twice", src)
        depots.append(loc_index[name])

    fleet, equip = doc["fleet"], doc["equipment"]
    C = float(fleet["capacity"])
    radio, camera = float(equip["radio"]), float(equip["camera"])
    if radio + camera > C + 1e-9:
        raise InstanceError(
            "equipment", f"radio and camera weigh {radio + camera} kg together, more than the "
            f"capacity C = {C} kg (the full policy could not fly)", src
        )

    dels = doc["deliveries"]
    _unique([p["name"] for p in dels], "deliveries", src)
    target, start, end, weight = [], [], [], []
    for i, p in enumerate(dels):
        f = f"deliveries[{i}]"
        if p["location"] not in loc_index:
            raise InstanceError(f"{f}.location", f"unknown location {p['location']!r}", src)
        loc = loc_index[p["location"]]
        if loc in depots:
            raise InstanceError(f"{f}.location", f"{p['location']!r} is a depot", src)
        a, b = p["window"]
        if not (0 <= a <= b <= T - 1):
            raise InstanceError(
                f"{f}.window", f"[{a}, {b}] is not inside the horizon 0..{T - 1} with a <= b", src
            )
        w = float(p["weight"])
        if w > C + 1e-9:
            raise InstanceError(f"{f}.weight", f"{w} kg is heavier than the capacity C = {C}", src)
        if w + radio + camera > C + 1e-9:
            raise InstanceError(
                f"{f}.weight", f"{w} kg does not fit beside the radio and camera "
                f"({radio + camera} kg) within C = {C} kg", src
            )
        target.append(loc)
        start.append(a)
        end.append(b)
        weight.append(w)

    demand = np.zeros((T, 2, Z))
    quality = np.zeros((L, 2, Z))
    for m, mission in enumerate(MISSIONS):
        dm = _matrix(doc["demand"][mission], f"demand.{mission}", Z, T, "zone", "epoch", src)
        demand[:, m, :] = dm.T
        qm = _matrix(doc["quality"][mission], f"quality.{mission}", L, Z, "location", "zone", src)
        quality[:, m, :] = qm
    link = _matrix(doc["links"]["uav"], "links.uav", L, L, "location", "location", src)
    ground = _numbers(doc["links"]["ground"], "links.ground", 1, src)
    if len(ground) != L:
        raise InstanceError("links.ground", f"expected {L} values (one per location), got "
                            f"{len(ground)}", src)

    coords = np.array([[p["x"], p["y"]] for p in locs], dtype=float)
    energy = doc["energy"]
    params = dict(energy.get("parameters", {}))
    if "e0" in energy or "e1" in energy:
        if "e0" not in energy or "e1" not in energy:
            raise InstanceError("energy", "give both e0 and e1 tables, or neither", src)
        e0 = _matrix(energy["e0"], "energy.e0", L, L, "location", "location", src)
        e1 = _matrix(energy["e1"], "energy.e1", L, L, "location", "location", src)
    elif energy["model"] == "paper":
        try:
            model = PaperEnergy(**params)
        except TypeError as exc:
            raise InstanceError("energy.parameters", str(exc), src) from None
        for key in ("epsilon", "hover_km"):
            v = getattr(model, key)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not v >= 0:
                raise InstanceError(f"energy.parameters.{key}", f"{v!r} is not a non-negative "
                                    "number", src)
        dist = np.sqrt(((coords[:, None, :] - coords[None, :, :]) ** 2).sum(axis=2))
        mask = np.zeros(L, dtype=bool)
        mask[depots] = True
        e0, e1 = model.tables(dist, mask, float(fleet["empty_weight"]))
        params = model.parameters()
    else:
        raise InstanceError(
            "energy", f"model {energy['model']!r} needs explicit e0 and e1 tables", src
        )
    for d in depots:
        if e0[d, d] != 0 or e1[d, d] != 0:
            raise InstanceError(
                f"energy.e0[{d}][{d}]", f"staying grounded at depot {locs[d]['name']!r} must "
                "cost nothing (e0 = e1 = 0 on a depot's diagonal)", src
            )

    geo = doc.get("geo", {"origin_lat": 37.708, "origin_lon": -122.514})
    return Instance(
        name=doc["name"],
        n_epochs=T,
        epoch_minutes=float(doc["epochs"]["minutes"]),
        horizon=H,
        tie_break=float(doc["objective"].get("tie_break", 1e-3)),
        location_names=tuple(p["name"] for p in locs),
        coords=coords,
        depots=np.array(depots, dtype=np.int64),
        zone_names=tuple(z["name"] for z in zones),
        zone_coords=np.array([[z["x"], z["y"]] for z in zones], dtype=float).reshape(Z, 2),
        max_move_km=float(fleet["max_move_km"]),
        empty_weight=float(fleet["empty_weight"]),
        capacity=C,
        battery=float(fleet["battery"]),
        default_uavs=int(fleet["default_uavs"]),
        radio_weight=radio,
        camera_weight=camera,
        delivery_names=tuple(p["name"] for p in dels),
        delivery_kinds=tuple(p["kind"] for p in dels),
        delivery_target=np.array(target, dtype=np.int64),
        delivery_start=np.array(start, dtype=np.int64),
        delivery_end=np.array(end, dtype=np.int64),
        delivery_weight=np.array(weight, dtype=float),
        data_per_work=np.array(
            [doc["missions"][m]["data_per_work"] for m in MISSIONS], dtype=float
        ),
        demand=demand,
        quality=quality,
        link_rate=link,
        ground_rate=np.array(ground, dtype=float),
        e0=e0,
        e1=e1,
        energy_model={"model": energy["model"], "parameters": params},
        geo_origin=(float(geo["origin_lat"]), float(geo["origin_lon"])),
        description=doc.get("description", ""),
    )


# --------------------------------------------------------------------------- saving
def _floats(a: np.ndarray) -> list[Any]:
    out: list[Any] = a.astype(float).tolist()
    return out


def to_dict(inst: Instance) -> dict[str, Any]:
    """The instance as a JSON-ready document (always with explicit e0/e1 tables)."""
    names = inst.location_names
    doc: dict[str, Any] = {
        "format": FORMAT,
        "name": inst.name,
        "description": inst.description,
        "epochs": {"count": inst.n_epochs, "minutes": inst.epoch_minutes},
        "objective": {"horizon": inst.horizon, "tie_break": inst.tie_break},
        "geo": {"origin_lat": inst.geo_origin[0], "origin_lon": inst.geo_origin[1]},
        "locations": [
            {"name": n, "x": float(x), "y": float(y)} for n, (x, y) in zip(names, inst.coords)
        ],
        "depots": [names[d] for d in inst.depots],
        "zones": [
            {"name": n, "x": float(x), "y": float(y)}
            for n, (x, y) in zip(inst.zone_names, inst.zone_coords)
        ],
        "fleet": {
            "empty_weight": inst.empty_weight,
            "capacity": inst.capacity,
            "battery": inst.battery,
            "max_move_km": inst.max_move_km,
            "default_uavs": inst.default_uavs,
        },
        "equipment": {"radio": inst.radio_weight, "camera": inst.camera_weight},
        "deliveries": [
            {
                "name": inst.delivery_names[p],
                "kind": inst.delivery_kinds[p],
                "location": names[int(inst.delivery_target[p])],
                "window": [int(inst.delivery_start[p]), int(inst.delivery_end[p])],
                "weight": float(inst.delivery_weight[p]),
            }
            for p in range(inst.n_deliveries)
        ],
        "missions": {
            m: {"data_per_work": float(inst.data_per_work[i])} for i, m in enumerate(MISSIONS)
        },
        "demand": {m: _floats(inst.demand[:, i, :].T) for i, m in enumerate(MISSIONS)},
        "quality": {m: _floats(inst.quality[:, i, :]) for i, m in enumerate(MISSIONS)},
        "links": {"uav": _floats(inst.link_rate), "ground": _floats(inst.ground_rate)},
        "energy": {
            "model": inst.energy_model.get("model", "tables"),
            "parameters": dict(inst.energy_model.get("parameters", {})),
            "e0": _floats(inst.e0),
            "e1": _floats(inst.e1),
        },
    }
    return doc


def dumps_instance(inst: Instance) -> str:
    """The instance file's text (deterministic)."""
    return dumps(to_dict(inst))


def save(inst: Instance, path: str | Path) -> None:
    """Write ``inst`` to ``path`` as JSON; ``load(path)`` gives back an equal instance."""
    Path(path).write_text(dumps_instance(inst), encoding="utf-8")


def content_hash(inst: Instance) -> str:
    """SHA-256 (16 hex digits) of the canonical content, without name and description."""
    doc = to_dict(inst)
    doc.pop("name")
    doc.pop("description")
    return hashlib.sha256(canonical(doc).encode()).hexdigest()[:16]
