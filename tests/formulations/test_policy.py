"""Parsing --classes and the paper's default thirds."""

from __future__ import annotations

import pytest

from formulations.policy import default_classes, parse_classes
from instances import InputError


def _counts(classes: list) -> dict[str, int]:
    return {c.name: n for c, n in classes}


@pytest.mark.parametrize(
    ("n", "expected"),
    [(3, {"radio": 1, "camera": 1, "radio+camera": 1}),
     (4, {"radio": 1, "camera": 1, "radio+camera": 2}),
     (5, {"radio": 2, "camera": 1, "radio+camera": 2}),
     (6, {"radio": 2, "camera": 2, "radio+camera": 2}),
     (1, {"radio+camera": 1}),
     (2, {"radio": 1, "radio+camera": 1})],
)
def test_default_thirds_and_rounding(n: int, expected: dict[str, int]) -> None:
    classes = default_classes(n)
    assert _counts(classes) == expected
    assert sum(c for _, c in classes) == n
    eq = {c.name: c.equipment for c, _ in classes}
    assert eq.get("radio+camera", ("radio", "camera")) == ("radio", "camera")


def test_parse_with_missions() -> None:
    classes = parse_classes("radio:coverage/relay=3, radio+camera:monitoring=2,camera=0", 5)
    assert _counts(classes) == {"radio:coverage/relay": 3, "radio+camera:monitoring": 2}
    a, b = classes[0][0], classes[1][0]
    assert a.equipment == ("radio",) and a.missions == ("coverage", "relay")
    assert b.equipment == ("radio", "camera") and b.missions == ("monitoring",)
    full = parse_classes("radio+camera=2", 2)[0][0]
    assert full.missions == ("coverage", "monitoring", "relay")


@pytest.mark.parametrize(
    ("text", "words"),
    [("radio=2,camera=2", "sum to 4, but the fleet has 5"),
     ("radio=2,laser=3", "unknown equipment 'laser'"),
     ("radio:fishing=5", "unknown mission 'fishing'"),
     ("radio=x", "is not a count"),
     ("radio", "is not EQUIPMENT[:MISSIONS]=COUNT"),
     ("radio=3,radio=2", "given twice"),
     ("radio=-1,camera=6", "negative count")],
)
def test_bad_classes(text: str, words: str) -> None:
    with pytest.raises(InputError) as err:
        parse_classes(text, 5)
    assert err.value.field == "--classes" and words in err.value.reason
