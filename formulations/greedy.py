"""The simple constructive plan: feasible, not optimal; the ``greedy`` baseline.

Routes come from :func:`instances.routes.build_routes` (radio and camera on every sortie,
deliveries earliest deadline first, roaming for service). Mission fractions are then set epoch by
epoch by water filling: time goes in small quanta to the (mission, zone) whose served fraction of
its total demand is lowest, within each UAV's radio and camera time, the zone's need in the epoch,
and the radio time needed to send the data straight to Ω; a UAV where the ground network is down
does no mission that generates data (this baseline never relays).
"""

from __future__ import annotations

import numpy as np

from instances import Instance
from instances.routes import Route, build_routes

from .plan import OMEGA, RELAY, Plan, Service, Sortie, Transfer, UavSchedule

QUANTUM = 0.05
MISSION_NAMES = ("coverage", "monitoring")


def sorties_from_routes(inst: Instance, routes: list[Route], n_uavs: int) -> list[UavSchedule]:
    """One schedule per UAV from constructive routes (radio and camera on every sortie)."""
    per: list[list[Sortie]] = [[] for _ in range(n_uavs)]
    for r in routes:
        items = () if r.delivery is None else (r.delivery,)
        serves = () if r.delivery is None else ((r.delivery, r.deliver_epoch),)
        per[r.uav].append(Sortie(r.depot_from, r.depart, r.depot_to, r.land, r.path,
                                 ("radio", "camera"), items, serves))  # type: ignore[arg-type]
    out = []
    for d, ss in enumerate(per):
        ss.sort(key=lambda s: s.start_epoch)
        start = ss[0].start_depot if ss else int(inst.depots[d % len(inst.depots)])
        out.append(UavSchedule(start, tuple(ss)))
    return out


def _allocate_epoch(
    inst: Instance, k: int, at: list[tuple[int, int]], y: np.ndarray
) -> tuple[list[Service], list[Transfer]]:
    """Water filling of epoch ``k`` for the airborne UAVs ``at = [(uav, location)]``.

    ``y`` (served work per epoch, mission, zone) is updated in place. The priority of a
    (mission, zone) is its worst satisfaction over the windows that contain epoch ``k``, so time
    goes where the max-min objective is decided.
    """
    H = inst.horizon
    wins = [kk for kk in range(max(H, k), min(inst.n_epochs - 1, k + H) + 1)]
    N = np.stack([inst.window_demand[kk - H] for kk in wins])  # (W, 2, Z)
    base = np.stack([y[kk - H: kk + 1].sum(axis=0) for kk in wins]) - y[k]  # without epoch k
    Nsafe = np.where(N > 0, N, 1.0)
    total = inst.demand.sum(axis=0)
    total = np.where(total > 0, total, 1.0)
    s = inst.data_per_work
    radio = {d: 1.0 for d, _ in at}
    camera = {d: 1.0 for d, _ in at}
    left = inst.demand[k].copy()  # need still open in this epoch, (2, Z)
    mu: dict[tuple[int, int, int], float] = {}
    data = {d: 0.0 for d, _ in at}
    while True:
        best = None
        for d, loc in at:
            up = inst.ground_rate[loc]
            for m in (0, 1):
                zs = np.flatnonzero((inst.quality[loc, m] > 0) & (left[m] > 1e-12))
                for z in zs:
                    q = float(inst.quality[loc, m, z])
                    if s[m] > 0 and up <= 0:
                        continue
                    off = s[m] * q / up if s[m] > 0 else 0.0  # radio time per unit of μ
                    if m == 0:
                        room = radio[d] / (1.0 + off)
                    else:
                        room = min(camera[d], radio[d] / off if off > 0 else np.inf)
                    room = min(room, QUANTUM, left[m, z] / q)
                    if room <= 1e-9:
                        continue
                    sig = (base[:, m, z] + y[k, m, z]) / Nsafe[:, m, z]
                    worst = float(sig[N[:, m, z] > 0].min()) if (N[:, m, z] > 0).any() else 1.0
                    key = (worst, y[:, m, z].sum() / total[m, z], -q, d, m, int(z))
                    if best is None or key < best[0]:
                        best = (key, d, m, int(z), q, off, room)
        if best is None:
            break
        _, d, m, z, q, off, room = best
        mu[(d, m, z)] = mu.get((d, m, z), 0.0) + room
        left[m, z] -= room * q
        y[k, m, z] += room * q
        data[d] += s[m] * q * room
        radio[d] -= room * (off + (1.0 if m == 0 else 0.0))
        if m == 1:
            camera[d] -= room
    services = [Service(d, k, MISSION_NAMES[m], z, v) for (d, m, z), v in sorted(mu.items())]
    transfers = []
    for d, loc in at:
        if data[d] > 0:
            services.append(Service(d, k, RELAY, -1, data[d] / float(inst.ground_rate[loc])))
            transfers.append(Transfer(k, d, OMEGA, data[d]))
    return services, transfers


def greedy_plan(inst: Instance, n_uavs: int | None = None, max_airborne: int = 8) -> Plan:
    """The constructive plan for ``n_uavs`` UAVs (default: the instance's default fleet).

    A delivery the routes could not place is simply absent: the checker then reports it
    (constraint 7), since this baseline proves nothing about infeasibility.
    """
    n = inst.default_uavs if n_uavs is None else n_uavs
    routes = build_routes(inst, n, max_airborne=max_airborne)
    schedules = sorties_from_routes(inst, routes, n)
    y = np.zeros((inst.n_epochs, 2, inst.n_zones))
    services: list[Service] = []
    transfers: list[Transfer] = []
    for k in range(inst.n_epochs):
        at = [(d, s.location(k)) for d, u in enumerate(schedules) for s in u.sorties
              if s.start_epoch < k < s.end_epoch]
        at = [(d, loc) for d, loc in at if not inst.is_depot[loc]]
        sv, tr = _allocate_epoch(inst, k, at, y)
        services += sv
        transfers += tr
    return Plan(
        instance_name=inst.name,
        instance_hash=inst.content_hash,
        uavs=tuple(schedules),
        service=tuple(services),
        transfers=tuple(transfers),
        policy="full",
        method="greedy",
    )
