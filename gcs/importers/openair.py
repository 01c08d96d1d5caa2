"""No-fly zones from OpenAir files (the gliding community's airspace format; Naviter's
specification, version 2.1, with the original WinPilot commands).

Parsing: `aerofiles.openair.Reader` (maintained, reads AC/AN/AH/AL/AI/AY, DP points, DA / DB
arcs, DC circles, V X= / V D= variables, and reports the line of a bad record); it leaves the
altitudes as text, which `parse_altitude` reads. Every airspace record becomes a zone (the file
is the operator's list of airspace to keep out of); terrain records (TO / TC) and airways (DY)
are skipped with a warning.

Altitudes (``AL`` floor / ``AH`` ceiling), case-insensitive, spaces optional:
``GND`` / ``SFC`` (the ground: 0 m AGL), ``UNL`` / ``UNLIM`` / ``UNLIMITED`` (ceiling only),
``FL95`` / ``FL 095`` (flight level, ISA: `gcs.importers.limits`), and a number with an optional
unit ``ft`` / ``F`` (the default, as OpenAir specifies) or ``m``, and an optional reference
``AMSL`` / ``MSL`` / ``ALT`` (the default), ``AGL`` / ``GND`` / ``SFC`` / ``ASFC``, or ``STD``
(pressure altitude, as a flight level): ``3500ft AMSL``, ``1000 ft AGL``, ``1500m``, ``6500ft
STD``. Radii (DA, DC) are nautical miles. Zone ids: ``AI`` when given, else the name (``AN``);
a repeated id gets ``@<line>``.

Errors name the file, the line and the record: an unknown command, a bad coordinate, an altitude
that is none of the above, a record without AL / AH or geometry, an arc without a centre.
"""

from __future__ import annotations

import io
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from gcs.importers.limits import (NM_M, UNLIMITED_AMSL_M, arc_points, bearing_and_distance,
                                  circle_ring, limit_from)
from shared.maps.airspace import NoFlyZone, VerticalLimit, zone_with_limits
from shared.maps.errors import MapError

__all__ = ["parse_altitude", "read_openair"]

_MAX_BYTES = 64 << 20
_ALT = re.compile(r"^(\d+(?:\.\d+)?)\s*(FT|F|M)?\s*(AMSL|MSL|ALT|AGL|AGND|GND|SFC|ASFC|STD)?$")
_FL = re.compile(r"^FL\s*(\d+(?:\.\d+)?)$")
_REF = {"AMSL": "amsl", "MSL": "amsl", "ALT": "amsl", "AGL": "agl", "AGND": "agl", "GND": "agl",
        "SFC": "agl", "ASFC": "agl", "STD": "std"}


def parse_altitude(text: str | None, field: str, where: str) -> VerticalLimit:
    """An OpenAir altitude (module docstring) as a `VerticalLimit`; ``field`` is AL or AH."""
    if text is None or not text.strip():
        raise MapError(f"{where}: {field} is missing or empty")
    t = " ".join(text.strip().upper().split())
    if t in ("GND", "SFC"):
        if field == "AH":
            raise MapError(f"{where}: AH {text!r}: a ceiling at the ground is empty")
        return VerticalLimit(0.0, "agl")
    if t in ("UNL", "UNLIM", "UNLIMITED", "UNLTD"):
        if field == "AL":
            raise MapError(f"{where}: AL {text!r}: a floor cannot be unlimited")
        return VerticalLimit(UNLIMITED_AMSL_M, "amsl")
    m = _FL.match(t)
    if m:
        return limit_from(float(m.group(1)), "fl", "std", f"{where}: {field} {text!r}")
    m = _ALT.match(t)
    if m is None:
        raise MapError(f"{where}: {field} {text!r} is not an altitude (expected e.g. GND, "
                       "3500ft AMSL, 1000ft AGL, 1500m, FL95, UNL)")
    unit = {"FT": "ft", "F": "ft", "M": "m", None: "ft"}[m.group(2)]
    ref = _REF[m.group(3)] if m.group(3) else "amsl"
    return limit_from(float(m.group(1)), unit, ref, f"{where}: {field} {text!r}")


