"""Size of the compact MILP per constraint family and per variable family.

Run ``python benchmarks/model_sizes.py`` (about a minute, 1.3 GB maximum RSS: sf-large with 10
UAVs alone takes about 30 s to build); docs/formulations.md ("Model size") shows its output. Every
model is built with ``build_compact(inst, n, policy="flexible")`` (``symmetry=True``) and counted
before presolve: a family is a row or column name up to its first ``[``; the nonzeros of a row
are ``len(model.getValsLinear(row))`` (every row of the model is linear). The totals are checked
against ``cm.n_rows``, ``cm.n_cols`` and ``cm.n_nonzeros``. One model is held at a time.
"""

from __future__ import annotations

import gc
import re
import sys
import time
from collections import Counter

import instances
from formulations.compact import build_compact

CASES: list[tuple[str, int]] = [("sf-micro", 2), ("sf-micro", 3), ("sf-small", 3),
                                ("sf-small", 6), ("sf-large", 5), ("sf-large", 10)]


def family(name: str) -> str:
    """A row or column name up to its first ``[`` (``c06_energy[0,3]`` -> ``c06_energy``)."""
    return name.split("[", 1)[0]


def _order(fam: str) -> tuple[float, int, str]:
    """MODEL.md order: section number, the model's rows before the valid ones, then the name;
    policy rows after 3.5, objective rows and symmetry breaking last."""
    m = re.match(r"([cv])(\d+)_", fam)
    if m:
        return float(m.group(2)), 0 if m.group(1) == "c" else 1, fam
    return {"pol": 5.5, "obj": 20.0, "sym": 30.0}.get(fam.split("_")[0], 40.0), 0, fam


def count(name: str, n_uavs: int) -> tuple[Counter, Counter, Counter]:
    """(rows, nonzeros, columns) per family of one model, checked against the model's totals."""
    t0 = time.perf_counter()
    cm = build_compact(instances.load(name), n_uavs, policy="flexible")
    built = time.perf_counter() - t0
    m = cm.model
    rows: Counter = Counter()
    nnz: Counter = Counter()
    for cons in m.getConss():
        hdlr = cons.getConshdlrName()
        if hdlr != "linear":
            raise AssertionError(f"{cons.name}: {hdlr} constraint, expected linear only")
        f = family(cons.name)
        rows[f] += 1
        nnz[f] += len(m.getValsLinear(cons))
    cols: Counter = Counter(family(v.name) for v in m.getVars())
    got = (sum(rows.values()), sum(cols.values()), sum(nnz.values()))
    want = (cm.n_rows, cm.n_cols, cm.n_nonzeros)
    assert got == want, f"{name} N={n_uavs}: counted {got}, the model reports {want}"
    assert got[:2] == (m.getNConss(), m.getNVars()), (name, n_uavs, got)
    print(f"{name} N={n_uavs}: {got[0]} rows, {got[1]} columns, {got[2]} nonzeros "
          f"(built in {built:.1f} s)", file=sys.stderr, flush=True)
    del m, cm
    gc.collect()
    return rows, nnz, cols


def main() -> None:
    results = []
    for name, n in CASES:
        results.append(count(name, n))
        gc.collect()
    heads = [f"{name} N={n}" for name, n in CASES]

    def table(first: str, fams: list[str], cell, totals: list[str]) -> list[str]:
        out = [f"| {first} | " + " | ".join(heads) + " |",
               "|---|" + "---:|" * len(heads)]
        for f in fams:
            out.append(f"| `{f}` | " + " | ".join(cell(r, f) for r in results) + " |")
        out.append("| **total** | " + " | ".join(totals) + " |")
        return out

    row_fams = sorted({f for r, _, _ in results for f in r}, key=_order)
    col_fams = sorted({f for _, _, c in results for f in c},
                      key=lambda f: (-max(c.get(f, 0) for _, _, c in results), f))
    lines = ["Rows per constraint family (cells: rows / nonzeros; — where the family is empty):",
             ""]
    lines += table(
        "family", row_fams,
        lambda r, f: f"{r[0][f]:,} / {r[1][f]:,}" if r[0].get(f) else "—",
        [f"**{sum(r.values()):,} / {sum(z.values()):,}**" for r, z, _ in results])
    lines += ["", "Columns per variable family:", ""]
    lines += table(
        "family", col_fams,
        lambda r, f: f"{r[2][f]:,}" if r[2].get(f) else "—",
        [f"**{sum(c.values()):,}**" for _, _, c in results])
    print("\n".join(lines))


if __name__ == "__main__":
    main()
