"""The altitudes the autopilot flies between local waypoints, and the waypoints that keep it on
or above the verified path (used by `LocalPathPlanner` in wind).

An autopilot flying a waypoint mission (PX4's fixed-wing navigator; the SIL, `shared.sil.mission`)
commands the altitude of the waypoint it flies *to* for the whole leg, and climbs or dives
towards it at its limits at once. On a descent it therefore goes down up to one waypoint step
early: with waypoints every 100 m on a 9 deg dive, 16 m below the plan, beyond the 15 m the
planner leaves for its follower over a crest (`docs/lpp.md`). Two pure functions:

* `lifted_waypoints`: the local waypoints with every waypoint's altitude raised to the highest
  altitude of the path on the leg that ends there (the start and the goal keep theirs), so the
  altitude the autopilot commands on a leg is never below the path on that leg: descents are
  flown one step late instead of one step early; climbs (at most 2 deg, the path's own limit)
  are unchanged.
* `commanded_ceiling_m`: for the dense verification samples of a path, an upper bound of the
  altitude the autopilot may command there (the highest path altitude within one waypoint
  step along the path), so the lifted profile can be checked against the obstacle map too
  (a no-fly zone's floor overhead).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from shared.flight import Envelope
from shared.flight.dubins import dubins_airplane_sample

FloatArray = NDArray[np.float64]


def lifted_waypoints(vertices: FloatArray, env: Envelope, spacing_m: float,
                     step_m: float) -> FloatArray:
    """The Dubins airplane path through ``vertices`` (K, 4) sampled every at most ``spacing_m``
    (as `shared.flight.dubins_path_through`), each waypoint's altitude raised to the highest
    altitude of the path (sampled every ``step_m``) on the leg that ends at it; the first and
    the last waypoint unchanged. Both samplings divide every Dubins leg evenly, so a waypoint's
    position along its leg is its index fraction."""
    v = np.asarray(vertices, dtype=np.float64)
    wp, woff = dubins_airplane_sample(v[:-1], v[1:], env, spacing_m)
    sp, soff = dubins_airplane_sample(v[:-1], v[1:], env, step_m)
    out = wp.copy()
    for leg in range(len(v) - 1):
        w0, w1 = int(woff[leg]), int(woff[leg + 1])
        s0, s1 = int(soff[leg]), int(soff[leg + 1])
        n_w, n_s = w1 - w0, s1 - s0
        if n_w < 2 or n_s < 2:
            continue
        u = np.linspace(0.0, 1.0, n_w)
        z = sp[s0:s1, 2]
        # the leg from waypoint k-1 to k: both ends and the samples at fractions between
        lo = np.ceil(u[:-1] * (n_s - 1) - 1e-9).astype(np.intp)
        hi = np.floor(u[1:] * (n_s - 1) + 1e-9).astype(np.intp)
        top = np.array([z[a:b + 1].max() if b >= a else -np.inf for a, b in zip(lo, hi)])
        ends = np.maximum(wp[w0:w1 - 1, 2], wp[w0 + 1:w1, 2])
        out[w0 + 1:w1, 2] = np.maximum(ends, top)
    keep = np.ones(len(out), dtype=bool)
    keep[woff[1:-1]] = False          # each joint once, as dubins_path_through
    out = out[keep]
    out[0, 2], out[-1, 2] = v[0, 2], v[-1, 2]
    return out


def commanded_ceiling_m(samples: FloatArray, spacing_m: float) -> FloatArray:
    """Per sample (M, >= 3) of a path, the highest path altitude within ``spacing_m`` of it
    along the path (arc length from the sample chords): at least the altitude
    `lifted_waypoints` makes the autopilot command there."""
    p = np.asarray(samples, dtype=np.float64)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p[:, :3], axis=0), axis=1))])
    lo = np.searchsorted(s, s - spacing_m, side="left")
    hi = np.searchsorted(s, s + spacing_m, side="right")
    k = int(max(np.max(hi - np.arange(len(s))), np.max(np.arange(len(s)) - lo) + 1, 1))
    z = np.pad(p[:, 2], (k, k), mode="edge")
    win = np.lib.stride_tricks.sliding_window_view(z, 2 * k + 1)
    return win.max(axis=1)
