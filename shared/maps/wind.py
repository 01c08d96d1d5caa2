"""Wind map: a 4D grid (x, y, z AMSL, t) of wind velocity with 4D linear interpolation
(dissertation 3.3, eqs. 3.9, 3.10).

Convention
----------
`wind_enu_mps[i, j, k, l]` is the velocity of the air mass at node `(x_m[i], y_m[j], z_m[k])`
and time `t_s[l]`, in map-frame components `(east, north, up)` m/s: the vector the wind blows
**towards** (docs/interfaces.md). Meteorological reports give the direction the wind blows
**from**, clockwise from true north; convert at I/O with `wind_enu_from_meteorological` /
`meteorological_from_wind_enu` (a 10 m/s wind "from 270 deg" (westerly) is `(+10, 0, 0)`).
The thesis stores horizontal wind only (3.3.1); the vertical component is kept for generality and
is zero in `synthetic` and in any horizontal-only source.

Interpolation (eq. 3.9: M_w^C = f_i(x, y, z, t, M_w^D), f_i = 4D linear, C0)
-------------------------------------------------------------------------------
`WindMap.wind_enu_mps_at(points, t_s)` implements the `wind(w, t, M_w)` operator of eq. (3.10).
Outside the axes every coordinate is clamped to the nearest node: before the first / after the
last forecast time the first / last field is used, beyond the horizontal edges the edge values,
and above the top level the top level. Below the lowest level the lowest level is used: the grid
is "extended into the ground" (the 2.5D-to-voxel idea of eq. 3.1 applied to wind), so points at
or below the terrain get a defined value and interpolation is uniform wherever the aircraft may
be. NaN coordinates give NaN wind. An axis may have a single node (the field is then constant
along it); `WindMap.constant` has single nodes on all four.

Speed: the 8 spatial corner vectors of every cell are precomputed per time slice as a
(24, slices x cells) table (built once, lazily; about 8x the grid's size, skipped above 256 MB),
so a scalar-time query first blends the two bracketing slices (cached per time), takes one
column per point (`np.take`) and contracts it with the 8 trilinear weights in contiguous 1-D
passes. A per-point time uses a second table, cell-major with both bracketing slices in one row
((slice pairs x cells, 48): component, then time, then corner), so each point gathers 384
contiguous bytes once and contracts them with its 16 quadrilinear weights in one compiled pass
(`shared.maps.wind_kernel`, numba: about a third of the time of the numpy formulation of the
same arithmetic; figures in `bench/maps.py` and `bench/RESULTS.md`). Uniform axes use index arithmetic, others a binary search. A single point takes a
scalar path on its 2x2x2x2 node block (the flight simulator's per-step query). Readers may share a map across threads (the lazy cache is only
ever replaced whole).

File format (`save` / `load`, ours): an uncompressed `.npz` (`numpy.savez`, no pickle) with
  `format`        = "stratos-wind" (unicode scalar),  `version` = 1 (int64 scalar),
  `x_m` (nx,), `y_m` (ny,), `z_m` (nz,) float64     map frame metres, z AMSL, strictly increasing,
  `t_s` (nt,) float64                               seconds of mission time, strictly increasing,
  `wind_enu_mps` (nx, ny, nz, nt, 3) float64        east, north, up m/s, blowing towards,
  `source` (unicode scalar)                         free text (e.g. "synthetic:seed=3", "GFS ...").
The same arrays (without `format`/`version`) are what `to_npz_arrays` returns for `MapBundle`.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.maps.errors import MapError
from shared.maps.grid import as_points, checked_axis, checked_values

__all__ = ["WindMap", "wind_enu_from_meteorological", "meteorological_from_wind_enu"]

FloatArray = NDArray[np.float64]
_FORMAT = "stratos-wind"
_VERSION = 1
_CHUNK = 16384
# Above this many bytes the per-cell corner stack is not built; corners are gathered directly.
_STACK_MAX_BYTES = 256 * 1024 * 1024
_AXES = ("x_m", "y_m", "z_m", "t_s")


def wind_enu_from_meteorological(speed_mps: ArrayLike, from_deg: ArrayLike,
                                 up_mps: ArrayLike = 0.0) -> FloatArray:
    """`(N, 3)` ENU "blowing towards" vectors from speed [m/s] and the meteorological direction
    the wind comes FROM [deg, clockwise from true north]."""
    s, d, w = np.broadcast_arrays(np.asarray(speed_mps, float), np.asarray(from_deg, float),
                                  np.asarray(up_mps, float))
    a = np.radians(d.ravel())
    s = s.ravel()
    return np.column_stack([-s * np.sin(a), -s * np.cos(a), w.ravel()])


def meteorological_from_wind_enu(wind_enu_mps: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Horizontal speed [m/s] and FROM direction [deg in [0, 360)] of `(N, 3)` ENU vectors."""
    v = np.asarray(wind_enu_mps, dtype=np.float64).reshape(-1, 3)
    speed = np.hypot(v[:, 0], v[:, 1])
    from_deg = np.mod(np.degrees(np.arctan2(-v[:, 0], -v[:, 1])), 360.0)
    return speed, from_deg


