"""ObstacleChecker over a real MapBundle obstacle map: free/blocked, envelope, radius."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "services"))
from onboard_fixtures import CRUISE_M, east_plan, flat_bundle, lla  # noqa: E402

from shared.flight import TWIN_STRATOS_ENVELOPE  # noqa: E402
from shared.plan import Plan  # noqa: E402
from onboard.core.checker import ObstacleChecker  # noqa: E402


@pytest.fixture(scope="module")
def free_checker():
    return ObstacleChecker.from_bundle(flat_bundle(), TWIN_STRATOS_ENVELOPE)


def test_free_plan_accepted(free_checker) -> None:
    assert free_checker.check_plan(east_plan(flat_bundle())) is None
    assert free_checker.min_safe_alt_m(lla(0, 0, CRUISE_M)) == pytest.approx(600.0)


def test_nfz_blocks_plan_and_path() -> None:
    b = flat_bundle(nfz_east_m=(1000.0, 2000.0))
    c = ObstacleChecker.from_bundle(b, TWIN_STRATOS_ENVELOPE)
    plan = east_plan(b)
    reason = c.check_plan(plan)
    assert reason is not None and ("plan.local_path[" in reason or "plan.global_waypoints[" in reason)
    i = c.first_collision(list(plan.local_path))
    # x = -6000 + 100 i; the grown zone starts at 900 m: the segment 69 -> 70 is the first blocked.
    assert i == 70
    assert not c.is_free(lla(1500, 0, CRUISE_M)) and c.is_free(lla(0, 0, CRUISE_M))


def test_low_and_outside_points(free_checker) -> None:
    assert not free_checker.is_free(lla(0, 0, 550))           # below ground + 100 m
    assert not free_checker.is_free(lla(50_000, 0, CRUISE_M))  # outside the map


def _plan_from(points, b) -> Plan:
    d = east_plan(b).to_dict()
    d.pop("plan_id")
    d["local_path"] = [p.to_dict() for p in points]
    return Plan.from_dict(d)


def test_envelope_angle_and_radius(free_checker) -> None:
    b = flat_bundle()
    steep = [lla(-6000 + 100 * i, 0, CRUISE_M + (60 * i if i < 5 else 300)) for i in range(10)]
    r = free_checker.check_plan(_plan_from(steep, b))
    assert r is not None and "flight-path angle" in r and "plan.local_path[1]" in r
    zigzag = [lla(-6000 + 100 * i, 100 * (i % 2), CRUISE_M) for i in range(10)]
    r = free_checker.check_plan(_plan_from(zigzag, b))
    assert r is not None and "turn radius" in r


# ------------------------------------------------------------------ issue 15 rows 10 and 11 (pure checks)
from shared.geo import LocalFrame  # noqa: E402
from shared.maps import MapBundle, Terrain  # noqa: E402
from shared.plan import MAX_MISSION_ITEMS, Waypoint  # noqa: E402
from onboard.core.checker import map_coverage_problem, mission_capacity_problem  # noqa: E402


def test_mission_capacity() -> None:
    """Row 11: 70,000 points never go to a MAVLink autopilot; a smaller reported capacity wins."""
    assert mission_capacity_problem(65_535) is None
    msg = mission_capacity_problem(70_000)
    assert msg == "plan.local_path: 70000 points, more than the 65535 mission items a MAVLink mission can hold"
    assert "2000 mission items this autopilot" in mission_capacity_problem(2500, capacity=2000)
    assert mission_capacity_problem(2000, capacity=2000) is None
    assert mission_capacity_problem(70_000, capacity=10**6).endswith("a MAVLink mission can hold")
    assert MAX_MISSION_ITEMS == 65_535


def test_plan_schema_refuses_more_than_a_mission_holds() -> None:
    d = east_plan(flat_bundle()).to_dict()
    d.pop("plan_id")
    d["local_path"] = d["local_path"][:1] * 70_000
    with pytest.raises(ValueError, match="local_path: at most 65535 items, got 70000"):
        Plan.from_dict(d)


def _sahara() -> MapBundle:
    f = LocalFrame(23.0, 5.0, 0.0)
    box = (22.9, 4.9, 23.1, 5.1)
    return MapBundle(frame=f, box=box, terrain=Terrain.synthetic(f, box, 1000.0, seed=2))


def test_map_of_another_place_refused_in_flight() -> None:
    """Row 10 (pure check): the Sahara mid-mission is refused; here, or on the ground, it is fine."""
    here = flat_bundle()
    aircraft = lla(-6000, 0, CRUISE_M)
    home = Waypoint(*lla(-8000, 0, CRUISE_M).to_dict().values(), 270.0)
    assert map_coverage_problem(here, aircraft, home, airborne=True) is None
    msg = map_coverage_problem(_sahara(), aircraft, home, airborne=True)
    assert msg is not None and "does not contain home" in msg and "refused in flight" in msg
    assert map_coverage_problem(_sahara(), aircraft, home, airborne=False) is None
    far_aircraft = lla(60_000, 0, CRUISE_M)
    assert "does not contain the aircraft" in map_coverage_problem(here, far_aircraft, home, airborne=True)
    assert map_coverage_problem(here, None, home, airborne=True) is None          # position unknown: home only
