"""Kinematic envelope of a fixed-wing aircraft for Dubins airplane paths (dissertation 2.6, 4.5).

The envelope is the set of constraints Omega_k of eq. (4.17): constant airspeed, a minimum turn
radius that follows from the maximum roll angle under the coordinated-turn condition, and an
**asymmetric** flight-path-angle range (the Twin Stratos climbs at no more than 2 deg but may
dive at up to 15 deg, Tab. 5.3 / 5.13). The Twin Stratos values come from its aircraft profile,
`shared.flight.params.TWIN_STRATOS` (``TWIN_STRATOS_ENVELOPE = TWIN_STRATOS.envelope()``, also
importable from here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shared.flight.errors import FlightError

#: Standard acceleration due to gravity (m/s^2), the value used by the book and the thesis.
G0_MPS2 = 9.80665


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise FlightError(f"{name} must be a real number, got {value!r}") from exc
    if not math.isfinite(v):
        raise FlightError(f"{name} must be finite, got {value!r}")
    return v


class FlightPathLimits:
    """The flight-path limits by meaning, for classes with ``gamma_min_rad`` (steepest descent,
    < 0) and ``gamma_max_rad`` (steepest climb, > 0): `Envelope`, `AircraftParams`."""

    gamma_min_rad: float
    gamma_max_rad: float

    @property
    def climb_max_rad(self) -> float:
        """Steepest climb, > 0 (= ``gamma_max_rad``)."""
        return self.gamma_max_rad

    @property
    def descent_max_rad(self) -> float:
        """Magnitude of the steepest descent, > 0 (= ``-gamma_min_rad``)."""
        return -self.gamma_min_rad


@dataclass(frozen=True)
class Envelope(FlightPathLimits):
    """Constraints of an admissible Dubins airplane path.

    Attributes:
        r_min_m: minimum horizontal turn radius in metres, finite and > 0.
        gamma_min_rad: steepest allowed descent (flight-path angle, radians, < 0).
        gamma_max_rad: steepest allowed climb (flight-path angle, radians, > 0).

    Both angle limits must lie strictly inside (-pi/2, pi/2) and satisfy
    ``gamma_min_rad < 0 < gamma_max_rad``: a path between poses at different altitudes needs a
    non-zero limit in both directions (the planner connects poses in either order).
    """

    r_min_m: float
    gamma_min_rad: float
    gamma_max_rad: float

    def __post_init__(self) -> None:
        r = _finite("r_min_m", self.r_min_m)
        gmin = _finite("gamma_min_rad", self.gamma_min_rad)
        gmax = _finite("gamma_max_rad", self.gamma_max_rad)
        if r <= 0.0:
            raise FlightError(f"r_min_m must be > 0, got {self.r_min_m!r}")
        if gmin >= gmax:
            raise FlightError(
                f"gamma range is empty: gamma_min_rad={self.gamma_min_rad!r} >= "
                f"gamma_max_rad={self.gamma_max_rad!r}"
            )
        if not (-math.pi / 2 < gmin < 0.0):
            raise FlightError(f"gamma_min_rad must be in (-pi/2, 0), got {self.gamma_min_rad!r}")
        if not (0.0 < gmax < math.pi / 2):
            raise FlightError(f"gamma_max_rad must be in (0, pi/2), got {self.gamma_max_rad!r}")
        object.__setattr__(self, "r_min_m", r)
        object.__setattr__(self, "gamma_min_rad", gmin)
        object.__setattr__(self, "gamma_max_rad", gmax)

    @classmethod
    def from_airspeed(
        cls,
        va_mps: float,
        phi_max_rad: float,
        gamma_min_rad: float,
        gamma_max_rad: float,
        g_mps2: float = G0_MPS2,
    ) -> Envelope:
        """Envelope from airspeed and maximum roll: R = v_a^2 / (g tan phi_max).

        Coordinated-turn condition (Beard & McLain eq. 9.14; the thesis's eq. (2.3) guidance
        model). ``va_mps`` > 0 and ``phi_max_rad`` in (0, pi/2).
        """
        va = _finite("va_mps", va_mps)
        phi = _finite("phi_max_rad", phi_max_rad)
        g = _finite("g_mps2", g_mps2)
        if va <= 0.0:
            raise FlightError(f"va_mps must be > 0, got {va_mps!r}")
        if not (0.0 < phi < math.pi / 2):
            raise FlightError(f"phi_max_rad must be in (0, pi/2), got {phi_max_rad!r}")
        if g <= 0.0:
            raise FlightError(f"g_mps2 must be > 0, got {g_mps2!r}")
        return cls(va * va / (g * math.tan(phi)), gamma_min_rad, gamma_max_rad)

    @property
    def tan_gamma_max(self) -> float:
        """tan of the climb limit (vertical metres per horizontal metre)."""
        return math.tan(self.gamma_max_rad)

    @property
    def tan_gamma_min_abs(self) -> float:
        """tan of the magnitude of the descent limit (vertical metres per horizontal metre)."""
        return math.tan(-self.gamma_min_rad)


def __getattr__(name: str) -> object:
    """``TWIN_STRATOS_ENVELOPE`` lives with the profile in `shared.flight.params` (which imports
    this module); it stays importable from here (PEP 562)."""
    if name == "TWIN_STRATOS_ENVELOPE":
        from shared.flight.params import TWIN_STRATOS_ENVELOPE
        return TWIN_STRATOS_ENVELOPE
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
