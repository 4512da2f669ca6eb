"""Exact pricing with a compiled labeling kernel: the answer of :func:`.labeling.price`, faster.

:func:`price_fast` runs the algorithm of :mod:`.labeling` (DECOMPOSITION.md, "Pricing") with the hot
loop — label extension, the pack decisions, the ``back`` pruning, dominance and closing — compiled
by numba. Labels live in preallocated numpy arrays (one pool per start ``(b0, k0)``, floats
``R, S, E0, E1, w`` and ints ``C, loc, parent`` per row) instead of Python objects.

Everything that decides *which* column is returned is reproduced, not just the optimum: labels are
processed in the reference's order (buckets in creation order, labels in insertion order, the same
dominance filter and the same stable ``(-R, -S)`` truncation under ``max_labels``), sums are formed
in the same order, and the insertion order of the reference's dictionaries is kept through stamps.
So the columns, ``best_by_interval``, ``best_by_arc``, ``n_labels`` and ``reduced_costs`` agree with
the reference, ties included.

The node values come from :func:`.node_kernel.node_values`, one compiled call per equipment set
(the same LPs as the reference's :func:`.node_value.solve_node`, bit for bit, the offload rows'
terms included: :meth:`Duals.node_omega` per node). What stays in
Python: the set-up (the reference's ``_Pricer`` precomputes successors, packs and hops) and
building the columns from the paths and pack masks the kernel copies out of its pool by parent
pointers. With more than :data:`MAX_PACKS` packs worth carrying
the bitmask ``C`` does not fit an int64, and the reference implementation runs instead; so it
does when the duals carry turn rewards (:attr:`Duals.turn`, whose dominance the kernel does not
implement).

The first call compiles the kernel (about 15 s); ``cache=True`` keeps the machine code in
``__pycache__`` for later processes. :func:`warm_up` does it on purpose (:func:`decomp.solve`
calls it before its clock starts).
"""

from __future__ import annotations

import os
import threading
import time
import weakref
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from formulations.plan import Sortie
from instances import Instance, load

from ..columns import Column
from ..duals import Duals
from . import labeling
from .labeling import _EPS, ALL_EQUIPMENT_SETS, POSITIVE, PricingResult, _Pricer, price
from .node_kernel import node_values
from .node_value import t_hat

__all__ = ["INITIAL_CAPACITY", "MAX_PACKS", "RANGES_PER_THREAD", "THREADS_MIN_WORK_S", "price_fast",
           "warm_up"]

#: Most packs (deliveries with α > 0) the int64 bitmask ``C`` holds; beyond, the reference runs.
MAX_PACKS = 62

#: With threads, :func:`price_fast` splits each equipment set's starts into this many ranges
#: per thread.
RANGES_PER_THREAD = 4

#: ``threads=None`` prices on one thread per core only when the instance's last call spent at
#: least this long in the kernel: below, the ranges cost more than they save. Measured call by
#: call over a root (both on the same duals, in alternating order): sf-micro's calls (under
#: 5 ms) took 13 ms on two threads against 2.3 ms on one; sf-small's under 50 ms of work 20%
#: longer, those of 50-100 ms 25% shorter; sf-large's (about 1.3 s) half as long.
THREADS_MIN_WORK_S = 0.1

#: Battery tolerance of the reference (``> E + 1e-9`` prunes).
_BATTERY_TOL = 1e-9

# Columns of the float and int label pools.
_R, _S, _E0, _E1, _W = 0, 1, 2, 3, 4
_C, _LOC, _PARENT, _BACK = 0, 1, 2, 3


#: Initial label pool rows per run, labels per bucket and distinct loads of the ``back`` cache.
#: A full one is grown fourfold and the equipment set priced again (so small values only cost
#: time; the tests use them to exercise the growth); later calls on the instance start with
#: the room grown to.
INITIAL_CAPACITY = (1 << 14, 256, 16)

#: A best column as the kernel leaves it: (stamp, reduced cost, b0, k0, Q, k1, b1, energy,
#: path locations, pack bitmask after each node).
_Entry = tuple[int, float, int, int, tuple[str, ...], int, int, float, np.ndarray, np.ndarray]

# Status codes of the kernel when a buffer is too small (the driver grows it and runs again).
_FULL_POOL, _FULL_BUCKET, _FULL_BACK = -1, -2, -3


