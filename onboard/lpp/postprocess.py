"""Post-processing of a raw tree path: Algorithm 6 smoothing, the Dubins airplane path through the
remaining vertices, and the exact verification (sections 4.5.3, 5.6.2).

Everything here uses our own exact Dubins airplane paths (`shared.flight`, Owen et al. with the
asymmetric Twin Stratos envelope) sampled every ``verify_step_m`` against the exact obstacle map:
OMPL's lengths and interpolation are never trusted (ompl.md). Pure numpy, no OMPL.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from shared.flight import Envelope, FlightError
from shared.flight.dubins import dubins_airplane_path, dubins_path_through

FloatArray = NDArray[np.float64]
FreeFn = Callable[[FloatArray], NDArray[np.bool_]]


def segment_free(a: FloatArray, b: FloatArray, env: Envelope, is_free: FreeFn, step_m: float) -> bool:
    """PATHFEASIBLE of Algorithms 5-7: the shortest admissible Dubins airplane path a -> b sampled
    every ``step_m`` lies entirely in free space."""
    try:
        pts = dubins_airplane_path(a, b, env).sample(step_m)
    except FlightError:
        return False
    return bool(np.all(is_free(pts[:, :3])))


def smooth_algorithm6(poses: FloatArray, feasible: Callable[[FloatArray, FloatArray], bool],
                      stop: Callable[[], bool] | None = None) -> FloatArray:
    """Algorithm 6 (RRT smoothing, Beard & McLain [20]): keep w_start; from the current kept node
    try to reach node j+1 directly; when that is infeasible keep node j and continue from it.

    ``feasible(a, b)`` is the exact PATHFEASIBLE. If ``stop()`` fires, the remaining nodes are kept
    unchanged (the result is then less smooth, never less safe).
    """
    n = len(poses)
    if n <= 2:
        return poses.copy()
    kept = [poses[0]]
    j = 1                                   # index of the last node known reachable from kept[-1]
    while j < n - 1:
        if stop is not None and stop():
            kept.extend(poses[j:n - 1])
            break
        if not feasible(kept[-1], poses[j + 1]):
            kept.append(poses[j])
        j += 1
    kept.append(poses[-1])
    return np.asarray(kept, dtype=np.float64)


@dataclass(frozen=True)
class VerifiedPath:
    """A path that passed the exact check: vertices (K,4), dense samples (M,4), length (m)."""

    vertices: FloatArray
    samples: FloatArray
    length_m: float


def verify_through(vertices: FloatArray, env: Envelope, is_free: FreeFn,
                   step_m: float) -> tuple[VerifiedPath | None, str]:
    """Dubins airplane path through ``vertices`` sampled every ``step_m``; None + reason if any
    sample is not free (or a leg cannot be built)."""
    try:
        samples = dubins_path_through(vertices, env, step_m)
    except FlightError as exc:
        return None, f"Dubins path through {len(vertices)} vertices failed: {exc}"
    samples = np.asarray(samples, dtype=np.float64)
    if samples.ndim != 2 or samples.shape[0] < 2 or not np.all(np.isfinite(samples)):
        return None, "Dubins path through the vertices produced no finite samples"
    free = is_free(samples[:, :3])
    if not np.all(free):
        k = int(np.argmin(free))
        x, y, z = samples[k, :3]
        return None, f"sample {k} at ({x:.0f}, {y:.0f}, {z:.0f}) m collides"
    length = float(np.sum(np.linalg.norm(np.diff(samples[:, :3], axis=0), axis=1)))
    return VerifiedPath(np.asarray(vertices, dtype=np.float64), samples, length), ""
