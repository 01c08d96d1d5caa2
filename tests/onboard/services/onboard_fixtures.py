"""Shared builders for service/supervisor tests: a flat map bundle, a plan on it, signing keys."""

from __future__ import annotations

import math

import numpy as np

from shared.geo import LocalFrame
from shared.maps import Airspace, MapBundle, NoFlyZone, Terrain
from shared.plan import GeoPoint, Plan, Waypoint

LAT0, LON0 = 49.2, 19.8
GROUND_M = 500.0
CRUISE_M = 1000.0
FRAME = LocalFrame(LAT0, LON0, 0.0)


def flat_bundle(nfz_east_m: tuple[float, float] | None = None, ground_m: float = GROUND_M,
                nfz_half_width_m: float = 9000.0) -> MapBundle:
    """20 x 20 km flat terrain at ``ground_m`` around the origin; optional NFZ x in [a, b] m,
    |y| <= ``nfz_half_width_m``."""
    x = np.arange(-10_000.0, 10_001.0, 500.0)
    terrain = Terrain(x, x.copy(), np.full((len(x), len(x)), ground_m, dtype=np.float32), source="test-flat")
    zones = ()
    if nfz_east_m is not None:
        a, b = nfz_east_m
        zones = (NoFlyZone("nfz1", "band", np.array([[a, -nfz_half_width_m], [b, -nfz_half_width_m],
                                                            [b, nfz_half_width_m], [a, nfz_half_width_m]]),
                           0.0, 5000.0),)
    s, n = LAT0 - 0.085, LAT0 + 0.085
    w, e = LON0 - 0.13, LON0 + 0.13
    return MapBundle(frame=FRAME, box=(s, w, n, e), terrain=terrain, airspace=Airspace(zones),
                     margin_h_m=100.0, margin_v_m=100.0)


def lla(x_m: float, y_m: float, z_m: float) -> GeoPoint:
    lat, lon, alt = FRAME.lla_from_map(np.array([[x_m, y_m, z_m]]))
    return GeoPoint(float(lat[0]), float(lon[0]), float(alt[0]))


def east_plan(bundle: MapBundle, x0: float = -6000.0, x1: float = 6000.0, spacing: float = 100.0,
              version: int = 1) -> Plan:
    """A straight eastbound plan at CRUISE_M along y = 0, global waypoints every 2 km."""
    xs = np.arange(x0, x1 + 1e-6, spacing)
    pts = [lla(x, 0.0, CRUISE_M) for x in xs]
    gws = [Waypoint(p.lat_deg, p.lon_deg, p.alt_amsl_m, 90.0) for p in pts[::20]]
    if gws[-1].lon_deg != pts[-1].lon_deg:
        gws.append(Waypoint(pts[-1].lat_deg, pts[-1].lon_deg, pts[-1].alt_amsl_m, 90.0))
    return Plan.from_dict({"version": version, "scenario_id": "test-east",
                           "map": {"bundle_id": bundle.bundle_id, "checksum": bundle.checksum},
                           "global_waypoints": [w.to_dict() for w in gws],
                           "local_path": [p.to_dict() for p in pts]})


def heading_deg(a: GeoPoint, b: GeoPoint) -> float:
    return math.degrees(math.atan2(math.radians(b.lon_deg - a.lon_deg) * math.cos(math.radians(a.lat_deg)),
                                   math.radians(b.lat_deg - a.lat_deg))) % 360