@numba.njit(cache=True)
def _back_row(w: float, e0: Any, e1: Any, can_move: Any, is_depot: Any, out: Any) -> None:
    """Least energy from every location to any depot at load ``w``, into ``out``.

    The Jacobi iteration of ``_Pricer.back`` step by step (min and + are exact, so the rows agree
    bit for bit with the reference's).
    """
    L = e0.shape[0]
    cost = np.empty((L, L))
    for i in range(L):
        for j in range(L):
            if can_move[i, j] and i != j:
                cost[i, j] = e0[i, j] + e1[i, j] * w
            else:
                cost[i, j] = np.inf
    d = np.empty(L)
    for i in range(L):
        d[i] = 0.0 if is_depot[i] else np.inf
    nd = np.empty(L)
    for _ in range(L):
        same = True
        for i in range(L):
            best = np.inf
            for j in range(L):
                c = cost[i, j] + d[j]
                if c < best:
                    best = c
            v = d[i] if d[i] <= best else best
            if is_depot[i]:
                v = 0.0
            nd[i] = v
            if v != d[i]:
                same = False
        if same:
            break
        for i in range(L):
            d[i] = nd[i]
    for i in range(L):
        out[i] = d[i]


@numba.njit(cache=True)
def _back_lookup(w: float, keys: Any, rows: Any, n_back: int, back: Any, e0: Any, e1: Any,
                 can_move: Any, is_depot: Any) -> tuple[int, int]:
    """The row of ``back`` for load ``w`` (computed on first use) and the new row count.

    Keyed like the reference's cache (``w`` rounded to 1e-9); ``keys[:n_back]`` is kept sorted
    for binary search and ``rows`` maps it to rows of ``back``. The row is -1 when ``back`` is full.
    """
    key = np.int64(np.rint(w * 1e9))
    pos, hi = 0, n_back  # binary search: the first key >= key
    while pos < hi:
        mid = (pos + hi) // 2
        if keys[mid] < key:
            pos = mid + 1
        else:
            hi = mid
    if pos < n_back and keys[pos] == key:
        return rows[pos], n_back
    if n_back >= back.shape[0]:
        return -1, n_back
    _back_row(w, e0, e1, can_move, is_depot, back[n_back])
    for j in range(n_back, pos, -1):
        keys[j] = keys[j - 1]
        rows[j] = rows[j - 1]
    keys[pos] = key
    rows[pos] = n_back
    return n_back, n_back + 1


@numba.njit(cache=True)
def _dominates(Ra: float, Sa: float, E0a: float, E1a: float, Ca: int, Rb: float, Sb: float,
               E0b: float, E1b: float, Cb: int, use_e1: bool) -> bool:
    """Label a dominates label b: ``Label.dominates`` on the fields.

    Scalars, not the pool arrays: an array argument costs an atomic incref/decref pair per call,
    which was most of the kernel's time when this took the pools.
    """
    if not (Ra > Rb + _EPS or (Ra >= Rb - _EPS and Sa >= Sb - _EPS)):
        return False
    if not E0a <= E0b + _EPS:
        return False
    if use_e1 and not E1a <= E1b + _EPS:
        return False
    return (Ca & ~Cb) == 0


@numba.njit(cache=True)
def _sort_labels(idx: Any, c: int, F: Any, buf: Any) -> None:
    """Sort the label rows ``idx[:c]`` by (-R, -S), stably (``list.sort`` of the reference).

    A bottom-up merge sort; ``buf`` has two rows of at least ``c`` entries. Written out (like
    the other loops of this module) instead of ``np.argsort``: numba compiles the numpy
    implementations it uses on first use, and without them the cold compile is about half.
    """
    src, dst = 0, 1
    for j in range(c):
        buf[0, j] = idx[j]
    width = 1
    while width < c:
        for lo in range(0, c, 2 * width):
            mid = min(lo + width, c)
            hi = min(lo + 2 * width, c)
            i, j, o = lo, mid, lo
            while i < mid and j < hi:
                a, b = buf[src, i], buf[src, j]
                # Take from the right only when strictly first in (-R, -S) order: stable.
                if F[b, _R] > F[a, _R] or (F[b, _R] == F[a, _R] and F[b, _S] > F[a, _S]):
                    buf[dst, o] = b
                    j += 1
                else:
                    buf[dst, o] = a
                    i += 1
                o += 1
            while i < mid:
                buf[dst, o] = buf[src, i]
                i += 1
                o += 1
            while j < hi:
                buf[dst, o] = buf[src, j]
                j += 1
                o += 1
        src, dst = dst, src
        width *= 2
    for j in range(c):
        idx[j] = buf[src, j]


