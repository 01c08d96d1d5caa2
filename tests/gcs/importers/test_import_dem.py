"""GeoTIFF terrain import on the real files (EPSG:4326 SRTM samples, Swiss LV03 10 m DEM) against
independent references, mosaics, and every failure named."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs.cli import main
from gcs.importers.dem import terrain_from_dems
from shared.geo import LocalFrame
from shared.maps import MapBundle, MapError, Terrain
from shared.paths import shared_data_dir

rasterio = pytest.importorskip("rasterio")

ZYWIEC = LocalFrame(49.685, 19.19, 347.0)
ZBOX = (49.65, 19.13, 49.82, 19.28)
DAVOS = LocalFrame(46.8175, 9.8275, 1560.0)
DBOX = (46.80, 9.80, 46.835, 9.855)


def _data(rel: str) -> Path:
    p = shared_data_dir() / rel
    if not p.is_file():
        pytest.skip(f"real data file not found at {p} (set STRATOS_DATA_DIR)")
    return p


def test_zywiec_geotiff_reproduces_the_hgt_reader() -> None:
    tif = _data("dem/zywiec_srtm3_epsg4326.tif")
    hgt_dir = _data("srtm/N49E019.hgt").parent
    t, sources = terrain_from_dems([tif], ZYWIEC, ZBOX, 90.0)
    h = Terrain.from_srtm(hgt_dir, ZYWIEC, ZBOX, 90.0)
    assert t.source == "dem:zywiec_srtm3_epsg4326.tif" and sources[0].crs == "EPSG:4326"
    assert np.max(np.abs(t.elev_m - h.elev_m)) < 0.01            # every node, to the centimetre
    assert float(t.elevation_m(0.0, 0.0)) == pytest.approx(347.0, abs=0.01)
    assert 290.0 < float(t.elev_m.min()) < 300.0 and 925.0 < float(t.elev_m.max()) < 935.0


def _pyproj_bilinear(tif: Path, lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
    """Bilinear interpolation of the file at WGS84 points reprojected with pyproj (not rasterio)."""
    from pyproj import Transformer
    with rasterio.open(tif) as src:
        a = src.read(1).astype(np.float64)
        tr = src.transform
        crs = src.crs.to_string()
    east, north = Transformer.from_crs("EPSG:4326", crs, always_xy=True).transform(lon, lat)
    col = (np.asarray(east) - tr.c) / tr.a - 0.5
    row = (np.asarray(north) - tr.f) / tr.e - 0.5
    r0, c0 = np.floor(row).astype(int), np.floor(col).astype(int)
    fr, fc = row - r0, col - c0
    return ((a[r0, c0] * (1 - fc) + a[r0, c0 + 1] * fc) * (1 - fr)
            + (a[r0 + 1, c0] * (1 - fc) + a[r0 + 1, c0 + 1] * fc) * fr)


def test_davos_lv03_dem_at_10_m_agrees_with_an_independent_reprojection() -> None:
    tif = _data("dem/davosdorf.tif")
    t, sources = terrain_from_dems([tif], DAVOS, DBOX, 10.0)
    assert sources[0].crs == "EPSG:21781" and t.spacing_m == (10.0, 10.0)
    assert 1530.0 < float(t.elev_m.min()) and float(t.elev_m.max()) < 2845.0
    rng = np.random.default_rng(20)
    # 20 random nodes of the map: the map's elevations against the file, < 2 m (mm in practice).
    i = rng.integers(0, t.shape[1], 20)
    j = rng.integers(0, t.shape[0], 20)
    z = t.elev_m[j, i].astype(np.float64)
    lat, lon, _ = DAVOS.lla_from_map(np.column_stack([t.x_m[i], t.y_m[j], z]))
    ref = _pyproj_bilinear(tif, lat, lon)
    assert np.max(np.abs(z - ref)) < 2.0
    assert np.max(np.abs(z - ref)) < 0.05
    # 20 random points anywhere: the map's bilinear surface between its 10 m nodes re-interpolates
    # the file's (also 10 m) surface, so steep cells differ by metres at worst; over 2000 points
    # the median is centimetres and 99 % are within 2 m.
    x = rng.uniform(t.x_m[0], t.x_m[-1], 2000)
    y = rng.uniform(t.y_m[0], t.y_m[-1], 2000)
    z = t.elevation_m(x, y)
    lat, lon, _ = DAVOS.lla_from_map(np.column_stack([x, y, z]))
    d = np.abs(z - _pyproj_bilinear(tif, lat, lon))
    assert np.median(d) < 0.25 and np.percentile(d, 99) < 2.0
    assert np.median(d[:20]) < 0.25


def _write_tif(path: Path, data: np.ndarray, transform: object, crs: str | None = "EPSG:4326",
               nodata: float | None = None, unit: str | None = None) -> Path:
    profile = {"driver": "GTiff", "width": data.shape[1], "height": data.shape[0], "count": 1,
               "dtype": str(data.dtype), "transform": transform, "nodata": nodata}
    if crs is not None:
        profile["crs"] = crs
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(data, 1)
        if unit:
            dst.set_band_unit(1, unit)
    return path


def test_mosaic_first_file_wins_and_halves_join_seamlessly(tmp_path: Path) -> None:
    tif = _data("dem/zywiec_srtm3_epsg4326.tif")
    with rasterio.open(tif) as src:
        a = src.read(1)
        tr = src.transform
    from rasterio.transform import Affine
    west = _write_tif(tmp_path / "west.tif", a[:, :150], tr, nodata=-32768)
    east = _write_tif(tmp_path / "east.tif", a[:, 149:], tr @ Affine.translation(149, 0),
                      nodata=-32768)
    whole, _ = terrain_from_dems([tif], ZYWIEC, ZBOX, 180.0)
    joined, srcs = terrain_from_dems([west, east], ZYWIEC, ZBOX, 180.0)
    assert [s.path.name for s in srcs] == ["west.tif", "east.tif"]
    assert np.max(np.abs(joined.elev_m - whole.elev_m)) < 1e-3
    flat = _write_tif(tmp_path / "flat.tif", np.full((10, 10), 1000, dtype=np.int16),
                      rasterio.transform.from_origin(19.0, 50.0, 0.05, 0.05))
    first, _ = terrain_from_dems([flat, tif], ZYWIEC, ZBOX, 180.0)
    assert np.allclose(first.elev_m, 1000.0)


def test_dem_failures_name_the_file(tmp_path: Path) -> None:
    from rasterio.transform import from_origin
    small = _write_tif(tmp_path / "small.tif", np.full((10, 10), 500, dtype=np.int16),
                       from_origin(19.10, 49.70, 0.01, 0.01))
    with pytest.raises(MapError, match=r"DEM small.tif does not cover the box .*grid nodes uncovered"):
        terrain_from_dems([small], ZYWIEC, ZBOX, 500.0)
    nocrs = _write_tif(tmp_path / "nocrs.tif", np.full((10, 10), 500, dtype=np.int16),
                       from_origin(19.0, 50.0, 0.05, 0.05), crs=None)
    with pytest.raises(MapError, match=r"nocrs.tif: the raster has no coordinate reference system"):
        terrain_from_dems([nocrs], ZYWIEC, ZBOX, 500.0)
    holes = np.full((10, 10), 500, dtype=np.int16)
    holes[4:6, 4:6] = -9999
    void = _write_tif(tmp_path / "void.tif", holes, from_origin(19.0, 50.0, 0.05, 0.05), nodata=-9999)
    with pytest.raises(MapError, match=r"DEM void.tif does not cover"):
        terrain_from_dems([void], ZYWIEC, ZBOX, 500.0)
    undeclared = _write_tif(tmp_path / "undeclared.tif", holes, from_origin(19.0, 50.0, 0.05, 0.05))
    with pytest.raises(MapError, match=r"undeclared.tif: elevation -[0-9.]+ m .*plausible range"):
        terrain_from_dems([undeclared], ZYWIEC, ZBOX, 500.0)
    feet = _write_tif(tmp_path / "feet.tif", np.full((10, 10), 1000.0, dtype=np.float32),
                      from_origin(19.0, 50.0, 0.05, 0.05), unit="ft")
    t, _ = terrain_from_dems([feet], ZYWIEC, ZBOX, 500.0)
    assert np.allclose(t.elev_m, 304.8)
    parsecs = _write_tif(tmp_path / "pc.tif", np.full((10, 10), 1.0, dtype=np.float32),
                         from_origin(19.0, 50.0, 0.05, 0.05), unit="parsec")
    with pytest.raises(MapError, match=r"pc.tif: band 1 unit 'parsec'"):
        terrain_from_dems([parsecs], ZYWIEC, ZBOX, 500.0)
    text = tmp_path / "notes.tif"
    text.write_text("not a raster")
    with pytest.raises(MapError, match=r"notes.tif: not a raster GDAL can read"):
        terrain_from_dems([text], ZYWIEC, ZBOX, 500.0)
    with pytest.raises(MapError, match=r"missing.tif: DEM file not found"):
        terrain_from_dems([tmp_path / "missing.tif"], ZYWIEC, ZBOX, 500.0)


def test_map_build_with_a_bad_dem_writes_nothing(tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.tif"
    bad.write_text("x")
    out = tmp_path / "m.stmap"
    assert main(["map", "build", "--box", "49.67,19.17,49.71,19.22", "--origin", "49.685,19.19,347",
                 "--dem", str(bad), "-o", str(out)]) == 2
    assert "bad.tif" in capsys.readouterr().err and not out.exists()


@pytest.mark.slow
def test_davos_map_build_and_plan_local_end_to_end(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """A 10 m map of Davos from the LV03 GeoTIFF, then the onboard local planner over it: a goal
    behind a ridge whose straight line cuts into terrain + margin."""
    tif = _data("dem/davosdorf.tif")
    out = tmp_path / "davos.stmap"
    assert main(["map", "build", "--box", "46.80,9.80,46.835,9.855", "--origin",
                 "46.8175,9.8275,1560", "--dem", str(tif), "--spacing", "10", "-o", str(out)]) == 0
    b = MapBundle.load(out)
    assert b.terrain.source == "dem:davosdorf.tif" and b.spacing_m == 10.0
    assert b.provenance["terrain"]["files"][0]["crs"] == "EPSG:21781"
    assert b.provenance["terrain"]["files"][0]["sha256"].startswith("90dc3578")
    start, goal = (0.0, -1700.0, 2440.0), (0.0, 1700.0, 2440.0)
    line = np.linspace(start, goal, 400)
    assert not b.obstacle_map().is_free(line).all()          # the straight line is blocked
    exe = Path(sys.executable).parent / "stratos-onboard"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "onboard.cli"]
    res = subprocess.run([*cmd, "plan-local", "--map", str(out), "--from=0,-1700,2440,0",
                          "--to=0,1700,2440,0", "--budget", "2", "--seed", "1", "--json"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert doc["status"] == "EXACT" and doc["ncol"] == 0
    pts = np.asarray(doc["waypoints_map_m"], dtype=float)
    assert b.obstacle_map().is_free(pts).all()
    assert np.allclose(pts[-1], goal, atol=15.0)
