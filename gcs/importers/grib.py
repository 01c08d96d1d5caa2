"""Wind from GRIB2 forecasts (GFS, ECMWF, ...) onto the 4D wind grid of eq. (3.9).

Read with the ecCodes Python bindings (the ``eccodeslib`` wheel carries the C library), chosen
over cfgrib + xarray: the per-message keys (level type, valid time, grid, scanning) are what this
reader must check, and a dataset layer would hide them behind its own merging rules.

What is read: every message with ``typeOfLevel = isobaricInhPa`` and ``shortName`` ``u``, ``v``
(m/s; on a regular lat/lon grid the components are east / north whether or not they are
grid-relative) and ``gh`` (geopotential height, gpm), from one or many files (one or many
forecast steps). Other fields are skipped. Grids must be ``regular_ll`` and identical in every
file; each (variable, level, valid time) must come once. Only the nodes around the map box are
kept (the bracketing nodes and one more ring where the grid has it).

How it becomes a `WindMap` (map frame, z AMSL, mission seconds):

* altitude: geopotential height H [gpm] -> geometric height above mean sea level
  z = R H / (R - H) with R = 6 356 766 m (WMO / ISA effective Earth radius, g0 = 9.80665 m/s^2);
  neglected: the latitude dependence of gravity (<= 0.3 % of H) and the difference between the
  model's mean sea level and the geoid used by the terrain (metres). The vertical wind (``w``,
  Pa/s) is not read: ``up`` is 0, as in the thesis's horizontal wind map (3.3.1);
* vertical: in every grid column, u and v are interpolated linearly in z onto levels every
  ``dz_m`` (default 100 m) from below the lowest terrain / pressure level to ``top_m`` (default
  the highest level, at most 20 km); below the lowest pressure level the lowest level's wind is
  used (the grid "extended into the ground", eq. 3.1);
* horizontal: bilinear in latitude / longitude between the GRIB columns at map-frame nodes
  every ``spacing_m`` (default a quarter of the GRIB spacing, 1-25 km) on multiples of it from
  the origin, covering the terrain grid; the map frame's north differs from the local north by
  the meridian convergence (0.2 deg at 20 km, 50 N), neglected;
* time: valid time - launch UTC = mission seconds ``t_s``; the launch must lie within the
  forecast's valid times widened by ``time_tolerance_s`` (default 5400 s, half the 3-hourly
  output step of GFS / ECMWF); a single step gives a wind constant in time.

Errors (`MapError`, naming the file, the message and the key): not GRIB, no u/v/gh on pressure
levels, an unsupported grid, mixed grids, a duplicate field, a time missing a variable, a box the
grid does not cover, a launch outside the valid times.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.geo import LocalFrame
from shared.maps.errors import MapError
from shared.maps.terrain import Box, bilinear_rc, validate_box
from shared.maps.wind import WindMap
from shared.utc import format_utc

__all__ = ["EARTH_RADIUS_GPM_M", "GribField", "geometric_from_geopotential_m", "read_isobaric",
           "wind_from_gribs"]

FloatArray = NDArray[np.float64]

#: WMO / ISA effective Earth radius for geopotential -> geometric height (ICAO Doc 7488).
EARTH_RADIUS_GPM_M = 6_356_766.0
_VARS = ("u", "v", "gh")
_MAX_FILE_BYTES = 4 << 30
_MAX_MESSAGES = 200_000
_MAX_TOP_M = 20_000.0


def geometric_from_geopotential_m(h_gpm: Any) -> FloatArray:
    """Geometric height [m] of geopotential height ``h_gpm`` [gpm]: z = R H / (R - H)."""
    h = np.asarray(h_gpm, dtype=np.float64)
    out: FloatArray = EARTH_RADIUS_GPM_M * h / (EARTH_RADIUS_GPM_M - h)
    return out


@dataclass(frozen=True)
class GribField:
    """One variable on one pressure level at one valid time, cropped around the box:
    ``values[j, i]`` at ``lat_deg[j]`` (increasing), ``lon_deg[i]`` (increasing, in the box's
    longitude range, may pass 180)."""

    path: Path
    message: int
    short_name: str
    level_hpa: float
    valid_utc: datetime
    lat_deg: FloatArray
    lon_deg: FloatArray
    values: FloatArray


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_isobaric(path: str | Path, box: Box) -> list[GribField]:
    """The u / v / gh pressure-level fields of one GRIB file, cropped around ``box``."""
    import eccodes as ec

    p = Path(path)
    try:
        size = p.stat().st_size
    except OSError as exc:
        raise MapError(f"{p}: cannot read GRIB file: {exc}") from None
    if size > _MAX_FILE_BYTES:
        raise MapError(f"{p}: {size} bytes is more than the {_MAX_FILE_BYTES} a GRIB file may have")
    box = validate_box(box, "--box")
    fields: list[GribField] = []
    ec.codes_grib_multi_support_on()      # u and v may be two fields of one GRIB2 message
    n = 0
    with p.open("rb") as f:
        while True:
            try:
                h = ec.codes_grib_new_from_file(f)
            except ec.GribInternalError as exc:
                raise MapError(f"{p}: message {n + 1} is not readable GRIB ({exc})") from None
            if h is None:
                break
            n += 1
            if n > _MAX_MESSAGES:
                raise MapError(f"{p}: more than {_MAX_MESSAGES} GRIB messages")
            try:
                field = _field(ec, h, p, n, box)
            finally:
                ec.codes_release(h)
            if field is not None:
                fields.append(field)
    if n == 0:
        raise MapError(f"{p}: no GRIB message found (not a GRIB file?)")
    if not fields:
        raise MapError(f"{p}: none of its {n} messages is u, v or gh on isobaric levels "
                       "(typeOfLevel isobaricInhPa)")
    return fields


def _field(ec: Any, h: Any, p: Path, n: int, box: Box) -> GribField | None:
    def get(key: str) -> Any:
        try:
            return ec.codes_get(h, key)
        except ec.KeyValueNotFoundError:
            raise MapError(f"{p}: message {n} has no key {key!r}") from None

    if get("typeOfLevel") != "isobaricInhPa" or get("shortName") not in _VARS:
        return None
    name = str(get("shortName"))
    where = f"{p}: message {n} ({name} at {get('level')} hPa)"
    grid = get("gridType")
    if grid != "regular_ll":
        raise MapError(f"{where}: gridType {grid!r} is not supported (regular_ll only)")
    ni, nj = int(get("Ni")), int(get("Nj"))
    lat1, lat2 = float(get("latitudeOfFirstGridPointInDegrees")), float(get("latitudeOfLastGridPointInDegrees"))
    lon1 = float(get("longitudeOfFirstGridPointInDegrees"))
    dlon = float(get("iDirectionIncrementInDegrees"))
    if ni < 2 or nj < 2 or not dlon > 0:
        raise MapError(f"{where}: degenerate grid Ni {ni}, Nj {nj}, increment {dlon}")
    values = np.asarray(ec.codes_get_values(h), dtype=np.float64)
    if values.size != ni * nj:
        raise MapError(f"{where}: {values.size} values for a {ni} x {nj} grid")
    if get("bitmapPresent"):
        missing = float(get("missingValue"))
        values = np.where(values == missing, np.nan, values)
    a = values.reshape(ni, nj).T if get("jPointsAreConsecutive") else values.reshape(nj, ni)
    lat = np.linspace(lat1, lat2, nj)
    sign = -1.0 if get("iScansNegatively") else 1.0
    lon = lon1 + sign * dlon * np.arange(ni)
    if lat[0] > lat[-1]:
        lat, a = lat[::-1], a[::-1]
    if sign < 0:
        lon, a = lon[::-1], a[:, ::-1]
    lat_c, lon_c, a = _crop(lat, lon, a, box, abs(ni * dlon - 360.0) < 1e-6 * 360.0, where)
    date, hhmm = int(get("validityDate")), int(get("validityTime"))
    try:
        valid = datetime(date // 10000, date // 100 % 100, date % 100, hhmm // 100, hhmm % 100,
                         tzinfo=timezone.utc)
    except ValueError:
        raise MapError(f"{where}: validityDate {date} / validityTime {hhmm} is not a time") from None
    level = float(get("level"))
    return GribField(p, n, name, level, valid, lat_c, lon_c, a)


def _crop(lat: FloatArray, lon: FloatArray, a: FloatArray, box: Box, global_lon: bool,
          where: str) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The nodes bracketing the box plus one ring where available; error when not covered."""
    s, w, n, e = box
    if not (lat[0] <= s and lat[-1] >= n):
        raise MapError(f"{where}: the grid's latitudes {lat[0]:g}..{lat[-1]:g} do not cover the "
                       f"box {s:g}..{n:g} N (no overlap with the map)")
    j0 = max(int(np.searchsorted(lat, s, side="right")) - 2, 0)
    j1 = min(int(np.searchsorted(lat, n, side="left")) + 2, len(lat))
    # Longitudes brought into [w - 180, w + 180), the box's own range, then sorted.
    shifted = (lon - w + 180.0) % 360.0 + w - 180.0
    order = np.argsort(shifted, kind="stable")
    lon_s = shifted[order]
    a = a[:, order]
    if global_lon:      # wrap: repeat the first column one turn later for the seam
        lon_s = np.append(lon_s, lon_s[0] + 360.0)
        a = np.concatenate([a, a[:, :1]], axis=1)
    if not (lon_s[0] <= w and lon_s[-1] >= e):
        raise MapError(f"{where}: the grid's longitudes {lon_s[0]:g}..{lon_s[-1]:g} do not cover "
                       f"the box {w:g}..{e:g} E (no overlap with the map)")
    i0 = max(int(np.searchsorted(lon_s, w, side="right")) - 2, 0)
    i1 = min(int(np.searchsorted(lon_s, e, side="left")) + 2, len(lon_s))
    return lat[j0:j1].copy(), lon_s[i0:i1].copy(), np.ascontiguousarray(a[j0:j1, i0:i1])


