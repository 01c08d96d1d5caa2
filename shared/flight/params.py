"""The Twin Stratos aircraft profile: the single source of its limits, gains and energy model.

`TWIN_STRATOS` feeds the planner envelope (`AircraftParams.envelope`, `TWIN_STRATOS_ENVELOPE`), the
plant clamps of eq. (5.9) (`shared.flight.model`, `shared.flight.sim`, the SIL), the energy model
(`shared.flight.energy`), eq. (5.11) (`shared.flight.metrics`), the MIL validator and the GPP
(`gcs.gpp`: a scenario's ``kinematics`` block overrides it explicitly, field by field).

Sources (Kosior 2022): Tab. 5.1 (airframe), Tab. 5.3 (kinematic constraints of the guidance model),
Tab. 5.4 (controller gains of eq. (5.9)). The drag polar, propulsive efficiency and controller
power are not given in the thesis (it used a lookup table from a CFD study, Fig. 4.5); the values
here are documented choices calibrated so that level cruise at 22 m/s near 500 m AMSL draws about
104 W, the thesis' EEE / FT (see `shared.flight.energy`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from shared.flight.envelope import Envelope, FlightPathLimits
from shared.flight.errors import FlightError

G_MPS2 = 9.80665


@dataclass(frozen=True)
class AircraftParams(FlightPathLimits):
    """Everything the plant, the L1 follower and the energy model need. SI units, radians.

    Gains are the symbols of eq. (5.9) / Tab. 5.4. Flight-path limits per Tab. 5.3 / 5.13: climb
    at most pi/90 (2 deg, "when ascending"), descend at most pi/12 (15 deg, "when descending");
    ``gamma_min_rad`` is the steepest descent (negative), ``gamma_max_rad`` the steepest climb
    (also as the magnitudes `descent_max_rad` and `climb_max_rad`). Tab. 5.3's "theta_max" is
    the roll limit pi/30.
    """

    # Tab. 5.4, eq. (5.9)
    b_h: float = 3.9            # 1/s, altitude P gain
    b_gamma: float = 39.0       # 1/s, flight-path angle P gain
    b_va: float = 0.0           # 1/s, airspeed P gain (disabled: airspeed held)
    b_chi: float = 2.0          # 1/s, course P gain
    b_p_phi: float = 40.0       # 1/s^2, roll PD proportional
    b_d_phi: float = 3.9        # 1/s, roll PD derivative
    # Tab. 5.3 / 5.13
    gamma_min_rad: float = -math.pi / 12.0   # steepest descent, -15 deg
    gamma_max_rad: float = math.pi / 90.0    # steepest climb, 2 deg
    phi_max_rad: float = math.pi / 30.0
    va_cmd_mps: float = 22.0
    # L1 follower (Park, Deyst & How 2004). 100 m: the L1 loop's straight-line natural
    # frequency sqrt(2) v / L1 = 0.31 rad/s sits a factor 20 below the roll loop (6.3 rad/s).
    l1_m: float = 100.0
    # Tab. 5.1
    span_m: float = 3.6
    wing_area_m2: float = 0.896
    mass_kg: float = 11.69      # MTOW
    v_min_mps: float = 19.0
    # Energy model: documented choices (not in the thesis), calibrated to ~104 W at 22 m/s.
    cd0: float = 0.009          # zero-lift drag of a clean HALE sailplane-like airframe
    oswald_e: float = 0.9
    eta_prop: float = 0.8       # motor x propeller efficiency, electrical -> propulsive
    p_ctrl_w: float = 6.0       # controller and peripherals, eq. (4.13) P_ctrl
    regen_fraction: float = 0.0  # share of negative shaft power recovered in descent (none)

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise FlightError(f"AircraftParams.{f.name} must be a finite number, got {v!r}")
        positive = ("b_h", "b_gamma", "b_chi", "b_p_phi", "phi_max_rad", "va_cmd_mps", "l1_m",
                    "span_m", "wing_area_m2", "mass_kg", "oswald_e", "eta_prop")
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise FlightError(f"AircraftParams.{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("b_va", "b_d_phi", "cd0", "p_ctrl_w"):
            if getattr(self, name) < 0.0:
                raise FlightError(f"AircraftParams.{name} must be >= 0, got {getattr(self, name)!r}")
        if not self.gamma_min_rad < 0.0 < self.gamma_max_rad < math.pi / 2:
            raise FlightError("AircraftParams gamma limits must satisfy gamma_min_rad < 0 < "
                              f"gamma_max_rad < pi/2, got {self.gamma_min_rad!r}, "
                              f"{self.gamma_max_rad!r}")
        if self.phi_max_rad >= math.pi / 2:
            raise FlightError(f"AircraftParams.phi_max_rad must be < pi/2, got {self.phi_max_rad!r}")
        if not 0.0 <= self.regen_fraction <= 1.0:
            raise FlightError(f"AircraftParams.regen_fraction must be in [0, 1], got "
                              f"{self.regen_fraction!r}")
        if self.eta_prop > 1.0:
            raise FlightError(f"AircraftParams.eta_prop must be <= 1, got {self.eta_prop!r}")

    @property
    def aspect_ratio(self) -> float:
        """AR = b^2 / S (14.5 for Twin Stratos)."""
        return self.span_m ** 2 / self.wing_area_m2

    @property
    def r_min_m(self) -> float:
        """Minimum turn radius at the commanded airspeed and the roll limit, R = v^2 / (g tan phi)."""
        return self.va_cmd_mps ** 2 / (G_MPS2 * math.tan(self.phi_max_rad))

    def envelope(self, r_min_m: float | None = None) -> Envelope:
        """The planner envelope of this aircraft (the constraints Omega_k of eq. 4.17).

        R = v_a^2 / (g tan phi_max) at ``va_cmd_mps`` and ``phi_max_rad`` unless ``r_min_m``
        is given (a planner may plan with a larger radius, e.g. one that holds in wind; a
        smaller one raises FlightError); the flight-path range is this profile's."""
        r = self.r_min_m
        if r_min_m is not None:
            if not (math.isfinite(r_min_m) and r_min_m >= r * (1.0 - 1e-12)):
                raise FlightError(f"r_min_m must be >= the aircraft's turn radius {r:.1f} m, "
                                  f"got {r_min_m!r}")
            r = max(float(r_min_m), r)
        return Envelope(r, self.gamma_min_rad, self.gamma_max_rad)


#: The Twin Stratos (Tabs. 5.1, 5.3, 5.4): 22 m/s, roll <= pi/30, climb <= pi/90, descent <= pi/12.
TWIN_STRATOS = AircraftParams()

#: Its planner envelope: R = 22^2 / (9.80665 tan(pi/30)) = 469.57 m (the thesis rounds to 469 m
#: in 5.2 and 470 m in 5.6), gamma in [-pi/12, pi/90].
TWIN_STRATOS_ENVELOPE = TWIN_STRATOS.envelope()
