"""Deterministic synthetic mountain terrain: the embedded default map for a new user.

The ground is a continuous function of the map-frame position (x east, y north, metres from the
map origin) and a seed, so the same seed gives the same ground at the same point whatever box or
grid spacing is asked for:

    r(x, y) = sum_k H_k exp(-(xi_k^2 / (2 a_k^2) + eta_k^2 / (2 b_k^2)))      (hills)
    s(x, y) = W softplus((r - OFFSET_M) / W)                                 (valley floors)
    z(x, y) = BASE_M + TOP_M tanh(s / TOP_M) + clip(t, +-180 m) (1 - exp(-s / 200 m))

``r`` is a sum of anisotropic (ridge-like, elongated up to 2.5:1) Gaussian hills, rotated at
random. The plane is tiled into square cells; each cell draws its hills from a generator seeded
by ``(seed, scale, cell index)``. Two scales are summed: massifs (cells of 20 km, widths 4-8 km,
heights 500-1400 m) and ridges/peaks (cells of 6 km, widths 0.8-2.5 km, heights 150-700 m). A
hill's steepest slope is 0.61 H / a; with H / a <= 0.6 a single ridge stays below 20 deg and
overlapping ones reach about 28-38 deg (measured over seeds 1-7 at 100 m), like the steepest
slopes of the Beskids and Tatras. Subtracting OFFSET_M and a smooth clamp give flat valley floors
at BASE_M = 300 m (like the Sola valley at Żywiec); the tanh caps summits near 2300-2500 m (the
Tatras). Median elevation about 950 m. ``t`` is a zero-mean texture of signed small hills (2 km
cells, widths 250-700 m, heights 40-140 m: knolls, spurs and gullies), faded out on the valley
floors. Measured at 60 m spacing over seeds 1-7: minimum 300 m, maximum 2190-2380 m, steepest
slope 34-37 deg.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["BASE_M", "synthetic_elevation_m"]

BASE_M = 300.0

# (cell size [m], hills per cell, height range [m], minor width range [m], max H / a)
_SCALES = (
    (20_000.0, 1, (500.0, 1400.0), (4_000.0, 8_000.0), 0.25),
    (6_000.0, 2, (150.0, 700.0), (800.0, 2_500.0), 0.6),
)
# Zero-mean small-scale texture (signed hills): knolls, spurs and gullies on the slopes.
_TEXTURE = (2_000.0, 2, (40.0, 140.0), (250.0, 700.0), 0.3)
_TEXTURE_FADE_M = 200.0
_TEXTURE_MAX_M = 180.0        # < _TEXTURE_FADE_M, so the ground never dips below BASE_M
_MAX_ELONGATION = 2.5
OFFSET_M = 1000.0
TOP_M = 2300.0
_FLOOR_WIDTH_M = 100.0
_REACH_SIGMA = 4.0           # a hill is evaluated within 4 sigma of its centre (3e-4 of its height)


def _zigzag(i: int) -> int:
    """Map an integer to a non-negative one (0, -1, 1, -2, ... -> 0, 1, 2, 3, ...) for SeedSequence."""
    return 2 * i if i >= 0 else -2 * i - 1


def synthetic_elevation_m(x_m: NDArray[np.float64], y_m: NDArray[np.float64],
                          seed: int) -> NDArray[np.float64]:
    """Elevation AMSL [m], shape (len(y_m), len(x_m)), of the synthetic world ``seed`` on the grid
    of map-frame axes ``x_m`` (east) and ``y_m`` (north), both increasing."""
    x = np.asarray(x_m, dtype=np.float64)
    y = np.asarray(y_m, dtype=np.float64)
    r = np.zeros((y.size, x.size))
    for scale_index, scale in enumerate(_SCALES):
        _add_hills(r, x, y, int(seed), scale_index, scale, signed=False)
    texture = np.zeros_like(r)
    _add_hills(texture, x, y, int(seed), len(_SCALES), _TEXTURE, signed=True)
    w = _FLOOR_WIDTH_M
    s = w * np.logaddexp(0.0, (r - OFFSET_M) / w)            # smooth max(r - OFFSET_M, 0)
    # Texture fades out on the valley floors; clipped to an amplitude A < _TEXTURE_FADE_M = F the
    # ground never dips below BASE_M (d/ds of s - A (1 - exp(-s / F)) > 0 for A < F).
    np.clip(texture, -_TEXTURE_MAX_M, _TEXTURE_MAX_M, out=texture)
    return BASE_M + TOP_M * np.tanh(s / TOP_M) + texture * -np.expm1(-s / _TEXTURE_FADE_M)


def _add_hills(r: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64], seed: int,
               scale_index: int, scale: tuple[float, int, tuple[float, float],
                                              tuple[float, float], float], signed: bool) -> None:
    cell_m, per_cell, (h_lo, h_hi), (a_lo, a_hi), max_ratio = scale
    reach = _REACH_SIGMA * a_hi * _MAX_ELONGATION
    ci0, ci1 = math.floor((x[0] - reach) / cell_m), math.floor((x[-1] + reach) / cell_m)
    cj0, cj1 = math.floor((y[0] - reach) / cell_m), math.floor((y[-1] + reach) / cell_m)
    for ci in range(ci0, ci1 + 1):
        for cj in range(cj0, cj1 + 1):
            rng = np.random.default_rng([seed & 0xFFFFFFFF, scale_index, _zigzag(ci), _zigzag(cj)])
            cx = (ci + rng.random(per_cell)) * cell_m
            cy = (cj + rng.random(per_cell)) * cell_m
            a = rng.uniform(a_lo, a_hi, per_cell)
            b = a * rng.uniform(1.0, _MAX_ELONGATION, per_cell)
            h = np.minimum(rng.uniform(h_lo, h_hi, per_cell), max_ratio * a)
            theta = rng.uniform(0.0, math.pi, per_cell)
            if signed:
                h = h * np.where(rng.random(per_cell) < 0.5, -1.0, 1.0)
            for k in range(per_cell):              # loop over hills; each is vectorised over its window
                _add_hill(r, x, y, float(cx[k]), float(cy[k]), float(a[k]), float(b[k]),
                          float(h[k]), float(theta[k]))


def _add_hill(z: NDArray[np.float64], x: NDArray[np.float64], y: NDArray[np.float64], cx: float,
              cy: float, a: float, b: float, h: float, theta: float) -> None:
    r = _REACH_SIGMA * b
    i0, i1 = np.searchsorted(x, [cx - r, cx + r])
    j0, j1 = np.searchsorted(y, [cy - r, cy + r])
    if i0 >= i1 or j0 >= j1:
        return
    dx = x[i0:i1] - cx
    dy = y[j0:j1, None] - cy
    c, s = math.cos(theta), math.sin(theta)
    xi = dx * c + dy * s                           # along the minor axis a
    eta = dy * c - dx * s                          # along the ridge (major axis b)
    z[j0:j1, i0:i1] += h * np.exp(-0.5 * ((xi / a) ** 2 + (eta / b) ** 2))
