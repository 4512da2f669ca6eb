"""One solve of an experiment, and what it reports (one row of the results table)."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from importlib import metadata
from typing import Any

from formulations.check import CheckReport, check
from instances import Instance, load
from instances.scenario import DEFAULT_SEED, generate

#: Columns every row has, in this order (MODEL.md 5 metrics, provenance, limits).
COLUMNS = [
    "experiment", "instance", "seed", "variant", "uavs", "method", "policy", "setting", "classes",
    "time_limit_s", "work_limit", "instance_hash", "status", "feasible", "J", "theta",
    "sigma_coverage", "sigma_monitoring", "phi_coverage", "phi_monitoring", "payload_radio",
    "payload_camera", "payload_deliveries", "energy_wh", "energy_charges", "deliveries_served",
    "deliveries_total", "uavs_used", "sorties", "bound", "gap", "limit", "wall_s",
    "uavdecomp_version", "pyscipopt_version", "highspy_version", "casadi_version",
]


@dataclass(frozen=True)
class Task:
    """One solve: which instance (bundled size and generator seed; ``variant`` names a change
    such as ``s_monitoring=0``), fleet, method and its options (``classes``: the ``fixed``
    policy's classes in the ``--classes`` syntax, default the paper's thirds), and the limits.
    ``concurrent`` is :attr:`decomp.solve.SolveParams.concurrent`, and without it the pricing
    runs on one thread (:attr:`~decomp.solve.SolveParams.pricing_threads`; the runner turns it
    off when solves run side by side: they use the cores already); it is no part of the task's
    key."""

    experiment: str
    instance: str
    uavs: int
    method: str
    policy: str = "full"
    setting: str = ""
    seed: int = DEFAULT_SEED
    variant: str = ""
    time_limit_s: float | None = None
    work_limit: int | None = None
    classes: str = ""
    concurrent: bool = True

    def key(self) -> tuple[Any, ...]:
        """What identifies the solve in the results store (for ``--resume``)."""
        return (self.experiment, self.instance, self.seed, self.variant, self.uavs, self.method,
                self.policy, self.setting, self.classes)


def _version(pkg: str) -> str:
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:   # pragma: no cover - installed with the package
        return ""


def task_instance(task: Task) -> Instance:
    """The task's instance: the bundled one, another generator seed, or a variant of it."""
    size = task.instance.removeprefix("sf-")
    inst = load(task.instance) if task.seed == DEFAULT_SEED else generate(size, task.seed)
    if task.variant == "s_monitoring=0":
        import dataclasses

        import numpy as np

        spw = np.array(inst.data_per_work, dtype=float)
        spw[1] = 0.0
        inst = dataclasses.replace(inst, data_per_work=spw, name=f"{inst.name}-smon0")
    elif task.variant:
        raise ValueError(f"unknown variant {task.variant!r}")
    return inst


def _metrics(rep: CheckReport | None) -> dict[str, Any]:
    if rep is None:
        return {}
    return {"feasible": rep.feasible, "J": rep.objective, "theta": rep.theta,
            "sigma_coverage": rep.sigma_bar.get("coverage"),
            "sigma_monitoring": rep.sigma_bar.get("monitoring"),
            "phi_coverage": rep.phi.get("coverage"), "phi_monitoring": rep.phi.get("monitoring"),
            "payload_radio": rep.payload.get("radio"), "payload_camera": rep.payload.get("camera"),
            "payload_deliveries": rep.payload.get("deliveries"), "energy_wh": rep.energy_used,
            "energy_charges": rep.energy_charges, "deliveries_served": rep.deliveries_served,
            "deliveries_total": rep.deliveries_total, "uavs_used": rep.uavs_used,
            "sorties": rep.sorties}


def run_task(task: Task) -> dict[str, Any]:
    """Solve ``task`` and return its row (every plan through the checker). A module-level
    function, so that process pools and Dask workers can run it."""
    inst = task_instance(task)
    t0 = time.perf_counter()
    plan, bound, gap, status, limit = None, None, None, "no_plan", "none"
    if task.method == "heuristic":
        from formulations.heuristic import heuristic

        h = heuristic(inst, task.uavs, setting=task.setting or None)
        plan, status = h.plan, h.status
    elif task.method == "cg":
        from decomp.solve import SolveParams, solve
        from decomp.stop import MaxIterations
        from formulations.policy import parse_classes

        classes = parse_classes(task.classes, task.uavs) if task.classes else None
        r = solve(inst, task.uavs, policy=task.policy, classes=classes,
                  time_limit=task.time_limit_s,
                  stop=MaxIterations(task.work_limit) if task.work_limit else None,
                  params=SolveParams(concurrent=task.concurrent,
                                     pricing_threads=None if task.concurrent else 1))
        plan, bound, gap, status = r.plan, r.bound, r.gap, r.status
        limit = {"time_limit": "time", "criterion": "work"}.get(r.stopped_by, r.stopped_by)
    elif task.method == "compact":
        from formulations.compact import solve_compact
        from formulations.policy import default_classes, parse_classes

        cls = None
        if task.policy == "fixed":
            cls = parse_classes(task.classes, task.uavs) if task.classes else \
                default_classes(task.uavs)
        c = solve_compact(inst, task.uavs, policy=task.policy, classes=cls,
                          time_limit=task.time_limit_s, node_limit=task.work_limit)
        plan, bound, gap, status = c.plan, c.bound, c.gap, c.status
        limit = ("none" if c.status == "optimal" else "time" if c.status == "time_limit"
                 else "work" if task.work_limit else "none")
    else:
        raise ValueError(f"unknown method {task.method!r}")
    rep = check(inst, plan) if plan is not None else None
    row: dict[str, Any] = {c: None for c in COLUMNS}
    row.update({k: v for k, v in asdict(task).items() if k in row})
    row.update(instance_hash=inst.content_hash, status=status, bound=bound, gap=gap,
               limit=limit, wall_s=time.perf_counter() - t0,
               uavdecomp_version=_version("uavdecomp"), pyscipopt_version=_version("pyscipopt"),
               highspy_version=_version("highspy"), casadi_version=_version("casadi"))
    row.update(_metrics(rep))
    return row
