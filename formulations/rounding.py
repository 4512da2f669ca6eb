"""LP rounding for a SCIP model: its LP relaxation solved by HiGHS, and its integer variables
restricted to the floor and ceiling of their LP values (RENS, Berthold 2014) before SCIP
searches.

Why not SCIP's own RENS: on the integer master of sf-small with 9 UAVs SCIP's LP solver needed
15 s for the root LP and its RENS found a plan only after about 50 s; on sf-large with 15 UAVs
it did not finish the root LP in 180 s. HiGHS' interior point method (with crossover, so the
values are a vertex and many of them integral) solves the same LPs in 3-8 s and 16-43 s,
depending on the load (docs/benchmarks.md, "Integer master: LP rounding").
"""

from __future__ import annotations

import math
import signal
import tempfile
import threading
import time
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Rounding:
    """What :func:`restrict_to_rounding` did.

    Attributes
    ----------
    lp_value
        The LP relaxation's objective value (None: the LP was not solved to optimality).
    fixed, free
        Integer variables whose range became one value, and those left a range (two values,
        or more where it was widened to hold a kept value).
    lp_s
        Seconds to write the model, read it into HiGHS and solve its relaxation.
    source
        What was rounded: ``"lp"`` (the LP relaxation), ``"fallback"`` (the values given for
        an LP not solved in time) or ``"none"`` (nothing: the bounds are unchanged).
    bounds
        The original ``(lb, ub)`` of every variable whose bounds were changed, by name.
    """

    lp_value: float | None
    fixed: int
    free: int
    lp_s: float
    bounds: dict[str, tuple[float, float]]
    source: str = "lp"


def _run_interruptible(h: Any) -> None:
    """``h.run()``, stopped by Ctrl-C (SIGINT) within an IPM or simplex iteration, then
    KeyboardInterrupt raised as after any Ctrl-C. Without it the signal waited for the LP to
    end: 21.6 s of a 25 s budget in the child of the concurrent integer master on sf-small."""
    if threading.current_thread() is not threading.main_thread() \
            or signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        h.run()           # (signals reach the main thread only; an ignored SIGINT stays so)
        return
    asked = [False]

    def on_sigint(signum: int, frame: Any) -> None:
        asked[0] = True

    def poll(event: Any) -> None:     # running Python here lets the handler above run
        if asked[0]:
            event.interrupt()

    h.cbIpmInterrupt.subscribe(poll)
    h.cbSimplexInterrupt.subscribe(poll)
    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        h.run()
    finally:
        signal.signal(signal.SIGINT, previous)
    if asked[0]:
        raise KeyboardInterrupt


def lp_relaxation(model: Any, time_limit: float | None = None, zero: Collection[str] = ()
                  ) -> tuple[float, dict[str, float]] | None:
    """The LP relaxation of pyscipopt ``model`` (before its ``optimize``) solved by HiGHS' IPM
    with crossover: its value and the value of every column by name, or None when HiGHS does
    not reach optimality within ``time_limit`` seconds. The columns named in ``zero`` are fixed
    at 0 in the relaxation (not in ``model``)."""
    import highspy

    if time_limit is not None and time_limit <= 0:
        return None
    with tempfile.TemporaryDirectory(prefix="uavdecomp-") as tmp:
        path = str(Path(tmp) / "model.mps")
        model.writeProblem(path, verbose=False)
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.readModel(path)
    lp = h.getLp()
    n = int(lp.num_col_)
    if n:
        h.changeColsIntegrality(n, np.arange(n, dtype=np.int32), np.zeros(n, dtype=np.uint8))
    if zero:
        wanted = set(zero)
        idx = np.array([i for i, name in enumerate(lp.col_names_) if name in wanted],
                       dtype=np.int32)
        if len(idx):
            h.changeColsBounds(len(idx), idx, np.zeros(len(idx)), np.zeros(len(idx)))
    h.setOptionValue("solver", "ipm")
    h.setOptionValue("run_crossover", "on")
    if time_limit is not None:
        h.setOptionValue("time_limit", max(0.0, float(time_limit)))
    _run_interruptible(h)
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return None
    values = h.getSolution().col_value
    return float(h.getInfo().objective_function_value), dict(zip(lp.col_names_, values,
                                                                 strict=True))


