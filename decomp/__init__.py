"""Column generation for multiservice UAV missions (branch-and-price with a proven bound).

The entry point is :func:`solve`::

    import instances, decomp
    result = decomp.solve(instances.load("sf-small"), uavs=6,
                          stop=decomp.GapReached(0.005) | decomp.MaxIterations(300),
                          time_limit=120)
    result.plan, result.objective, result.bound, result.gap
"""

from .params import SolveParams, parse_params
from .result import Incumbent, Result
from .solve import solve
from .stop import AnyOf, GapReached, MaxIterations, MaxRuntime, NoImprovement, StoppingCriterion

__all__ = ["AnyOf", "GapReached", "Incumbent", "MaxIterations", "MaxRuntime", "NoImprovement",
           "Result", "SolveParams", "StoppingCriterion", "parse_params", "solve"]
