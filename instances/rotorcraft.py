"""A physics-based energy model for rotary-wing UAVs, producing the e0/e1 tables (MODEL.md 1).

The propulsion power of a rotary-wing UAV flying level at speed ``V`` (Zeng, Xu and Zhang,
"Energy minimization for wireless communication with rotary-wing UAV", IEEE Trans. Wireless
Commun. 18(4), 2019, eq. (12)) is

    P(V) = P0·(1 + 3V²/U_tip²) + Pi·(sqrt(1 + V⁴/(4 v0⁴)) − V²/(2 v0²))^½ + ½·d0·ρ·s·A·V³

with the blade profile power ``P0 = δ/8·ρ·s·A·Ω³·R³``, the tip speed ``U_tip = Ω·R``, and the
induced power and mean induced velocity in hover, here **scaled to the total mass** ``m`` (empty
weight plus payload): ``Pi(m) = (1 + k)·(m g)^{3/2} / sqrt(2ρA)``, ``v0(m) = sqrt(m g / (2ρA))``.
The default parameters are the paper's (its Table I); ``docs/energy.md`` lists them.

A move of ``d`` metres in an epoch of ``Δ`` seconds is flown at the speed that minimises its
energy subject to arriving in time, then the UAV hovers for the rest of the epoch:

    E(V) = P(V)·d/V + P(0)·(Δ − d/V) = P(0)·Δ + d·(P(V) − P(0))/V,   V ≥ d/Δ.

``(P(V) − P(0))/V`` is unimodal in ``V`` (checked by the tests on a dense grid), so the best
speed is ``max(V*(m), d/Δ)`` where ``V*(m)`` minimises it without the time constraint: a small
CasADi NLP solved with IPOPT for each mass (:meth:`RotorcraftEnergy.best_speed`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from .instance import FloatArray

G = 9.81  # m/s²


@dataclass(frozen=True)
class RotorcraftEnergy:
    """The rotary-wing propulsion model (module doc).

    Parameters
    ----------
    profile_drag
        δ, the blade profile drag coefficient.
    air_density
        ρ (kg/m³).
    solidity
        s, total blade area over disc area.
    disc_area
        A (m²).
    blade_speed
        Ω, the blade angular velocity (rad/s).
    rotor_radius
        R (m).
    induced_correction
        k, the incremental correction factor of the induced power.
    fuselage_drag
        d0, the fuselage drag ratio.
    max_speed
        The fastest the UAV may fly (m/s); a move that needs more in one epoch is rejected.
    """

    profile_drag: float = 0.012
    air_density: float = 1.225
    solidity: float = 0.05
    disc_area: float = 0.503
    blade_speed: float = 300.0
    rotor_radius: float = 0.4
    induced_correction: float = 0.1
    fuselage_drag: float = 0.6
    max_speed: float = 30.0

    name = "rotorcraft"

    def __post_init__(self) -> None:
        for k, v in asdict(self).items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{k} must be a positive number, got {v!r}")

    def parameters(self) -> dict[str, float]:
        """The parameters as stored in an instance file."""
        return {k: float(v) for k, v in asdict(self).items()}

    # ------------------------------------------------------------------ power
    @property
    def blade_power(self) -> float:
        """P0 (W)."""
        return (self.profile_drag / 8.0 * self.air_density * self.solidity * self.disc_area
                * self.blade_speed ** 3 * self.rotor_radius ** 3)

    @property
    def tip_speed(self) -> float:
        """U_tip = Ω·R (m/s)."""
        return self.blade_speed * self.rotor_radius

    def induced_power(self, mass: float) -> float:
        """Pi(m), the induced power in hover at total mass ``m`` kg (W)."""
        return ((1.0 + self.induced_correction) * (mass * G) ** 1.5
                / math.sqrt(2.0 * self.air_density * self.disc_area))

    def induced_velocity(self, mass: float) -> float:
        """v0(m), the mean rotor induced velocity in hover (m/s)."""
        return math.sqrt(mass * G / (2.0 * self.air_density * self.disc_area))

    def hover_power(self, mass: float) -> float:
        """P(0) = P0 + Pi(m) (W), the closed form."""
        return self.blade_power + self.induced_power(mass)

    def power(self, speed: Any, mass: float, lib: Any = np) -> Any:
        """P(V) at total mass ``mass`` (W); ``lib`` is numpy or casadi (symbolic ``speed``)."""
        p0, u = self.blade_power, self.tip_speed
        pi, v0 = self.induced_power(mass), self.induced_velocity(mass)
        v2 = speed * speed
        induced = pi * lib.sqrt(lib.sqrt(1.0 + v2 * v2 / (4.0 * v0 ** 4)) - v2 / (2.0 * v0 ** 2))
        parasite = 0.5 * self.fuselage_drag * self.air_density * self.solidity * self.disc_area
        return p0 * (1.0 + 3.0 * v2 / u ** 2) + induced + parasite * v2 * speed

    # ------------------------------------------------------------------ speed and energy
    def best_speed(self, mass: float) -> float:
        """V*(m): the speed minimising the energy per metre above hovering,
        ``(P(V) − P(0))/V``, by IPOPT through CasADi (cached per mass)."""
        return _best_speed(self, round(float(mass), 12))

    def move_energy(self, distance_km: float, mass: float, epoch_s: float) -> float:
        """Energy (Wh) of one epoch that moves ``distance_km`` (0: hovering) at total mass
        ``mass`` kg: flown at ``max(V*(m), d/Δ)``, hovering for the rest of the epoch.

        Raises
        ------
        ValueError
            The move needs more than :attr:`max_speed`.
        """
        d = 1000.0 * float(distance_km)
        ph = self.hover_power(mass)
        if d <= 0.0:
            return ph * epoch_s / 3600.0
        need = d / epoch_s
        if need > self.max_speed * (1 + 1e-12):
            raise ValueError(f"a move of {distance_km:g} km in {epoch_s:g} s needs "
                             f"{need:.2f} m/s, above the maximum speed {self.max_speed:g} m/s")
        v = max(self.best_speed(mass), need)
        return float(ph * epoch_s + d * (float(self.power(v, mass)) - ph) / v) / 3600.0

    # ------------------------------------------------------------------ tables
    def tables(self, distance: FloatArray, is_depot: np.ndarray, empty_weight: float,
               capacity: float = 0.0, epoch_minutes: float = 10.0
               ) -> tuple[FloatArray, FloatArray]:
        """Conservative affine tables ``(e0, e1)`` (:meth:`bounded_tables`)."""
        e0, e1, _ = self.bounded_tables(distance, is_depot, empty_weight, capacity, epoch_minutes)
        return e0, e1

    def bounded_tables(self, distance: FloatArray, is_depot: np.ndarray, empty_weight: float,
                       capacity: float, epoch_minutes: float, samples: int = 51
                       ) -> tuple[FloatArray, FloatArray, dict[str, float]]:
        """Conservative affine tables ``(e0, e1)`` and a report of how conservative they are.

        For every move, the exact energy ``e(w)`` of :meth:`move_energy` at load ``w`` is
        sampled on ``samples`` points of ``[0, C]``. Where it is convex there (second differences
        ≥ 0), the secant through ``w = 0`` and ``w = C`` lies above it on the whole interval;
        otherwise the tables hold the tightest affine function above every sample (a small LP).
        Staying grounded at a depot costs nothing.

        Returns
        -------
        e0, e1
            ``(L, L)`` tables in Wh and Wh/kg.
        report
            ``max_over_wh`` and ``max_over_rel``: the worst over-estimate of the tables against
            the exact energy on the samples, absolute and relative; ``nonconvex_moves``: moves
            that needed the LP.
        """
        from scipy.optimize import linprog

        dist = np.asarray(distance, dtype=float)
        L = dist.shape[0]
        epoch_s = 60.0 * float(epoch_minutes)
        w = np.linspace(0.0, float(capacity), int(samples))
        e0 = np.zeros((L, L))
        e1 = np.zeros((L, L))
        worst_abs = worst_rel = 0.0
        nonconvex = 0
        cache: dict[float, tuple[float, float]] = {}
        for i in range(L):
            for j in range(L):
                if i == j and is_depot[i]:
                    continue
                key = float(dist[i, j])        # exact: a rounded distance is not conservative
                if key not in cache:
                    e = np.array([self.move_energy(key, empty_weight + x, epoch_s) for x in w])
                    scale = max(1.0, float(np.abs(e).max()))
                    if (np.diff(e, 2) >= -1e-12 * scale).all():
                        a, b = float(e[0]), float((e[-1] - e[0]) / (w[-1] - w[0]))
                    else:
                        nonconvex += 1
                        # minimise Σ (a + b·w_i) subject to a + b·w_i ≥ e_i
                        res = linprog([len(w), float(w.sum())],
                                      A_ub=-np.column_stack([np.ones_like(w), w]), b_ub=-e,
                                      bounds=[(None, None), (None, None)], method="highs")
                        a, b = (float(v) for v in res.x)
                    over = a + b * w - e
                    # tiny negative from rounding: lift the intercept so the bound holds
                    a -= min(0.0, float(over.min()))
                    over = a + b * w - e
                    worst_abs = max(worst_abs, float(over.max()))
                    worst_rel = max(worst_rel, float((over / e).max()))
                    cache[key] = (a, b)
                e0[i, j], e1[i, j] = cache[key]
        return e0, e1, {"max_over_wh": worst_abs, "max_over_rel": worst_rel,
                        "nonconvex_moves": float(nonconvex)}


@lru_cache(maxsize=1024)
def _best_speed(model: RotorcraftEnergy, mass: float) -> float:
    import casadi as ca

    v = ca.SX.sym("v")
    f = (model.power(v, mass, lib=ca) - model.hover_power(mass)) / v
    solver = ca.nlpsol("best_speed", "ipopt", {"x": v, "f": f},
                       {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": 0,
                        "ipopt.tol": 1e-12})
    # start from the speed that a coarse grid finds best: IPOPT then converges to the minimiser
    grid = np.linspace(0.5, model.max_speed, 200)
    vals = (model.power(grid, mass) - model.hover_power(mass)) / grid
    x0 = float(grid[int(np.argmin(vals))])
    sol = solver(x0=x0, lbx=0.1, ubx=model.max_speed)
    if not solver.stats()["success"]:
        raise RuntimeError(f"IPOPT did not find the best speed at {mass:g} kg: "
                           f"{solver.stats()['return_status']}")
    return float(sol["x"])
