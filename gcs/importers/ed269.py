"""No-fly zones from EUROCAE ED-269 JSON (the EU's UAS geographical zones, as national
authorities publish them under Implementing Regulation (EU) 2019/947).

Document: ``{"title", "description", "features": [zone, ...]}`` (the older ``{"UASZoneList":
[...]}`` is read too). A zone: ``identifier`` (required), ``name``, ``restriction``
(``PROHIBITED``, ``REQ_AUTHORISATION``, ``CONDITIONAL``, ``NO_RESTRICTION``), and ``geometry``: a
list of volumes, each ``{"uomDimensions": "M" | "FT", "lowerLimit", "lowerVerticalReference",
"upperLimit", "upperVerticalReference", "horizontalProjection"}``; the projection is a GeoJSON
``Polygon`` (``[lon, lat]`` rings) or ``{"type": "Circle", "center": [lon, lat], "radius"}``
(radius in ``uomDimensions``). References: ``AGL`` (ground-referenced), ``AMSL``, ``WGS84``
(height above the ellipsoid). A missing ``lowerLimit`` is the ground, a missing ``upperLimit``
unlimited.

Choices: every zone except ``NO_RESTRICTION`` ones is a no-fly zone (an authorisation or a
condition is not something the planner can hold; skipped zones are reported). A WGS84 limit is
turned into AMSL conservatively, without a geoid model: the floor is lowered by 85 m and the
ceiling raised by 106 m, the extremes of the EGM96 geoid undulation (a warning says so). Each
volume is one zone, ``<identifier>`` or ``<identifier>#<k>`` for several; polygons with holes are
cut into hole-free parts (`gcs.importers.geojson.split_holes`). Errors name the file, the zone
(index and identifier), the volume and the field.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from gcs.importers.limits import UNLIMITED_AMSL_M, circle_ring, limit_from
from shared.bounded import BoundedInputError, JsonLimits, load_json, read_limited
from shared.maps.airspace import NoFlyZone, VerticalLimit, ring_to_map, zone_with_limits
from shared.maps.errors import MapError

__all__ = ["is_ed269", "read_ed269", "zones_from_ed269"]

_MAX_BYTES = 64 << 20
ED269_LIMITS = JsonLimits(max_bytes=_MAX_BYTES, max_depth=32, max_nodes=20_000_000)
#: EGM96 geoid undulation extremes [m] (the geoid is 106 m below to 85 m above the ellipsoid).
_GEOID_MIN_M, _GEOID_MAX_M = -106.0, 85.0
_UNITS = {"M": "m", "FT": "ft"}
_REFS = {"AGL": "agl", "AMSL": "amsl", "WGS84": "wgs84"}


def is_ed269(doc: Any) -> bool:
    """True for a document shaped like ED-269 (zones with a list of volumes)."""
    if not isinstance(doc, dict):
        return False
    zones = doc.get("UASZoneList", doc.get("features"))
    if "UASZoneList" in doc:
        return True
    return (isinstance(zones, list) and bool(zones) and isinstance(zones[0], dict)
            and isinstance(zones[0].get("geometry"), list))


def read_ed269(path: str | Path, frame: Any, terrain: Any = None, reach_m: float = 0.0,
               warnings: list[str] | None = None) -> list[NoFlyZone]:
    """Read an ED-269 file (module docstring)."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > _MAX_BYTES:
            raise MapError(f"{p}: {size} bytes is more than the {_MAX_BYTES} an ED-269 file may have")
        doc = load_json(read_limited(p, _MAX_BYTES), ED269_LIMITS, str(p))    # depth, numbers, duplicate keys
    except OSError as exc:
        raise MapError(f"{p}: cannot read ED-269 file: {exc}") from None
    except BoundedInputError as exc:
        raise MapError(f"{p}: not valid JSON: {exc}") from None
    return zones_from_ed269(doc, frame, str(p), terrain, reach_m, warnings)


