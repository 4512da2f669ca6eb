"""Stopping criteria of the column generation loop: small composable callables.

A criterion is called once per iteration of the root column generation with the loop's
:class:`Progress` and returns True to stop. Criteria combine with ``|`` (stop when any says so)::

    stop = MaxRuntime(60) | GapReached(0.005) | NoImprovement(20)

The time limit of :func:`decomp.solve` is separate: it is shared between the phases (the LP
bound, the dive and the integer master), so that the integer step always has time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

#: Bound and J closer than this are equal: the bound's own precision (it carries the pricing
#: tie-break's slack, 2·max q·1e-9 per UAV and airborne epoch, about 1e-8 to 1e-7 on the bundled
#: instances). "Optimal" thus means J ≥ bound − max(1e-6·bound, 1e-7).
ABS_TOL = 1e-7


@dataclass(frozen=True)
class Progress:
    """What the loop knows after an iteration.

    Attributes
    ----------
    iteration
        Iterations done (master solves), from 1.
    elapsed_s
        Seconds since the solve started.
    upper_bound
        The least valid upper bound on J so far, or None.
    lower_bound
        J of the best checked plan so far, or None.
    lp_value
        The restricted master's value, or None in phase one.
    """

    iteration: int
    elapsed_s: float
    upper_bound: float | None
    lower_bound: float | None
    lp_value: float | None

    @property
    def gap(self) -> float | None:
        """``(UB − J) / UB``, 0 when both are 0, None without both."""
        if self.upper_bound is None or self.lower_bound is None:
            return None
        return relative_gap(self.upper_bound, self.lower_bound)


def relative_gap(upper: float, lower: float) -> float:
    """``max(0, (upper − lower) / upper)``; 0 when ``upper − lower <= ABS_TOL`` (LP round-off: a
    bound of 1e-17 over J = 0 is a closed gap) or ``upper <= 0`` (J is never negative)."""
    if upper <= 0.0 or upper - lower <= ABS_TOL:
        return 0.0
    return max(0.0, (upper - lower) / upper)


@runtime_checkable
class StoppingCriterion(Protocol):
    """Returns True when the loop should stop."""

    def __call__(self, progress: Progress) -> bool: ...


class _Combinable:
    def __or__(self, other: StoppingCriterion) -> AnyOf:
        return AnyOf(self, other)  # type: ignore[arg-type]


class AnyOf(_Combinable):
    """Stops when any of its criteria does."""

    def __init__(self, *criteria: StoppingCriterion) -> None:
        self.criteria = tuple(criteria)

    def __call__(self, progress: Progress) -> bool:
        # every criterion sees every iteration (NoImprovement keeps state)
        return any([c(progress) for c in self.criteria])

    def __repr__(self) -> str:
        return " | ".join(repr(c) for c in self.criteria)


@dataclass
class MaxRuntime(_Combinable):
    """Stops once ``seconds`` have passed."""

    seconds: float

    def __post_init__(self) -> None:
        if not self.seconds >= 0:
            raise ValueError(f"MaxRuntime: seconds must be >= 0, got {self.seconds}")

    def __call__(self, progress: Progress) -> bool:
        return progress.elapsed_s >= self.seconds


@dataclass
class MaxIterations(_Combinable):
    """Stops after ``iterations`` master solves."""

    iterations: int

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise ValueError(f"MaxIterations: iterations must be >= 1, got {self.iterations}")

    def __call__(self, progress: Progress) -> bool:
        return progress.iteration >= self.iterations


@dataclass
class GapReached(_Combinable):
    """Stops when the best plan is within ``gap`` (relative) of the upper bound."""

    gap: float

    def __post_init__(self) -> None:
        if not 0 <= self.gap < 1:
            raise ValueError(f"GapReached: gap must be in [0, 1), got {self.gap}")

    def __call__(self, progress: Progress) -> bool:
        g = progress.gap
        return g is not None and g <= self.gap


@dataclass
class NoImprovement(_Combinable):
    """Stops when the upper bound has not fallen by more than ``tol`` (relative) for
    ``iterations`` iterations in a row (a tailing-off guard)."""

    iterations: int
    tol: float = 1e-6
    _best: float = field(default=math.inf, repr=False)
    _since: int = field(default=0, repr=False)

    def __post_init__(self) -> None:
        if self.iterations < 1:
            raise ValueError(f"NoImprovement: iterations must be >= 1, got {self.iterations}")

    def __call__(self, progress: Progress) -> bool:
        ub = progress.upper_bound
        if ub is not None and (math.isinf(self._best)
                               or ub < self._best - self.tol * max(1.0, abs(self._best))):
            self._best, self._since = ub, 0
        else:
            self._since += 1
        return self._since >= self.iterations


__all__ = ["AnyOf", "GapReached", "MaxIterations", "MaxRuntime", "NoImprovement", "Progress",
           "StoppingCriterion", "relative_gap"]
