"""Terrain (eqs. 3.2-3.8): SRTM reading and void filling, resampling, queries, synthetic ground."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shared.geo import LocalFrame
from shared.maps.errors import MapError
from shared.maps.terrain import Terrain, fill_voids, read_hgt, srtm_tile_name

ZYWIEC = LocalFrame(49.685, 19.19, 0.0)
ZYWIEC_BOX = (49.65, 19.13, 49.82, 19.28)


def _plane_terrain() -> Terrain:
    """z = 100 + 0.1 x + 0.2 y on a 10 m grid: bilinear interpolation is exact on it."""
    x = np.arange(0.0, 101.0, 10.0)
    y = np.arange(-50.0, 51.0, 10.0)
    gx, gy = np.meshgrid(x, y)
    return Terrain(x_m=x, y_m=y, elev_m=100.0 + 0.1 * gx + 0.2 * gy)


def _write_tile(path: Path, n: int, value: int = 500, voids: tuple[tuple[int, int], ...] = ()) -> None:
    a = np.full((n, n), value, dtype=">i2")
    for r, c in voids:
        a[r, c] = -32768
    a.tofile(path)


# --- queries -------------------------------------------------------------------------------
def test_bilinear_exact_on_a_plane_and_nearest_snaps_to_nodes() -> None:
    t = _plane_terrain()
    rng = np.random.default_rng(1)
    x = rng.uniform(0.0, 100.0, 1000)
    y = rng.uniform(-50.0, 50.0, 1000)
    assert np.allclose(t.elevation_m(x, y), 100.0 + 0.1 * x + 0.2 * y, atol=1e-4)
    near = t.elevation_m(np.array([14.0, 16.0, 100.0]), np.array([-50.0, 4.9, 50.0]), method="nearest")
    assert np.allclose(near, [100 + 1 - 10, 100 + 2 + 0, 100 + 10 + 10], atol=1e-4)
    assert t.elevation_m(np.array([[0.0, 100.0]]), 0.0).shape == (1, 2)   # broadcasting kept


def test_bilinear_interpolates_between_nodes_like_the_textbook_formula() -> None:
    x = np.array([0.0, 1.0])
    y = np.array([0.0, 1.0])
    t = Terrain(x_m=x, y_m=y, elev_m=np.array([[0.0, 1.0], [2.0, 7.0]]))
    # f(tx, ty) = (1-tx)(1-ty) z00 + tx(1-ty) z10 + (1-tx) ty z01 + tx ty z11
    assert t.elevation_m(0.25, 0.5)[()] == pytest.approx(0.375 * 0 + 0.125 * 1 + 0.375 * 2 + 0.125 * 7)


def test_is_free_margin_clearance_outside_and_nan() -> None:
    t = _plane_terrain()
    ground = 100.0 + 0.1 * 50 + 0.2 * 0
    pts = np.array([[50.0, 0.0, ground + 10.0],
                    [50.0, 0.0, ground],              # on the ground: not free (strict >, eq. 3.8)
                    [50.0, 0.0, ground + 5.0],
                    [500.0, 0.0, 1e4],                # outside the grid
                    [np.nan, 0.0, 1e4],
                    [50.0, np.nan, 1e4],
                    [50.0, 0.0, np.nan]])
    assert t.is_free(pts).tolist() == [True, False, True, False, False, False, False]
    assert t.is_free(pts, margin_m=6.0).tolist() == [True, False, False, False, False, False, False]
    cl = t.clearance_m(pts)
    assert cl[0] == pytest.approx(10.0, abs=1e-4) and np.isnan(cl[3:]).all()
    assert np.isnan(t.elevation_m(np.nan, 0.0))


def test_bad_arguments_raise_map_error() -> None:
    t = _plane_terrain()
    with pytest.raises(MapError, match="points"):
        t.is_free(np.zeros((3, 2)))
    with pytest.raises(MapError, match="method"):
        t.elevation_m(0.0, 0.0, method="cubic")  # type: ignore[arg-type]
    with pytest.raises(MapError, match="elev_m"):
        Terrain(x_m=np.arange(3.0), y_m=np.arange(2.0), elev_m=np.zeros((3, 2)))
    with pytest.raises(MapError, match="x_m"):
        Terrain(x_m=np.array([0.0, 1.0, 3.0]), y_m=np.arange(2.0), elev_m=np.zeros((2, 3)))
    with pytest.raises(MapError, match="box"):
        Terrain.synthetic(ZYWIEC, (49.8, 19.1, 49.6, 19.3), 90.0, 1)
    with pytest.raises(MapError, match="spacing_m"):
        Terrain.synthetic(ZYWIEC, ZYWIEC_BOX, -5.0, 1)


def test_npz_round_trip_exact() -> None:
    t = Terrain.synthetic(ZYWIEC, ZYWIEC_BOX, 500.0, 4)
    back = Terrain.from_npz_arrays(t.to_npz_arrays())
    assert np.array_equal(back.elev_m, t.elev_m) and back.elev_m.dtype == np.float32
    assert np.array_equal(back.x_m, t.x_m) and np.array_equal(back.y_m, t.y_m)
    assert back.source == t.source
    with pytest.raises(MapError, match="elev_m"):
        Terrain.from_npz_arrays({"x_m": t.x_m, "y_m": t.y_m})


# --- synthetic -----------------------------------------------------------------------------
def test_synthetic_is_deterministic_mountain_like_and_box_independent() -> None:
    a = Terrain.synthetic(ZYWIEC, ZYWIEC_BOX, 200.0, seed=1)
    b = Terrain.synthetic(ZYWIEC, ZYWIEC_BOX, 200.0, seed=1)
    c = Terrain.synthetic(ZYWIEC, ZYWIEC_BOX, 200.0, seed=2)
    assert np.array_equal(a.elev_m, b.elev_m)
    assert not np.array_equal(a.elev_m, c.elev_m)
    # The same ground at the same map-frame point whatever the box: a sub-box agrees on its nodes.
    sub = Terrain.synthetic(ZYWIEC, (49.70, 19.16, 49.75, 19.22), 200.0, seed=1)
    i0 = int(np.searchsorted(a.x_m, sub.x_m[0]))
    j0 = int(np.searchsorted(a.y_m, sub.y_m[0]))
    ny, nx = sub.shape
    assert np.allclose(sub.elev_m, a.elev_m[j0:j0 + ny, i0:i0 + nx], atol=1e-3)


@pytest.mark.parametrize("seed", [1, 3, 7])
def test_synthetic_elevations_and_slopes_are_realistic(seed: int) -> None:
    frame = LocalFrame(49.3, 19.6, 0.0)
    t = Terrain.synthetic(frame, (49.1, 19.3, 49.5, 19.9), 150.0, seed)
    assert 290.0 <= float(t.elev_m.min()) < 600.0
    assert 1400.0 < float(t.elev_m.max()) <= 2600.0
    assert 20.0 < t.max_slope_deg() <= 40.0


# --- SRTM files (synthetic .hgt written to tmp_path) ---------------------------------------
def test_hgt_resolution_detected_and_voids_filled(tmp_path: Path) -> None:
    p = tmp_path / "N10E020.hgt"
    _write_tile(p, 1201, 700, voids=((5, 5), (5, 6), (600, 600)))
    tile = read_hgt(p)
    assert tile.n == 1201 and (tile.lat_sw_deg, tile.lon_sw_deg) == (10, 20)
    assert tile.voids_filled == 3 and float(tile.samples_m.min()) == 700.0
    p3 = tmp_path / "S01W001.hgt"
    _write_tile(p3, 3601, 5)
    tile3 = read_hgt(p3)
    assert tile3.n == 3601 and (tile3.lat_sw_deg, tile3.lon_sw_deg) == (-1, -1)


def test_fill_voids_neighbour_mean_and_blob() -> None:
    a = np.array([[1, 2, 3], [4, -32768, 6], [7, 8, 9]], dtype=np.int16)
    filled, n = fill_voids(a)
    assert n == 1 and filled[1, 1] == pytest.approx(5.0)
    blob = np.full((9, 9), 100, dtype=np.int16)
    blob[2:7, 2:7] = -32768                      # needs several sweeps
    out, n = fill_voids(blob)
    assert n == 25 and np.allclose(out, 100.0)
    with pytest.raises(MapError, match="all 4 samples"):
        fill_voids(np.full((2, 2), -32768, dtype=np.int16), where="tile X")


@pytest.mark.parametrize("size", [0, 1000, 1201 * 1201 * 2 - 2, 1201 * 1201 * 2 + 1])
def test_truncated_or_odd_sized_hgt_names_file_and_size(tmp_path: Path, size: int) -> None:
    p = tmp_path / "N49E019.hgt"
    p.write_bytes(b"\x01" * size)
    with pytest.raises(MapError) as err:
        read_hgt(p)
    assert "N49E019.hgt" in str(err.value) and str(size) in str(err.value)


def test_bad_tile_name(tmp_path: Path) -> None:
    p = tmp_path / "tile.hgt"
    p.write_bytes(b"")
    with pytest.raises(MapError, match="tile.hgt"):
        read_hgt(p)


def test_box_not_covered_names_the_missing_tile(tmp_path: Path) -> None:
    _write_tile(tmp_path / "N49E019.hgt", 1201, 400)
    frame = LocalFrame(49.9, 19.9, 0.0)
    with pytest.raises(MapError, match="N50E019.hgt"):
        Terrain.from_srtm(tmp_path, frame, (49.8, 19.8, 50.1, 19.99), 500.0)
    with pytest.raises(MapError, match="N49E020.hgt"):
        Terrain.from_srtm(tmp_path, frame, (49.8, 19.8, 49.95, 20.1), 500.0)


def test_mosaic_of_two_tiles_is_seamless(tmp_path: Path) -> None:
    # Two 3" tiles: a ramp in longitude continuing across the shared edge at 20 E.
    n = 1201
    lon = np.linspace(0.0, 1.0, n)
    for lon0 in (19, 20):
        ramp = np.round(1000.0 * (lon0 - 19 + lon)).astype(">i2")
        np.tile(ramp, (n, 1)).tofile(tmp_path / srtm_tile_name(49, lon0))
    frame = LocalFrame(49.5, 20.0, 0.0)
    t = Terrain.from_srtm(tmp_path, frame, (49.4, 19.9, 49.6, 20.1), 250.0)
    lat, lon_q, _ = frame.lla_from_map(np.stack([np.full(5, 0.0), np.linspace(-5e3, 5e3, 5),
                                                 np.zeros(5)], axis=1))
    assert t.source == "srtm:N49E019.hgt,N49E020.hgt"
    expected = 1000.0 * (np.asarray(lon_q) - 19.0)
    assert np.allclose(t.elevation_m(np.zeros(5), np.linspace(-5e3, 5e3, 5)), expected, atol=1.0)


# --- the real tile -------------------------------------------------------------------------
@pytest.mark.srtm
def test_real_tile_voids_and_zywiec_ground(srtm_tile_dir: Path) -> None:
    tile = read_hgt(srtm_tile_dir / "N49E019.hgt")
    assert tile.n == 1201 and tile.voids_filled == 27
    assert float(tile.samples_m.min()) > 0.0
    t = Terrain.from_srtm(srtm_tile_dir, ZYWIEC, ZYWIEC_BOX, 90.0)
    assert t.voids_filled == 27
    ground = float(t.elevation_m(0.0, 0.0)[()])
    assert abs(ground - 347.0) < 25.0
    assert 850.0 < float(t.elev_m.max()) < 1000.0          # box max about 933 m
    assert t.is_free(np.array([[0.0, 0.0, ground + 50.0]]))[0]
    assert not t.is_free(np.array([[0.0, 0.0, ground + 50.0]]), margin_m=100.0)[0]


@pytest.mark.srtm
def test_real_tile_western_tatras(srtm_tile_dir: Path) -> None:
    frame = LocalFrame(49.2, 19.85, 0.0)
    t = Terrain.from_srtm(srtm_tile_dir, frame, (49.15, 19.7, 49.3, 20.0), 90.0)
    assert 2400.0 <= float(t.elev_m.max()) <= 2500.0
    assert float(t.elev_m.min()) > 500.0


def test_bilinear_matches_float64_textbook_formula_across_chunks() -> None:
    t = Terrain.synthetic(ZYWIEC, ZYWIEC_BOX, 300.0, seed=9)
    rng = np.random.default_rng(5)
    x0, x1, y0, y1 = t.bounds_m
    n = 40_000                                      # several internal chunks
    x = rng.uniform(x0, x1, n)
    y = rng.uniform(y0, y1, n)
    dx, dy = t.spacing_m
    fx, fy = (x - x0) / dx, (y - y0) / dy
    i = np.minimum(fx.astype(int), t.x_m.size - 2)
    j = np.minimum(fy.astype(int), t.y_m.size - 2)
    tx, ty = fx - i, fy - j
    z = t.elev_m.astype(np.float64)
    ref = ((1 - tx) * (1 - ty) * z[j, i] + tx * (1 - ty) * z[j, i + 1]
           + (1 - tx) * ty * z[j + 1, i] + tx * ty * z[j + 1, i + 1])
    assert np.max(np.abs(t.elevation_m(x, y) - ref)) < 5e-4      # float32 coefficient rows
    pts = np.stack([x, y, ref + 1.0], axis=1)
    assert t.is_free(pts).all() and not t.is_free(pts, margin_m=2.0).any()
    assert np.allclose(t.clearance_m(pts), 1.0, atol=5e-4)


@pytest.mark.srtm
def test_real_tile_whole_box_up_to_the_tile_edges(srtm_tile_dir: Path) -> None:
    # Box edges = tile edges: nodes at their own (high) elevation may shift past the edge by
    # metres; they are clamped, not rejected.
    frame = LocalFrame(49.5, 19.5, 0.0)
    t = Terrain.from_srtm(srtm_tile_dir, frame, (49.0, 19.0, 50.0, 20.0), 1000.0)
    assert t.voids_filled == 27 and t.source == "srtm:N49E019.hgt"
    assert 2000.0 < float(t.elev_m.max()) < 2500.0 and float(t.elev_m.min()) > 150.0


def test_grid_edges_and_corners_are_inside() -> None:
    t = Terrain.synthetic(ZYWIEC, ZYWIEC_BOX, 90.0, seed=2)
    x0, x1, y0, y1 = t.bounds_m
    xs = np.array([x0, x1, x0, x1, 0.5 * (x0 + x1), x1])
    ys = np.array([y0, y0, y1, y1, y1, 0.5 * (y0 + y1)])
    z = t.elevation_m(xs, ys)
    assert np.isfinite(z).all()
    assert np.allclose(z[:4], [t.elev_m[0, 0], t.elev_m[0, -1], t.elev_m[-1, 0], t.elev_m[-1, -1]],
                       atol=1e-3)
    assert np.isfinite(t.elevation_m(t.x_m, np.full(t.x_m.size, y1))).all()
    assert np.isnan(t.elevation_m(np.array([x1 + 0.01, x0 - 0.01]), np.array([y0, y0]))).all()


def test_hgt_zip_reads_like_the_hgt(tmp_path: Path) -> None:
    import zipfile
    _write_tile(tmp_path / "N49E019.hgt", 1201, 400)
    with zipfile.ZipFile(tmp_path / "N49E020.hgt.zip", "w", zipfile.ZIP_DEFLATED) as zf:
        zf.write(tmp_path / "N49E019.hgt", "N49E020.hgt")
    z = read_hgt(tmp_path / "N49E020.hgt.zip")
    assert z.lon_sw_deg == 20 and np.array_equal(z.samples_m, read_hgt(tmp_path / "N49E019.hgt").samples_m)
    # from_srtm finds a zipped tile by its name.
    (tmp_path / "N49E019.hgt").unlink()
    t = Terrain.from_srtm(tmp_path, LocalFrame(49.5, 20.5, 0.0), (49.4, 20.4, 49.6, 20.6), 500.0)
    assert t.source == "srtm:N49E020.hgt" and np.allclose(t.elev_m, 400.0)
    # A zip with no tile, or a truncated member, names the file.
    with zipfile.ZipFile(tmp_path / "N48E020.hgt.zip", "w") as zf:
        zf.writestr("readme.txt", "x")
    with pytest.raises(MapError, match=r"N48E020.hgt.zip.*exactly one .hgt"):
        read_hgt(tmp_path / "N48E020.hgt.zip")
    with zipfile.ZipFile(tmp_path / "N47E020.hgt.zip", "w") as zf:
        zf.writestr("N47E020.hgt", b"\0" * 1000)
    with pytest.raises(MapError, match=r"N47E020.hgt.zip.*1000 bytes"):
        read_hgt(tmp_path / "N47E020.hgt.zip")


def test_implausible_elevations_are_refused(tmp_path: Path) -> None:
    # A tile whose samples are centimetres (or an undeclared nodata of -9999) is not terrain.
    _write_tile(tmp_path / "N49E019.hgt", 1201, -9999)
    with pytest.raises(MapError, match=r"N49E019.hgt.*-9999.0 m.*plausible range"):
        Terrain.from_srtm(tmp_path, LocalFrame(49.5, 19.5, 0.0), (49.4, 19.4, 49.6, 19.6), 500.0)
