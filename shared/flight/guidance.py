"""Nonlinear L1 guidance of Park, Deyst & How (2004) feeding the course loop of eq. (5.9).

The follower picks a reference point on the desired path at distance L1 from the aircraft, ahead
along the path (for a polyline this looks across the following legs, which is the paper's
anticipation of curved paths), and commands the lateral acceleration

    a_cmd = 2 v^2 sin(eta) / L1                                     (Park et al., eq. (1))

with v the horizontal *ground* velocity (wind-aware) and eta the angle from it to the L1 vector.
The kinematic model of eq. (5.9) takes a course command chi^c and turns it into a roll command
through g cos(chi - psi) / v_g tan(phi^c) = b_chi (chi^c - chi); we set
chi^c = chi + a_cmd / (v b_chi), so the course rate the model asks for is exactly a_cmd / v.

All functions are pure, on plain floats (called once per 0.05 s step, so no numpy here).
Horizontal geometry only: altitude is commanded separately (see `PolylineTracker`).
"""

from __future__ import annotations

import math
from typing import Tuple

import numpy as np

from shared.flight.errors import FlightError


#: gain of the orbit vector field (`orbit_course_command`), per unit of relative radial error
ORBIT_K = 2.0


def l1_course_command(px: float, py: float, ve: float, vn: float, chi: float,
                      ref_x: float, ref_y: float, b_chi: float) -> float:
    """Course command chi^c (rad, cw from north) steering the ground velocity (ve, vn) towards
    the reference point (ref_x, ref_y) by the L1 law; |L1| is the actual distance to it."""
    lx = ref_x - px
    ly = ref_y - py
    l1 = math.hypot(lx, ly)
    v = math.hypot(ve, vn)
    if l1 < 1e-9 or v < 1e-9:
        return chi
    # eta > 0 when the reference point is to the right (clockwise), i.e. chi must increase
    sin_eta = (vn * lx - ve * ly) / (v * l1)
    if ve * lx + vn * ly < 0.0:            # reference behind: command the full turn
        sin_eta = 1.0 if sin_eta >= 0.0 else -1.0
    a_cmd = 2.0 * v * v * sin_eta / l1     # Park et al. (2004)
    return chi + a_cmd / (v * b_chi)


def line_reference(px: float, py: float, ax: float, ay: float, bx: float, by: float,
                   l1_m: float) -> Tuple[float, float, float]:
    """L1 reference point on the infinite line a->b, ahead of the aircraft.

    Returns (ref_x, ref_y, t), t the along-track fraction of the aircraft's projection (0 at a,
    1 at b). When the aircraft is farther than L1 from the line the reference is its projection
    (the aircraft then heads perpendicularly towards the line)."""
    ux = bx - ax
    uy = by - ay
    seg = math.hypot(ux, uy)
    if seg < 1e-9:
        return bx, by, 1.0
    ux /= seg
    uy /= seg
    along = (px - ax) * ux + (py - ay) * uy
    cross = (px - ax) * uy - (py - ay) * ux
    ahead = math.sqrt(l1_m * l1_m - cross * cross) if abs(cross) < l1_m else 0.0
    s = along + ahead
    return ax + s * ux, ay + s * uy, along / seg


def orbit_course_command(px: float, py: float, chi: float, cx: float, cy: float,
                         radius_m: float, clockwise: bool, k_orbit: float = ORBIT_K) -> float:
    """Course command (rad, cw from north, within pi of ``chi``) onto the orbit (cx, cy,
    radius_m) by the vector field of Nelson et al. (2007) / Beard & McLain (2012, eq. 10.13):

        chi_d = phi + lambda (pi/2 + atan(k (d - rho) / rho))

    with phi the bearing of the aircraft from the centre, d its distance, lambda +1 clockwise.
    Why not an L1 reference point on the circle (the earlier orbit guidance): the bank limit is
    ~6 deg (R_min 469 m against loiters of 500 m), so the L1 law ran saturated and settled into
    limit cycles 300-1100 m from the centre for entries heading 60-180 deg off the inbound
    radial; the field converges from every entry (tests/shared/flight/test_guidance.py)."""
    d = math.hypot(px - cx, py - cy)
    if d < 1e-6:
        return chi
    phi = math.atan2(px - cx, py - cy)
    lam = 1.0 if clockwise else -1.0
    chi_d = phi + lam * (0.5 * math.pi + math.atan(k_orbit * (d - radius_m) / radius_m))
    return chi + (chi_d - chi + math.pi) % (2.0 * math.pi) - math.pi


