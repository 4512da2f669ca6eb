"""Node value of pricing: the best use of one airborne epoch under the duals.

DECOMPOSITION.md, "Pricing": at ``(k, l)`` with equipment ``Q`` the value is the small LP

    max  Σ_{m,z} (γ(k,m,z) + ε) q(l,m,z) μ_{m,z}
    s.t. 0 ≤ μ_{m,z} ≤ u_{m,z} = min(1, n(k,m,z)/q(l,m,z))      (q > 0, n > 0 only)
         Σ_z μ_{cov,z} + ρ ≤ 1                                   (radio; no coverage, ρ = 0 without)
         Σ_z μ_{mon,z} ≤ 1                                       (camera; no monitoring without)
         Σ_{m,z} s(m) q(l,m,z) μ_{m,z} ≤ t̂(l) ρ                  (offload at the optimistic rate)

with ``t̂(l) = max(t(l,Ω), max_l' t(l,l'))`` and ε = 1e-9 a tie-break towards served work.

Exact solution. ρ is eliminated (ρ = data/t̂ at the optimum), which leaves two knapsack rows: the
radio row (coverage items weigh ``1 + s q/t̂``, monitoring items ``s q/t̂``) and the camera row
(monitoring items weigh 1). Pricing the radio row at λ ≥ 0 leaves a one-row fractional knapsack
(camera) solved greedily, plus independent radio-only items. The radio use of the greedy solution is
non-increasing in λ and changes only at the breakpoints ``c_i/a_i`` and ``(c_i − c_j)/(a_i − a_j)``;
binary search finds the breakpoint λ* where it crosses 1, and the convex combination of the greedy
solutions just left and just right of λ* that uses the radio exactly is Lagrangian-optimal at λ*,
feasible and complementary-slack, hence optimal.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import numpy.typing as npt

TIE_BREAK = 1e-9
"""Weight on Σ q·μ added to every γ, so that zero duals still give served work."""

_TOL = 1e-12


@dataclass(frozen=True)
class NodeValue:
    """Optimum of the node LP.

    Attributes
    ----------
    value
        Σ γ q μ at the optimum (without the tie-break): the node's share of the reduced cost.
    mu
        (m, z) -> μ for the non-zero fractions.
    rho
        Radio time spent on offloading (data / t̂).
    capacity
        (m, z, q·μ) entries, the work the node offers the service rows.
    objective
        The LP objective including the tie-break weight.
    """

    value: float
    mu: dict[tuple[int, int], float]
    rho: float
    capacity: list[tuple[int, int, float]]
    objective: float = 0.0

    @cached_property
    def work(self) -> float:
        """Σ q·μ, the served work (what the tie-break rewards)."""
        return sum(a for _m, _z, a in self.capacity)


EMPTY = NodeValue(0.0, {}, 0.0, [], 0.0)


def t_hat(inst: Any, loc: int) -> float:
    """The optimistic offload rate ``max(t(l,Ω), max_l' t(l,l'))`` (keeps the bound valid)."""
    return float(max(inst.ground_rate[loc], float(np.max(inst.link_rate[loc]))))


def _greedy(lam: float, c: np.ndarray, a: np.ndarray, u: np.ndarray, cam: np.ndarray,
            left: bool) -> np.ndarray:
    """Lagrangian solution at radio price ``lam``: the limit from the left or the right of lam."""
    tol = _TOL * max(1.0, float(c.max()))
    p = c - lam * a
    x = np.zeros_like(c)
    keep = p > -tol if left else p > tol
    # Radio-only items: independent.
    ro = keep & ~cam
    x[ro] = u[ro]
    idx = np.flatnonzero(keep & cam)
    if idx.size:
        order = idx[np.argsort(-p[idx], kind="stable")]
        # Group near-equal profits; order by radio weight (desc from the left, asc from the right).
        groups: list[list[int]] = []
        for i in order:
            if groups and p[groups[-1][-1]] - p[i] <= tol:
                groups[-1].append(int(i))
            else:
                groups.append([int(i)])
        room = 1.0
        for g in groups:
            g.sort(key=lambda i: -a[i] if left else a[i])
            for i in g:
                if room <= 0.0:
                    break
                take = min(u[i], room)
                x[i] = take
                room -= take
            if room <= 0.0:
                break
    return x


def solve_items(c: np.ndarray, a: np.ndarray, u: np.ndarray, cam: np.ndarray) -> np.ndarray:
    """max c·x s.t. a·x ≤ 1 (radio), Σ_{cam} x ≤ 1 (camera), 0 ≤ x ≤ u; needs c > 0.

    Items with ``cam`` true are in the camera row; every item without it has ``a > 0``.
    """
    if c.size == 0:
        return np.zeros(0)
    x = _greedy(0.0, c, a, u, cam, left=False)
    if float(a @ x) <= 1.0 + 1e-12:
        return x
    # Breakpoints of the greedy solution in the radio price.
    pos = a > 0
    cand = [c[pos] / a[pos]]
    ic = np.flatnonzero(cam)
    if ic.size > 1:
        ci, cj = np.meshgrid(c[ic], c[ic], indexing="ij")
        ai, aj = np.meshgrid(a[ic], a[ic], indexing="ij")
        da = ai - aj
        ok = np.abs(da) > 1e-15
        lam = (ci[ok] - cj[ok]) / da[ok]
        cand.append(lam[lam > 0])
    lams = np.unique(np.concatenate(cand))
    lo, hi = 0, len(lams) - 1  # radio use right of lams[-1] is 0
    while lo < hi:
        mid = (lo + hi) // 2
        if float(a @ _greedy(float(lams[mid]), c, a, u, cam, left=False)) <= 1.0 + 1e-12:
            hi = mid
        else:
            lo = mid + 1
    lam = float(lams[lo])
    xp = _greedy(lam, c, a, u, cam, left=False)
    xm = _greedy(lam, c, a, u, cam, left=True)
    rp, rm = float(a @ xp), float(a @ xm)
    if rm - rp <= 1e-15:
        return xp
    theta = min(1.0, max(0.0, (1.0 - rp) / (rm - rp)))
    return theta * xm + (1.0 - theta) * xp


def solve_node(gamma: np.ndarray, n: np.ndarray, q: np.ndarray,
               s: Sequence[float] | npt.NDArray[np.float64], that: float,
               radio: bool, camera: bool, tie_break: float = TIE_BREAK, omega: float = 0.0,
               t_omega: float = 0.0) -> NodeValue:
    """The node LP from raw arrays: ``gamma``, ``n``, ``q`` of shape (2, Z), ``s`` of shape (2,).

    ``omega`` is the dual ω(k) of the Ω-capacity row and ``t_omega`` = t(l, Ω): a unit of μ
    then also pays ``ω·s(m)·q`` for its data and, for coverage, ``ω·t(l,Ω)`` for the radio time
    it takes from offloading; a radio adds ``ω·t(l,Ω)`` to the value (the spare capacity).
    """
    base = omega * t_omega if radio else 0.0
    keys: list[tuple[int, int]] = []
    cs: list[float] = []
    gs: list[float] = []
    aa: list[float] = []
    us: list[float] = []
    cams: list[bool] = []
    data: list[float] = []
    for m, allowed in ((0, radio), (1, camera)):
        if not allowed:
            continue
        for z in range(q.shape[1]):
            qq, nn = float(q[m, z]), float(n[m, z])
            if qq <= 0 or nn <= 0:
                continue
            d = float(s[m]) * qq
            if d > 0 and (not radio or that <= 0):
                continue
            own = float(gamma[m, z]) * qq - omega * (d + (t_omega if m == 0 else 0.0))
            coef = own + tie_break * qq
            if coef <= 0:
                continue
            keys.append((m, z))
            cs.append(coef)
            gs.append(own)
            aa.append((1.0 if m == 0 else 0.0) + (d / that if d > 0 else 0.0))
            us.append(min(1.0, nn / qq))
            cams.append(m == 1)
            data.append(d)
    if not keys:
        return EMPTY if base == 0.0 else NodeValue(base, {}, 0.0, [], base)
    x = solve_items(np.array(cs), np.array(aa), np.array(us), np.array(cams, dtype=bool))
    mu: dict[tuple[int, int], float] = {}
    cap: list[tuple[int, int, float]] = []
    value = objective = base
    generated = 0.0
    for i, (m, z) in enumerate(keys):
        xi = float(x[i])
        if xi <= 1e-15:
            continue
        mu[(m, z)] = xi
        cap.append((m, z, float(q[m, z]) * xi))
        value += gs[i] * xi
        objective += cs[i] * xi
        generated += data[i] * xi
    rho = generated / that if generated > 0 else 0.0
    return NodeValue(value, mu, rho, cap, objective)


def node_value(inst: Any, k: int, loc: int, equipment: Sequence[str], gamma_k: np.ndarray,
               tie_break: float = TIE_BREAK, omega_k: float = 0.0,
               t_omega: float | None = None) -> NodeValue:
    """Best use of epoch ``k`` at location ``l`` with ``equipment`` under ``gamma_k = γ(k,·,·)``
    and the Ω-capacity dual ``omega_k = ω(k)``; ``t_omega`` replaces ``t(l, Ω)`` in the
    objective (:meth:`decomp.duals.Duals.node_omega`: the offload rows' terms)."""
    if bool(inst.is_depot[loc]):
        return EMPTY
    return solve_node(np.asarray(gamma_k), inst.demand[k], inst.quality[loc], inst.data_per_work,
                      t_hat(inst, loc), "radio" in equipment, "camera" in equipment, tie_break,
                      omega_k, float(inst.ground_rate[loc]) if t_omega is None else t_omega)
