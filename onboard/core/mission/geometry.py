"""Small-distance geometry on WGS84 points for the mission core (pure, no I/O).

Uses a local equirectangular approximation about the first point (metres east/north). Over the
few kilometres these helpers are used for (look-ahead, cross-track, goal tolerance, the first item
ahead) its error is below 0.1 %, far inside the 100 m safety margins; the planner itself works in
`shared.geo` frames. Headings are degrees clockwise from true north.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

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


def bearing_deg(a: GeoPoint | Waypoint | Pose, b: GeoPoint | Waypoint | Pose) -> float:
    """Heading from ``a`` to ``b``, degrees clockwise from true north in [0, 360)."""
    e, n = _en(a.lat_deg, a.lon_deg, b.lat_deg, b.lon_deg)
    return math.degrees(math.atan2(e, n)) % 360.0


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


def pose_by_follower(pose: Pose, points: Sequence[GeoPoint], next_index: int, ahead_s: float,
                     leg_from: GeoPoint | None = None) -> Waypoint:
    """The pose ``ahead_s`` seconds ahead for an aircraft whose autopilot flies the mission
    ``points`` towards ``points[next_index]``, predicted by flying it with the kinematic model
    eq. (5.9) and an autopilot's leg-by-leg L1 navigation (`shared.flight.sim.fly_mission_legs`):
    the turn the aircraft needs to get onto the leg, the direct-to-waypoint when it is off the
    track, the corners. The leg starts at ``leg_from`` (default: the previous point, or the pose
    for item 0). Calm air at the model's cruise airspeed; past the last point it flies on along the
    last leg. ``next_index`` outside ``points`` raises `ValueError`. Why a flown prediction and
    not a walk along the polyline: docs/architecture.md, "Design notes"."""
    from shared.flight.model import AircraftState
    from shared.flight.sim import fly_mission_legs

    if not 0 <= next_index < len(points):
        raise ValueError(f"next_index: {next_index} is outside the path of {len(points)} points")
    if leg_from is None:
        leg_from = points[next_index - 1] if next_index > 0 else GeoPoint(pose.lat_deg, pose.lon_deg, pose.alt_amsl_m)

    def local(p: GeoPoint | Pose) -> tuple[float, float, float]:
        return (*_en(pose.lat_deg, pose.lon_deg, p.lat_deg, p.lon_deg), p.alt_amsl_m)

    state0 = AircraftState(t_s=0.0, pos_m=local(pose), chi_rad=math.radians(pose.heading_deg))
    s = fly_mission_legs(state0, [local(p) for p in points], next_index, local(leg_from), max(0.0, ahead_s))
    k = R_EARTH_M * math.cos(math.radians(pose.lat_deg))
    lat = pose.lat_deg + math.degrees(float(s.pos_m[1]) / R_EARTH_M)
    lon = pose.lon_deg + math.degrees(float(s.pos_m[0]) / k)
    return Waypoint(max(-90.0, min(90.0, lat)), ((lon + 180.0) % 360.0) - 180.0, float(s.pos_m[2]),
                    math.degrees(s.chi_rad) % 360.0)


def first_index_ahead(pose: Pose, points: Sequence[GeoPoint], max_points: int = 60,
                      max_cross_m: float = 300.0) -> int:
    """The first point of ``points`` still ahead of an aircraft at ``pose``: 0, unless the
    aircraft is already beside the start of the path (within ``max_cross_m`` of one of its first
    ``max_points`` segments, flying within 90 deg of its course), then the end of that segment
    (the nearest such segment; its start when the aircraft is before it).

    Beside the *start*: a segment counts only if it begins no farther along the path than twice
    the aircraft's distance from the first point plus ``max_cross_m`` (the points it can have
    passed; the arc of a half turn is pi/2 times its chord). A path that loops back past the
    aircraft (a return home turning onto its approach heading) is therefore flown from its start,
    not from the loop's end. Why the mission core needs this: docs/architecture.md, "Design notes"."""
    n = min(len(points), max_points + 1)
    if n < 2:
        return 0
    best, best_d = 0, math.inf
    h = math.radians(pose.heading_deg)
    ux, uy = math.sin(h), math.cos(h)
    e0, n0 = _en(pose.lat_deg, pose.lon_deg, points[0].lat_deg, points[0].lon_deg)
    reach_m, along_m = 2.0 * math.hypot(e0, n0) + max_cross_m, 0.0
    for i in range(n - 1):
        ae, an = _en(pose.lat_deg, pose.lon_deg, points[i].lat_deg, points[i].lon_deg)
        be, bn = _en(pose.lat_deg, pose.lon_deg, points[i + 1].lat_deg, points[i + 1].lon_deg)
        se, sn = be - ae, bn - an
        ll = se * se + sn * sn
        if along_m > reach_m:
            break                         # farther along than the aircraft can have come
        along_m += math.sqrt(ll)
        if ll < 1e-6 or se * ux + sn * uy <= 0.0:
            continue                      # degenerate, or flown the other way
        t = max(0.0, min(1.0, -(ae * se + an * sn) / ll))   # the aircraft is at the origin
        d = math.hypot(ae + t * se, an + t * sn)
        if d < best_d:
            best, best_d = (i + 1 if t > 0.0 else i), d
    return best if best_d <= max_cross_m else 0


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


