"""The plant of the SIL autopilot and the MIL validator of plans: L1 follower -> eq. (5.9) plant.

`FlightSim` is the stepping interface (the SIL autopilot commands a leg or an orbit for some
seconds at a time); `simulate` flies a whole polyline of waypoints and returns a `Trajectory`.
Both integrate the kinematic guidance model of `shared.flight.model` with RK4 at a fixed step
dt_s (default 0.05 s); the follower runs once per step. Sans-I/O, single threaded, no clocks:
simulation time only advances inside the step calls.

Wind: any object with `wind_enu_mps_at(points (N, 3), t_s) -> (N, 3)` (a `shared.maps.WindMap`),
or None for calm air. It is sampled at the aircraft every `wind_update_s` (default 1 s, i.e.
every 22 m of flight; weather-model wind fields vary over kilometres) and held in between, which
keeps one hour of flight well under the 10 s budget.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Optional, Tuple

import numpy as np

from shared.flight.energy import WindField, power_required_w
from shared.flight.errors import FlightError
from shared.flight.guidance import (PolylineTracker, l1_course_command, leg_line_start, leg_passed,
                                    line_reference, orbit_course_command, validate_waypoints)
from shared.flight.model import (AircraftState, StateTuple, as_point3, ground_speed,
                                 ground_speed_array, rk4_step)
from shared.flight.params import TWIN_STRATOS, AircraftParams

# guidance(x, y, h, chi, ve, vn) -> (chi_cmd, h_cmd)
_Guidance = Callable[[float, float, float, float, float, float], Tuple[float, float]]

PROGRESS_EVERY_S = 10.0          # simulated seconds between `simulate`'s progress calls


def _positive(name: str, v: float) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise FlightError(f"{name} must be a number, got {v!r}") from None
    if not (math.isfinite(f) and f > 0.0):
        raise FlightError(f"{name} must be finite and > 0, got {v!r}")
    return f


class FlightSim:
    """One simulated Twin Stratos. Not thread safe; every call blocks for its computation only.

    `step_line` / `step_orbit` advance the simulation by `duration_s` in whole RK4 steps of dt_s;
    the part of `duration_s` shorter than a step is carried into the next call, so many short
    calls add up to the same time as one long one (t_s is always a multiple of dt_s after t0).
    """

    def __init__(self, params: AircraftParams, state: AircraftState,
                 wind: Optional[WindField] = None, dt_s: float = 0.05,
                 wind_update_s: float = 1.0) -> None:
        if not isinstance(params, AircraftParams):
            raise FlightError(f"params must be AircraftParams, got {params!r}")
        if not isinstance(state, AircraftState):
            raise FlightError(f"state must be AircraftState, got {state!r}")
        if wind is not None and not callable(getattr(wind, "wind_enu_mps_at", None)):
            raise FlightError(f"wind must have wind_enu_mps_at(points, t_s) or be None, got {wind!r}")
        self._pr = params
        self._dt = _positive("dt_s", dt_s)
        self._wind_update_s = _positive("wind_update_s", wind_update_s)
        self._wind = wind
        self._s: StateTuple = state.as_tuple()
        self._steps = 0
        self._t0 = float(state.t_s)
        self._carry_s = 0.0
        self._w = (0.0, 0.0, 0.0)
        self._next_wind_t = -math.inf
        self._sample_wind()

    # ---- state -------------------------------------------------------------------------
    @property
    def t_s(self) -> float:
        return self._t0 + self._steps * self._dt

    @property
    def dt_s(self) -> float:
        return self._dt

    @property
    def params(self) -> AircraftParams:
        return self._pr

    @property
    def wind_enu_mps(self) -> np.ndarray:
        """The wind currently held by the plant (east, north, up) m/s."""
        return np.array(self._w)

    @property
    def state(self) -> AircraftState:
        x, y, h, chi, gamma, va, phi, p = self._s
        vg, psi = ground_speed(va, chi, gamma, *self._w)
        return AircraftState(t_s=self.t_s, pos_m=np.array([x, y, h]), chi_rad=chi,
                             gamma_rad=gamma, phi_rad=phi, p_rad_s=p, va_mps=va,
                             psi_rad=psi % math.tau, vg_mps=vg)

    @property
    def ground_velocity_enu_mps(self) -> np.ndarray:
        _, _, _, chi, gamma, va, _, _ = self._s
        vg, _ = ground_speed(va, chi, gamma, *self._w)
        cg = math.cos(gamma)
        return np.array([vg * math.sin(chi) * cg, vg * math.cos(chi) * cg, vg * math.sin(gamma)])

    @property
    def airspeed_mps(self) -> float:
        return self._s[5]

    @property
    def groundspeed_mps(self) -> float:
        _, _, _, chi, gamma, va, _, _ = self._s
        return ground_speed(va, chi, gamma, *self._w)[0]

    @property
    def power_w(self) -> float:
        """Electrical power now (W), `shared.flight.energy.power_required_w`."""
        _, _, h, _, gamma, va, phi, _ = self._s
        return float(power_required_w(va, h, gamma, self._pr, phi))

    # ---- commands ----------------------------------------------------------------------
    def step_line(self, p_from: object, p_to: object, duration_s: float) -> None:
        """Follow the straight line p_from -> p_to (and its extension beyond p_to) by L1 for
        duration_s, holding the altitude of p_to (map frame, AMSL)."""
        a = as_point3("p_from", p_from)
        b = as_point3("p_to", p_to)
        if math.hypot(b[0] - a[0], b[1] - a[1]) < 1e-6:
            raise FlightError(f"p_from and p_to must differ horizontally, got {a.tolist()!r} "
                              f"and {b.tolist()!r}")
        ax, ay, bx, by, h_cmd = float(a[0]), float(a[1]), float(b[0]), float(b[1]), float(b[2])
        l1, b_chi = self._pr.l1_m, self._pr.b_chi

        def guidance(x: float, y: float, h: float, chi: float, ve: float,
                     vn: float) -> Tuple[float, float]:
            rx, ry, _ = line_reference(x, y, ax, ay, bx, by, l1)
            return l1_course_command(x, y, ve, vn, chi, rx, ry, b_chi), h_cmd

        self._advance(duration_s, guidance)

    def step_orbit(self, center: object, radius_m: float, clockwise: bool,
                   duration_s: float) -> None:
        """Orbit `center` (map frame) at radius_m, clockwise as seen from above if `clockwise`,
        at the altitude center[2], for duration_s, by the vector field `orbit_course_command`.
        Radii below the minimum turn radius are accepted; the roll limit then makes the
        aircraft fly a wider circle."""
        c = as_point3("center", center)
        r = _positive("radius_m", radius_m)
        cx, cy, h_cmd = float(c[0]), float(c[1]), float(c[2])
        cw = bool(clockwise)

        def guidance(x: float, y: float, h: float, chi: float, ve: float,
                     vn: float) -> Tuple[float, float]:
            return orbit_course_command(x, y, chi, cx, cy, r, cw), h_cmd

        self._advance(duration_s, guidance)

    def step_waypoints(self, tracker: PolylineTracker, duration_s: float) -> None:
        """Fly `tracker`'s polyline for duration_s (or until its last waypoint is reached)."""
        b_chi = self._pr.b_chi

        def guidance(x: float, y: float, h: float, chi: float, ve: float,
                     vn: float) -> Tuple[float, float]:
            rx, ry, h_cmd = tracker.update(x, y)
            return l1_course_command(x, y, ve, vn, chi, rx, ry, b_chi), h_cmd

        self._advance(duration_s, guidance, stop=lambda: tracker.done)

    # ---- integration -------------------------------------------------------------------
    def _sample_wind(self) -> None:
        if self._wind is None:
            return
        t = self.t_s
        if t < self._next_wind_t:
            return
        x, y, h = self._s[0], self._s[1], self._s[2]
        w = np.asarray(self._wind.wind_enu_mps_at(np.array([[x, y, h]]), t), dtype=float)
        w = w.reshape(-1)[:3]
        if not np.all(np.isfinite(w)):
            raise FlightError(f"wind at {[x, y, h]!r}, t_s={t!r} is not finite: {w.tolist()!r}")
        self._w = (float(w[0]), float(w[1]), float(w[2]))
        self._next_wind_t = t + self._wind_update_s - 1e-9

    def _advance(self, duration_s: float, guidance: _Guidance,
                 stop: Optional[Callable[[], bool]] = None) -> None:
        try:
            d = float(duration_s)
        except (TypeError, ValueError):
            raise FlightError(f"duration_s must be a number, got {duration_s!r}") from None
        if not (math.isfinite(d) and d >= 0.0):
            raise FlightError(f"duration_s must be finite and >= 0, got {duration_s!r}")
        total = self._carry_s + d
        n = int(math.floor(total / self._dt + 1e-9))
        self._carry_s = max(total - n * self._dt, 0.0)
        self._run_steps(n, guidance, stop)

    def _run_steps(self, n: int, guidance: _Guidance,
                  stop: Optional[Callable[[], bool]] = None,
                  record: Optional[list[tuple[float, ...]]] = None, record_every: int = 1,
                  record_tag: Optional[Callable[[], int]] = None) -> int:
        """Integrate n steps under `guidance`; returns the number of steps taken. Low level:
        `simulate` records every `record_every`-th state into `record` as
        (t, *state, *wind_held, tag)."""
        pr, dt, s = self._pr, self._dt, self._s
        va_cmd = pr.va_cmd_mps
        wind = self._wind is not None
        taken = 0
        for _ in range(n):
            if wind:
                self._s = s
                self._sample_wind()
            we, wn, wu = self._w
            _, _, h, chi, gamma, va, _, _ = s
            vg, _ = ground_speed(va, chi, gamma, we, wn, wu)
            cg = vg * math.cos(gamma)
            chi_cmd, h_cmd = guidance(s[0], s[1], h, chi, cg * math.sin(chi), cg * math.cos(chi))
            if stop is not None and stop():
                break
            s = rk4_step(s, dt, h_cmd, chi_cmd, va_cmd, we, wn, wu, pr)
            self._steps += 1
            taken += 1
            if record is not None and self._steps % record_every == 0:
                record.append((self.t_s,) + s + self._w + ((record_tag() if record_tag else 0),))
        self._s = s
        return taken


