"""Path quality metrics of section 5.2 and the flight-time bounds of 5.6.5 / eq. (5.11).

All take a polyline of waypoints `(N, 3)` in the map frame (or a simulated `Trajectory`'s
`pos_m`). SMOO should be computed on a down-sampled path (the thesis re-samples at 500 m).
"""

from __future__ import annotations

import math
from typing import Optional, Protocol

import numpy as np

from shared.flight.energy import WindField, eee_wh
from shared.flight.errors import FlightError
from shared.flight.guidance import validate_waypoints
from shared.flight.params import TWIN_STRATOS, AircraftParams


class CollisionCounter(Protocol):
    """Anything with `count_collisions(points (N, 3)) -> int` (a `shared.maps.ObstacleMap`)."""

    def count_collisions(self, points: np.ndarray) -> int: ...


def len_m(pos_m: np.ndarray) -> float:
    """LEN, eq. (5.1): sum of the Euclidean lengths of the segments."""
    w = validate_waypoints(pos_m, "pos_m")
    return float(np.sum(np.linalg.norm(np.diff(w, axis=0), axis=1)))


def smoo(pos_m: np.ndarray) -> float:
    """SMOO, eq. (5.2): 1 - sum |angle between consecutive segments| / (pi (N - 2)).

    1 for a straight line, 0.5 for constant pi/2 turns, 0 for reversals. Zero-length segments
    are dropped first; a path with fewer than three distinct points is straight (1.0).
    """
    w = validate_waypoints(pos_m, "pos_m")
    d = np.diff(w, axis=0)
    n = np.linalg.norm(d, axis=1)
    d = d[n > 1e-9] / n[n > 1e-9, None]
    if len(d) < 2:
        return 1.0
    # the unsigned angle in 3D, atan2(|a x b|, a.b), is accurate near 0 and pi
    cross = np.linalg.norm(np.cross(d[:-1], d[1:]), axis=1)
    dot = np.sum(d[:-1] * d[1:], axis=1)
    ang = np.arctan2(cross, dot)
    return float(1.0 - np.sum(np.abs(ang)) / (math.pi * len(ang)))


def npts(pos_m: np.ndarray) -> int:
    """NPTS, eq. (5.3): the number of waypoints."""
    return int(validate_waypoints(pos_m, "pos_m").shape[0])


def ft_s(t_s: np.ndarray) -> float:
    """FT: the time from the first to the last sample of a simulated flight, s."""
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1 or len(t) < 1 or not np.all(np.isfinite(t)):
        raise FlightError(f"t_s must be a non-empty finite 1-D array, got {t_s!r}")
    return float(t[-1] - t[0])


def ncol(pos_m: np.ndarray, obstacles: CollisionCounter) -> int:
    """NCOL, eq. (5.4): the number of waypoints inside an obstacle of the map."""
    w = validate_waypoints(pos_m, "pos_m")
    if not callable(getattr(obstacles, "count_collisions", None)):
        raise FlightError(f"obstacles must have count_collisions(points), got {obstacles!r}")
    return int(obstacles.count_collisions(w))


def eee_path_wh(pos_m: np.ndarray, params: AircraftParams = TWIN_STRATOS,
                wind: Optional[WindField] = None, t_s: float = 0.0) -> float:
    """EEE, eqs. (5.5) / (5.6): see `shared.flight.energy.eee_wh`."""
    return eee_wh(pos_m, params, wind, t_s)


def _check_pos(name: str, v: float) -> float:
    f = float(v)
    if not (math.isfinite(f) and f > 0.0):
        raise FlightError(f"{name} must be finite and > 0, got {v!r}")
    return f


def ft_bound_s(start_m: np.ndarray, goal_m: np.ndarray, s_m: float,
               va_mps: float = 22.0) -> float:
    """Flight-time bound of 5.6.5: FT <= s_m |w_s w_g| / v_a (3D distance).

    Tabs. 5.18, 5.20, 5.22 give 1024 s, 5185 s and 1535 s for s_m = 2, 6, 3."""
    a = np.asarray(start_m, dtype=float).reshape(-1)[:3]
    b = np.asarray(goal_m, dtype=float).reshape(-1)[:3]
    validate_waypoints(np.stack([a, b]), "start_m/goal_m")
    return _check_pos("s_m", s_m) * float(np.linalg.norm(b - a)) / _check_pos("va_mps", va_mps)


def ft_bound_eq511_s(waypoints_m: np.ndarray, s_m: float,
                     params: AircraftParams = TWIN_STRATOS) -> float:
    """Flight-time bound of eq. (5.11) for paths that change altitude.

    FT <= s_m / v_a sum_n (horizontal_n + (w_n^z - w_{n+1}^z) / sin(gamma_n)), v_a and the
    limits from the aircraft profile ``params``. The thesis prints the case without its
    comparison ("gamma_min if w_n^z - w_{n+1}^z, gamma_max otherwise"). The reading that makes
    every vertical term positive and agrees with the text's "slow climb rate" (5.7.2): a climb
    counts |dz| / sin(climb limit) (Twin Stratos pi/90: 28.7 |dz|), a descent
    |dz| / sin(descent limit) (pi/12: 3.9 |dz|).
    """
    w = validate_waypoints(waypoints_m)
    if not isinstance(params, AircraftParams):
        raise FlightError(f"params must be AircraftParams, got {params!r}")
    sm = _check_pos("s_m", s_m)
    d = np.diff(w, axis=0)
    horiz = np.hypot(d[:, 0], d[:, 1])
    dz_down = w[:-1, 2] - w[1:, 2]                      # w_n^z - w_{n+1}^z
    vert = np.where(dz_down < 0.0, -dz_down / math.sin(params.climb_max_rad),
                    dz_down / math.sin(params.descent_max_rad))
    return sm / params.va_cmd_mps * float(np.sum(horiz + vert))
