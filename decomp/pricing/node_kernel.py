"""Node values of pricing for many nodes at once, compiled: :func:`.node_value.solve_node` in numba.

The compiled pricing (:mod:`.fast`) needs the node LP of every airborne ``(k, l)`` a label can
reach, for each equipment set, in every pricing round; one Python call per node was about a third
of a root column generation on sf-small. :func:`node_values` solves them all in one compiled call.

It repeats :func:`.node_value.solve_node` operation for operation — the same items in the same
order, the same stable sorts, the same breakpoint search, and ``a·x`` by BLAS ``ddot`` as numpy's
``a @ x`` in the reference — so that the values, and the columns the kernel builds from them,
agree bit for bit with the reference labeling (``tests/decomp/test_node_kernel.py`` and
``tests/decomp/test_pricing_fast.py`` compare them with ``==``). Bit for bit matters beyond the
tests: the dive's path, and so the plans found, follow ties between equal reduced costs.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from .node_value import _TOL, TIE_BREAK

__all__ = ["node_values"]

#: Below this a fraction counts as 0 (as in ``solve_node``).
_ZERO = 1e-15


@numba.njit(cache=True)
def _dot(a: Any, x: Any) -> float:
    # BLAS ddot, as numpy's ``a @ x`` in the reference (a loop would round differently)
    return np.dot(a, x)


@numba.njit(cache=True)
def _greedy(lam: float, c: Any, a: Any, u: Any, cam: Any, left: bool) -> Any:
    """``node_value._greedy``: the Lagrangian solution at radio price ``lam``."""
    n = c.shape[0]
    tol = _TOL * max(1.0, c.max())
    p = c - lam * a
    x = np.zeros(n)
    n_cam = 0
    for i in range(n):
        keep = p[i] > -tol if left else p[i] > tol
        if keep:
            if cam[i]:
                n_cam += 1
            else:
                x[i] = u[i]
    if n_cam == 0:
        return x
    idx = np.empty(n_cam, np.int64)
    j = 0
    for i in range(n):
        keep = p[i] > -tol if left else p[i] > tol
        if keep and cam[i]:
            idx[j] = i
            j += 1
    order = idx[np.argsort(-p[idx], kind="mergesort")]
    room = 1.0
    start = 0
    while start < n_cam:
        # a group of near-equal profits: each compared with the group's last member
        end = start + 1
        while end < n_cam and p[order[end - 1]] - p[order[end]] <= tol:
            end += 1
        g = order[start:end].copy()
        # stable insertion sort by radio weight (desc from the left, asc from the right)
        for s in range(1, g.shape[0]):
            v = g[s]
            key = -a[v] if left else a[v]
            t = s - 1
            while t >= 0 and (-a[g[t]] if left else a[g[t]]) > key:
                g[t + 1] = g[t]
                t -= 1
            g[t + 1] = v
        for i in g:
            if room <= 0.0:
                break
            take = min(u[i], room)
            x[i] = take
            room -= take
        if room <= 0.0:
            break
        start = end
    return x


@numba.njit(cache=True)
def _solve_items(c: Any, a: Any, u: Any, cam: Any) -> Any:
    """``node_value.solve_items``."""
    x = _greedy(0.0, c, a, u, cam, False)
    if _dot(a, x) <= 1.0 + 1e-12:
        return x
    n = c.shape[0]
    n_cam = 0
    for i in range(n):
        if cam[i]:
            n_cam += 1
    cand = np.empty(n + n_cam * n_cam)
    nc = 0
    for i in range(n):
        if a[i] > 0:
            cand[nc] = c[i] / a[i]
            nc += 1
    if n_cam > 1:
        ic = np.empty(n_cam, np.int64)
        j = 0
        for i in range(n):
            if cam[i]:
                ic[j] = i
                j += 1
        for ii in ic:
            for jj in ic:
                da = a[ii] - a[jj]
                if abs(da) > 1e-15:
                    lam = (c[ii] - c[jj]) / da
                    if lam > 0:
                        cand[nc] = lam
                        nc += 1
    lams = np.unique(cand[:nc])
    lo, hi = 0, lams.shape[0] - 1
    while lo < hi:
        mid = (lo + hi) // 2
        if _dot(a, _greedy(lams[mid], c, a, u, cam, False)) <= 1.0 + 1e-12:
            hi = mid
        else:
            lo = mid + 1
    lam = lams[lo]
    xp = _greedy(lam, c, a, u, cam, False)
    xm = _greedy(lam, c, a, u, cam, True)
    rp, rm = _dot(a, xp), _dot(a, xm)
    if rm - rp <= 1e-15:
        return xp
    theta = min(1.0, max(0.0, (1.0 - rp) / (rm - rp)))
    return theta * xm + (1.0 - theta) * xp


@numba.njit(cache=True)
def _node_values(node_k: Any, node_loc: Any, radio: bool, camera: bool, gamma: Any, omega: Any,
                 bonus: Any, demand: Any, quality: Any, s: Any, that: Any, t_omega: Any,
                 tie_break: float, value: Any, work: Any, mu: Any) -> None:
    Z = quality.shape[2]
    cs = np.empty(2 * Z)
    gs = np.empty(2 * Z)
    aa = np.empty(2 * Z)
    us = np.empty(2 * Z)
    cams = np.zeros(2 * Z, np.bool_)
    ms = np.empty(2 * Z, np.int64)
    zs = np.empty(2 * Z, np.int64)
    for r in range(node_k.shape[0]):
        k, loc = node_k[r], node_loc[r]
        om = omega[r]
        t_om = t_omega[r]
        th = that[loc]
        base = om * t_om if radio else 0.0
        n = 0
        for m in range(2):
            if (m == 0 and not radio) or (m == 1 and not camera):
                continue
            for z in range(Z):
                qq, nn = quality[loc, m, z], demand[k, m, z]
                if qq <= 0 or nn <= 0:
                    continue
                d = s[m] * qq
                if d > 0 and (not radio or th <= 0):
                    continue
                own = gamma[k, m, z] * qq - om * (d + (t_om if m == 0 else 0.0))
                coef = own + tie_break * qq
                if coef <= 0:
                    continue
                cs[n] = coef
                gs[n] = own
                aa[n] = (1.0 if m == 0 else 0.0) + (d / th if d > 0 else 0.0)
                us[n] = min(1.0, nn / qq)
                cams[n] = m == 1
                ms[n] = m
                zs[n] = z
                n += 1
        val = base
        w = 0.0
        if n > 0:
            x = _solve_items(cs[:n], aa[:n], us[:n], cams[:n])
            for i in range(n):
                xi = x[i]
                if xi <= _ZERO:
                    continue
                mu[r, ms[i], zs[i]] = xi
                val += gs[i] * xi
                w += quality[loc, ms[i], zs[i]] * xi
        b = bonus[k, loc]
        value[r] = val + b if b != 0.0 else val
        work[r] = w


def node_values(inst: Any, node_k: np.ndarray, node_loc: np.ndarray, equipment: tuple[str, ...],
                gamma: np.ndarray, omega: np.ndarray | None, bonus: np.ndarray | None,
                that: np.ndarray, tie_break: float = TIE_BREAK,
                node_omega: tuple[np.ndarray, np.ndarray] | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The node LPs of the airborne nodes ``(node_k[r], node_loc[r])`` with ``equipment``.

    Parameters
    ----------
    inst
        The instance (demand, quality, data per work, ground rates).
    node_k, node_loc
        The nodes, as two int arrays (no depots).
    equipment
        The sortie's equipment set.
    gamma, omega, bonus
        The service duals γ, shape ``(T, 2, Z)``; the Ω-capacity duals ω, shape ``(T,)`` (None:
        0); the reward per visit of the sortie's class, shape ``(T, L)`` (None: 0).
    that
        ``t_hat`` of every location, shape ``(L,)``.
    tie_break
        The tie-break weight of the node LP.
    node_omega
        Per node, ``(ω', t')`` to use instead of ``ω(k)`` and ``t(l, Ω)``: the node LP with the
        offload rows' terms (:meth:`decomp.duals.Duals.node_omega`); None: ``omega`` and the
        ground rates.

    Returns
    -------
    value, work, mu
        Per node: ``NodeValue.value`` (the bonus included), ``NodeValue.work``, and the fractions
        μ on a ``(2, Z)`` grid (0 where ``NodeValue.mu`` has no entry).
    """
    T, L = inst.n_epochs, inst.n_locations
    nk = np.ascontiguousarray(node_k, np.int64)
    nl = np.ascontiguousarray(node_loc, np.int64)
    N = int(nk.shape[0])
    if node_omega is None:
        om = np.zeros(N) if omega is None else np.asarray(omega, np.float64)[nk]
        t_om = np.asarray(inst.ground_rate, np.float64)[nl]
    else:
        om, t_om = node_omega
    value = np.empty(N)
    work = np.empty(N)
    mu = np.zeros((N, 2, inst.n_zones))
    _node_values(nk, nl, "radio" in equipment, "camera" in equipment,
                 np.ascontiguousarray(gamma, np.float64), np.ascontiguousarray(om, np.float64),
                 np.zeros((T, L)) if bonus is None else np.ascontiguousarray(bonus, np.float64),
                 np.ascontiguousarray(inst.demand, np.float64),
                 np.ascontiguousarray(inst.quality, np.float64),
                 np.ascontiguousarray(inst.data_per_work, np.float64),
                 np.ascontiguousarray(that, np.float64), np.ascontiguousarray(t_om, np.float64),
                 float(tie_break), value, work, mu)
    return value, work, mu
