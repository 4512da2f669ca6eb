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
        return float.__repr__(float(x))  # np.float64 reprs as "np.float64(…)"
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


class _BadNumber(ValueError):
    pass


def _no_constant(name: str) -> Any:
    raise _BadNumber(f"{name} is not a number JSON allows")


def _finite_float(text: str) -> float:
    v = float(text)
    if not math.isfinite(v):
        raise _BadNumber(f"{text} is too large")
    return v


def _safe_int(text: str) -> int:
    if len(text.lstrip("-")) > 15:
        raise _BadNumber(f"{text[:20]}... has too many digits")
    return int(text)


def read_json(path: Any, error: type[Exception], what: str = "file") -> Any:
    """Read a JSON file strictly: UTF-8, no NaN or Infinity, finite numbers only.

    Every problem raises ``error(what, reason, str(path))`` (an :class:`InputError` type).
    """
    from pathlib import Path

    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise error(what, f"not UTF-8 text (byte {exc.start})", str(p)) from None
    except OSError as exc:
        raise error(what, f"cannot read ({exc.strerror or exc})", str(p)) from None
    try:
        return json.loads(text, parse_constant=_no_constant, parse_float=_finite_float,
                          parse_int=_safe_int)
    except _BadNumber as exc:
        raise error(what, f"not valid JSON for uavdecomp: {exc}", str(p)) from None
    except json.JSONDecodeError as exc:
        raise error(
            what, f"not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})", str(p)
        ) from None
