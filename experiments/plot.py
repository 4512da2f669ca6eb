"""A picture of a plan: the map and the timeline (``uavdecomp plot INSTANCE PLAN -o FILE``).

**Map** (left): locations (depots as squares), zones coloured by their worst satisfaction over
the windows and missions (grey: no demand), each UAV's sorties in its own colour, deliveries as
crosses labelled with their window. **Timeline** (right): one row per UAV, one column per epoch;
a grounded epoch is pale, an airborne one is drawn in the UAV's colour with the radio time split
into coverage (lower bar) and relay (hatched), the camera time as the upper bar, and the battery
level on arrival as a black line across the row (0 at the bottom, ``E`` at the top).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from formulations.check import CheckReport
from formulations.plan import RELAY, Plan
from instances import Instance

from .satisfaction import worst_zone_satisfaction


def _fractions(inst: Instance, plan: Plan) -> dict[str, np.ndarray]:
    """Per (UAV, epoch): coverage, monitoring and relay time fractions."""
    D, T = plan.n_uavs, inst.n_epochs
    out = {m: np.zeros((D, T)) for m in ("coverage", "monitoring", RELAY)}
    for s in plan.service:
        if 0 <= s.epoch < T:
            out[s.mission][s.uav, s.epoch] += s.value
    return out


def plot_plan(inst: Instance, plan: Plan, report: CheckReport, path: str | Path, *,
              dpi: int = 100, size: tuple[float, float] = (14.0, 6.0)) -> Path:
    """Draw the map and the timeline of ``plan`` into ``path`` (PNG, SVG or PDF by suffix).

    Returns
    -------
    Path
        The file written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    path = Path(path)
    fig, (ax, tl) = plt.subplots(1, 2, figsize=size, dpi=dpi,
                                 gridspec_kw={"width_ratios": [1.0, 1.3]})
    colors = plt.get_cmap("tab10")
    xy, zxy = np.asarray(inst.coords), np.asarray(inst.zone_coords)
    # ---------------------------------------------------------------- map
    worst = worst_zone_satisfaction(inst, report.served)
    has = ~np.isnan(worst)
    ax.scatter(zxy[~has, 0], zxy[~has, 1], s=30, c="lightgrey", marker="o", zorder=1)
    sc = ax.scatter(zxy[has, 0], zxy[has, 1], s=40, c=worst[has], cmap="RdYlGn", vmin=0.0,
                    vmax=1.0, marker="o", zorder=2, edgecolors="k", linewidths=0.3)
    fig.colorbar(sc, ax=ax, fraction=0.04, pad=0.02, label="worst satisfaction of the zone")
    dep = np.asarray(inst.is_depot)
    ax.scatter(xy[~dep, 0], xy[~dep, 1], s=18, c="k", marker=".", zorder=3)
    ax.scatter(xy[dep, 0], xy[dep, 1], s=70, c="k", marker="s", zorder=3, label="depot")
    for d, u in enumerate(plan.uavs):
        for k, s in enumerate(u.sorties):
            pts = xy[list(s.locations())]
            jitter = 0.02 * (d % 5 - 2)   # parallel sorties stay visible
            ax.plot(pts[:, 0] + jitter, pts[:, 1] + jitter, "-", color=colors(d % 10),
                    lw=1.5, alpha=0.8, zorder=4, label=f"UAV {d}" if k == 0 else None)
    for p in range(inst.n_deliveries):
        t = int(inst.delivery_target[p])
        ax.scatter([xy[t, 0]], [xy[t, 1]], marker="x", s=60, c="crimson", zorder=5)
        ax.annotate(f"{inst.delivery_names[p]} [{int(inst.delivery_start[p])},"
                    f"{int(inst.delivery_end[p])}]", xy[t], fontsize=7, color="crimson",
                    xytext=(3, 3), textcoords="offset points")
    ax.set_aspect("equal")
    ax.set_xlabel("km")
    ax.set_ylabel("km")
    ax.set_title(f"{inst.name}: {plan.method or 'plan'} ({plan.policy}), "
                 f"J = {report.objective:.4f}, θ = {report.theta:.4f}")
    if plan.n_uavs <= 12:
        ax.legend(loc="upper left", fontsize=7, ncol=2)
    # ---------------------------------------------------------------- timeline
    T, D = inst.n_epochs, plan.n_uavs
    fr = _fractions(inst, plan)
    loc = np.asarray(report.location) if np.size(report.location) else np.zeros((D, T), int)
    bat = np.asarray(report.battery)
    for d in range(D):
        for k in range(T):
            grounded = bool(inst.is_depot[loc[d, k]]) if loc.size else True
            tl.add_patch(Rectangle((k, d), 1, 1, facecolor="whitesmoke" if grounded else
                                   colors(d % 10), alpha=1.0 if grounded else 0.25,
                                   edgecolor="white", lw=0.5))
            cov, mon, rel = fr["coverage"][d, k], fr["monitoring"][d, k], fr[RELAY][d, k]
            if cov > 0:
                tl.add_patch(Rectangle((k + 0.1, d + 0.1), 0.8 * min(cov, 1.0), 0.3,
                                       facecolor=colors(d % 10), lw=0))
            if rel > 0:
                tl.add_patch(Rectangle((k + 0.1 + 0.8 * min(cov, 1.0), d + 0.1),
                                       0.8 * min(rel, 1.0), 0.3, facecolor="none", hatch="///",
                                       edgecolor=colors(d % 10), lw=0))
            if mon > 0:
                tl.add_patch(Rectangle((k + 0.1, d + 0.55), 0.8 * min(mon, 1.0), 0.3,
                                       facecolor="dimgrey", lw=0))
        if bat.size:
            # the axis runs downwards: a full battery at the top of the row
            tl.plot(np.arange(T) + 0.5, d + 0.95 - 0.9 * bat[d] / inst.battery, "k-", lw=0.8)
    tl.set_xlim(0, T)
    tl.set_ylim(D, 0)
    tl.set_xticks(np.arange(T) + 0.5, [str(k) for k in range(T)], fontsize=7)
    tl.set_yticks(np.arange(D) + 0.5, [f"UAV {d}" for d in range(D)], fontsize=7)
    tl.set_xlabel("epoch")
    tl.set_title("timeline: airborne (coloured), coverage / relay (lower), monitoring (upper), "
                 "battery (line)", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


__all__: list[Any] = ["plot_plan"]