@numba.njit(cache=True, nogil=True)
def _price_q(T: int, depots: Any, dep_of: Any, is_depot: Any, psi: Any, psi_end: Any,
             e0: Any, e1: Any,
             can_move: Any, battery: float, capacity: float, succ_ptr: Any, succ_idx: Any,
             close_ptr: Any, close_idx: Any, hops: Any, nval: Any, nwork: Any, pk_ptr: Any,
             pk_bit: Any, pk_w: Any, pk_a: Any, wQ: float, max_labels: int, min_rc: float,
             use_e1: bool, s_lo: int, s_hi: int, cap_pool: int, cap_bucket: int,
             cap_back: int, by_int: Any,
             by_int_st: Any, by_arc: Any, by_arc_st: Any, stamp: Any, best_val: Any,
             best_S: Any, best_b1: Any, best_E: Any, best_st: Any, best_path: Any,
             best_C: Any) -> int:
    """The labeling runs of one equipment set from the starts ``s_lo <= s < s_hi`` (start
    ``s`` is ``(b0, k0) = (depots[s // (T − 2)], s % (T − 2))``; ``0, nD·(T − 2)``: every start),
    as ``_Pricer.run``.

    ``by_int``/``by_arc`` (with the stamps of their first insertion) accumulate over calls; the
    ``best_*`` arrays, indexed ``[depot index of b0, k0, k1]``, are this set's. For every best
    key the path's locations and the pack bitmask after each node go to ``best_path``/``best_C``.

    Returns the number of labels kept, or ``_FULL_*`` when the label pool (``cap_pool`` rows per
    run), a bucket (``cap_bucket`` labels) or the ``back`` cache (``cap_back`` loads) is too
    small; the outputs are then partial and the caller runs again with more room. (No array is
    ever reallocated in here: reassigning an array variable makes numba count references in the
    loops.)
    """
    L = e0.shape[0]
    # back(w) rows by load. A label keeps its row (column _BACK), so only taking a pack, which
    # changes w, needs a look-up.
    back = np.empty((cap_back, L))
    back_keys = np.empty(cap_back, np.int64)
    back_rows = np.empty(cap_back, np.int64)
    row_q, n_back = _back_lookup(wQ, back_keys, back_rows, 0, back, e0, e1, can_move, is_depot)
    if row_q < 0:
        return _FULL_BACK
    # The label pool of one run; row 0 is a virtual label at the start depot, so that the first
    # airborne level is built by the same extension code as every later one.
    F = np.empty((cap_pool, 5))
    Ci = np.empty((cap_pool, 4), np.int64)
    # Buckets of the current and the next level (parity of k): label rows per location, and the
    # locations in the order their bucket was created (the reference's dict order).
    bk = np.empty((2, L, cap_bucket), np.int64)
    cnt = np.empty((2, L), np.int64)
    for i in range(L):
        cnt[0, i] = 0
        cnt[1, i] = 0
    order = np.empty((2, L), np.int64)
    n_order = np.empty(2, np.int64)
    avail = np.empty(64, np.int64)
    comb = np.empty(64, np.int64)
    run_best = np.empty(T, np.int64)
    for i in range(T):
        run_best[i] = -1
    sort_buf = np.empty((2, cap_bucket), np.int64)
    n_labels = 0
    for s in range(s_lo, s_hi):
        # the starts (b0, k0) in the reference's order, b0 major; a caller may split the
        # range (the runs of contiguous ranges, merged in order, are this run)
        bi = s // (T - 2)
        k0 = s % (T - 2)
        b0 = depots[bi]
        F[0, _R] = psi[bi, k0]
        F[0, _S] = 0.0
        F[0, _E0] = 0.0
        F[0, _E1] = 0.0
        F[0, _W] = wQ
        Ci[0, _C] = 0
        Ci[0, _LOC] = b0
        Ci[0, _PARENT] = -1
        Ci[0, _BACK] = row_q
        n = 1
        cur = k0 % 2
        order[cur, 0] = b0
        n_order[cur] = 1
        cnt[cur, b0] = 1
        bk[cur, b0, 0] = 0
        k = k0
        while n_order[cur] > 0:
            nxt = 1 - cur
            airborne = k > k0
            if airborne:
                for oi in range(n_order[cur]):
                    loc = order[cur, oi]
                    c = cnt[cur, loc]
                    if max_labels >= 0 and c > max_labels:
                        _sort_labels(bk[cur, loc], c, F, sort_buf)
                        cnt[cur, loc] = max_labels
                    n_labels += cnt[cur, loc]
            k1 = k + 1
            n_order[nxt] = 0
            for oi in range(n_order[cur]):
                loc = order[cur, oi]
                for jl in range(cnt[cur, loc]):
                    a = bk[cur, loc, jl]
                    if airborne:
                        for jc in range(close_ptr[loc], close_ptr[loc + 1]):
                            b1 = close_idx[jc]
                            energy = (F[a, _E0] + e0[loc, b1]
                                      + (F[a, _E1] + e1[loc, b1]) * F[a, _W])
                            if energy > battery + _BATTERY_TOL:
                                continue
                            b1i = dep_of[b1]
                            val = F[a, _R] - psi_end[b1i, k1]
                            if val > by_int[k0, k1]:
                                by_int[k0, k1] = val
                                if by_int_st[k0, k1] < 0:
                                    by_int_st[k0, k1] = stamp[0]
                                    stamp[0] += 1
                            if val > by_arc[bi, k0, b1i, k1]:
                                by_arc[bi, k0, b1i, k1] = val
                                if by_arc_st[bi, k0, b1i, k1] < 0:
                                    by_arc_st[bi, k0, b1i, k1] = stamp[0]
                                    stamp[0] += 1
                            if val > min_rc:
                                new_key = best_st[bi, k0, k1] < 0
                                old = best_val[bi, k0, k1]
                                if (new_key or val > old + _EPS or (
                                        val >= old - _EPS
                                        and F[a, _S] > best_S[bi, k0, k1] + _EPS)):
                                    best_val[bi, k0, k1] = val
                                    best_S[bi, k0, k1] = F[a, _S]
                                    best_b1[bi, k0, k1] = b1
                                    best_E[bi, k0, k1] = energy
                                    run_best[k1] = a
                                    if new_key:
                                        best_st[bi, k0, k1] = stamp[0]
                                        stamp[0] += 1
                    if k1 > T - 2:
                        continue
                    for js in range(succ_ptr[loc], succ_ptr[loc + 1]):
                        l2 = succ_idx[js]
                        if k1 + hops[l2] > T - 1:
                            continue
                        R = F[a, _R] + nval[k1, l2]
                        S = F[a, _S] + nwork[k1, l2]
                        E0 = F[a, _E0] + e0[loc, l2]
                        E1 = F[a, _E1] + e1[loc, l2]
                        w0 = F[a, _W]
                        C0 = Ci[a, _C]
                        na = 0
                        node = k1 * L + l2
                        for jp in range(pk_ptr[node], pk_ptr[node + 1]):
                            bit = pk_bit[jp]
                            if ((C0 >> bit) & 1) == 0:
                                avail[na] = bit
                                na += 1
                        # Every subset of the available packs, in the order of
                        # itertools.combinations over sizes 0, 1, ... (as ``_decide``).
                        for r in range(na + 1):
                            for i in range(r):
                                comb[i] = i
                            while True:
                                ws = 0.0
                                for i in range(r):
                                    ws += pk_w[avail[comb[i]]]
                                w = w0 + ws
                                ok = not w > capacity + _EPS
                                row = Ci[a, _BACK]  # w0 + 0.0 is w0: the label's row
                                if ok and r > 0:
                                    row, n_back = _back_lookup(w, back_keys, back_rows,
                                                               n_back, back, e0, e1,
                                                               can_move, is_depot)
                                    if row < 0:
                                        return _FULL_BACK
                                if ok:
                                    ok = not E0 + E1 * w + back[row, l2] > (
                                        battery + _BATTERY_TOL)
                                if ok:
                                    Rn = R
                                    Cn = C0
                                    if r > 0:
                                        sa = 0.0
                                        for i in range(r):
                                            p = avail[comb[i]]
                                            sa += pk_a[p]
                                            Cn |= np.int64(1) << p
                                        Rn = R + sa
                                    # Insert with dominance (``_Pricer._insert``).
                                    c = cnt[nxt, l2]
                                    dominated = False
                                    for j in range(c):
                                        o = bk[nxt, l2, j]
                                        if _dominates(F[o, _R], F[o, _S], F[o, _E0],
                                                      F[o, _E1], Ci[o, _C], Rn, S, E0, E1,
                                                      Cn, use_e1):
                                            dominated = True
                                            break
                                    if not dominated:
                                        if n >= cap_pool:
                                            return _FULL_POOL
                                        if c == 0:
                                            order[nxt, n_order[nxt]] = l2
                                            n_order[nxt] += 1
                                        m = 0
                                        for j in range(c):
                                            o = bk[nxt, l2, j]
                                            if not _dominates(Rn, S, E0, E1, Cn, F[o, _R],
                                                              F[o, _S], F[o, _E0],
                                                              F[o, _E1], Ci[o, _C],
                                                              use_e1):
                                                bk[nxt, l2, m] = o
                                                m += 1
                                        if m >= cap_bucket:
                                            return _FULL_BUCKET
                                        F[n, _R] = Rn
                                        F[n, _S] = S
                                        F[n, _E0] = E0
                                        F[n, _E1] = E1
                                        F[n, _W] = w
                                        Ci[n, _C] = Cn
                                        Ci[n, _LOC] = l2
                                        Ci[n, _PARENT] = a
                                        Ci[n, _BACK] = row
                                        bk[nxt, l2, m] = n
                                        cnt[nxt, l2] = m + 1
                                        n += 1
                                # Next combination of size r.
                                i = r - 1
                                while i >= 0 and comb[i] == na - r + i:
                                    i -= 1
                                if i < 0:
                                    break
                                comb[i] += 1
                                for j in range(i + 1, r):
                                    comb[j] = comb[j - 1] + 1
            for oi in range(n_order[cur]):
                cnt[cur, order[cur, oi]] = 0
            n_order[cur] = 0
            cur = nxt
            k = k1
        # The pool is reused by the next run: copy the best labels' paths out now.
        for k1 in range(k0 + 2, T):
            a = run_best[k1]
            if a < 0:
                continue
            for pos in range(k1 - k0 - 2, -1, -1):
                best_path[bi, k0, k1, pos] = Ci[a, _LOC]
                best_C[bi, k0, k1, pos] = Ci[a, _C]
                a = Ci[a, _PARENT]
            run_best[k1] = -1
    return n_labels


