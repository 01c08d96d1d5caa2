"""Export a plan's local path for other tools: QGroundControl ``.plan`` files and Google Earth KML.

Both take the plan's ``local_path`` as a sequence of mappings with ``lat_deg``, ``lon_deg`` and
``alt_amsl_m`` (the plan file's own field names) and write text files; nothing here talks to a
vehicle.

QGroundControl plan (JSON, "Plan" file version 1, mission version 2): every local waypoint is a
``SimpleItem`` NAV_WAYPOINT (16) in ``MAV_FRAME_GLOBAL`` (0, altitude AMSL) with
``AltitudeMode`` 2 (absolute), so QGroundControl and MAVSDK's ``import_qgroundcontrol_mission``
fly exactly the altitudes we planned. ``firmwareType`` 12 is PX4, ``vehicleType`` 1 fixed wing.
The planned home position is the first waypoint unless given.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from xml.sax.saxutils import escape

MAV_CMD_NAV_WAYPOINT = 16
MAV_FRAME_GLOBAL = 0
QGC_ALTITUDE_MODE_ABSOLUTE = 2
MAV_AUTOPILOT_PX4 = 12
MAV_TYPE_FIXED_WING = 1


class ExportError(ValueError):
    """A waypoint list that cannot be exported; the message names the index and the field."""


def _checked_waypoints(waypoints: Sequence[Mapping[str, float]]) -> list[tuple[float, float, float]]:
    if len(waypoints) == 0:
        raise ExportError("local_path: empty, a mission needs at least one waypoint")
    out = []
    for i, wp in enumerate(waypoints):
        try:
            lat, lon, alt = float(wp["lat_deg"]), float(wp["lon_deg"]), float(wp["alt_amsl_m"])
        except KeyError as exc:
            raise ExportError(f"local_path[{i}]: missing field {exc.args[0]!r}") from None
        if not (math.isfinite(lat) and -90.0 <= lat <= 90.0):
            raise ExportError(f"local_path[{i}].lat_deg: {lat!r} is not a latitude")
        if not (math.isfinite(lon) and -180.0 <= lon <= 180.0):
            raise ExportError(f"local_path[{i}].lon_deg: {lon!r} is not a longitude")
        if not math.isfinite(alt):
            raise ExportError(f"local_path[{i}].alt_amsl_m: {alt!r} is not finite")
        out.append((lat, lon, alt))
    return out


def qgc_plan(waypoints: Sequence[Mapping[str, float]], *, cruise_speed_mps: float = 22.0,
             acceptance_radius_m: float = 0.0,
             home: tuple[float, float, float] | None = None) -> dict[str, object]:
    """The QGroundControl plan document (a dict ready for ``json.dump``) for ``waypoints``."""
    pts = _checked_waypoints(waypoints)
    items = [{
        "AMSLAltAboveTerrain": None,
        "Altitude": alt,
        "AltitudeMode": QGC_ALTITUDE_MODE_ABSOLUTE,
        "autoContinue": True,
        "command": MAV_CMD_NAV_WAYPOINT,
        "doJumpId": i + 1,
        "frame": MAV_FRAME_GLOBAL,
        # params: hold time s, acceptance radius m, pass radius m, yaw, lat, lon, alt
        "params": [0, acceptance_radius_m, 0, None, lat, lon, alt],
        "type": "SimpleItem",
    } for i, (lat, lon, alt) in enumerate(pts)]
    home_lla = list(home) if home is not None else list(pts[0])
    return {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": cruise_speed_mps,
            "firmwareType": MAV_AUTOPILOT_PX4,
            "globalPlanAltitudeMode": QGC_ALTITUDE_MODE_ABSOLUTE,
            "hoverSpeed": 5,
            "items": items,
            "plannedHomePosition": home_lla,
            "vehicleType": MAV_TYPE_FIXED_WING,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }


def kml_document(waypoints: Sequence[Mapping[str, float]], *, name: str = "stratos plan") -> str:
    """A KML document with the path as an absolute-altitude LineString (Google Earth)."""
    pts = _checked_waypoints(waypoints)
    coords = " ".join(f"{lon:.7f},{lat:.7f},{alt:.1f}" for lat, lon, alt in pts)
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<kml xmlns="http://www.opengis.net/kml/2.2">\n<Document>\n'
        f"  <name>{escape(name)}</name>\n"
        '  <Style id="path"><LineStyle><color>ff0080ff</color><width>3</width></LineStyle></Style>\n'
        f"  <Placemark>\n    <name>{escape(name)}</name>\n    <styleUrl>#path</styleUrl>\n"
        "    <LineString>\n      <altitudeMode>absolute</altitudeMode>\n"
        f"      <coordinates>{coords}</coordinates>\n    </LineString>\n  </Placemark>\n"
        "</Document>\n</kml>\n"
    )


def write_qgc_plan(path: Path, waypoints: Sequence[Mapping[str, float]], **kwargs: object) -> None:
    """Write :func:`qgc_plan` as JSON to ``path`` (validated before anything is written)."""
    doc = qgc_plan(waypoints, **kwargs)  # type: ignore[arg-type]
    Path(path).write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")


def write_kml(path: Path, waypoints: Sequence[Mapping[str, float]], *, name: str = "stratos plan") -> None:
    """Write :func:`kml_document` to ``path`` (validated before anything is written)."""
    text = kml_document(waypoints, name=name)
    Path(path).write_text(text, encoding="utf-8")
