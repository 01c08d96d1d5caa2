"""Compiled per-segment pass of the GPP cost function (`GppProblem.evaluate`).

`leg_segments` turns the sampled legs of a population (~200,000 points per 300 candidates at
100 m) into what the criteria need, in one pass: every segment's ``dx, dy, dz``, horizontal and
3D length, altitude of its midpoint, each leg's length (eq. 4.10), and the wind anchors (every
k-th segment of a leg, eq. 4.11 and 5.7.1: its midpoint, its distance from the leg's start, and
for every segment the index of the anchor whose wind it holds). In numpy this took ~25 array
passes over the segments (differences, boolean compression, two hypot, bincounts, cumulative
sums, the anchor bookkeeping).

Loaded only by the ground station (numba, see `shared.flight.dubins_kernel`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["leg_segments"]


@njit(cache=True, nogil=True)
def leg_segments(x: NDArray[np.float64], y: NDArray[np.float64], z: NDArray[np.float64],
                 off: NDArray[np.int64], k: int, a_off: NDArray[np.int64],
                 dx: NDArray[np.float64], dy: NDArray[np.float64], dz: NDArray[np.float64],
                 dh: NDArray[np.float64], ds: NDArray[np.float64], midz: NDArray[np.float64],
                 anchor: NDArray[np.int64], leg_len: NDArray[np.float64],
                 mid_a: NDArray[np.float64], dist_a: NDArray[np.float64]) -> None:
    """Fill the segment arrays ``(S,)`` (S = sum over legs of samples - 1, leg by leg), the leg
    lengths ``(L,)`` and the anchor arrays ``mid_a (A, 3)``, ``dist_a (A,)`` for legs whose
    samples are ``off[l]:off[l + 1]``; leg ``l``'s anchors are ``a_off[l]:a_off[l + 1]``, one
    per ``k`` segments."""
    e = 0
    for leg in range(off.size - 1):
        i0 = off[leg]
        acc = 0.0
        for i in range(i0, off[leg + 1] - 1):
            ex = x[i + 1] - x[i]
            ey = y[i + 1] - y[i]
            ez = z[i + 1] - z[i]
            h = math.hypot(ex, ey)
            d = math.hypot(h, ez)
            dx[e], dy[e], dz[e], dh[e], ds[e] = ex, ey, ez, h, d
            mz = z[i] + 0.5 * ez
            midz[e] = mz
            m = i - i0
            a = a_off[leg] + m // k
            anchor[e] = a
            if m % k == 0:
                mid_a[a, 0] = x[i] + 0.5 * ex
                mid_a[a, 1] = y[i] + 0.5 * ey
                mid_a[a, 2] = mz
                dist_a[a] = acc
            acc += d
            e += 1
        leg_len[leg] = acc
