"""Scenario -> map bundle -> `GppProblem` (the checks that need the map live here).

Terrain: ``source: srtm`` reads the tiles from the given SRTM folder (``synthetic_everest``: the
SYNTHETIC TERRAIN of `shared.maps.synthetic_everest`); with no folder given an SRTM
map falls back to the deterministic synthetic terrain of the scenario's seed and says so in
`BuiltMap.notes` (the CLI prints it). Wind: none, constant, or `WindMap.synthetic` over the map
box, 0-8000 m AMSL (or 2 km above the highest ground), for ``duration_s`` (12 h by default, the thesis's forecast window), with the
scenario's reference speed at 1000 m above the lowest ground. Pollution: `PollutionModel`
(eq. 3.14) at the scenario's centre and growth rate. The margins of the scenario become the
bundle's margins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs.gpp.coverage import MeasurementPolygon
from gcs.gpp.errors import GppError
from gcs.gpp.problem import GppProblem
from gcs.gpp.scenario import PointSpec, PoseSpec, Scenario
from shared.flight import Envelope
from shared.flight.wind_safe import max_wind_mps, wind_safe_radius_m
from shared.geo import LocalFrame
from shared.maps import Airspace, MapBundle, NoFlyZone, PollutionModel, Terrain, WindMap


@dataclass(frozen=True)
class BuiltMap:
    bundle: MapBundle
    terrain_source: str          # "srtm" | "synthetic" | "synthetic_everest" | "bundle"
    notes: tuple[str, ...] = ()


def _resolve(base_dir: str, p: str) -> Path:
    q = Path(p)
    return q if q.is_absolute() else Path(base_dir) / q


def build_map(sc: Scenario, srtm_dir: str | Path | None = None) -> BuiltMap:
    """The scenario's map bundle (loaded or built)."""
    m = sc.map
    if m.bundle is not None:
        b = MapBundle.load(_resolve(m.base_dir, m.bundle))
        return BuiltMap(b.replace(margin_h_m=max(sc.margins.horizontal_m, 1e-3),
                                  margin_v_m=max(sc.margins.vertical_m, 1e-3)), "bundle")
    assert m.box is not None and m.origin is not None
    frame = LocalFrame(*m.origin)
    notes: list[str] = []
    if m.terrain_source == "srtm" and srtm_dir is not None:
        terrain = Terrain.from_srtm(srtm_dir, frame, m.box, m.terrain_spacing_m)
        src = "srtm"
    elif m.terrain_source == "synthetic_everest":
        terrain = Terrain.synthetic_everest(frame, m.box, m.terrain_spacing_m)
        src = "synthetic_everest"
        notes.append("SYNTHETIC TERRAIN shaped like the thesis's Everest box (shared/maps/"
                     "synthetic_everest.py): not real ground")
    else:
        terrain = Terrain.synthetic(frame, m.box, m.terrain_spacing_m, seed=m.terrain_seed)
        src = "synthetic"
        if m.terrain_source == "srtm":
            notes.append(f"scenario {sc.id!r} wants SRTM terrain but no SRTM folder was given "
                         f"(--srtm-dir or STRATOS_SRTM_DIR): using synthetic terrain "
                         f"(seed {m.terrain_seed}) instead")
    zones = []
    for z in m.zones:
        poly = np.asarray(z.polygon, dtype=float)
        if z.geographic:
            xy = frame.map_from_lla(poly[:, 0], poly[:, 1], np.zeros(len(poly)))[:, :2]
        else:
            xy = poly
        zones.append(NoFlyZone(z.id, z.name, xy, z.floor_m, z.ceiling_m))
    airspace = Airspace(tuple(zones))
    if m.airspace_geojson is not None:
        extra = Airspace.from_geojson(_resolve(m.base_dir, m.airspace_geojson), frame)
        airspace = Airspace(tuple(airspace.zones) + tuple(extra.zones))
    xmin, xmax, ymin, ymax = terrain.bounds_m
    wind = None
    if m.wind_model == "constant":
        wind = WindMap.constant(np.asarray(m.wind_enu_mps))
    elif m.wind_model == "synthetic":
        # up to 8000 m AMSL, or 2000 m above the highest ground (the Everest box: 10,848 m)
        top_m = max(8000.0, float(terrain.elev_m.max()) + 2000.0)
        wind = WindMap.synthetic((xmin, xmax), (ymin, ymax), (0.0, top_m),
                                 (0.0, m.wind_duration_s), seed=m.wind_seed,
                                 ref_speed_mps=m.wind_speed_mps,
                                 ground_amsl_m=float(terrain.elev_m.min()))
    center = point_to_map(sc.pollution.center, frame)
    pollution = PollutionModel(center, sc.pollution.rate_per_m)
    bundle = MapBundle(frame=frame, box=m.box, terrain=terrain, airspace=airspace, wind=wind,
                       pollution=pollution, margin_h_m=max(sc.margins.horizontal_m, 1e-3),
                       margin_v_m=max(sc.margins.vertical_m, 1e-3))
    return BuiltMap(bundle, src, tuple(notes))


def for_case(built: BuiltMap, sc: Scenario) -> BuiltMap:
    """``built`` with the pollution layer of ``sc`` (cases of one scenario share the terrain,
    airspace and wind; only the pollution centre differs)."""
    b = built.bundle
    pol = PollutionModel(point_to_map(sc.pollution.center, b.frame), sc.pollution.rate_per_m)
    return BuiltMap(b.replace(pollution=pol), built.terrain_source, built.notes)


