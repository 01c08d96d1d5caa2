"""The mission core's small-distance geometry: where the aircraft will be after the look-ahead."""

from __future__ import annotations

import math

import pytest

from shared.plan import GeoPoint, Pose
from onboard.core.mission.geometry import dead_reckon, horizontal_distance_m, pose_by_follower

LAT, LON = 49.2, 19.8
DLAT = math.degrees(100.0 / 6_371_008.8)                          # 100 m north
DLON = math.degrees(100.0 / (6_371_008.8 * math.cos(math.radians(LAT))))   # 100 m east


def test_follows_the_mission_around_a_corner() -> None:
    # 1 km east, then 2 km north climbing 200 m; aircraft at the start flying east at 22 m/s
    path = [GeoPoint(LAT, LON + 10 * DLON, 2000.0), GeoPoint(LAT + 20 * DLAT, LON + 10 * DLON, 2200.0)]
    pose = Pose(LAT, LON, 2000.0, 90.0, 22.0, 0.0)
    w = pose_by_follower(pose, path, 0, 75.0)          # 1650 m: round the corner, up the north leg
    # leg by leg, the autopilot turns once past the corner: it overshoots by about R_min (469 m)
    # and is heading back onto the north leg after the quarter turn
    assert abs((w.heading_deg + 180.0) % 360.0 - 180.0) < 10.0
    assert 300.0 < horizontal_distance_m(w, GeoPoint(w.lat_deg, LON + 10 * DLON, 0.0)) < 469.0
    assert 3 * DLAT < w.lat_deg - LAT < 7 * DLAT
    assert 2000.0 < w.alt_amsl_m <= 2200.0
    straight = dead_reckon(pose, 75.0)                  # what a straight extrapolation says
    assert horizontal_distance_m(straight, w) > 400.0


def test_an_aircraft_off_its_leg_is_predicted_mid_turn_not_on_the_leg() -> None:
    # 1 km south of a westbound leg, flying north: after 20 s it is still turning west
    path = [GeoPoint(LAT + 10 * DLAT, LON - 20 * DLON, 2000.0), GeoPoint(LAT + 10 * DLAT, LON - 30 * DLON, 2000.0)]
    pose = Pose(LAT, LON, 2000.0, 0.0, 22.0, 0.0)
    w = pose_by_follower(pose, path, 0, 20.0)
    assert 270.0 < w.heading_deg < 359.0                # turning left towards the first item
    assert horizontal_distance_m(w, pose) == pytest.approx(440.0, rel=0.05)
    assert w.lat_deg < LAT + 10 * DLAT - 4 * DLAT        # far from the leg yet


def test_past_the_end_it_continues_along_the_last_leg_and_bad_index_is_an_error() -> None:
    path = [GeoPoint(LAT, LON + 10 * DLON, 2000.0)]
    pose = Pose(LAT, LON, 2000.0, 90.0, 22.0, 0.0)
    w = pose_by_follower(pose, path, 0, 100.0)           # 2200 m: 1200 m beyond the last point
    assert horizontal_distance_m(w, GeoPoint(LAT, LON + 22 * DLON, 0.0)) < 5.0
    assert w.heading_deg == pytest.approx(90.0, abs=0.5) and w.alt_amsl_m == pytest.approx(2000.0)
    with pytest.raises(ValueError, match="next_index: 1 is outside the path of 1 points"):
        pose_by_follower(pose, path, 1, 10.0)


def test_first_index_ahead_skips_the_points_an_aircraft_has_passed() -> None:
    from onboard.core.mission.geometry import first_index_ahead
    east = [GeoPoint(LAT, LON + k * DLON, 2000.0) for k in range(-5, 21)]   # -500 m .. 2 km
    pose = Pose(LAT, LON, 2000.0, 90.0, 22.0, 0.0)
    assert first_index_ahead(pose, east) == 5                # the point beside the aircraft
    assert first_index_ahead(pose, east[5:]) == 0            # starts here: nothing passed
    assert first_index_ahead(pose, east[8:]) == 0            # starts ahead
    beside = Pose(LAT + 2 * DLAT, LON + 0.5 * DLON, 2000.0, 80.0, 22.0, 0.0)   # 200 m north
    assert first_index_ahead(beside, east) == 6
    far = Pose(LAT + 5 * DLAT, LON + 0.5 * DLON, 2000.0, 90.0, 22.0, 0.0)      # 500 m off
    assert first_index_ahead(far, east) == 0
    against = Pose(LAT, LON, 2000.0, 270.0, 22.0, 0.0)       # flying the other way
    assert first_index_ahead(against, east) == 0
    assert first_index_ahead(pose, east[:1]) == 0


def test_first_index_ahead_flies_a_path_that_loops_back_from_its_start() -> None:
    """A return home that turns onto its approach heading can pass beside the aircraft near its
    end; the aircraft has passed none of it and must fly it from the start (an e2e run flew
    straight to the last point instead, off the checked path)."""
    from onboard.core.mission.geometry import first_index_ahead
    pose = Pose(LAT, LON, 2000.0, 90.0, 22.0, 0.0)
    out = [GeoPoint(LAT, LON + k * DLON, 2000.0) for k in range(3, 15)]            # 300 m .. 1.4 km east
    back = [GeoPoint(LAT + 12 * DLAT, LON + (14 - k) * DLON, 2000.0) for k in range(18)]   # 1.2 km north, west
    home = [GeoPoint(LAT + 12 * DLAT - 10 * k * DLAT / 10, LON - 4 * DLON + k * 0.5 * DLON, 2000.0)
            for k in range(1, 11)]                                                      # down and east, past the pose
    loop = out + back + home
    assert first_index_ahead(pose, loop) == 0
    passed = [GeoPoint(LAT, LON + k * DLON, 2000.0) for k in range(-3, 3)] + loop   # 3 points behind
    assert first_index_ahead(pose, passed) == 3
