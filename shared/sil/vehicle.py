"""The simulated aircraft: `shared.flight.sim.FlightSim` + battery + terrain contact.

`Vehicle.fly(guidance, duration_s)` advances the plant under a line or orbit command, integrates
the electrical power into the battery and checks terrain contact. It is synchronous and pure
computation (no I/O, no clock): the SIL loop decides how much simulation time to run.

Battery (documented choice): Tab. 5.1 of the thesis gives no battery figure. Default capacity
600 Wh: MTOW - empty mass = 2.5 kg, of which ~2.5 kg Li-ion at ~240 Wh/kg, i.e. about 5.8 h of
level cruise at the ~104 W of `shared.flight.energy`. No solar charging is modelled. The pack is
6S Li-ion; its voltage is linear in the state of charge, 3.3 V (empty) to 4.2 V (full) per cell.
An empty battery only raises warnings; the flight model does not stall.

Terrain: touching it (altitude AMSL <= elevation, checked after every `chunk_s` of simulation,
about 5 m of flight) is a crash; the plant stops. Outside the terrain grid (NaN) no contact.
A line with a touchdown altitude (Land) ends in a touchdown when the aircraft descends to it.

Airspeed: Tab. 5.4 disables the airspeed loop (b_va = 0: the model holds its airspeed), so a new
cruise airspeed (DO_CHANGE_SPEED, FW_AIRSPD_TRIM) is a step: the plant continues from the same
state at the new airspeed, clamped to [v_min, ...] by the caller.

Threading: not thread safe; one owner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from shared.flight.energy import power_required_w
from shared.flight.params import TWIN_STRATOS, AircraftParams
from shared.sil.errors import SilError
from shared.sil.mission import Guidance, LineGuidance, OrbitGuidance


class TerrainLike(Protocol):
    """What the SIL needs of `shared.maps.Terrain`: elevation AMSL (NaN outside the grid)."""

    def elevation_m(self, x_m: Any, y_m: Any) -> np.ndarray: ...


@dataclass
class Battery:
    """Energy bookkeeping of the propulsion battery (see the module docstring)."""

    capacity_wh: float = 600.0
    cells: int = 6
    used_wh: float = 0.0
    power_w: float = 0.0
    drain_factor: float = 1.0      # fault injection: a leaking / failing pack drains this much faster

    def __post_init__(self) -> None:
        if not (math.isfinite(self.capacity_wh) and self.capacity_wh > 0.0):
            raise SilError(f"Battery.capacity_wh must be > 0, got {self.capacity_wh!r}")
        if not (isinstance(self.cells, int) and self.cells > 0):
            raise SilError(f"Battery.cells must be a positive int, got {self.cells!r}")

    def drain(self, power_w: float, duration_s: float) -> None:
        self.power_w = power_w * self.drain_factor
        self.used_wh += self.power_w * duration_s / 3600.0

    @property
    def remaining_frac(self) -> float:
        return min(1.0, max(0.0, 1.0 - self.used_wh / self.capacity_wh))

    @property
    def voltage_v(self) -> float:
        return self.cells * (3.3 + 0.9 * self.remaining_frac)

    @property
    def cell_voltage_v(self) -> float:
        return 3.3 + 0.9 * self.remaining_frac

    @property
    def current_a(self) -> float:
        return self.power_w / self.voltage_v

    @property
    def consumed_mah(self) -> float:
        # charge = energy / mean voltage of the drained part (linear curve)
        mean_v = self.cells * (4.2 - 0.45 * (1.0 - self.remaining_frac))
        return self.used_wh / mean_v * 1000.0


class Vehicle:
    """One aircraft flown by `FlightSim` (the real plant of `shared.flight`)."""

    def __init__(self, pos_m: np.ndarray, chi_rad: float, *, params: AircraftParams = TWIN_STRATOS,
                 wind: Any = None, terrain: TerrainLike | None = None,
                 battery: Battery | None = None, dt_s: float = 0.05,
                 chunk_s: float = 0.25) -> None:
        from shared.flight.model import AircraftState
        from shared.flight.sim import FlightSim

        if not (math.isfinite(chunk_s) and chunk_s >= dt_s > 0.0):
            raise SilError(f"Vehicle.chunk_s must be >= dt_s > 0, got {chunk_s!r} / {dt_s!r}")
        self.sim_wind = wind
        self.sim = FlightSim(params, AircraftState.initial(np.asarray(pos_m, dtype=float),
                                                           float(chi_rad), va_mps=params.va_cmd_mps),
                             wind=wind, dt_s=dt_s)
        self.terrain = terrain
        self.battery = battery or Battery()
        self.chunk_s = float(chunk_s)
        self.crashed = False
        self.landed = False
        self.terminated = False
        self.crash_elevation_m = math.nan

    @property
    def params(self) -> AircraftParams:
        """The plant's parameters (the cruise airspeed follows `set_airspeed`)."""
        return self.sim.params

    @property
    def state(self) -> Any:
        """The plant's `AircraftState` (t_s, pos_m, chi_rad, gamma_rad, phi_rad, va_mps, ...)."""
        return self.sim.state

    @property
    def t_s(self) -> float:
        return float(self.sim.state.t_s)

    @property
    def pos_m(self) -> np.ndarray:
        return np.asarray(self.sim.state.pos_m, dtype=float)

    @property
    def stopped(self) -> bool:
        return self.crashed or self.landed or self.terminated

    @property
    def airspeed_cmd_mps(self) -> float:
        return float(self.sim.params.va_cmd_mps)

    def set_airspeed(self, va_mps: float) -> None:
        """Fly on at `va_mps` from the same state (see the module docstring)."""
        from dataclasses import replace
        from shared.flight.sim import FlightSim

        if not (math.isfinite(va_mps) and va_mps > 0.0):
            raise SilError(f"airspeed must be a finite number > 0 m/s, got {va_mps!r}")
        if abs(va_mps - self.airspeed_cmd_mps) < 1e-9:
            return
        s = replace(self.sim.state, va_mps=float(va_mps))
        self.sim = FlightSim(replace(self.sim.params, va_cmd_mps=float(va_mps)), s,
                             wind=self.sim_wind, dt_s=self.sim.dt_s)

    def terminate(self) -> None:
        """Flight termination: motors off, the flight ends where the aircraft is."""
        self.terminated = True
        self.battery.power_w = 0.0

    def ground_velocity_enu_mps(self) -> np.ndarray:
        if self.stopped:
            return np.zeros(3)
        return np.asarray(self.sim.ground_velocity_enu_mps, dtype=float)

    def terrain_elevation_m(self, pos_m: np.ndarray | None = None) -> float:
        """Terrain under `pos_m` (default: the aircraft), NaN without terrain or outside it."""
        if self.terrain is None:
            return math.nan
        p = self.pos_m if pos_m is None else np.asarray(pos_m, dtype=float)
        return float(np.asarray(self.terrain.elevation_m(np.array([p[0]]), np.array([p[1]])))[0])

    def _line_from(self, guidance: LineGuidance) -> np.ndarray:
        """Where the line the plant follows for one chunk begins (map frame, m): see
        `shared.flight.guidance.leg_line_start` (the leg, or direct to the waypoint when far)."""
        from shared.flight.guidance import leg_line_start
        p_from, p_to = guidance.p_from_m, guidance.p_to_m
        s = self.sim.state
        x, y = leg_line_start(float(s.pos_m[0]), float(s.pos_m[1]), float(s.chi_rad), float(p_from[0]),
                              float(p_from[1]), float(p_to[0]), float(p_to[1]), self.params.l1_m)
        return np.array([x, y, p_to[2]], dtype=float)   # the plant holds p_to's altitude

    def fly(self, guidance: Guidance, duration_s: float) -> bool:
        """Advance `duration_s` of simulation under `guidance`; False once stopped (crash/landed).

        The altitude command of a line is p_to[2]; of an orbit, center[2].
        """
        if self.stopped:
            return False
        left = float(duration_s)
        while left > 1e-9:
            step = min(self.chunk_s, left)
            if isinstance(guidance, LineGuidance):
                self.sim.step_line(self._line_from(guidance), guidance.p_to_m, step)
            elif isinstance(guidance, OrbitGuidance):
                self.sim.step_orbit(guidance.center_m, guidance.radius_m, guidance.clockwise, step)
            else:
                raise SilError(f"guidance must be LineGuidance or OrbitGuidance, got {guidance!r}")
            left -= step
            s = self.sim.state
            self.battery.drain(self._power_w(s), step)
            if isinstance(guidance, LineGuidance) and guidance.touchdown_alt_m is not None \
                    and s.pos_m[2] <= guidance.touchdown_alt_m + 0.5:
                self.touch_down()
                return False
            elev = self.terrain_elevation_m()
            if math.isfinite(elev) and s.pos_m[2] <= elev:
                self.crashed = True
                self.crash_elevation_m = elev
                return False
        return True

    def touch_down(self) -> None:
        """End the flight on the ground (simplified landing)."""
        self.landed = True
        self.battery.power_w = 0.0

    def _power_w(self, s: Any) -> float:
        power = getattr(self.sim, "power_w", None)
        if power is not None:
            return float(power() if callable(power) else power)
        return float(power_required_w(s.va_mps, s.pos_m[2], s.gamma_rad, self.params))
