"""Small-distance geometry on WGS84 points for the mission core (pure, no I/O).

Uses a local equirectangular approximation about the first point (metres east/north). Over the
few kilometres these helpers are used for (look-ahead, cross-track, goal tolerance) its error is
below 0.1 %, far inside the 100 m safety margins; the planner itself works in `shared.geo` frames.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from shared.plan import GeoPoint, Pose, Waypoint

R_EARTH_M = 6_371_008.8


def _en(lat0: float, lon0: float, lat: float, lon: float) -> tuple[float, float]:
    k = math.cos(math.radians(lat0))
    return (math.radians(lon - lon0) * R_EARTH_M * k, math.radians(lat - lat0) * R_EARTH_M)


def distance_m(a: GeoPoint | Waypoint | Pose, b: GeoPoint | Waypoint | Pose) -> float:
    """3D distance in metres (horizontal by equirectangular approximation, vertical AMSL)."""
    e, n = _en(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg)
    return math.sqrt(e * e + n * n + (b.alt_amsl_m - a.alt_amsl_m) ** 2)


def horizontal_distance_m(a: GeoPoint | Waypoint | Pose, b: GeoPoint | Waypoint | Pose) -> float:
    e, n = _en(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg)
    return math.hypot(e, n)


def dead_reckon(pose: Pose, ahead_s: float, min_speed_mps: float = 15.0) -> Waypoint:
    """The pose ``ahead_s`` seconds ahead along the current heading and climb rate."""
    d = max(pose.groundspeed_mps, min_speed_mps) * ahead_s
    return _moved(pose, d, pose.alt_amsl_m + pose.climb_rate_mps * ahead_s, pose.heading_deg)


def _moved(p: GeoPoint | Pose, d_m: float, alt_amsl_m: float, heading_deg: float) -> Waypoint:
    """The waypoint ``d_m`` metres from ``p`` along ``heading_deg`` (equirectangular)."""
    h = math.radians(heading_deg)
    de, dn = d_m * math.sin(h), d_m * math.cos(h)
    lat = p.lat_deg + math.degrees(dn / R_EARTH_M)
    lon = p.lon_deg + math.degrees(de / (R_EARTH_M * math.cos(math.radians(p.lat_deg))))
    return Waypoint(max(-90.0, min(90.0, lat)), ((lon + 180.0) % 360.0) - 180.0, alt_amsl_m, heading_deg % 360.0)


def pose_along_path(pose: Pose, points: Sequence[GeoPoint], next_index: int, ahead_s: float,
                    min_speed_mps: float = 15.0) -> Waypoint:
    """The pose ``ahead_s`` seconds ahead for an aircraft flying the polyline ``points`` towards
    ``points[next_index]``: the distance ``v * ahead_s`` is walked from the pose to that point
    and on along the polyline (altitude linear along each segment, heading the segment's
    course). Past the last point it dead-reckons along the last segment. Unlike `dead_reckon`,
    this stays right in turns and at the lane ends of a measurement pattern, where the autopilot
    keeps flying its mission while a new plan is made (at a SIL speed-up the look-ahead covers
    kilometres: a straight extrapolation of a turning aircraft ended up 5 km off its path)."""
    if not 0 <= next_index < len(points):
        raise ValueError(f"next_index: {next_index} is outside the path of {len(points)} points")
    left = max(pose.groundspeed_mps, min_speed_mps) * ahead_s
    a: GeoPoint | Pose = pose
    heading = pose.heading_deg
    for b in points[next_index:]:
        de, dn = _en(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg)
        seg = math.hypot(de, dn)
        if seg > 1e-6:
            heading = math.degrees(math.atan2(de, dn)) % 360.0
            if seg >= left:
                f = left / seg
                return Waypoint(a.lat_deg + f * (b.lat_deg - a.lat_deg), a.lon_deg + f * (b.lon_deg - a.lon_deg),
                                a.alt_amsl_m + f * (b.alt_amsl_m - a.alt_amsl_m), heading)
        left -= seg
        a = b
    return _moved(a, left, a.alt_amsl_m, heading)


def cross_track_m(p: GeoPoint | Pose, a: GeoPoint, b: GeoPoint) -> float:
    """Horizontal distance from ``p`` to the segment ``a``-``b`` in metres."""
    pe, pn = _en(a.lat_deg, a.lon_deg, p.lat_deg, p.lon_deg)
    be, bn = _en(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg)
    ll = be * be + bn * bn
    t = 0.0 if ll == 0 else max(0.0, min(1.0, (pe * be + pn * bn) / ll))
    return math.hypot(pe - t * be, pn - t * bn)


def nearest_indices(points: Sequence[GeoPoint], targets: Sequence[GeoPoint | Waypoint], start: int = 0) -> list[int]:
    """For each target in order, the index of the nearest point at or after the previous match.

    Monotonic, so a path that passes near a waypoint twice maps it to the pass in sequence.
    """
    out: list[int] = []
    i0 = start
    for t in targets:
        best, best_d = i0, math.inf
        for i in range(i0, len(points)):
            d = distance_m(points[i], t)
            if d < best_d:
                best, best_d = i, d
        out.append(best)
        i0 = best
    return out
