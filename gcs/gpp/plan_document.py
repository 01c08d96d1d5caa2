"""The plan document of a GPP run: `make_plan` and the map-frame <-> geographic conversions (pure).

The document is `shared.plan.Plan` (the schema the vehicle verifies), version 1:
``scenario_id``, ``map_bundle_id`` / ``map_checksum`` of the map the plan was made on,
``global_waypoints`` ``[{lat_deg, lon_deg, alt_amsl_m, heading_deg}]`` (the GPP's control poses),
``local_path`` ``[{lat_deg, lon_deg, alt_amsl_m}]`` (the dense initial local path, <= 100 m
apart), ``criteria`` (c_o, c_m, c_w, c_e, c_p, cost and the planned LEN/EEE/NCOL) and
``mil_metrics`` (the model-in-the-loop validation). Provenance goes into extra top-level keys:
``gpp`` ``{algorithm, seed, status, stop_reason, cfe, ct_s, iterations, history}`` and
``scenario`` ``{source, case, terrain_source}`` so ``validate`` can rebuild the same map.

The file itself is written and read by the one plan-file codec, `shared.plan.codec`
(`save_plan_file`: atomic; `load_plan_file`: bounded and strict).
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from shared.geo import LocalFrame
from shared.plan.schemas import Plan

PLAN_FILE_VERSION = 1


def poses_to_waypoints(poses_m: np.ndarray, frame: LocalFrame) -> list[dict[str, float]]:
    p = np.atleast_2d(np.asarray(poses_m, dtype=float))
    lat, lon, alt = frame.lla_from_map(p[:, :3])
    return [{"lat_deg": float(a), "lon_deg": float(b), "alt_amsl_m": float(c),
             "heading_deg": float(math.degrees(h) % 360.0)}
            for a, b, c, h in zip(lat, lon, alt, p[:, 3])]


def points_to_geo(points_m: np.ndarray, frame: LocalFrame) -> list[dict[str, float]]:
    p = np.atleast_2d(np.asarray(points_m, dtype=float))
    lat, lon, alt = frame.lla_from_map(p[:, :3])
    return [{"lat_deg": float(a), "lon_deg": float(b), "alt_amsl_m": float(c)}
            for a, b, c in zip(lat, lon, alt)]


def waypoints_to_poses(plan: Plan, frame: LocalFrame) -> np.ndarray:
    """Global waypoints of a plan as map-frame poses ``(K, 4)``."""
    w = plan.global_waypoints
    xyz = frame.map_from_lla(np.array([p.lat_deg for p in w]), np.array([p.lon_deg for p in w]),
                             np.array([p.alt_amsl_m for p in w]))
    return np.column_stack([xyz, np.radians([p.heading_deg for p in w])])


def local_path_to_map(plan: Plan, frame: LocalFrame) -> np.ndarray:
    """Local path of a plan in the map frame ``(M, 3)``."""
    lp = plan.local_path
    return frame.map_from_lla(np.array([p.lat_deg for p in lp]), np.array([p.lon_deg for p in lp]),
                              np.array([p.alt_amsl_m for p in lp]))


def make_plan(*, scenario_id: str, bundle_id: str, checksum: str, frame: LocalFrame,
              control_poses_m: np.ndarray, local_path_m: np.ndarray,
              criteria: dict[str, Any], mil_metrics: dict[str, Any],
              gpp: dict[str, Any], scenario: dict[str, Any]) -> Plan:
    """Build (and validate) the plan document."""
    doc = {"version": PLAN_FILE_VERSION, "scenario_id": scenario_id,
           "map_bundle_id": bundle_id, "map_checksum": checksum,
           "global_waypoints": poses_to_waypoints(control_poses_m, frame),
           "local_path": points_to_geo(local_path_m, frame),
           "criteria": dict(criteria), "mil_metrics": dict(mil_metrics),
           "gpp": gpp, "scenario": scenario}
    return Plan.from_dict(json.loads(json.dumps(doc)))

