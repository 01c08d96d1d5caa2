"""GRIB2 wind import: the real GFS file against an independent eccodes reading (hand-computed
vertical and bilinear interpolation), several steps, and every failure named."""

from __future__ import annotations

import json
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pytest

from gcs.importers.grib import EARTH_RADIUS_GPM_M, wind_from_gribs
from shared.geo import LocalFrame
from shared.maps import MapError
from shared.paths import shared_data_dir
from shared.utc import parse_utc

ec = pytest.importorskip("eccodes")

ZYWIEC = LocalFrame(49.685, 19.19, 0.0)
ZBOX = (49.65, 19.13, 49.82, 19.28)
ZBOUNDS = (-4000.0, 6800.0, -3800.0, 15000.0)
LAUNCH = parse_utc("2011-01-15T12:00Z")


@pytest.fixture(scope="module")
def gfs() -> Path:
    p = shared_data_dir() / "wind" / "gfs.t12z.pgrbf120.2p5deg.grib2"
    if not p.is_file():
        pytest.skip(f"real GFS file not found at {p} (set STRATOS_DATA_DIR)")
    return p


def _column(path: Path, lat: float, lon: float) -> dict[str, dict[float, float]]:
    """u, v, gh by pressure level at one grid node, read with eccodes directly."""
    out: dict[str, dict[float, float]] = {"u": {}, "v": {}, "gh": {}}
    ec.codes_grib_multi_support_on()
    with path.open("rb") as f:
        while (h := ec.codes_grib_new_from_file(f)) is not None:
            try:
                name = ec.codes_get(h, "shortName")
                if ec.codes_get(h, "typeOfLevel") == "isobaricInhPa" and name in out:
                    near = ec.codes_grib_find_nearest(h, lat, lon)[0]
                    assert abs(near["lat"] - lat) < 1e-6 and abs(near["lon"] % 360 - lon % 360) < 1e-6
                    out[name][float(ec.codes_get(h, "level"))] = float(near["value"])
            finally:
                ec.codes_release(h)
    return out


def _hand_wind(path: Path, lat: float, lon: float, z_m: float) -> np.ndarray:
    """Wind at (lat, lon, z AMSL): per surrounding 2.5 deg node, u and v linear in geometric
    height z = R H / (R - H) between the bracketing pressure levels, then bilinear in lat/lon."""
    la0, lo0 = 2.5 * np.floor(lat / 2.5), 2.5 * np.floor(lon / 2.5)
    corner = {}
    for la in (la0, la0 + 2.5):
        for lo in (lo0, lo0 + 2.5):
            col = _column(path, la, lo)
            levels = sorted(col["gh"], reverse=True)
            h = np.array([col["gh"][p] for p in levels])
            z = EARTH_RADIUS_GPM_M * h / (EARTH_RADIUS_GPM_M - h)
            k = int(np.searchsorted(z, z_m)) - 1
            f = (z_m - z[k]) / (z[k + 1] - z[k])
            corner[(la, lo)] = np.array([col[c][levels[k]] * (1 - f) + col[c][levels[k + 1]] * f
                                         for c in ("u", "v")])
    ty, tx = (lat - la0) / 2.5, (lon - lo0) / 2.5
    return ((1 - ty) * ((1 - tx) * corner[(la0, lo0)] + tx * corner[(la0, lo0 + 2.5)])
            + ty * ((1 - tx) * corner[(la0 + 2.5, lo0)] + tx * corner[(la0 + 2.5, lo0 + 2.5)]))


def test_real_gfs_matches_an_independent_reading(gfs: Path) -> None:
    wm, prov = wind_from_gribs([gfs], ZYWIEC, ZBOX, ZBOUNDS, LAUNCH, ground_min_m=290.0)
    assert prov["valid_utc"] == ["2011-01-15T12:00:00Z"] and len(prov["levels_hpa"]) == 26
    assert prov["files"][0]["sha256"].startswith("ad2cb95d")
    assert wm.t_s.tolist() == [0.0] and wm.z_m[0] <= 100.0 and wm.z_m[-1] == 20000.0
    # At the origin (a node of the map grid) and 1500 m AMSL (a level of the z axis): exact.
    for z in (1500.0, 2400.0, 5000.0):
        got = wm.wind_enu_mps_at(np.array([[0.0, 0.0, z]]), 0.0)[0]
        want = _hand_wind(gfs, 49.685, 19.19, z)
        assert np.allclose(got[:2], want, atol=1e-6), (z, got, want)
        assert got[2] == 0.0
    # Between nodes the map's own 4D interpolation adds a small error only.
    for lat, lon, z in ((49.75, 19.25, 1234.0), (49.66, 19.14, 777.0)):
        pos = ZYWIEC.map_from_lla(lat, lon, z)
        got = wm.wind_enu_mps_at(pos, 0.0)[0]
        assert np.allclose(got[:2], _hand_wind(gfs, lat, lon, z), atol=0.05)
    # The published figure at 50 N 20 E: u 6.3 m/s at 1000 hPa (gh 171 m).
    col = _column(gfs, 50.0, 20.0)
    assert col["u"][1000.0] == pytest.approx(6.3, abs=0.05)
    assert col["gh"][1000.0] == pytest.approx(171.0, abs=1.0)


