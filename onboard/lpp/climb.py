"""Climbs for an aircraft that climbs at no more than 2 deg: ramps and loiter climbs.

A climb at the limit ``gamma_max`` (pi/90 for the Twin Stratos) gains 35 m per km, so a pose
``dz`` higher needs a horizontal path of at least ``l_req = dz / tan(gamma_max)`` (section 2.6:
the shortest Dubins airplane path of a steep climb has exactly this horizontal length, flown at
the limit angle). Two ways to fly it, both built here as poses; the planner smooths and verifies
every chain built from them like any other candidate (nothing here is trusted):

* **ramps** (`ramp_chains`): ``[start, V, goal]`` chains whose via pose V lies on the ellipse
  with foci start and goal and is placed (three secant steps per direction on the ellipse's
  size) so that the Dubins car length of the chain is ``l_req (1 + LENGTH_SLACK)``; its heading
  is the ellipse's tangent (the mean of the chord directions in and out, the reflection
  property) and its altitude splits the height change in proportion to the two legs' lengths,
  so both legs stay just inside the limit (the low-altitude case: no helices, no loops). Good
  for moderate climbs over open terrain; the chains clear on the conservative floor grid are
  returned, spread over the ellipse (different routes round the terrain). The same
  construction serves a descent steeper than the descent limit.
* **loiter climbs** (`loiter_exit`): from a pose P, the pose ``arc_rad`` further along P's
  turning circle on one side and ``dz`` higher. The shortest Dubins airplane path P -> exit is
  the high-altitude case of Owen et al. (eq. 2.7): k helix turns of radius R_h in [R, 2R) at the
  start of the leg, tangent to P, then the arc: a loiter to altitude next to P.
  `onboard.lpp.profile.fit_altitudes` puts one wherever a route needs to climb faster than the
  limit allows (near the start, before a ridge, near the goal), at a point whose whole helix is
  clear of terrain + margins.

Pure numpy. `ramp_chains` takes ~2-5 ms for 32 directions; stateless (the floor grid is shared
read-only).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from onboard.lpp.floor_grid import FloorGrid
from shared.flight import Envelope
from shared.flight.dubins import dubins_airplane_sample
from shared.flight.dubins2d import dubins_car_lengths

FloatArray = NDArray[np.float64]
#: ramp chains are sized to this fraction above l_req, so both legs stay in the low-altitude case
LENGTH_SLACK = 0.01
#: a goal counts as steep when l_req exceeds the direct Dubins car length by this factor
STEEP_FACTOR = 1.05
#: arc between a loiter's entry pose and its exit pose on the entry's turning circle (rad):
#: small, so the route after the loiter continues close to where it left off
LOITER_ARC_RAD = 0.2
#: the straight after the exit arc of the loiters planned in wind (m, `loiter_exit`): their
#: helices turn on the side their site was screened for (still air keeps 0, its old geometry)
LOITER_LEAD_M = 5.0


def required_length_m(start: FloatArray, goal: FloatArray, env: Envelope) -> float:
    """``l_req``: the shortest horizontal length that changes the altitude within the limits (m),
    ``|dz| / tan(gamma_max)`` for a climb, ``|dz| / tan|gamma_min|`` for a descent."""
    dz = float(goal[2] - start[2])
    tan_lim = env.tan_gamma_max if dz >= 0.0 else env.tan_gamma_min_abs
    return abs(dz) / tan_lim


def _chi(dx: FloatArray, dy: FloatArray) -> FloatArray:
    return np.mod(np.arctan2(dx, dy), 2.0 * math.pi)      # clockwise from north


def ramp_chains(start: FloatArray, goal: FloatArray, env: Envelope, grid: FloorGrid,
                n_dir: int = 32, max_chains: int = 4) -> list[FloatArray]:
    """Up to ``max_chains`` grid-clear ``[start, V, goal]`` ramp chains (each ``(3, 4)``) of
    horizontal length ~``l_req``, or ``[]`` when the goal is not steep (see the module doc)."""
    s = np.asarray(start, dtype=np.float64)
    g = np.asarray(goal, dtype=np.float64)
    r = env.r_min_m
    l_req = required_length_m(s, g, env)
    l_car = float(dubins_car_lengths(s[None, [0, 1, 3]], g[None, [0, 1, 3]], r)[0])
    chord = float(np.hypot(*(g[:2] - s[:2])))
    if n_dir < 1 or max_chains < 1 or l_req <= STEEP_FACTOR * l_car or chord < 1.0:
        return []
    target = l_req * (1.0 + LENGTH_SLACK)
    centre = 0.5 * (s[:2] + g[:2])
    u = (g[:2] - s[:2]) / chord
    nrm = np.array([-u[1], u[0]])
    f = 0.5 * chord
    phi = (np.arange(n_dir) + 0.5) * (2.0 * math.pi / n_dir)
    cphi, sphi = np.cos(phi), np.sin(phi)

    def chains(a: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        b = np.sqrt(np.maximum(a * a - f * f, 0.0))
        v = centre + (a * cphi)[:, None] * u + (b * sphi)[:, None] * nrm
        d_in = v - s[:2]
        d_out = g[:2] - v
        t = d_in / np.maximum(np.linalg.norm(d_in, axis=1), 1e-9)[:, None] \
            + d_out / np.maximum(np.linalg.norm(d_out, axis=1), 1e-9)[:, None]
        chi_v = _chi(t[:, 0], t[:, 1])
        vp = np.column_stack([v, chi_v])
        l1 = dubins_car_lengths(np.broadcast_to(s[[0, 1, 3]], (n_dir, 3)), vp, r)
        l2 = dubins_car_lengths(vp, np.broadcast_to(g[[0, 1, 3]], (n_dir, 3)), r)
        return vp, l1, l2

    # size each direction's ellipse so the chain's car length is the target (secant steps on
    # the semi-major axis a; the length grows monotonically with a away from the turns)
    a0 = np.full(n_dir, max(0.5 * target, f * 1.001))
    vp, l1, l2 = chains(a0)
    a1 = a0 * (target / np.maximum(l1 + l2, 1.0))
    a1 = np.maximum(a1, f * 1.001)
    for _ in range(3):
        vp, m1, m2 = chains(a1)
        den = (m1 + m2) - (l1 + l2)
        step = np.where(np.abs(den) > 1e-6, (target - (m1 + m2)) * (a1 - a0) / np.where(
            np.abs(den) > 1e-6, den, 1.0), 0.0)
        a0, l1, l2 = a1, m1, m2
        a1 = np.maximum(a1 + step, f * 1.001)
    vp, l1, l2 = chains(a1)
    total = l1 + l2
    ok = np.isfinite(total) & (np.abs(total - target) <= 0.02 * target)
    if not ok.any():
        return []
    z_v = s[2] + (g[2] - s[2]) * l1 / np.where(total > 0.0, total, 1.0)
    idx = np.flatnonzero(ok)
    vias = np.column_stack([vp[idx, :2], z_v[idx], vp[idx, 2]])
    k = idx.size
    # the two legs of every chain in one sampling call, checked on the conservative grid
    starts = np.concatenate([np.broadcast_to(s, (k, 4)), vias])
    goals = np.concatenate([vias, np.broadcast_to(g, (k, 4))])
    with np.errstate(invalid="ignore", divide="ignore"):
        pts, off = dubins_airplane_sample(starts, goals, env, 0.5 * grid.cell_m)
    good = grid.is_valid_many(pts[:, :3])
    bad_leg = np.add.reduceat(~good, off[:-1]) > 0 if pts.shape[0] else np.ones(2 * k, bool)
    clear = ~(bad_leg[:k] | bad_leg[k:])
    # spread over the ellipse (different routes round the terrain), not neighbours
    free = np.flatnonzero(clear)
    if free.size > max_chains:
        free = free[np.round(np.linspace(0, free.size - 1, max_chains)).astype(int)]
    return [np.vstack([s, vias[i], g]) for i in free]


def loiter_exit(pose: FloatArray, dz_m: float, side: int, r_min_m: float,
                arc_rad: float = LOITER_ARC_RAD, lead_m: float = 0.0) -> FloatArray:
    """The exit pose of a loiter climb (or, with ``dz_m < 0``, descent) entered at ``pose``:
    ``arc_rad`` along the turning circle of radius ``r_min_m`` on ``side`` (+1 right /
    clockwise, -1 left), then ``lead_m`` straight ahead, and ``dz_m`` higher. Headings clockwise
    from north (x east, y north).

    ``lead_m`` > 0 makes the car path between entry and exit the one word that turns on ``side``
    first (arc, straight): with no straight the single arc is also the other side's word with
    two empty parts (LSR = (0, 0, arc) ties RSR = (arc, 0, 0)), and the Dubins airplane solver,
    which puts a climb's helix on the first arc's circle, may take the other side's."""
    x, y, z, chi = (float(v) for v in pose)
    r = r_min_m
    # centre of the circle: right of the velocity (sin chi, cos chi) for side +1, left for -1
    cx, cy = x + side * r * math.cos(chi), y - side * r * math.sin(chi)
    chi1 = chi + side * arc_rad
    return np.array([cx - side * r * math.cos(chi1) + lead_m * math.sin(chi1),
                     cy + side * r * math.sin(chi1) + lead_m * math.cos(chi1), z + dz_m,
                     chi1 % (2.0 * math.pi)])


