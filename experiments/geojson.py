"""A plan as GeoJSON (RFC 7946) for GIS tools: locations, zones, sorties and deliveries with
latitude and longitude (``uavdecomp export INSTANCE PLAN --geojson FILE``)."""

from __future__ import annotations

from typing import Any

from formulations.check import CheckReport
from formulations.plan import Plan
from instances import Instance

from .satisfaction import worst_zone_satisfaction


def _point(lat: float, lon: float) -> dict[str, Any]:
    return {"type": "Point", "coordinates": [float(lon), float(lat)]}


def plan_geojson(inst: Instance, plan: Plan, report: CheckReport) -> dict[str, Any]:
    """A FeatureCollection: one Point per location (``kind`` location or depot) and per zone
    (with its worst satisfaction), one LineString per sortie (UAV, epochs, equipment, packs,
    the path's location names) and one Point per delivery (window, served or not).
    Coordinates are ``[longitude, latitude]`` as RFC 7946 requires."""
    feats: list[dict[str, Any]] = []
    ll = inst.latlon
    for i, name in enumerate(inst.location_names):
        feats.append({"type": "Feature", "geometry": _point(*ll[i]),
                      "properties": {"kind": "depot" if inst.is_depot[i] else "location",
                                     "name": name, "index": i}})
    worst = worst_zone_satisfaction(inst, report.served)
    for j, name in enumerate(inst.zone_names):
        w = worst[j]
        feats.append({"type": "Feature", "geometry": _point(*inst.zone_latlon[j]),
                      "properties": {"kind": "zone", "name": name, "index": j,
                                     "worst_satisfaction": None if w != w else float(w)}})
    for d, u in enumerate(plan.uavs):
        for k, s in enumerate(u.sorties):
            locs = s.locations()
            feats.append({
                "type": "Feature",
                "geometry": {"type": "LineString",
                             "coordinates": [[float(ll[a][1]), float(ll[a][0])] for a in locs]},
                "properties": {"kind": "sortie", "uav": d, "sortie": k,
                               "depart": s.start_epoch, "land": s.end_epoch,
                               "equipment": list(s.equipment),
                               "items": [inst.delivery_names[p] for p in s.items],
                               "path": [inst.location_names[a] for a in locs]}})
    served = {p for u in plan.uavs for s in u.sorties for p, _ in s.serves}
    for p, name in enumerate(inst.delivery_names):
        t = int(inst.delivery_target[p])
        feats.append({"type": "Feature", "geometry": _point(*ll[t]),
                      "properties": {"kind": "delivery", "name": name,
                                     "location": inst.location_names[t],
                                     "window": [int(inst.delivery_start[p]),
                                                int(inst.delivery_end[p])],
                                     "claimed": p in served}})
    return {"type": "FeatureCollection",
            "properties": {"instance": inst.name, "instance_hash": inst.content_hash,
                           "method": plan.method, "policy": plan.policy,
                           "objective": report.objective, "feasible": report.feasible},
            "features": feats}
