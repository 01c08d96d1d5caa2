"""The measurement path: a regular polygon approximating a circle (eq. 4.14) covered by a zigzag.

The polygon of ``n_vertices`` vertices on a circle of ``radius_m`` about the centre ``w^M`` is
cut by parallel lanes ``lane_spacing_m`` apart, oriented along ``lane_heading_rad`` (clockwise
from north) and centred on the polygon. Each lane runs between its two intersections with the
polygon, alternating direction; consecutive lanes are joined by the shortest Dubins airplane
path, so with ``lane_spacing_m >= 2 R_min`` every turn is a plain half circle of radius
``lane_spacing_m / 2`` outside the polygon (the "turn radius" rule of Torres et al.'s coverage:
lanes inside, turns outside). `check_fits` enforces that and at least two lanes.

Four variants cover the same lanes: the lane order reversed and/or the first lane's direction
flipped. The GPP picks, per candidate, the variant whose entry and exit are nearest the adjacent
control waypoints (see `gcs.gpp.problem`). Shapes are translation invariant (all poses share the
measurement altitude), so the sampled template is computed once and shifted per candidate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gcs.gpp.errors import GppError


@dataclass(frozen=True)
class MeasurementPolygon:
    """Shape of the measurement area (not optimised by the GPP, 4.4.3)."""

    radius_m: float
    n_vertices: int
    alt_amsl_m: float
    lane_spacing_m: float
    lane_heading_rad: float = math.pi / 2.0     # east-west lanes

    @property
    def apothem_m(self) -> float:
        """Inscribed radius ``r cos(pi / n)``."""
        return self.radius_m * math.cos(math.pi / self.n_vertices)

    def vertices(self, center_xy: np.ndarray | None = None) -> np.ndarray:
        """``(n, 2)`` polygon vertices (map frame if a centre is given, else about the origin)."""
        a = np.arange(self.n_vertices) * (2.0 * math.pi / self.n_vertices)
        v = self.radius_m * np.stack([np.sin(a), np.cos(a)], axis=1)
        return v if center_xy is None else v + np.asarray(center_xy, dtype=float)[None, :2]

    def check_fits(self, r_min_m: float, where: str = "measurement") -> None:
        """Raise GppError unless the zigzag can be flown with turn radius ``r_min_m``."""
        if not (self.n_vertices >= 3):
            raise GppError(f"{where}.vertices: {self.n_vertices!r} must be >= 3")
        if not (self.radius_m > 0 and math.isfinite(self.radius_m)):
            raise GppError(f"{where}.radius_m: {self.radius_m!r} must be a positive number")
        if self.lane_spacing_m < 2.0 * r_min_m:
            raise GppError(f"{where}.lane_spacing_m: {self.lane_spacing_m!r} is below 2 x the "
                           f"minimum turn radius ({2.0 * r_min_m:.1f} m): the U-turns cannot be flown")
        if 2.0 * self.apothem_m < 2.0 * self.lane_spacing_m:
            raise GppError(f"{where}.radius_m: {self.radius_m!r} is too small for two lanes "
                           f"{self.lane_spacing_m} m apart with turn radius {r_min_m:.1f} m "
                           f"(needs an inscribed radius >= {self.lane_spacing_m:.1f} m)")

    def lanes(self) -> np.ndarray:
        """Lane end points about the origin, ``(L, 2, 2)``: lane j from [j,0] to [j,1] (xy),
        alternating direction, first lane on the left of the lane heading."""
        h = self.lane_heading_rad
        u = np.array([math.sin(h), math.cos(h)])          # along the lanes
        v = np.array([math.cos(h), -math.sin(h)])         # across (to the right)
        verts = self.vertices()
        pu, pv = verts @ u, verts @ v
        n_lanes = int(math.floor((pv.max() - pv.min()) / self.lane_spacing_m + 1e-9))
        n_lanes = max(n_lanes, 2)
        offs = (np.arange(n_lanes) - (n_lanes - 1) / 2.0) * self.lane_spacing_m
        out = np.empty((n_lanes, 2, 2))
        nv = len(verts)
        for j, c in enumerate(offs):
            hits = []
            for k in range(nv):
                a, b = pv[k] - c, pv[(k + 1) % nv] - c
                if a == b:
                    continue
                t = a / (a - b)
                if 0.0 <= t <= 1.0:
                    hits.append(pu[k] + t * (pu[(k + 1) % nv] - pu[k]))
            lo, hi = min(hits), max(hits)
            ends = (lo, hi) if j % 2 == 0 else (hi, lo)
            for e, s in enumerate(ends):
                out[j, e] = s * u + c * v
        return out

    def lane_poses(self, variant: int = 0) -> np.ndarray:
        """Poses ``(2L, 4)`` about the origin (z = measurement altitude) of one of 4 variants:
        bit 0 reverses the lane order, bit 1 flips the direction of every lane."""
        lanes = self.lanes()
        if variant & 1:
            lanes = lanes[::-1]
            if len(lanes) % 2 == 0:        # keep the alternation starting from the new first lane
                lanes = lanes[:, ::-1]
        if variant & 2:
            lanes = lanes[:, ::-1]
        pts = lanes.reshape(-1, 2)
        d = lanes[:, 1] - lanes[:, 0]
        chi = np.mod(np.arctan2(d[:, 0], d[:, 1]), 2.0 * math.pi)
        poses = np.empty((len(pts), 4))
        poses[:, :2] = pts
        poses[:, 2] = self.alt_amsl_m
        poses[:, 3] = np.repeat(chi, 2)
        return poses
