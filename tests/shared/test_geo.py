"""Geodesy: round trips (Hypothesis), agreement with pymap3d as an independent reference, headings."""

from __future__ import annotations

import math

import numpy as np
import pymap3d
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shared.geo import (GeoError, LocalFrame, direction_from_heading, ecef_from_lla,
                        heading_between, heading_deg_to_rad, heading_from_direction,
                        heading_from_ompl_yaw, lla_from_ecef, ompl_yaw_from_heading, wrap_2pi,
                        wrap_pi)

ORIGIN = LocalFrame(49.685, 19.19, 350.0)

lat_st = st.floats(-85.0, 85.0)
lon_st = st.floats(-180.0, 180.0)
alt_st = st.floats(-500.0, 30000.0)
offset_st = st.floats(-100_000.0, 100_000.0)
alt_map_st = st.floats(-400.0, 25000.0)


@settings(max_examples=200, deadline=None)
@given(lat_st, lon_st, alt_st)
def test_ecef_round_trip(lat: float, lon: float, alt: float) -> None:
    lat2, lon2, alt2 = lla_from_ecef(ecef_from_lla(lat, lon, alt))
    back = ecef_from_lla(lat2, lon2, alt2)
    assert np.linalg.norm(back - ecef_from_lla(lat, lon, alt)) < 1e-6
    assert abs(alt2 - alt) < 1e-6


@settings(max_examples=150, deadline=None)
@given(lat_st, lon_st, offset_st, offset_st, alt_map_st)
def test_map_frame_round_trip_within_100_km(lat0: float, lon0: float, x: float, y: float,
                                            z: float) -> None:
    frame = LocalFrame(lat0, lon0, 200.0)
    pos = np.array([[x, y, z]])
    lat, lon, alt = frame.lla_from_map(pos)
    back = frame.map_from_lla(lat, lon, alt)
    assert np.max(np.abs(back - pos)) < 1e-3          # < 1 mm


@settings(max_examples=150, deadline=None)
@given(offset_st, offset_st, st.floats(-5000.0, 20000.0))
def test_enu_and_ned_round_trip(e: float, n: float, u: float) -> None:
    enu = np.array([[e, n, u]])
    assert np.max(np.abs(ORIGIN.enu_from_lla(*ORIGIN.lla_from_enu(enu)) - enu)) < 1e-3
    ned = np.array([[n, e, -u]])
    assert np.max(np.abs(ORIGIN.ned_from_lla(*ORIGIN.lla_from_ned(ned)) - ned)) < 1e-3


def test_agrees_with_pymap3d() -> None:
    rng = np.random.default_rng(3)
    lat = 49.0 + rng.random(500)
    lon = 19.0 + rng.random(500)
    alt = rng.uniform(0.0, 3000.0, 500)
    ours = ORIGIN.enu_from_lla(lat, lon, alt)
    ref = np.stack(pymap3d.geodetic2enu(lat, lon, alt, ORIGIN.lat0_deg, ORIGIN.lon0_deg,
                                        ORIGIN.alt0_m), axis=1)
    assert np.max(np.abs(ours - ref)) < 1e-6
    ref_ecef = np.stack(pymap3d.geodetic2ecef(lat, lon, alt), axis=1)
    assert np.max(np.abs(ecef_from_lla(lat, lon, alt) - ref_ecef)) < 1e-6
    lat2, lon2, alt2 = lla_from_ecef(ref_ecef)
    assert np.max(np.abs(lat2 - lat)) < 1e-10 and np.max(np.abs(alt2 - alt)) < 1e-6


def test_map_frame_keeps_altitude_and_enu_horizontal() -> None:
    # 20 km east at ground level: ENU "up" is about -31 m, the map z stays the altitude AMSL.
    lat, lon, alt = ORIGIN.lla_from_map(np.array([[20_000.0, 0.0, 350.0]]))
    assert alt[0] == 350.0
    enu = ORIGIN.enu_from_lla(lat, lon, alt)
    assert enu[0, 0] == pytest.approx(20_000.0, abs=1e-6)
    assert -35.0 < enu[0, 2] < -28.0
    assert np.allclose(ORIGIN.map_from_enu(enu), [[20_000.0, 0.0, 350.0]], atol=1e-6)
    assert np.allclose(ORIGIN.enu_from_map([[20_000.0, 0.0, 350.0]]), enu, atol=1e-6)
    assert np.allclose(ORIGIN.map_from_lla(49.685, 19.19, 350.0), [[0.0, 0.0, 350.0]], atol=1e-9)


def test_vectorised_shapes_and_nan_propagate() -> None:
    pos = np.array([[0.0, 0.0, 0.0], [np.nan, 1.0, 2.0], [1e4, 2e4, 1e3]])
    lat, lon, alt = ORIGIN.lla_from_map(pos)
    assert lat.shape == (3,) and np.isnan(lat[1]) and np.isfinite(lat[[0, 2]]).all()
    assert ORIGIN.map_from_lla([49.0, 49.1], 19.0, 0.0).shape == (2, 3)


@pytest.mark.parametrize("kwargs", [dict(lat0_deg=91.0, lon0_deg=0.0),
                                    dict(lat0_deg=float("nan"), lon0_deg=0.0),
                                    dict(lat0_deg=0.0, lon0_deg=181.0)])
def test_bad_origin_raises_naming_field(kwargs: dict[str, float]) -> None:
    with pytest.raises(GeoError, match="0_deg"):
        LocalFrame(**kwargs)
    assert issubclass(GeoError, ValueError)


def test_bad_point_shape_raises() -> None:
    with pytest.raises(GeoError, match="pos_m"):
        ORIGIN.lla_from_map(np.zeros((4, 2)))


def test_heading_convention_clockwise_from_north() -> None:
    assert np.allclose(direction_from_heading(0.0), [0.0, 1.0])            # north
    assert np.allclose(direction_from_heading(math.pi / 2), [1.0, 0.0])    # east
    assert heading_from_direction(1.0, 0.0) == pytest.approx(math.pi / 2)
    assert heading_from_direction(0.0, -1.0) == pytest.approx(math.pi)
    assert heading_from_direction(-1.0, 0.0) == pytest.approx(3 * math.pi / 2)
    assert heading_deg_to_rad(450.0) == pytest.approx(math.pi / 2)
    assert heading_between([0.0, 0.0, 0.0], [-5.0, 5.0, 9.0]) == pytest.approx(7 * math.pi / 4)
    # OMPL yaw is counter-clockwise from east: north-east is 45 deg either way, east is yaw 0.
    assert ompl_yaw_from_heading(math.pi / 2) == pytest.approx(0.0)
    assert ompl_yaw_from_heading(0.0) == pytest.approx(math.pi / 2)
    assert heading_from_ompl_yaw(ompl_yaw_from_heading(1.234)) == pytest.approx(1.234)


@given(st.floats(-1e4, 1e4))
def test_wrap_ranges(a: float) -> None:
    w = float(wrap_pi(a))
    assert -math.pi <= w < math.pi and math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    w2 = float(wrap_2pi(a))
    assert 0.0 <= w2 < 2 * math.pi and math.isclose(math.sin(w2), math.sin(a), abs_tol=1e-9)
