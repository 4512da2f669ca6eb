"""The rotary-wing energy model: IPOPT's speeds, the closed forms, conservative tables."""

from __future__ import annotations

import numpy as np
import pytest

import instances
from instances.rotorcraft import RotorcraftEnergy

MODEL = RotorcraftEnergy()
MASSES = [20 / 9.81, 4.0, 5.25, 6.5]


def _per_metre(v: np.ndarray, mass: float) -> np.ndarray:
    return (MODEL.power(v, mass) - MODEL.hover_power(mass)) / v


@pytest.mark.parametrize("mass", MASSES)
def test_ipopt_speed_matches_a_dense_grid(mass: float) -> None:
    grid = np.arange(0.1, MODEL.max_speed, 1e-4)
    best = grid[int(np.argmin(_per_metre(grid, mass)))]
    assert MODEL.best_speed(mass) == pytest.approx(best, abs=1e-3)


@pytest.mark.parametrize("mass", MASSES)
def test_energy_per_metre_is_unimodal(mass: float) -> None:
    # what makes max(V*, d/Δ) the constrained optimum
    f = _per_metre(np.arange(0.1, MODEL.max_speed, 1e-3), mass)
    k = int(np.argmin(f))
    assert (np.diff(f[:k + 1]) <= 1e-12).all() and (np.diff(f[k:]) >= -1e-12).all()


def test_hover_power_closed_form_and_the_papers_values() -> None:
    # Zeng, Xu and Zhang (2019), Table I: W = 20 N gives P0 = 79.86 W and Pi = 88.63 W
    m = 20 / 9.81
    assert MODEL.blade_power == pytest.approx(79.86, abs=5e-3)
    assert MODEL.induced_power(m) == pytest.approx(88.63, abs=5e-3)
    assert MODEL.induced_velocity(m) == pytest.approx(4.03, abs=5e-3)
    for mass in MASSES:
        closed = 0.012 / 8 * 1.225 * 0.05 * 0.503 * 300 ** 3 * 0.4 ** 3 \
            + 1.1 * (mass * 9.81) ** 1.5 / np.sqrt(2 * 1.225 * 0.503)
        assert MODEL.hover_power(mass) == pytest.approx(closed, rel=1e-12)
        assert float(MODEL.power(0.0, mass)) == pytest.approx(closed, rel=1e-12)
        assert MODEL.move_energy(0.0, mass, 600.0) == pytest.approx(closed / 6, rel=1e-12)


@pytest.mark.parametrize("d_km", [0.3, 1.0, 1.6, 5.4])
def test_a_move_takes_the_cheapest_speed_that_arrives(d_km: float) -> None:
    mass, epoch = 5.5, 600.0
    need = 1000 * d_km / epoch
    v = np.arange(need, MODEL.max_speed, 1e-4)
    e = (MODEL.power(v, mass) * 1000 * d_km / v
         + MODEL.hover_power(mass) * (epoch - 1000 * d_km / v)) / 3600
    assert MODEL.move_energy(d_km, mass, epoch) == pytest.approx(float(e.min()), rel=1e-7)
    assert MODEL.move_energy(d_km, mass, epoch) <= MODEL.move_energy(0.0, mass, epoch)


def test_both_models_offer_the_same_interface() -> None:
    from instances.energy import EnergyModel, PaperEnergy

    inst = instances.load("sf-micro")
    models: list[EnergyModel] = [PaperEnergy(hover_km=0.8), MODEL]
    for m in models:
        e0, e1 = m.tables(inst.distance, inst.is_depot, inst.empty_weight, inst.capacity,
                          inst.epoch_minutes)
        assert e0.shape == e1.shape == (inst.n_locations,) * 2
        assert m.name in ("paper", "rotorcraft") and m.parameters()
    paper = models[0].tables(inst.distance, inst.is_depot, inst.empty_weight)
    np.testing.assert_allclose(paper[0], inst.e0, atol=1e-6)


def test_too_fast_a_move_and_bad_parameters_are_rejected() -> None:
    with pytest.raises(ValueError, match="maximum speed"):
        MODEL.move_energy(20.0, 5.0, 600.0)
    with pytest.raises(ValueError, match="disc_area"):
        RotorcraftEnergy(disc_area=0.0)


def test_tables_over_estimate_every_mass_in_the_range() -> None:
    inst = instances.load("sf-micro")
    e0, e1, rep = MODEL.bounded_tables(inst.distance, inst.is_depot, inst.empty_weight,
                                       inst.capacity, inst.epoch_minutes)
    loads = np.linspace(0.0, inst.capacity, 257)   # not only the 51 sample points
    L = inst.n_locations
    for i in range(L):
        for j in range(L):
            if not inst.can_move[i, j]:
                continue
            if i == j and inst.is_depot[i]:
                assert e0[i, j] == 0 and e1[i, j] == 0
                continue
            exact = np.array([MODEL.move_energy(float(inst.distance[i, j]),
                                                inst.empty_weight + w, 600.0) for w in loads])
            table = e0[i, j] + e1[i, j] * loads
            assert (table >= exact - 1e-9).all()
            assert table[0] == pytest.approx(exact[0], abs=1e-6)   # tight at an empty UAV
    assert rep["nonconvex_moves"] == 0 and 0 < rep["max_over_rel"] < 0.05


def test_a_generated_rotorcraft_instance_plans_and_its_tables_stay_conservative() -> None:
    from formulations.heuristic import heuristic
    from instances.scenario import generate

    inst = generate("micro", energy=MODEL)
    assert inst.energy_model["model"] == "rotorcraft"
    assert inst.energy_model["parameters"]["disc_area"] == 0.503
    loads = np.linspace(0.0, inst.capacity, 41)
    for i, j in zip(*np.nonzero(inst.can_move)):
        if i == j and inst.is_depot[i]:
            continue
        exact = np.array([MODEL.move_energy(float(inst.distance[i, j]), inst.empty_weight + w,
                                            60.0 * inst.epoch_minutes) for w in loads])
        assert (inst.e0[i, j] + inst.e1[i, j] * loads >= exact - 1e-9).all()
    # the same layout on the paper's tables costs far less: hovering 16 Wh against 97 Wh
    paper = instances.load("sf-micro")
    assert inst.e0[1, 1] + inst.e1[1, 1] * 2.5 > 5 * (paper.e0[1, 1] + paper.e1[1, 1] * 2.5)
    res = heuristic(inst, 3)
    assert res.status == "feasible" and res.report is not None and res.report.feasible
    # a saved instance keeps its tables and provenance
    again = instances.parse(instances.io.to_dict(inst))
    assert again.content_hash == inst.content_hash and again.energy_model == inst.energy_model
