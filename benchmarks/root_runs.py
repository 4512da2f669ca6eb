"""What the side-by-side benchmarks share (``stabilisation.py``, ``purge.py``,
``solve_variants.py``, ``integer_replay.py``): the ``INSTANCE:N1,N2`` cases, the compile
warm-up, one CSV row appended per run, and variants run in alternating rounds."""

from __future__ import annotations

import csv
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import instances
from decomp.duals import Duals
from decomp.pricing.fast import price_fast


def fleet_cases(specs: Sequence[str]) -> Iterator[tuple[str, int]]:
    """``(instance, fleet size)`` for every ``INSTANCE:N1,N2,...`` in ``specs``."""
    for spec in specs:
        name, _, fleets = spec.partition(":")
        for n in fleets.split(","):
            yield name, int(n)


def warm_up() -> None:
    """Compile the pricing kernels, so that no timed run pays for it."""
    micro = instances.load("sf-micro")
    price_fast(micro, Duals.zeros(micro))


def append_row(out: Path, row: dict[str, object]) -> None:
    """Append ``row`` to the CSV ``out`` (with a header when the file is new or empty), as the
    run finishes, so that an interrupted benchmark keeps what it measured. A file whose header
    has other columns (an older version of the script) is refused, not shifted into."""
    out.parent.mkdir(parents=True, exist_ok=True)
    new = not out.exists() or out.stat().st_size == 0
    if not new:
        with out.open(newline="") as fh:
            header = next(csv.reader(fh), [])
        if header != list(row):
            raise ValueError(f"{out}: its columns ({', '.join(header)}) are not this row's "
                             f"({', '.join(row)}); write to another file")
    with out.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(row))
        if new:
            w.writeheader()
        w.writerow(row)


def alternating_rounds(specs: Sequence[str], repeat: int,
                       run: Callable[[str, int], dict[str, object]],
                       out: Path | None) -> dict[str, list[float]]:
    """``run(spec, round)`` for every spec, ``repeat`` rounds, the specs alternating within
    each round so that the machine's noise falls on all of them alike; each row printed and
    appended to ``out`` (if any) as it comes. The rows' J by spec (rows without one left out).
    """
    js: dict[str, list[float]] = {spec: [] for spec in specs}
    for r in range(repeat):
        for spec in specs:
            row = run(spec, r)
            print(", ".join(f"{k} {v}" for k, v in row.items()), flush=True)
            if out is not None:
                append_row(out, row)
            if row["J"] != "":
                js[spec].append(float(str(row["J"])))
    return js
