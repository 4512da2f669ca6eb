"""The simple constructive plan: feasible, not optimal; the ``greedy`` baseline.

Routes come from :func:`instances.routes.build_routes` (radio and camera on every sortie; one
dynamic programme per UAV over epoch x location x energy, weighted towards the lowest windows,
deliveries as bonuses, then one round of re-planning each UAV against the others). Mission
fractions are then set epoch by epoch by water filling: the (mission, zone) whose worst window
containing the epoch is lowest is raised to the level of the next one (steps of at least
:data:`QUANTUM` and at most :data:`TIE_STEP` of μ), within each UAV's radio and camera time, the
zone's need in the epoch, and the radio time needed to send the data straight to Ω; a UAV where
the ground network is down does no mission that generates data (this baseline never relays).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from instances import Instance
from instances.routes import Route, build_routes

from .plan import OMEGA, RELAY, Plan, Service, Sortie, Transfer, UavSchedule

QUANTUM = 0.1
#: Largest step of μ while other pairs are above: ties alternate in steps this small.
TIE_STEP = 0.2
MISSION_NAMES = ("coverage", "monitoring")
FloatArray = npt.NDArray[np.float64]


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
    inst: Instance, k: int, at: list[tuple[int, int]], y: FloatArray
) -> tuple[list[Service], list[Transfer]]:
    """Water filling of epoch ``k`` for the airborne UAVs ``at = [(uav, location)]``.

    ``y`` (served work per epoch, mission, zone) is updated in place. The priority of a
    (mission, zone) is its worst satisfaction over the windows that contain epoch ``k``, so time
    goes where the max-min objective is decided. Each step raises the lowest (mission, zone) up
    to the level of the next one (at least one :data:`QUANTUM` of μ), within the UAV's radio and
    camera time, the need still open in the epoch, and the radio time to send its data to Ω.
    """
    H, T = inst.horizon, inst.n_epochs
    s = inst.data_per_work
    # Candidates (uav, mission, zone) with their quality and radio / camera time per unit of μ.
    cd: list[int] = []
    cm: list[int] = []
    cz: list[int] = []
    cq: list[float] = []
    crc: list[float] = []
    ccc: list[float] = []
    for i, (_d, loc) in enumerate(at):
        up = float(inst.ground_rate[loc])
        for m in (0, 1):
            if s[m] > 0 and up <= 0:
                continue  # its data could not leave: this plan never relays
            for z in np.flatnonzero(inst.quality[loc, m] > 0):
                q = float(inst.quality[loc, m, z])
                off = s[m] * q / up if s[m] > 0 else 0.0
                cd.append(i)
                cm.append(m)
                cz.append(int(z))
                cq.append(q)
                crc.append((1.0 if m == 0 else 0.0) + off)
                ccc.append(0.0 if m == 0 else 1.0)
    if not cd:
        return [], []
    d_ = np.array(cd)
    m_ = np.array(cm)
    z_ = np.array(cz)
    q_ = np.array(cq)
    rc_ = np.array(crc)
    cc_ = np.array(ccc)
    uav_id = np.array([d for d, _ in at])
    wins = np.arange(max(H, k), min(T - 1, k + H) + 1)
    if len(wins):
        N = inst.window_demand[wins - H][:, m_, z_]  # (W, C)
        c = np.concatenate([np.zeros((1, 2, inst.n_zones)), np.cumsum(y, axis=0)])
        base = (c[wins + 1] - c[wins - H])[:, m_, z_] - y[k, m_, z_]  # without epoch k
    else:
        N = np.zeros((0, len(cd)))
        base = np.zeros((0, len(cd)))
    has_win: npt.NDArray[np.bool_] = np.asarray((N > 0).any(axis=0), dtype=bool)
    Nsafe = np.where(N > 0, N, 1.0)
    total = inst.demand.sum(axis=0)
    total = np.where(total > 0, total, 1.0)[m_, z_]
    pair = m_ * inst.n_zones + z_  # candidates of the same (mission, zone) share need and y
    radio = np.ones(len(at))
    camera = np.ones(len(at))
    left = inst.demand[k].copy()
    mu = np.zeros(len(cd))
    yk = y[k, m_, z_].copy()
    frac = y[:, m_, z_].sum(axis=0) / total
    while True:
        room = left[m_, z_] / q_
        room = np.minimum(room, np.where(rc_ > 0, radio[d_] / np.where(rc_ > 0, rc_, 1.0), np.inf))
        room = np.minimum(room, np.where(cc_ > 0, camera[d_] / np.where(cc_ > 0, cc_, 1.0),
                                         np.inf))
        act = room > 1e-9
        if not act.any():
            break
        sig = np.where(N > 0, (base + yk[None]) / Nsafe, np.inf)
        worst = np.where(has_win, sig.min(axis=0) if len(wins) else 1.0, 1.0)
        idx = np.flatnonzero(act)
        # Lowest worst window first; then least served overall, best quality, ids.
        o = np.lexsort((z_[idx], m_[idx], uav_id[d_[idx]], -q_[idx], frac[idx], worst[idx]))
        j = int(idx[o[0]])
        others = idx[pair[idx] != pair[j]]
        step = float(room[j])
        # Raise the pair up to the lowest level among the other pairs (at least one QUANTUM,
        # at most TIE_STEP), so the steps follow the levels rather than fixed small quanta.
        if has_win[j] and len(others):
            level = float(worst[others].min())
            if np.isfinite(level):
                need = np.where(N[:, j] > 0, level * N[:, j] - base[:, j], -np.inf).max()
                step = min(step, max((need - yk[j]) / q_[j], QUANTUM), TIE_STEP)
        mj, zj, i = int(m_[j]), int(z_[j]), int(d_[j])
        same = pair == pair[j]
        yk[same] += step * q_[j]
        frac[same] += step * q_[j] / total[j]
        mu[j] += step
        left[mj, zj] -= step * q_[j]
        y[k, mj, zj] += step * q_[j]
        radio[i] -= step * rc_[j]
        camera[i] -= step * cc_[j]
    services: list[Service] = []
    data = np.zeros(len(at))
    for jj in np.flatnonzero(mu > 1e-12):
        j = int(jj)
        i = int(d_[j])
        services.append(Service(int(uav_id[i]), k, MISSION_NAMES[int(m_[j])], int(z_[j]),
                                float(mu[j])))
        data[i] += s[int(m_[j])] * q_[j] * mu[j]
    services.sort(key=lambda v: (v.uav, v.mission, v.zone))
    transfers = []
    for i, (d, loc) in enumerate(at):
        if data[i] > 0:
            services.append(Service(d, k, RELAY, -1, float(data[i] / inst.ground_rate[loc])))
            transfers.append(Transfer(k, d, OMEGA, float(data[i])))
    return services, transfers


def greedy_plan(inst: Instance, n_uavs: int | None = None, max_airborne: int | None = None
                ) -> Plan:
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