def read_openair(path: str | Path, frame: Any, terrain: Any = None, reach_m: float = 0.0,
                 warnings: list[str] | None = None) -> list[NoFlyZone]:
    """The zones of an OpenAir file in the map ``frame`` (module docstring). ``terrain`` /
    ``reach_m`` as `shared.maps.airspace.zone_with_limits`; skipped records are appended to
    ``warnings``."""
    from aerofiles.openair import Reader

    p = Path(path)
    try:
        size = p.stat().st_size
        if size > _MAX_BYTES:
            raise MapError(f"{p}: {size} bytes is more than the {_MAX_BYTES} an OpenAir file may have")
        text = p.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        text = p.read_bytes().decode("latin-1")        # older files are ISO 8859-1
    except OSError as exc:
        raise MapError(f"{p}: cannot read OpenAir file: {exc}") from None
    zones: list[NoFlyZone] = []
    seen: set[str] = set()
    for record, error in Reader(io.StringIO(text)):
        if error is not None:
            line = getattr(error, "lineno", "?")
            raise MapError(f"{p}: line {line}: {error}") from None
        line = _first_line(record)
        where = f"{p}: line {line} ({record.get('name') or 'unnamed'})"
        if record.get("type") != "airspace":
            _warn(warnings, f"{where}: terrain record skipped (not airspace)")
            continue
        ring = _ring(record, where, warnings)
        floor = parse_altitude(record.get("floor"), "AL", where)
        ceiling = parse_altitude(record.get("ceiling"), "AH", where)
        zid = str(record.get("ident") or record.get("name") or f"openair-{line}")
        if zid in seen:
            zid = f"{zid}@{line}"
        seen.add(zid)
        poly = frame.map_from_lla(ring[:, 0], ring[:, 1],
                                  np.full(len(ring), floor.value_m if floor.ref == "amsl" else
                                          frame.alt0_m))[:, :2]
        zones.append(zone_with_limits(zid, str(record.get("name") or zid), poly, floor, ceiling,
                                      terrain, reach_m, where))
    if not zones:
        raise MapError(f"{p}: no airspace record found (is it an OpenAir file?)")
    return zones


def _first_line(record: dict[str, Any]) -> Any:
    lines = [e.get("lineno") for e in record.get("elements", []) if e.get("lineno")]
    return min(lines) if lines else "?"


def _warn(warnings: list[str] | None, msg: str) -> None:
    if warnings is not None:
        warnings.append(msg)


def _ring(record: dict[str, Any], where: str, warnings: list[str] | None) -> np.ndarray:
    """The record's boundary as (K, 2) [lat, lon]."""
    parts: list[np.ndarray] = []
    elements = record.get("elements", [])
    for el in elements:
        kind = el.get("type")
        w = f"{where} line {el.get('lineno', '?')}"
        if kind == "point":
            parts.append(np.array([el["location"]], dtype=float))
        elif kind == "circle":
            if len(elements) != 1:
                raise MapError(f"{w}: DC circle mixed with other boundary elements")
            (lat, lon) = _checked(el["center"], w)
            parts.append(circle_ring(lat, lon, float(el["radius"]) * NM_M, w))
        elif kind == "arc":
            lat, lon = _checked(el.get("center"), w)
            if "radius" in el:
                r = float(el["radius"]) * NM_M
                start, end = float(el["start"]), float(el["end"])
            else:
                (b0, d0), (b1, d1) = (bearing_and_distance(lat, lon, *_checked(el[k], w))
                                      for k in ("start", "end"))
                if abs(d0 - d1) > max(0.05 * max(d0, d1), 200.0):
                    _warn(warnings, f"{w}: DB end points are {d0:.0f} m and {d1:.0f} m from the "
                                    "centre; their mean radius is used")
                r, start, end = 0.5 * (d0 + d1), b0, b1
            parts.append(arc_points(lat, lon, r, start, end, bool(el.get("clockwise", True)), w))
        elif kind == "airway":
            _warn(warnings, f"{w}: DY airway segment skipped (not supported)")
        else:
            raise MapError(f"{w}: unknown boundary element {kind!r}")
    if not parts:
        raise MapError(f"{where}: the record has no boundary (DP, DA, DB or DC)")
    ring = np.vstack(parts)
    for lat, lon in ring:
        _checked((lat, lon), where)
    return ring


def _checked(latlon: Any, where: str) -> tuple[float, float]:
    if latlon is None:
        raise MapError(f"{where}: arc or circle without a centre (V X=...)")
    lat, lon = float(latlon[0]), float(latlon[1])
    if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90.0 and abs(lon) <= 180.0):
        raise MapError(f"{where}: coordinate {lat}, {lon} is out of range")
    return lat, lon
