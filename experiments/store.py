"""The results store: one CSV row per finished solve, appended and flushed as it finishes, so
an interrupted run loses nothing it finished; Parquet and CSV tables at the end."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import pandas as pd

from .tasks import COLUMNS, Task


def _cell(v: Any) -> Any:
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else v


class ResultStore:
    """Rows of one experiment under ``directory`` (``rows.csv`` while running).

    Parameters
    ----------
    directory
        Where the rows, the final tables and the figures go.
    """

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.rows_path = self.directory / "rows.csv"

    def done(self) -> set[tuple[Any, ...]]:
        """Keys (:meth:`Task.key`) of the solves already stored."""
        if not self.rows_path.exists():
            return set()
        out = set()
        for r in self.frame().to_dict("records"):
            seed = int(r["seed"])
            t = Task(str(r["experiment"]), str(r["instance"]), int(r["uavs"]), str(r["method"]),
                     str(r["policy"]), str(r["setting"] or ""), seed, str(r["variant"] or ""),
                     classes=str(r["classes"] or ""))
            out.add(t.key())
        return out

    def append(self, row: dict[str, Any]) -> None:
        """Write one row now (header first on a new store)."""
        new = not self.rows_path.exists()
        with self.rows_path.open("a", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=COLUMNS)
            if new:
                w.writeheader()
            w.writerow({c: _cell(row.get(c)) for c in COLUMNS})
            fh.flush()

    def frame(self) -> pd.DataFrame:
        """The stored rows, in a stable order (by task key), strings empty rather than NaN."""
        df = pd.read_csv(self.rows_path, keep_default_na=False, na_values={
            c: [""] for c in COLUMNS
            if c not in ("setting", "variant", "policy", "limit", "classes")})
        for c in ("setting", "variant", "classes"):
            df[c] = df[c].astype(str)
        return df.sort_values(["experiment", "instance", "seed", "variant", "method", "policy",
                               "setting", "classes", "uavs"], kind="stable").reset_index(drop=True)

    def write_tables(self, name: str) -> tuple[Path, Path]:
        """``NAME.parquet`` and ``NAME.csv`` from the stored rows."""
        df = self.frame()
        pq, cs = self.directory / f"{name}.parquet", self.directory / f"{name}.csv"
        df.to_parquet(pq, index=False)
        df.to_csv(cs, index=False)
        return pq, cs