@dataclass(frozen=True)
class _AxisIndex:
    """Cell index + fraction along one axis, clamped (see the module docstring)."""

    nodes: FloatArray
    uniform: bool
    step: float
    nodes_list: tuple[float, ...] = ()

    @classmethod
    def of(cls, a: FloatArray) -> _AxisIndex:
        if a.size < 2:
            return cls(a, True, 1.0, tuple(a.tolist()))
        step = float(a[-1] - a[0]) / (a.size - 1)
        uniform = bool(np.max(np.abs(np.diff(a) - step)) <= 1e-9 * max(abs(step), 1.0))
        return cls(a, uniform, step, tuple(a.tolist()))

    def locate(self, v: FloatArray) -> tuple[NDArray[np.intp], FloatArray]:
        n = self.nodes.size
        if n < 2:
            return np.zeros(v.shape, dtype=np.intp), np.zeros(v.shape)
        if self.uniform:
            u = (v - self.nodes[0]) * (1.0 / self.step)
            np.clip(u, 0.0, n - 1, out=u)
            i = u.astype(np.intp)
            np.minimum(i, n - 2, out=i)
            u -= i
            return i, u
        i = np.searchsorted(self.nodes, v, side="right") - 1
        np.clip(i, 0, n - 2, out=i)
        lo = self.nodes[i]
        f = (v - lo) / (self.nodes[i + 1] - lo)
        np.clip(f, 0.0, 1.0, out=f)
        return i, f


