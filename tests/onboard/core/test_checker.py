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
