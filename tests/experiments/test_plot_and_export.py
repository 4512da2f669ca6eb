"""Looking at a plan: the figure's file and size, the GeoJSON's structure and coordinates."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
import pytest

import instances
from decomp.cli import main
from experiments.geojson import plan_geojson
from experiments.plot import plot_plan
from experiments.satisfaction import window_satisfaction, worst_zone_satisfaction
from formulations.check import check
from formulations.plan import load_plan
from instances.io import DATA_DIR


@pytest.fixture(scope="module")
def sf_small() -> tuple[instances.Instance, object, object]:
    inst = instances.load("sf-small")
    plan = load_plan(DATA_DIR / "sf-small.plan.json", inst)
    return inst, plan, check(inst, plan)


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


@pytest.mark.parametrize("dpi, size", [(100, (1400, 600)), (50, (700, 300))])
def test_plot_writes_an_image_of_the_right_size(sf_small: tuple, tmp_path: Path, dpi: int,
                                                size: tuple[int, int]) -> None:
    inst, plan, rep = sf_small
    out = plot_plan(inst, plan, rep, tmp_path / "plan.png", dpi=dpi)
    assert out.stat().st_size > 10_000 and _png_size(out) == size
    svg = plot_plan(inst, plan, rep, tmp_path / "plan.svg")
    assert svg.read_text().lstrip().startswith(("<?xml", "<svg"))


def test_worst_zone_satisfaction_is_the_checkers_minimum(sf_small: tuple) -> None:
    inst, _, rep = sf_small
    sig = window_satisfaction(inst, rep.served)
    worst = worst_zone_satisfaction(inst, rep.served)
    assert np.nanmin(worst) == pytest.approx(rep.theta, abs=1e-12)
    for m, name in enumerate(("coverage", "monitoring")):
        assert np.nanmin(sig[:, m, :]) == pytest.approx(rep.sigma_bar[name], abs=1e-12)


def test_geojson_is_valid_and_round_trips_coordinates(sf_small: tuple) -> None:
    inst, plan, rep = sf_small
    doc = json.loads(json.dumps(plan_geojson(inst, plan, rep)))
    assert doc["type"] == "FeatureCollection"
    kinds: dict[str, int] = {}
    for f in doc["features"]:
        assert f["type"] == "Feature" and isinstance(f["properties"], dict)
        g = f["geometry"]
        pts = [g["coordinates"]] if g["type"] == "Point" else g["coordinates"]
        assert g["type"] in ("Point", "LineString") and (g["type"] == "Point" or len(pts) >= 2)
        for lon, lat in pts:
            assert -180 <= lon <= 180 and -90 <= lat <= 90
        kinds[f["properties"]["kind"]] = kinds.get(f["properties"]["kind"], 0) + 1
        p = f["properties"]
        if p["kind"] in ("location", "depot"):
            assert (pts[0][1], pts[0][0]) == tuple(inst.latlon[p["index"]])   # exact
        if p["kind"] == "zone":
            assert (pts[0][1], pts[0][0]) == tuple(inst.zone_latlon[p["index"]])
        if p["kind"] == "sortie":
            s = plan.uavs[p["uav"]].sorties[p["sortie"]]
            assert [(b, a) for a, b in pts] == [tuple(inst.latlon[x]) for x in s.locations()]
    assert kinds == {"depot": 2, "location": inst.n_locations - 2, "zone": inst.n_zones,
                     "sortie": sum(len(u.sorties) for u in plan.uavs),
                     "delivery": inst.n_deliveries}


def test_plot_and_export_commands(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    png, gj = tmp_path / "p.png", tmp_path / "p.geojson"
    assert main(["plot", "sf-small", "sf-small.plan", "-o", str(png)]) == 0
    assert _png_size(png) == (1400, 600)
    assert main(["export", "sf-small", "sf-small.plan", "--geojson", str(gj)]) == 0
    assert json.loads(gj.read_text())["properties"]["instance"] == "sf-small"
    capsys.readouterr()
    assert main(["plot", "sf-small", "sf-small.plan", "-o", str(tmp_path / "p.gif")]) == 2
    err = capsys.readouterr().err
    assert "-o" in err and len(err.strip().splitlines()) == 1