def zones_from_ed269(doc: Any, frame: Any, source: str, terrain: Any = None, reach_m: float = 0.0,
                     warnings: list[str] | None = None) -> list[NoFlyZone]:
    """Zones of a parsed ED-269 document; errors name ``source``."""
    from gcs.importers.geojson import split_holes

    if not isinstance(doc, dict):
        raise MapError(f"{source}: an ED-269 document is a JSON object, got {type(doc).__name__}")
    key = "UASZoneList" if "UASZoneList" in doc else "features"
    feats = doc.get(key)
    if not isinstance(feats, list):
        raise MapError(f"{source}: {key!r} must be a list of zones, got {type(feats).__name__}")
    out: list[NoFlyZone] = []
    for i, z in enumerate(feats):
        w = f"{source} zone {i}"
        if not isinstance(z, dict):
            raise MapError(f"{w}: must be an object, got {type(z).__name__}")
        ident = z.get("identifier")
        if not isinstance(ident, str) or not ident.strip():
            raise MapError(f"{w}: identifier must be a non-empty string, got {ident!r}")
        w = f"{source} zone {i} ({ident!r})"
        restriction = z.get("restriction", "PROHIBITED")
        if restriction == "NO_RESTRICTION":
            if warnings is not None:
                warnings.append(f"{w}: restriction NO_RESTRICTION, not a no-fly zone; skipped")
            continue
        vols = z.get("geometry")
        if not isinstance(vols, list) or not vols:
            raise MapError(f"{w}: geometry must be a non-empty list of volumes, got {vols!r}")
        name = str(z.get("name") or ident)
        parts: list[tuple[str, np.ndarray, VerticalLimit, VerticalLimit]] = []
        for k, v in enumerate(vols):
            vw = f"{w} volume {k}"
            floor, ceiling = _limits(v, vw, warnings)
            for ring in _rings(v, vw, split_holes):
                parts.append((vw, ring, floor, ceiling))
        for k, (vw, ring, floor, ceiling) in enumerate(parts):
            zid = ident if len(parts) == 1 else f"{ident}#{k + 1}"
            alt = floor.value_m if floor.ref == "amsl" else getattr(frame, "alt0_m", 0.0)
            poly = ring_to_map(ring, frame, vw, alt)
            out.append(zone_with_limits(zid, name, poly, floor, ceiling, terrain, reach_m, vw))
    if not out and not feats:
        raise MapError(f"{source}: the document holds no zone")
    return out


def _number(v: dict[str, Any], key: str, where: str) -> float | None:
    if key not in v or v[key] is None:
        return None
    x = v[key]
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(float(x)):
        raise MapError(f"{where}: {key} must be a finite number, got {x!r}")
    return float(x)


def _limits(v: Any, where: str, warnings: list[str] | None) -> tuple[VerticalLimit, VerticalLimit]:
    if not isinstance(v, dict):
        raise MapError(f"{where}: must be an object, got {type(v).__name__}")
    lower, upper = _number(v, "lowerLimit", where), _number(v, "upperLimit", where)
    uom = v.get("uomDimensions")
    if (lower is not None or upper is not None or "radius" in (v.get("horizontalProjection") or {})) \
            and uom not in _UNITS:
        raise MapError(f"{where}: uomDimensions must be 'M' or 'FT', got {uom!r}")
    unit = _UNITS.get(uom, "m")
    out = []
    for value, key, default in ((lower, "lowerVerticalReference", "floor"),
                                (upper, "upperVerticalReference", "ceiling")):
        if value is None:
            out.append(VerticalLimit(0.0, "agl") if default == "floor"
                       else VerticalLimit(UNLIMITED_AMSL_M, "amsl"))
            continue
        ref = v.get(key)
        if ref not in _REFS:
            raise MapError(f"{where}: {key} must be one of {sorted(_REFS)}, got {ref!r}")
        r = _REFS[ref]
        if r == "wgs84":
            lim = limit_from(value, unit, "amsl", f"{where}: {key}")
            shift = -_GEOID_MAX_M if default == "floor" else -_GEOID_MIN_M
            if warnings is not None:
                warnings.append(f"{where}: {key} WGS84 (ellipsoid) taken as AMSL "
                                f"{shift:+g} m (no geoid model: the EGM96 extreme, conservative)")
            out.append(VerticalLimit(lim.value_m + shift, "amsl"))
        else:
            out.append(limit_from(value, unit, r, f"{where}: {key}"))
    return out[0], out[1]


def _rings(v: dict[str, Any], where: str, split_holes: Any) -> list[Any]:
    hp = v.get("horizontalProjection")
    if not isinstance(hp, dict):
        raise MapError(f"{where}: horizontalProjection must be an object, got {hp!r}")
    kind = hp.get("type")
    if kind == "Circle":
        c, r = hp.get("center"), _number(hp, "radius", f"{where}: horizontalProjection")
        if not (isinstance(c, list) and len(c) >= 2) or r is None:
            raise MapError(f"{where}: a Circle needs center [lon, lat] and radius, got {hp!r}")
        radius_m = r * (0.3048 if v.get("uomDimensions") == "FT" else 1.0)
        ring = circle_ring(float(c[1]), float(c[0]), radius_m, f"{where}: horizontalProjection")
        return [[[lon, lat] for lat, lon in ring]]
    if kind == "Polygon":
        rings = hp.get("coordinates")
        if not isinstance(rings, list) or not rings:
            raise MapError(f"{where}: Polygon coordinates must be a non-empty list of rings")
        return split_holes(rings, where) if len(rings) > 1 else [rings[0]]
    raise MapError(f"{where}: horizontalProjection type must be 'Polygon' or 'Circle', got {kind!r}")