def test_launch_time_sets_mission_time_and_must_be_covered(gfs: Path) -> None:
    wm, prov = wind_from_gribs([gfs], ZYWIEC, ZBOX, ZBOUNDS, parse_utc("2011-01-15T11:00Z"))
    assert wm.t_s.tolist() == [3600.0]                 # valid 12 UTC = one hour after launch
    assert prov["coverage_utc"] == ["2011-01-15T10:30:00Z", "2011-01-15T13:30:00Z"]
    with pytest.raises(MapError, match=r"--launch-utc 2011-01-16T12:00:00Z is outside.*"
                                       r"2011-01-15T12:00:00Z"):
        wind_from_gribs([gfs], ZYWIEC, ZBOX, ZBOUNDS, parse_utc("2011-01-16T12:00Z"))


# --- hand-made GRIB2 files from the eccodes pressure-level sample -----------------------------
def _write_grib(path: Path, *, lat: tuple[float, float] = (47.0, 46.0),
                lon: tuple[float, float] = (9.0, 11.0), step: float = 1.0,
                levels: tuple[int, ...] = (1000, 850, 700), valid: datetime = LAUNCH,
                names: tuple[str, ...] = ("u", "v", "gh"), scale: float = 1.0) -> Path:
    """A regular lat/lon GRIB2 file: u = scale * (10 + lon - 9), v = scale * (lat - 46), gh
    a standard-atmosphere-like 110 / 1460 / 3010 gpm per level."""
    gh_of = {1000: 110.0, 850: 1460.0, 700: 3010.0, 500: 5570.0}
    nj = int(round((lat[0] - lat[1]) / step)) + 1
    ni = int(round((lon[1] - lon[0]) / step)) + 1
    la = np.linspace(lat[0], lat[1], nj)
    lo = np.linspace(lon[0], lon[1], ni)
    glo, gla = np.meshgrid(lo, la)
    with path.open("wb") as f:
        for name in names:
            for lev in levels:
                h = ec.codes_grib_new_from_samples("regular_ll_pl_grib2")
                ec.codes_set(h, "shortName", name)
                ec.codes_set_key_vals(h, {
                    "Ni": ni, "Nj": nj, "latitudeOfFirstGridPointInDegrees": lat[0],
                    "latitudeOfLastGridPointInDegrees": lat[1],
                    "longitudeOfFirstGridPointInDegrees": lon[0],
                    "longitudeOfLastGridPointInDegrees": lon[1],
                    "iDirectionIncrementInDegrees": step, "jDirectionIncrementInDegrees": step,
                    "level": lev, "dataDate": int(valid.strftime("%Y%m%d")),
                    "dataTime": int(valid.strftime("%H%M")), "step": 0})
                if name == "u":
                    vals = scale * (10.0 + glo - 9.0)
                elif name == "v":
                    vals = scale * (gla - 46.0)
                else:
                    vals = np.full(gla.shape, gh_of[lev])
                ec.codes_set_values(h, vals.ravel())
                ec.codes_write(h, f)
                ec.codes_release(h)
    return path


DAVOS = LocalFrame(46.8175, 9.8275, 1560.0)
DBOX = (46.80, 9.80, 46.835, 9.855)
DBOUNDS = (-2000.0, 2000.0, -1900.0, 1900.0)


def test_two_steps_in_two_files_interpolate_in_time(tmp_path: Path) -> None:
    a = _write_grib(tmp_path / "a.grib2", valid=parse_utc("2011-01-15T12:00Z"))
    b = _write_grib(tmp_path / "b.grib2", valid=parse_utc("2011-01-15T15:00Z"), scale=2.0)
    wm, prov = wind_from_gribs([a, b], DAVOS, DBOX, DBOUNDS, parse_utc("2011-01-15T12:00Z"))
    assert wm.t_s.tolist() == [0.0, 10800.0] and len(prov["valid_utc"]) == 2
    p = DAVOS.map_from_lla(46.8175, 9.8275, 2000.0)
    u0 = 10.0 + 9.8275 - 9.0
    v0 = 46.8175 - 46.0
    for t, k in ((0.0, 1.0), (5400.0, 1.5), (10800.0, 2.0)):
        w = wm.wind_enu_mps_at(p, t)[0]
        assert w[0] == pytest.approx(k * u0, abs=2e-3) and w[1] == pytest.approx(k * v0, abs=2e-3)


