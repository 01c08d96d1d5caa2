"""What the local planner knows about the world, built once per map (maps are loaded once).

`PlanningWorld` holds the exact obstacle map (terrain + airspace + margins + box, eq. 3.5/3.13) used
for every verification, the local frame for LLA conversions, the Twin Stratos envelope, and caches
the conservative `FloorGrid` the OMPL validity checker reads. A map update builds a new world.

Terrain margins: an obstacle map that models the horizontal terrain margin (Tab. 5.5 #4: a point
beside a cliff is not free) exposes ``terrain_floor_m(x, y)`` (the lowest free altitude over the
terrain, both margins included) and ``terrain_envelope`` (a terrain-like grid of that surface
minus the vertical margin); the world then reads both, so the altitude fit and the floor grid
keep the horizontal margin too. Without them the floor is the elevation + the vertical margin.

Wind (the map's 4D wind of eq. 3.9, `shared.maps.WindMap`, or None): `envelope_for` gives a
query the envelope with the wind-safe turn radius of `shared.flight.wind_safe` for the strongest
wind within ``WIND_REGION_M`` of its start and goal, between its lowest altitude and its highest
+ the planner's headroom (rounded up to ``RADIUS_ROUND_M``, or up to a radius whose loiter sites
are built when one is within ``RADIUS_SNAP`` above: building them for a new radius costs 0.2-0.5
s of a query's budget, and `prepare` builds those of the whole map's strongest wind); `ground_track_problem` says whether a sampled path is a ground track the aircraft can
hold in that wind. A map without wind, or whose wind is zero everywhere, plans exactly as in
still air (the world's own envelope, no ground-track check).
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from onboard.lpp.climb import LoiterSites
from onboard.lpp.config import PlannerConfig
from onboard.lpp.errors import LppError
from onboard.lpp.floor_grid import FloorGrid, ZonePrism
from onboard.lpp.routes import GeodesicRoutes
from shared.flight import TWIN_STRATOS, TWIN_STRATOS_ENVELOPE, AircraftParams, Envelope
from shared.flight.wind_safe import check_ground_track, max_wind_mps, wind_safe_envelope

log = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]
#: the wind-safe radius takes the strongest wind within this distance of a query's start / goal
WIND_REGION_M = 10_000.0
#: wind-safe radii are rounded up to multiples of this (one loiter site map per radius)
RADIUS_ROUND_M = 25.0
#: a query takes a larger radius whose loiter sites exist when it is at most this much larger
RADIUS_SNAP = 0.10


class PlanningWorld:
    """Exact obstacle map + frame + envelope, and the floor grids derived from them.

    ``obstacle_map`` must provide ``is_free(points (N,3)) -> bool (N,)`` and
    ``count_collisions(points) -> int`` (shared.maps.ObstacleMap). ``wind``: the map's
    `shared.maps.WindMap` or None; ``params``: the aircraft whose airspeed and roll limit set the
    wind-safe radius. Not thread safe (grid cache).
    """

    def __init__(self, terrain: Any, airspace: Any, obstacle_map: Any, margin_h_m: float,
                 margin_v_m: float, frame: Any = None, envelope: Envelope = TWIN_STRATOS_ENVELOPE,
                 map_id: str = "", wind: Any = None,
                 params: AircraftParams = TWIN_STRATOS) -> None:
        self.terrain = terrain
        self.airspace = airspace
        self.obstacle_map = obstacle_map
        self.margin_h_m = float(margin_h_m)
        self.margin_v_m = float(margin_v_m)
        self.frame = frame
        self.envelope = envelope
        self.map_id = map_id
        self.params = params
        calm = wind is None or not bool(np.any(np.asarray(wind.wind_enu_mps)[..., :2]))
        self.wind = None if calm else wind
        x = np.asarray(terrain.x_m, dtype=np.float64)
        y = np.asarray(terrain.y_m, dtype=np.float64)
        box = getattr(obstacle_map, "bounds_m", None)      # the box clipped to the terrain grid
        if box is None:
            box = (float(x[0]), float(x[-1]), float(y[0]), float(y[-1]))
        self.bounds_m: tuple[float, float, float, float] = tuple(float(v) for v in box)  # type: ignore[assignment]
        self._grids: dict[tuple[float, float], FloorGrid] = {}
        self._sites: dict[tuple[float, float, float], LoiterSites] = {}
        self._routes: dict[tuple[float, float], GeodesicRoutes] = {}
        # the terrain surface the floor grid is built on (module docstring: terrain margins)
        self._grid_terrain = getattr(obstacle_map, "terrain_envelope", None) or terrain
        self._floor_fn = getattr(obstacle_map, "terrain_floor_m", None)
        # build the obstacle map's lazy acceleration structures now, not in the first query
        self.is_free(np.array([[x[0], y[0], 0.0]]))
        if self.wind is not None:     # and the wind map's (its lazily built slice tables)
            self.ground_track_problem(np.linspace([x[0], y[0], 0.0], [x[-1], y[-1], 0.0], 4), 0.0)

    @property
    def zones(self) -> tuple[Any, ...]:
        return tuple(getattr(self.airspace, "zones", ()) or ())

    @classmethod
    def from_bundle(cls, bundle: Any, envelope: Envelope = TWIN_STRATOS_ENVELOPE) -> PlanningWorld:
        """From a `shared.maps.MapBundle` (its obstacle map carries the safety margins)."""
        omap = bundle.obstacle_map()
        mh = getattr(omap, "margin_h_m", getattr(bundle, "margin_h_m", None))
        mv = getattr(omap, "margin_v_m", getattr(bundle, "margin_v_m", None))
        if mh is None or mv is None:
            raise LppError("map bundle: its obstacle map exposes no margin_h_m / margin_v_m")
        return cls(bundle.terrain, bundle.airspace, omap, float(mh), float(mv),
                   frame=bundle.frame, envelope=envelope,
                   map_id=str(getattr(bundle, "bundle_id", "") or getattr(bundle, "checksum", "")),
                   wind=getattr(bundle, "wind", None))

    @classmethod
    def load(cls, path: str | Path, envelope: Envelope = TWIN_STRATOS_ENVELOPE) -> PlanningWorld:
        from shared.maps.bundle import MapBundle

        return cls.from_bundle(MapBundle.load(path), envelope)

    def prepare(self, cell_m: float, extra_margin_m: float) -> None:
        """Build the floor grid, the loiter site map and the route grid now (map preparation,
        outside any query's budget: about 0.1-0.4 s for 400 km^2); in wind also the loiter
        sites of the wind-safe radius of the whole map (a uniform wind's only radius)."""
        self.loiter_sites(cell_m, extra_margin_m)
        if self.wind is not None:
            r = self.envelope_for(None, None, PlannerConfig().z_headroom_m).r_min_m
            self.loiter_sites(cell_m, extra_margin_m, r)
        self.geodesic_routes(cell_m, extra_margin_m)

    def envelope_for(self, start: FloatArray | None, goal: FloatArray | None,
                     headroom_m: float) -> Envelope:
        """The envelope of a query from ``start`` to ``goal`` (poses): the world's own in still
        air, else with the wind-safe turn radius for the strongest wind within
        ``WIND_REGION_M`` of both, from their lower altitude to their higher + ``headroom_m``
        (module docstring). None for both: the whole map, from its lowest terrain to its highest
        + the vertical margin + ``headroom_m``."""
        if self.wind is None:
            return self.envelope
        if start is None or goal is None:
            elev = np.asarray(self.terrain.elev_m)
            w = max_wind_mps(self.wind, float(np.nanmin(elev)),
                             float(np.nanmax(elev)) + self.margin_v_m + float(headroom_m))
        else:
            ends = np.vstack([np.asarray(start)[:3], np.asarray(goal)[:3]])
            box = (float(ends[:, 0].min()) - WIND_REGION_M, float(ends[:, 0].max()) + WIND_REGION_M,
                   float(ends[:, 1].min()) - WIND_REGION_M, float(ends[:, 1].max()) + WIND_REGION_M)
            w = max_wind_mps(self.wind, float(ends[:, 2].min()),
                             float(ends[:, 2].max()) + float(headroom_m), box)
        env = wind_safe_envelope(self.envelope, self.params, w, RADIUS_ROUND_M)
        r = env.r_min_m
        built = [k[2] for k in self._sites if r < k[2] <= r * (1.0 + RADIUS_SNAP)]
        if env is self.envelope or not built or any(k[2] == r for k in self._sites):
            return env
        return Envelope(min(built), env.gamma_min_rad, env.gamma_max_rad)

    def ground_track_problem(self, points_m: FloatArray, t0_s: float) -> str | None:
        """None if the aircraft can hold the sampled ground track ``points_m`` (N, >= 3) from
        mission time ``t0_s`` in the map's wind (`shared.flight.wind_safe.check_ground_track`;
        always None without wind), else why not."""
        if self.wind is None:
            return None
        c = check_ground_track(points_m, self.wind, t0_s, self.params)
        return None if c.ok else c.reason

    def grid(self, cell_m: float, extra_margin_m: float) -> FloorGrid:
        """The floor grid for these settings, built on first use (about 0.1 s for 400 km^2)."""
        key = (float(cell_m), float(extra_margin_m))
        g = self._grids.get(key)
        if g is None:
            zones = [ZonePrism(np.asarray(z.polygon_m, dtype=np.float64), float(z.floor_m),
                               float(z.ceiling_m)) for z in self.zones]
            t = self._grid_terrain
            g = FloorGrid(t.x_m, t.y_m, t.elev_m, zones,
                          self.margin_h_m, self.margin_v_m, cell_m=cell_m,
                          extra_margin_m=extra_margin_m, bounds_m=self.bounds_m)
            self._grids[key] = g
        return g

    def loiter_sites(self, cell_m: float, extra_margin_m: float,
                     r_min_m: float | None = None) -> LoiterSites:
        """Where loiter climbs of turn radius ``r_min_m`` (default the world's envelope's) fit on
        the floor grid of these settings, built on first use."""
        r = self.envelope.r_min_m if r_min_m is None else float(r_min_m)
        key = (float(cell_m), float(extra_margin_m), r)
        sites = self._sites.get(key)
        if sites is None:
            sites = LoiterSites(self.grid(cell_m, extra_margin_m), r)
            self._sites[key] = sites
        return sites

    def geodesic_routes(self, cell_m: float, extra_margin_m: float) -> GeodesicRoutes:
        """The coarse route grid on the floor grid of these settings, built on first use."""
        key = (float(cell_m), float(extra_margin_m))
        routes = self._routes.get(key)
        if routes is None:
            routes = GeodesicRoutes(self.grid(cell_m, extra_margin_m))
            self._routes[key] = routes
        return routes

    def terrain_floor_m(self, x_m: FloatArray, y_m: FloatArray) -> FloatArray:
        """Lowest free altitude over the terrain at map-frame (x, y), m AMSL (NaN outside the
        terrain grid): the obstacle map's own (both margins) when it has one, else elevation +
        vertical margin. No-fly zones are not included (their floors and ceilings make free space
        non-monotonic in z); the exact check `is_free` covers them."""
        if self._floor_fn is not None:
            return np.asarray(self._floor_fn(x_m, y_m), dtype=np.float64)
        return np.asarray(self.terrain.elevation_m(x_m, y_m), dtype=np.float64) + self.margin_v_m

    def is_free(self, points: NDArray[np.floating]) -> NDArray[np.bool_]:
        return np.asarray(self.obstacle_map.is_free(np.asarray(points, dtype=np.float64).reshape(-1, 3)),
                          dtype=bool)

    def blocked_reason(self, pose: FloatArray) -> str | None:
        """None if the pose's position is free in the exact obstacle map, else why not."""
        p = np.asarray(pose[:3], dtype=np.float64).reshape(1, 3)
        if bool(self.is_free(p)[0]):
            return None
        x, y, z = (float(v) for v in p[0])
        x_lo, x_hi, y_lo, y_hi = self.bounds_m
        if not (x_lo <= x <= x_hi and y_lo <= y <= y_hi):
            return (f"({x:.0f}, {y:.0f}) m is outside the map "
                    f"[{x_lo:.0f}, {x_hi:.0f}] x [{y_lo:.0f}, {y_hi:.0f}] m")
        elev = float(np.asarray(self.terrain.elevation_m(np.array([x]), np.array([y])))[0])
        if not math.isfinite(elev):
            return f"({x:.0f}, {y:.0f}) m is outside the terrain grid"
        if z < elev + self.margin_v_m:
            return (f"z = {z:.0f} m AMSL is below terrain {elev:.0f} m + margin "
                    f"{self.margin_v_m:.0f} m")
        floor = float(self.terrain_floor_m(np.array([x]), np.array([y]))[0])
        if z <= floor:
            return (f"z = {z:.0f} m AMSL is below the terrain floor {floor:.0f} m (terrain within "
                    f"the horizontal margin {self.margin_h_m:.0f} m + vertical margin "
                    f"{self.margin_v_m:.0f} m)")
        for zone in self.zones:
            if bool(np.asarray(zone.contains(p, self.margin_h_m, self.margin_v_m))[0]):
                name = getattr(zone, "name", "") or getattr(zone, "id", "")
                return (f"({x:.0f}, {y:.0f}, {z:.0f}) m is inside no-fly zone {name!r} "
                        f"(floor {zone.floor_m:.0f} m, ceiling {zone.ceiling_m:.0f} m, "
                        f"margins {self.margin_h_m:.0f} / {self.margin_v_m:.0f} m)")
        return f"({x:.0f}, {y:.0f}, {z:.0f}) m is not free in the obstacle map (terrain or NFZ margin)"
