"""The human-expert reference path, written by rule without the optimizer (Figs. 5.31, 5.33).

What a mission planner clicks in a ground-station map: a lawnmower over the *predicted*
pollution area (the disc of the scenario's measurement radius about the pollution model's
centre, eq. 3.14: the expert puts the pattern where the forecast says the peak is, not where an
optimizer found a clear pocket), with the scenario's lane spacing and lane heading, entered at
the lane end nearest the start, and joined to the start and the goal by straight legs. Every
lane is flown at the measurement altitude; there are no intermediate turn points, so the
autopilot's follower flies the corners (the thesis: "the exact way of reaching them is left to
the simulated onboard low-level controller", 5.7.3, and "the reference path is not checked for
feasibility").

Climbs (``climb_loiters``, on by default): where a leg's height change cannot be flown within
its horizontal length at the aircraft's limit (climb pi/90, descent pi/12, Tab. 5.3; used to
90 %), the expert starts the leg with a loiter at its first waypoint, as a planner clicks a
loiter-to-altitude item and as the thesis's Kongsvegen reference does ("helical ascend and
descend", 5.7.3): whole right-hand circles of radius half the lane spacing (the scenario's own
turn size), tangent to the leg at its start, changing height evenly, until what is left fits
the leg. Without it, a 2 deg aircraft reaches Żywiec's lanes 250 m low.

Lanes (``lawnmower_lanes``): ``n = max(2, floor(2 r / s))`` chords of the disc at offsets
``(k - (n - 1) / 2) s`` across the lane heading, each from edge to edge
(half length ``sqrt(r^2 - c^2)``), alternating direction: the lanes cover the disc up to
``s / 2`` beside the outer lanes, the lawnmower's usual rule.

`fly_expert` flies the waypoints in the MIL exactly as a plan is validated (the same plant, L1
follower, wind and metrics) and reports FT and its bound, LEN, SMOO, EEE, NCOL against the
obstacle map with margins, and whether it reached the goal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gcs.gpp.build import BuiltMap, point_to_map, pose_to_map
from gcs.gpp.errors import GppError
from gcs.gpp.scenario import Scenario
from gcs.gpp.validation import MilReport


def lawnmower_lanes(center_xy: np.ndarray, radius_m: float, spacing_m: float,
                    heading_rad: float) -> np.ndarray:
    """``(n, 2, 2)`` lane end points (map-frame xy): the chords of the disc of ``radius_m``
    about ``center_xy``, ``spacing_m`` apart along ``heading_rad`` (clockwise from north),
    alternating direction, the first lane on the left of the heading."""
    if not (math.isfinite(radius_m) and radius_m > 0):
        raise GppError(f"measurement.radius_m: {radius_m!r} must be a positive number")
    if not (math.isfinite(spacing_m) and 0 < spacing_m <= 2.0 * radius_m):
        raise GppError(f"measurement.lane_spacing_m: {spacing_m!r} must be in (0, 2 x radius "
                       f"{2.0 * radius_m:g}]")
    n = max(2, int(math.floor(2.0 * radius_m / spacing_m + 1e-9)))
    u = np.array([math.sin(heading_rad), math.cos(heading_rad)])       # along the lanes
    v = np.array([math.cos(heading_rad), -math.sin(heading_rad)])      # across, to the right
    offs = (np.arange(n) - (n - 1) / 2.0) * spacing_m
    half = np.sqrt(np.maximum(radius_m ** 2 - offs ** 2, 0.0))
    c = np.asarray(center_xy, dtype=float)[:2]
    a = c + offs[:, None] * v - half[:, None] * u
    b = c + offs[:, None] * v + half[:, None] * u
    lanes = np.stack([a, b], axis=1)
    lanes[1::2] = lanes[1::2, ::-1]
    return lanes


@dataclass(frozen=True)
class ExpertPath:
    """The reference path's waypoints ``(N, 3)`` (start, loiters, lane ends, goal), the clicked
    ones without the loiters (``base_m``: start, lane ends, goal) and the lanes."""

    waypoints_m: np.ndarray
    base_m: np.ndarray
    lanes_m: np.ndarray                 # (n, 2, 2)
    lane_spacing_m: float
    center_m: np.ndarray                # (2,) the predicted pollution peak


LOITER_POINTS_PER_TURN = 24
LOITER_SLOPE_USE = 0.9          # the share of the flight-path limit a loiter and a leg may use


def climb_loiters(wps: np.ndarray, radius_m: float, climb_max_rad: float,
                  descent_max_rad: float) -> np.ndarray:
    """``wps (N, 3)`` with a loiter (module doc) inserted at the start of every leg whose height
    change exceeds ``LOITER_SLOPE_USE`` x its limit over its horizontal length."""
    out = [wps[0]]
    for a, b in zip(wps[:-1], wps[1:]):
        d = b[:2] - a[:2]
        horiz = float(np.hypot(*d))
        dz = float(b[2] - a[2])
        slope = math.tan((climb_max_rad if dz > 0 else descent_max_rad)) * LOITER_SLOPE_USE
        excess = abs(dz) - slope * horiz
        if excess > 0.0 and horiz > 0.0:
            turns = int(math.ceil(excess / (slope * 2.0 * math.pi * radius_m)))
            u = d / horiz
            right = np.array([u[1], -u[0]])
            c = a[:2] + radius_m * right
            th = np.linspace(0.0, 2.0 * math.pi * turns, turns * LOITER_POINTS_PER_TURN + 1)[1:]
            xy = c[None] + radius_m * (-np.cos(th)[:, None] * right[None] + np.sin(th)[:, None] * u[None])
            z = a[2] + math.copysign(excess, dz) * th / th[-1]
            out.extend(np.column_stack([xy, z]))
        out.append(b)
    return np.asarray(out)


def expert_path(sc: Scenario, built: BuiltMap, loiters: bool = True) -> ExpertPath:
    """The expert's path for ``sc`` (module doc): the lawnmower entered at the lane end nearest
    the start (of the four orders of the same lanes, the one with the shortest start and goal
    legs), with climb loiters where a leg needs them (``loiters``)."""
    frame = built.bundle.frame
    start = pose_to_map(sc.start, frame)[:3]
    goal = pose_to_map(sc.goal, frame)[:3]
    centre = point_to_map(sc.pollution.center, frame)[:2]
    ms = sc.measurement
    lanes = lawnmower_lanes(centre, ms.radius_m, ms.lane_spacing_m, math.radians(ms.lane_heading_deg))
    best: tuple[float, np.ndarray] | None = None
    for rev in (False, True):
        for flip in (False, True):
            ln = lanes[::-1] if rev else lanes
            if flip:
                ln = ln[:, ::-1]
            pts = ln.reshape(-1, 2)
            d = float(np.linalg.norm(pts[0] - start[:2]) + np.linalg.norm(pts[-1] - goal[:2]))
            if best is None or d < best[0] - 1e-9:
                best = (d, ln)
    assert best is not None
    pts = best[1].reshape(-1, 2)
    mid = np.column_stack([pts, np.full(len(pts), ms.alt_amsl_m)])
    base = np.vstack([start[None], mid, goal[None]])
    wps = base
    if loiters:
        params = sc.kinematics.params()
        wps = climb_loiters(base, ms.lane_spacing_m / 2.0, params.climb_max_rad,
                            params.descent_max_rad)
    return ExpertPath(wps, base, best[1], float(ms.lane_spacing_m), centre)


@dataclass(frozen=True)
class ExpertFlight:
    """The expert's path and its MIL validation (`gcs.gpp.validation.MilReport`: FT, its
    bound, LEN, SMOO, EEE, NCOL, reached goal, passed)."""

    path: ExpertPath
    mil: MilReport

    @property
    def passed(self) -> bool:
        return self.mil.passed

    def to_dict(self) -> dict[str, Any]:
        return {**self.mil.to_dict(), "waypoints_m": self.path.waypoints_m.round(1).tolist(),
                "lanes": int(len(self.path.lanes_m)), "lane_spacing_m": self.path.lane_spacing_m}


def fly_expert(sc: Scenario, built: BuiltMap, path: ExpertPath | None = None) -> ExpertFlight:
    """Fly the expert's path as a plan is validated (`gcs.gpp.pipeline.mil_validate_path`: the
    scenario's profile, the map's wind from ``criteria.t0_s``); the FT bound is the scenario's
    ``success.ft_max_s`` or eq. (5.11) over the clicked waypoints (``base_m``: the loiters are
    how the climb of eq. (5.11) is flown, not more of it). Blocking."""
    from gcs.gpp.pipeline import mil_validate_path
    p = path or expert_path(sc, built)
    return ExpertFlight(p, mil_validate_path(sc, built.bundle, p.waypoints_m, p.base_m))


__all__ = ["ExpertFlight", "ExpertPath", "climb_loiters", "expert_path", "fly_expert", "lawnmower_lanes"]
