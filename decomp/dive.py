"""A diving heuristic on the master LP: integer-friendly columns for the integer master.

DECOMPOSITION.md ("Integer-friendly columns"): LP columns alone make a weak pool for
price-and-branch, because the LP splits a UAV's time over fractions of many sorties. The dive
repeatedly fixes the largest fractional sortie (``x ≥ ⌈x⌉``), re-runs column generation on the
restricted master and goes on until the sortie *paths* are integral (columns that differ only in
their frozen service capacity are one path: the integer master re-optimises service anyway).
Each step also fixes every other fractional sortie whose fractional part is at least
``batch_threshold`` (nearly integral already), so a step settles several sorties for one
re-optimisation. A fixing that makes the master infeasible is undone: a batch is retried with
its largest sortie alone, and a single fixing's column is not tried again.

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
    rounds
        Re-optimisations of the master after a batch of fixings.
    lp_value
        The last restricted LP value (a heuristic value, not a bound).
    """

    positive: set[int] = field(default_factory=set)
    hint: tuple[Sortie, ...] = ()
    hint_classes: tuple[int, ...] = ()
    integral: bool = False
    steps: int = 0
    rounds: int = 0
    lp_value: float | None = None


def dive(cg: ColumnGeneration, *, deadline: Callable[[], bool], max_steps: int = 100,
         max_inner: int = 50, batch_threshold: float | None = 0.3) -> DiveResult:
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
    batch_threshold
        Also fix, in the same step, the fractional sorties whose fractional part is at least this
        (None: one sortie per step).
    """
    master = cg.master
    out = DiveResult()
    tabu: set[int] = set()
    last: list[tuple[int, float]] = []       # the last step's fixings and their previous bounds
    single = False                           # the last batch failed: fix one sortie next
    try:
        while out.steps <= max_steps and not deadline():
            sol = cg.reoptimise("dive", max_inner, deadline)
            if sol is None:
                break
            if sol.status != "optimal":       # the fixing made the master infeasible: undo
                if not last:
                    break
                for j, prev in last:
                    master.set_lower(j, prev)
                if len(last) == 1:
                    tabu.add(last[0][0])
                else:
                    single = True
                last = []
                continue
            out.lp_value = sol.objective
            x = sol.x
            by_path: dict[tuple[object, ...], float] = defaultdict(float)

            key = master.pool.path_key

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
            batch = [j]
            if batch_threshold is not None and not single:
                batch += [i for i in frac if i != j
                          and x[i] - math.floor(x[i] + _FRAC) >= batch_threshold]
            single = False
            last = [(i, low.get(i, 0.0)) for i in batch]
            for i in batch:
                master.set_lower(i, float(math.ceil(x[i] - _FRAC)))
            out.steps += len(batch)
            out.rounds += 1
    finally:
        master.clear_lower()
    return out


__all__ = ["DiveResult", "dive"]