def _csr(lists: Sequence[Sequence[int]]) -> tuple[np.ndarray, np.ndarray]:
    """Row pointers and column indices of a list of int lists."""
    ptr = np.zeros(len(lists) + 1, np.int64)
    ptr[1:] = np.cumsum([len(x) for x in lists])
    idx = np.array([v for x in lists for v in x], np.int64)
    return ptr, idx


def _first_reach(pr: _Pricer, L: int) -> np.ndarray:
    """Fewest moves from a depot to every airborne location (inf if unreachable)."""
    fwd = np.full(L, np.inf)
    frontier = {m for b in pr.depots for m in pr.succ[b]}
    d = 1
    while frontier:
        for loc in frontier:
            fwd[loc] = d
        frontier = {m for loc in frontier for m in pr.succ[loc] if fwd[m] == np.inf}
        d += 1
    return fwd


@dataclass(frozen=True)
class _SetRun:
    """What the kernel leaves for one equipment set and range of starts (its own accumulators
    and best keys)."""

    by_int: np.ndarray
    by_int_st: np.ndarray
    by_arc: np.ndarray
    by_arc_st: np.ndarray
    stamps: int
    n_labels: int
    best_val: np.ndarray
    best_b1: np.ndarray
    best_E: np.ndarray
    best_st: np.ndarray
    best_path: np.ndarray
    best_C: np.ndarray
    seconds: float


