"""The 2.5D terrain map (dissertation ch. 3.2, eqs. 3.2-3.8) and the SRTM reader that fills it.

`Terrain` is the discrete elevation grid M_t^D of eq. (3.2) on a regular map-frame grid
(``x_m`` east, ``y_m`` north, metres from the map origin; ``elev_m[j, i]`` is the elevation AMSL at
``(x_m[i], y_m[j])``, float32) and the continuous map M_t^C of eq. (3.3) by bilinear (default,
C0) or nearest-neighbour interpolation. ``is_free`` is the collision operator of eq. (3.8):
free iff ``w_z > M_t^C(w_x, w_y) + margin``. Points outside the grid or with a NaN coordinate are
**not free** and their elevation / clearance is NaN.

SRTM tiles (``.hgt``, or ``.hgt.zip`` holding one ``.hgt`` as distributed): big-endian int16
metres AMSL, ``n x n`` samples with n = 3601 (1 arc-second) or 1201 (3 arc-second), detected from
the size; row 0 is the north edge; the name (``N49E019.hgt``) is the south-west corner;
neighbouring tiles share their edge rows/columns. Void samples (-32768) are filled per tile by an
iterative mean of the valid 8-neighbours (a Jacobi sweep over the remaining voids, so the result
does not depend on any visiting order).

Resampling (`resample_to_grid`, used by `Terrain.from_srtm` and by the ground station's GeoTIFF
importer): the grid is the largest map-frame rectangle inside the lat/lon box, with nodes on
multiples of ``spacing_m`` from the origin. Each node's lat/lon is found with
`LocalFrame.lla_from_map` at the origin altitude, the source is sampled bilinearly there, then the
lat/lon is recomputed at the sampled elevation and sampled once more (the map frame's horizontal
position of a point depends slightly on its altitude: 3 m per km at 20 km). A node the source
does not cover is an error naming the uncovered part, and elevations outside
[`PLAUSIBLE_MIN_M`, `PLAUSIBLE_MAX_M`] (below the Dead Sea shore, above Everest: an undeclared
nodata value or a DEM in feet or centimetres) are refused (`check_plausible`).

Threading: `Terrain` is immutable (read-only arrays); queries are safe from any thread.
"""

from __future__ import annotations

import math
import re
import zipfile
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.geo import LocalFrame
from shared.maps.errors import MapError

