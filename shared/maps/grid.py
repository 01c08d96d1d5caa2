"""Validation shared by the gridded layers (`WindMap`, `PollutionGrid`): axes and node values.

Both raise `MapError` naming the layer, the field and the first offending index and value.
"""

from __future__ import annotations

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
