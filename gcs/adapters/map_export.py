"""A map bundle as files a GIS opens (QGIS, GDAL): GeoJSON of its vector layers and a GeoTIFF of
its terrain.

GeoJSON (RFC 7946, ``[lon, lat]`` WGS84): one Polygon feature per no-fly zone with the
properties `shared.maps.Airspace.from_geojson` reads back (``id``, ``name``, ``floor_m`` /
``ceiling_m``, ``floor_ref`` / ``ceiling_ref`` for ground-referenced limits) plus ``limits``
(text) and the AMSL envelope, a ``map_box`` Polygon, and an ``origin`` Point with the bundle id,
the terrain source and ``synthetic_terrain``.

GeoTIFF: the terrain is kept on the map frame's tangent-plane grid, which no EPSG code
describes, so it is resampled (bilinear, eq. 3.3, through `Terrain.elevation_m` at each pixel
centre's map position) onto a regular latitude / longitude grid in EPSG:4326 covering the box,
with about the terrain's spacing; float32 metres AMSL, nodata NaN outside the terrain grid,
deflate-compressed. Tags record the bundle id, the terrain source and whether it is synthetic.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from shared.files import atomic_write
from shared.maps.bundle import MapBundle

__all__ = ["bundle_geojson", "write_bundle_geojson", "write_bundle_geotiff"]


def bundle_geojson(bundle: MapBundle) -> dict[str, Any]:
    """The GeoJSON FeatureCollection of the bundle (module docstring)."""
    feats: list[dict[str, Any]] = []
    if bundle.airspace is not None:
        doc = bundle.airspace.to_geojson_dict(bundle.frame)
        for f, z in zip(doc["features"], bundle.airspace.zones):
            f["properties"].update(layer="no_fly_zone", limits=z.limit_text(),
                                   floor_envelope_amsl_m=z.floor_m,
                                   ceiling_envelope_amsl_m=z.ceiling_m)
            feats.append(f)
    s, w, n, e = bundle.box
    feats.append({"type": "Feature", "id": "map_box",
                  "properties": {"layer": "map_box", "bundle_id": bundle.bundle_id},
                  "geometry": {"type": "Polygon",
                               "coordinates": [[[w, s], [e, s], [e, n], [w, n], [w, s]]]}})
    fr = bundle.frame
    feats.append({"type": "Feature", "id": "origin",
                  "properties": {"layer": "origin", "bundle_id": bundle.bundle_id,
                                 "alt_amsl_m": fr.alt0_m, "terrain_source": bundle.terrain.source,
                                 "synthetic_terrain": bundle.synthetic_terrain,
                                 "wind_t0_utc": bundle.wind_t0_utc},
                  "geometry": {"type": "Point", "coordinates": [fr.lon0_deg, fr.lat0_deg]}})
    return {"type": "FeatureCollection", "features": feats}


def write_bundle_geojson(bundle: MapBundle, path: str | Path) -> Path:
    """Write `bundle_geojson` atomically; returns the path."""
    text = json.dumps(bundle_geojson(bundle), indent=1, allow_nan=False)
    return atomic_write(path, (text + "\n").encode("utf-8"))


def write_bundle_geotiff(bundle: MapBundle, path: str | Path) -> Path:
    """Write the terrain as an EPSG:4326 GeoTIFF (module docstring); returns the path."""
    import rasterio
    from rasterio.transform import from_origin

    t = bundle.terrain
    s, w, n, e = bundle.box
    dx, dy = t.spacing_m
    dlat = dy / 111_320.0
    dlon = dx / (111_320.0 * math.cos(math.radians(0.5 * (s + n))))
    ny = max(int(math.ceil((n - s) / dlat)), 2)
    nx = max(int(math.ceil((e - w) / dlon)), 2)
    dlat, dlon = (n - s) / ny, (e - w) / nx
    lat = n - dlat * (np.arange(ny) + 0.5)            # row 0 = north, pixel centres
    lon = w + dlon * (np.arange(nx) + 0.5)
    glon, glat = np.meshgrid(lon, lat)
    pos = bundle.frame.map_from_lla(glat.ravel(), glon.ravel(), np.full(glat.size, bundle.frame.alt0_m))
    pos[:, 2] = np.nan_to_num(t.elevation_m(pos[:, 0], pos[:, 1]), nan=bundle.frame.alt0_m)
    pos = bundle.frame.map_from_lla(glat.ravel(), glon.ravel(), pos[:, 2])  # at the ground
    elev = t.elevation_m(pos[:, 0], pos[:, 1]).reshape(ny, nx).astype(np.float32)
    out = Path(path)
    tmp = out.with_name(f".{out.name}.tmp")
    profile = {"driver": "GTiff", "width": nx, "height": ny, "count": 1, "dtype": "float32",
               "crs": "EPSG:4326", "transform": from_origin(w, n, dlon, dlat), "nodata": np.nan,
               "compress": "deflate", "tiled": False}
    with rasterio.open(tmp, "w", **profile) as dst:
        dst.write(elev, 1)
        dst.update_tags(bundle_id=bundle.bundle_id, terrain_source=t.source,
                        synthetic_terrain=str(bundle.synthetic_terrain).lower(),
                        units="metres AMSL")
        dst.set_band_unit(1, "metre")
    tmp.replace(out)
    return out
