"""What the local planner knows about the world, built once per map (maps are loaded once).

`PlanningWorld` holds the exact obstacle map (terrain + airspace + margins + box, eq. 3.5/3.13) used
for every verification, the local frame for LLA conversions, the Twin Stratos envelope, and caches
the conservative `FloorGrid` the OMPL validity checker reads. A map update builds a new world.

Terrain margins: an obstacle map that models the horizontal terrain margin (Tab. 5.5 #4: a point
beside a cliff is not free) exposes ``terrain_floor_m(x, y)`` (the lowest free altitude over the
terrain, both margins included) and ``terrain_envelope`` (a terrain-like grid of that surface
minus the vertical margin); the world then reads both, so the altitude fit and the floor grid
keep the horizontal margin too. Without them the floor is the elevation + the vertical margin.
"""

from __future__ import annotations

import logging
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from onboard.lpp.climb import LoiterSites
from onboard.lpp.errors import LppError
from onboard.lpp.floor_grid import FloorGrid, ZonePrism
from onboard.lpp.routes import GeodesicRoutes
from shared.flight import TWIN_STRATOS_ENVELOPE, Envelope

log = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]


class PlanningWorld:
    """Exact obstacle map + frame + envelope, and the floor grids derived from them.

    ``obstacle_map`` must provide ``is_free(points (N,3)) -> bool (N,)`` and
    ``count_collisions(points) -> int`` (shared.maps.ObstacleMap). Not thread safe (grid cache).
    """

    def __init__(self, terrain: Any, airspace: Any, obstacle_map: Any, margin_h_m: float,
                 margin_v_m: float, frame: Any = None, envelope: Envelope = TWIN_STRATOS_ENVELOPE,
                 map_id: str = "") -> None:
        self.terrain = terrain
        self.airspace = airspace
        self.obstacle_map = obstacle_map
        self.margin_h_m = float(margin_h_m)
        self.margin_v_m = float(margin_v_m)
        self.frame = frame
        self.envelope = envelope
        self.map_id = map_id
        x = np.asarray(terrain.x_m, dtype=np.float64)
        y = np.asarray(terrain.y_m, dtype=np.float64)
        box = getattr(obstacle_map, "bounds_m", None)      # the box clipped to the terrain grid
        if box is None:
            box = (float(x[0]), float(x[-1]), float(y[0]), float(y[-1]))
        self.bounds_m: tuple[float, float, float, float] = tuple(float(v) for v in box)  # type: ignore[assignment]
        self._grids: dict[tuple[float, float], FloorGrid] = {}
        self._sites: dict[tuple[float, float], LoiterSites] = {}
        self._routes: dict[tuple[float, float], GeodesicRoutes] = {}
        # the terrain surface the floor grid is built on (module docstring: terrain margins)
        self._grid_terrain = getattr(obstacle_map, "terrain_envelope", None) or terrain
        self._floor_fn = getattr(obstacle_map, "terrain_floor_m", None)
        # build the obstacle map's lazy acceleration structures now, not in the first query
        self.is_free(np.array([[x[0], y[0], 0.0]]))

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
                   map_id=str(getattr(bundle, "bundle_id", "") or getattr(bundle, "checksum", "")))

    @classmethod
    def load(cls, path: str | Path, envelope: Envelope = TWIN_STRATOS_ENVELOPE) -> PlanningWorld:
        from shared.maps.bundle import MapBundle

        return cls.from_bundle(MapBundle.load(path), envelope)

    def prepare(self, cell_m: float, extra_margin_m: float) -> None:
        """Build the floor grid, the loiter site map and the route grid now (map preparation,
        outside any query's budget: about 0.1-0.4 s for 400 km^2)."""
        self.loiter_sites(cell_m, extra_margin_m)
        self.geodesic_routes(cell_m, extra_margin_m)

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

    def loiter_sites(self, cell_m: float, extra_margin_m: float) -> LoiterSites:
        """Where loiter climbs fit on the floor grid of these settings, built on first use."""
        key = (float(cell_m), float(extra_margin_m))
        sites = self._sites.get(key)
        if sites is None:
            sites = LoiterSites(self.grid(cell_m, extra_margin_m), self.envelope.r_min_m)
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