def pose_to_map(p: PoseSpec, frame: LocalFrame) -> np.ndarray:
    """(x, y, z AMSL, heading rad clockwise from north in [0, 2 pi))."""
    if p.lat_deg is not None:
        xyz = frame.map_from_lla(p.lat_deg, p.lon_deg, p.alt_amsl_m).reshape(3)
    else:
        xyz = np.array([p.x_m, p.y_m, p.alt_amsl_m], dtype=float)
    return np.array([xyz[0], xyz[1], xyz[2], math.radians(p.heading_deg) % (2 * math.pi)])


def point_to_map(p: PointSpec, frame: LocalFrame) -> np.ndarray:
    if p.lat_deg is not None:
        return frame.map_from_lla(p.lat_deg, p.lon_deg, p.alt_amsl_m).reshape(3)
    return np.array([p.x_m, p.y_m, p.alt_amsl_m], dtype=float)


def envelope_of(sc: Scenario) -> Envelope:
    """The still-air envelope of the scenario's aircraft profile (Tab. 5.5): R = v_a^2 / (g tan
    phi_max) (469.6 m), climb <= pi/90, descent <= pi/12 unless the scenario overrides them."""
    return sc.kinematics.envelope()


def planning_envelope(sc: Scenario, wind: WindMap | None) -> Envelope:
    """The envelope the GPP plans with. Choice (the thesis plans with the still-air 469 m and
    saw its follower miss turns in wind, Fig. 5.28): the turn radius is the ground-track radius
    the aircraft can hold downwind at full bank, ``(v_a + w_max)^2 / (g tan phi_max)``, with
    ``w_max`` the strongest wind of the map at the planning altitudes (`shared.flight.wind_safe`,
    shared with the LPP). Still air gives 469 m."""
    p = sc.kinematics.params()
    d = sc.decision
    w = max_wind_mps(wind, min(d.alt_min_m, sc.measurement.alt_amsl_m),
                     max(d.alt_max_m, sc.measurement.alt_amsl_m))
    return p.envelope(wind_safe_radius_m(p, w))


def _check_pose_free(name: str, pose: np.ndarray, bundle: MapBundle, sc: Scenario) -> None:
    p = pose[None, :3]
    xmin, xmax, ymin, ymax = bundle.terrain.bounds_m
    if not (xmin <= pose[0] <= xmax and ymin <= pose[1] <= ymax):
        raise GppError(f"{name}: position ({pose[0]:.0f}, {pose[1]:.0f}) m is outside the map box "
                       f"x [{xmin:.0f}, {xmax:.0f}], y [{ymin:.0f}, {ymax:.0f}]")
    mv, mh = sc.margins.vertical_m, sc.margins.horizontal_m
    om = bundle.obstacle_map()
    floor = float(om.terrain_floor_m(p[:, 0], p[:, 1])[0])
    if not float(pose[2]) > floor:
        ground = float(bundle.terrain.elevation_m(p[:, 0], p[:, 1])[0])
        high = floor - om.margin_v_m
        raise GppError(f"{name}.alt_amsl_m: {float(pose[2])!r} is inside terrain + margins (ground "
                       f"{ground:.0f} m, highest within {om.margin_h_m:.0f} m {high:.0f} m, "
                       f"+ {mv:.0f} m)")
    if bundle.airspace is not None and bool(bundle.airspace.contains(p, mh, mv)[0]):
        ids = [z.id for z in bundle.airspace.zones if bool(z.contains(p, mh, mv)[0])]
        raise GppError(f"{name}: pose ({pose[0]:.0f}, {pose[1]:.0f}, {pose[2]:.0f}) m is inside "
                       f"no-fly zone {', '.join(ids)} (with margins {mh:.0f}/{mv:.0f} m)")


def build_problem(sc: Scenario, bundle: MapBundle) -> GppProblem:
    """The optimisation problem of a scenario on a map; raises GppError for an impossible one."""
    env = planning_envelope(sc, bundle.wind)
    params = sc.kinematics.params()
    start = pose_to_map(sc.start, bundle.frame)
    goal = pose_to_map(sc.goal, bundle.frame)
    _check_pose_free("start", start, bundle, sc)
    _check_pose_free("goal", goal, bundle, sc)
    ms = sc.measurement
    poly = MeasurementPolygon(ms.radius_m, ms.vertices, ms.alt_amsl_m, ms.lane_spacing_m,
                              math.radians(ms.lane_heading_deg))
    poly.check_fits(envelope_of(sc).r_min_m)
    if bundle.pollution is None:
        raise GppError("pollution: the map bundle has no pollution layer")
    d = sc.decision
    return GppProblem(
        scenario_id=sc.full_id, terrain=bundle.terrain, airspace=bundle.airspace,
        wind=bundle.wind, pollution=bundle.pollution.pollution, env=env,
        airspeed_mps=params.va_cmd_mps, params=params, start=start, goal=goal, polygon=poly,
        n_s_max=d.max_waypoints_start, n_g_max=d.max_waypoints_goal,
        alt_range_m=(d.alt_min_m, d.alt_max_m), box_margin_m=d.box_margin_m,
        weights=sc.criteria.weights, scaling=sc.criteria.scaling,
        margin_h_m=sc.margins.horizontal_m + sc.margins.planning_buffer_h_m,
        margin_v_m=sc.margins.vertical_m + sc.margins.planning_buffer_v_m,
        sample_step_m=sc.criteria.sample_step_m, energy_wind_aware=sc.criteria.energy_wind_aware,
        t0_s=sc.criteria.t0_s,
        template_center_xy=point_to_map(sc.pollution.center, bundle.frame)[:2],
        edge_buffer_m=sc.margins.planning_buffer_h_m)
