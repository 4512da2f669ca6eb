"""The SF-like scenario generator: determinism, the bundled files, sizes and structure."""

from __future__ import annotations

import numpy as np
import pytest

import instances
from instances import InstanceError
from instances.io import dumps_instance, resolve
from instances.scenario import DEFAULT_SEED, ScenarioParams, generate


@pytest.mark.parametrize("size", ["micro", "small", "large"])
def test_generator_reproduces_bundled_files_byte_for_byte(size: str) -> None:
    text = dumps_instance(generate(size, DEFAULT_SEED))
    assert text == resolve(f"sf-{size}").read_text(encoding="utf-8")


def test_seed_changes_the_draw_and_same_seed_repeats() -> None:
    a, b, c = generate("small", 5), generate("small", 5), generate("small", 6)
    assert dumps_instance(a) == dumps_instance(b)
    assert a.content_hash != c.content_hash


@pytest.mark.parametrize(
    ("name", "L", "Z", "P", "T", "H", "depots"),
    [("sf-large", 40, 50, 20, 20, 10, 5), ("sf-small", 15, 21, 8, 20, 10, 2),
     ("sf-micro", 6, 7, 3, 9, 4, 1)],
)
def test_sizes(name: str, L: int, Z: int, P: int, T: int, H: int, depots: int) -> None:
    inst = instances.load(name)
    assert (inst.n_locations, inst.n_zones, inst.n_deliveries, inst.n_epochs, inst.horizon,
            len(inst.depots)) == (L, Z, P, T, H, depots)


def test_small_is_a_contiguous_cut_of_large() -> None:
    large, small = instances.load("sf-large"), instances.load("sf-small")
    by_name = {n: i for i, n in enumerate(large.location_names)}
    idx = [by_name[n] for n in small.location_names]
    np.testing.assert_array_equal(large.coords[idx], small.coords)
    np.testing.assert_array_equal(large.link_rate[np.ix_(idx, idx)], small.link_rate)
    assert 0.3 <= small.n_locations / large.n_locations <= 0.4
    # Every small zone is a large zone with the same demand over the same epochs.
    for j, xy in enumerate(small.zone_coords):
        J = int(np.flatnonzero((large.zone_coords == xy).all(axis=1))[0])
        np.testing.assert_array_equal(large.demand[:, :, J], small.demand[:, :, j])


def test_paper_numbers() -> None:
    inst = instances.load("sf-large")
    assert (inst.empty_weight, inst.capacity, inst.battery) == (4.0, 2.5, 200.0)
    assert (inst.radio_weight, inst.camera_weight) == (1.0, 1.0)
    assert inst.energy_model["parameters"]["epsilon"] == 3.125
    assert inst.epoch_minutes == 10.0
    widths: dict[str, set[int]] = {k: set() for k in ("blood", "medicine")}
    for p in range(inst.n_deliveries):
        widths[inst.delivery_kinds[p]].add(int(inst.delivery_end[p] - inst.delivery_start[p]) + 1)
    assert widths == {"blood": {5}, "medicine": {10}}


def test_structure_of_the_flood() -> None:
    inst = instances.load("sf-large")
    q = inst.quality
    # About two serving locations per zone; never a depot; every zone servable from a location
    # where the ground network is up.
    per_zone = (q[:, 0, :] > 0).sum(axis=0)
    assert 2.0 <= per_zone.mean() <= 2.3 and per_zone.min() >= 2
    assert not q[inst.depots].any()
    up = inst.ground_rate > 0
    assert ((q[:, 0, :] > 0) & up[:, None]).any(axis=0).all()
    assert 0 < (~up).sum() < inst.n_locations / 4
    assert up[inst.depots].all()
    # Monitoring demand n = 1 in a small subset; coverage demand everywhere, varying in time.
    mon = inst.demand[:, 1, :]
    monitored = mon.sum(axis=0) > 0
    assert 0 < monitored.sum() <= 10
    assert set(np.unique(mon[:, monitored])) == {1.0}
    cov = inst.demand[:, 0, :]
    assert (cov > 0).all()
    assert (cov.max(axis=0) > 1.5 * cov.min(axis=0)).all()


def test_custom_sizes_and_bad_options() -> None:
    inst = generate("custom", 3, cols=5, rows=4, n_zones=12, n_deliveries=4, epochs=16,
                    horizon=6, default_uavs=4, depot_cells=((0, 0), (4, 3)))
    assert (inst.n_locations, inst.n_zones, inst.n_deliveries, inst.n_epochs) == (20, 12, 4, 16)
    with pytest.raises(InstanceError, match="not a scenario parameter"):
        generate("custom", 1, colz=3)
    with pytest.raises(InstanceError, match="unknown size"):
        generate("huge", 1)
    with pytest.raises(InstanceError, match="non-negative integer"):
        generate("small", -1)
    with pytest.raises(InstanceError, match="cols: expected an integer >= 2"):
        generate("custom", 1, cols=1)
    with pytest.raises(InstanceError, match="leaves no full window"):
        generate("custom", 1, epochs=8)
    with pytest.raises(InstanceError, match="outside the 4 x 3 grid"):
        generate("custom", 1, cols=4, rows=3, depot_cells=((5, 0),))
    # Without explicit depots, the reference depots are scaled onto the grid's edge.
    small_grid = generate("custom", 2, cols=5, rows=4, n_zones=20, n_deliveries=4, epochs=16,
                          horizon=6, default_uavs=4)
    assert len(small_grid.depots) >= 2
    assert isinstance(ScenarioParams().hover_km, float)
