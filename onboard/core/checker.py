"""`ObstacleChecker`: the `PathChecker` of the mission core over a map bundle's obstacle map.

Pure numpy (no I/O). Points arrive as WGS84 (`shared.plan` points) and are converted once per call
to the bundle's map frame (`shared.geo.LocalFrame`: ENU east/north, z AMSL).

Plan acceptance (``check_plan``), with the reason naming the field and index:

- every global waypoint is free and every local-path segment is free (terrain + NFZ with the
  bundle's margins, sampled every ``step_m``; outside the map box is not free);
- the flight-path angle of every local segment is inside the envelope, with ``angle_slack`` (x1.25
  by default: a Dubins airplane path sampled every 100 m reproduces its angles exactly, the slack
  only absorbs rounding of AMSL altitudes in the plan file);
- the horizontal turn radius through every three consecutive points at least ``radius_slack``
  (0.9) x R_min (points closer than 5 m are skipped).

Resource checks (issue 15), pure functions for the services and the mission core:

- `mission_capacity_problem`: a mission never has more items than the autopilot holds (65,535
  for MAVLink, or the smaller capacity the vehicle reports);
- `map_coverage_problem`: mid-flight, a new map bundle must contain the aircraft's position and
  home (inside its terrain grid and its box), or the return home would start outside the map.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from shared.flight import Envelope
from shared.plan import MAX_MISSION_ITEMS, GeoPoint, Plan, Pose, Waypoint


def _lla(points: Sequence[GeoPoint | Waypoint | Pose]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lat = np.fromiter((p.lat_deg for p in points), float, len(points))
    lon = np.fromiter((p.lon_deg for p in points), float, len(points))
    alt = np.fromiter((p.alt_amsl_m for p in points), float, len(points))
    return lat, lon, alt


class ObstacleChecker:
    def __init__(self, obstacle_map: Any, frame: Any, envelope: Envelope, step_m: float = 10.0,
                 angle_slack: float = 1.25, radius_slack: float = 0.9) -> None:
        self.obstacles = obstacle_map
        self.frame = frame
        self.envelope = envelope
        self.step_m = step_m
        self.angle_slack = angle_slack
        self.radius_slack = radius_slack

    @classmethod
    def from_bundle(cls, bundle: Any, envelope: Envelope) -> ObstacleChecker:
        return cls(bundle.obstacle_map(), bundle.frame, envelope)

    def to_map(self, points: Sequence[GeoPoint | Waypoint | Pose]) -> np.ndarray:
        return np.asarray(self.frame.map_from_lla(*_lla(points)), dtype=np.float64)

    def first_collision(self, points: Sequence[GeoPoint]) -> int | None:
        if not points:
            return None
        hit = self.obstacles.first_collision(self.to_map(points), step_m=self.step_m)
        if hit is None:
            return None
        if hit.segment_index == 0 and hit.fraction == 0.0:
            return 0
        return int(hit.segment_index) + 1

    def is_free(self, point: GeoPoint | Waypoint) -> bool:
        return bool(self.obstacles.is_free(self.to_map([point]))[0])

    def min_safe_alt_m(self, point: GeoPoint | Pose) -> float:
        p = self.to_map([point])
        z = float(np.asarray(self.obstacles.terrain.elevation_m(p[:, 0], p[:, 1]))[0])
        return z + float(self.obstacles.margin_v_m) if math.isfinite(z) else -math.inf

    def check_plan(self, plan: Plan) -> str | None:
        gw = self.to_map(plan.global_waypoints)
        free = self.obstacles.is_free(gw)
        if not free.all():
            k = int(np.flatnonzero(~free)[0])
            w = plan.global_waypoints[k]
            return (f"plan.global_waypoints[{k}]: {w.lat_deg:.6f},{w.lon_deg:.6f},{w.alt_amsl_m:.0f} is not free "
                    "(terrain/no-fly zone margin or outside the map)")
        lp = self.to_map(plan.local_path)
        hit = self.obstacles.first_collision(lp, step_m=self.step_m)
        if hit is not None:
            i = hit.segment_index + (1 if hit.fraction > 0 else 0)
            x, y, z = hit.point_m
            return (f"plan.local_path[{i}]: not free near map ({x:.0f}, {y:.0f}, {z:.0f}) m "
                    "(terrain/no-fly zone margin or outside the map)")
        d = np.diff(lp, axis=0)
        h = np.hypot(d[:, 0], d[:, 1])
        with np.errstate(invalid="ignore", divide="ignore"):
            gamma = np.arctan2(d[:, 2], h)
        lo, hi = self.envelope.gamma_min_rad * self.angle_slack, self.envelope.gamma_max_rad * self.angle_slack
        bad = np.flatnonzero((gamma < lo) | (gamma > hi))
        if len(bad):
            i = int(bad[0])
            return (f"plan.local_path[{i + 1}]: flight-path angle {math.degrees(gamma[i]):.2f} deg outside the "
                    f"envelope [{math.degrees(self.envelope.gamma_min_rad):.2f}, "
                    f"{math.degrees(self.envelope.gamma_max_rad):.2f}] deg")
        if len(lp) >= 3:
            a, b, c = lp[:-2, :2], lp[1:-1, :2], lp[2:, :2]
            ab, bc, ca = (np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1), np.linalg.norm(a - c, axis=1))
            cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
            with np.errstate(invalid="ignore", divide="ignore"):
                r = ab * bc * ca / (2.0 * cross)
            ok = (ab < 5.0) | (bc < 5.0) | ~np.isfinite(r) | (r >= self.radius_slack * self.envelope.r_min_m)
            bad = np.flatnonzero(~ok)
            if len(bad):
                i = int(bad[0])
                return (f"plan.local_path[{i + 1}]: turn radius {r[i]:.0f} m below the minimum "
                        f"{self.envelope.r_min_m:.0f} m")
        return None


def mission_capacity_problem(n_items: int, capacity: int | None = None, field: str = "plan.local_path") -> str | None:
    """None when ``n_items`` fit the autopilot (``capacity`` it reports, at most `MAX_MISSION_ITEMS`)."""
    cap = MAX_MISSION_ITEMS if capacity is None else max(0, min(int(capacity), MAX_MISSION_ITEMS))
    if n_items > cap:
        who = "a MAVLink mission" if capacity is None or capacity >= MAX_MISSION_ITEMS else "this autopilot"
        return f"{field}: {n_items} points, more than the {cap} mission items {who} can hold"
    return None


def map_coverage_problem(bundle: Any, aircraft: GeoPoint | Pose | None, home: Waypoint | GeoPoint,
                         airborne: bool) -> str | None:
    """None unless ``airborne`` and the aircraft or home lies outside ``bundle``'s terrain grid or box.

    On the ground any map may be loaded (a new area); in flight a map that does not cover where
    the aircraft is and where it must return to would make every plan start or end off the map.
    An unknown aircraft position (autopilot not reporting) checks home only.
    """
    if not airborne:
        return None
    s, w, n, e = bundle.box
    x0, x1, y0, y1 = bundle.terrain.bounds_m
    points = [("home", home)] + ([("the aircraft", aircraft)] if aircraft is not None else [])
    for what, p in points:
        xy = bundle.frame.map_from_lla(np.array([p.lat_deg]), np.array([p.lon_deg]), np.array([p.alt_amsl_m]))[0]
        inside = s <= p.lat_deg <= n and w <= p.lon_deg <= e and x0 <= xy[0] <= x1 and y0 <= xy[1] <= y1
        if not inside:
            return (f"map_begin.bundle_id: map {bundle.bundle_id} (box S {s:.4f} W {w:.4f} N {n:.4f} E {e:.4f}) "
                    f"does not contain {what} at {p.lat_deg:.5f},{p.lon_deg:.5f}; refused in flight")
    return None
