"""Whole solves under variants of :class:`decomp.solve.SolveParams`, repeated, alternating.

A time-limited solve's J moves between identical runs (SCIP's searches end on time, and which
plan a phase hands on changes what the next one finds), so one run per variant cannot separate
two settings. Here every variant is solved ``--repeat`` times, the variants alternating within
each round, so that the machine's noise falls on all of them alike. Each solve's plan is
checked (``decomp.solve`` does it; the script checks the plan again). One CSV row per solve,
then a summary per variant (median, least and greatest J). Usage::

    python benchmarks/solve_variants.py --instance sf-small --uavs 9 --time 30 --repeat 5 \\
        --variant base --variant lns_step_share=None \\
        --out benchmarks/results/solve_variants.csv

``--stats DIR`` (an existing folder) keeps each solve's per-iteration statistics there, one
CSV per solve (``<variant>-r<round>.csv``; :meth:`decomp.result.Result.to_csv`): where the
master LP, pricing and the rest took the time of each phase.

A variant is ``base`` (the defaults) or comma-separated ``FIELD=VALUE`` of ``SolveParams``
(``None``, ``true``/``false``, integers and floats are understood; e.g.
``lns_repair_s=5,lns_step_share=None``). An upper-case name is a numeric module constant of
:mod:`decomp.solve` instead, set for that variant's solves only (e.g. ``RESUME_MIN_S=20``: a
rule's threshold measured before it becomes a default), and ``MODULE.NAME`` one of another
module of :mod:`decomp` (e.g. ``lns.MIN_STEP_S=1e9``); a constant that another module
imports is set there too. ``--time 0`` solves without a time
limit (each phase's own limits then hold, e.g. ``bp_time_limit`` for the tree).
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import importlib
import inspect
import re
import statistics
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from root_runs import alternating_rounds

import instances
from decomp.params import parse_params
from decomp.pricing.fast import warm_up
from decomp.result import Result
from decomp.solve import POLICIES, SolveParams, solve
from formulations.check import check


def solve_constants(name: str = "solve") -> dict[str, int | float]:
    """The numeric upper-case constants that :mod:`decomp.solve` (or ``decomp.<name>``)
    defines itself (an imported one, such as ``GAP_CLOSED``, is read elsewhere too: setting
    it there alone would split the package's idea of it), with their values."""
    module = importlib.import_module(f"decomp.{name}")
    tree = ast.parse(Path(inspect.getsourcefile(module) or "").read_text())
    names = {t.id for node in tree.body if isinstance(node, ast.Assign | ast.AnnAssign)
             for t in (node.targets if isinstance(node, ast.Assign) else [node.target])
             if isinstance(t, ast.Name)}
    return {k: v for k in names if k.isupper()
            and isinstance(v := getattr(module, k), int | float) and not isinstance(v, bool)}


def split_variant(spec: str) -> tuple[dict[str, Any], dict[str, int | float]]:
    """``base`` or ``NAME=VALUE,...``: the keyword arguments of :class:`SolveParams`
    (:func:`decomp.parse_params`: each value by its field's type, ``none`` where allowed) and
    the module constants of :mod:`decomp.solve` (upper-case names; numbers only)."""
    if spec.strip() == "base":
        return {}, {}
    fields, consts = [], {}
    for part in spec.split(","):
        name, eq, value = (t.strip() for t in part.partition("="))
        mod, _, const = name.rpartition(".")
        if not (const.isupper() and eq):
            fields.append(part)
            continue
        try:
            own = solve_constants(mod or "solve")
        except ImportError:
            raise ValueError(f"variant {spec!r}: decomp.{mod} is not a module") from None
        if const not in own:
            raise ValueError(f"variant {spec!r}: {const} is not a numeric constant of "
                             f"decomp.{mod or 'solve'} (those: {', '.join(sorted(own))})")
        try:
            consts[name] = type(own[const])(value)
        except ValueError:
            kind = "an integer" if isinstance(own[const], int) else "a number"
            raise ValueError(f"variant {spec!r}: {name}={value!r} is not {kind}") from None
    if not fields:
        return {}, consts
    try:
        params = parse_params(fields)             # its own checks, before any solve runs
    except instances.InputError as e:
        raise ValueError(f"variant {spec!r}: {e}") from None
    return {k: getattr(params, k) for k in (p.partition("=")[0].strip() for p in fields)}, \
        consts


def parse_variant(spec: str) -> dict[str, Any]:
    """``base`` or ``FIELD=VALUE,...`` as keyword arguments of :class:`SolveParams` (a
    variant that sets module constants is refused: its caller would not apply them)."""
    kwargs, consts = split_variant(spec)
    if consts:
        raise ValueError(f"variant {spec!r}: module constants ({', '.join(consts)}) are "
                         "understood by solve_variants.py only")
    return kwargs


@contextlib.contextmanager
def constants(values: dict[str, int | float]) -> Iterator[None]:
    """:mod:`decomp.solve`'s constants (``NAME``) and other modules' (``lns.NAME``: of
    :mod:`decomp.lns`) set to ``values`` inside the block, restored after; also in every
    loaded module of :mod:`decomp` that imported the same object (``decomp.solve`` imports
    ``MIN_SEARCH_S`` from ``decomp.lns``), so that the package keeps one value of it."""
    where: list[tuple[Any, str, Any]] = []           # (module, name, the value to set)
    for k, v in values.items():
        mod, _, const = k.rpartition(".")
        home = importlib.import_module(f"decomp.{mod or 'solve'}")
        old = getattr(home, const)
        where += [(m, const, v) for name, m in list(sys.modules.items())
                  if (name == "decomp" or name.startswith("decomp.")) and m is not None
                  and getattr(m, const, None) is old]
    saved = [(m, const, getattr(m, const)) for m, const, _ in where]
    try:
        for m, const, v in where:
            setattr(m, const, v)
        yield
    finally:
        for m, const, v in saved:
            setattr(m, const, v)


def stats_name(spec: str) -> str:
    """A file name for a variant's statistics: ``base``, or its settings with every
    character other than letters, digits, ``.``, ``=`` and ``-`` as ``_``."""
    return re.sub(r"[^A-Za-z0-9.=-]", "_", spec.strip()) or "base"


def check_result(inst: instances.Instance, res: Result, spec: str) -> None:
    """The solve's plan, if any, passes the checker with the solve's own J."""
    if res.plan is not None:
        rep = check(inst, res.plan)
        if not rep.feasible or res.objective is None or \
                abs(rep.objective - res.objective) > 1e-6:
            raise RuntimeError(f"variant {spec}: the plan does not pass the checker")


def run(inst: instances.Instance, n: int, time_limit: float, spec: str,
        kwargs: dict[str, Any], round_: int,
        consts: dict[str, int | float] | None = None,
        stats: Path | None = None, policy: str = "flexible") -> dict[str, object]:
    """One solve of the variant (``consts``: :mod:`decomp.solve`'s constants for it); its
    row. With ``stats``, the solve's per-iteration statistics go to
    ``stats/<variant>-r<round>.csv`` (:meth:`Result.to_csv`)."""
    t = time.perf_counter()
    with constants(consts or {}):
        res = solve(inst, n, policy=policy, time_limit=time_limit if time_limit > 0 else None,
                    params=SolveParams(**kwargs))
    wall = time.perf_counter() - t
    check_result(inst, res, spec)
    if stats is not None:
        res.to_csv(stats / f"{stats_name(spec)}-r{round_}.csv")
    # the best plan of the phases before fix-and-reprice (it starts from it; a tree resumed
    # after it may add one): how much of J is fix-and-reprice's
    phases = [i for i in res.incumbents if i.source != "fix-and-reprice"]
    return {"instance": inst.name, "uavs": n, "policy": policy, "time_limit_s": time_limit,
            "variant": spec,
            "round": round_, "status": res.status,
            "J": "" if res.objective is None else round(res.objective, 6),
            "bound": "" if res.bound is None else round(res.bound, 6),
            "gap": "" if res.gap is None else round(res.gap, 6), "source": res.source or "",
            "phases_J": round(phases[-1].objective, 6) if phases else "",
            "phases_source": phases[-1].source if phases else "",
            "phases_s": round(phases[-1].time_s, 2) if phases else "",
            "lns_tried": res.counts.get("lns_tried", 0),
            "lns_improved": res.counts.get("lns_improved", 0),
            # the concurrent master left searching beside fix-and-reprice, and its plans
            # that fix-and-reprice went on from
            "into_lns": res.counts.get("concurrent_into_lns", 0),
            "lns_adopted": res.counts.get("lns_adopted", 0),
            "bp_nodes": res.counts.get("bp_nodes", 0),
            "bp_complete": int(bool(res.counts.get("bp_complete", 0))),
            # where the time went (s; 0 for a phase that did not run)
            **{f"{k}_s": round(res.timings.get(k, 0.0), 2)
               for k in ("lp", "dive", "integer", "branch", "lns", "concurrent")},
            "wall_s": round(wall, 2), "total_s": round(res.timings["total"], 2),
            "twin_s": round(res.timings.get("twin", 0.0), 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--instance", required=True)
    ap.add_argument("--uavs", type=int, required=True)
    ap.add_argument("--policy", default="flexible", choices=POLICIES,
                    help="the equipment policy of every solve (default: flexible)")
    ap.add_argument("--time", type=float, required=True,
                    help="each solve's time limit (s); 0: none")
    ap.add_argument("--variant", action="append", required=True)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--stats", type=Path,
                    help="a folder for each solve's per-iteration statistics (CSV)")
    a = ap.parse_args(argv)
    try:
        variants = [(v, *split_variant(v)) for v in a.variant]
        if a.repeat < 1 or a.uavs < 1 or not a.time >= 0:
            raise ValueError("--repeat and --uavs must be >= 1, --time >= 0")
        if a.stats is not None and not a.stats.is_dir():
            raise ValueError(f"--stats {a.stats}: not a folder")
        inst = instances.load(a.instance)
    except (ValueError, TypeError, instances.InputError) as exc:
        print(f"solve_variants: {exc}", file=sys.stderr)
        return 2
    warm_up()                      # numba's compile is not part of any row
    split = {spec: (kwargs, consts) for spec, kwargs, consts in variants}
    js = alternating_rounds(
        [spec for spec, _, _ in variants], a.repeat,
        lambda spec, r: run(inst, a.uavs, a.time, spec, split[spec][0], r, split[spec][1],
                            a.stats, a.policy),
        a.out)
    for spec, values in js.items():
        if values:
            print(f"{spec}: median J {statistics.median(values):.6f}, least {min(values):.6f}, "
                  f"greatest {max(values):.6f} ({len(values)} solves)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
