"""Compiled per-segment pass of the GPP cost function (`GppProblem.evaluate`).

`leg_segments` turns the sampled legs of a population (~200,000 points per 300 candidates at
100 m) into what the criteria need, in one pass: every segment's ``dx, dy, dz``, horizontal and
3D length, altitude of its midpoint, each leg's length (eq. 4.10), and the wind anchors (every
k-th segment of a leg, eq. 4.11 and 5.7.1: its midpoint, its distance from the leg's start, and
for every segment the index of the anchor whose wind it holds). In numpy this took ~25 array
passes over the segments (differences, boolean compression, two hypot, bincounts, cumulative
sums, the anchor bookkeeping).

`warm_up` compiles (or loads from numba's cache) every kernel of the cost function before a plan
starts, so compilation never counts against a plan's CT or deadline (`stratos-gcs warmup`).

Loaded only by the ground station (numba, see `shared.flight.dubins_kernel`).
"""

from __future__ import annotations

import importlib
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["KernelWarmup", "leg_segments", "warm_up"]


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


# ------------------------------------------------------------------------------ warm-up
#: The modules of every numba kernel the GPP's cost function calls.
KERNEL_MODULES = ("shared.flight.dubins_kernel", "shared.maps.wind_kernel", "gcs.gpp.kernels")
WARMUP_CANDIDATES = 64


@dataclass(frozen=True)
class KernelWarmup:
    """The kernels of this process after `warm_up`: compiled here (``compiled``, the first run
    after an install or a source change) or loaded from numba's cache (``loaded``); the wall time
    of the warm-up and the cache folders (numba's choice: the package's ``__pycache__`` when it is
    writable, else the user's cache folder; ``$NUMBA_CACHE_DIR`` when set)."""

    compiled: tuple[str, ...]
    loaded: tuple[str, ...]
    seconds: float
    cache_dirs: tuple[str, ...]

    def to_dict(self) -> dict[str, Any]:
        return {"compiled": list(self.compiled), "loaded": list(self.loaded),
                "seconds": round(self.seconds, 3), "cache_dirs": list(self.cache_dirs)}


def dispatchers() -> dict[str, Any]:
    """Every numba kernel of `KERNEL_MODULES` by dotted name (imports numba)."""
    from numba.core.registry import CPUDispatcher
    out = {}
    for name in KERNEL_MODULES:
        module = importlib.import_module(name)
        for attr, obj in vars(module).items():
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == name:
                out[f"{name}.{attr}"] = obj
    return out


def warm_up(problem: Any) -> KernelWarmup:
    """Compile, or load from numba's cache, every kernel ``problem.evaluate`` calls, so that no
    compilation happens inside an optimizer run (its CT, or a deadline). Evaluates the template
    and `WARMUP_CANDIDATES` uniform candidates of a generator of its own (the plan's generator is
    untouched: a plan does not depend on whether the kernels were warm). Blocking: ~20 s of CPU
    on the first run after an install, well under a second afterwards."""
    t0 = time.perf_counter()
    rng = np.random.default_rng(0)
    problem.evaluate(np.vstack([problem.template()[None, :],
                                problem.bounds.uniform(rng, WARMUP_CANDIDATES)]))
    kernels = dispatchers()
    compiled = tuple(n for n, d in kernels.items() if d.stats.cache_misses)
    loaded = tuple(n for n, d in kernels.items() if d.stats.cache_hits and not d.stats.cache_misses)
    dirs = tuple(sorted({str(d.stats.cache_path) for d in kernels.values()}))
    return KernelWarmup(compiled, loaded, time.perf_counter() - t0, dirs)
