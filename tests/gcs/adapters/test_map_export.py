"""`map export`: the bundle as GeoJSON and GeoTIFF, read back with json and rasterio."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from gcs.cli import main
from shared.geo import LocalFrame
from shared.maps import Airspace, MapBundle

rasterio = pytest.importorskip("rasterio")
FIX = Path(__file__).parents[1] / "importers" / "fixtures"


def test_export_geojson_and_geotiff_read_back(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "m.stmap"
    assert main(["map", "build", "--box", "49.65,19.13,49.82,19.28", "--origin", "49.685,19.19,348",
                 "--synthetic", "4", "--spacing", "150", "--airspace", str(FIX / "zywiec.openair"),
                 "-o", str(out)]) == 0
    gj, tif = tmp_path / "m.geojson", tmp_path / "m.tif"
    assert main(["map", "export", str(out), "--geojson", str(gj), "--geotiff", str(tif)]) == 0
    b = MapBundle.load(out)
    doc = json.loads(gj.read_text())
    layers = [f["properties"]["layer"] for f in doc["features"]]
    assert layers.count("no_fly_zone") == len(b.airspace.zones) and "map_box" in layers
    origin = next(f for f in doc["features"] if f["id"] == "origin")
    assert origin["properties"]["synthetic_terrain"] is True
    # The zones read back with the project's own GeoJSON reader: same refs and limits.
    zones_only = {"type": "FeatureCollection",
                  "features": [f for f in doc["features"] if f["properties"]["layer"] == "no_fly_zone"]}
    back = Airspace.from_geojson_dict(zones_only, b.frame, terrain=b.terrain, reach_m=b.margin_h_m)
    for z0, z1 in zip(b.airspace.zones, back.zones):
        assert (z0.id, z0.floor_ref, z0.ceiling_ref) == (z1.id, z1.floor_ref, z1.ceiling_ref)
        assert z0.floor_agl_m == z1.floor_agl_m and z0.ceiling_agl_m == z1.ceiling_agl_m
        assert np.allclose(z0.polygon_m, z1.polygon_m, atol=1e-3)
    with rasterio.open(tif) as src:
        assert src.crs.to_string() == "EPSG:4326" and src.tags()["synthetic_terrain"] == "true"
        a = src.read(1)
        rng = np.random.default_rng(3)
        rows = rng.integers(0, src.height, 20)
        cols = rng.integers(0, src.width, 20)
        for r, c in zip(rows, cols):
            lon, lat = src.xy(int(r), int(c))
            capsys.readouterr()
            assert main(["map", "info", str(out), "--at", f"{lat},{lon}", "--json"]) == 0
            elev = json.loads(capsys.readouterr().out)["elevation_m"]
            if elev is None:
                assert np.isnan(a[r, c])
            else:
                assert a[r, c] == pytest.approx(elev, abs=0.5)
    assert main(["map", "export", str(out)]) == 2


def test_export_of_a_bad_bundle_names_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.stmap"
    bad.write_bytes(b"x")
    assert main(["map", "export", str(bad), "--geojson", str(tmp_path / "x.geojson")]) == 2
    assert "bad.stmap" in capsys.readouterr().err and not (tmp_path / "x.geojson").exists()
    assert LocalFrame  # (imported for type context)
