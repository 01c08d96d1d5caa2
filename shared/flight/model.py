"""The kinematic guidance model of Twin Stratos: eq. (5.9) with the wind triangle eq. (2.2).

Sans-I/O and allocation-free in the inner loop: the state is a tuple of plain floats integrated by
a fixed-step RK4 (`rk4_step`). Commands (altitude, course, airspeed) and the wind are held
constant over one step (zero-order hold, as a discrete autopilot would). Map frame: x east,
y north, z altitude AMSL; chi and psi clockwise from north, so the ground track direction is
(sin chi, cos chi) (the thesis writes eq. (5.9) with x north; only the axes are swapped here).

State vector (floats): x_m, y_m, h_m, chi, gamma, Va, phi, p (roll rate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Tuple

import numpy as np

from shared.flight.errors import FlightError
from shared.flight.params import G_MPS2, AircraftParams

StateTuple = Tuple[float, float, float, float, float, float, float, float]

VG_MIN_MPS = 0.5   # ground speed floor: keeps g/v_g finite when the wind equals the airspeed


def _finite(name: str, v: float) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise FlightError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(f):
        raise FlightError(f"{name} must be finite, got {v!r}")
    return f


def as_point3(name: str, p: object) -> np.ndarray:
    """A finite (3,) float array or FlightError naming `name` and the value."""
    a = np.asarray(p, dtype=float)
    if a.shape != (3,):
        raise FlightError(f"{name} must have shape (3,), got shape {a.shape} ({p!r})")
    if not np.all(np.isfinite(a)):
        raise FlightError(f"{name} must be finite, got {a.tolist()!r}")
    return a


@dataclass
class AircraftState:
    """A snapshot of the plant. Map frame, AMSL altitude, angles in radians (chi, psi cw from north).

    `psi_rad` (heading, differs from the course `chi_rad` by the crab angle) and `vg_mps` are
    derived from the wind triangle when a `FlightSim` reports its state; they are ignored when a
    state is handed to `FlightSim` or `simulate` as the initial condition.
    """

    t_s: float
    pos_m: np.ndarray
    chi_rad: float
    gamma_rad: float = 0.0
    phi_rad: float = 0.0
    p_rad_s: float = 0.0
    va_mps: float = 22.0
    psi_rad: float = math.nan
    vg_mps: float = math.nan

    def __post_init__(self) -> None:
        self.pos_m = as_point3("AircraftState.pos_m", self.pos_m)
        for name in ("t_s", "chi_rad", "gamma_rad", "phi_rad", "p_rad_s", "va_mps"):
            setattr(self, name, _finite(f"AircraftState.{name}", getattr(self, name)))
        if self.va_mps <= 0.0:
            raise FlightError(f"AircraftState.va_mps must be > 0, got {self.va_mps!r}")

    @classmethod
    def initial(cls, pos_m: object, chi_rad: float, va_mps: float = 22.0,
                t_s: float = 0.0) -> "AircraftState":
        """Wings level, level flight at `pos_m` on course `chi_rad`."""
        return cls(t_s=t_s, pos_m=np.asarray(pos_m, dtype=float), chi_rad=chi_rad, va_mps=va_mps)

    def as_tuple(self) -> StateTuple:
        x, y, h = (float(v) for v in self.pos_m)
        return (x, y, h, self.chi_rad, self.gamma_rad, self.va_mps, self.phi_rad, self.p_rad_s)


def ground_speed(va: float, chi: float, gamma: float,
                 we: float, wn: float, wu: float) -> Tuple[float, float]:
    """Wind triangle eq. (2.2) solved for v_g along the inertial direction (chi, gamma).

    v_g d - w = v_a a with |a| = 1 and d = (sin chi cos gamma, cos chi cos gamma, sin gamma):
    v_g = d.w + sqrt((d.w)^2 - |w|^2 + v_a^2), floored at VG_MIN_MPS (also when the wind is
    stronger than the airspeed and no solution exists). Returns (v_g, psi), psi the heading.
    """
    cg = math.cos(gamma)
    de = math.sin(chi) * cg
    dn = math.cos(chi) * cg
    du = math.sin(gamma)
    dw = de * we + dn * wn + du * wu
    disc = dw * dw - (we * we + wn * wn + wu * wu) + va * va
    vg = dw + math.sqrt(disc) if disc > 0.0 else VG_MIN_MPS
    if vg < VG_MIN_MPS:
        vg = VG_MIN_MPS
    ae = vg * de - we
    an = vg * dn - wn
    psi = math.atan2(ae, an) if (ae != 0.0 or an != 0.0) else chi
    return vg, psi


def ground_speed_array(va_mps: np.ndarray, chi_rad: np.ndarray, gamma_rad: np.ndarray,
                       wind_enu_mps: np.ndarray, vg_min_mps: float = VG_MIN_MPS) -> np.ndarray:
    """Vectorised `ground_speed` (v_g only), eq. (2.2); clamped to >= vg_min_mps (5.7.1)."""
    cg = np.cos(gamma_rad)
    d = np.stack([np.sin(chi_rad) * cg, np.cos(chi_rad) * cg, np.sin(gamma_rad)], axis=-1)
    w = np.asarray(wind_enu_mps, dtype=float)
    dw = np.sum(d * w, axis=-1)
    disc = dw * dw - np.sum(w * w, axis=-1) + np.asarray(va_mps, dtype=float) ** 2
    vg = np.where(disc > 0.0, dw + np.sqrt(np.maximum(disc, 0.0)), vg_min_mps)
    return np.maximum(vg, vg_min_mps)


def derivatives(s: StateTuple, h_cmd: float, chi_cmd: float, va_cmd: float,
                we: float, wn: float, wu: float, pr: AircraftParams) -> StateTuple:
    """Right-hand side of eq. (5.9) in the map frame, commands and wind held."""
    return _rhs(s[2], s[3], s[4], s[5], s[6], s[7], h_cmd, chi_cmd, va_cmd, we, wn, wu,
                wu == 0.0 and wn == 0.0 and we == 0.0, pr)


def _rhs(h: float, chi: float, gamma: float, va: float, phi: float, p: float,
         h_cmd: float, chi_cmd: float, va_cmd: float, we: float, wn: float, wu: float,
         calm: bool, pr: AircraftParams) -> StateTuple:
    sc = math.sin(chi)
    cc = math.cos(chi)
    cg = math.cos(gamma)
    sg = math.sin(gamma)
    if calm:
        vg = va
        c = 1.0                                                      # psi = chi
    else:                                                            # eq. (2.2), see ground_speed
        dw = (sc * we + cc * wn) * cg + sg * wu
        disc = dw * dw - (we * we + wn * wn + wu * wu) + va * va
        vg = dw + math.sqrt(disc) if disc > 0.0 else VG_MIN_MPS
        if vg < VG_MIN_MPS:
            vg = VG_MIN_MPS
        ae = vg * sc * cg - we
        an = vg * cc * cg - wn
        na = math.hypot(ae, an)
        # cos(chi - psi) with psi = atan2(ae, an): (sin chi ae + cos chi an) / |a|
        c = (sc * ae + cc * an) / na if na > 0.0 else 1.0
        if c < 0.1:                                                  # crab beyond 84 deg
            c = 0.1
    vgc = vg * cg
    chi_dot = G_MPS2 * c / vg * math.tan(phi)                        # eq. (5.9)
    # eq. (5.9): v_g sin(gamma^c) = min(max(b_h (h^c - h), -v_g), v_g), then Tab. 5.3 limits
    s_gc = pr.b_h * (h_cmd - h) / vg
    s_gc = -1.0 if s_gc < -1.0 else (1.0 if s_gc > 1.0 else s_gc)
    gamma_c = math.asin(s_gc)
    if gamma_c < pr.gamma_min_rad:
        gamma_c = pr.gamma_min_rad
    elif gamma_c > pr.gamma_max_rad:
        gamma_c = pr.gamma_max_rad
    # eq. (5.9): g cos(chi - psi) / v_g tan(phi^c) = b_chi (chi^c - chi), roll limit Tab. 5.3
    e_chi = math.remainder(chi_cmd - chi, math.tau)
    phi_c = math.atan(pr.b_chi * e_chi * vg / (G_MPS2 * c))
    if phi_c > pr.phi_max_rad:
        phi_c = pr.phi_max_rad
    elif phi_c < -pr.phi_max_rad:
        phi_c = -pr.phi_max_rad
    return (vgc * sc,                                                # eq. (5.9), x east
            vgc * cc,                                                # eq. (5.9), y north
            vg * sg,                                                 # eq. (5.9), h
            chi_dot,
            pr.b_gamma * (gamma_c - gamma),                          # eq. (5.9)
            pr.b_va * (va_cmd - va),                                 # eq. (5.9)
            p,
            pr.b_p_phi * (phi_c - phi) - pr.b_d_phi * p)             # eq. (5.9), roll PD


def rk4_step(s: StateTuple, dt: float, h_cmd: float, chi_cmd: float, va_cmd: float,
             we: float, wn: float, wu: float, pr: AircraftParams) -> StateTuple:
    """One classical Runge-Kutta step of `derivatives`; chi is wrapped to [0, 2 pi).

    x and y do not enter the right-hand side, so only the six other states are staged."""
    calm = wu == 0.0 and wn == 0.0 and we == 0.0
    x, y, h, chi, gam, va, phi, p = s
    hd = 0.5 * dt
    a = _rhs(h, chi, gam, va, phi, p, h_cmd, chi_cmd, va_cmd, we, wn, wu, calm, pr)
    b = _rhs(h + hd * a[2], chi + hd * a[3], gam + hd * a[4], va + hd * a[5], phi + hd * a[6],
             p + hd * a[7], h_cmd, chi_cmd, va_cmd, we, wn, wu, calm, pr)
    c = _rhs(h + hd * b[2], chi + hd * b[3], gam + hd * b[4], va + hd * b[5], phi + hd * b[6],
             p + hd * b[7], h_cmd, chi_cmd, va_cmd, we, wn, wu, calm, pr)
    d = _rhs(h + dt * c[2], chi + dt * c[3], gam + dt * c[4], va + dt * c[5], phi + dt * c[6],
             p + dt * c[7], h_cmd, chi_cmd, va_cmd, we, wn, wu, calm, pr)
    k = dt / 6.0
    return (x + k * (a[0] + 2.0 * (b[0] + c[0]) + d[0]),
            y + k * (a[1] + 2.0 * (b[1] + c[1]) + d[1]),
            h + k * (a[2] + 2.0 * (b[2] + c[2]) + d[2]),
            (chi + k * (a[3] + 2.0 * (b[3] + c[3]) + d[3])) % math.tau,
            gam + k * (a[4] + 2.0 * (b[4] + c[4]) + d[4]),
            va + k * (a[5] + 2.0 * (b[5] + c[5]) + d[5]),
            phi + k * (a[6] + 2.0 * (b[6] + c[6]) + d[6]),
            p + k * (a[7] + 2.0 * (b[7] + c[7]) + d[7]))