def _assemble(fields: list[GribField]) -> tuple[list[datetime], FloatArray, dict[str, FloatArray],
                                                   FloatArray, FloatArray]:
    """(valid times, levels hPa (descending pressure = ascending height), {var: (nt, nl, nj,
    ni)}, lat, lon); errors name the files."""
    ref = fields[0]
    index: dict[tuple[str, float, datetime], GribField] = {}
    for f in fields:
        if f.lat_deg.shape != ref.lat_deg.shape or f.lon_deg.shape != ref.lon_deg.shape or \
                not (np.allclose(f.lat_deg, ref.lat_deg) and np.allclose(f.lon_deg, ref.lon_deg)):
            raise MapError(f"{f.path}: message {f.message} ({f.short_name}) is on a different grid "
                           f"from {ref.path} message {ref.message}; use one grid")
        key = (f.short_name, f.level_hpa, f.valid_utc)
        if key in index:
            o = index[key]
            raise MapError(f"{f.path}: message {f.message}: {f.short_name} at {f.level_hpa:g} hPa "
                           f"valid {format_utc(f.valid_utc)} is also in {o.path} message {o.message}")
        index[key] = f
    times = sorted({k[2] for k in index})
    levels = None
    for t in times:
        for v in _VARS:
            lv = {k[1] for k in index if k[0] == v and k[2] == t}
            if not lv:
                raise MapError(f"{ref.path}: no {v!r} on isobaric levels valid "
                               f"{format_utc(t)} (have u, v and gh for every time?)")
            levels = lv if levels is None else levels & lv
    assert levels is not None
    if len(levels) < 2:
        raise MapError(f"{ref.path}: u, v and gh share {len(levels)} pressure level(s); need >= 2")
    lev = np.array(sorted(levels, reverse=True), dtype=np.float64)     # 1000 hPa first
    cube = {v: np.stack([np.stack([index[(v, lv, t)].values for lv in lev]) for t in times])
            for v in _VARS}
    for v, c in cube.items():
        bad = ~np.isfinite(c)
        if bad.any():
            it, il = (int(i) for i in np.argwhere(bad)[0][:2])
            f = index[(v, float(lev[il]), times[it])]
            raise MapError(f"{f.path}: message {f.message}: {v} at {lev[il]:g} hPa has missing "
                           "values around the box")
    return times, lev, cube, ref.lat_deg, ref.lon_deg


