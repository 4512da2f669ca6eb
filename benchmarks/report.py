"""Markdown tables from the benchmark CSVs (what docs/benchmarks.md shows).

Usage: ``python benchmarks/report.py benchmarks/results/cg_vs_compact.csv [...]``.
"""

from __future__ import annotations

import sys

import pandas as pd


def _fmt(v: object, pct: bool = False) -> str:
    if v is None or (isinstance(v, float) and pd.isna(v)) or v == "":
        return "–"
    if isinstance(v, float):
        return f"{100 * v:.2f}%" if pct else f"{v:.4f}"
    return str(v)


def cg_vs_compact(path: str) -> str:
    df = pd.read_csv(path)
    lines = ["| instance | UAVs | policy | method | limit (s) | status | J | bound | gap | root LP "
             "| wall (s) |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        lines.append(
            f"| {r['instance']} | {r['uavs']} | {r['policy']} | {r['method']} | "
            f"{_fmt(r['time_limit_s'])} | {r['status']} | {_fmt(r['J'])} | {_fmt(r['bound'])} | "
            f"{_fmt(r['gap'], True)} | {_fmt(r['root_lp'])} | {r['wall_s']:.1f} |")
    return "\n".join(lines)


def stabilisation(path: str) -> str:
    df = pd.read_csv(path)
    lines = ["| instance | UAVs | β | pricing | status | iterations | exact rounds | columns | "
             "wall (s) | bound |", "|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        lines.append(
            f"| {r['instance']} | {r['uavs']} | {r['beta']} | {r['heuristic_labels']} | "
            f"{r['status']} | {r['iterations']} | {r['exact_rounds']} | {r['columns']} | "
            f"{r['wall_s']:.1f} | {_fmt(r['bound'])} |")
    return "\n".join(lines)


def heuristic(path: str) -> str:
    df = pd.read_csv(path)
    lines = ["| instance | UAVs | setting | J | J (sweep) | CG bound (full) | gap | gap (sweep) "
             "| heuristic (s) | repair (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        bound = _fmt(r["bound"]) + ("" if r["bound_status"] == "converged" else "*")
        lines.append(
            f"| {r['instance']} | {r['uavs']} | {r['setting']} | {_fmt(r['J'])} | "
            f"{_fmt(r['J_sweep'])} | {bound} | {_fmt(r['gap'], True)} | "
            f"{_fmt(r['gap_sweep'], True)} | {r['heuristic_s']:.2f} | {r['repair_s']:.2f} |")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    for path in argv:
        head = pd.read_csv(path, nrows=0).columns
        print(f"\n{path}\n")
        if "beta" in head:
            print(stabilisation(path))
        elif "setting" in head:
            print(heuristic(path))
        else:
            print(cg_vs_compact(path))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