def leg_line_start(px: float, py: float, chi: float, from_x: float, from_y: float,
                   to_x: float, to_y: float, l1_m: float) -> Tuple[float, float]:
    """Where the line an autopilot follows on the leg (from -> to) begins, for an aircraft at
    (px, py) on course chi (rad): the leg's own start while the aircraft is within L1 of the
    leg; farther off, the aircraft itself ("direct to the waypoint", as PX4's L1 does far from
    the track). Why: with L1 (100 m) far below the minimum turn radius (469 m) the L1 law heads
    perpendicularly at a line it is far from, overshoots it by up to 2 R and turns back; an
    aircraft that starts a leg heading away from it (a mission started from a loiter, a new
    mission uploaded mid-turn) S-turned along the line for 5-10 minutes before capturing it.
    A degenerate leg (from = to) is approached from behind along the current course.

    Used by the SIL autopilot (`shared.sil.vehicle`) and by `fly_mission_legs`, the daemon's
    predictor of where the autopilot will be."""
    dx = to_x - from_x
    dy = to_y - from_y
    n = math.hypot(dx, dy)
    if n < 1e-3:
        return to_x - math.sin(chi), to_y - math.cos(chi)
    cross_m = abs((px - from_x) * dy - (py - from_y) * dx) / n
    if cross_m > l1_m and math.hypot(to_x - px, to_y - py) > 1e-3:
        return px, py
    return from_x, from_y


def leg_passed(px: float, py: float, from_x: float, from_y: float, to_x: float, to_y: float,
               accept_m: float) -> bool:
    """A waypoint leg is done: within ``accept_m`` of ``to`` horizontally, or beyond the plane
    through it normal to the leg (so a waypoint inside the turn circle never causes orbiting)."""
    dx = px - to_x
    dy = py - to_y
    if math.hypot(dx, dy) <= accept_m:
        return True
    lx = to_x - from_x
    ly = to_y - from_y
    return math.hypot(lx, ly) > 1e-6 and dx * lx + dy * ly >= 0.0