def _run_set(fixed: tuple[Any, ...], nD: int, nval: np.ndarray, nwork: np.ndarray,
             packs: tuple[np.ndarray, ...], wQ: float, max_labels: int, min_rc: float,
             use_e1: bool, starts: tuple[int, int], caps: list[int]) -> _SetRun:
    """The kernel on one equipment set and the ``starts`` range, run again with more room
    while a buffer is full.

    ``caps`` (pool rows, bucket labels, back loads) is shared by the runs of a call and kept
    for the instance's later calls: a run that grew a buffer spares the runs that start after
    it the same reruns (the outputs do not depend on the room, only whether a run completes)."""
    T = int(fixed[0])
    kernel: Any = _price_q      # (numba's dispatcher is typed for its own signatures only)
    t0 = time.perf_counter()
    while True:
        room = tuple(caps)
        by_int, by_int_st = np.full((T, T), -np.inf), np.full((T, T), -1, np.int64)
        by_arc, by_arc_st = np.full((nD, T, nD, T), -np.inf), np.full((nD, T, nD, T), -1, np.int64)
        stamp = np.zeros(1, np.int64)
        best_val = np.full((nD, T, T), -np.inf)
        best_S = np.zeros((nD, T, T))
        best_b1 = np.full((nD, T, T), -1, np.int64)
        best_E = np.zeros((nD, T, T))
        best_st = np.full((nD, T, T), -1, np.int64)
        best_path = np.full((nD, T, T, T), -1, np.int64)
        best_C = np.zeros((nD, T, T, T), np.int64)
        status = int(kernel(*fixed, nval, nwork, *packs, wQ, max_labels, min_rc, use_e1,
                            starts[0], starts[1], room[0], room[1], room[2], by_int,
                            by_int_st, by_arc, by_arc_st, stamp, best_val, best_S, best_b1,
                            best_E, best_st, best_path, best_C))
        if status >= 0:
            return _SetRun(by_int, by_int_st, by_arc, by_arc_st, int(stamp[0]), status,
                           best_val, best_b1, best_E, best_st, best_path, best_C,
                           time.perf_counter() - t0)
        i = -status - 1
        caps[i] = max(caps[i], 4 * room[i])


@dataclass
class _Memory:
    """What :func:`price_fast` keeps of an instance's earlier calls (it never changes a result)."""

    #: The room the buffers grew to, per initial room (:data:`INITIAL_CAPACITY`).
    room: dict[tuple[int, ...], list[int]] = field(default_factory=dict)
    #: Seconds in the kernel in the last call (all runs added; None before the first).
    work_s: float | None = None


