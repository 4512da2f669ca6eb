"""The integer master of one solve, replayed under variants on the very same input.

A whole solve's J at 300 s turns on everything before and after its integer master, so whole
solves (``solve_variants.py``) separate the integer master's settings only with many runs.
Here ``capture`` runs one solve up to its in-process integer master and saves that call's
input (the candidates, the hint, the time limit and every other argument
:func:`decomp.solve` passes to :func:`formulations.repair.repair`) to a pickle; ``replay``
then calls :func:`~formulations.repair.repair` on it once per variant and round, one call at a
time, each plan checked. The captured solve runs without the concurrent master and the twin
(no other process beside it; on sf-large with 15 UAVs neither changes what reaches the
integer master). Usage::

    python benchmarks/integer_replay.py capture --instance sf-large --uavs 15 --time 300 \\
        --out benchmarks/results/integer_large15.pkl
    python benchmarks/integer_replay.py replay benchmarks/results/integer_large15.pkl \\
        --variant base --variant twin --variant "twin,aggressive_heuristics=false" \\
        --repeat 1 --out benchmarks/results/integer_replay_large15.csv

With ``--plans DIR`` each call's checked plan is also saved, as ``DIR/V-R.plan.json``.

A variant is ``base`` (the call as captured: the in-process master's SCIP parameters),
``twin`` (the twin's, :data:`decomp.solve.TWIN_PARAMS` on top) or either followed by
comma-separated ``NAME=VALUE``: a name with a ``/`` is a SCIP parameter (e.g.
``randomization/randomseedshift=2``), any other one of :data:`REPAIR_ARGS` (e.g.
``rounding=None``, ``time_limit=60``, ``floor=0.02:0.1``: the objective of fix-and-reprice's
moves on a plateau, ``J + weight · mean_p min(σ_p, level)``). ``None``, ``true``/``false``,
integers and floats are understood; a repair argument's value must be of its kind
(``aggressive_heuristics=flase`` is an error, not a true string).
"""

from __future__ import annotations

import argparse
import importlib
import math
import pickle
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from root_runs import alternating_rounds

import instances
from decomp.pricing.fast import warm_up
from decomp.solve import TWIN_PARAMS, SolveParams
from formulations.check import check
from formulations.repair import repair

#: The module decomp.solve (the package's ``decomp.solve`` is the function), to wrap in.
SOLVE_MODULE = importlib.import_module("decomp.solve")

#: The arguments of :func:`formulations.repair.repair` a variant may set, and their kinds.
REPAIR_ARGS: dict[str, str] = {
    "aggressive_heuristics": "bool", "relay_columns": "bool", "rounding_max_free": "int",
    "rounding": "number or None", "stall_s": "number or None", "time_limit": "number",
    "gap": "number or None", "floor": "level:weight or None"}

#: The keys of a captured record.
RECORD_KEYS = ("instance", "uavs", "solve_time_limit", "sorties", "kwargs")


class _Captured(Exception):
    """Raised from the wrapped integer master once its input is saved: the solve stops."""


def capture(instance: str, uavs: int, time_limit: float, out: Path) -> dict[str, Any]:
    """Solve ``instance`` with ``uavs`` UAVs until its first in-process integer master and
    save that call's input to ``out``; the saved record."""
    inst = instances.load(instance)
    real = SOLVE_MODULE.repair
    saved: dict[str, Any] = {}

    def grab(inst_: instances.Instance, n: int, sorties: Any, **kw: Any) -> Any:
        if "rounding_lp_paths" not in kw:   # only the integer master's (not a step's)
            raise RuntimeError("the first integer master of the solve was not the "
                               "in-process one (decomp.solve changed?)")
        saved.update(instance=instance, uavs=n, solve_time_limit=time_limit,
                     sorties=list(sorties), kwargs=kw)
        raise _Captured

    params = SolveParams(concurrent=False, integer_twin=False)
    setattr(SOLVE_MODULE, "repair", grab)  # noqa: B010 - a module attribute mypy cannot see
    try:
        SOLVE_MODULE.solve(inst, uavs, time_limit=time_limit, params=params)
    except _Captured:
        pass
    finally:
        setattr(SOLVE_MODULE, "repair", real)  # noqa: B010
    if not saved:
        raise RuntimeError(f"{instance} with {uavs} UAVs: the solve ended before its "
                           "integer master")
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("wb") as f:
        pickle.dump(saved, f)
    return saved


