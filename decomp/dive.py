"""A diving heuristic on the master LP: integer-friendly columns for the integer master.

DECOMPOSITION.md ("Integer-friendly columns"): LP columns alone make a weak pool for
price-and-branch, because the LP splits a UAV's time over fractions of many sorties. The dive
repeatedly fixes the largest fractional sortie (``x ≥ ⌈x⌉``), re-runs column generation on the
restricted master and goes on until the sortie *paths* are integral (columns that differ only in
their frozen service capacity are one path: the integer master re-optimises service anyway).
A fixing that makes the master infeasible is undone and that column is not tried again.

Every column generated is kept in the pool; the paths positive in any of the dive's LPs and the
final integral path solution (the hint) go to the integer master. The fixings are released at
the end, so the master is the root master again (with more columns).
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass, field

from formulations.plan import Sortie
from formulations.repair import path_key

from .generation import ColumnGeneration

_FRAC = 1e-6


@dataclass
class DiveResult:
    """The outcome of :func:`dive`.

    Attributes
    ----------
    positive
        Pool indices positive in some LP of the dive.
    hint
        The sorties of the final path-integral LP (a sortie listed once per UAV), or ``()``
        when the dive stopped before that.
    hint_classes
        The class (``Column.uav_class``) of each hinted sortie.
    integral
        Whether the dive reached a path-integral LP.
    steps
        Fixings made.
    lp_value
        The last restricted LP value (a heuristic value, not a bound).
    """

    positive: set[int] = field(default_factory=set)
    hint: tuple[Sortie, ...] = ()
    hint_classes: tuple[int, ...] = ()
    integral: bool = False
    steps: int = 0
    lp_value: float | None = None


def dive(cg: ColumnGeneration, *, deadline: Callable[[], bool], max_steps: int = 100,
         max_inner: int = 50) -> DiveResult:
    """Dive from the current (root) master of ``cg`` (module doc).

    Parameters
    ----------
    cg
        The column generation whose master is dived on (its fixings are released at the end).
    deadline
        Returns True when the dive must stop (time share used, or an interrupt).
    max_steps
        At most this many fixings.
    max_inner
        At most this many column generation iterations after each fixing.
    """
    master = cg.master
    out = DiveResult()
    tabu: set[int] = set()
    last: int | None = None
    previous = 0.0
    try:
        while out.steps <= max_steps and not deadline():
            sol = cg.reoptimise("dive", max_inner, deadline)
            if sol is None:
                break
            if sol.status != "optimal":       # the fixing made the master infeasible: undo
                if last is None:
                    break
                master.set_lower(last, previous)
                tabu.add(last)
                last = None
                continue
            out.lp_value = sol.objective
            x = sol.x
            by_path: dict[tuple[object, ...], float] = defaultdict(float)

            def key(j: int) -> tuple[object, ...]:
                return (int(master.pool.uav_class[j]), *path_key(master.pool.sorties[j]))

            for j in range(len(x)):
                if x[j] > _FRAC:
                    out.positive.add(j)
                    by_path[key(j)] += float(x[j])
            low = master.lower_bounds
            # candidates: above their own lower bound, on a path with a fractional total
            frac = [j for j in range(len(x)) if x[j] > low.get(j, 0.0) + _FRAC and j not in tabu
                    and abs(by_path[key(j)] - round(by_path[key(j)])) > _FRAC]
            if not frac:
                if any(abs(v - round(v)) > _FRAC for v in by_path.values()):
                    break          # only tabu columns are fractional: give up
                out.integral = True
                hint: list[Sortie] = []
                hcls: list[int] = []
                first: dict[tuple[object, ...], int] = {}
                for j in range(len(x)):
                    if x[j] > _FRAC:
                        first.setdefault(key(j), j)
                for kk, v in by_path.items():
                    j0 = first[kk]
                    hint.extend([master.pool.sorties[j0]] * int(round(v)))
                    hcls.extend([int(master.pool.uav_class[j0])] * int(round(v)))
                out.hint, out.hint_classes = tuple(hint), tuple(hcls)
                break
            j = max(frac, key=lambda i: (x[i], -i))
            previous = low.get(j, 0.0)
            master.set_lower(j, float(math.ceil(x[j] - _FRAC)))
            last = j
            out.steps += 1
    finally:
        master.clear_lower()
    return out


__all__ = ["DiveResult", "dive"]
