"""Where a solve's time went, phase by phase, from its per-iteration statistics.

Reads the CSVs that ``solve_variants.py --stats DIR`` (or ``uavdecomp solve --stats``) writes,
one per solve, and prints (or writes with ``--out``) one row per solve and phase:

- ``iterations``, ``span_s`` (from the phase's first iteration to its last);
- ``lp_s`` and ``pricing_s``: the master LP's solves and pricing, summed over its iterations;
- ``outside_n`` and ``outside_s``: the pauses between two iterations longer than ``--pause``
  seconds (0.5) beyond their own LP and pricing: work outside column generation, such as
  fix-and-reprice's integer masters between its re-pricing requests;
- ``rest_s``: the other pauses (adding columns, purging, bookkeeping);
- ``lp_ms`` and ``pricing_ms``: the means over the heuristic-pricing iterations, and their
  median ``simplex`` iterations; ``pool``: the largest pool size.

A solve is named by its file's folder and stem (``stats10/base-r0``). Usage::

    python benchmarks/iteration_times.py stats/*.csv --out benchmarks/results/times.csv
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import pandas as pd

NEEDED = ("iteration", "phase", "columns", "pricing", "time_s", "lp_s", "pricing_s",
          "simplex_iterations")


def phase_times(stats: pd.DataFrame, pause: float = 0.5) -> pd.DataFrame:
    """One row per phase of one solve's statistics (module doc), in the order they ran."""
    missing = [c for c in NEEDED if c not in stats.columns]
    if missing:
        raise ValueError(f"no column {', '.join(missing)} in the statistics")
    rows = []
    for phase, d in stats.groupby("phase", sort=False):
        d = d.sort_values("iteration")
        step = d["time_s"].diff().fillna(0.0) - d["lp_s"] - d["pricing_s"]
        step.iloc[0] = 0.0                      # the pause before a phase is the phase before
        out = step > pause
        heur = d[d["pricing"] == "heuristic"]
        rows.append({
            "phase": phase, "iterations": len(d),
            "span_s": round(float(d["time_s"].max() - d["time_s"].min()), 2),
            "lp_s": round(float(d["lp_s"].sum()), 2),
            "pricing_s": round(float(d["pricing_s"].sum()), 2),
            "outside_n": int(out.sum()), "outside_s": round(float(step[out].sum()), 2),
            "rest_s": round(float(step[~out].clip(lower=0.0).sum()), 2),
            "lp_ms": round(1000 * float(heur["lp_s"].mean()), 1) if len(heur) else "",
            "pricing_ms": round(1000 * float(heur["pricing_s"].mean()), 1) if len(heur) else "",
            "simplex": float(heur["simplex_iterations"].median()) if len(heur) else "",
            "pool": int(d["columns"].max())})
    return pd.DataFrame(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("stats", nargs="+", type=Path, help="per-iteration CSVs, one per solve")
    ap.add_argument("--pause", type=float, default=0.5,
                    help="a longer pause between iterations is work outside them (s)")
    ap.add_argument("--out", type=Path)
    a = ap.parse_args(argv)
    try:
        if not a.pause > 0:
            raise ValueError(f"--pause {a.pause}: must be > 0")
        frames = []
        for path in a.stats:
            try:
                stats = pd.read_csv(path)
            except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as e:
                raise ValueError(f"{path}: {e}") from None
            try:
                frames.append(phase_times(stats, a.pause).assign(
                    solve=f"{path.parent.name}/{path.stem}"))
            except ValueError as e:
                raise ValueError(f"{path}: {e}") from None
    except ValueError as e:
        print(f"iteration_times: {e}", file=sys.stderr)
        return 2
    table = pd.concat(frames, ignore_index=True)
    table = table[["solve", *[c for c in table.columns if c != "solve"]]]
    if a.out is not None:
        a.out.parent.mkdir(parents=True, exist_ok=True)
        table.to_csv(a.out, index=False)
    print(table.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
