"""Fixtures for the mission core: a straight eastbound plan and a checker with blockable boxes."""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from shared.plan import GeoPoint, Plan, Pose, Waypoint
from onboard.core import CoreConfig, MissionCore, Telemetry, VehicleState, MapUpdated

LAT = 49.2
LON0 = 19.8
DLON = 0.00137   # about 100 m at 49.2 N


@dataclass
class BoxChecker:
    """Not free inside any (lon_min, lon_max) box; a plan is rejected if any point is blocked."""

    boxes: list[tuple[float, float]] = field(default_factory=list)
    min_alt_m: float = 1000.0

    def is_free(self, p) -> bool:
        return not any(a <= p.lon_deg <= b for a, b in self.boxes)

    def first_collision(self, points):
        for i, p in enumerate(points):
            if not self.is_free(p):
                return i
        return None

    def check_plan(self, plan):
        i = self.first_collision(plan.local_path)
        return None if i is None else f"plan.local_path[{i}]: not free on the obstacle map"

    def min_safe_alt_m(self, point) -> float:
        return self.min_alt_m


def make_plan(n: int = 50, version: int = 1, alt: float = 2000.0) -> Plan:
    pts = [GeoPoint(LAT, LON0 + i * DLON, alt) for i in range(n)]
    gws = [Waypoint(LAT, LON0 + i * DLON, alt, 90.0) for i in range(0, n, 10)] + [Waypoint(LAT, LON0 + (n - 1) * DLON, alt, 90.0)]
    return Plan.from_dict({"version": version, "scenario_id": "test", "map_bundle_id": "m1", "map_checksum": "aa" * 32,
                           "global_waypoints": [w.to_dict() for w in gws], "local_path": [p.to_dict() for p in pts]})


HOME = Waypoint(LAT, LON0 - 0.01, 1500.0, 270.0)


class Clock:
    def __init__(self) -> None:
        self.t = 10**12

    def __call__(self, dt_s: float = 0.0) -> int:
        self.t += int(dt_s * 1e9)
        return self.t


@pytest.fixture
def clock() -> Clock:
    return Clock()


@pytest.fixture
def cfg() -> CoreConfig:
    # the standby return's own requests are tested in test_standby.py (standby_rth=True there)
    return CoreConfig(home=HOME, lookahead_s=5.0, planner_budget_s=8.0, max_plan_attempts=3, retry_s=5.0,
                      hold_min_alt_amsl_m=1200.0, standby_rth=False)


def vehicle(seq: int = 0, total: int = 50, connected: bool = True, finished: bool = False,
            lon: float | None = None, mode: str = "MISSION") -> VehicleState:
    lon = LON0 + max(seq - 0.5, 0) * DLON if lon is None else lon
    return VehicleState(connected=connected, pose=Pose(LAT, lon, 2000.0, 90.0, 22.0, 0.0), flight_mode=mode,
                        armed=True, in_air=True, mission_current_seq=seq, mission_total=total,
                        mission_finished=finished)


@pytest.fixture
def core(cfg, clock):
    c = MissionCore(cfg, clock())
    c.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker()))
    c.step(clock(), Telemetry(vehicle(seq=-1, total=0)))
    return c