def restrict_to_rounding(model: Any, variables: list[Any], *,
                         keep: dict[str, float] | None = None,
                         time_limit: float | None = None,
                         max_free: int | None = None,
                         fallback: dict[str, float] | None = None,
                         lp_zero: Collection[str] = ()) -> Rounding:
    """Solve the LP relaxation of ``model`` (:func:`lp_relaxation`) and bound each integer
    variable of ``variables`` to ``[⌊v⌋, ⌈v⌉]`` of its LP value ``v``, widened to hold
    ``keep[name]`` (e.g. a start solution, which then stays feasible).

    The variables named in ``lp_zero`` are 0 in the LP (:func:`lp_relaxation`'s ``zero``): a
    smaller LP, whose solution is one of the whole relaxation; they are rounded to 0 (or to
    their ``keep`` value).

    When the LP is not solved in ``time_limit``, the values of ``fallback`` (by name; e.g. those
    of another relaxation, such as the column generation master's) are rounded instead; the
    variables it does not name are then left alone, and :attr:`Rounding.lp_value` is None.

    With ``max_free``, when more variables than that keep a range of two values, those with the
    smallest fractional part ``v − ⌊v⌋`` are fixed to ``⌊v⌋`` (never one that ``keep`` needs
    at ``⌈v⌉``) until ``max_free`` are left: on sf-large with 15 UAVs SCIP found nothing in the
    restriction with 198-239 free, and J = 0.3499 with the 146 of LP value at least 0.1.

    Nothing changes when the LP is not solved in ``time_limit`` and there is no ``fallback``.
    The original bounds are returned (:func:`restore_bounds`).
    """
    t0 = time.perf_counter()
    res = lp_relaxation(model, time_limit, zero=lp_zero)
    value: float | None
    if res is not None:
        value, lp = res
    elif fallback is not None:
        value, lp = None, fallback
    else:
        return Rounding(None, 0, 0, time.perf_counter() - t0, {}, "none")
    keep = keep or {}
    ranges: list[tuple[Any, float, float, float, float]] = []    # v, lo0, hi0, lo, hi
    for v in variables:
        name = v.name
        if name not in lp:
            continue
        lo0, hi0 = float(v.getLbOriginal()), float(v.getUbOriginal())
        lo = float(math.floor(lp[name] + 1e-6))
        hi = float(math.ceil(lp[name] - 1e-6))
        if name in keep:
            k = float(round(keep[name]))
            lo, hi = min(lo, k), max(hi, k)
        lo, hi = max(lo, lo0), min(hi, hi0)
        if lo > hi:           # only by round-off: leave the variable alone
            continue
        ranges.append((v, lo0, hi0, lo, hi))
    n_free = sum(1 for *_, lo, hi in ranges if lo < hi)
    if max_free is not None and n_free > max_free:
        def frac(i: int) -> float:
            name = ranges[i][0].name
            return lp[name] - math.floor(lp[name] + 1e-6)

        def may_fix(i: int) -> bool:
            v, _, _, lo, hi = ranges[i]
            return lo < hi and hi - lo == 1 and frac(i) > 1e-6 and (
                v.name not in keep or float(round(keep[v.name])) == lo)

        for i in sorted((i for i in range(len(ranges)) if may_fix(i)), key=frac):
            if n_free <= max_free:
                break
            v, lo0, hi0, lo, _ = ranges[i]
            ranges[i] = (v, lo0, hi0, lo, lo)
            n_free -= 1
    bounds: dict[str, tuple[float, float]] = {}
    fixed = free = 0
    for v, lo0, hi0, lo, hi in ranges:
        if (lo, hi) != (lo0, hi0):
            bounds[v.name] = (lo0, hi0)
            model.chgVarLb(v, lo)
            model.chgVarUb(v, hi)
        fixed += lo == hi
        free += lo < hi
    return Rounding(value, fixed, free, time.perf_counter() - t0, bounds,
                    "lp" if res is not None else "fallback")


def restore_bounds(model: Any, variables: list[Any], bounds: dict[str, tuple[float, float]]
                   ) -> None:
    """Give the variables of ``bounds`` (:attr:`Rounding.bounds`) their original bounds back
    (``model`` must be in its original, untransformed stage)."""
    for v in variables:
        if v.name in bounds:
            lo, hi = bounds[v.name]
            model.chgVarLb(v, lo)
            model.chgVarUb(v, hi)


__all__ = ["Rounding", "lp_relaxation", "restore_bounds", "restrict_to_rounding"]
