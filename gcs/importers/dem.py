"""Terrain from DEM files: GeoTIFF (or any raster GDAL reads) in any CRS, and SRTM ``.hgt`` /
``.hgt.zip`` tiles, mosaicked and resampled onto the map frame's grid.

`terrain_from_dems(paths, frame, box, spacing_m)`: every grid node of the box (see
`shared.maps.terrain.resample_to_grid`, two passes) is converted from WGS84 to each file's CRS
(`rasterio.warp.transform`, PROJ: datum shifts included, e.g. CH1903 -> WGS84 for the Swiss LV03
grid) and sampled bilinearly between the four surrounding pixel centres (GDAL's pixel-is-area
convention: pixel (row, col) has its centre at ``transform * (col + 0.5, row + 0.5)``). Files are
tried in the order given: a node takes the first file whose four pixels are all valid (inside
the raster, up to half a pixel beyond the outer centres, and not nodata / NaN), so the first
file wins where files overlap. Nodes no file covers are an error naming the files and the
uncovered extent. Only the window of each raster the box needs is read.

Values are taken as metres above mean sea level (Copernicus GLO-30/90: EGM2008; SRTM: EGM96;
national grids: their own levelling datum, e.g. Swiss LN02): the differences between these
vertical datums are below a metre in Europe and are neglected. A raster whose band declares
its unit as feet is converted; other units are refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.geo import LocalFrame
from shared.maps.errors import MapError
from shared.maps.terrain import (Box, Terrain, bilinear_rc, read_hgt, resample_to_grid,
                                 validate_box)

__all__ = ["DemSource", "open_dem", "terrain_from_dems"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

_FEET = {"ft", "foot", "feet", "us survey foot", "us-ft", "ft_us"}
_METRES = {"", "m", "metre", "metres", "meter", "meters"}
#: Largest window read from one raster (pixels); a box needing more is refused.
_MAX_WINDOW_PIXELS = 200_000_000


@dataclass(frozen=True)
class DemSource:
    """One DEM file ready for sampling: ``name`` (the file name), ``kind`` ("geotiff" or "hgt"),
    ``crs`` (text), ``bounds_deg`` (S, W, N, E) of its extent in WGS84 and ``sample`` (a
    `shared.maps.terrain.LatLonSampler`); ``voids_filled`` counts filled SRTM voids."""

    path: Path
    kind: str
    crs: str
    bounds_deg: Box
    sample: Any
    voids_filled: int = 0

    def describe(self) -> dict[str, Any]:
        """A JSON-ready provenance record (file, kind, CRS, WGS84 bounds)."""
        return {"file": self.path.name, "kind": self.kind, "crs": self.crs,
                "bounds_deg": [round(v, 7) for v in self.bounds_deg]}


def open_dem(path: str | Path, box: Box) -> DemSource:
    """Open one DEM file for the part of ``box`` it covers (errors name the file)."""
    p = Path(path)
    name = p.name.lower()
    if name.endswith(".hgt") or name.endswith(".hgt.zip"):
        tile = read_hgt(p)
        return DemSource(p, "hgt", "EPSG:4326", tile.bounds_deg, tile.sample, tile.voids_filled)
    if not p.is_file():
        raise MapError(f"{p}: DEM file not found")
    return _open_raster(p, box)


def _open_raster(p: Path, box: Box) -> DemSource:
    import rasterio
    from rasterio.errors import RasterioIOError
    from rasterio.warp import transform, transform_bounds
    from rasterio.windows import Window

    try:
        src = rasterio.open(p)
    except RasterioIOError as exc:
        raise MapError(f"{p}: not a raster GDAL can read ({exc})") from None
    with src:
        if src.crs is None:
            raise MapError(f"{p}: the raster has no coordinate reference system (CRS); "
                           "georeference it first (e.g. gdal_edit.py -a_srs EPSG:...)")
        if src.count < 1:
            raise MapError(f"{p}: the raster has no band")
        scale = _unit_scale(p, (src.units or (None,))[0])
        crs = src.crs
        crs_text = crs.to_string()
        try:
            w, s, e, n = transform_bounds(crs, "EPSG:4326", *src.bounds, densify_pts=21)
        except Exception as exc:                  # PROJ errors have no common base class
            raise MapError(f"{p}: cannot convert its extent from {crs_text} to WGS84 ({exc})") from None
        inv = ~src.transform
        height, width = src.height, src.width
        nodata = src.nodata
        # The pixels the box needs: its outline (densified) in the file's CRS, then pixel space.
        bs, bw, bn, be = validate_box(box)
        t = np.linspace(0.0, 1.0, 33)
        ring_lat = np.concatenate([np.full(33, bs), bs + (bn - bs) * t, np.full(33, bn),
                                   bn - (bn - bs) * t])
        ring_lon = np.concatenate([bw + (be - bw) * t, np.full(33, be), be - (be - bw) * t,
                                   np.full(33, bw)])
        col, row = _pixel_coords(crs, inv, ring_lat, ring_lon, transform)
        c0 = max(int(math.floor(np.nanmin(col))) - 2, 0)
        c1 = min(int(math.ceil(np.nanmax(col))) + 3, width)
        r0 = max(int(math.floor(np.nanmin(row))) - 2, 0)
        r1 = min(int(math.ceil(np.nanmax(row))) + 3, height)
        if c1 <= c0 or r1 <= r0:
            window = None
            data = np.zeros((0, 0))
        else:
            if (c1 - c0) * (r1 - r0) > _MAX_WINDOW_PIXELS:
                raise MapError(f"{p}: the box needs {(c1 - c0) * (r1 - r0)} pixels of this raster, "
                               f"more than {_MAX_WINDOW_PIXELS}; use a coarser DEM or a smaller box")
            window = Window(c0, r0, c1 - c0, r1 - r0)
            data = src.read(1, window=window, masked=False).astype(np.float64)
        valid = np.isfinite(data)
        if nodata is not None and not math.isnan(nodata):
            valid &= data != nodata
        data = np.where(valid, data * scale, np.nan)

    def sample(lat_deg: FloatArray, lon_deg: FloatArray) -> tuple[FloatArray, BoolArray]:
        if window is None:
            return np.zeros(lat_deg.shape), np.zeros(lat_deg.shape, dtype=bool)
        cc, rr = _pixel_coords(crs, inv, lat_deg, lon_deg, transform)
        # Window rows / columns with pixel centres at integers; half a pixel of room where the
        # window edge is the raster's (the pixel's area covers it), none inside the raster.
        room = tuple(0.5 if edge else 0.0 for edge in (r0 == 0, r1 == height, c0 == 0, c1 == width))
        return bilinear_rc(data, rr - r0 - 0.5, cc - c0 - 0.5, room)  # type: ignore[arg-type]

    return DemSource(p, "geotiff", crs_text, (s, w, n, e), sample)


def _unit_scale(p: Path, unit: str | None) -> float:
    u = (unit or "").strip().lower()
    if u in _METRES:
        return 1.0
    if u in _FEET:
        return 0.3048 if "us" not in u else 1200.0 / 3937.0
    raise MapError(f"{p}: band 1 unit {unit!r} is neither metres nor feet")


def _pixel_coords(crs: Any, inv: Any, lat_deg: FloatArray, lon_deg: FloatArray,
                  transform: Any) -> tuple[FloatArray, FloatArray]:
    """(col, row) fractional pixel coordinates (pixel corners at integers) of WGS84 points."""
    xs, ys = transform("EPSG:4326", crs, np.asarray(lon_deg, float).ravel(),
                       np.asarray(lat_deg, float).ravel())
    x, y = np.asarray(xs, float), np.asarray(ys, float)
    a, b, c, d, e, f = inv.a, inv.b, inv.c, inv.d, inv.e, inv.f
    return a * x + b * y + c, d * x + e * y + f


def terrain_from_dems(paths: list[Path], frame: LocalFrame, box: Box,
                      spacing_m: float) -> tuple[Terrain, list[DemSource]]:
    """The mosaic of ``paths`` (first file wins) resampled onto the map grid (module docstring);
    returns the terrain and the opened sources (for provenance)."""
    if not paths:
        raise MapError("--dem: give at least one DEM file")
    box = validate_box(box, "--box")
    sources = [open_dem(p, box) for p in paths]

    def sampler(lat_deg: FloatArray, lon_deg: FloatArray) -> tuple[FloatArray, BoolArray]:
        elev = np.zeros(lat_deg.shape)
        covered = np.zeros(lat_deg.shape, dtype=bool)
        for src in sources:
            todo = np.flatnonzero(~covered)
            if todo.size == 0:
                break
            z, ok = src.sample(lat_deg[todo], lon_deg[todo])
            elev[todo[ok]] = z[ok]
            covered[todo[ok]] = True
        return elev, covered

    names = ",".join(s.path.name for s in sources)
    x, y, elev = resample_to_grid(frame, box, spacing_m, sampler, f"DEM {names}")
    kinds = {s.kind for s in sources}
    prefix = "srtm" if kinds == {"hgt"} else "dem"
    terrain = Terrain(x_m=x, y_m=y, elev_m=elev, source=f"{prefix}:{names}",
                      voids_filled=sum(s.voids_filled for s in sources))
    return terrain, sources
