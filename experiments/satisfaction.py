"""Per-zone satisfaction of a checked plan: what the map colours by."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from instances import Instance

FloatArray = npt.NDArray[np.float64]


def window_satisfaction(inst: Instance, served: FloatArray) -> FloatArray:
    """σ(k, m, z) for every evaluation epoch (MODEL.md 4), NaN where ``N = 0``; ``served`` is
    the checker's ``y(h, m, z)``, shape ``(T, 2, Z)``. Returns shape ``(K, 2, Z)``."""
    H = inst.horizon
    N = np.asarray(inst.window_demand, dtype=float)
    y = np.asarray(served, dtype=float)
    out = np.full(N.shape, np.nan)
    for i, k in enumerate(inst.eval_epochs):
        s = y[k - H:k + 1].sum(axis=0)
        ok = N[i] > 0
        out[i][ok] = s[ok] / N[i][ok]
    return out


def worst_zone_satisfaction(inst: Instance, served: FloatArray) -> FloatArray:
    """min over windows and missions of σ per zone, shape ``(Z,)``; NaN for a zone without
    demand."""
    sig = window_satisfaction(inst, served)
    flat = sig.transpose(2, 0, 1).reshape(inst.n_zones, -1)
    out = np.full(inst.n_zones, np.nan)
    has = ~np.isnan(flat).all(axis=1)
    out[has] = np.nanmin(flat[has], axis=1)
    return out