@dataclass(frozen=True)
class Trajectory:
    """A simulated flight, one row per recorded step (map frame, AMSL, radians, SI units).

    `wp_index[k]` is the index (into the waypoints given to `simulate`) of the waypoint the
    aircraft was flying towards; `reached_goal` tells whether the last one was reached before
    `t_max_s`.
    """

    t_s: np.ndarray
    pos_m: np.ndarray
    chi: np.ndarray
    gamma: np.ndarray
    phi: np.ndarray
    va_mps: np.ndarray
    vg_mps: np.ndarray
    power_w: np.ndarray
    wp_index: np.ndarray
    reached_goal: bool

    @property
    def ft_s(self) -> float:
        """Flight time (FT): last minus first recorded time."""
        return float(self.t_s[-1] - self.t_s[0])

    @property
    def energy_wh(self) -> float:
        """Electrical energy over the flight (trapezoidal integral of power_w), Wh."""
        p, t = self.power_w, self.t_s
        return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)) / 3600.0)


def simulate(waypoints_m: np.ndarray, wind: Optional[WindField] = None, t0_s: float = 0.0,
             state0: Optional[AircraftState] = None, params: AircraftParams = TWIN_STRATOS,
             dt_s: float = 0.05, acceptance_m: float = 25.0, t_max_s: Optional[float] = None,
             record_dt_s: Optional[float] = None, wind_update_s: float = 1.0,
             progress: Optional[Callable[[int, int], None]] = None) -> Trajectory:
    """Fly the polyline `waypoints_m` (N, 3) with the L1 follower and the eq. (5.9) plant.

    Starts from `state0` (its own t_s; t0_s is then ignored) or, by default, at waypoint 0 on the
    course to waypoint 1, level, at params.va_cmd_mps and time t0_s (the wind map is sampled in
    mission time). Stops when the last waypoint is reached (see
    `PolylineTracker`) or after t_max_s (default: 3 x the polyline length / airspeed + 600 s).
    Records every step, or every `record_dt_s` (rounded to whole steps). Blocking, pure;
    ``progress(waypoint_index, n_waypoints)`` is called every `PROGRESS_EVERY_S` simulated seconds.
    """
    w = validate_waypoints(waypoints_m)
    tracker = PolylineTracker(w, params.l1_m, acceptance_m)
    if state0 is None:
        k1 = tracker.original_index[1]
        chi0 = math.atan2(w[k1, 0] - w[0, 0], w[k1, 1] - w[0, 1]) % math.tau
        state0 = AircraftState(t_s=float(t0_s), pos_m=w[0].copy(), chi_rad=chi0,
                               va_mps=params.va_cmd_mps)
    sim = FlightSim(params, state0, wind, dt_s, wind_update_s)
    if t_max_s is None:
        t_max_s = 3.0 * float(np.sum(np.linalg.norm(np.diff(w, axis=0), axis=1))) / \
            params.va_cmd_mps + 600.0
    t_max = _positive("t_max_s", t_max_s)
    every = 1 if record_dt_s is None else max(1, int(round(_positive("record_dt_s", record_dt_s)
                                                           / sim.dt_s)))
    b_chi = params.b_chi

    def tag() -> int:
        return tracker.active_waypoint_index

    rows: list[tuple[float, ...]] = [(sim.t_s,) + sim._s + sim._w + (tag(),)]

    def guidance(x: float, y: float, h: float, chi: float, ve: float,
                 vn: float) -> Tuple[float, float]:
        rx, ry, h_cmd = tracker.update(x, y)
        return l1_course_command(x, y, ve, vn, chi, rx, ry, b_chi), h_cmd

    stop: Callable[[], bool] = lambda: tracker.done
    if progress is not None:
        report_every, steps = max(1, int(round(PROGRESS_EVERY_S / sim.dt_s))), [0]

        def stop() -> bool:
            steps[0] += 1
            if steps[0] % report_every == 0:
                progress(tracker.active_waypoint_index, len(w))
            return tracker.done
    sim._run_steps(int(math.ceil(t_max / sim.dt_s - 1e-9)), guidance, stop, rows, every, tag)
    if rows[-1][0] != sim.t_s:                   # always keep the final state
        rows.append((sim.t_s,) + sim._s + sim._w + (tag(),))
    a = np.array(rows)
    t, x, y, h, chi, gamma, va, phi = (a[:, k] for k in range(8))
    # v_g from the wind the plant held at each recorded step: no extra wind-map queries
    vg = va.copy() if wind is None else ground_speed_array(va, chi, gamma, a[:, 9:12])
    return Trajectory(t_s=t, pos_m=np.stack([x, y, h], axis=1), chi=chi, gamma=gamma, phi=phi,
                      va_mps=va, vg_mps=vg, power_w=power_required_w(va, h, gamma, params, phi),
                      wp_index=a[:, 12].astype(int), reached_goal=tracker.done)



