"""Upper bounds on J from the master's duals (DECOMPOSITION.md, "Bounds").

At the duals of the restricted master, ``z* <= z_RMP + Σ_s max(0, c̄_s)·x*_s`` for the optimal
``x*`` of the full master. A UAV's sorties occupy disjoint intervals ``[k0, k1)``, so with
``c̄⁺(k0, k1)`` the best reduced cost of any sortie from ``k0`` to ``k1`` (exact pricing) one UAV
collects at most ``F(0)``, ``F(k) = max(F(k+1), max_{k1} c̄⁺(k, k1) + F(k1))``, ``F(T-1) = 0``,
and the fleet at most ``|D|·F(0)``. The bound is valid only when pricing was exact.
"""

from __future__ import annotations

from collections.abc import Mapping


def best_schedule_value(best: Mapping[tuple[int, int], float], n_epochs: int) -> float:
    """F(0): the most positive reduced cost one UAV can collect with disjoint sorties.

    Parameters
    ----------
    best
        ``(k0, k1) -> c̄⁺`` the best reduced cost of a sortie departing in ``k0`` and landing in
        ``k1`` (absent: no sortie); negative values count as 0 (a UAV may stay grounded).
    n_epochs
        T.
    """
    F = [0.0] * (n_epochs + 1)
    by_start: dict[int, list[tuple[int, float]]] = {}
    for (k0, k1), v in best.items():
        if not 0 <= k0 < k1 <= n_epochs - 1:
            raise ValueError(f"sortie interval ({k0}, {k1}) outside 0..{n_epochs - 1}")
        if v > 0:
            by_start.setdefault(k0, []).append((k1, v))
    for k in range(n_epochs - 2, -1, -1):
        F[k] = max([F[k + 1]] + [v + F[k1] for k1, v in by_start.get(k, [])])
    return F[0]


def lagrangian_upper_bound(z_rmp: float, best: Mapping[tuple[int, int], float],
                           n_uavs: int, n_epochs: int, cap: float) -> float:
    """``min(cap, z_RMP + |D|·F(0))``: a valid upper bound on J after an exact pricing round.

    ``cap`` is the largest J can be (``1 + ε_tb``); early bounds can exceed it.
    """
    return min(cap, z_rmp + n_uavs * best_schedule_value(best, n_epochs))