def _value(text: str) -> Any:
    low = text.strip().lower()
    if low == "none":
        return None
    if low in ("true", "false"):
        return low == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text.strip()


def _typed(name: str, text: str, spec: str) -> Any:
    """``text`` as the kind :data:`REPAIR_ARGS` gives ``name`` (a typo is an error, not a
    string: ``"flase"`` would be true)."""
    kind, value = REPAIR_ARGS[name], _value(text)
    if kind == "level:weight or None":
        return _floor(name, text, spec, value)
    ok = {"bool": isinstance(value, bool),
          "int": isinstance(value, int) and not isinstance(value, bool),
          "number": isinstance(value, (int, float)) and not isinstance(value, bool),
          "number or None": value is None or (isinstance(value, (int, float))
                                              and not isinstance(value, bool))}[kind]
    if not ok:
        raise ValueError(f"variant {spec!r}: {name}={text.strip()!r} is not a {kind}")
    return value


def _floor(name: str, text: str, spec: str, value: Any) -> tuple[float, float] | None:
    """``LEVEL:WEIGHT`` as repair's ``floor`` pair (both finite numbers ≥ 0; LEVEL in J's
    units, not a fraction of the bound), or None."""
    if value is None:
        return None
    level, colon, weight = text.strip().partition(":")
    try:
        pair = (float(level), float(weight)) if colon else None
    except ValueError:
        pair = None
    if pair is None or not all(math.isfinite(v) and v >= 0 for v in pair):
        raise ValueError(f"variant {spec!r}: {name}={text.strip()!r} is not LEVEL:WEIGHT "
                         "(two finite numbers >= 0) or None")
    return pair


def load_record(path: Path) -> dict[str, Any]:
    """A record saved by :func:`capture`; ValueError naming what is wrong with it."""
    try:
        with path.open("rb") as f:
            record = pickle.load(f)
    except Exception as exc:  # noqa: BLE001 - unpickling fails in many ways, each one message
        raise ValueError(f"cannot read {path}: {exc}") from exc
    if not isinstance(record, dict) or not all(k in record for k in RECORD_KEYS) or \
            not isinstance(record["kwargs"], dict):
        raise ValueError(f"{path} is not a record of integer_replay.py capture (it needs "
                         f"{', '.join(RECORD_KEYS)})")
    return record


def parse_variant(spec: str, kwargs: dict[str, Any]) -> dict[str, Any]:
    """The keyword arguments of :func:`~formulations.repair.repair` for ``spec`` on top of
    the captured ``kwargs`` (module doc)."""
    head, *rest = [part.strip() for part in spec.split(",")]
    if head not in ("base", "twin"):
        raise ValueError(f"variant {spec!r}: it starts with 'base' or 'twin', not {head!r}")
    out = dict(kwargs)
    scip = dict(out.get("params") or {})
    if head == "twin":
        scip.update(TWIN_PARAMS)
    for part in rest:
        name, eq, text = part.partition("=")
        name = name.strip()
        if not eq or not name:
            raise ValueError(f"variant {spec!r}: {part!r} is not NAME=VALUE")
        if "/" in name:
            scip[name] = _value(text)
        elif name in REPAIR_ARGS:
            out[name] = _typed(name, text, spec)
        else:
            raise ValueError(f"variant {spec!r}: {name!r} is neither a SCIP parameter (with "
                             f"a '/') nor one of {', '.join(REPAIR_ARGS)}")
    out["params"] = scip or None
    return out


