"""Solve options shared by the SCIP models (the compact MILP, the integer master)."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any

#: Seconds between two questions of :class:`StallWatch`'s ``stop_when``.
STOP_POLL_S = 0.2


def configure(model: Any, *, verbose: bool = False, time_limit: float | None = None,
              gap: float | None = None, node_limit: int | None = None, threads: int = 1,
              params: Mapping[str, Any] | None = None) -> None:
    """Set log, limits, threads and extra parameters on a pyscipopt ``model``.

    ``numerics/feastol`` is always 1e-7, so that the plans SCIP returns pass the checker's
    relative tolerance of 1e-6.
    """
    if not verbose:
        model.hideOutput()
    model.setParam("numerics/feastol", 1e-7)
    if time_limit is not None:
        model.setParam("limits/time", float(time_limit))
    if gap is not None:
        model.setParam("limits/gap", float(gap))
    if node_limit is not None:
        model.setParam("limits/nodes", int(node_limit))
    if threads > 1:
        model.setParam("lp/threads", int(threads))
    for name, value in (params or {}).items():
        model.setParam(name, value)


class StallWatch:
    """Interrupts a pyscipopt ``model``'s solves once its incumbent has not improved for
    ``stall_s`` seconds (checked at new incumbents, solved LPs and solved nodes; measured from
    the start of each solve), or once ``stop_when`` says so.

    A search that has a plan and stopped finding better ones gives its time back to the
    caller; a solve without a plan is never interrupted for a stall, nor one whose plans all
    have an objective of at most ``stall_above`` (the stall's clock starts at the first plan
    above it): e.g. plans that may serve nothing of the objective's main term, which a search
    can hold for seconds before it finds its first real plan. ``stop_when`` is asked,
    at most every :data:`STOP_POLL_S` seconds, with SCIP's best objective so far (None
    without a plan): e.g. whether a better plan has arrived from elsewhere.
    With ``stop_above`` it also interrupts the search at its first plan whose objective is
    above it (reason ``reached``): e.g. the first plan with θ > 0 when the caller has none.
    ``on_best`` is called with the objective of each new incumbent (e.g. to tell another
    process that the search still finds plans); an exception it raises stops the search and
    is kept in :attr:`error`, as one of ``stop_when``.
    :attr:`fired` tells whether it interrupted the last solve (SCIP's status is then
    ``userinterrupt``, as on Ctrl-C) and :attr:`reason` why: ``stalled``, ``stopped`` or
    ``reached``.
    An exception ``stop_when`` raises stops the search too and is kept in :attr:`error`
    for the caller to raise after it (SCIP would turn it into an unspecified error).
    """

    def __init__(self, model: Any, stall_s: float | None,
                 stop_when: Callable[[float | None], bool] | None = None,
                 stall_above: float | None = None,
                 stop_above: float | None = None,
                 on_best: Callable[[float], None] | None = None) -> None:
        from pyscipopt import SCIP_EVENTTYPE, Eventhdlr

        events = SCIP_EVENTTYPE.BESTSOLFOUND | SCIP_EVENTTYPE.LPSOLVED | \
            SCIP_EVENTTYPE.NODESOLVED
        best = SCIP_EVENTTYPE.BESTSOLFOUND
        watch = self
        self.stall_s = None if stall_s is None else float(stall_s)
        self.stop_when = stop_when
        self.stall_above = stall_above
        self.stop_above = stop_above
        self.on_best = on_best
        self.fired = False
        self.reason = ""
        self.error: BaseException | None = None
        self._last = self._polled = time.perf_counter()

        class _Handler(Eventhdlr):
            def eventinit(self) -> None:
                watch.fired, watch.reason = False, ""
                watch._last = watch._polled = time.perf_counter()
                self.model.catchEvent(events, self)

            def eventexit(self) -> None:
                self.model.dropEvent(events, self)

            def eventexec(self, event: Any) -> None:
                now = time.perf_counter()
                if watch.fired:
                    return
                if event.getType() == best:
                    watch._last = now
                    # (the new plan's own objective: at this event SCIP 10 has not yet
                    # updated its primal bound, which is the previous plan's)
                    if watch.on_best is None and watch.stop_above is None:
                        return
                    new = float(self.model.getSolObjVal(self.model.getBestSol()))
                    if watch.on_best is not None:
                        try:
                            watch.on_best(new)
                        except BaseException as e:  # noqa: BLE001  (SCIP would swallow it)
                            watch.error, watch.fired, watch.reason = e, True, "stopped"
                            self.model.interruptSolve()
                            return
                    if watch.stop_above is not None and new > watch.stop_above:
                        watch.fired, watch.reason = True, "reached"
                        self.model.interruptSolve()
                    return
                has_plan = self.model.getNSols() > 0
                stalling = has_plan and (watch.stall_above is None or
                                         float(self.model.getPrimalbound()) > watch.stall_above)
                if watch.stall_s is not None and stalling and now - watch._last > watch.stall_s:
                    watch.fired, watch.reason = True, "stalled"
                elif watch.stop_when is not None and now - watch._polled >= STOP_POLL_S:
                    watch._polled = now
                    try:
                        stop = watch.stop_when(float(self.model.getPrimalbound())
                                               if has_plan else None)
                    except BaseException as e:  # noqa: BLE001  (SCIP would swallow it)
                        watch.error, stop = e, True
                    if stop:
                        watch.fired, watch.reason = True, "stopped"
                if watch.fired:
                    self.model.interruptSolve()

        model.includeEventhdlr(_Handler(), "uavdecomp_stall", "stop a search that stalls")

    def rearm(self) -> None:
        """Before a resumed solve (SCIP goes on after an interrupt): not fired, and the stall's
        clock and the polling start again."""
        self.fired, self.reason = False, ""
        self._last = self._polled = time.perf_counter()
