"""Stored optima of the compact MILP on the bundled instances, for other solvers' tests.

A plain module (no tests): column generation and the heuristics compare against these values;
``tests/formulations/test_compact_slow.py`` (``python -m pytest -m slow``) recomputes them.
All values are J (MODEL.md 4), proven optimal by SCIP (gap 0), on the bundled ``sf-micro``
(content hash :data:`SF_MICRO_HASH`), with the default settings of ``solve_compact``
(symmetry breaking by take-off epoch, ``DEFAULT_PARAMS``, polishing LP).
"""

from __future__ import annotations

from typing import Any

from formulations.plan import UavClass

#: Content hash of the bundled sf-micro these values belong to.
SF_MICRO_HASH = "da08b26663f28fe9"

#: Flexible policy, by fleet size. Produced by
#: ``solve_compact(instances.load("sf-micro"), n)`` (default settings):
#: n = 2 in 21 s, n = 3 in 52 s wall on the project's 2-core machine.
SF_MICRO_OPTIMUM: dict[int, float] = {
    2: 0.3467952576843096,
    3: 0.5662157496078986,
}

#: The sorties of an optimal plan of sf-micro with 2 UAVs under ``flexible`` (J =
#: SF_MICRO_OPTIMUM[2]), as (start depot, start epoch, end depot, end epoch, path,
#: equipment, items, serves); from ``uavdecomp solve sf-micro --uavs 2 --method compact
#: --plan P`` (9.3 s, 595 nodes). The first is not in the root pool of the column generation.
SF_MICRO_2_OPTIMAL_SORTIES: list[tuple[Any, ...]] = [
    (0, 0, 0, 6, (1, 3, 1, 3, 2), ("radio", "camera"), (1,), ((1, 5),)),
    (0, 6, 0, 8, (2,), ("radio", "camera"), (2,), ((2, 7),)),
    (0, 0, 0, 8, (2, 4, 2, 2, 3, 1, 1), ("radio", "camera"), (0,), ((0, 2),)),
]

#: The paper's ``fixed`` thirds for 3 UAVs: one radio-only, one camera-only, one radio+camera
#: UAV (every class may do every mission). NB: sf-micro has s(monitoring) = 2 > 0, so the
#: camera-only UAV, which has no radio, cannot offload its video (MODEL 3.12) and cannot monitor.
SF_MICRO_FIXED_CLASSES: list[tuple[UavClass, int]] = [
    (UavClass("radio", ("radio",)), 1),
    (UavClass("camera", ("camera",)), 1),
    (UavClass("both", ("radio", "camera")), 1),
]

#: The paper's ``fixed`` rule for 2 UAVs (:func:`formulations.policy.default_classes`: the
#: two UAVs left over after no whole third go to radio+camera, then to radio): one radio-only
#: and one radio+camera UAV.
SF_MICRO_FIXED2_CLASSES: list[tuple[UavClass, int]] = [
    (UavClass("radio", ("radio",)), 1),
    (UavClass("both", ("radio", "camera")), 1),
]

#: The fixed classes by fleet size.
SF_MICRO_FIXED_CLASSES_BY_N: dict[int, list[tuple[UavClass, int]]] = {
    2: SF_MICRO_FIXED2_CLASSES,
    3: SF_MICRO_FIXED_CLASSES,
}

#: Fixed policy with :data:`SF_MICRO_FIXED_CLASSES_BY_N`, by fleet size. Produced by
#: ``solve_compact(instances.load("sf-micro"), n, policy="fixed",
#: classes=SF_MICRO_FIXED_CLASSES_BY_N[n])`` (default settings): proven optimal in 11 s wall,
#: 9 nodes (n = 3), and in 4.4 s wall, beside another solve (n = 2, 2026-12-25).
SF_MICRO_FIXED_OPTIMUM: dict[int, float] = {
    2: 0.24557014861818377,
    3: 0.3078086416522931,
}

#: Full policy (radio and camera whenever airborne), by fleet size. Produced by
#: ``solve_compact(instances.load("sf-micro"), n, policy="full")`` (default settings), in
#: ``benchmarks/cg_vs_compact.py --case sf-micro:2,3 --policies full``: proven optimal in 14 s
#: (n = 2) and 36 s (n = 3) wall. The same values as the flexible optima: on sf-micro the optimal
#: flexible plans fly radio and camera anyway.
SF_MICRO_FULL_OPTIMUM: dict[int, float] = {
    2: 0.3467952576843096,
    3: 0.5662157496078984,
}
