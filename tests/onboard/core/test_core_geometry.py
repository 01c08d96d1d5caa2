"""The mission core's small-distance geometry: where the aircraft will be after the look-ahead."""

from __future__ import annotations

import math

import pytest

from shared.plan import GeoPoint, Pose
from onboard.core.geometry import dead_reckon, horizontal_distance_m, pose_along_path

LAT, LON = 49.2, 19.8
DLAT = math.degrees(100.0 / 6_371_008.8)                          # 100 m north
DLON = math.degrees(100.0 / (6_371_008.8 * math.cos(math.radians(LAT))))   # 100 m east


def test_walks_around_a_corner_with_the_segment_heading_and_altitude() -> None:
    # 1 km east, then 1 km north climbing 100 m; aircraft at the start flying east at 20 m/s
    path = [GeoPoint(LAT, LON + 10 * DLON, 2000.0), GeoPoint(LAT + 10 * DLAT, LON + 10 * DLON, 2100.0)]
    pose = Pose(LAT, LON, 2000.0, 90.0, 20.0, 0.0)
    w = pose_along_path(pose, path, 0, 75.0)           # 1500 m: 500 m up the northbound leg
    assert horizontal_distance_m(w, GeoPoint(LAT + 5 * DLAT, LON + 10 * DLON, 0.0)) < 2.0
    assert w.alt_amsl_m == pytest.approx(2050.0, abs=0.5)
    assert w.heading_deg == pytest.approx(0.0, abs=0.5)
    straight = dead_reckon(pose, 75.0)                  # what a straight extrapolation says
    assert horizontal_distance_m(straight, w) > 700.0


def test_past_the_end_it_continues_along_the_last_segment() -> None:
    path = [GeoPoint(LAT, LON + 10 * DLON, 2000.0)]
    pose = Pose(LAT, LON, 2000.0, 90.0, 20.0, 0.0)
    w = pose_along_path(pose, path, 0, 100.0)           # 2000 m: 1000 m beyond the last point
    assert horizontal_distance_m(w, GeoPoint(LAT, LON + 20 * DLON, 0.0)) < 3.0
    assert w.heading_deg == pytest.approx(90.0, abs=0.5) and w.alt_amsl_m == pytest.approx(2000.0)


def test_slow_aircraft_uses_the_minimum_speed_and_bad_index_is_an_error() -> None:
    path = [GeoPoint(LAT, LON + 10 * DLON, 2000.0)]
    w = pose_along_path(Pose(LAT, LON, 2000.0, 90.0, 0.0, 0.0), path, 0, 10.0)   # 15 m/s floor
    assert horizontal_distance_m(w, GeoPoint(LAT, LON + 1.5 * DLON, 0.0)) < 1.0
    with pytest.raises(ValueError, match="next_index: 1 is outside the path of 1 points"):
        pose_along_path(Pose(LAT, LON, 2000.0, 90.0, 20.0, 0.0), path, 1, 10.0)
