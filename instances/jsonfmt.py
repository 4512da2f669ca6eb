"""Deterministic, readable JSON: objects indented, lists of scalars and flat objects on one line.

Floats are written with ``repr`` (shortest round-trip form), so a file written here and read back
gives the same float bit for bit, on every machine.
"""

from __future__ import annotations

import json
import math
from typing import Any

_SCALARS = (str, int, float, bool, type(None))


def _scalar(x: Any) -> str:
    if isinstance(x, float):
        if not math.isfinite(x):
            raise ValueError(f"cannot write non-finite number {x!r} to JSON")
        return repr(x)
    return json.dumps(x, ensure_ascii=False)


def _flat(x: Any) -> bool:
    if isinstance(x, _SCALARS):
        return True
    if isinstance(x, list):
        return all(isinstance(v, _SCALARS) for v in x)
    if isinstance(x, dict):
        return all(
            isinstance(v, _SCALARS) or (isinstance(v, list) and _flat(v)) for v in x.values()
        )
    return False


def _inline(x: Any) -> str:
    if isinstance(x, dict):
        return "{" + ", ".join(f"{json.dumps(k)}: {_inline(v)}" for k, v in x.items()) + "}"
    if isinstance(x, list):
        return "[" + ", ".join(_inline(v) for v in x) + "]"
    return _scalar(x)


def _block(x: Any, indent: int) -> str:
    pad, inner = " " * indent, " " * (indent + 2)
    if _flat(x):
        return _inline(x)
    if isinstance(x, dict):
        items = [f"{inner}{json.dumps(k)}: {_block(v, indent + 2)}" for k, v in x.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(x, list):
        if not x:
            return "[]"
        items = [inner + _block(v, indent + 2) for v in x]
        return "[\n" + ",\n".join(items) + "\n" + pad + "]"
    return _scalar(x)


def dumps(obj: Any) -> str:
    """Serialise ``obj`` (dicts, lists, scalars) deterministically, ending with a newline."""
    return _block(obj, 0) + "\n"


def canonical(obj: Any) -> str:
    """Compact canonical form with sorted keys, for hashing."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)
