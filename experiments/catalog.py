"""The experiments: each a list of solves (``uavdecomp experiment NAME``).

- ``heuristic-settings`` — the paper's Fig. "large": sf-large, the three heuristic settings over
  the fleet sizes (from 5: fewer UAVs cannot serve sf-large's deliveries under the full policy).
- ``heuristic-vs-optimum`` — the paper's Fig. "small": sf-small, the privilege-coverage heuristic
  beside column generation (its plan and its bound) over fleets 3..9.
- ``flexible-vs-fixed`` — the paper's Fig. "onethird": sf-small, fleets 3..9, column generation
  and the compact MILP under the flexible and the fixed (thirds) policy, with the scenario's
  ``s(monitoring)`` and with ``s(monitoring) = 0`` (MODEL.md 3.12: a camera-only UAV cannot send
  its video otherwise).
- ``fleet-size`` — beyond the paper: sf-small, the smallest multiservice and single-service fleets
  that reach target satisfactions, decided by proofs only (:mod:`experiments.fleet_size`).
"""

from __future__ import annotations

from collections.abc import Sequence

from formulations.insertion import SETTINGS
from instances.scenario import DEFAULT_SEED

from .fleet_size import fleet_tasks
from .tasks import Task

EXPERIMENTS = ("heuristic-settings", "heuristic-vs-optimum", "flexible-vs-fixed", "fleet-size")
DEFAULT_FLEETS = {"heuristic-settings": list(range(5, 16)),
                  "heuristic-vs-optimum": list(range(3, 10)),
                  "flexible-vs-fixed": list(range(3, 10)),
                  "fleet-size": list(range(1, 13))}
#: Time limit of one column generation solve when none is given (s).
DEFAULT_TIME_LIMIT = 60.0


def tasks(name: str, *, fleets: Sequence[int] | None = None, seeds: int = 1,
          time_limit: float | None = None, work_limit: int | None = None) -> list[Task]:
    """The solves of experiment ``name``.

    Raises
    ------
    ValueError
        An unknown experiment, an empty fleet list or fewer than one seed.
    """
    if name not in EXPERIMENTS:
        raise ValueError(f"unknown experiment {name!r} ({', '.join(EXPERIMENTS)})")
    fl = list(DEFAULT_FLEETS[name] if fleets is None else fleets)
    if not fl or min(fl) < 1:
        raise ValueError("fleet sizes must be positive")
    if seeds < 1:
        raise ValueError("need at least one seed")
    tl = DEFAULT_TIME_LIMIT if time_limit is None and work_limit is None else time_limit
    if name == "fleet-size":
        return fleet_tasks("sf-small", fl, seeds=seeds, time_limit=tl, work_limit=work_limit)
    out: list[Task] = []
    for seed in range(DEFAULT_SEED, DEFAULT_SEED + seeds):
        if name == "heuristic-settings":
            out += [Task(name, "sf-large", n, "heuristic", "full", s, seed)
                    for s in SETTINGS for n in fl]
        elif name == "heuristic-vs-optimum":
            out += [Task(name, "sf-small", n, "heuristic", "full", "privilege-coverage", seed)
                    for n in fl]
            out += [Task(name, "sf-small", n, "cg", "full", "", seed, "", tl, work_limit)
                    for n in fl]
        else:
            # column generation, and the compact MILP beside it (the table's status says where
            # it proved optimality within the limit)
            out += [Task(name, "sf-small", n, method, pol, "", seed, var, tl, work_limit)
                    for method in ("cg", "compact") for var in ("", "s_monitoring=0")
                    for pol in ("flexible", "fixed") for n in fl]
    return out