def replay(record: dict[str, Any], spec: str, round_: int,
           inst: instances.Instance | None = None,
           plan_out: Path | None = None) -> dict[str, object]:
    """One call of the integer master on the captured input under ``spec`` (``inst``: the
    record's instance, loaded once by the caller); its row (the plan checked, its J the
    checker's and the MILP's alike). With ``plan_out``, the plan is saved there (a plan JSON
    file, e.g. a start plan for ``lns_from_plan.py``; nothing when the call found none)."""
    kwargs = parse_variant(spec, record["kwargs"])
    if inst is None:
        inst = instances.load(record["instance"])
    t = time.perf_counter()
    r = repair(inst, record["uavs"], record["sorties"], **kwargs)
    wall = time.perf_counter() - t
    if r.plan is not None:
        rep = check(inst, r.plan)
        if not rep.feasible or r.objective is None or abs(rep.objective - r.objective) > 1e-6:
            raise RuntimeError(f"variant {spec}: the plan does not pass the checker")
        if plan_out is not None:
            r.plan.save(inst, plan_out)
    return {"instance": record["instance"], "uavs": record["uavs"], "variant": spec,
            "round": round_, "limit_s": kwargs.get("time_limit"), "status": r.status,
            "selection_status": r.meta.get("selection_status") or "",
            "J": "" if r.objective is None else round(r.objective, 6),
            "n_paths": r.n_paths,
            "rounding_s": "" if r.meta.get("rounding_s") is None else r.meta["rounding_s"],
            "wall_s": round(wall, 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    cap = sub.add_parser("capture", help="save one solve's integer master input")
    cap.add_argument("--instance", required=True)
    cap.add_argument("--uavs", type=int, required=True)
    cap.add_argument("--time", type=float, required=True, help="the solve's time limit (s)")
    cap.add_argument("--out", type=Path, required=True)
    rep = sub.add_parser("replay", help="the integer master on a saved input, per variant")
    rep.add_argument("input", type=Path)
    rep.add_argument("--variant", action="append", required=True)
    rep.add_argument("--repeat", type=int, default=1)
    rep.add_argument("--out", type=Path)
    rep.add_argument("--plans", type=Path, help="a folder to save each call's plan in, as "
                     "V-R.plan.json (V: the variant's position from 1, R: the round from 0)")
    a = ap.parse_args(argv)
    try:
        if a.command == "capture":
            if a.uavs < 1 or not a.time > 0:
                raise ValueError("--uavs must be >= 1 and --time > 0")
            instances.load(a.instance)
            if not a.out.parent.is_dir():       # found now, not after the solve
                raise ValueError(f"--out: no folder {a.out.parent}")
        else:
            record = load_record(a.input)
            inst = instances.load(record["instance"])
            for spec in a.variant:
                parse_variant(spec, record["kwargs"])
            if a.repeat < 1:
                raise ValueError("--repeat must be >= 1")
            if a.plans is not None and not a.plans.is_dir():
                raise ValueError(f"--plans: no folder {a.plans}")
    except (ValueError, OSError, instances.InputError) as exc:
        print(f"integer_replay: {exc}", file=sys.stderr)
        return 2
    warm_up()
    if a.command == "capture":
        try:
            saved = capture(a.instance, a.uavs, a.time, a.out)
        except RuntimeError as exc:
            print(f"integer_replay: {exc}", file=sys.stderr)
            return 1
        print(f"{len(saved['sorties'])} candidates, limit {saved['kwargs']['time_limit']:.1f} s,"
              f" {len(saved['kwargs'].get('hint') or [])} hint sorties: {a.out}")
        return 0
    position = {spec: i for i, spec in reversed(list(enumerate(a.variant, 1)))}

    def one(spec: str, r: int) -> dict[str, object]:
        path = None if a.plans is None else a.plans / f"{position[spec]}-{r}.plan.json"
        return replay(record, spec, r, inst, path)

    js = alternating_rounds(a.variant, a.repeat, one, a.out)
    for spec, values in js.items():
        if values:
            print(f"{spec}: median J {statistics.median(values):.6f} ({len(values)} calls)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