def thin_straights(points: Sequence[GeoPoint], tol_m: float = 1.0) -> tuple[GeoPoint, ...]:
    """``points`` without the interior points of straight, non-descending stretches: a point is
    dropped when it lies within ``tol_m`` (3D) of the chord between the kept points around it and
    that chord descends by at most ``tol_m``. The ends and every point of a turn or a descent stay.

    Why non-descending only: an autopilot commands the *next* item's altitude (PX4's TECS, the
    SIL's follower), so over a long chord it reaches a lower item's altitude at its descent limit
    early and flies below the line that was checked; on a level chord nothing changes, and on a
    climb it climbs early, above the line. A mission of fewer items uploads faster (one MAVLink
    round trip per item): the return home of a Dubins path keeps its arcs and loses its straights.
    """
    n = len(points)
    if n <= 2:
        return tuple(points)
    import numpy as np
    p0 = points[0]
    xyz = np.array([(*_en(p0.lat_deg, p0.lon_deg, p.lat_deg, p.lon_deg), p.alt_amsl_m) for p in points])
    keep = [0]
    i = 0
    while i < n - 1:
        j = i + 1
        while j + 1 < n and _chord_holds(xyz, i, j + 1, tol_m):
            j += 1
        keep.append(j)
        i = j
    return tuple(points[k] for k in keep)


def _chord_holds(xyz: Any, i: int, j: int, tol_m: float) -> bool:
    """True when every point strictly between ``i`` and ``j`` of ``xyz`` (n, 3) is within ``tol_m``
    of the chord i -> j and the chord descends by at most ``tol_m``."""
    import numpy as np
    a, d = xyz[i], xyz[j] - xyz[i]
    if d[2] < -tol_m:
        return False
    mid = xyz[i + 1:j] - a
    t = np.clip(mid @ d / max(float(d @ d), 1e-9), 0.0, 1.0)
    return bool(np.all(np.linalg.norm(mid - t[:, None] * d, axis=1) <= tol_m))


def hold_alt_m(pose: Pose | None, floor_m: float, checker: Any) -> float | None:
    """The altitude AMSL to hold at: the current one, raised to ``floor_m`` and to the map's
    safe altitude above the aircraft. None without a position (the autopilot holds where it is)."""
    if pose is None:
        return None
    alt = max(pose.alt_amsl_m, floor_m)
    if checker is not None:
        alt = max(alt, checker.min_safe_alt_m(pose))
    return alt
