"""The ``uavdecomp`` command line (the top layer: it may import everything below it).

Exit codes: 0 success (for ``check``: the plan is feasible), 1 the plan is infeasible,
2 bad input (one line naming the field and the reason), 130 interrupted.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from instances import InputError, Instance, bundled_names, load, save
from instances.scenario import DEFAULT_SEED, SIZES, generate

log = logging.getLogger("uavdecomp")

#: Explicit-size options of ``generate --size custom`` and the scenario field they set.
CUSTOM_SIZES = {
    "cols": "cols",
    "rows": "rows",
    "zones": "n_zones",
    "deliveries": "n_deliveries",
    "epochs": "epochs",
    "horizon": "horizon",
    "uavs": "default_uavs",
    "monitored": "monitored_zones",
}


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="uavdecomp",
        description="Plan post-disaster missions of multiservice UAVs (MODEL.md).",
    )
    p.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    g = sub.add_parser("generate", help="generate an SF-like flood instance")
    g.add_argument("--size", choices=[*SIZES, "custom"], default="large")
    g.add_argument("--seed", type=int, default=DEFAULT_SEED,
                   help=f"seed of the draw (bundled instances: {DEFAULT_SEED})")
    g.add_argument("--name", help="instance name (default sf-SIZE)")
    for opt in CUSTOM_SIZES:
        g.add_argument(f"--{opt}", type=int, help=f"(custom size) {CUSTOM_SIZES[opt]}")
    g.add_argument("--battery", type=float, help="battery E of every UAV in Wh (default 200, "
                   "the paper's; the rotorcraft model needs more for sf-small, docs/energy.md)")
    g.add_argument("--energy", choices=["paper", "rotorcraft"], default="paper",
                   help="energy model of the e0/e1 tables: the paper's linear model (default) "
                   "or the rotary-wing propulsion model (docs/energy.md)")
    g.add_argument("--energy-params", help="rotorcraft: a JSON file of model constants "
                   "(any of profile_drag, air_density, solidity, disc_area, blade_speed, "
                   "rotor_radius, induced_correction, fuselage_drag, max_speed)")
    g.add_argument("-o", "--output", required=True, help="instance file to write")

    i = sub.add_parser("info", help="a readable summary of an instance")
    i.add_argument("instance", help=f"a file or a bundled name ({', '.join(bundled_names())})")
    i.add_argument("--json", action="store_true", help="print one JSON object")

    c = sub.add_parser("check", help="judge a plan against MODEL.md (exit 0 feasible, 1 not)")
    c.add_argument("instance")
    c.add_argument("plan", help="a plan file, or a bundled example plan (sf-small.plan)")
    c.add_argument("--json", action="store_true", help="print one JSON object")
    c.add_argument("--energy", choices=["rotorcraft"],
                   help="also report each sortie's energy under the exact rotary-wing model and "
                   "the battery it leaves (the instance's constants, or --energy-params)")
    c.add_argument("--energy-params", help="rotorcraft constants (JSON), as for generate")

    pl = sub.add_parser("plot", help="draw a plan: the map and the timeline (PNG, SVG, PDF)")
    pl.add_argument("instance")
    pl.add_argument("plan", help="a plan file, or a bundled example plan (sf-small.plan)")
    pl.add_argument("-o", "--output", required=True, help="image file (.png, .svg or .pdf)")
    pl.add_argument("--dpi", type=int, default=100, help="resolution (default 100)")

    ex = sub.add_parser("export", help="write a plan for GIS tools (GeoJSON, latitude/longitude)")
    ex.add_argument("instance")
    ex.add_argument("plan", help="a plan file, or a bundled example plan (sf-small.plan)")
    ex.add_argument("--geojson", required=True, help="GeoJSON file to write")

    xp = sub.add_parser("experiment", help="run one of the paper's experiments: a results "
                        "table (Parquet and CSV) and its figure (PNG and SVG)")
    xp.add_argument("name", choices=["heuristic-settings", "heuristic-vs-optimum",
                                     "flexible-vs-fixed", "fleet-size"])
    xp.add_argument("--out", default="results", help="directory (default ./results/NAME)")
    xp.add_argument("--jobs", type=int, help="processes (default: the number of cores)")
    xp.add_argument("--time-limit", type=float, help="seconds per column generation solve "
                    "(default 60 unless --work-limit)")
    xp.add_argument("--work-limit", type=int, help="root iterations per column generation "
                    "solve: the same table on any machine, timings aside")
    xp.add_argument("--seeds", type=int, default=1, help="generator seeds (default 1: the "
                    "bundled instances)")
    xp.add_argument("--fleets", help="fleet sizes, e.g. 3,5,7 (default: the experiment's)")
    xp.add_argument("--resume", action="store_true", help="skip the solves already stored")
    xp.add_argument("--targets", default="0.3,0.5",
                    help="fleet-size: target satisfactions θ* (default 0.3,0.5)")
    xp.add_argument("--scheduler", help="a Dask distributed scheduler, e.g. tcp://host:8786 "
                    "(the optional extra dask): the solves run on its workers")

    mo = sub.add_parser("model", help="write the compact MILP (.lp, .mps, .cip) and its .dec")
    mo.add_argument("instance")
    mo.add_argument("--uavs", type=int, help="fleet size (default: the instance's)")
    mo.add_argument("--policy", choices=["flexible", "fixed", "full"], default="flexible")
    mo.add_argument("--classes", help="fixed policy: EQUIPMENT[:MISSIONS]=COUNT,...")
    mo.add_argument("-o", "--output", required=True, help="model file: .lp, .mps or .cip")
    mo.add_argument("--dec", help="also write GCG's .dec block structure (one block per UAV)")

    s = sub.add_parser(
        "solve", help="plan a mission (exit 0: a plan the checker accepts; 1: none)",
        description="Plan a mission with one method; every plan goes through the checker.")
    s.add_argument("instance")
    s.add_argument("--method", choices=["cg", "heuristic", "greedy", "compact"], default="cg",
                   help="cg: column generation and branch-and-price with a proven bound "
                   "(default); heuristic: the paper's insertion heuristic (full policy); "
                   "greedy: the simple constructive plan; compact: the paper's MILP (SCIP)")
    s.add_argument("--uavs", type=int, help="fleet size (default: the instance's)")
    s.add_argument("--policy", choices=["flexible", "fixed", "full"], default="flexible",
                   help="equipment policy (greedy always flies full)")
    s.add_argument("--classes", help="fixed policy: EQUIPMENT[:MISSIONS]=COUNT,... e.g. "
                   "radio=2,camera=2,radio+camera=2 (default: thirds, extras to radio+camera "
                   "then radio)")
    s.add_argument("--time-limit", type=float, help="seconds")
    s.add_argument("--gap", type=float, help="relative gap limit on J (cg: the solve stops "
                   "once its proven gap is at most this, and it is the integer masters' "
                   "SCIP gap unless --param integer_gap says otherwise)")
    s.add_argument("--node-limit", type=int, help="deterministic work limit: B&B nodes "
                   "(compact), branch-and-price nodes (cg)")
    s.add_argument("--no-branching", action="store_true",
                   help="cg: price-and-branch only (no branch-and-price tree)")
    s.add_argument("--integer-relay", choices=("optimistic", "exact"), default="optimistic",
                   help="cg: the integer master selects sorties under the optimistic offload "
                   "and completes them with the exact relay (default), or solves one MILP "
                   "with the exact relay")
    s.add_argument("--no-concurrent", action="store_true",
                   help="cg: no second integer master in another process and one pricing "
                   "thread (for solves run side by side, which use the cores already)")
    s.add_argument("--threads", type=int, default=1, help="LP threads")
    s.add_argument("--warm-start", help="a plan file to start from (same fleet size)")
    s.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    s.add_argument("-v", "--verbose", dest="solver_log", action="count", default=0,
                   help="show the solver's own log instead of the progress lines")
    s.add_argument("-o", "--output", help="write the result JSON here")
    s.add_argument("--plan", help="write the plan JSON here")
    s.add_argument("--stats", help="cg: write the per-iteration statistics as CSV here")
    s.add_argument("--max-iterations", type=int,
                   help="cg: deterministic work limit on the root column generation")
    s.add_argument("--beta", type=float, default=0.5,
                   help="cg: Wentges dual smoothing weight in [0, 1); 0 is off (default 0.5)")
    s.add_argument("--param", action="append", default=[], metavar="FIELD=VALUE",
                   help="cg: any option of decomp.SolveParams, e.g. bp_time_limit=300, "
                   "concurrent=false, lns_stall=none (repeatable; applied after the flags "
                   "above, so it wins over them; integer_gap is the integer masters' SCIP "
                   "gap only, the solve's stop is --gap)")
    s.add_argument("--setting", choices=["save-time", "privilege-coverage",
                                         "privilege-monitoring"],
                   help="heuristic: the paper's named weights (default privilege-coverage)")
    s.add_argument("--alpha1", type=float, help="heuristic: coverage weight α1 (α1 + α2 <= 1)")
    s.add_argument("--alpha2", type=float, help="heuristic: monitoring weight α2")
    s.add_argument("--bound", action="store_true",
                   help="heuristic: also compute the column generation bound (full policy, "
                   "same fleet; --time-limit applies to it, default: to convergence) and "
                   "report the gap")
    return p


def _summary(inst: Instance) -> dict[str, Any]:
    names = inst.location_names
    down = [names[i] for i in np.flatnonzero(inst.ground_rate <= 0)]
    monitored = int((inst.demand[:, 1, :].sum(axis=0) > 0).sum())
    return {
        "name": inst.name,
        "hash": inst.content_hash,
        "locations": inst.n_locations,
        "depots": [names[d] for d in inst.depots],
        "zones": inst.n_zones,
        "zones_with_coverage_demand": int((inst.demand[:, 0, :].sum(axis=0) > 0).sum()),
        "zones_with_monitoring_demand": monitored,
        "deliveries": inst.n_deliveries,
        "epochs": inst.n_epochs,
        "epoch_minutes": inst.epoch_minutes,
        "horizon": inst.horizon,
        "tie_break": inst.tie_break,
        "default_uavs": inst.default_uavs,
        "uav": {"empty_weight_kg": inst.empty_weight, "capacity_kg": inst.capacity,
                "battery_wh": inst.battery, "max_move_km": inst.max_move_km},
        "equipment_kg": inst.equipment_weight,
        "energy_model": inst.energy_model,
        "network_down": down,
        "total_demand": {"coverage": float(inst.demand[:, 0].sum()),
                         "monitoring": float(inst.demand[:, 1].sum())},
        "delivery_list": [
            {"name": inst.delivery_names[p], "kind": inst.delivery_kinds[p],
             "location": names[int(inst.delivery_target[p])],
             "window": [int(inst.delivery_start[p]), int(inst.delivery_end[p])],
             "weight": float(inst.delivery_weight[p])}
            for p in range(inst.n_deliveries)
        ],
    }


def _print_info(inst: Instance) -> None:
    s = _summary(inst)
    print(f"{s['name']}  (hash {s['hash']})")
    if inst.description:
        print(f"  {inst.description}")
    print(f"  {s['locations']} locations, {len(s['depots'])} depots ({', '.join(s['depots'])}), "
          f"{s['zones']} zones, {s['deliveries']} deliveries")
    print(f"  {s['epochs']} epochs of {s['epoch_minutes']:g} min, horizon H = {s['horizon']}, "
          f"tie-break {s['tie_break']:g}, default fleet {s['default_uavs']} UAVs")
    u = s["uav"]
    print(f"  UAV: W = {u['empty_weight_kg']:g} kg, C = {u['capacity_kg']:g} kg, "
          f"E = {u['battery_wh']:g} Wh, V = {u['max_move_km']:g} km/epoch; radio "
          f"{inst.radio_weight:g} kg, camera {inst.camera_weight:g} kg")
    em = inst.energy_model
    params = ", ".join(f"{k}={v:g}" for k, v in em.get("parameters", {}).items())
    print(f"  energy model: {em.get('model')} ({params})")
    print(f"  demand: coverage in {s['zones_with_coverage_demand']} zones "
          f"(total {s['total_demand']['coverage']:.3f}), monitoring in "
          f"{s['zones_with_monitoring_demand']} zones (total "
          f"{s['total_demand']['monitoring']:.3f}); data per work: coverage "
          f"{inst.data_per_work[0]:g}, monitoring {inst.data_per_work[1]:g}")
    down = s["network_down"]
    print(f"  ground network down at {len(down)} locations"
          + (f" ({', '.join(down)})" if down else ""))
    if s["delivery_list"]:
        print("  deliveries:")
        for d in s["delivery_list"]:
            print(f"    {d['name']:<6} {d['kind']:<9} at {d['location']:<6} window "
                  f"[{d['window'][0]:>2}, {d['window'][1]:>2}]  {d['weight']:g} kg")


def _write_json(path: str, obj: Any) -> None:
    from instances.jsonfmt import dumps

    Path(path).write_text(dumps(obj), encoding="utf-8")


def _rotorcraft(path: str | None) -> Any:
    """The rotorcraft model with the constants of a JSON parameter file (or the defaults)."""
    import dataclasses

    from instances.rotorcraft import RotorcraftEnergy

    if path is None:
        return RotorcraftEnergy()
    try:
        doc = json.loads(Path(path).read_text())
    except OSError as exc:
        raise InputError("--energy-params", f"cannot read {path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise InputError("--energy-params", f"{path} is not JSON: {exc.msg}") from None
    if not isinstance(doc, dict):
        raise InputError("--energy-params", f"{path} must hold one JSON object")
    known = {f.name for f in dataclasses.fields(RotorcraftEnergy)}
    for key in doc:
        if key not in known:
            raise InputError(f"--energy-params: {key}", f"not a rotorcraft constant (one of "
                             f"{', '.join(sorted(known))})")
    try:
        return RotorcraftEnergy(**doc)
    except (TypeError, ValueError) as exc:
        raise InputError("--energy-params", str(exc)) from None


def _cmd_generate(a: argparse.Namespace) -> int:
    sizes = {CUSTOM_SIZES[k]: getattr(a, k) for k in CUSTOM_SIZES if getattr(a, k) is not None}
    if sizes and a.size != "custom":
        raise InputError("--size", "explicit sizes (--cols, --zones, ...) need --size custom")
    physics = None
    if a.energy == "rotorcraft":
        physics = _rotorcraft(a.energy_params)
    elif a.energy_params:
        raise InputError("--energy-params", "only the rotorcraft energy model takes parameters")
    params = None
    if a.battery is not None:
        import dataclasses

        from instances.scenario import ScenarioParams

        if not a.battery > 0:
            raise InputError("--battery", f"must be > 0 Wh, got {a.battery}")
        params = dataclasses.replace(ScenarioParams(), battery=float(a.battery))
    inst = generate(a.size, a.seed, name=a.name, energy=physics, params=params, **sizes)
    save(inst, a.output)
    log.info("wrote %s (%s, hash %s)", a.output, inst, inst.content_hash)
    return 0


def _cmd_info(a: argparse.Namespace) -> int:
    inst = load(a.instance)
    if a.json:
        print(json.dumps(_summary(inst)))
    else:
        _print_info(inst)
    return 0


def _plan_path(name: str) -> Path:
    """A plan file from a path or a bundled example plan name (e.g. ``sf-small.plan``)."""
    from instances.io import DATA_DIR

    p = Path(name)
    if not p.exists() and (DATA_DIR / f"{name}.json").exists():
        return DATA_DIR / f"{name}.json"
    return p


def _cmd_check(a: argparse.Namespace) -> int:
    from formulations.check import check
    from formulations.plan import load_plan

    inst = load(a.instance)
    plan = load_plan(_plan_path(a.plan), inst)
    report = check(inst, plan)
    rows = None
    if a.energy_params and not a.energy:
        raise InputError("--energy-params", "needs --energy rotorcraft")
    if a.energy:
        from formulations.energy_report import energy_report

        if a.energy_params is None and inst.energy_model.get("model") == "rotorcraft":
            from instances.rotorcraft import RotorcraftEnergy

            try:
                model = RotorcraftEnergy(**inst.energy_model.get("parameters", {}))
            except (TypeError, ValueError) as exc:
                raise InputError("energy.parameters", str(exc)) from None
        else:
            model = _rotorcraft(a.energy_params)
        try:
            rows = energy_report(inst, plan, model)
        except ValueError as exc:
            raise InputError("--energy", str(exc)) from None
    if a.json:
        doc = report.to_dict()
        if rows is not None:
            doc["energy_report"] = {"model": "rotorcraft", "battery_wh": inst.battery,
                                    "sorties": [dict(vars(r), flyable=r.flyable) for r in rows]}
        print(json.dumps(doc))
    else:
        print(report.summary())
        if rows is not None:
            from formulations.energy_report import summary

            print(summary(rows, inst.battery))
    return 0 if report.feasible else 1


def _cmd_plot(a: argparse.Namespace) -> int:
    from experiments.plot import plot_plan
    from formulations.check import check
    from formulations.plan import load_plan

    if Path(a.output).suffix.lower() not in (".png", ".svg", ".pdf"):
        raise InputError("-o", f"{a.output}: the image must end in .png, .svg or .pdf")
    if not 10 <= a.dpi <= 1200:
        raise InputError("--dpi", f"must be in 10..1200, got {a.dpi}")
    inst = load(a.instance)
    plan = load_plan(_plan_path(a.plan), inst)
    report = check(inst, plan)
    out = plot_plan(inst, plan, report, a.output, dpi=a.dpi)
    print(f"wrote {out} ({'feasible' if report.feasible else 'INFEASIBLE'} plan, "
          f"J = {report.objective:.6f})")
    return 0


def _cmd_export(a: argparse.Namespace) -> int:
    from experiments.geojson import plan_geojson
    from formulations.check import check
    from formulations.plan import load_plan

    inst = load(a.instance)
    plan = load_plan(_plan_path(a.plan), inst)
    doc = plan_geojson(inst, plan, check(inst, plan))
    Path(a.geojson).write_text(json.dumps(doc, indent=1))
    print(f"wrote {a.geojson}: {len(doc['features'])} features")
    return 0


def _cmd_experiment(a: argparse.Namespace) -> int:
    import os

    from experiments.catalog import tasks
    from experiments.figure import experiment_figure
    from experiments.runner import run_tasks
    from experiments.store import ResultStore

    fleets = None
    if a.fleets:
        try:
            fleets = [int(x) for x in a.fleets.split(",")]
        except ValueError:
            raise InputError("--fleets", f"expected sizes like 3,5,7, got {a.fleets!r}") from None
    for opt, v in (("--jobs", a.jobs), ("--seeds", a.seeds), ("--work-limit", a.work_limit)):
        if v is not None and v < 1:
            raise InputError(opt, f"must be >= 1, got {v}")
    if a.time_limit is not None and a.time_limit <= 0:
        raise InputError("--time-limit", f"must be > 0, got {a.time_limit}")
    try:
        todo = tasks(a.name, fleets=fleets, seeds=a.seeds, time_limit=a.time_limit,
                     work_limit=a.work_limit)
    except ValueError as exc:
        raise InputError("--fleets", str(exc)) from None
    try:
        targets = [float(x) for x in a.targets.split(",")]
    except ValueError:
        raise InputError("--targets", f"expected numbers like 0.3,0.5, got {a.targets!r}") \
            from None
    if not targets or any(not 0 < t <= 1 for t in targets):
        raise InputError("--targets", "targets must be in (0, 1]")
    store = ResultStore(Path(a.out) / a.name)
    if store.rows_path.exists() and not a.resume:
        raise InputError("--out", f"{store.rows_path} exists: add --resume to go on with it, "
                         "or choose another --out")
    jobs = a.jobs or (os.cpu_count() or 1)
    where = f"Dask at {a.scheduler}" if a.scheduler else f"{jobs} processes"
    print(f"experiment {a.name}: {len(todo)} solves, {where}, into {store.directory}",
          file=sys.stderr, flush=True)
    if a.scheduler:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise InputError("--scheduler", "needs Dask: pip install 'uavdecomp[dask]'") from None
    try:
        run_tasks(todo, store, jobs=jobs, resume=a.resume, scheduler=a.scheduler)
    except OSError as exc:   # e.g. no scheduler at that address
        if a.scheduler:
            raise InputError("--scheduler", f"cannot reach {a.scheduler}: {exc}") from None
        raise
    pq, cs = store.write_tables(a.name)
    if a.name == "fleet-size":
        import pandas as pd

        from experiments.fleet_size import decide, fleet_figure, smallest_sufficient

        dec = pd.concat([decide(store.frame(), t) for t in targets], ignore_index=True)
        dpath = store.directory / "fleet-size-decisions"
        dec.to_csv(f"{dpath}.csv", index=False)
        dec.to_parquet(f"{dpath}.parquet", index=False)
        figs = [Path(f) for f in fleet_figure(dec, a.name, str(store.directory / a.name))]
        for t in targets:
            best = smallest_sufficient(dec[dec["target"] == t])
            for (seed, kind), nmin in sorted(best.items()):
                print(f"  θ* = {t:g}, seed {seed}, {kind}: smallest proven sufficient fleet "
                      f"{nmin if nmin is not None else '- (none in the sizes tried)'}")
    else:
        figs = experiment_figure(store.frame(), a.name, store.directory / a.name)
    print(f"wrote {pq}, {cs}, " + ", ".join(str(f) for f in figs))
    return 0


def _progress_line(info: dict[str, Any]) -> None:
    def f(x: float | None) -> str:
        return "-" if x is None else f"{x:.6f}"

    gap = "-" if info["gap"] is None else f"{100 * info['gap']:.2f}%"
    print(f"  {info['time_s']:8.1f} s  nodes {info['nodes']:>7}  J {f(info['objective'])}  "
          f"bound {f(info['bound'])}  gap {gap}", file=sys.stderr, flush=True)


def _classes(a: argparse.Namespace, n: int) -> Any:
    from formulations.policy import default_classes, parse_classes

    if a.classes is not None and a.policy != "fixed":
        raise InputError("--classes", "only the fixed policy takes classes")
    if a.policy != "fixed":
        return None
    return parse_classes(a.classes, n) if a.classes is not None else default_classes(n)


def _cmd_model(a: argparse.Namespace) -> int:
    from formulations.export import write_dec, write_model

    inst = load(a.instance)
    n = inst.default_uavs if a.uavs is None else a.uavs
    if n < 1:
        raise InputError("--uavs", f"need at least one UAV, got {n}")
    cm = write_model(inst, n, a.output, policy=a.policy, classes=_classes(a, n))
    print(f"wrote {a.output}: {cm.n_rows} rows, {cm.n_cols} columns, {cm.n_nonzeros} nonzeros; "
          f"it maximises {cm.scale:g} x J")
    if a.dec:
        d = write_dec(cm, a.dec)
        print(f"wrote {a.dec}: {d.n_blocks} blocks of {', '.join(map(str, d.block_sizes))} rows, "
              f"{d.n_master} master rows")
    return 0


def _cg_progress_line(ev: dict[str, Any]) -> None:
    def f(v: float | None, pct: bool = False) -> str:
        return "-" if v is None else (f"{100 * v:.3f}%" if pct else f"{v:.6f}")

    print(f"  it {ev['iteration']:4d} {ev['phase']:<9} columns {ev['columns']:6d}  "
          f"lp {f(ev['lp'])}  bound {f(ev['bound'])}  best {f(ev['best'])}  "
          f"gap {f(ev['gap'], True)}  {ev['time_s']:.1f} s", file=sys.stderr, flush=True)


def _cg_params(a: argparse.Namespace) -> Any:
    """The :class:`decomp.SolveParams` of the cg method: the flags, then ``--param``.

    ``--no-concurrent`` stands for two options, no concurrent master and one pricing thread
    (both cores are taken by solves side by side). A ``--param`` that switches the concurrent
    master back on takes the pricing threads' default with it unless it names
    ``pricing_threads`` itself: the flag's second half only serves its first.
    """
    from decomp.params import parse_params
    from decomp.solve import SolveParams

    params = parse_params(a.param, SolveParams(
        beta=a.beta, integer_gap=a.gap, branching=not a.no_branching,
        bp_node_limit=a.node_limit, integer_relay=a.integer_relay,
        concurrent=not a.no_concurrent, pricing_threads=1 if a.no_concurrent else None),
        option="--param")
    named = {item.partition("=")[0].strip() for item in a.param}
    if a.no_concurrent and params.concurrent and "pricing_threads" not in named:
        params = dataclasses.replace(params, pricing_threads=None)
    return params


def _cmd_solve(a: argparse.Namespace) -> int:
    import time

    from formulations.check import check
    from formulations.plan import Plan, load_plan

    inst = load(a.instance)
    n = inst.default_uavs if a.uavs is None else a.uavs
    if n < 1:
        raise InputError("--uavs", f"need at least one UAV, got {n}")
    for opt, v in (("--time-limit", a.time_limit), ("--gap", a.gap),
                   ("--node-limit", a.node_limit)):
        if v is not None and v < 0:
            raise InputError(opt, f"must be >= 0, got {v}")
    classes = _classes(a, n)
    warm = None
    if a.warm_start:
        warm = load_plan(_plan_path(a.warm_start), inst)
        if warm.n_uavs != n:
            raise InputError("--warm-start", f"the plan has {warm.n_uavs} UAVs, the solve {n}")
    t0 = time.perf_counter()
    bound = gap = None
    nodes = 0
    message = ""
    extra: dict[str, Any] = {}
    if a.method != "cg" and a.param:
        raise InputError("--param", "only the cg method takes it")
    if a.method != "heuristic":
        for opt, v in (("--setting", a.setting), ("--alpha1", a.alpha1),
                       ("--alpha2", a.alpha2), ("--bound", a.bound or None)):
            if v is not None:
                raise InputError(opt, "only the heuristic method takes it")
    if a.method == "heuristic":
        from formulations.heuristic import heuristic, resolve_weights

        if a.policy == "fixed":
            raise InputError("--policy", "the heuristic flies the full policy (radio and camera "
                             "on every UAV)")
        if a.warm_start:
            raise InputError("--warm-start", "only the compact method takes a warm start")
        try:
            resolve_weights(a.setting, a.alpha1, a.alpha2)
        except ValueError as e:
            raise InputError("--setting/--alpha1/--alpha2", str(e)) from None
        if not a.quiet:
            w, nm = resolve_weights(a.setting, a.alpha1, a.alpha2)
            print(f"insertion heuristic on {inst.name}, {n} UAVs, policy full, "
                  f"{nm or 'custom'} (α1 = {w.alpha1:g}, α2 = {w.alpha2:g})",
                  file=sys.stderr, flush=True)
        h = heuristic(inst, n, setting=a.setting, alpha1=a.alpha1, alpha2=a.alpha2)
        plan: Plan | None = h.plan
        own = h.objective
        status = h.status
        message = h.message
        extra = {"heuristic": {
            "setting": h.setting, "alpha1": h.weights.alpha1, "alpha2": h.weights.alpha2,
            "delivery_tours": len(h.tours), "delivery_uavs": h.delivery_uavs,
            "sorties": sum(len(x) for x in h.schedules),
            "heuristic_s": h.heuristic_s, "repair_s": h.repair_s,
            "repair_status": None if h.repair is None else h.repair.status}}
        if a.bound:
            from decomp.lp_bound import lp_bound

            if not a.quiet:
                print(f"column generation bound on {inst.name}, {n} UAVs, policy full",
                      file=sys.stderr, flush=True)
            last = [0.0]

            def bound_line(it: Any) -> None:
                if it.time_s - last[0] >= 1.0:   # throttled: one line a second at most
                    last[0] = it.time_s
                    ub = "-" if it.upper_bound is None else f"{it.upper_bound:.6f}"
                    print(f"  bound it {it.iteration:4d} columns {it.columns:6d}  bound {ub}  "
                          f"{it.time_s:.1f} s", file=sys.stderr, flush=True)

            lb = lp_bound(inst, n, time_limit=a.time_limit, policy="full",
                          heuristic_labels=8, progress=None if a.quiet else bound_line)
            extra["heuristic"]["bound_status"] = lb.status
            if lb.status == "infeasible":
                message = (message + "; " if message else "") + (
                    "the column generation LP proves the instance infeasible under the full "
                    "policy with this fleet")
            elif lb.upper_bound is not None:
                bound = lb.upper_bound
                if own is not None:
                    gap = max(0.0, bound - own) / max(abs(bound), 1e-7)
    elif a.method == "greedy":
        from formulations.greedy import greedy_plan

        plan = greedy_plan(inst, n)
        status, own = "feasible", None
    elif a.method == "cg":
        from decomp.solve import solve
        from decomp.stop import GapReached, MaxIterations

        if a.warm_start:
            raise InputError("--warm-start", "only the compact method takes a warm start")
        if not 0.0 <= a.beta < 1.0:
            raise InputError("--beta", f"must be in [0, 1), got {a.beta}")
        if a.max_iterations is not None and a.max_iterations < 1:
            raise InputError("--max-iterations", f"must be >= 1, got {a.max_iterations}")
        params = _cg_params(a)
        crit: list[Any] = []
        if a.gap is not None:
            crit.append(GapReached(min(a.gap, 0.999999)))
        if a.max_iterations is not None:
            crit.append(MaxIterations(a.max_iterations))
        stop = None
        for c_ in crit:
            stop = c_ if stop is None else stop | c_
        if not a.quiet:
            print(f"column generation on {inst.name}, {n} UAVs, policy {a.policy} "
                  "(branch-and-price)", file=sys.stderr, flush=True)
        r = solve(inst, n, policy=a.policy, classes=classes, stop=stop,
                  time_limit=a.time_limit,
                  params=params,
                  callback=None if a.quiet or a.solver_log else _cg_progress_line,
                  verbose=a.solver_log > 0)
        plan, own, bound, gap = r.plan, r.objective, r.bound, r.gap
        status = {"no_plan": "no_plan"}.get(r.status, r.status)
        message = r.message or ("the gap is proven against the column generation and "
                                "branch-and-price bound; optimal only when it closes")
        nodes = r.counts.get("bp_nodes", 0)     # branch-and-price's (0 when it did not run)
        extra = {"cg": r.summary()}
        if a.stats:
            r.to_csv(a.stats)
    else:
        from formulations.compact import solve_compact

        if not a.quiet:
            print(f"compact MILP on {inst.name}, {n} UAVs, policy {a.policy}",
                  file=sys.stderr, flush=True)
        res = solve_compact(inst, n, policy=a.policy, classes=classes, time_limit=a.time_limit,
                            gap=a.gap, node_limit=a.node_limit, threads=a.threads,
                            warm_start=warm, verbose=a.verbose + a.solver_log > 0,
                            progress=None if a.quiet or a.verbose + a.solver_log > 0
                            else _progress_line)
        plan, status, own, bound, gap, nodes = (res.plan, res.status, res.objective, res.bound,
                                                 res.gap, res.nodes)
        message = res.message
    wall = time.perf_counter() - t0
    report = check(inst, plan) if plan is not None else None
    if report is not None and own is not None and abs(report.objective - own) > 1e-6:
        message = (f"the method's J {own:.9f} differs from the checker's "
                   f"{report.objective:.9f}: reported as an error")
        status = "error"
    if report is not None and not report.feasible and status in ("optimal", "feasible"):
        status = "infeasible" if a.method == "greedy" else "error"
    result = {
        "status": status,
        "method": a.method,
        "uavs": n,
        "policy": plan.policy if plan is not None else (
            "full" if a.method == "heuristic" else a.policy),
        "instance": inst.name,
        "instance_hash": inst.content_hash,
        "objective": None if report is None else report.objective,
        "theta": None if report is None else report.theta,
        "sigma_bar": None if report is None else report.sigma_bar,
        "phi": None if report is None else report.phi,
        "bound": bound,
        "gap": gap,
        "wall_time_s": wall,
        "nodes": nodes,
        "message": message,
        "check": None if report is None else report.to_dict(),
        **extra,
    }
    print(f"{a.method} on {inst.name} with {n} UAVs ({result['policy']}): {status}")
    if message:
        print(f"  {message}")
    if bound is not None:
        gtxt = "-" if gap is None else f"{100 * gap:.4f}%"
        print(f"  bound on J {bound:.6f}, gap {gtxt}, {nodes} nodes, {wall:.1f} s")
    else:
        print(f"  {wall:.1f} s")
    if report is not None:
        print(report.summary())
    if a.output:
        _write_json(a.output, result)
    if a.plan and plan is not None:
        plan.save(inst, a.plan)
    return 0 if report is not None and report.feasible and status != "error" else 1


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = _parser()
    a = parser.parse_args(argv)
    # the package's log goes to this call's stderr, for this call only: a caller's own
    # handlers are left alone, and main() called again (or from tests) does not write to a
    # stream an earlier call was given
    own: logging.Handler | None = None
    if not log.handlers:
        own = logging.StreamHandler(sys.stderr)
        own.setFormatter(logging.Formatter("%(message)s"))
        log.addHandler(own)
    level = log.level
    log.setLevel(logging.DEBUG if a.verbose > 1 else logging.INFO if a.verbose else
                 logging.WARNING)
    try:
        return _run(a)
    finally:
        if own is not None:
            log.removeHandler(own)
        log.setLevel(level)


def _run(a: argparse.Namespace) -> int:
    """The command of ``a``; its exit code (bad input: 2, with one message)."""
    commands = {"generate": _cmd_generate, "info": _cmd_info, "check": _cmd_check,
                "plot": _cmd_plot, "export": _cmd_export, "experiment": _cmd_experiment,
                "model": _cmd_model,
                "solve": _cmd_solve}
    try:
        return commands[a.command](a)
    except InputError as exc:
        print(f"uavdecomp: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # an output file that cannot be written
        where = f" {exc.filename}" if exc.filename else ""
        print(f"uavdecomp: error: cannot write{where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("uavdecomp: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
