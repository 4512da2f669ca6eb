"""The fleet-size experiment: tasks, decisions by proofs only, one single-service solve."""

from __future__ import annotations

import math

import pandas as pd

from experiments.fleet_size import (
    decide,
    fleet_tasks,
    single_service_classes,
    smallest_sufficient,
)
from experiments.tasks import Task, run_task


def _row(n: int, policy: str, status: str, theta: float | None, bound: float | None,
         classes: str = "") -> dict[str, object]:
    return {"seed": 1, "uavs": n, "policy": policy, "classes": classes, "status": status,
            "feasible": theta is not None, "theta": theta, "bound": bound}


def test_tasks_cover_every_split() -> None:
    ts = fleet_tasks("sf-micro", [1, 3], time_limit=5.0)
    assert len(ts) == (1 + 2) + (1 + 4)
    splits = {t.classes for t in ts if t.uavs == 3 and t.policy == "fixed"}
    assert splits == {single_service_classes(a, 3 - a) for a in range(4)}
    assert all(t.policy == "flexible" and not t.classes for t in ts if t.policy != "fixed")


def test_decisions_use_proofs_only() -> None:
    df = pd.DataFrame([
        _row(1, "flexible", "feasible", 0.10, 0.25),           # bound < 0.3: insufficient
        _row(2, "flexible", "feasible", 0.20, 0.40),           # neither: undecided
        _row(3, "flexible", "feasible", 0.31, 0.55),           # plan >= 0.3: sufficient
        _row(2, "fixed", "infeasible", None, None, "a"),       # proven infeasible
        _row(2, "fixed", "feasible", 0.05, 0.28, "b"),         # bound < 0.3
        _row(3, "fixed", "feasible", 0.12, 0.29, "a"),
        _row(3, "fixed", "no_plan", None, None, "b"),          # no proof: undecided
    ])
    d = decide(df, 0.3).set_index(["kind", "uavs"])["decision"].to_dict()
    assert d == {("multiservice", 1): "insufficient", ("multiservice", 2): "undecided",
                 ("multiservice", 3): "sufficient", ("single-service", 2): "insufficient",
                 ("single-service", 3): "undecided"}
    best = smallest_sufficient(decide(df, 0.3))
    assert best == {(1, "multiservice"): 3, (1, "single-service"): None}
    dec = decide(df, 0.3).set_index(["kind", "uavs"])
    assert dec.loc[("single-service", 2), "best_theta"] == 0.05     # the feasible split's θ
    assert math.isnan(dec.loc[("single-service", 3), "best_theta"]) is False
    assert dec.loc[("multiservice", 3), "bound"] == 0.55


def test_a_single_service_solve_respects_its_classes() -> None:
    t = Task("fleet-size", "sf-micro", 2, "cg", "fixed", time_limit_s=8.0,
             classes=single_service_classes(1, 1))
    row = run_task(t)
    assert row["feasible"] and row["classes"] == t.classes and row["bound"] >= row["J"] - 1e-9


def test_a_compact_row_under_the_fixed_thirds() -> None:
    # the compact MILP takes the paper's thirds when no classes are given
    row = run_task(Task("flexible-vs-fixed", "sf-micro", 3, "compact", "fixed",
                        time_limit_s=5.0))
    assert row["method"] == "compact" and row["limit"] in ("time", "none")
    assert row["bound"] is not None and (row["J"] is None or row["J"] <= row["bound"] + 1e-9)