#: loiter circle radii the site map is built for, in R_min (a helix of exactly dz has a radius in
#: [R, 2R): Owen et al.'s high-altitude case, `shared.flight.dubins`)
SITE_RADII = (1.0, 1.25, 1.5, 1.75, 2.0)


def helix_radius_m(dz_m: float, tan_climb: float, r_min_m: float,
                   arc_rad: float = LOITER_ARC_RAD, lead_m: float = 0.0) -> float:
    """The helix radius of the loiter leg `loiter_exit` builds for ``dz_m`` (the high-altitude
    case: ``k = floor(extra / 2 pi R)`` turns of ``extra / (2 pi k)``, where ``extra`` is the
    horizontal length the climb needs beyond the arc and the lead); nan when the climb is under
    one turn (a medium-altitude leg, whose geometry is not a helix)."""
    extra = abs(dz_m) / tan_climb - arc_rad * r_min_m - lead_m
    k = math.floor(extra / (2.0 * math.pi * r_min_m))
    return extra / (2.0 * math.pi * k) if k >= 1 else math.nan


class LoiterSites:
    """Where a loiter fits: per floor-grid cell and circle radius r in ``SITE_RADII`` x R_min,
    the lowest altitude at which the circle of radius r around the cell centre is clear
    (``site_floor_m[k]``, (ny, nx), m AMSL; inf where the circle leaves the box; above a no-fly
    zone's top + margin where the circle crosses the zone).

    It is the maximum, over the grid cells the circle passes through (centre distance within
    r +- half a cell diagonal), of the conservative cell floor (terrain + margins, or the top of
    the cell's no-fly band when it has one): a ring maximum filter per radius, built once per map
    and floor grid (about 0.1-0.3 s for 400 km^2). A loiter entered at altitude z on such a
    circle climbs from z, so ``z > site_floor_m`` keeps its whole helix above the floor; it is a
    screen (the exact verification decides).
    """

    def __init__(self, grid: FloorGrid, r_min_m: float) -> None:
        floor = np.where(np.isfinite(grid.nfz_hi_m), np.maximum(grid.floor_m, grid.nfz_hi_m),
                         grid.floor_m)
        cx, cy = grid.centres_m()
        sx, sy = float(cx[1] - cx[0]), float(cy[1] - cy[0])
        half = 0.5 * math.hypot(sx, sy)
        r_max = SITE_RADII[-1] * r_min_m
        ky, kx = int(math.ceil((r_max + half) / sy)), int(math.ceil((r_max + half) / sx))
        ny, nx = floor.shape
        pad = np.pad(floor, ((ky, ky), (kx, kx)), constant_values=np.inf)
        di, dj = np.meshgrid(np.arange(-ky, ky + 1), np.arange(-kx, kx + 1), indexing="ij")
        dist = np.hypot(di * sy, dj * sx)
        x_lo, x_hi, y_lo, y_hi = grid.bounds_m
        layers = []
        for f in SITE_RADII:
            r = f * r_min_m
            out = np.full(floor.shape, -np.inf)
            for a, b in zip(*np.nonzero(np.abs(dist - r) <= half)):
                out = np.maximum(out, pad[a:a + ny, b:b + nx])
            inside = ((cx[None, :] - r >= x_lo) & (cx[None, :] + r <= x_hi)
                      & (cy[:, None] - r >= y_lo) & (cy[:, None] + r <= y_hi))
            layers.append(np.where(inside, out, np.inf))
        self.site_floor_m = np.stack(layers)
        self.x_m, self.y_m = cx, cy
        self.r_min_m = float(r_min_m)
        self._grid = grid
        self._ox, self._oy, self._sx, self._sy = float(cx[0]), float(cy[0]), sx, sy

    def floor_at_m(self, x_m: float, y_m: float, radius_m: float,
                   tol_m: float = 1e-6) -> float:
        """The site floor of the circle of (at least) ``radius_m`` (less ``tol_m``) around (x,
        y); inf outside."""
        k = int(np.searchsorted(np.asarray(SITE_RADII) * self.r_min_m, radius_m - tol_m))
        if k >= len(SITE_RADII):
            return math.inf
        j = int(round((x_m - self._ox) / self._sx))
        i = int(round((y_m - self._oy) / self._sy))
        ny, nx = self.site_floor_m.shape[1:]
        if not (0 <= i < ny and 0 <= j < nx):
            return math.inf
        return float(self.site_floor_m[k, i, j])

    def clear(self, entry: FloatArray, dz_m: float, side: int, tan_climb: float,
              lead_m: float = 0.0) -> bool:
        """The screen of one loiter (`loiter_exit` from ``entry`` climbing ``dz_m`` on ``side``
        at ``tan_climb``, with its ``lead_m``): its helix circle, tangent to the entry on that
        side, clear at the entry's altitude. True for a climb under one turn (not a helix: left
        to the exact check). With a lead (the loiters planned in wind) a helix of whole turns,
        whose radius is R to a part in 10^6, is looked up on the R ring (without, on the next)."""
        r = helix_radius_m(dz_m, tan_climb, self.r_min_m, lead_m=lead_m)
        if math.isnan(r):
            return True
        chi = float(entry[3])
        cx, cy = entry[0] + side * r * math.cos(chi), entry[1] - side * r * math.sin(chi)
        tol = 1e-3 * self.r_min_m if lead_m > 0.0 else 1e-6
        return self.floor_at_m(cx, cy, r, tol) < float(entry[2])

    def entries(self, start: FloatArray, goal: FloatArray, tan_climb: float, n: int,
                spacing_m: float = 1500.0, spare_m: float = 20.0,
                max_checked: int = 1024) -> list[FloatArray]:
        """Up to ``n`` loiter entry poses for a climb from ``start`` towards ``goal``: sites whose
        circle is clear at the altitude a ramp at ``tan_climb`` from the start reaches on arrival
        (``spare_m`` above the site floor) and whose straight ramp from the start is clear on the
        floor grid (the ``max_checked`` best ranked checked), ranked by the detour start -> site ->
        goal, at least ``spacing_m`` apart. Each
        entry is on its circle, heading along the bearing from the start to the centre, with the
        centre on its right (a right-hand loiter, side +1) or left (-1) as its 5th value:
        ``(x, y, z, heading, side)``."""
        gx, gy = np.meshgrid(self.x_m, self.y_m)
        d_in = np.hypot(gx - start[0], gy - start[1])
        arrive = start[2] + tan_climb * np.maximum(d_in - self.r_min_m, 0.0)
        ok = (self.site_floor_m[0] + spare_m < arrive) & (d_in > 2.0 * self.r_min_m)
        idx = np.flatnonzero(ok.ravel())
        score = (d_in + np.hypot(gx - goal[0], gy - goal[1])).ravel()
        idx = idx[np.argsort(score[idx])][:max_checked]
        # the straight ramp start -> centre of every candidate, 32 samples, on the conservative
        # grid (in chunks, best ranked first, until n sites are chosen)
        t = np.linspace(0.05, 1.0, 32)[None, :]
        chosen: list[tuple[float, float]] = []
        out: list[FloatArray] = []
        for c0 in range(0, idx.size, 256):
            part = idx[c0:c0 + 256]
            cx, cy = gx.ravel()[part][:, None], gy.ravel()[part][:, None]
            px, py = start[0] + t * (cx - start[0]), start[1] + t * (cy - start[1])
            pz = start[2] + tan_climb * t * d_in.ravel()[part][:, None] - spare_m
            clear = self._grid.is_valid_many(np.column_stack([px.ravel(), py.ravel(), pz.ravel()]))
            for k in part[clear.reshape(px.shape).all(axis=1)]:
                x, y = float(gx.ravel()[k]), float(gy.ravel()[k])
                if any(math.hypot(x - a, y - b) < spacing_m for a, b in chosen):
                    continue
                chosen.append((x, y))
                beta = math.atan2(x - start[0], y - start[1])        # bearing start -> centre
                z = float(arrive.ravel()[k])
                for side in (1, -1):
                    # the centre lies side * R right of the entry: entry = centre - side R n_right
                    ex = x - side * self.r_min_m * math.cos(beta)
                    ey = y + side * self.r_min_m * math.sin(beta)
                    out.append(np.array([ex, ey, z, beta % (2.0 * math.pi), float(side)]))
                if len(chosen) == n:
                    return out
        return out