def wind_from_gribs(paths: list[Path], frame: LocalFrame, box: Box,
                    bounds_m: tuple[float, float, float, float], launch_utc: datetime, *,
                    ground_min_m: float = 0.0, dz_m: float = 100.0, top_m: float | None = None,
                    spacing_m: float | None = None,
                    time_tolerance_s: float = 5400.0) -> tuple[WindMap, dict[str, Any]]:
    """The `WindMap` of the forecasts in ``paths`` over the terrain grid ``bounds_m`` (x0, x1,
    y0, y1), mission time 0 = ``launch_utc`` (module docstring), and its provenance record."""
    if not paths:
        raise MapError("--wind-grib: give at least one GRIB2 file")
    if launch_utc.tzinfo is None:
        raise MapError("--launch-utc: needs a UTC time")
    for name, v in (("dz_m", dz_m), ("time_tolerance_s", time_tolerance_s)):
        if not (math.isfinite(v) and v > 0):
            raise MapError(f"wind {name} must be a positive number, got {v!r}")
    fields = [f for p in paths for f in read_isobaric(p, box)]
    times, lev, cube, lat, lon = _assemble(fields)
    first, last = times[0], times[-1]
    tol = timedelta(seconds=time_tolerance_s)
    if not (first - tol <= launch_utc <= last + tol):
        raise MapError(f"--launch-utc {format_utc(launch_utc)} is outside the forecast valid times "
                       f"{format_utc(first)} .. {format_utc(last)} (+-{time_tolerance_s:g} s) of "
                       f"{', '.join(str(p) for p in paths)}")
    z_levels = geometric_from_geopotential_m(cube["gh"])       # (nt, nl, nj, ni), AMSL metres
    z_top = float(np.max(z_levels[:, -1]))
    top = min(z_top, _MAX_TOP_M) if top_m is None else float(top_m)
    lo = min(float(np.min(z_levels[:, 0])), ground_min_m)
    z_axis = dz_m * np.arange(math.floor(lo / dz_m), math.ceil(top / dz_m) + 1)
    if z_axis.size < 2:
        raise MapError(f"wind top {top:g} m is not above the lowest level {lo:g} m")
    # Vertical: per column, u/v linear in z (clamped below the lowest / above the top level).
    nt, nl, nj, ni = z_levels.shape
    cols_z = np.moveaxis(z_levels, 1, -1).reshape(-1, nl)
    uv = [np.moveaxis(cube[v], 1, -1).reshape(-1, nl) for v in ("u", "v")]
    order_ok = np.all(np.diff(cols_z, axis=1) > 0)
    if not order_ok:
        raise MapError(f"{paths[0]}: geopotential heights do not increase with height in some "
                       "column (corrupt gh field?)")
    prof = np.empty((2, cols_z.shape[0], z_axis.size))
    for k in range(cols_z.shape[0]):
        for c in range(2):
            prof[c, k] = np.interp(z_axis, cols_z[k], uv[c][k])
    prof = prof.reshape(2, nt, nj, ni, z_axis.size)
    # Horizontal: bilinear in lat/lon at the map nodes.
    x0, x1, y0, y1 = bounds_m
    dlat_m = float(lat[1] - lat[0]) * 111_000.0
    dlon_m = float(lon[1] - lon[0]) * 111_000.0 * math.cos(math.radians(frame.lat0_deg))
    sp = float(spacing_m) if spacing_m is not None else min(max(min(dlat_m, dlon_m) / 4.0, 1000.0),
                                                              25_000.0)
    xs = sp * np.arange(math.floor(x0 / sp), math.ceil(x1 / sp) + 1)
    ys = sp * np.arange(math.floor(y0 / sp), math.ceil(y1 / sp) + 1)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    nlat, nlon, _ = frame.lla_from_map(np.stack([gx.ravel(), gy.ravel(),
                                                 np.full(gx.size, frame.alt0_m)], axis=1))
    r = np.interp(nlat, lat, np.arange(len(lat)))
    c = np.interp((nlon - lon[0]) % 360.0 + lon[0], lon, np.arange(len(lon)))
    wind = np.zeros((xs.size, ys.size, z_axis.size, nt, 3))
    big = (np.inf,) * 4                                  # nodes past the crop: its edge values
    for it in range(nt):
        for comp in range(2):
            for kz in range(z_axis.size):
                vals, _ = bilinear_rc(prof[comp, it, :, :, kz], r, c, big)  # type: ignore[arg-type]
                wind[:, :, kz, it, comp] = vals.reshape(gx.shape)
    t_s = np.array([(t - launch_utc).total_seconds() for t in times])
    names = ",".join(p.name for p in paths)
    wm = WindMap(xs, ys, z_axis, t_s, wind,
                 source=f"grib:{names} valid {format_utc(first)}..{format_utc(last)}")
    provenance = {
        "files": [{"file": p.name, "sha256": _sha256(p)} for p in paths],
        "kind": "grib2", "variables": list(_VARS), "levels_hpa": [float(v) for v in lev],
        "valid_utc": [format_utc(t) for t in times],
        "grid_deg": {"lat": [float(lat[0]), float(lat[-1])], "lon": [float(lon[0]), float(lon[-1])],
                     "dlat": float(lat[1] - lat[0]), "dlon": float(lon[1] - lon[0])},
        "coverage_utc": [format_utc(first - tol), format_utc(last + tol)],
        "z_m": [float(z_axis[0]), float(z_axis[-1]), float(dz_m)], "spacing_m": sp,
    }
    return wm, provenance
