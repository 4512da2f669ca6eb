"""The outcome of :func:`decomp.solve`: a checked plan, a valid bound and the statistics."""

from __future__ import annotations

import bisect
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from formulations.check import CheckReport
from formulations.plan import Plan

from .generation import Iteration
from .stop import relative_gap

if TYPE_CHECKING:
    import pandas as pd

#: Statuses of a :class:`Result`.
STATUSES = ("optimal", "feasible", "infeasible", "no_plan")

#: J and the bound agree to this (relative): the gap is closed.
GAP_CLOSED = 1e-6


class Incumbent(NamedTuple):
    """One rise of a solve's incumbent (:attr:`Result.incumbents`)."""

    #: Seconds since the solve started, when the solve took the plan (the concurrent
    #: master's when its result was collected, not when its search found it).
    time_s: float
    #: The plan's J, the checker's.
    objective: float
    #: The step that found the plan (as :attr:`Result.source`).
    source: str


@dataclass
class Result:
    """A column generation solve (price-and-branch, then branch-and-price).

    Attributes
    ----------
    status
        ``optimal`` only when the plan's J meets the proven bound (relative gap ≤ 1e-6, or
        bound − J ≤ 1e-7, the bound's precision; never called optimal otherwise),
        ``feasible`` for a checked plan with an open gap,
        ``infeasible`` when some delivery can be served by no sortie at all (proven by phase one),
        ``no_plan`` when no feasible plan was found in time.
    plan
        The best plan, accepted by the checker, or None.
    objective
        J of ``plan`` as the checker computes it, or None.
    bound
        The least valid upper bound on J found (Lagrangian bounds of exact pricing rounds and the
        root LP value at convergence), or None.
    gap
        ``(bound − objective) / bound``, or None.
    lp_value
        The root master's value when column generation converged (then within the tolerance
        ``SolveParams.lp_tol`` of ``bound``), else None.
    lp_converged
        Whether the root column generation ended proven: no sortie improves the master, or the
        least bound is within ``SolveParams.lp_tol`` of the master's value.
    stopped_by
        Why the root column generation ended: ``converged``, ``criterion`` (a stopping criterion),
        ``time_limit`` (its share of the time limit), ``interrupt``, ``infeasible`` or
        ``lp_error`` (the LP solver failed; ``message`` says how).
    source
        Which step produced the plan: ``integer-master``, ``concurrent-integer-master`` (the
        one in a second process, ``SolveParams.concurrent``), ``integer-twin`` (the integer
        master's twin, ``SolveParams.integer_twin``), ``branch-and-price``,
        ``fix-and-reprice``, ``greedy`` (the constructive plan was better),
        ``heuristic:SETTING`` (the insertion heuristic's plan was better), or ``none``.
    report
        The checker's report of ``plan``.
    iterations
        Per-iteration statistics (:class:`~decomp.generation.Iteration`).
    timings
        Seconds per phase (``compile``: compiling the pricing kernels before the clock
        started, about 15 s on the first run after an installation, else under 0.5 s; then
        ``start``, ``lp``, ``dive``, ``integer``, ``branch``, ``lns``, ``concurrent``: the
        concurrent integer master's wall time, ``twin``: the integer master's twin's
        (``SolveParams.integer_twin``), ``total``: all but ``compile``).
    counts
        Sizes: ``columns`` in the pool, ``paths`` of the integer master, ``dive_steps``,
        ``dive_rounds``, ``bp_skipped`` (1 when the tree was left out), ``bp_to_lns`` (1 when its
        share went to fix-and-reprice), ``concurrent`` (1 when a concurrent integer master ran),
        ``twin`` (1 when the integer master's twin ran), ``lns_tried``, ``lns_improved`` and
        ``lns_lifted`` (fix-and-reprice's steps, single UAVs or pairs, those that raised the J of
        the plan their search started from, and those that moved the plan on a plateau of θ without
        raising J: ``SolveParams.lns_lift``), ``lns_restarted`` (its starts again from other plans
        after local optima: ``SolveParams.lns_restarts``), ``lns_adopted`` (its steps that went on
        from a better plan of the concurrent master), ``concurrent_into_lns`` (1 when that master
        searched on beside fix-and-reprice: ``SolveParams.concurrent_into_lns``), and the tree's
        ``bp_nodes``, ``bp_open``, ``bp_unresolved``, ``bp_complete``, ``bp_paced`` (1 when it
        stopped for its pace), ``bp_stalled`` (1 when it stopped because its bound fell too slowly,
        in its share or resumed, with fix-and-reprice's restarts waiting) and ``bp_resumed`` (1 when
        it went on after fix-and-reprice, in the time left).
    message
        A note for the user (what stopped, what was skipped).
    incumbents
        Each rise of the incumbent in order (:class:`Incumbent`: when, J, which step), the
        last one ``plan``'s: where a time-limited solve's plan came from, and how J grew.
    """

    status: str
    plan: Plan | None
    objective: float | None
    bound: float | None
    gap: float | None
    lp_value: float | None
    lp_converged: bool
    stopped_by: str
    source: str
    report: CheckReport | None = None
    iterations: list[Iteration] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    counts: dict[str, int] = field(default_factory=dict)
    message: str = ""
    incumbents: list[Incumbent] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status {self.status!r} is not one of {STATUSES}")
        if (self.plan is None) != (self.objective is None):
            raise ValueError("a plan and its objective come together")
        if self.plan is not None and (self.report is None or not self.report.feasible):
            raise ValueError("a result's plan must be accepted by the checker")
        if self.report is not None and self.objective is not None and \
                abs(self.report.objective - self.objective) > 1e-9:
            raise ValueError("the objective must be the checker's J")
        if self.objective is not None and self.bound is not None and \
                self.objective > self.bound + 1e-6:
            raise ValueError(f"J {self.objective} above the bound {self.bound}: the bound is "
                             "not valid")
        if self.status == "optimal" and (self.gap is None or self.gap > GAP_CLOSED):
            raise ValueError("optimal needs a closed gap")
        if self.incumbents:
            self._check_incumbents()

    def _check_incumbents(self) -> None:
        inc = self.incumbents
        if any(b.objective <= a.objective or b.time_s < a.time_s
               for a, b in zip(inc, inc[1:], strict=False)):
            raise ValueError("the incumbents' J must rise, in time order")
        last = inc[-1]
        if self.objective is None or abs(last.objective - self.objective) > 1e-9 or \
                last.source != self.source:
            raise ValueError("the last incumbent must be the result's plan (its J and source)")

    def stats_frame(self) -> pd.DataFrame:
        """The per-iteration statistics as a table (one row per iteration).

        The columns are the fields of :class:`~decomp.generation.Iteration` and, as in the
        progress line, ``best_objective`` (the incumbent's J when the iteration ended, from
        :attr:`incumbents`; empty before the first plan) and ``gap`` (the relative gap
        between ``upper_bound`` and it; empty without either).
        """
        import pandas as pd

        cols = list(Iteration.__dataclass_fields__)
        frame = pd.DataFrame([asdict(it) for it in self.iterations], columns=cols)
        times = [inc.time_s for inc in self.incumbents]
        best: list[float | None] = []
        for it in self.iterations:
            k = bisect.bisect_right(times, it.time_s)
            best.append(self.incumbents[k - 1].objective if k else None)
        frame["best_objective"] = pd.Series(best, dtype="float64")
        frame["gap"] = pd.Series(
            [None if b is None or it.upper_bound is None else relative_gap(it.upper_bound, b)
             for it, b in zip(self.iterations, best, strict=True)], dtype="float64")
        return frame

    def to_csv(self, path: str | Path) -> None:
        """Write :meth:`stats_frame` as CSV."""
        self.stats_frame().to_csv(path, index=False)

    def summary(self) -> dict[str, Any]:
        """The result's scalars as a JSON-ready dict (without the plan and the iterations)."""
        return {"status": self.status, "objective": self.objective, "bound": self.bound,
                "gap": self.gap, "lp_value": self.lp_value, "lp_converged": self.lp_converged,
                "stopped_by": self.stopped_by, "source": self.source,
                "iterations": len(self.iterations), "timings": dict(self.timings),
                "counts": dict(self.counts), "message": self.message,
                "incumbents": [i._asdict() for i in self.incumbents]}


__all__ = ["GAP_CLOSED", "STATUSES", "Incumbent", "Result"]
