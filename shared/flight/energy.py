"""Electrical power and estimated energy expenditure (EEE) of Twin Stratos (4.12, 4.13, 5.5-5.7.1).

Power required, eq. (4.12) written with an explicit drag polar:

    P_r = F_drag v_a,  F_drag = 1/2 rho v_a^2 S C_D,  C_D = C_D0 + C_L^2 / (pi e AR)
    C_L = m g cos(gamma) / (1/2 rho v_a^2 S cos(phi))     (lift balances weight; a bank of phi
                                                            needs 1/cos(phi) more lift)

The thesis used a CFD lookup table (Fig. 4.5) that is not published; our polar (C_D0 0.009,
e 0.9, AR = b^2/S = 14.5, Tab. 5.1 geometry and MTOW) with eta_prop 0.8 and P_ctrl 6 W gives
about 103.6 W in level cruise at 22 m/s, 500 m AMSL, against the thesis' EEE / FT of about 104 W.
Climbing adds m g v_a sin(gamma) to the shaft power; in descent gravity lowers it, and negative
shaft power is recovered only by `regen_fraction` (0: the motor idles, no regeneration).
Electrical power = shaft power / eta_prop + P_ctrl (eq. (4.13)).

Density: ISA troposphere (valid to 11 km): T = 288.15 - 0.0065 h, rho = 1.225 (T / 288.15)^4.2559.
"""

from __future__ import annotations

import math
from typing import Optional, Protocol

import numpy as np

from shared.flight.errors import FlightError
from shared.flight.model import ground_speed_array
from shared.flight.params import G_MPS2, TWIN_STRATOS, AircraftParams


class WindField(Protocol):
    """Anything with the `shared.maps.WindMap` sampling method."""

    def wind_enu_mps_at(self, points: np.ndarray, t_s: float) -> np.ndarray: ...


def isa_density_kg_m3(alt_amsl_m: np.ndarray | float) -> np.ndarray:
    """ISA air density at the given altitude(s) AMSL (troposphere, clamped to [-500, 11000] m)."""
    h = np.clip(np.asarray(alt_amsl_m, dtype=float), -500.0, 11000.0)
    return 1.225 * ((288.15 - 0.0065 * h) / 288.15) ** 4.2559


def _check_finite(name: str, a: np.ndarray) -> None:
    if not np.all(np.isfinite(a)):
        bad = np.asarray(a).ravel()[~np.isfinite(np.asarray(a).ravel())][0]
        raise FlightError(f"{name} must be finite, got {bad!r}")


def power_required_w(va_mps: np.ndarray | float, alt_amsl_m: np.ndarray | float,
                     gamma_rad: np.ndarray | float = 0.0,
                     params: AircraftParams = TWIN_STRATOS,
                     phi_rad: np.ndarray | float = 0.0) -> np.ndarray:
    """Total electrical power (W) in flight at airspeed va, altitude AMSL, flight-path angle
    gamma and bank phi: eq. (4.12) + climb power, / eta_prop, + P_ctrl. Broadcasts over arrays."""
    va = np.asarray(va_mps, dtype=float)
    for name, a in (("va_mps", va), ("alt_amsl_m", np.asarray(alt_amsl_m, dtype=float)),
                    ("gamma_rad", np.asarray(gamma_rad, dtype=float)),
                    ("phi_rad", np.asarray(phi_rad, dtype=float))):
        _check_finite(name, a)
    if np.any(va <= 0.0):
        raise FlightError(f"va_mps must be > 0, got {va[va <= 0.0].ravel()[0]!r}")
    gamma = np.asarray(gamma_rad, dtype=float)
    phi = np.clip(np.asarray(phi_rad, dtype=float), -1.4, 1.4)
    rho = isa_density_kg_m3(alt_amsl_m)
    qs = 0.5 * rho * va * va * params.wing_area_m2
    weight = params.mass_kg * G_MPS2
    cl = weight * np.cos(gamma) / (qs * np.cos(phi))
    cd = params.cd0 + cl * cl / (math.pi * params.oswald_e * params.aspect_ratio)
    p_shaft = qs * cd * va + weight * va * np.sin(gamma)         # eq. (4.12) + climb
    p_elec = np.where(p_shaft >= 0.0, p_shaft / params.eta_prop,
                      params.regen_fraction * params.eta_prop * p_shaft)
    return p_elec + params.p_ctrl_w                               # eq. (4.13)


def eee_wh(pos_m: np.ndarray, params: AircraftParams = TWIN_STRATOS,
           wind: Optional[WindField] = None, t_s: float = 0.0,
           va_mps: Optional[float] = None, vg_min_mps: float = 1.0) -> float:
    """Estimated energy expenditure (Wh) along a planned polyline, eqs. (5.5) / (5.6), 5.7.1.

    Each segment is flown at airspeed `va_mps` (default params.va_cmd_mps) with the power of
    `power_required_w` at its mean altitude and its flight-path angle. Without wind its time is
    length / v_a (eq. (5.5)); with a wind field the time is length / v_g, v_g from the wind
    triangle eq. (2.2) along the segment with the wind at its midpoint and time `t_s`, clamped to
    >= vg_min_mps as 5.7.1 says (eq. (5.6)). Power depends on the airspeed, not on v_g.
    """
    from shared.flight.guidance import validate_waypoints

    w = validate_waypoints(pos_m, "pos_m")
    va = params.va_cmd_mps if va_mps is None else float(va_mps)
    if not (math.isfinite(va) and va > 0.0):
        raise FlightError(f"va_mps must be finite and > 0, got {va_mps!r}")
    if not (math.isfinite(vg_min_mps) and vg_min_mps > 0.0):
        raise FlightError(f"vg_min_mps must be finite and > 0, got {vg_min_mps!r}")
    d = np.diff(w, axis=0)
    horiz = np.hypot(d[:, 0], d[:, 1])
    length = np.sqrt(horiz * horiz + d[:, 2] * d[:, 2])
    gamma = np.arctan2(d[:, 2], horiz)
    chi = np.arctan2(d[:, 0], d[:, 1])
    mid = 0.5 * (w[1:] + w[:-1])
    if wind is None:
        v = np.full(len(d), va)
    else:
        wv = np.asarray(wind.wind_enu_mps_at(mid, float(t_s)), dtype=float).reshape(len(d), 3)
        v = ground_speed_array(np.full(len(d), va), chi, gamma, wv, vg_min_mps)
    p = power_required_w(va, mid[:, 2], gamma, params)
    return float(np.sum(length / v * p) / 3600.0)
