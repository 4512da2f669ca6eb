"""What a plan is, how it is judged, and the direct formulations."""

from .plan import (
    OMEGA,
    Plan,
    PlanError,
    Service,
    Sortie,
    Transfer,
    UavClass,
    UavSchedule,
    load_plan,
    plan_from_dict,
)

__all__ = [
    "OMEGA",
    "Plan",
    "PlanError",
    "Service",
    "Sortie",
    "Transfer",
    "UavClass",
    "UavSchedule",
    "load_plan",
    "plan_from_dict",
]