@dataclass(frozen=True, eq=False)
class WindMap:
    """Discrete wind map M_w^D on a 4D grid with the continuous view M_w^C of eq. (3.9).

    `x_m`, `y_m` (map frame metres), `z_m` (AMSL metres), `t_s` (mission seconds): strictly
    increasing axes, each with at least one node. `wind_enu_mps`: `(nx, ny, nz, nt, 3)` float64,
    east/north/up m/s, the direction the air moves towards. Immutable (arrays are read-only).
    """

    x_m: FloatArray
    y_m: FloatArray
    z_m: FloatArray
    t_s: FloatArray
    wind_enu_mps: FloatArray
    source: str = "custom"
    _index: tuple[_AxisIndex, ...] = field(init=False, repr=False)
    _cache: dict[str, object] = field(init=False, repr=False, default_factory=dict)

    def __post_init__(self) -> None:
        axes = [checked_axis(getattr(self, n), "WindMap", n) for n in _AXES]
        for n, a in zip(_AXES, axes):
            object.__setattr__(self, n, a)
        expected = tuple(a.size for a in axes) + (3,)
        v = checked_values(self.wind_enu_mps, expected, "WindMap", "wind_enu_mps", "(nx, ny, nz, nt, 3)")
        object.__setattr__(self, "wind_enu_mps", v)
        object.__setattr__(self, "source", str(self.source))
        object.__setattr__(self, "_index", tuple(_AxisIndex.of(a) for a in axes))

    # -- construction ---------------------------------------------------------------------------

    @classmethod
    def constant(cls, vec_enu_mps: ArrayLike, source: str = "constant") -> WindMap:
        """The same wind everywhere and always; `vec_enu_mps` = (east, north[, up]) m/s."""
        v = np.asarray(vec_enu_mps, dtype=np.float64).ravel()
        if v.size == 2:
            v = np.append(v, 0.0)
        if v.size != 3:
            raise MapError(f"WindMap.constant vec_enu_mps must have 2 or 3 components, got "
                           f"{v.size}")
        z = np.zeros(1)
        return cls(z, z, z, z, v.reshape(1, 1, 1, 1, 3), source=source)

    @classmethod
    def synthetic(cls, x_lim_m: tuple[float, float], y_lim_m: tuple[float, float],
                  z_lim_m: tuple[float, float] = (0.0, 8000.0),
                  t_lim_s: tuple[float, float] = (0.0, 43200.0), *, seed: int = 0,
                  n_xy: int = 9, n_z: int = 9, n_t: int = 13,
                  ref_speed_mps: float = 6.0, ref_height_m: float = 1000.0,
                  ground_amsl_m: float = 0.0, shear_exponent: float = 1.0 / 7.0,
                  veer_deg_per_km: float = 5.0, drift_deg: float = 30.0,
                  spatial_amplitude: float = 0.15) -> WindMap:
        """A deterministic, smooth forecast-like field (horizontal wind, up = 0).

        Per node (height h = max(z - ground_amsl_m, 10 m) above the reference ground):
          * speed = ref_speed_mps * (h / ref_height_m) ** shear_exponent (power-law profile),
            times a smooth spatial factor 1 + spatial_amplitude * s(x, y) with s in [-1, 1] made
            of three seeded low-frequency plane waves (wavelengths 0.7-2x the box size), times a
            temporal factor 1 + 0.2 sin(2 pi t / T + phase) over the window length T;
          * the "towards" course (clockwise from north) = a seeded base course + veering with
            height (veer_deg_per_km per km, clockwise) + a linear drift of drift_deg over the
            window + 10 deg * s'(x, y) (another smooth field).
        """
        rng = np.random.default_rng(seed)
        for name, lim in (("x_lim_m", x_lim_m), ("y_lim_m", y_lim_m), ("z_lim_m", z_lim_m),
                          ("t_lim_s", t_lim_s)):
            if not (len(lim) == 2 and math.isfinite(lim[0]) and math.isfinite(lim[1])
                    and lim[1] > lim[0]):
                raise MapError(f"WindMap.synthetic {name} must be (lo, hi) with hi > lo, got "
                               f"{lim!r}")
        for name, n in (("n_xy", n_xy), ("n_z", n_z), ("n_t", n_t)):
            if int(n) < 2:
                raise MapError(f"WindMap.synthetic {name} must be >= 2, got {n!r}")
        x = np.linspace(*x_lim_m, int(n_xy))
        y = np.linspace(*y_lim_m, int(n_xy))
        z = np.linspace(*z_lim_m, int(n_z))
        t = np.linspace(*t_lim_s, int(n_t))
        size = max(x_lim_m[1] - x_lim_m[0], y_lim_m[1] - y_lim_m[0])

        def smooth(gx: FloatArray, gy: FloatArray) -> FloatArray:
            acc = np.zeros(np.broadcast(gx, gy).shape)
            for _ in range(3):
                k = 2 * np.pi / (size * rng.uniform(0.7, 2.0))
                a = rng.uniform(0, 2 * np.pi)
                acc += np.sin(k * (np.cos(a) * gx + np.sin(a) * gy) + rng.uniform(0, 2 * np.pi))
            return acc / 3.0

        X, Y, Z, T = np.meshgrid(x, y, z, t, indexing="ij")
        s_speed = smooth(X, Y)
        s_dir = smooth(X, Y)
        base = rng.uniform(0, 2 * np.pi)
        phase = rng.uniform(0, 2 * np.pi)
        window = t_lim_s[1] - t_lim_s[0]
        tau = (T - t_lim_s[0]) / window
        h = np.maximum(Z - ground_amsl_m, 10.0)
        speed = (ref_speed_mps * (h / ref_height_m) ** shear_exponent
                 * (1 + spatial_amplitude * s_speed)
                 * (1 + 0.2 * np.sin(2 * np.pi * tau + phase)))
        chi = (base + np.radians(veer_deg_per_km) * h / 1000.0 + np.radians(drift_deg) * tau
               + np.radians(10.0) * s_dir)
        wind = np.stack([speed * np.sin(chi), speed * np.cos(chi), np.zeros_like(speed)], axis=-1)
        return cls(x, y, z, t, wind, source=f"synthetic:seed={int(seed)}")

    # -- queries --------------------------------------------------------------------------------

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """(nx, ny, nz, nt)."""
        nx, ny, nz, nt = self.wind_enu_mps.shape[:4]
        return int(nx), int(ny), int(nz), int(nt)

    def _cells(self) -> tuple[int, int, int]:
        nx, ny, nz, _ = self.shape
        return max(nx - 1, 1), max(ny - 1, 1), max(nz - 1, 1)

    def _stack(self) -> FloatArray | None:
        """(24, nt * cells): row 3 * corner + component, column slice * cells + cell, corners in
        (dx, dy, dz) row-major order; single-node axes have one degenerate cell. None (not
        built) when it would exceed `_STACK_MAX_BYTES`."""
        if "stack" in self._cache:
            return self._cache["stack"]  # type: ignore[return-value]
        nx, ny, nz, nt = self.shape
        cx, cy, cz = self._cells()
        if 24 * nt * cx * cy * cz * 8 > _STACK_MAX_BYTES:
            self._cache["stack"] = None
            return None
        ox, oy, oz = int(nx > 1), int(ny > 1), int(nz > 1)
        vt = np.moveaxis(self.wind_enu_mps, (3, 4), (0, 1))  # (nt, 3, nx, ny, nz)
        s6 = np.empty((8, 3, nt, cx, cy, cz))
        for corner, (dx, dy, dz) in enumerate(np.ndindex(2, 2, 2)):
            s6[corner] = np.moveaxis(vt[:, :, dx * ox:dx * ox + cx, dy * oy:dy * oy + cy,
                                        dz * oz:dz * oz + cz], 0, 1)
        s: FloatArray = s6.reshape(24, nt * cx * cy * cz)
        s.setflags(write=False)
        self._cache["stack"] = s
        return s

    def _pair_stack(self) -> FloatArray | None:
        """(pairs * cells, 48): row ``pair * cells + cell`` holds, for time slices ``pair`` and
        ``pair + 1`` (the same slice twice on a single-node time axis), the 8 spatial corners of
        the cell; column ``16 * component + 8 * dt + corner``, corners as in `_stack`. None (not
        built) when it would exceed `_STACK_MAX_BYTES`."""
        if "pairs" in self._cache:
            return self._cache["pairs"]  # type: ignore[return-value]
        nx, ny, nz, nt = self.shape
        cx, cy, cz = self._cells()
        pairs = max(nt - 1, 1)
        if 48 * pairs * cx * cy * cz * 8 > _STACK_MAX_BYTES:
            self._cache["pairs"] = None
            return None
        ox, oy, oz, ot = int(nx > 1), int(ny > 1), int(nz > 1), int(nt > 1)
        s = np.empty((pairs, cx, cy, cz, 3, 2, 8))
        for corner, (dx, dy, dz) in enumerate(np.ndindex(2, 2, 2)):
            for dt in (0, 1):
                block = self.wind_enu_mps[dx * ox:dx * ox + cx, dy * oy:dy * oy + cy,
                                          dz * oz:dz * oz + cz, dt * ot:dt * ot + pairs]
                s[..., dt, corner] = np.moveaxis(block, 3, 0)   # (pairs, cx, cy, cz, 3)
        table: FloatArray = s.reshape(pairs * cx * cy * cz, 48)
        table.setflags(write=False)
        self._cache["pairs"] = table
        return table

    def _corners(self, tslice: NDArray[np.intp] | int, cell: NDArray[np.intp]) -> FloatArray:
        """(24, n) corner components (rows as in `_stack`) of spatial `cell` at `tslice`."""
        cx, cy, cz = self._cells()
        st = self._stack()
        if st is not None:
            return np.take(st, tslice * (cx * cy * cz) + cell, axis=1)
        nx, ny, nz, _ = self.shape
        ix, rest = np.divmod(cell, cy * cz)
        iy, iz = np.divmod(rest, cz)
        v = self.wind_enu_mps
        out = np.empty((24, len(cell)))
        for corner, (dx, dy, dz) in enumerate(np.ndindex(2, 2, 2)):
            g = v[ix + dx * (nx > 1), iy + dy * (ny > 1), iz + dz * (nz > 1), tslice]
            out[3 * corner:3 * corner + 3] = g.T
        return out

    def _corners_at_time(self, t: float, cell: NDArray[np.intp]) -> FloatArray:
        """(24, n) corners of `cell` in the field linearly blended to time `t` (cached per t)."""
        nt = self.shape[3]
        it, ft = self._index[3].locate(np.array([t]))
        i, f = int(it[0]), float(ft[0])
        st = self._stack()
        if st is None:
            g0 = self._corners(i, cell)
            return g0 if (nt == 1 or f == 0.0) else g0 + (self._corners(i + 1, cell) - g0) * f
        cached = self._cache.get("blend")
        if cached is not None and cached[0] == t:  # type: ignore[index]
            blend = cached[1]  # type: ignore[index]
        else:
            m = int(np.prod(self._cells()))
            blend = st[:, i * m:(i + 1) * m]
            if nt > 1 and f != 0.0:
                blend = blend + (st[:, (i + 1) * m:(i + 2) * m] - blend) * f
            blend = np.ascontiguousarray(blend)
            self._cache["blend"] = (t, blend)
        return np.take(blend, cell, axis=1)

    def wind_enu_mps_at(self, points: ArrayLike, t_s: ArrayLike) -> FloatArray:
        """Wind `(N, 3)` [m/s, ENU, towards] at map-frame points `(N, 3)` (z AMSL) and time(s)
        `t_s` (scalar or `(N,)` mission seconds): eqs. (3.9), (3.10), 4D linear, clamped."""
        p = as_points(points)
        t = np.asarray(t_s, dtype=np.float64)
        if t.ndim > 1 or (t.ndim == 1 and t.shape[0] != p.shape[0]):
            raise MapError(f"t_s must be a scalar or have shape ({p.shape[0]},), got {t.shape}")
        n = p.shape[0]
        if n == 1:  # the simulator's per-step query: skip the batch machinery (~5x faster)
            return self._interp_one(p[0], float(t) if t.ndim == 0 else float(t[0]))[None, :]
        out = np.empty((n, 3))
        table = self._pair_stack() if t.ndim == 1 else None
        if table is not None:
            self._interp_pairs(table, p, t, out)
            return out
        for s in range(0, n, _CHUNK):
            ts = t if t.ndim == 0 else t[s:s + _CHUNK]
            out[s:s + _CHUNK] = self._interp(p[s:s + _CHUNK], ts)
        return out

    def _interp_one(self, q: FloatArray, t: float) -> FloatArray:
        """One point: the same clamped 4D linear interpolation on the 2x2x2x2 node block."""
        if math.isnan(q[0] + q[1] + q[2] + t):
            return np.full(3, np.nan)
        lo, fr = [], []
        for ax, v in zip(self._index, (float(q[0]), float(q[1]), float(q[2]), t)):
            nodes = ax.nodes_list
            n = len(nodes)
            if n == 1:
                lo.append(0)
                fr.append(0.0)
                continue
            i = min(max(bisect.bisect_right(nodes, v) - 1, 0), n - 2)
            a, b = nodes[i], nodes[i + 1]
            lo.append(i)
            fr.append(min(max((v - a) / (b - a), 0.0), 1.0))
        sl = tuple(slice(i, i + 2) for i in lo)
        g = self.wind_enu_mps[sl]            # (<=2, <=2, <=2, <=2, 3)
        for f in fr:                          # lerp away the leading axis each time
            g = g[0] + (g[-1] - g[0]) * f
        return np.array(g, dtype=np.float64)

    def _interp_pairs(self, table: FloatArray, p: FloatArray, t: FloatArray, out: FloatArray) -> None:
        """Per-point times, eq. (3.9): each point's 16 corners (one `_pair_stack` row) contracted
        with its quadrilinear weights, in one compiled pass (`shared.maps.wind_kernel`, imported
        here so that processes which never make this query do not load numba)."""
        from shared.maps.wind_kernel import interp_pairs

        ix = self._index
        uniform = np.array([a.uniform for a in ix])
        inv_step = np.array([1.0 / a.step if a.uniform and a.step else 0.0 for a in ix])
        interp_pairs(table, ix[0].nodes, ix[1].nodes, ix[2].nodes, ix[3].nodes, uniform, inv_step,
                     np.ascontiguousarray(p), np.ascontiguousarray(t), out)

    def _interp(self, p: FloatArray, t: FloatArray) -> FloatArray:
        nt = self.shape[3]
        _, cy, cz = self._cells()
        nan = np.isnan(p[:, 0] + p[:, 1] + p[:, 2] + t)  # any NaN coordinate (+-inf alone clamps)
        has_nan = bool(nan.any())
        q = np.where(nan[:, None], 0.0, p) if has_nan else p
        ix, fx = self._index[0].locate(q[:, 0])
        iy, fy = self._index[1].locate(q[:, 1])
        iz, fz = self._index[2].locate(q[:, 2])
        cell = (ix * cy + iy) * cz + iz
        # Trilinear weights of the 8 corners, (dx, dy, dz) row-major as in `_stack`.
        n = len(p)
        w8 = np.empty((8, n))
        gx, gy, gz = 1.0 - fx, 1.0 - fy, 1.0 - fz
        for c, wxy in enumerate((gx * gy, gx * fy, fx * gy, fx * fy)):
            np.multiply(wxy, gz, out=w8[2 * c])
            np.multiply(wxy, fz, out=w8[2 * c + 1])
        if t.ndim == 0:
            out = _contract(w8, self._corners_at_time(0.0 if np.isnan(t) else float(t), cell))
        else:
            it, ft = self._index[3].locate(np.where(nan, 0.0, t) if has_nan else t)
            out = _contract(w8, self._corners(it, cell))
            if nt > 1:
                out1 = _contract(w8, self._corners(it + 1, cell))
                out1 -= out
                out1 *= ft
                out += out1
        res = out.T
        if has_nan:
            res[nan] = np.nan
        return res

    # -- files ----------------------------------------------------------------------------------

    def to_npz_arrays(self) -> dict[str, np.ndarray]:
        """Plain arrays for `np.savez` / `MapBundle` (no pickle); exact round trip."""
        return {"x_m": np.array(self.x_m), "y_m": np.array(self.y_m), "z_m": np.array(self.z_m),
                "t_s": np.array(self.t_s), "wind_enu_mps": np.array(self.wind_enu_mps),
                "source": np.array(self.source, dtype=np.str_)}

    @classmethod
    def from_npz_arrays(cls, arrays: Mapping[str, np.ndarray]) -> WindMap:
        """Inverse of `to_npz_arrays`; MapError names a missing array."""
        for k in _AXES + ("wind_enu_mps",):
            if k not in arrays:
                raise MapError(f"wind arrays: missing {k!r}")
        x, y, z, t = (np.asarray(arrays[k]) for k in _AXES)
        return cls(x, y, z, t, np.asarray(arrays["wind_enu_mps"]),
                   source=str(arrays["source"]) if "source" in arrays else "custom")

    def save(self, path: str | Path) -> None:
        """Write the `.npz` file format described in the module docstring."""
        with open(Path(path), "wb") as f:
            arrays = self.to_npz_arrays()
            arrays["format"] = np.array(_FORMAT)
            arrays["version"] = np.array(_VERSION, dtype=np.int64)
            np.savez(f, **arrays)  # type: ignore[arg-type]

    @classmethod
    def load(cls, path: str | Path) -> WindMap:
        """Read a file written by `save`; MapError names the file and the bad field."""
        p = Path(path)
        try:
            with np.load(p, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except (OSError, ValueError) as exc:
            raise MapError(f"{p}: cannot read wind map: {exc}") from exc
        fmt = str(arrays.get("format", ""))
        if fmt != _FORMAT:
            raise MapError(f"{p}: format must be {_FORMAT!r}, got {fmt!r}")
        ver = int(arrays.get("version", -1))
        if ver != _VERSION:
            raise MapError(f"{p}: unsupported wind map version {ver} (this code reads {_VERSION})")
        try:
            return cls.from_npz_arrays(arrays)
        except MapError as exc:
            raise MapError(f"{p}: {exc}") from exc

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, WindMap):
            return NotImplemented
        return (self.source == other.source
                and all(np.array_equal(getattr(self, k), getattr(other, k))
                        for k in _AXES + ("wind_enu_mps",)))

    __hash__ = None  # type: ignore[assignment]


def _contract(w8: FloatArray, g: FloatArray) -> FloatArray:
    """(3, n) = sum over corners k of w8[k] * g[3k + c]  (contiguous 1-D passes only)."""
    out: FloatArray = np.multiply(w8[0], g[0:3])
    tmp = np.empty_like(out)
    for k in range(1, 8):
        np.multiply(w8[k], g[3 * k:3 * k + 3], out=tmp)
        out += tmp
    return out