@pytest.mark.parametrize("case, pattern", [
    ("outside", r"a.grib2: message 1 \(u at 1000 hPa\).*latitudes 46..47 do not cover.*no overlap"),
    ("east", r"a.grib2: message 1 .*longitudes 12..14 do not cover"),
    ("no_gh", r"a.grib2: no 'gh' on isobaric levels valid 2011-01-15T12:00:00Z"),
    ("one_level", r"a.grib2: u, v and gh share 1 pressure level"),
    ("text", r"a.grib2: no GRIB message found"),
    ("garbled", r"a.grib2: message 1 is not readable GRIB"),
    ("duplicate", r"b.grib2: message 1: u at 1000 hPa valid 2011-01-15T12:00:00Z is also in .*a.grib2"),
    ("launch", r"--launch-utc 2011-01-15T18:00:00Z is outside"),
])
def test_bad_grib_inputs_are_named(tmp_path: Path, case: str, pattern: str) -> None:
    a, b = tmp_path / "a.grib2", tmp_path / "b.grib2"
    files = [a]
    launch = LAUNCH
    box = DBOX
    if case == "outside":
        _write_grib(a)
        box = (49.65, 19.13, 49.82, 19.28)              # the Zywiec box, 3 deg north-east
    elif case == "east":
        _write_grib(a, lon=(12.0, 14.0))
    elif case == "no_gh":
        _write_grib(a, names=("u", "v"))
    elif case == "one_level":
        _write_grib(a, levels=(850,))
    elif case == "text":
        a.write_text("a text file, not a forecast\n")
    elif case == "garbled":
        a.write_bytes(b"GRIB" + b"\xff" * 60)
    elif case == "duplicate":
        _write_grib(a)
        _write_grib(b)
        files = [a, b]
    elif case == "launch":
        _write_grib(a)
        launch = parse_utc("2011-01-15T18:00Z")
    with pytest.raises(MapError, match=pattern):
        wind_from_gribs(files, DAVOS, box, DBOUNDS, launch)


def test_wind_naive_launch_is_refused(tmp_path: Path) -> None:
    a = _write_grib(tmp_path / "a.grib2")
    with pytest.raises(MapError, match="--launch-utc"):
        wind_from_gribs([a], DAVOS, DBOX, DBOUNDS, datetime(2011, 1, 15, 12))
    assert timezone.utc  # (the aware form is what parse_utc returns)


def test_map_build_and_info_report_the_forecast_wind(gfs: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """The bundle's wind at 49.685 N 19.19 E against the independent eccodes reading, through
    `map build --wind-grib ... --launch-utc` and `map info --at ... --json`."""
    from gcs.cli import main
    out = tmp_path / "z.stmap"
    assert main(["map", "build", "--box", "49.65,19.13,49.82,19.28", "--origin", "49.685,19.19,348",
                 "--synthetic", "4", "--spacing", "300", "--wind-grib", str(gfs),
                 "--launch-utc", "2011-01-15T12:00Z", "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["map", "info", str(out), "--at", "49.685,19.19,1500", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert np.allclose(doc["wind_enu_mps"][:2], _hand_wind(gfs, 49.685, 19.19, 1500.0), atol=1e-6)
    assert doc["wind_enu_mps"][2] == 0.0 and doc["elevation_m"] is not None
    assert doc["wind_source"].startswith("grib:gfs.t12z.pgrbf120.2p5deg.grib2")
    assert doc["terrain_source"].startswith("SYNTHETIC") and doc["wind_t0_utc"] == "2011-01-15T12:00:00Z"
    assert doc["point"]["utc"] == "2011-01-15T12:00:00Z"
    # Without --launch-utc a forecast is refused (its mission time would be undefined).
    assert main(["map", "build", "--box", "49.65,19.13,49.82,19.28", "--origin", "49.685,19.19,348",
                 "--synthetic", "4", "--wind-grib", str(gfs), "-o", str(tmp_path / "x.stmap")]) == 2
    assert "--wind-grib needs --launch-utc" in capsys.readouterr().err
    assert not (tmp_path / "x.stmap").exists()
