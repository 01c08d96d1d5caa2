"""Export a plan for other tools with its safety context: QGroundControl ``.plan``, Google Earth
KML and ArduPilot / Mission Planner ``.waypoints``.

The waypoints are the plan's ``local_path`` as mappings with ``lat_deg``, ``lon_deg`` and
``alt_amsl_m`` (the plan file's own field names). The context (`SafetyContext`, built from the
plan and its map bundle by `safety_context`) carries the home / launch point, the no-fly zones,
the start, goal and GPP control waypoints and the measurement polygon. Nothing here talks to a
vehicle; files are written only after the whole document is built and validated.

QGroundControl plan (JSON, "Plan" file version 1, mission version 2; QGC's plan file format):
``plannedHomePosition`` is the home (launch) point ``[lat, lon, alt AMSL]``, not the first
waypoint; the first item is ``MAV_CMD_DO_CHANGE_SPEED`` (178: airspeed, the cruise speed, throttle
unchanged); every local waypoint is a ``SimpleItem`` NAV_WAYPOINT (16) in ``MAV_FRAME_GLOBAL``
(0, altitude AMSL) with ``AltitudeMode`` 2 (absolute), so QGroundControl and MAVSDK's
``import_qgroundcontrol_mission`` fly exactly the planned altitudes. ``geoFence`` (version 2)
holds each no-fly zone the mission never passes over or under as an exclusion polygon
(``inclusion: false``). A PX4 / ArduPilot fence polygon has no floor or ceiling, so a zone whose
footprint the path crosses (above its ceiling, below its floor) is **not** written as a fence
(the autopilot would trip it): it is listed in ``stratos.zones_not_fenced`` with a warning in
``stratos.warnings`` (QGroundControl ignores that key). ``rallyPoints`` (version 2) holds one
point at home, its altitude relative to home (QGC's convention) high enough to loiter there
(`SafetyContext.rally_alt_rel_m`). ``firmwareType`` 12 is PX4, ``vehicleType`` 1 fixed wing.

KML 2.2: the path as an absolute-altitude LineString; each no-fly zone as a prism (floor and
ceiling faces and walls, absolute altitudes of its AMSL envelope; the description gives the
published references, e.g. AGL); placemarks for home, start, goal and the GPP control
waypoints; the measurement polygon as a line at the measurement altitude.

Mission Planner ``.waypoints`` (QGC WPL 110, tab-separated: index, current, frame, command,
param1-4, lat, lon, alt, autocontinue): line 0 is home (frame 0, AMSL), then DO_CHANGE_SPEED,
then the waypoints in frame 0 (AMSL). pymavlink's ``mavwp.MAVWPLoader`` reads it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any
from xml.sax.saxutils import escape

import numpy as np

from shared.files import atomic_write

MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
QGC_ALTITUDE_MODE_ABSOLUTE = 2
MAV_AUTOPILOT_PX4 = 12
MAV_TYPE_FIXED_WING = 1
SPEED_TYPE_AIRSPEED = 0

__all__ = ["ExportError", "ExportZone", "SafetyContext", "kml_document", "qgc_plan",
           "safety_context", "wpl_document", "write_kml", "write_qgc_plan", "write_wpl"]


class ExportError(ValueError):
    """A waypoint list or context that cannot be exported; the message names the field."""


@dataclass(frozen=True)
class ExportZone:
    """A no-fly zone for export: ``ring`` [(lat, lon)] (open), the AMSL envelope, the published
    limits as text, and whether the path crosses its footprint (then it is no PX4 fence)."""

    id: str
    name: str
    ring: tuple[tuple[float, float], ...]
    floor_amsl_m: float
    ceiling_amsl_m: float
    limits_text: str
    overflown: bool = False


@dataclass(frozen=True)
class SafetyContext:
    """What an export needs beyond the waypoints (module docstring). Points are (lat, lon,
    alt AMSL[, heading deg])."""

    home: tuple[float, float, float]
    zones: tuple[ExportZone, ...] = ()
    start: tuple[float, float, float, float] | None = None
    goal: tuple[float, float, float, float] | None = None
    control_waypoints: tuple[tuple[float, float, float, float], ...] = ()
    measurement_polygon: tuple[tuple[float, float], ...] = ()
    measurement_alt_amsl_m: float | None = None
    rally_alt_rel_m: float = 0.0
    synthetic_terrain: bool = False
    warnings: tuple[str, ...] = field(default_factory=tuple)


def _checked_waypoints(waypoints: Sequence[Mapping[str, float]]) -> list[tuple[float, float, float]]:
    if len(waypoints) == 0:
        raise ExportError("local_path: empty, a mission needs at least one waypoint")
    out = []
    for i, wp in enumerate(waypoints):
        try:
            lat, lon, alt = float(wp["lat_deg"]), float(wp["lon_deg"]), float(wp["alt_amsl_m"])
        except KeyError as exc:
            raise ExportError(f"local_path[{i}]: missing field {exc.args[0]!r}") from None
        _check_lla(lat, lon, alt, f"local_path[{i}]")
        out.append((lat, lon, alt))
    return out


def _check_lla(lat: float, lon: float, alt: float, where: str) -> None:
    if not (math.isfinite(lat) and -90.0 <= lat <= 90.0):
        raise ExportError(f"{where}.lat_deg: {lat!r} is not a latitude")
    if not (math.isfinite(lon) and -180.0 <= lon <= 180.0):
        raise ExportError(f"{where}.lon_deg: {lon!r} is not a longitude")
    if not math.isfinite(alt):
        raise ExportError(f"{where}.alt_amsl_m: {alt!r} is not finite")


def safety_context(bundle: Any, local_path_m: np.ndarray, control_poses_m: np.ndarray, *,
                   home_lla: tuple[float, float, float] | None = None,
                   measurement_polygon_m: np.ndarray | None = None,
                   measurement_alt_amsl_m: float | None = None,
                   loiter_radius_m: float = 500.0, step_m: float = 10.0) -> SafetyContext:
    """The `SafetyContext` of a plan on ``bundle`` (map-frame inputs). Home defaults to the
    ground under the start pose (its terrain elevation). A zone is ``overflown`` when the path,
    sampled every ``step_m`` horizontally, enters its footprint. The rally altitude above home
    clears the highest terrain within ``loiter_radius_m`` of home by the bundle's vertical
    margin."""
    from shared.maps.geometry import points_within_margin

    fr = bundle.frame
    lp = np.asarray(local_path_m, dtype=float)
    cp = np.asarray(control_poses_m, dtype=float)

    def lla(p: np.ndarray) -> tuple[float, float, float]:
        lat, lon, alt = fr.lla_from_map(np.asarray(p[:3], float)[None, :])
        return float(lat[0]), float(lon[0]), float(alt[0])

    def pose(p: np.ndarray) -> tuple[float, float, float, float]:
        return (*lla(p), math.degrees(float(p[3])) % 360.0)

    if home_lla is None:
        ground = float(bundle.terrain.elevation_m(cp[0, 0], cp[0, 1]))
        if not math.isfinite(ground):
            raise ExportError("home: the start pose is outside the map's terrain; give --home")
        lat, lon, _ = lla(cp[0])
        home_lla = (lat, lon, ground)
    _check_lla(*home_lla, "home")
    # Dense horizontal samples of the path.
    seg = np.diff(lp[:, :2], axis=0)
    n = np.maximum(np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / step_m).astype(int), 1)
    t = np.concatenate([np.arange(k) / k for k in n] + [np.array([1.0])])
    idx = np.concatenate([np.full(k, i) for i, k in enumerate(n)] + [np.array([len(seg) - 1])])
    xy = lp[idx, :2] + t[:, None] * seg[idx]
    zones: list[ExportZone] = []
    warnings: list[str] = []
    if bundle.airspace is not None:
        for z in bundle.airspace.zones:
            over = bool(points_within_margin(xy[:, 0], xy[:, 1], z.polygon_m, 0.0).any())
            pos = np.column_stack([z.polygon_m, np.full(len(z.polygon_m), z.floor_m)])
            la, lo, _ = fr.lla_from_map(pos)
            zones.append(ExportZone(z.id, z.name, tuple(zip(map(float, la), map(float, lo))),
                                    z.floor_m, z.ceiling_m, z.limit_text(), over))
            if over:
                warnings.append(f"no-fly zone {z.id!r} ({z.limit_text()}): the path crosses its "
                                "footprint above its ceiling or below its floor, so it is not "
                                "written as a geofence (a 2D fence would trip); hold the planned "
                                "altitudes there")
    # Rally altitude: loiter over home clear of the terrain + margin.
    hx, hy, _ = fr.map_from_lla(home_lla[0], home_lla[1], home_lla[2])[0]
    tx, ty = np.asarray(bundle.terrain.x_m), np.asarray(bundle.terrain.y_m)
    gx, gy = np.meshgrid(tx, ty)
    near = np.hypot(gx - hx, gy - hy) <= loiter_radius_m
    top = float(np.max(bundle.terrain.elev_m[near])) if near.any() else home_lla[2]
    rally = max(top + bundle.margin_v_m - home_lla[2], bundle.margin_v_m)
    poly: tuple[tuple[float, float], ...] = ()
    if measurement_polygon_m is not None:
        v = np.asarray(measurement_polygon_m, dtype=float)
        la, lo, _ = fr.lla_from_map(np.column_stack([v, np.full(len(v), fr.alt0_m)]))
        poly = tuple(zip(map(float, la), map(float, lo)))
    if bundle.synthetic_terrain:
        warnings.append("the map's terrain is SYNTHETIC, not real ground: do not fly this plan")
    return SafetyContext(home=tuple(float(v) for v in home_lla),  # type: ignore[arg-type]
                         zones=tuple(zones), start=pose(cp[0]), goal=pose(cp[-1]),
                         control_waypoints=tuple(pose(p) for p in cp[1:-1]),
                         measurement_polygon=poly, measurement_alt_amsl_m=measurement_alt_amsl_m,
                         rally_alt_rel_m=float(math.ceil(rally)),
                         synthetic_terrain=bool(bundle.synthetic_terrain),
                         warnings=tuple(warnings))


def qgc_plan(waypoints: Sequence[Mapping[str, float]], *, home: tuple[float, float, float],
             cruise_speed_mps: float = 22.0, acceptance_radius_m: float = 0.0,
             context: SafetyContext | None = None) -> dict[str, object]:
    """The QGroundControl plan document (a dict ready for ``json.dump``) for ``waypoints``."""
    pts = _checked_waypoints(waypoints)
    _check_lla(*home, "home")
    if not (math.isfinite(cruise_speed_mps) and cruise_speed_mps > 0):
        raise ExportError(f"cruise_speed_mps: {cruise_speed_mps!r} must be a positive speed")
    items: list[dict[str, object]] = [{
        "autoContinue": True, "command": MAV_CMD_DO_CHANGE_SPEED, "doJumpId": 1,
        "frame": MAV_FRAME_MISSION,
        # params: speed type, speed m/s, throttle % (-1: no change), 0 = absolute speed
        "params": [SPEED_TYPE_AIRSPEED, cruise_speed_mps, -1, 0, 0, 0, 0],
        "type": "SimpleItem"}]
    items += [{
        "AMSLAltAboveTerrain": None,
        "Altitude": alt,
        "AltitudeMode": QGC_ALTITUDE_MODE_ABSOLUTE,
        "autoContinue": True,
        "command": MAV_CMD_NAV_WAYPOINT,
        "doJumpId": i + 2,
        "frame": MAV_FRAME_GLOBAL,
        # params: hold time s, acceptance radius m, pass radius m, yaw, lat, lon, alt
        "params": [0, acceptance_radius_m, 0, None, lat, lon, alt],
        "type": "SimpleItem",
    } for i, (lat, lon, alt) in enumerate(pts)]
    fences: list[dict[str, object]] = []
    rally: list[list[float]] = []
    extra: dict[str, object] = {}
    if context is not None:
        fences = [{"inclusion": False, "polygon": [[lat, lon] for lat, lon in z.ring],
                   "version": 1} for z in context.zones if not z.overflown]
        rally = [[context.home[0], context.home[1], context.rally_alt_rel_m]]
        extra = {"stratos": {"warnings": list(context.warnings),
                             "zones_not_fenced": [z.id for z in context.zones if z.overflown],
                             "synthetic_terrain": context.synthetic_terrain}}
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": fences, "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": cruise_speed_mps,
            "firmwareType": MAV_AUTOPILOT_PX4,
            "globalPlanAltitudeMode": QGC_ALTITUDE_MODE_ABSOLUTE,
            "hoverSpeed": 5,
            "items": items,
            "plannedHomePosition": list(home),
            "vehicleType": MAV_TYPE_FIXED_WING,
            "version": 2,
        },
        "rallyPoints": {"points": rally, "version": 2},
        "version": 1,
        **extra,
    }


def wpl_document(waypoints: Sequence[Mapping[str, float]], *, home: tuple[float, float, float],
                 cruise_speed_mps: float = 22.0) -> str:
    """The QGC WPL 110 text (module docstring)."""
    pts = _checked_waypoints(waypoints)
    _check_lla(*home, "home")
    rows = [(0, 1, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, *home),
            (1, 0, MAV_FRAME_MISSION, MAV_CMD_DO_CHANGE_SPEED, SPEED_TYPE_AIRSPEED,
             cruise_speed_mps, -1, 0, 0.0, 0.0, 0.0)]
    rows += [(i + 2, 0, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, 0, 0, 0, 0, lat, lon, alt)
             for i, (lat, lon, alt) in enumerate(pts)]
    lines = ["QGC WPL 110"]
    for r in rows:
        lines.append("\t".join([str(r[0]), str(r[1]), str(r[2]), str(r[3])]
                               + [f"{v:.8f}" for v in r[4:8]]
                               + [f"{r[8]:.8f}", f"{r[9]:.8f}", f"{r[10]:.3f}", "1"]))
    return "\n".join(lines) + "\n"


def _kml_point(name: str, lla: Sequence[float], style: str, description: str = "") -> str:
    return (f"    <Placemark><name>{escape(name)}</name><styleUrl>#{style}</styleUrl>"
            f"<description>{escape(description)}</description><Point><altitudeMode>absolute"
            f"</altitudeMode><coordinates>{lla[1]:.7f},{lla[0]:.7f},{lla[2]:.1f}</coordinates>"
            "</Point></Placemark>\n")


def _kml_ring(ring: Sequence[tuple[float, float]], alt: float) -> str:
    pts = list(ring) + [ring[0]]
    return " ".join(f"{lon:.7f},{lat:.7f},{alt:.1f}" for lat, lon in pts)


def _kml_zone(z: ExportZone) -> str:
    faces = [_kml_ring(z.ring, z.floor_amsl_m), _kml_ring(z.ring[::-1], z.ceiling_amsl_m)]
    n = len(z.ring)
    for i in range(n):
        (a_lat, a_lon), (b_lat, b_lon) = z.ring[i], z.ring[(i + 1) % n]
        wall = [(a_lat, a_lon, z.floor_amsl_m), (b_lat, b_lon, z.floor_amsl_m),
                (b_lat, b_lon, z.ceiling_amsl_m), (a_lat, a_lon, z.ceiling_amsl_m),
                (a_lat, a_lon, z.floor_amsl_m)]
        faces.append(" ".join(f"{lo:.7f},{la:.7f},{al:.1f}" for la, lo, al in wall))
    polys = "".join(f"<Polygon><altitudeMode>absolute</altitudeMode><outerBoundaryIs><LinearRing>"
                    f"<coordinates>{c}</coordinates></LinearRing></outerBoundaryIs></Polygon>"
                    for c in faces)
    desc = (f"{z.name}: {z.limits_text} (drawn {z.floor_amsl_m:.0f}..{z.ceiling_amsl_m:.0f} m AMSL)"
            + ("; the path crosses its footprint: no geofence" if z.overflown else ""))
    return (f"    <Placemark><name>{escape(z.id)}</name><styleUrl>#nfz</styleUrl><description>"
            f"{escape(desc)}</description><MultiGeometry>{polys}</MultiGeometry></Placemark>\n")


def kml_document(waypoints: Sequence[Mapping[str, float]], *, name: str = "stratos plan",
                 context: SafetyContext | None = None) -> str:
    """A KML document with the path and, with a context, the safety layers (module docstring)."""
    pts = _checked_waypoints(waypoints)
    coords = " ".join(f"{lon:.7f},{lat:.7f},{alt:.1f}" for lat, lon, alt in pts)
    title = name + (" (SYNTHETIC TERRAIN)" if context is not None and context.synthetic_terrain else "")
    parts = [
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<kml xmlns="http://www.opengis.net/kml/2.2">\n<Document>\n'
        f"  <name>{escape(title)}</name>\n"
        '  <Style id="path"><LineStyle><color>ff0080ff</color><width>3</width></LineStyle></Style>\n'
        '  <Style id="nfz"><LineStyle><color>ff0000ff</color><width>1</width></LineStyle>'
        '<PolyStyle><color>500000ff</color></PolyStyle></Style>\n'
        '  <Style id="poi"><IconStyle><scale>1.0</scale></IconStyle></Style>\n'
        '  <Style id="meas"><LineStyle><color>ffffff00</color><width>2</width></LineStyle></Style>\n'
        f"  <Placemark>\n    <name>{escape(name)} path</name>\n    <styleUrl>#path</styleUrl>\n"
        "    <LineString>\n      <altitudeMode>absolute</altitudeMode>\n"
        f"      <coordinates>{coords}</coordinates>\n    </LineString>\n  </Placemark>\n"]
    if context is not None:
        parts.append("  <Folder><name>No-fly zones</name>\n")
        parts += [_kml_zone(z) for z in context.zones]
        parts.append("  </Folder>\n  <Folder><name>Mission points</name>\n")
        parts.append(_kml_point("home", context.home, "poi", "home / launch (ground)"))
        if context.start is not None:
            parts.append(_kml_point("start", context.start, "poi",
                                    f"heading {context.start[3]:.0f} deg"))
        if context.goal is not None:
            parts.append(_kml_point("goal", context.goal, "poi", f"heading {context.goal[3]:.0f} deg"))
        for i, w in enumerate(context.control_waypoints):
            parts.append(_kml_point(f"W{i + 1}", w, "poi", f"GPP control waypoint, heading "
                                                           f"{w[3]:.0f} deg"))
        parts.append("  </Folder>\n")
        if context.measurement_polygon:
            alt = context.measurement_alt_amsl_m or 0.0
            parts.append("  <Placemark><name>measurement polygon</name><styleUrl>#meas</styleUrl>"
                         "<LineString><altitudeMode>absolute</altitudeMode><coordinates>"
                         f"{_kml_ring(context.measurement_polygon, alt)}</coordinates></LineString>"
                         "</Placemark>\n")
    parts.append("</Document>\n</kml>\n")
    return "".join(parts)


def write_qgc_plan(path: Path, waypoints: Sequence[Mapping[str, float]], **kwargs: Any) -> Path:
    """Write :func:`qgc_plan` as JSON to ``path`` (validated before anything is written)."""
    doc = qgc_plan(waypoints, **kwargs)
    return atomic_write(path, (json.dumps(doc, indent=2) + "\n").encode("utf-8"))


def write_kml(path: Path, waypoints: Sequence[Mapping[str, float]], *, name: str = "stratos plan",
              context: SafetyContext | None = None) -> Path:
    """Write :func:`kml_document` to ``path`` (validated before anything is written)."""
    return atomic_write(path, kml_document(waypoints, name=name, context=context).encode("utf-8"))


def write_wpl(path: Path, waypoints: Sequence[Mapping[str, float]], **kwargs: Any) -> Path:
    """Write :func:`wpl_document` to ``path`` (validated before anything is written)."""
    return atomic_write(path, wpl_document(waypoints, **kwargs).encode("utf-8"))
