"""Plans that hold in wind: the wind-safe turn radius and the ground-track check (eqs. 2.1, 2.2,
3.9, 5.9). Pure, numpy; shared by the GPP (`gcs.gpp.build`) and the LPP (`onboard.lpp`).

Planned paths are *ground* tracks: the autopilot's L1 follower holds ground-frame waypoints. In
a wind ``w`` the ground speed along a course chi is the wind triangle of eq. (2.2),
``v_g d - w = v_a a`` (|a| = 1, d the unit ground direction), so a turn flown downwind is
faster over the ground and needs more bank for the same ground radius. The kinematic model of
eq. (5.9) turns the course at ``chi_dot = g cos(chi - psi) tan(phi) / v_g``; a ground arc of
radius R (course rate ``v_g cos(gamma) / R``) therefore needs

    tan(phi) = v_g^2 cos(gamma) / (g R cos(chi - psi))                                   (1)

which at the downwind point (psi = chi, v_g = v_a + |w|) is ``(v_a + |w|)^2 / (g R)``.

* `wind_safe_radius_m`: the radius a ground arc needs at full bank downwind, ``(v_a + w_max)^2
  / (g tan(phi_max))`` with ``w_max`` the strongest horizontal wind the path may meet
  (`max_wind_mps`); still air gives the aircraft's R_min (469.6 m for Twin Stratos).
* `check_ground_track`: a sampled ground track against the 4D wind of eq. (3.9) along it, at the
  times the aircraft gets there (t accumulates ds / v_g): the wind triangle must have a
  solution with a ground speed above ``vg_min_mps`` (a headwind as strong as the airspeed
  holds no track), and the bank of (1) must stay within ``phi_max``. A track that passes is the
  one the aircraft can hold (its follower error aside); the flight-path limits of eq. (5.9)
  bound the inertial path angle, which the Dubins airplane path already keeps.

The wind at per-point times is read as eq. (3.9) defines it, by slices: the map's scalar-time
query at the two forecast times bracketing each point, blended linearly in time
(`wind_at_times`). Same values as the map's per-point-time query, without its compiled kernel
(numba, which the aircraft's install does not hold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.flight.envelope import Envelope
from shared.flight.errors import FlightError
from shared.flight.model import ground_speed_array
from shared.flight.params import G_MPS2, AircraftParams

FloatArray = NDArray[np.float64]

#: a ground track needs at least this ground speed to be held (m/s); below it the wind blows
#: the aircraft back (the plant's own floor, `shared.flight.model.VG_MIN_MPS`, is 0.5 m/s)
VG_HOLD_MIN_MPS = 2.0
#: tolerance on the bank of eq. (1): finite-difference curvature of sampled arcs
BANK_SLACK = 1.01


def max_wind_mps(wind: Any, z_lo_m: float, z_hi_m: float,
                 box_m: tuple[float, float, float, float] | None = None) -> float:
    """Largest horizontal wind speed (m/s) of the wind map's nodes between ``z_lo_m`` and
    ``z_hi_m`` AMSL (and the nodes bracketing them), at every time; within ``box_m`` (x0, x1,
    y0, y1, map metres, with the bracketing nodes) if given. None (no wind) gives 0.

    ``wind`` is a `shared.maps.WindMap` (its axes ``x_m``, ``y_m``, ``z_m`` and the node values
    ``wind_enu_mps`` (nx, ny, nz, nt, 3))."""
    if wind is None:
        return 0.0

    def span(axis: Any, lo: float, hi: float) -> slice:
        a = np.asarray(axis)
        i = max(0, int(np.searchsorted(a, lo, side="right")) - 1)
        j = min(a.size, int(np.searchsorted(a, hi, side="left")) + 1)
        return slice(i, max(j, i + 1))

    sx = sy = slice(None)
    if box_m is not None:
        sx = span(wind.x_m, box_m[0], box_m[1])
        sy = span(wind.y_m, box_m[2], box_m[3])
    v = np.asarray(wind.wind_enu_mps)[sx, sy, span(wind.z_m, z_lo_m, z_hi_m)]
    return float(np.max(np.hypot(v[..., 0], v[..., 1]))) if v.size else 0.0


def wind_safe_radius_m(params: AircraftParams, wind_mps: float) -> float:
    """The ground-track turn radius the aircraft holds downwind at full bank in a wind of
    ``wind_mps``: ``(v_a + w)^2 / (g tan(phi_max))`` (module docstring, eq. 1); ``w`` = 0 gives
    ``params.r_min_m``."""
    w = float(wind_mps)
    if not (math.isfinite(w) and w >= 0.0):
        raise FlightError(f"wind_mps must be finite and >= 0, got {wind_mps!r}")
    if w == 0.0:
        return params.r_min_m
    return max((params.va_cmd_mps + w) ** 2 / (G_MPS2 * math.tan(params.phi_max_rad)),
               params.r_min_m)


def wind_safe_envelope(envelope: Envelope, params: AircraftParams, wind_mps: float,
                       round_m: float = 0.0) -> Envelope:
    """``envelope`` with its turn radius raised to `wind_safe_radius_m` (rounded up to a
    multiple of ``round_m`` when > 0); the flight-path limits kept. Zero wind returns
    ``envelope`` itself."""
    r = wind_safe_radius_m(params, wind_mps)
    if r <= envelope.r_min_m:
        return envelope
    if round_m > 0.0:
        r = math.ceil(r / round_m) * round_m
    return Envelope(r, envelope.gamma_min_rad, envelope.gamma_max_rad)


@dataclass(frozen=True)
class GroundTrackCheck:
    """`check_ground_track`'s answer: ``ok``, the reason when not, the flight time along the
    track in the wind (s), the lowest ground speed (m/s) and the largest bank of eq. (1) (rad)."""

    ok: bool
    reason: str
    ft_s: float
    vg_min_mps: float
    bank_max_rad: float


def wind_at_times(wind: Any, points_m: FloatArray, t_s: FloatArray) -> FloatArray:
    """Wind (N, 3) at ``points_m`` (N, 3) and per-point mission times ``t_s`` (N,): the
    scalar-time query of ``wind`` at the forecast times bracketing each point, linear in time
    between them (clamped to the first / last), which is the 4D linear interpolation of eq. 3.9."""
    p = np.asarray(points_m, dtype=np.float64).reshape(-1, 3)
    t = np.asarray(t_s, dtype=np.float64).reshape(-1)
    nodes = np.asarray(getattr(wind, "t_s", np.zeros(1)), dtype=np.float64)
    if nodes.size < 2 or len(p) == 0:
        return np.asarray(wind.wind_enu_mps_at(p, float(t[0]) if len(t) else 0.0)).reshape(-1, 3)
    tc = np.clip(t, nodes[0], nodes[-1])
    k = np.clip(np.searchsorted(nodes, tc, side="right") - 1, 0, nodes.size - 2)
    out = np.empty((len(p), 3))
    for kk in np.unique(k):
        sel = k == kk
        t0, t1 = float(nodes[kk]), float(nodes[kk + 1])
        a = np.asarray(wind.wind_enu_mps_at(p[sel], t0)).reshape(-1, 3)
        b = np.asarray(wind.wind_enu_mps_at(p[sel], t1)).reshape(-1, 3)
        f = ((tc[sel] - t0) / (t1 - t0))[:, None]
        out[sel] = a + f * (b - a)
    return out


def check_ground_track(points_m: FloatArray, wind: Any, t0_s: float, params: AircraftParams,
                       vg_min_mps: float = VG_HOLD_MIN_MPS) -> GroundTrackCheck:
    """Can the aircraft hold the sampled ground track ``points_m`` (N >= 2, x, y, z AMSL map
    metres, closely sampled, e.g. every 15 m) in ``wind`` (``wind_enu_mps_at(points, t_s)``,
    eq. 3.9) starting at mission time ``t0_s``? See the module docstring: the wind triangle (eq.
    2.2) at every segment, the times t0 + sum ds / v_g (two passes: the wind at t0, then at the
    arrival times), the bank of eq. (1) from the course change between segments."""
    p = np.asarray(points_m, dtype=np.float64)[:, :3]
    if p.ndim != 2 or p.shape[0] < 2 or not np.all(np.isfinite(p)):
        raise FlightError(f"points_m must be a finite (N >= 2, 3) array, got shape {p.shape}")
    d = np.diff(p, axis=0)
    ds_h = np.hypot(d[:, 0], d[:, 1])
    keep = ds_h > 1e-6
    d, ds_h = d[keep], ds_h[keep]
    mid = 0.5 * (p[:-1] + p[1:])[keep]
    if not len(d):
        return GroundTrackCheck(True, "", 0.0, params.va_cmd_mps, 0.0)
    chi = np.arctan2(d[:, 0], d[:, 1])
    gamma = np.arctan2(d[:, 2], ds_h)
    ds = np.hypot(ds_h, d[:, 2])
    va = params.va_cmd_mps
    t = np.full(len(d), float(t0_s))
    for _ in range(2):
        w = wind_at_times(wind, mid, t)
        vg = ground_speed_array(va, chi, gamma, w, vg_min_mps=0.0)
        dt = ds / np.maximum(vg, 1e-3)
        t = float(t0_s) + np.concatenate([[0.0], np.cumsum(dt)[:-1]]) + 0.5 * dt
    ft = float(np.sum(dt))
    k = int(np.argmin(vg))
    if vg[k] < vg_min_mps:
        x, y, z = mid[k]
        return GroundTrackCheck(False, f"ground speed {vg[k]:.1f} m/s at ({x:.0f}, {y:.0f}, "
                                f"{z:.0f}) m (wind {np.hypot(w[k, 0], w[k, 1]):.1f} m/s, airspeed "
                                f"{va:.1f} m/s): the track cannot be held", ft, float(vg[k]), 0.0)
    # eq. (1) at the joints of consecutive segments: course rate = d(chi)/ds * v_g cos(gamma)
    dchi = np.remainder(np.diff(chi) + math.pi, 2.0 * math.pi) - math.pi
    kappa = np.abs(dchi) / (0.5 * (ds_h[:-1] + ds_h[1:]))
    vg_j = 0.5 * (vg[:-1] + vg[1:])
    w_j = 0.5 * (w[:-1] + w[1:])
    chi_j = chi[:-1] + 0.5 * dchi
    cg = np.cos(0.5 * (gamma[:-1] + gamma[1:]))
    ae = vg_j * np.sin(chi_j) * cg - w_j[:, 0]                 # the air vector, eq. (2.2)
    an = vg_j * np.cos(chi_j) * cg - w_j[:, 1]
    c = (np.sin(chi_j) * ae + np.cos(chi_j) * an) / np.maximum(np.hypot(ae, an), 1e-9)
    tan_phi = vg_j ** 2 * cg * kappa / (G_MPS2 * np.maximum(c, 0.1))
    bank = np.arctan(tan_phi) if len(tan_phi) else np.zeros(1)
    j = int(np.argmax(bank))
    if tan_phi.size and tan_phi[j] > math.tan(params.phi_max_rad) * BANK_SLACK:
        x, y, z = 0.5 * (mid[j] + mid[j + 1])
        return GroundTrackCheck(False, f"the turn at ({x:.0f}, {y:.0f}, {z:.0f}) m needs "
                                f"{math.degrees(bank[j]):.1f} deg of bank (limit "
                                f"{math.degrees(params.phi_max_rad):.1f} deg) at ground speed "
                                f"{vg_j[j]:.1f} m/s", ft, float(vg[k]), float(bank[j]))
    return GroundTrackCheck(True, "", ft, float(vg[k]), float(bank[j]))
