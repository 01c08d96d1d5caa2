"""Validation shared by the map layers: grid axes and node values (`WindMap`, `PollutionGrid`),
query points and safety margins (`Airspace`, `ObstacleMap`).

All raise `MapError` naming the field and the offending value.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from shared.maps.errors import MapError

FloatArray = NDArray[np.float64]


def checked_axis(values: ArrayLike, layer: str, name: str) -> FloatArray:
    """A read-only, finite, strictly increasing 1-D axis with at least one node."""
    a = np.array(values, dtype=np.float64)
    if a.ndim != 1 or a.size < 1:
        raise MapError(f"{layer} {name} must be a 1-D axis with at least 1 node, got shape {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise MapError(f"{layer} {name}[{bad[0]}] = {a[bad[0]]} is not finite")
    bad = np.flatnonzero(np.diff(a) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise MapError(f"{layer} {name} must be strictly increasing: {name}[{i}] = {a[i]} <= "
                       f"{name}[{i - 1}] = {a[i - 1]}")
    a.setflags(write=False)
    return a


def checked_values(values: ArrayLike, expected_shape: tuple[int, ...], layer: str, name: str,
                   shape_doc: str) -> FloatArray:
    """Read-only finite node values of ``expected_shape`` (``shape_doc`` names the axes)."""
    try:
        v = np.array(values, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise MapError(f"{layer} {name} is not numeric: {exc}") from exc
    if v.shape != expected_shape:
        raise MapError(f"{layer} {name} must have shape {shape_doc} = {expected_shape}, got {v.shape}")
    bad = ~np.isfinite(v)
    if bad.any():
        first = tuple(int(i) for i in np.argwhere(bad)[0])
        raise MapError(f"{layer} {name} has {int(bad.sum())} non-finite values, first at index {first}: "
                       f"{v[first]}")
    v.setflags(write=False)
    return v


def as_points(points: ArrayLike) -> FloatArray:
    """Map-frame points as an `(N, 3)` float64 array (a single `(3,)` point becomes `(1, 3)`)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1 and p.shape == (3,):
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3:
        raise MapError(f"points must have shape (N, 3) (map frame, z AMSL), got {p.shape}")
    return p


def checked_margin(name: str, value: float) -> float:
    """A safety margin in metres: finite and >= 0 (the message names the field and value)."""
    v = float(value)
    if not math.isfinite(v) or v < 0:
        raise MapError(f"{name} must be finite and >= 0, got {value!r}")
    return v
