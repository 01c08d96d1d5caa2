"""One entry point for airspace files: OpenAir (``.txt``, ``.openair``, ``.air``), ED-269 JSON and
GeoJSON (``.json`` / ``.geojson``, told apart by their content), merged into one `Airspace`.

Zone ids must be unique across files (a repeated id names both files). `read_airspace_files`
returns the zones and the warnings the readers gave (skipped features, WGS84 heights).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from shared.bounded import BoundedInputError, load_json, read_limited
from shared.maps.airspace import NoFlyZone
from shared.maps.errors import MapError

__all__ = ["airspace_format", "read_airspace_files"]

_OPENAIR = (".txt", ".openair", ".air")
_JSON = (".json", ".geojson")
_SNIFF_BYTES = 1 << 20


def airspace_format(path: Path) -> str:
    """``"openair"``, ``"ed269"`` or ``"geojson"`` for a file (by extension, then content)."""
    suffix = path.suffix.lower()
    if suffix in _OPENAIR:
        return "openair"
    if suffix not in _JSON:
        raise MapError(f"{path}: unknown airspace format {suffix!r} (OpenAir .txt/.openair, "
                       "ED-269 .json, GeoJSON .geojson/.json)")
    from gcs.importers.ed269 import ED269_LIMITS, is_ed269
    try:      # bounded (size, depth, numbers, duplicate keys); the format's reader reports any error
        doc = load_json(read_limited(path, ED269_LIMITS.max_bytes), ED269_LIMITS, str(path))
    except (OSError, BoundedInputError):
        return "geojson"                  # the GeoJSON reader reports the error itself
    if isinstance(doc, dict) and doc.get("type") == "FeatureCollection":
        return "geojson"
    return "ed269" if is_ed269(doc) else "geojson"


def read_airspace_files(paths: list[Path], frame: Any, terrain: Any, reach_m: float,
                        skip_outside: bool = False) -> tuple[list[NoFlyZone], list[str]]:
    """Zones of every file (module docstring), each file's zones checked against the terrain
    grid (`gcs.importers.checks.check_zones_in_box`), and the readers' warnings."""
    from gcs.importers.checks import check_zones_in_box
    from gcs.importers.ed269 import read_ed269
    from gcs.importers.geojson import read_geojson
    from gcs.importers.openair import read_openair

    zones: list[NoFlyZone] = []
    warnings: list[str] = []
    origin: dict[str, Path] = {}
    for p in paths:
        kind = airspace_format(Path(p))
        if kind == "openair":
            got = read_openair(p, frame, terrain, reach_m, warnings)
        elif kind == "ed269":
            got = read_ed269(p, frame, terrain, reach_m, warnings)
        else:
            got = read_geojson(p, frame, terrain, reach_m, warnings)
        got = check_zones_in_box(got, frame, terrain.bounds_m, str(p), skip_outside, warnings)
        for z in got:
            if z.id in origin:
                raise MapError(f"{p}: no-fly zone id {z.id!r} is also in {origin[z.id]}")
            origin[z.id] = Path(p)
        zones.extend(got)
    return zones, warnings
