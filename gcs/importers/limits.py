"""Vertical limits and shapes shared by the airspace importers (OpenAir, ED-269).

Units: feet (0.3048 m), metres, flight levels. References: AMSL / MSL (metres above mean sea
level), AGL / GND / SFC (above the terrain: a ground-referenced limit, `VerticalLimit` ref
"agl"), STD and FL (pressure altitude). **Flight levels and STD altitudes use the ICAO standard
atmosphere** (ISO 2533 / ICAO Doc 7488): a pressure altitude of H feet is the ISA geopotential
altitude 0.3048 H gpm, converted to geometric height by z = R H / (R - H), R = 6 356 766 m. The
real height of a flight level differs from this by the day's deviation from ISA (QNH and
temperature: typically tens of metres, up to ~300 m in deep lows or cold air), which a planner
must allow for with its vertical margin; we do not apply a QNH. "Unlimited" ceilings become
`UNLIMITED_AMSL_M`.

Shapes: circles and arcs are polygons whose vertices lie at r / cos(step / 2) from the centre,
so every edge lies outside the true circle (a circle's polygon contains it: a no-fly zone does
not shrink by discretisation), with at most `ARC_STEP_DEG` per edge. An arc's two end points stay
on the circle (they join the neighbouring points of the boundary), so the two edges next to them
cut inside it by at most r (1 - cos(step / 2)) = 0.1 % of the radius (10 m at 10 km), well
within the obstacle map's horizontal margin. Points around a centre are
placed with the project's own geodesy (a `LocalFrame` at the centre, ENU offsets).
"""

from __future__ import annotations

import math

import numpy as np

from shared.geo import LocalFrame
from shared.maps.airspace import VerticalLimit
from shared.maps.errors import MapError

__all__ = ["ARC_STEP_DEG", "FT_M", "NM_M", "UNLIMITED_AMSL_M", "arc_points",
           "bearing_and_distance", "circle_ring", "flight_level_m", "limit_from"]

FT_M = 0.3048
NM_M = 1852.0
#: "Unlimited" ceiling: above anything this aircraft flies (the plan schema's altitude limit).
UNLIMITED_AMSL_M = 30_000.0
ARC_STEP_DEG = 5.0
_R_GPM = 6_356_766.0


def flight_level_m(pressure_altitude_ft: float) -> float:
    """Geometric height AMSL [m] of a pressure altitude [ft] in the ISA (module docstring)."""
    h = pressure_altitude_ft * FT_M
    return _R_GPM * h / (_R_GPM - h)


def limit_from(value: float, unit: str, ref: str, where: str) -> VerticalLimit:
    """A limit from a number, a unit (``ft``, ``m``, ``fl``) and a reference (``amsl``, ``agl``,
    ``std``); errors name ``where``."""
    u, r = unit.lower(), ref.lower()
    if not math.isfinite(value):
        raise MapError(f"{where}: altitude {value!r} is not a finite number")
    if u == "fl" or r == "std":
        if u == "m":
            raise MapError(f"{where}: a pressure altitude (STD) must be in feet or a flight level")
        ft = value * 100.0 if u == "fl" else value
        return VerticalLimit(flight_level_m(ft), "amsl")
    if u not in ("ft", "m"):
        raise MapError(f"{where}: unit {unit!r} is not ft, m or FL")
    metres = value * FT_M if u == "ft" else value
    if r not in ("amsl", "agl"):
        raise MapError(f"{where}: reference {ref!r} is not AMSL, AGL or STD")
    return VerticalLimit(metres, r)


def _ring_around(lat_deg: float, lon_deg: float, radius_m: float,
                 bearings_deg: np.ndarray) -> np.ndarray:
    """(K, 2) [lat, lon] at ``radius_m`` from the centre along the given true bearings."""
    frame = LocalFrame(lat_deg, lon_deg, 0.0)
    b = np.radians(bearings_deg)
    lat, lon, _ = frame.lla_from_enu(np.column_stack([radius_m * np.sin(b), radius_m * np.cos(b),
                                                      np.zeros(len(b))]))
    return np.column_stack([lat, lon])


def circle_ring(lat_deg: float, lon_deg: float, radius_m: float, where: str) -> np.ndarray:
    """A circle as a (K, 2) [lat, lon] polygon containing it (module docstring)."""
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise MapError(f"{where}: circle radius {radius_m!r} m must be positive")
    n = int(math.ceil(360.0 / ARC_STEP_DEG))
    step = 360.0 / n
    r_out = radius_m / math.cos(math.radians(step / 2.0))
    return _ring_around(lat_deg, lon_deg, r_out, step * np.arange(n))


def arc_points(lat_deg: float, lon_deg: float, radius_m: float, start_deg: float, end_deg: float,
               clockwise: bool, where: str) -> np.ndarray:
    """An arc from bearing ``start_deg`` to ``end_deg`` (true, degrees) around a centre: its
    end points on the circle, the points between outside it (module docstring). (K, 2)."""
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise MapError(f"{where}: arc radius {radius_m!r} m must be positive")
    sweep = (end_deg - start_deg) % 360.0 if clockwise else -((start_deg - end_deg) % 360.0)
    if sweep == 0.0:
        sweep = 360.0 if clockwise else -360.0
    n = max(int(math.ceil(abs(sweep) / ARC_STEP_DEG)), 1)
    step = sweep / n
    inner = start_deg + step * (np.arange(n - 1) + 1.0)
    r_out = radius_m / math.cos(math.radians(abs(step) / 2.0))
    ends = _ring_around(lat_deg, lon_deg, radius_m, np.array([start_deg, end_deg]))
    mid = _ring_around(lat_deg, lon_deg, r_out, inner) if n > 1 else np.zeros((0, 2))
    return np.vstack([ends[:1], mid, ends[1:]])


def bearing_and_distance(lat0: float, lon0: float, lat: float, lon: float) -> tuple[float, float]:
    """True bearing [deg] and horizontal distance [m] from (lat0, lon0) to (lat, lon) (ENU at the
    first point)."""
    e, n, _ = LocalFrame(lat0, lon0, 0.0).enu_from_lla(lat, lon, 0.0)[0]
    return math.degrees(math.atan2(e, n)) % 360.0, math.hypot(e, n)