_MEMORY: weakref.WeakKeyDictionary[Instance, _Memory] = weakref.WeakKeyDictionary()


def _threads(threads: int | None, work_s: float | None) -> int:
    """Worker threads for the equipment sets (None: one per core once the instance's last call
    took :data:`THREADS_MIN_WORK_S` in the kernel, else one)."""
    if threads is None:
        return (os.cpu_count() or 1) if work_s is not None and work_s >= THREADS_MIN_WORK_S \
            else 1
    if threads < 1:
        raise ValueError(f"threads must be >= 1 or None, not {threads!r}")
    return threads


_EXECUTORS: dict[int, ThreadPoolExecutor] = {}
_EXECUTORS_LOCK = threading.Lock()


def _forget_executors() -> None:
    """In a forked child: the parent's pricing threads do not exist there, so new pools."""
    global _EXECUTORS_LOCK
    _EXECUTORS.clear()
    _EXECUTORS_LOCK = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_executors)


def _executor(n: int) -> ThreadPoolExecutor:
    """A process-wide pool of ``n`` pricing threads (made on first use, kept for later calls)."""
    with _EXECUTORS_LOCK:
        ex = _EXECUTORS.get(n)
        if ex is None:
            ex = _EXECUTORS[n] = ThreadPoolExecutor(n, thread_name_prefix="uavdecomp-pricing")
        return ex