class PolylineTracker:
    """Waypoint manager + L1 reference for a polyline of 3D waypoints (map frame, AMSL).

    The active leg i runs from waypoint i to i+1. It advances when the aircraft passes the plane
    bisecting the corner at waypoint i+1 (the normal is the mean of the two leg directions) or
    comes within `acceptance_m` (horizontal) of it; the last waypoint is reached only on passing
    the plane normal to the last leg through it (so the flight ends abreast of the goal). The L1 reference walks
    ahead across the following legs. The altitude command is the altitude of the active leg
    interpolated at the aircraft's along-track position (so climbs follow the planned ramp).
    Consecutive waypoints closer than 1e-6 m horizontally are merged (the later one is kept).

    Not thread safe; one tracker per simulated aircraft.
    """

    def __init__(self, waypoints_m: np.ndarray, l1_m: float, acceptance_m: float = 25.0) -> None:
        w = validate_waypoints(waypoints_m)
        if not (math.isfinite(l1_m) and l1_m > 0.0):
            raise FlightError(f"l1_m must be finite and > 0, got {l1_m!r}")
        if not (math.isfinite(acceptance_m) and acceptance_m >= 0.0):
            raise FlightError(f"acceptance_m must be finite and >= 0, got {acceptance_m!r}")
        keep = [0]
        for k in range(1, len(w)):
            if math.hypot(w[k, 0] - w[keep[-1], 0], w[k, 1] - w[keep[-1], 1]) > 1e-6:
                keep.append(k)
            else:
                keep[-1] = k
        if len(keep) < 2:
            raise FlightError("waypoints_m must contain at least two horizontally distinct "
                              f"points, got {w.tolist()!r}")
        self.original_index = keep               # tracker waypoint k is input waypoint keep[k]
        self._x = [float(w[k, 0]) for k in keep]
        self._y = [float(w[k, 1]) for k in keep]
        self._z = [float(w[k, 2]) for k in keep]
        n = len(keep)
        self._ux, self._uy, self._len = [], [], []
        for i in range(n - 1):
            dx = self._x[i + 1] - self._x[i]
            dy = self._y[i + 1] - self._y[i]
            d = math.hypot(dx, dy)
            self._ux.append(dx / d)
            self._uy.append(dy / d)
            self._len.append(d)
        self._nx, self._ny = [], []              # switching-plane normal at waypoint i+1
        for i in range(n - 1):
            if i + 1 < n - 1:
                sx = self._ux[i] + self._ux[i + 1]
                sy = self._uy[i] + self._uy[i + 1]
                s = math.hypot(sx, sy)
                if s < 1e-6:                     # reversal: fall back to the incoming leg
                    sx, sy, s = self._ux[i], self._uy[i], 1.0
                self._nx.append(sx / s)
                self._ny.append(sy / s)
            else:
                self._nx.append(self._ux[i])
                self._ny.append(self._uy[i])
        self.l1_m = float(l1_m)
        self.acceptance_m = float(acceptance_m)
        self.leg = 0
        self.done = False

    @property
    def n_waypoints(self) -> int:
        return len(self._x)

    @property
    def active_waypoint_index(self) -> int:
        """Index, in the caller's waypoint array, of the waypoint the aircraft is flying to."""
        return self.original_index[min(self.leg + 1, len(self._x) - 1)]

    def _passed(self, i: int, px: float, py: float) -> bool:
        wx = self._x[i + 1]
        wy = self._y[i + 1]
        if (px - wx) * self._nx[i] + (py - wy) * self._ny[i] >= 0.0:
            return True
        if i + 2 == len(self._x):                # the goal: only its plane counts
            return False
        return math.hypot(px - wx, py - wy) <= self.acceptance_m

    def update(self, px: float, py: float) -> Tuple[float, float, float]:
        """Advance the active leg if due; return (ref_x, ref_y, h_cmd) for the aircraft at (px, py).

        After the last waypoint is reached `done` is True and the reference continues along the
        extension of the last leg."""
        last = len(self._x) - 2
        while not self.done and self._passed(self.leg, px, py):
            if self.leg == last:
                self.done = True
            else:
                self.leg += 1
        i = self.leg
        ax, ay = self._x[i], self._y[i]
        ux, uy, seg = self._ux[i], self._uy[i], self._len[i]
        along = (px - ax) * ux + (py - ay) * uy
        cross = (px - ax) * uy - (py - ay) * ux
        tc = along / seg
        tc = 0.0 if tc < 0.0 else (1.0 if tc > 1.0 else tc)
        h_cmd = self._z[i] + tc * (self._z[i + 1] - self._z[i])
        l1 = self.l1_m
        if abs(cross) >= l1:                     # too far: aim at the projection
            t = along if along < seg else seg
            return ax + t * ux, ay + t * uy, h_cmd
        l2 = l1 * l1
        t0 = along                               # search from the projection forward
        j = i
        while True:
            # exit point of the segment (a + t u, t in [t0, len]) from the L1 circle about p
            ox = ax - px
            oy = ay - py
            b = ox * ux + oy * uy
            c = ox * ox + oy * oy - l2
            disc = b * b - c
            t_exit = -b + math.sqrt(disc) if disc > 0.0 else t0
            if j == last or t_exit <= self._len[j]:
                if t_exit < t0:
                    t_exit = t0
                return ax + t_exit * ux, ay + t_exit * uy, h_cmd
            j += 1                               # the leg ends inside the circle: look ahead
            ax, ay = self._x[j], self._y[j]
            ux, uy = self._ux[j], self._uy[j]
            t0 = 0.0


def validate_waypoints(waypoints_m: object, name: str = "waypoints_m") -> np.ndarray:
    """A finite (N, 3) float array with N >= 2, or FlightError naming the field and the value."""
    try:
        w = np.asarray(waypoints_m, dtype=float)
    except (TypeError, ValueError):
        raise FlightError(f"{name} must be an (N, 3) array of numbers, got {waypoints_m!r}") from None
    if w.ndim != 2 or w.shape[1] != 3:
        raise FlightError(f"{name} must have shape (N, 3), got shape {w.shape}")
    if w.shape[0] < 2:
        raise FlightError(f"{name} needs at least two waypoints, got {w.shape[0]}: {w.tolist()!r}")
    bad = ~np.isfinite(w)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise FlightError(f"{name}[{r}, {c}] must be finite, got {w[r, c]!r}")
    return w
