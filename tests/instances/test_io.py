"""Loading, validation, saving and hashing of instances."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import instances
from instances import InstanceError

from ..tiny import instance_doc


def _arrays_equal(a: instances.Instance, b: instances.Instance) -> None:
    for f in ("coords", "depots", "zone_coords", "delivery_target", "delivery_start",
              "delivery_end", "delivery_weight", "data_per_work", "demand", "quality",
              "link_rate", "ground_rate", "e0", "e1"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    for f in ("name", "n_epochs", "epoch_minutes", "horizon", "tie_break", "location_names",
              "zone_names", "max_move_km", "empty_weight", "capacity", "battery",
              "default_uavs", "radio_weight", "camera_weight", "delivery_names",
              "delivery_kinds", "energy_model", "geo_origin", "description"):
        assert getattr(a, f) == getattr(b, f), f


@pytest.mark.parametrize("name", ["sf-micro", "sf-small", "sf-large"])
def test_round_trip_is_exact(name: str, tmp_path: Path) -> None:
    a = instances.load(name)
    instances.save(a, tmp_path / "a.json")
    b = instances.load(tmp_path / "a.json")
    _arrays_equal(a, b)
    assert a.content_hash == b.content_hash
    # Saving again writes the same bytes.
    instances.save(b, tmp_path / "b.json")
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    assert (tmp_path / "a.json").read_bytes() == instances.io.resolve(name).read_bytes()


def test_bundled_default_fleets() -> None:
    assert {n: instances.load(n).default_uavs for n in ("sf-micro", "sf-small", "sf-large")} == {
        "sf-micro": 3, "sf-small": 6, "sf-large": 10}


def test_hash_ignores_name_but_not_content() -> None:
    doc = instance_doc("tiny-hover")
    a = instances.parse(doc)
    doc["name"] = "renamed"
    doc["description"] = "other words"
    assert instances.parse(doc).content_hash == a.content_hash
    doc["demand"]["coverage"][0][1] = 0.5
    assert instances.parse(doc).content_hash != a.content_hash
    assert len(a.content_hash) == 16


def test_paper_energy_tables_from_parameters() -> None:
    inst = instances.parse(instance_doc("tiny-delivery"))
    D, A, B = 0, 1, 2
    # e0 = ε·max(v, h)·W, e1 = ε·max(v, h); grounded at the depot: 0.
    assert inst.e0[D, A] == pytest.approx(3.125 * 1.0 * 4)
    assert inst.e1[A, B] == pytest.approx(3.125)
    assert inst.e1[A, A] == pytest.approx(3.125 * 0.5)
    assert inst.e0[D, D] == 0 and inst.e1[D, D] == 0
    assert inst.move_energy(D, A, 1.5) == pytest.approx(3.125 * 5.5)
    assert not inst.can_move[D, B] and inst.can_move[D, A]


def test_window_demand_sums_the_window() -> None:
    inst = instances.load("sf-small")
    H = inst.horizon
    for i, k in enumerate(inst.eval_epochs):
        np.testing.assert_allclose(inst.window_demand[i], inst.demand[k - H:k + 1].sum(axis=0))


def _set(doc: dict[str, Any], path: str, value: Any) -> None:
    keys = path.split("/")
    cur: Any = doc
    for k in keys[:-1]:
        cur = cur[int(k)] if isinstance(cur, list) else cur[k]
    last = keys[-1]
    if isinstance(cur, list):
        cur[int(last)] = value
    elif value is _DELETE:
        del cur[last]
    else:
        cur[last] = value


_DELETE = object()
_PACK = {"name": "p1", "kind": "blood", "location": "A", "window": [1, 2], "weight": 0.5}


@pytest.mark.parametrize(
    ("path", "value", "field", "words"),
    [
        ("depots/0", "Q", "depots[0]", "unknown location 'Q'"),
        ("deliveries/0/weight", -0.5, "deliveries[0].weight", "negative"),
        ("deliveries/0/weight", 3.0, "deliveries[0].weight", "heavier than the capacity"),
        ("deliveries/0/weight", 0.6, "deliveries[0].weight", "beside the radio and camera"),
        ("deliveries/0/window", [3, 7], "deliveries[0].window", "not inside the horizon"),
        ("deliveries/0/window", [3, 1], "deliveries[0].window", "a <= b"),
        ("deliveries/0/location", "D", "deliveries[0].location", "is a depot"),
        ("deliveries/0/location", "X", "deliveries[0].location", "unknown location 'X'"),
        ("links/uav", [[0.0, 0.0, 0.0]] * 2, "links.uav", "expected a 3x3 matrix"),
        ("links/ground", [1.0], "links.ground", "expected 3 values"),
        ("demand/coverage", [[1.0] * 4], "demand.coverage", "expected a 1x5 matrix"),
        ("quality/monitoring", [[0.0, 0.0]] * 3, "quality.monitoring", "expected a 3x1 matrix"),
        ("energy/e0", [[0.0, 1.0, 1.0], [1.0, -1.0, 1.0], [1.0, 1.0, 1.0]], "energy.e0[1][1]",
         "negative"),
        ("fleet/battery", 0, "fleet.battery", "less than or equal to the minimum"),
        ("fleet/capacity", 1.5, "equipment", "more than the capacity"),
        ("epochs/count", "five", "epochs.count", "is not of type 'integer'"),
        ("objective/horizon", 9, "objective.horizon", "leaves no full window"),
        ("fleet/default_uavs", 0, "fleet.default_uavs", "less than the minimum"),
        ("zones/0/x", None, "zones[0].x", "is not of type 'number'"),
        ("fleet/speed", 3, "fleet", "unknown key ('speed' was unexpected)"),
        ("fleet/battery", _DELETE, "fleet", "'battery' is missing"),
        ("locations/1/name", "D", "locations[1].name", "duplicate name 'D'"),
    ],
)
def test_bad_input_names_field_and_reason(path: str, value: Any, field: str, words: str) -> None:
    doc = instance_doc("tiny-delivery")
    if path.startswith("energy/e"):
        doc["energy"]["e1"] = [[0.0, 1.0, 1.0]] * 3
    _set(doc, path, value)
    with pytest.raises(InstanceError) as err:
        instances.parse(doc)
    assert err.value.field == field
    assert words in err.value.reason
    assert "\n" not in str(err.value)


def test_depot_diagonal_must_be_free() -> None:
    doc = instance_doc("tiny-hover")
    doc["energy"]["e0"] = [[1.0, 1.0, 1.0]] * 3
    doc["energy"]["e1"] = [[0.0, 1.0, 1.0]] * 3
    with pytest.raises(InstanceError, match="must cost nothing"):
        instances.parse(doc)


def test_bad_files(tmp_path: Path) -> None:
    p = tmp_path / "x.json"
    p.write_text("{\"format\": ", encoding="utf-8")
    with pytest.raises(InstanceError, match="not valid JSON"):
        instances.load(p)
    with pytest.raises(InstanceError, match="neither a file nor a bundled instance"):
        instances.load("sf-nowhere")
    p.write_text(json.dumps([1, 2]), encoding="utf-8")
    with pytest.raises(InstanceError, match="is not of type 'object'"):
        instances.load(p)


def test_latlon_inside_san_francisco() -> None:
    inst = instances.load("sf-large")
    for arr in (inst.latlon, inst.zone_latlon):
        assert np.all((arr[:, 0] > 37.70) & (arr[:, 0] < 37.82))
        assert np.all((arr[:, 1] > -122.52) & (arr[:, 1] < -122.35))


@pytest.mark.parametrize(
    ("text_change", "words"),
    [(('"capacity": 2.5', '"capacity": NaN'), "NaN is not a number JSON allows"),
     (('"battery": 200.0', '"battery": 1e999'), "1e999 is too large"),
     (('"battery": 200.0', '"battery": ' + "9" * 40), "has too many digits")],
)
def test_non_finite_numbers_in_files(tmp_path: Path, text_change: tuple[str, str],
                                     words: str) -> None:
    text = json.dumps(instance_doc("tiny-hover"))
    assert text_change[0] in text
    p = tmp_path / "x.json"
    p.write_text(text.replace(*text_change), encoding="utf-8")
    with pytest.raises(InstanceError, match=words):
        instances.load(p)
    p.write_bytes(b"\xff\xfe" + text.encode())
    with pytest.raises(InstanceError, match="not UTF-8"):
        instances.load(p)


@pytest.mark.parametrize(("key", "value"),
                         [("epsilon", -3.125), ("hover_km", -5), ("epsilon", "x")])
def test_paper_parameters_must_be_non_negative_numbers(key: str, value: Any) -> None:
    doc = instance_doc("tiny-hover")
    doc["energy"]["parameters"][key] = value
    with pytest.raises(InstanceError) as err:
        instances.parse(doc)
    assert err.value.field == f"energy.parameters.{key}"


def test_nan_scalar_in_memory() -> None:
    doc = instance_doc("tiny-hover")
    doc["fleet"]["capacity"] = float("nan")
    with pytest.raises(InstanceError, match="not a finite number") as err:
        instances.parse(doc)
    assert err.value.field == "fleet.capacity"