def price_fast(inst: Instance, duals: Duals, *,
               equipment_sets: Sequence[Sequence[str]] | None = None, uav_class: int = 0,
               max_labels: int | None = None,
               min_reduced_cost: float = POSITIVE, threads: int | None = None) -> PricingResult:
    """Price all sorties like :func:`.labeling.price`, with the labeling compiled by numba.

    Parameters
    ----------
    inst, duals
        The instance and the master's duals.
    equipment_sets
        The sets Q to try (default: the four subsets of {radio, camera}).
    uav_class
        Which class's flow duals ψ to use; stamped on the columns.
    max_labels
        Heuristic: keep at most this many labels (highest R, then S) per node; None is exact.
    min_reduced_cost
        Return the columns whose reduced cost exceeds this.
    threads
        Price the equipment sets on up to this many threads at once (the kernel releases the
        GIL; None: one per core when the instance's last call spent at least
        :data:`THREADS_MIN_WORK_S` in the kernel, else one). The result does not depend on it.

    Returns
    -------
    PricingResult
        The same result as :func:`.labeling.price` with the same arguments.
    """
    pr = _Pricer(inst, duals, uav_class)
    # turn rewards (branching on turns, deep in a tree) change dominance: the reference runs
    if len(pr.packs) > MAX_PACKS or (max_labels is not None and max_labels < 0) or pr.turn:
        return price(inst, duals, equipment_sets=equipment_sets, uav_class=uav_class,
                     max_labels=max_labels, min_reduced_cost=min_reduced_cost)
    L, T = inst.n_locations, inst.n_epochs
    nD = len(pr.depots)
    sets = [tuple(e for e in ("radio", "camera") if e in set(Q))
            for Q in (ALL_EQUIPMENT_SETS if equipment_sets is None else equipment_sets)]

    depots = np.array(pr.depots, np.int64)
    dep_of = np.full(L, -1, np.int64)
    dep_of[depots] = np.arange(nD)
    is_depot = np.asarray(inst.is_depot, bool)
    psi = np.ascontiguousarray(pr.psi_start, np.float64)
    psi_end = np.ascontiguousarray(pr.psi_end, np.float64)
    e0 = np.ascontiguousarray(inst.e0, np.float64)
    e1 = np.ascontiguousarray(inst.e1, np.float64)
    can_move = np.ascontiguousarray(inst.can_move, bool)
    succ_ptr, succ_idx = _csr([pr.succ[loc] for loc in range(L)])
    close_ptr, close_idx = _csr([pr.close.get(loc, []) for loc in range(L)])
    hops = np.asarray(pr.hops, np.float64)
    bit_of = {p: i for i, p in enumerate(pr.packs)}
    pk_ptr, pk_bit = _csr([[bit_of[p] for p in pr.packs_at.get((k, loc), ())]
                           for k in range(T) for loc in range(L)])
    pk_w = np.array([float(inst.delivery_weight[p]) for p in pr.packs], np.float64)
    pk_a = np.array([float(duals.delivery[p]) for p in pr.packs], np.float64)
    # The airborne nodes a label can reach (k ≥ first reach, room to land): only these need a
    # node value. A superset of what the reference's lazy cache computes (it also drops nodes
    # behind energy-infeasible labels), filled in up front because the kernel cannot call back.
    fwd = _first_reach(pr, L)
    nodes = [(k, loc) for k in range(1, T - 1) for loc in pr.air
             if fwd[loc] <= k and k + hops[loc] <= T - 1]
    node_k = np.array([k for k, _ in nodes], np.int64)
    node_loc = np.array([loc for _, loc in nodes], np.int64)
    row_of = np.full((T, L), -1, np.int64)
    row_of[node_k, node_loc] = np.arange(len(nodes))
    that = np.array([t_hat(inst, loc) for loc in range(L)])
    bonus = None if duals.visit is None else duals.visit[uav_class]
    # the nodes' ω and t(l, Ω), with the offload rows' terms where they have a dual
    node_om = np.zeros(len(nodes)) if duals.omega is None else \
        np.asarray(duals.omega, np.float64)[node_k]
    node_tom = np.asarray(inst.ground_rate, np.float64)[node_loc]
    if duals.offload is not None:
        for i in np.flatnonzero(duals.offload[node_k, node_loc] != 0.0):
            node_om[i], node_tom[i] = duals.node_omega(int(node_k[i]), int(node_loc[i]), inst)
    mu_of: dict[tuple[str, ...], np.ndarray] = {}

    # One kernel run per equipment set and range of starts, each with its own accumulators
    # (by_int[k0, k1], by_arc[b0, k0, b1, k1] by depot index, the stamps of their first
    # insertion and the stamp counter), on up to ``threads`` threads (the kernel releases the
    # GIL); merged below in the order of the sets and the starts, the reference's order.
    ml = -1 if max_labels is None else int(max_labels)
    fixed = (T, depots, dep_of, is_depot, psi, psi_end, e0, e1, can_move, float(inst.battery),
             float(inst.capacity), succ_ptr, succ_idx, close_ptr, close_idx, hops)
    packs = (pk_ptr, pk_bit, pk_w, pk_a)
    use_e1 = bool(labeling.DOMINANCE_USES_E1)
    memory = _MEMORY.get(inst)
    if memory is None:
        memory = _MEMORY[inst] = _Memory()
    n_threads = _threads(threads, memory.work_s)
    n_starts = nD * (T - 2)
    # with threads, each set in a few ranges: one set holds most of the work (about 65% on
    # sf-large), and the pool hands the ranges out in order
    parts = 1 if n_threads == 1 else min(n_starts, RANGES_PER_THREAD * n_threads)
    cuts = [n_starts * i // parts for i in range(parts + 1)]
    jobs: list[tuple[tuple[str, ...], np.ndarray, np.ndarray, float, tuple[int, int]]] = []
    for Q in dict.fromkeys(sets):
        wQ = sum(inst.equipment_weight[e] for e in Q)
        if wQ > inst.capacity + _EPS:
            continue
        nval = np.full((T, L), np.nan)
        nwork = np.full((T, L), np.nan)
        val, work, mu_of[Q] = node_values(inst, node_k, node_loc, Q, duals.service, duals.omega,
                                          bonus, that, node_omega=(node_om, node_tom))
        nval[node_k, node_loc] = val
        nwork[node_k, node_loc] = work
        jobs += [(Q, nval, nwork, float(wQ), (lo, hi))
                 for lo, hi in zip(cuts, cuts[1:], strict=False) if hi > lo]
    # the room the buffers grew to, kept for the instance's later calls (on sf-large the first
    # two runs of every call had filled a buffer: 12% of its time)
    caps = memory.room.setdefault(tuple(INITIAL_CAPACITY), list(INITIAL_CAPACITY))

    def run(job: tuple[tuple[str, ...], np.ndarray, np.ndarray, float, tuple[int, int]]
            ) -> _SetRun:
        return _run_set(fixed, nD, job[1], job[2], packs, job[3], ml, float(min_reduced_cost),
                        use_e1, job[4], caps)

    runs = list(_executor(n_threads).map(run, jobs)) if n_threads > 1 and len(jobs) > 1 \
        else [run(job) for job in jobs]
    memory.work_s = sum(r.seconds for r in runs)

    by_int = np.full((T, T), -np.inf)
    by_int_st = np.full((T, T), -1, np.int64)
    by_arc = np.full((nD, T, nD, T), -np.inf)
    by_arc_st = np.full((nD, T, nD, T), -1, np.int64)
    entries: list[_Entry] = []
    n_labels = offset = 0
    for (Q_run, *_), r in zip(jobs, runs, strict=True):
        # a cell's first insertion is that of the first run (set, range) to insert it; the
        # stamps of a later run come after every stamp of the earlier ones, in its own order
        for acc, acc_st, run_val, run_st in ((by_int, by_int_st, r.by_int, r.by_int_st),
                                             (by_arc, by_arc_st, r.by_arc, r.by_arc_st)):
            first = (acc_st < 0) & (run_st >= 0)
            acc_st[first] = run_st[first] + offset
            np.maximum(acc, run_val, out=acc)
        n_labels += r.n_labels
        for bi, k0, k1 in zip(*np.nonzero(r.best_st >= 0), strict=True):
            n_path = k1 - k0 - 1
            entries.append((int(r.best_st[bi, k0, k1]) + offset, float(r.best_val[bi, k0, k1]),
                            pr.depots[bi], int(k0), Q_run, int(k1),
                            int(r.best_b1[bi, k0, k1]),
                            float(r.best_E[bi, k0, k1]), r.best_path[bi, k0, k1, :n_path],
                            r.best_C[bi, k0, k1, :n_path]))
        offset += r.stamps

    # The reference's dictionaries in their insertion order (the stamps), which also fixes the
    # order of equal reduced costs after the stable sort.
    by_interval = {(k0, k1): v for (k0, k1), v in _in_order(by_int_st, by_int)}
    by_arc_d = {(pr.depots[bi], k0, pr.depots[b1i], k1): v
                for (bi, k0, b1i, k1), v in _in_order(by_arc_st, by_arc)}
    entries.sort(key=lambda e: e[0])
    entries.sort(key=lambda e: -e[1])
    return PricingResult(_columns(pr, entries, row_of, mu_of), by_interval, by_arc_d,
                         max_labels is None, n_labels, [e[1] for e in entries])


def _in_order(st: np.ndarray, val: np.ndarray) -> list[tuple[tuple[int, ...], float]]:
    """The (index, value) pairs with a stamp ``st >= 0``, by stamp (first insertion)."""
    flat = np.flatnonzero(st >= 0)
    flat = flat[np.argsort(st.ravel()[flat], kind="stable")]
    keys = zip(*(k.tolist() for k in np.unravel_index(flat, st.shape)), strict=True)
    return list(zip(keys, val.ravel()[flat].tolist(), strict=True))


def _columns(pr: _Pricer, entries: list[_Entry], row_of: np.ndarray,
             mu_of: dict[tuple[str, ...], np.ndarray]) -> list[Column]:
    """The columns of the best entries, as ``_Pricer.column`` builds them from a label chain.

    The chain is the kernel's path and pack masks; the packs served at a node are the bits its
    mask adds, in bit (= delivery) order as ``_decide`` appends them. A node's capacity is
    ``NodeValue.capacity`` rebuilt from the compiled μ (row ``row_of[k, l]`` of ``mu_of[Q]``).
    """
    quality = pr.inst.quality
    cap_of: dict[tuple[int, int, tuple[str, ...]], tuple[tuple[int, int, int, float], ...]] = {}
    columns = []
    for _st, _val, b0, k0, Q, k1, b1, energy, path_a, masks in entries:
        path = tuple(path_a.tolist())
        serves: list[tuple[int, int]] = []
        cap: list[tuple[int, int, int, float]] = []
        prev = 0
        for i, (loc, C) in enumerate(zip(path, masks.tolist(), strict=True)):
            k = k0 + 1 + i
            if C != prev:
                new = C & ~prev
                serves.extend((p, k) for b, p in enumerate(pr.packs) if (new >> b) & 1)
                prev = C
            key = (k, loc, Q)
            c = cap_of.get(key)
            if c is None:
                mu = mu_of[Q][row_of[k, loc]]
                c = cap_of[key] = tuple((k, int(m), int(z), float(quality[loc, m, z]) * float(x))
                                        for m, z in zip(*np.nonzero(mu), strict=True)
                                        for x in (mu[m, z],))
            cap.extend(c)
        items = tuple(sorted(p for p, _ in serves))
        sortie = Sortie(start_depot=b0, start_epoch=k0, end_depot=b1, end_epoch=k1, path=path,
                        equipment=Q, items=items, serves=tuple(serves))
        columns.append(Column(sortie=sortie, covers=items, capacity=tuple(cap), energy=energy,
                              uav_class=pr.uav_class))
    return columns


def warm_up() -> float:
    """Compile the kernels, or load them from numba's cache, by pricing sf-micro once.

    Returns
    -------
    float
        The seconds it took: about 15 on the first run after an installation (or a change of
        this module), 0.4 when the cache is loaded, 0 after the first call in a process.
    """
    global _warm
    if _warm:
        return 0.0
    t = time.perf_counter()
    micro = load("sf-micro")
    price_fast(micro, Duals.zeros(micro))
    _warm = True
    return time.perf_counter() - t


_warm = False     # whether warm_up ran in this process
