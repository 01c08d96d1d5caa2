"""Measurement maps M_m (dissertation 3.5, eqs. 3.14, 3.15): the pollution layer used only by GPP.

Convention (the thesis's, Tab. 5.6 / 5.24 / 5.27): the value returned by `pollution(points)`
(the `pollution(w, M_m)` operator of eq. 3.15) is a **pollution-induced cost**: zero at the point
of the highest (estimated) pollutant concentration and growing away from it. The GPP criterion
c_p = s_fp * pollution(w^m, M_m) of eq. (4.15) therefore takes s_fp > 0 (footnote 3 of 4.4) and
minimising it pulls the measurement centre w^m towards the pollution. Both models below follow it.

* `PollutionModel` is the explicit model f_a(x, y, z) of eq. (3.14), the thesis default:
  `growth_per_m * |w - center_m|` (3D Euclidean distance in the map frame, z AMSL), with the
  growth rate 0.005 per metre of Tab. 5.6, 5.24 and 5.27.
* `PollutionGrid` is the gridded map M_m^D on x, y, z axes with the continuous view M_m^C by
  trilinear interpolation (C0), clamped to the edge values outside the axes (like the wind map;
  below the lowest level the lowest level is used). Build it from cost values directly, from a
  measured concentration field (`from_concentration`: cost = max(c) - c, in the concentration's
  units, zero at the maximum), or by sampling a model (`from_model`).

NaN coordinates give NaN. `to_npz_arrays` stores a `kind` string; `pollution_from_npz_arrays`
restores whichever class wrote the arrays (for `MapBundle`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.maps.errors import MapError
from shared.maps.grid import as_points, checked_axis, checked_values

__all__ = ["PollutionModel", "PollutionGrid", "MeasurementMap", "pollution_from_npz_arrays",
           "TAB_5_6_GROWTH_PER_M"]

FloatArray = NDArray[np.float64]

# Tab. 5.6 (also 5.24, 5.27): "Explicit linear as in eq. 3.14, cost growth rate = 0.005 m^-1".
TAB_5_6_GROWTH_PER_M = 0.005


class MeasurementMap(Protocol):
    """What GPP needs: the pollution(w, M_m) operator of eq. (3.15)."""

    def pollution(self, points: ArrayLike) -> FloatArray: ...


@dataclass(frozen=True, eq=False)
class PollutionModel:
    """Explicit linear pollution model, eq. (3.14) with Tab. 5.6.

    `center_m`: (3,) map-frame point of the highest concentration (x, y m; z AMSL m).
    `growth_per_m`: cost growth per metre of distance from the centre (> 0).
    """

    center_m: FloatArray
    growth_per_m: float = TAB_5_6_GROWTH_PER_M

    def __post_init__(self) -> None:
        c = np.array(self.center_m, dtype=np.float64).ravel()
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise MapError(f"PollutionModel center_m must be 3 finite numbers, got "
                           f"{self.center_m!r}")
        g = float(self.growth_per_m)
        if not (math.isfinite(g) and g > 0):
            raise MapError(f"PollutionModel growth_per_m must be finite and > 0, got "
                           f"{self.growth_per_m!r}")
        c.setflags(write=False)
        object.__setattr__(self, "center_m", c)
        object.__setattr__(self, "growth_per_m", g)

    def pollution(self, points: ArrayLike) -> FloatArray:
        """(N,) cost = growth_per_m * |w - center_m|, eqs. (3.14), (3.15)."""
        d = as_points(points) - self.center_m
        out: FloatArray = self.growth_per_m * np.sqrt(np.einsum("ij,ij->i", d, d))
        return out

    def to_npz_arrays(self) -> dict[str, np.ndarray]:
        return {"kind": np.array("explicit-linear"), "center_m": self.center_m.copy(),
                "growth_per_m": np.array(self.growth_per_m)}

    @classmethod
    def from_npz_arrays(cls, arrays: Mapping[str, np.ndarray]) -> PollutionModel:
        _expect_kind(arrays, "explicit-linear")
        for k in ("center_m", "growth_per_m"):
            if k not in arrays:
                raise MapError(f"pollution arrays: missing {k!r}")
        return cls(np.asarray(arrays["center_m"]), float(arrays["growth_per_m"]))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PollutionModel):
            return NotImplemented
        return (self.growth_per_m == other.growth_per_m
                and np.array_equal(self.center_m, other.center_m))

    __hash__ = None  # type: ignore[assignment]


def _locate(nodes: FloatArray, v: FloatArray) -> tuple[NDArray[np.intp], NDArray[np.intp],
                                                        FloatArray]:
    """Lower/upper node index and fraction along one axis, clamped to the ends."""
    n = nodes.size
    if n == 1:
        z = np.zeros(v.shape, dtype=np.intp)
        return z, z, np.zeros(v.shape)
    i = np.clip(np.searchsorted(nodes, v, side="right") - 1, 0, n - 2)
    f = np.clip((v - nodes[i]) / (nodes[i + 1] - nodes[i]), 0.0, 1.0)
    return i, i + 1, f


@dataclass(frozen=True, eq=False)
class PollutionGrid:
    """Gridded measurement map M_m^D with trilinear M_m^C (3.5).

    `x_m`, `y_m` (map frame m), `z_m` (AMSL m): strictly increasing axes (>= 1 node each).
    `values` (nx, ny, nz) float64: pollution cost (module docstring), finite.
    """

    x_m: FloatArray
    y_m: FloatArray
    z_m: FloatArray
    values: FloatArray

    def __post_init__(self) -> None:
        axes = [checked_axis(getattr(self, k), "PollutionGrid", k) for k in ("x_m", "y_m", "z_m")]
        expected = tuple(a.size for a in axes)
        v = checked_values(self.values, expected, "PollutionGrid", "values", "(nx, ny, nz)")
        for k, a in zip(("x_m", "y_m", "z_m"), axes):
            object.__setattr__(self, k, a)
        object.__setattr__(self, "values", v)

    @classmethod
    def from_concentration(cls, x_m: ArrayLike, y_m: ArrayLike, z_m: ArrayLike,
                           concentration: ArrayLike) -> PollutionGrid:
        """A cost grid from measured/estimated concentrations: cost = max(c) - c."""
        c = np.asarray(concentration, dtype=np.float64)
        if c.size == 0:
            raise MapError("PollutionGrid.from_concentration: concentration is empty")
        if not np.all(np.isfinite(c)):
            raise MapError("PollutionGrid.from_concentration: concentration has non-finite "
                           "values")
        return cls(np.asarray(x_m), np.asarray(y_m), np.asarray(z_m), np.max(c) - c)

    @classmethod
    def from_model(cls, model: MeasurementMap, x_m: ArrayLike, y_m: ArrayLike,
                   z_m: ArrayLike) -> PollutionGrid:
        """Sample any measurement map (e.g. `PollutionModel`) at the grid nodes."""
        x, y, z = (np.asarray(a, dtype=np.float64) for a in (x_m, y_m, z_m))
        gx, gy, gz = np.meshgrid(x, y, z, indexing="ij")
        vals = model.pollution(np.column_stack([gx.ravel(), gy.ravel(), gz.ravel()]))
        return cls(x, y, z, vals.reshape(gx.shape))

    def pollution(self, points: ArrayLike) -> FloatArray:
        """(N,) trilinearly interpolated cost at map-frame points, clamped; eq. (3.15)."""
        p = as_points(points)
        nan: NDArray[np.bool_] = np.asarray(np.isnan(p).any(axis=1))
        q = np.where(nan[:, None], 0.0, p)
        x0, x1, fx = _locate(self.x_m, q[:, 0])
        y0, y1, fy = _locate(self.y_m, q[:, 1])
        z0, z1, fz = _locate(self.z_m, q[:, 2])
        v = self.values
        c00 = v[x0, y0, z0] + (v[x1, y0, z0] - v[x0, y0, z0]) * fx
        c10 = v[x0, y1, z0] + (v[x1, y1, z0] - v[x0, y1, z0]) * fx
        c01 = v[x0, y0, z1] + (v[x1, y0, z1] - v[x0, y0, z1]) * fx
        c11 = v[x0, y1, z1] + (v[x1, y1, z1] - v[x0, y1, z1]) * fx
        c0 = c00 + (c10 - c00) * fy
        c1 = c01 + (c11 - c01) * fy
        out = c0 + (c1 - c0) * fz
        out[nan] = np.nan
        return out

    def to_npz_arrays(self) -> dict[str, np.ndarray]:
        return {"kind": np.array("grid"), "x_m": np.array(self.x_m), "y_m": np.array(self.y_m),
                "z_m": np.array(self.z_m), "values": np.array(self.values)}

    @classmethod
    def from_npz_arrays(cls, arrays: Mapping[str, np.ndarray]) -> PollutionGrid:
        _expect_kind(arrays, "grid")
        for k in ("x_m", "y_m", "z_m", "values"):
            if k not in arrays:
                raise MapError(f"pollution arrays: missing {k!r}")
        return cls(*(np.asarray(arrays[k]) for k in ("x_m", "y_m", "z_m", "values")))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PollutionGrid):
            return NotImplemented
        return all(np.array_equal(getattr(self, k), getattr(other, k))
                   for k in ("x_m", "y_m", "z_m", "values"))

    __hash__ = None  # type: ignore[assignment]


def _expect_kind(arrays: Mapping[str, np.ndarray], kind: str) -> None:
    got = str(arrays["kind"]) if "kind" in arrays else None
    if got != kind:
        raise MapError(f"pollution arrays: kind must be {kind!r}, got {got!r}")


def pollution_from_npz_arrays(arrays: Mapping[str, np.ndarray]) -> PollutionModel | PollutionGrid:
    """Restore a `PollutionModel` or `PollutionGrid` from its `to_npz_arrays` output."""
    kind = str(arrays["kind"]) if "kind" in arrays else None
    if kind == "explicit-linear":
        return PollutionModel.from_npz_arrays(arrays)
    if kind == "grid":
        return PollutionGrid.from_npz_arrays(arrays)
    raise MapError(f"pollution arrays: kind must be 'explicit-linear' or 'grid', got {kind!r}")