def fly_mission_legs(state0: AircraftState, waypoints_m: np.ndarray, next_index: int,
                     leg_from_m: object, duration_s: float, params: AircraftParams = TWIN_STRATOS,
                     acceptance_m: float = 50.0, chunk_s: float = 0.25,
                     dt_s: float = 0.05) -> AircraftState:
    """The state after ``duration_s`` of an autopilot flying a waypoint mission leg by leg, as
    the SIL autopilot (and PX4's fixed-wing navigator, simplified) does: an L1 line from
    ``leg_from_m`` (the previous waypoint, or where the item became current) to
    ``waypoints_m[next_index]``, direct to the waypoint when farther than L1 from the leg
    (`leg_line_start`), the next leg once `leg_passed`; the guidance is re-evaluated every
    ``chunk_s``. After the last waypoint it flies on along the last leg (an autopilot would
    loiter there; the caller re-plans long before). Calm air. Pure; about 0.2 ms per second
    flown. The onboard daemon's predictor of where the aircraft will be when a plan it asks
    for now reaches the autopilot (`onboard.core.mission.geometry.pose_by_follower`)."""
    a = as_point3("leg_from_m", leg_from_m)
    w = np.asarray(waypoints_m, dtype=float)
    if w.ndim != 2 or w.shape[1] != 3 or not len(w) or not np.isfinite(w).all():
        raise FlightError(f"waypoints_m must be a finite (N >= 1, 3) array, got {waypoints_m!r}")
    if not 0 <= next_index < len(w):
        raise FlightError(f"next_index must index waypoints_m ({len(w)} points), got {next_index!r}")
    left = _positive("duration_s", duration_s) if duration_s else 0.0
    sim = FlightSim(params, state0, None, dt_s)
    i = next_index
    while left > 1e-9:
        step = min(chunk_s, left)
        s = sim.state
        b = w[i]
        if i + 1 < len(w) and leg_passed(s.pos_m[0], s.pos_m[1], a[0], a[1], b[0], b[1], acceptance_m):
            a, i = b, i + 1
            continue
        x0, y0 = leg_line_start(s.pos_m[0], s.pos_m[1], s.chi_rad, a[0], a[1], b[0], b[1], params.l1_m)
        sim.step_line((x0, y0, b[2]), b, step)
        left -= step
    return sim.state