__all__ = ["Box", "HgtTile", "PLAUSIBLE_MAX_M", "PLAUSIBLE_MIN_M", "Terrain", "check_plausible",
           "bilinear_rc", "fill_voids", "grid_axes_in_box", "hgt_bounds_deg", "read_hgt", "resample_to_grid", "srtm_tile_name",
           "validate_box"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
Box = tuple[float, float, float, float]          # (south, west, north, east) degrees

SRTM_VOID = -32768
_HGT_SIZES = {1201 * 1201 * 2: 1201, 3601 * 3601 * 2: 3601}
_HGT_NAME = re.compile(r"^([NS])(\d{2})([EW])(\d{3})\.hgt(\.zip)?$", re.IGNORECASE)
#: Elevations AMSL outside this range are not terrain of this planet (Dead Sea shore -430 m,
#: Everest 8849 m): an undeclared nodata value, or a DEM in feet / decimetres.
PLAUSIBLE_MIN_M = -450.0
PLAUSIBLE_MAX_M = 8900.0
_MAX_NODES = 25_000_000
_CHUNK = 16384                 # points per vectorised pass (see _chunks)
_EDGE_TOL = 1e-9               # cells


# --------------------------------------------------------------------------------------------
# SRTM tiles
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class HgtTile:
    """One SRTM tile: south-west corner ``lat_sw_deg``, ``lon_sw_deg`` and ``samples`` (n, n)
    elevations [m AMSL] with **row 0 = south** (flipped from the file), voids already filled."""

    path: Path
    lat_sw_deg: int
    lon_sw_deg: int
    samples_m: NDArray[np.float32]
    voids_filled: int

    @property
    def n(self) -> int:
        return int(self.samples_m.shape[0])

    @property
    def bounds_deg(self) -> Box:
        """(south, west, north, east) of the tile."""
        return (float(self.lat_sw_deg), float(self.lon_sw_deg), float(self.lat_sw_deg + 1),
                float(self.lon_sw_deg + 1))

    def sample(self, lat_deg: FloatArray, lon_deg: FloatArray) -> tuple[FloatArray, BoolArray]:
        """Bilinear elevation at WGS84 points and which of them the tile covers (a
        `LatLonSampler`)."""
        return _sample_latlon(self.samples_m, self.lat_sw_deg, self.lon_sw_deg, self.n - 1,
                              np.asarray(lat_deg, float), np.asarray(lon_deg, float))


def srtm_tile_name(lat_sw_deg: int, lon_sw_deg: int) -> str:
    """The SRTM file name of the tile whose south-west corner is (lat, lon), e.g. ``N49E019.hgt``."""
    ns = "N" if lat_sw_deg >= 0 else "S"
    ew = "E" if lon_sw_deg >= 0 else "W"
    return f"{ns}{abs(lat_sw_deg):02d}{ew}{abs(lon_sw_deg):03d}.hgt"


def hgt_bounds_deg(path: str | Path) -> Box:
    """(south, west, north, east) of the SRTM tile named by ``path`` (``N49E019.hgt[.zip]``)."""
    lat, lon = _parse_tile_name(Path(path))
    return float(lat), float(lon), float(lat + 1), float(lon + 1)


def _parse_tile_name(path: Path) -> tuple[int, int]:
    m = _HGT_NAME.match(path.name)
    if m is None:
        raise MapError(f"{path}: SRTM file name must look like N49E019.hgt or N49E019.hgt.zip, "
                       f"got {path.name!r}")
    lat = int(m.group(2)) * (1 if m.group(1).upper() == "N" else -1)
    lon = int(m.group(4)) * (1 if m.group(3).upper() == "E" else -1)
    if not (-90 <= lat < 90 and -180 <= lon < 180):
        raise MapError(f"{path}: SRTM tile corner out of range: lat {lat}, lon {lon}")
    return lat, lon


#: a tile needs at least this fraction of valid samples (else it is refused, not flattened)
MIN_VALID_FRACTION = 0.5
#: a void farther than this many samples from any valid one is refused (the fill is bounded)
MAX_FILL_SWEEPS = 256


def _any_neighbour(mask: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """True where at least one of the 8 neighbours is True (edges: neighbours inside only)."""
    out = np.zeros_like(mask)
    ny, nx = mask.shape
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if (dr, dc) != (0, 0):
                out[max(0, -dr):ny - max(0, dr), max(0, -dc):nx - max(0, dc)] |= \
                    mask[max(0, dr):ny - max(0, -dr), max(0, dc):nx - max(0, -dc)]
    return out


def fill_voids(samples: ArrayLike, void_value: float = SRTM_VOID,
               where: str = "elevation grid") -> tuple[NDArray[np.float32], int]:
    """Fill void samples by the iterative mean of their valid 8-neighbours.

    Returns ``(filled float32 copy, number of voids filled)``. Each sweep fills, simultaneously,
    every void that has at least one valid neighbour (from the values before the sweep), so the
    result is independent of the order. Only the voids next to the cells filled in the previous
    sweep are visited (the work is proportional to the voids, not to the tile times the sweeps).
    Raises `MapError` naming ``where`` if no sample is valid, if fewer than `MIN_VALID_FRACTION`
    are, or if a void lies more than `MAX_FILL_SWEEPS` samples from valid data.
    """
    a = np.asarray(samples)
    out = a.astype(np.float32)                     # a copy
    void = a == void_value
    n_void = int(np.count_nonzero(void))
    if n_void == 0:
        return out, 0
    if n_void == a.size:
        raise MapError(f"{where}: all {a.size} samples are voids ({void_value}), nothing to fill from")
    if a.size - n_void < MIN_VALID_FRACTION * a.size:
        raise MapError(f"{where}: only {a.size - n_void} of {a.size} samples are valid "
                       f"({(a.size - n_void) / a.size:.1%}); at least {MIN_VALID_FRACTION:.0%} are needed "
                       "(use a void-filled SRTM product)")
    ny, nx = a.shape
    valid = ~void
    rows, cols = np.nonzero(void & _any_neighbour(valid))
    offsets = [(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1) if (dr, dc) != (0, 0)]
    dr_all = np.array([o[0] for o in offsets])
    dc_all = np.array([o[1] for o in offsets])
    owner = np.empty(ny * nx, dtype=np.int64)      # de-duplicates the next frontier without sorting
    remaining, sweeps = n_void, 0
    while remaining:
        sweeps += 1
        if sweeps > MAX_FILL_SWEEPS:
            raise MapError(f"{where}: {remaining} voids lie more than {MAX_FILL_SWEEPS} samples from valid "
                           "data; refused (use a void-filled SRTM product)")
        total = np.zeros(rows.size, dtype=np.float64)
        count = np.zeros(rows.size, dtype=np.int64)
        for dr, dc in offsets:                      # 8 vectorised gathers per sweep
            r = rows + dr
            c = cols + dc
            inside = (r >= 0) & (r < ny) & (c >= 0) & (c < nx)
            rc = np.clip(r, 0, ny - 1)
            cc = np.clip(c, 0, nx - 1)
            ok = inside & valid[rc, cc]
            total += np.where(ok, out[rc, cc], 0.0)
            count += ok
        done = count > 0
        if not done.any():                          # cannot happen with >= 1 valid sample
            raise MapError(f"{where}: void filling made no progress with {remaining} voids left")
        fr, fc = rows[done], cols[done]
        out[fr, fc] = (total[done] / count[done]).astype(np.float32)
        valid[fr, fc] = True
        remaining -= fr.size
        if remaining == 0:
            break
        if remaining <= 8 * fr.size:                # few voids left: visit them all (as many sweeps do)
            rows, cols = np.nonzero(~valid)
            continue
        r = (fr[:, None] + dr_all).ravel()          # else only the voids next to what was just filled
        c = (fc[:, None] + dc_all).ravel()
        keep = (r >= 0) & (r < ny) & (c >= 0) & (c < nx)
        r, c = r[keep], c[keep]
        keep = ~valid[r, c]
        flat = r[keep] * nx + c[keep]
        idx = np.arange(flat.size)
        owner[flat] = idx                           # the last writer of each cell owns it
        flat = flat[owner[flat] == idx]
        rows, cols = flat // nx, flat % nx
    return out, n_void


def read_hgt(path: str | Path) -> HgtTile:
    """Read one SRTM ``.hgt`` tile (or a ``.hgt.zip`` holding it), detect 1" / 3" from the size,
    fill its voids.

    Raises `MapError` naming the file for a bad name, a zip without exactly one ``.hgt`` member,
    or a size that is neither 1201^2 nor 3601^2 int16 samples (e.g. a truncated download).
    """
    p = Path(path)
    lat, lon = _parse_tile_name(p)
    data = _hgt_bytes(p)
    n = _HGT_SIZES[len(data)]
    raw = np.frombuffer(data, dtype=">i2").reshape(n, n)[::-1]        # row 0 = south
    filled, n_void = fill_voids(raw, SRTM_VOID, where=str(p))
    filled.setflags(write=False)
    return HgtTile(path=p, lat_sw_deg=lat, lon_sw_deg=lon, samples_m=filled, voids_filled=n_void)


def _check_hgt_size(p: Path, size: int) -> None:
    if size not in _HGT_SIZES:
        raise MapError(f"{p}: SRTM tile size {size} bytes is neither 1201x1201 (2884802) nor "
                       f"3601x3601 (25934402) int16 samples (truncated or not an .hgt file?)")


def _hgt_bytes(p: Path) -> bytes:
    """The raw samples of ``p`` (a ``.hgt``, or the single ``.hgt`` member of a ``.hgt.zip``),
    read only once the size is a tile's (no unbounded read or decompression)."""
    try:
        if p.suffix.lower() != ".zip":
            _check_hgt_size(p, p.stat().st_size)
            return p.read_bytes()
        with zipfile.ZipFile(p) as zf:
            members = [i for i in zf.infolist() if i.filename.lower().endswith(".hgt")]
            if len(members) != 1:
                raise MapError(f"{p}: a .hgt.zip must hold exactly one .hgt tile, found "
                               f"{[i.filename for i in members]}")
            info = members[0]
            _check_hgt_size(p, info.file_size)
            with zf.open(info) as f:
                data = f.read(info.file_size + 1)
    except (OSError, zipfile.BadZipFile) as exc:
        raise MapError(f"{p}: cannot read SRTM tile: {exc}") from exc
    _check_hgt_size(p, len(data))
    return data


def _find_tile(srtm_dir: Path, lat: int, lon: int) -> Path | None:
    name = srtm_tile_name(lat, lon)
    for candidate in (name, name.lower(), name + ".zip", name.lower() + ".zip"):
        p = srtm_dir / candidate
        if p.is_file():
            return p
    return None


# --------------------------------------------------------------------------------------------
# Boxes and grids
# --------------------------------------------------------------------------------------------
def validate_box(box: ArrayLike, where: str = "box") -> Box:
    """Check a (south, west, north, east) degree box; returns it as floats or raises MapError."""
    try:
        vals = [float(v) for v in np.asarray(box, dtype=np.float64).ravel()]
    except (TypeError, ValueError) as exc:
        raise MapError(f"{where} must be 4 numbers S,W,N,E in degrees, got {box!r}") from exc
    if len(vals) != 4 or not all(math.isfinite(v) for v in vals):
        raise MapError(f"{where} must be 4 finite numbers S,W,N,E in degrees, got {box!r}")
    s, w, n, e = vals
    if not (-90.0 <= s < n <= 90.0):
        raise MapError(f"{where} needs -90 <= south < north <= 90, got S={s} N={n}")
    if not (-180.0 <= w < e <= 180.0):
        raise MapError(f"{where} needs -180 <= west < east <= 180, got W={w} E={e}")
    return s, w, n, e


def _check_spacing(spacing_m: float) -> float:
    sp = float(spacing_m)
    if not math.isfinite(sp) or sp <= 0.0:
        raise MapError(f"spacing_m must be a positive number of metres, got {spacing_m!r}")
    return sp


def grid_axes_in_box(frame: LocalFrame, box: Box, spacing_m: float) -> tuple[FloatArray, FloatArray]:
    """Map-frame axes (x_m, y_m) of the largest grid inside the lat/lon box.

    Nodes sit on multiples of ``spacing_m`` from the origin; the rectangle is bounded by the
    innermost points of the box edges (evaluated at the origin altitude).
    """
    s, w, n, e = validate_box(box)
    sp = _check_spacing(spacing_m)
    t = np.linspace(0.0, 1.0, 65)
    lat_edge = s + (n - s) * t
    lon_edge = w + (e - w) * t
    alt = frame.alt0_m
    x_lo = float(np.max(frame.map_from_lla(lat_edge, w, alt)[:, 0]))
    x_hi = float(np.min(frame.map_from_lla(lat_edge, e, alt)[:, 0]))
    y_lo = float(np.max(frame.map_from_lla(s, lon_edge, alt)[:, 1]))
    y_hi = float(np.min(frame.map_from_lla(n, lon_edge, alt)[:, 1]))
    i0, i1 = math.ceil(x_lo / sp - 1e-9), math.floor(x_hi / sp + 1e-9)
    j0, j1 = math.ceil(y_lo / sp - 1e-9), math.floor(y_hi / sp + 1e-9)
    nx, ny = i1 - i0 + 1, j1 - j0 + 1
    if nx < 2 or ny < 2:
        raise MapError(f"box {box} holds fewer than 2x2 grid nodes at spacing_m {sp} "
                       f"(got {max(nx, 0)}x{max(ny, 0)})")
    if nx * ny > _MAX_NODES:
        raise MapError(f"box {box} at spacing_m {sp} needs {nx}x{ny} nodes, more than {_MAX_NODES}")
    return sp * np.arange(i0, i1 + 1, dtype=np.float64), sp * np.arange(j0, j1 + 1, dtype=np.float64)


def _regular_axis(a: ArrayLike, name: str) -> tuple[FloatArray, float]:
    v = np.array(a, dtype=np.float64)
    if v.ndim != 1 or v.size < 2:
        raise MapError(f"Terrain {name} must be 1-D with at least 2 nodes, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise MapError(f"Terrain {name} has non-finite values")
    d = np.diff(v)
    step = (v[-1] - v[0]) / (v.size - 1)
    if step <= 0 or np.max(np.abs(d - step)) > 1e-6 * max(step, 1.0):
        raise MapError(f"Terrain {name} must be strictly increasing and regularly spaced, "
                       f"got steps in [{d.min()}, {d.max()}]")
    v.setflags(write=False)
    return v, float(step)


# --------------------------------------------------------------------------------------------
# Terrain
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Terrain:
    """2.5D terrain map on a regular map-frame grid (eqs. 3.2, 3.3).

    ``x_m`` (nx,), ``y_m`` (ny,): increasing, regularly spaced node coordinates [m, map frame].
    ``elev_m`` (ny, nx) float32: elevation AMSL [m], row = y. ``source`` describes the origin of the
    data; ``voids_filled`` counts SRTM void samples filled in the tiles read.
    """

    x_m: FloatArray
    y_m: FloatArray
    elev_m: NDArray[np.float32]
    source: str = "custom"
    voids_filled: int = 0
    _dx: float = field(init=False, repr=False)
    _dy: float = field(init=False, repr=False)
    _coef: NDArray[np.float32] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        x, dx = _regular_axis(self.x_m, "x_m")
        y, dy = _regular_axis(self.y_m, "y_m")
        z = np.array(self.elev_m, dtype=np.float32)
        if z.shape != (y.size, x.size):
            raise MapError(f"Terrain elev_m must have shape (ny, nx) = {(y.size, x.size)}, "
                           f"got {z.shape}")
        if not np.all(np.isfinite(z)):
            raise MapError(f"Terrain elev_m has {int(np.count_nonzero(~np.isfinite(z)))} "
                           "non-finite values")
        z.setflags(write=False)
        object.__setattr__(self, "x_m", x)
        object.__setattr__(self, "y_m", y)
        object.__setattr__(self, "elev_m", z)
        object.__setattr__(self, "_dx", dx)
        object.__setattr__(self, "_dy", dy)
        object.__setattr__(self, "voids_filled", int(self.voids_filled))
        # Bilinear coefficients per cell, one float32 row of 4 per flat cell index (a single
        # 16-byte gather per query): z = c0 + tx c1 + ty (c2 + tx c3), tx, ty in [0, 1]
        # (eq. 3.3). Computed in float64 and rounded once to float32: c0 is the float32 node
        # value itself, and the rounding of c1..c3 changes elevations by < 0.5 mm below 9 km;
        # float32 rows were measured ~25 % faster than float64 ones on 10^6 queries.
        z64 = z.astype(np.float64)
        z00, z10 = z64[:-1, :-1], z64[:-1, 1:]
        z01, z11 = z64[1:, :-1], z64[1:, 1:]
        coef = np.stack([z00, z10 - z00, z01 - z00, z11 - z10 - z01 + z00], axis=-1)
        coef = np.ascontiguousarray(coef.reshape(-1, 4), dtype=np.float32)
        coef.setflags(write=False)
        object.__setattr__(self, "_coef", coef)

    # --- geometry -----------------------------------------------------------------------------
    @property
    def spacing_m(self) -> tuple[float, float]:
        """Node spacing (dx, dy) [m]."""
        return self._dx, self._dy

    @property
    def shape(self) -> tuple[int, int]:
        """(ny, nx)."""
        return int(self.y_m.size), int(self.x_m.size)

    @property
    def bounds_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) [m, map frame]."""
        return float(self.x_m[0]), float(self.x_m[-1]), float(self.y_m[0]), float(self.y_m[-1])

    def max_slope_deg(self) -> float:
        """Largest terrain slope on the grid [deg] (central differences)."""
        gy, gx = np.gradient(self.elev_m.astype(np.float64), self._dy, self._dx)
        return float(np.degrees(np.arctan(np.sqrt(np.max(gx * gx + gy * gy)))))

    # --- queries ------------------------------------------------------------------------------
    def _cell(self, x: FloatArray, y: FloatArray) -> tuple[NDArray[np.int32], FloatArray,
                                                             FloatArray, NDArray[np.bool_]]:
        """Flat cell index, in-cell fractions in [0, 1] and validity of points.

        NaN or outside -> invalid (and index 0). Written as in-place passes over the arrays: this
        is the hot path of every collision check.
        """
        nx1 = self.x_m.size - 1
        ny1 = self.y_m.size - 1
        fx = x * (1.0 / self._dx)
        fx -= self.x_m[0] / self._dx
        fy = y * (1.0 / self._dy)
        fy -= self.y_m[0] / self._dy
        # Closed grid with a 1e-9-cell tolerance, so nodes on the far edges stay inside despite
        # rounding of x / dx; the index clamp below keeps such points in the last cell.
        valid = fx >= -_EDGE_TOL                   # comparisons with NaN are False
        valid &= fx <= nx1 + _EDGE_TOL
        valid &= fy >= -_EDGE_TOL
        valid &= fy <= ny1 + _EDGE_TOL
        if not valid.all():
            invalid = ~valid
            fx[invalid] = 0.0
            fy[invalid] = 0.0
        ix = fx.astype(np.int32)                   # truncation = floor for fx >= 0
        np.minimum(ix, nx1 - 1, out=ix)
        iy = fy.astype(np.int32)                   # int32: half the index traffic (< 25e6 cells)
        np.minimum(iy, ny1 - 1, out=iy)
        fx -= ix                                   # now the fraction in [0, 1]
        fy -= iy
        iy *= nx1
        iy += ix                                   # flat cell index
        return iy, fx, fy, valid

    def _bilinear(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Bilinear elevation (eq. 3.3) and validity; invalid points get an arbitrary value."""
        k, tx, ty, valid = self._cell(x, y)
        c = np.take(self._coef, k, axis=0)        # one gather of 16-byte rows (np.take is much
        z = c[:, 3] * tx                           # faster than fancy indexing)
        z += c[:, 2]
        z *= ty
        tx *= c[:, 1]
        z += tx
        z += c[:, 0]
        return z, valid

    def elevation_m(self, x_m: ArrayLike, y_m: ArrayLike,
                    method: Literal["bilinear", "nearest"] = "bilinear") -> FloatArray:
        """Terrain elevation AMSL [m] at map-frame (x_m, y_m), broadcast, eq. (3.3).

        ``bilinear`` (default) is C0-continuous; ``nearest`` returns the closest node (M_t^D of
        eq. 3.2). Outside the grid or NaN -> NaN.
        """
        x, y = np.broadcast_arrays(np.asarray(x_m, dtype=np.float64), np.asarray(y_m, dtype=np.float64))
        shape = x.shape
        xf, yf = x.ravel(), y.ravel()
        if method not in ("bilinear", "nearest"):
            raise MapError(f"Terrain.elevation_m method must be 'bilinear' or 'nearest', got {method!r}")
        out = np.empty(xf.size, dtype=np.float64)
        for sl in _chunks(xf.size):
            if method == "bilinear":
                z, valid = self._bilinear(xf[sl], yf[sl])
            else:
                _, _, _, valid = self._cell(xf[sl], yf[sl])
                ix = np.where(valid, np.rint((xf[sl] - self.x_m[0]) / self._dx), 0).astype(np.intp)
                iy = np.where(valid, np.rint((yf[sl] - self.y_m[0]) / self._dy), 0).astype(np.intp)
                z = self.elev_m[iy, ix].astype(np.float64)
            z[~valid] = np.nan
            out[sl] = z
        return out.reshape(shape)

    def clearance_m(self, points: ArrayLike) -> FloatArray:
        """Height above the terrain ``z - elevation`` [m] of map-frame points (N, 3); NaN outside."""
        p = _points(points)
        out = np.empty(p.shape[0], dtype=np.float64)
        for sl in _chunks(p.shape[0]):
            z, valid = self._bilinear(p[sl, 0], p[sl, 1])
            np.subtract(p[sl, 2], z, out=out[sl])
            out[sl][~valid] = np.nan
        return out

    def is_free(self, points: ArrayLike, margin_m: float = 0.0) -> NDArray[np.bool_]:
        """Collision operator eq. (3.8): ``w_z > M_t^C(w_x, w_y) + margin_m`` for points (N, 3).

        Points outside the grid or with any NaN coordinate are not free.
        """
        p = _points(points)
        margin = float(margin_m)
        free = np.empty(p.shape[0], dtype=np.bool_)
        for sl in _chunks(p.shape[0]):
            z, valid = self._bilinear(p[sl, 0], p[sl, 1])
            z += margin
            np.greater(p[sl, 2], z, out=free[sl])  # NaN z -> False
            free[sl] &= valid
        return free

    # --- construction -------------------------------------------------------------------------
    @classmethod
    def from_srtm(cls, srtm_dir: str | Path, frame: LocalFrame, box: Box,
                  spacing_m: float = 90.0) -> Terrain:
        """Mosaic the SRTM tiles of ``srtm_dir`` covering ``box`` (S, W, N, E deg), fill voids and
        resample bilinearly to a map-frame grid of ``spacing_m`` [m] about ``frame``.

        Raises `MapError` naming the missing tile, or a bad tile (name, size).
        """
        d = Path(srtm_dir)
        s, w, n, e = validate_box(box)
        grid_axes_in_box(frame, (s, w, n, e), spacing_m)          # box / spacing errors first
        lat_tiles = range(math.floor(s), max(math.ceil(n), math.floor(s) + 1))
        lon_tiles = range(math.floor(w), max(math.ceil(e), math.floor(w) + 1))
        tiles: dict[tuple[int, int], HgtTile] = {}
        for lat in lat_tiles:
            for lon in lon_tiles:
                p = _find_tile(d, lat, lon)
                if p is None:
                    raise MapError(f"box {(s, w, n, e)} needs SRTM tile {srtm_tile_name(lat, lon)} "
                                   f"which is not in {d}")
                tiles[(lat, lon)] = read_hgt(p)
        sizes = {t.n for t in tiles.values()}
        if len(sizes) != 1:
            raise MapError(f"SRTM tiles in {d} mix resolutions {sorted(sizes)}; use one kind")
        m = sizes.pop() - 1                       # samples per degree
        lat_s, lon_w = lat_tiles[0], lon_tiles[0]
        mosaic = np.empty((len(lat_tiles) * m + 1, len(lon_tiles) * m + 1), dtype=np.float32)
        for (lat, lon), t in tiles.items():
            r0, c0 = (lat - lat_s) * m, (lon - lon_w) * m
            mosaic[r0:r0 + m + 1, c0:c0 + m + 1] = t.samples_m

        def sampler(lat_deg: FloatArray, lon_deg: FloatArray) -> tuple[FloatArray, BoolArray]:
            return _sample_latlon(mosaic, lat_s, lon_w, m, lat_deg, lon_deg)

        names = ",".join(srtm_tile_name(*k) for k in sorted(tiles))
        x, y, elev = resample_to_grid(frame, (s, w, n, e), spacing_m, sampler, f"SRTM tiles {names}")
        return cls(x_m=x, y_m=y, elev_m=elev, source=f"srtm:{names}",
                   voids_filled=sum(t.voids_filled for t in tiles.values()))

    @classmethod
    def synthetic(cls, frame: LocalFrame, box: Box, spacing_m: float = 90.0,
                  seed: int = 1) -> Terrain:
        """Deterministic mountain-like terrain (see `shared.maps.synthetic_terrain`) on the grid
        `from_srtm` would use for this box. The same seed gives the same ground at the same
        map-frame point whatever the box or spacing."""
        from shared.maps.synthetic_terrain import synthetic_elevation_m
        validate_box(box)
        x, y = grid_axes_in_box(frame, box, spacing_m)
        elev = synthetic_elevation_m(x, y, seed)
        return cls(x_m=x, y_m=y, elev_m=elev.astype(np.float32), source=f"synthetic:seed={int(seed)}")

    @classmethod
    def synthetic_everest(cls, frame: LocalFrame, box: Box, spacing_m: float = 90.0) -> Terrain:
        """SYNTHETIC TERRAIN shaped like the thesis's Everest box (`shared.maps.synthetic_everest`:
        the massif's summits and ridges at their published positions and heights), on the grid
        `from_srtm` would use for this box; source ``synthetic:everest``."""
        from shared.maps.synthetic_everest import everest_elevation_m
        validate_box(box)
        x, y = grid_axes_in_box(frame, box, spacing_m)
        elev = everest_elevation_m(frame, x, y)
        return cls(x_m=x, y_m=y, elev_m=elev.astype(np.float32), source="synthetic:everest")

    # --- storage (no pickle) ----------------------------------------------------------------
    def to_npz_arrays(self) -> dict[str, np.ndarray]:
        """Arrays for `MapBundle` / ``np.savez``: axes float64, elevations float32, strings as unicode."""
        return {"x_m": np.asarray(self.x_m), "y_m": np.asarray(self.y_m),
                "elev_m": np.asarray(self.elev_m), "source": np.array(self.source),
                "voids_filled": np.array(self.voids_filled, dtype=np.int64)}

    @classmethod
    def from_npz_arrays(cls, arrays: Mapping[str, np.ndarray]) -> Terrain:
        """Inverse of `to_npz_arrays`; raises `MapError` naming a missing or malformed field."""
        missing = [k for k in ("x_m", "y_m", "elev_m") if k not in arrays]
        if missing:
            raise MapError(f"terrain arrays lack field(s) {missing}")
        elev = np.asarray(arrays["elev_m"])
        if elev.dtype.kind not in "fi":
            raise MapError(f"terrain field elev_m must be numeric, got dtype {elev.dtype}")
        return cls(x_m=np.asarray(arrays["x_m"]), y_m=np.asarray(arrays["y_m"]), elev_m=elev,
                   source=str(arrays["source"]) if "source" in arrays else "custom",
                   voids_filled=int(arrays["voids_filled"]) if "voids_filled" in arrays else 0)


def _chunks(n: int) -> list[slice]:
    """Slices of at most _CHUNK points: the temporaries of a chunk stay in the CPU cache, which
    makes the chain of whole-array passes about 1.5-2x faster than one pass over 10^6 points."""
    return [slice(s, min(s + _CHUNK, n)) for s in range(0, n, _CHUNK)] or [slice(0, 0)]


def _points(points: ArrayLike) -> FloatArray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1 and p.shape[0] == 3:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3:
        raise MapError(f"points must have shape (N, 3) (map frame x, y, z AMSL), got {p.shape}")
    return p


def _sample_latlon(mosaic: NDArray[np.float32], lat_s: int, lon_w: int, m: int,
                   lat_deg: FloatArray, lon_deg: FloatArray) -> tuple[FloatArray, BoolArray]:
    """Bilinear sample of a south-up lat/lon mosaic (m samples per degree) at lat/lon points, and
    which points it covers (inside, or outside by at most half a sample, then clamped: nodes
    inside the box at the origin altitude move a few metres at their own elevation, possibly
    past a box edge that is also the mosaic edge)."""
    return bilinear_rc(mosaic, (lat_deg - lat_s) * m, (lon_deg - lon_w) * m, (0.5,) * 4)


def bilinear_rc(a: ArrayLike, r: FloatArray, c: FloatArray,
                tol: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
                ) -> tuple[FloatArray, BoolArray]:
    """Bilinear interpolation of a 2D array at fractional (row, col) positions (nodes at
    integers) and which positions are covered: inside the node grid, or beyond its first /
    last row / first / last column by at most ``tol`` = (top, bottom, left, right) nodes
    (clamped to the edge), with all four neighbours finite. Uncovered positions get 0."""
    v = np.asarray(a)
    nr, nc = v.shape
    if nr < 2 or nc < 2:
        return np.zeros(np.shape(r)), np.zeros(np.shape(r), dtype=bool)
    top, bottom, left, right = tol
    inside = (r >= -top) & (r <= nr - 1 + bottom) & (c >= -left) & (c <= nc - 1 + right)
    rc = np.clip(np.where(inside, r, 0.0), 0.0, nr - 1)
    cc = np.clip(np.where(inside, c, 0.0), 0.0, nc - 1)
    r0 = np.minimum(rc.astype(np.intp), nr - 2)
    c0 = np.minimum(cc.astype(np.intp), nc - 2)
    tr, tc = rc - r0, cc - c0
    z00, z01 = v[r0, c0], v[r0, c0 + 1]
    z10, z11 = v[r0 + 1, c0], v[r0 + 1, c0 + 1]
    z = ((z00 * (1 - tc) + z01 * tc) * (1 - tr) + (z10 * (1 - tc) + z11 * tc) * tr)
    ok = inside & np.isfinite(z)
    out: FloatArray = np.where(ok, z, 0.0).astype(np.float64)
    return out, ok


#: ``sampler(lat_deg (N,), lon_deg (N,)) -> (elevation_m (N,) float64, covered (N,) bool)``:
#: elevation AMSL of a terrain source at WGS84 points; values where ``covered`` is False are
#: ignored.
LatLonSampler = Callable[[FloatArray, FloatArray], tuple[FloatArray, NDArray[np.bool_]]]


def resample_to_grid(frame: LocalFrame, box: Box, spacing_m: float, sampler: LatLonSampler,
                     where: str) -> tuple[FloatArray, FloatArray, NDArray[np.float32]]:
    """``(x_m, y_m, elev_m (ny, nx) float32)``: a terrain source resampled onto the map grid of
    ``box`` (module docstring: `grid_axes_in_box`, two passes, the second at each node's own
    elevation). Raises `MapError` naming ``where`` when the source leaves nodes uncovered (how
    many, and their lat/lon extent) or gives an implausible elevation (`check_plausible`)."""
    x, y = grid_axes_in_box(frame, box, spacing_m)
    gx, gy = np.meshgrid(x, y)
    pos = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, frame.alt0_m)], axis=1)
    lat, lon, _ = frame.lla_from_map(pos)
    elev, covered = sampler(lat, lon)
    if not np.all(covered):
        bad = ~covered
        raise MapError(f"{where} does not cover the box {tuple(box)}: {int(bad.sum())} of "
                       f"{bad.size} grid nodes uncovered, lat {lat[bad].min():.5f}.."
                       f"{lat[bad].max():.5f}, lon {lon[bad].min():.5f}..{lon[bad].max():.5f}")
    check_plausible(elev, where, lat, lon)
    pos[:, 2] = elev                                # refine at the sampled altitude
    lat, lon, _ = frame.lla_from_map(pos)
    elev2, covered2 = sampler(lat, lon)
    elev = np.where(covered2, elev2, elev)          # a node pushed off an edge keeps pass one
    check_plausible(elev, where, lat, lon)
    return x, y, elev.reshape(gx.shape).astype(np.float32)


def check_plausible(elev_m: ArrayLike, where: str, lat_deg: ArrayLike | None = None,
                    lon_deg: ArrayLike | None = None) -> None:
    """Refuse elevations outside [PLAUSIBLE_MIN_M, PLAUSIBLE_MAX_M] (or non-finite): the message
    names ``where``, the value and (when given) where it is."""
    z = np.asarray(elev_m, dtype=np.float64).ravel()
    bad = ~((z >= PLAUSIBLE_MIN_M) & (z <= PLAUSIBLE_MAX_M))
    if not bad.any():
        return
    i = int(np.flatnonzero(bad)[0])
    at = ""
    if lat_deg is not None and lon_deg is not None:
        at = (f" at lat {float(np.ravel(lat_deg)[i]):.5f}, lon {float(np.ravel(lon_deg)[i]):.5f}")
    raise MapError(f"{where}: elevation {z[i]:.1f} m{at} is outside the plausible range "
                   f"[{PLAUSIBLE_MIN_M:g}, {PLAUSIBLE_MAX_M:g}] m AMSL ({int(bad.sum())} such "
                   "samples): an undeclared nodata value, or a DEM not in metres?")
