"""The terrain envelope's max-filter over the margin disc (`shared.maps.dilation`)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shared.maps.dilation import dilated_terrain, disc_max_filter, disc_row_spans
from shared.maps.errors import MapError
from shared.maps.terrain import Terrain


def _brute(e: np.ndarray, dx: float, dy: float, r: float) -> np.ndarray:
    ny, nx = e.shape
    jj, ii = np.mgrid[0:ny, 0:nx]
    out = np.empty_like(e)
    for j in range(ny):
        for i in range(nx):
            inside = ((ii - i) * dx) ** 2 + ((jj - j) * dy) ** 2 <= r * r * (1 + 1e-9)
            out[j, i] = e[inside].max()
    return out


@settings(derandomize=True, max_examples=60, deadline=None)
@given(st.integers(1, 14), st.integers(1, 14), st.floats(1.0, 100.0), st.floats(1.0, 100.0),
       st.floats(0.0, 400.0), st.integers(0, 2**31))
def test_equals_the_brute_force_disc_maximum(ny: int, nx: int, dx: float, dy: float, r: float,
                                             seed: int) -> None:
    e = np.random.default_rng(seed).normal(1000.0, 300.0, (ny, nx)).astype(np.float32)
    out = disc_max_filter(e, dx, dy, r)
    assert out.dtype == np.float32 and out.shape == e.shape
    assert np.array_equal(out, _brute(e, dx, dy, r))


def test_disc_row_spans() -> None:
    k, w = disc_row_spans(90.0, 90.0, 200.0)
    assert k.tolist() == [-2, -1, 0, 1, 2] and w.tolist() == [0, 1, 2, 1, 0]
    k, w = disc_row_spans(10.0, 30.0, 30.0)         # a node exactly on the circle is inside
    assert k.tolist() == [-1, 0, 1] and w.tolist() == [0, 3, 0]


def test_zero_radius_is_the_identity_and_the_input_is_untouched() -> None:
    e = np.arange(12.0, dtype=np.float32).reshape(3, 4)
    keep = e.copy()
    assert np.array_equal(disc_max_filter(e, 1.0, 1.0, 0.0), e)
    disc_max_filter(e, 1.0, 1.0, 5.0)
    assert np.array_equal(e, keep)
    t = Terrain(x_m=np.arange(4.0) * 90, y_m=np.arange(3.0) * 90, elev_m=e)
    assert dilated_terrain(t, 0.0) is t
    d = dilated_terrain(t, 100.0)
    assert isinstance(d, Terrain) and np.array_equal(d.x_m, t.x_m)
    assert d.elev_m[0, 0] == 4.0 and d.elev_m[2, 3] == 11.0   # (0, 0): the node above it


def test_bad_input_names_the_field() -> None:
    e = np.zeros((3, 3), dtype=np.float32)
    with pytest.raises(MapError, match="radius_m must be finite and >= 0, got -1"):
        disc_max_filter(e, 1.0, 1.0, -1.0)
    with pytest.raises(MapError, match="dx_m must be finite and > 0, got 0.0"):
        disc_max_filter(e, 0.0, 1.0, 10.0)
    with pytest.raises(MapError, match=r"elev_m must be a non-empty \(ny, nx\) grid"):
        disc_max_filter(np.zeros(5), 1.0, 1.0, 10.0)
