"""The GPP optimisation problem: decision vector (eq. 4.5), decoding, and the batch cost (4.4).

Decision vector ``p = [W^S, W^G, N_S, N_G, w^M]`` (eq. 4.5), flat and of constant length
``D = 4 (N_S,max + N_G,max) + 4``: control waypoints ``(x, y, z, chi)`` from the start to the
measurement path and from it to the goal, the active counts (continuous genes rounded to
``0..N_max``; only the first ``N`` waypoints of each group are used) and the centre ``w^M = (x,
y)`` of the measurement polygon (its altitude is the scenario's). Consecutive active control poses
are joined by the shortest Dubins airplane path. With a zero pollution weight the measurement path
is skipped (point-to-point planning, 4.4.3): start -> W^S -> W^G -> goal.

Bounds Omega: waypoint x/y inside the map box shrunk by ``box_margin_m``, z inside
``[alt_min_m, alt_max_m]``, headings in ``[0, 2 pi)``; w^M keeps the whole sampled zigzag (lanes
and turns, all four variants) inside the shrunk box.

Cost of a whole population in one vectorised pass (`evaluate`): all legs of all candidates go to
one `dubins_airplane_lengths` and one `dubins_airplane_sample` call; the zigzag is a precomputed
template shifted per candidate; terrain, airspace, wind, power and pollution are each queried once
for all sampled points. Criteria (Tab. 4.1):

* c_o, eqs. (4.6)-(4.8): ``s_fo`` x number of sampled points below the terrain envelope (the
  highest terrain within the horizontal margin, `shared.maps.dilation`, as in the obstacle map)
  + vertical margin, or outside the map (or within ``edge_buffer_m`` of its edge: the follower must not be blown out
  of the map), plus the number inside an NFZ grown by the margins (not normalised, 4.4.2).
  Each sample is tested over the altitudes of its half segments (`z_span`): on a descent along
  a ridge the chord between two clear samples is lower than both.
* c_m, eq. (4.10): ``s_fm`` x total 3D length of the Dubins paths, summed over the sampled
  segments (chords: on a 469 m turn sampled every 100 m the chord is 0.2 % short of the arc;
  measuring the samples spares a second Dubins solve per leg).
* c_w, eq. (4.11): the three Gaussian terms per sampled segment. Choices: the relative angle is
  measured from the direction the wind blows *from*, so 0 = headwind on the nose, +-pi = tailwind
  (the reading the text and Figs. 4.2-4.4 describe); the typo'd crosswind term uses +pi/2 and
  -pi/2; each term is weighted by the horizontal wind speed / airspeed (the thesis defines v_wn but
  never uses it; this makes calm air cost nothing).
* c_e, eq. (4.13) with 5.7.1: ``s_fe`` x energy in Wh, ``sum P(v_a, z, gamma) dt`` with
  `shared.flight.energy.power_required_w` (includes P_ctrl) and ``dt = ds / v_g``, ``v_g`` from
  the wind triangle (`shared.flight.model.ground_speed_array`, clamped to >= 1 m/s) when
  ``energy_wind_aware`` else ``ds / v_a``. The time of each segment for the 4D wind lookup is
  estimated at airspeed from ``t0_s``; the wind is looked up every ~500 m of path and held in
  between (choice: the forecast grids are km-scale and smooth; 5x fewer 4D interpolations).
* c_p, eq. (4.15): ``s_fp x pollution(w^M)`` at the polygon altitude; `shared.maps.measurement`
  returns a pollution-induced *cost* (0 at the highest concentration, growing 0.005 / m for the
  explicit linear model of eq. 3.14), so s_fp > 0 (footnote 3 of 4.4).

Total (4.4): ``sum_n omega_n c_n``. Threading: evaluation is pure (read-only maps) and re-entrant.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from gcs.gpp.coverage import MeasurementPolygon
from gcs.gpp.errors import GppError
from gcs.gpp.optim import Bounds
from shared.flight import TWIN_STRATOS, AircraftParams, Envelope, power_required_w
from shared.flight.dubins import dubins_airplane_sample, dubins_path_through
from shared.flight.energy import isa_density_kg_m3
from shared.flight.params import G_MPS2
from shared.flight.model import ground_speed_array
from shared.maps.dilation import dilated_terrain

TWO_PI = 2.0 * math.pi
_SIG = math.pi / 6.0                    # sigma of the wind Gaussians (4.4.2, "chosen empirically")
_NORM = 1.0 / (_SIG * math.sqrt(2.0 * math.pi))
VG_MIN_MPS = 1.0
WIND_SPACING_M = 500.0          # choice: wind lookups along the path every ~500 m
_BLOCK = 8                      # terrain cells per block of the fast free-point test


class WindSource(Protocol):
    def wind_enu_mps_at(self, points: np.ndarray, t_s: float) -> np.ndarray: ...


_A = 0.5 / _SIG ** 2
_C1 = math.exp(-_A * (math.pi / 2) ** 2)    # exp(-A mu^2) of the crosswind Gaussians
_C2 = math.exp(-_A * math.pi ** 2)          # ... of the tailwind ones


def gauss(x: np.ndarray, mu: float) -> np.ndarray:
    """The Gaussian of eq. (4.11), sigma pi/6 (the direct form, for tests and reference)."""
    return _NORM * np.exp(-0.5 * ((x - mu) / _SIG) ** 2)


def _power_w(va: float, alt_amsl_m: np.ndarray, cos_gamma: np.ndarray, sin_gamma: np.ndarray,
             params: AircraftParams) -> np.ndarray:
    """`shared.flight.energy.power_required_w` at zero bank for a scalar airspeed, given the cosine
    and sine of gamma (from the segment's dh / ds and dz / ds: no trigonometry), eqs. (4.12),
    (4.13); the same formula without the input checks of the public function."""
    qs = (0.5 * va * va * params.wing_area_m2) * isa_density_kg_m3(alt_amsl_m)
    weight = params.mass_kg * G_MPS2
    cl = (weight * cos_gamma) / qs
    cd = params.cd0 + cl * cl / (math.pi * params.oswald_e * params.aspect_ratio)
    p_shaft = qs * cd * va + (weight * va) * sin_gamma
    p_elec = np.where(p_shaft >= 0.0, p_shaft / params.eta_prop,
                      params.regen_fraction * params.eta_prop * p_shaft)
    return p_elec + params.p_ctrl_w


@dataclass(frozen=True)
class Criteria:
    """Per-candidate criteria (already scaled by s_f), the weighted total and diagnostics."""

    obstacle: np.ndarray
    length: np.ndarray
    wind: np.ndarray
    energy: np.ndarray
    pollution: np.ndarray
    total: np.ndarray
    n_collisions: np.ndarray     # colliding sampled points (terrain + NFZ), unscaled
    length_m: np.ndarray
    energy_wh: np.ndarray

    def row(self, i: int = 0) -> dict[str, float]:
        return {"c_o": float(self.obstacle[i]), "c_m": float(self.length[i]),
                "c_w": float(self.wind[i]), "c_e": float(self.energy[i]),
                "c_p": float(self.pollution[i]), "cost": float(self.total[i]),
                "planned_ncol": int(self.n_collisions[i]), "planned_len_m": float(self.length_m[i]),
                "planned_eee_wh": float(self.energy_wh[i])}


@dataclass(frozen=True)
class Decoded:
    ws: np.ndarray        # (P, ns_max, 4)
    wg: np.ndarray        # (P, ng_max, 4)
    ns: np.ndarray        # (P,) int
    ng: np.ndarray        # (P,) int
    wm: np.ndarray        # (P, 2)


def z_span(z: np.ndarray, off: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per sampled point of legs ``off`` (point ``i`` of leg ``l`` is ``off[l] + i``) the lowest
    and highest altitude of the path within half a segment either side of it, in its own leg:
    ``min / max(z_i, (z_i + z_(i-1)) / 2, (z_i + z_(i+1)) / 2)``. The follower flies the chords
    between the samples, so a climb or descent passes between them lower (or higher) than either
    sample; testing each sample over this span makes the sampled test cover the chords
    vertically, as the horizontal planning buffer (>= half the sample step) covers them
    horizontally."""
    z = np.asarray(z, dtype=float)
    lo, hi = z.copy(), z.copy()
    if z.size < 2:
        return lo, hi
    mid = 0.5 * (z[:-1] + z[1:])
    same = np.ones(z.size - 1, dtype=bool)
    inner = np.asarray(off, dtype=np.int64)[1:-1]
    same[inner[(inner > 0) & (inner < z.size)] - 1] = False    # the pair across a leg boundary
    m_lo = np.where(same, mid, np.inf)
    m_hi = np.where(same, mid, -np.inf)
    np.minimum(lo[1:], m_lo, out=lo[1:])
    np.minimum(lo[:-1], m_lo, out=lo[:-1])
    np.maximum(hi[1:], m_hi, out=hi[1:])
    np.maximum(hi[:-1], m_hi, out=hi[:-1])
    return lo, hi


def _legs(nodes: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Legs between consecutive active nodes: (cand (L,), starts (L, 4), goals (L, 4)),
    candidate-major and in path order."""
    P, K = active.shape
    idx = np.where(active, np.arange(K)[None, :], K)
    nxt = np.minimum.accumulate(idx[:, ::-1], axis=1)[:, ::-1]
    after = np.concatenate([nxt[:, 1:], np.full((P, 1), K)], axis=1)
    mask = active & (after < K)
    p, j = np.nonzero(mask)
    starts = nodes[p, j]
    goals = nodes[p, after[p, j]].copy()
    same = np.all(np.abs(goals[:, :3] - starts[:, :3]) < 1e-3, axis=1)
    if np.any(same):                      # clipped waypoints can coincide: 1 cm apart is a leg
        goals[same, 0] += 0.01
    return p, starts, goals


class GppProblem:
    """A built GPP problem: maps, poses, shape of the mission, criteria. See the module doc."""

    def __init__(self, *, scenario_id: str, terrain: Any, airspace: Any, wind: WindSource | None,
                 pollution: Callable[[np.ndarray], np.ndarray], env: Envelope, airspeed_mps: float,
                 start: np.ndarray, goal: np.ndarray, polygon: MeasurementPolygon | None,
                 n_s_max: int, n_g_max: int,
                 alt_range_m: tuple[float, float], box_margin_m: float,
                 weights: dict[str, float], scaling: dict[str, float],
                 margin_h_m: float, margin_v_m: float, sample_step_m: float = 100.0,
                 energy_wind_aware: bool = True, t0_s: float = 0.0,
                 params: AircraftParams = TWIN_STRATOS,
                 template_center_xy: np.ndarray | None = None,
                 edge_buffer_m: float = 0.0) -> None:
        self.scenario_id = scenario_id
        self.terrain, self.airspace, self.wind = terrain, airspace, wind
        self.pollution = pollution
        self._centre_cache: dict[tuple[int, float], np.ndarray] = {}
        self.env = env
        self.va = float(airspeed_mps)
        self.start = np.asarray(start, dtype=float).reshape(4)
        self.goal = np.asarray(goal, dtype=float).reshape(4)
        self.weights, self.scaling = dict(weights), dict(scaling)
        self.measuring = polygon is not None and self.weights.get("pollution", 0.0) > 0.0
        self.polygon = polygon if self.measuring else None
        self.n_s_max, self.n_g_max = int(n_s_max), int(n_g_max)
        self.margin_h_m, self.margin_v_m = float(margin_h_m), float(margin_v_m)
        # the terrain as the obstacle map sees it: the highest ground within the horizontal margin
        self.terrain_envelope = dilated_terrain(terrain, self.margin_h_m)
        self.step = float(sample_step_m)
        self.wind_aware = bool(energy_wind_aware)
        self.t0_s = float(t0_s)
        self.params = params
        xmin, xmax, ymin, ymax = terrain.bounds_m
        self.box_m = (xmin, xmax, ymin, ymax)
        eb = float(edge_buffer_m)           # sampled points this close to the box edge collide
        self._edge = (xmin + eb, xmax - eb, ymin + eb, ymax - eb)
        bm = float(box_margin_m)
        zlo, zhi = alt_range_m
        lo: list[float] = []
        hi: list[float] = []
        for _ in range(self.n_s_max + self.n_g_max):
            lo += [xmin + bm, ymin + bm, zlo, 0.0]
            hi += [xmax - bm, ymax - bm, zhi, TWO_PI]
        lo += [-0.5, -0.5]
        hi += [self.n_s_max + 0.499, self.n_g_max + 0.499]
        self._templates: list[np.ndarray] = []
        if self.polygon is not None:
            for v in range(4):
                self._templates.append(dubins_path_through(self.polygon.lane_poses(v), env,
                                                           self.step, compiled=True))
            allt = np.concatenate(self._templates)
            tx0, ty0 = allt[:, 0].min(), allt[:, 1].min()
            tx1, ty1 = allt[:, 0].max(), allt[:, 1].max()
        else:
            tx0 = ty0 = tx1 = ty1 = 0.0
        cx0, cx1 = xmin + bm - tx0, xmax - bm - tx1
        cy0, cy1 = ymin + bm - ty0, ymax - bm - ty1
        if cx1 <= cx0 or cy1 <= cy0:
            raise GppError(f"measurement.radius_m: {self.polygon.radius_m if self.polygon else 0!r}"
                           f" (+ the turns and the box margin {bm} m) does not fit the map box")
        lo += [cx0, cy0]
        hi += [cx1, cy1]
        self.bounds = Bounds(np.array(lo), np.array(hi))
        self.i_ns = 4 * (self.n_s_max + self.n_g_max)
        c = (0.5 * (self.bounds.lo + self.bounds.hi))[-2:] if template_center_xy is None \
            else np.asarray(template_center_xy, dtype=float)[:2]
        self._template_center = np.clip(c, self.bounds.lo[-2:], self.bounds.hi[-2:])
        self._tmpl_seg: list[dict[str, Any]] = []
        k = max(1, int(round(WIND_SPACING_M / self.step)))
        for t in self._templates:
            dx = np.diff(t[:, :3], axis=0)
            dh = np.hypot(dx[:, 0], dx[:, 1])
            ds = np.hypot(dh, dx[:, 2])
            cum = np.cumsum(ds) - ds
            n = ds.size
            self._tmpl_seg.append({
                "ds": ds, "dh": dh, "dz": dx[:, 2], "chi": np.arctan2(dx[:, 0], dx[:, 1]),
                "gam": np.arctan2(dx[:, 2], dh), "mid": t[:-1, :3] + 0.5 * dx,
                "t": cum / self.va, "t_total": float(ds.sum()) / self.va, "len": float(ds.sum()),
                "anchor": np.zeros(n, dtype=int)})
        if self.polygon is not None:
            self._entry = np.stack([self.polygon.lane_poses(v)[0] for v in range(4)])
            self._exit = np.stack([self.polygon.lane_poses(v)[-1] for v in range(4)])
        self._init_fast_tables()

    @property
    def dim(self) -> int:
        return self.bounds.dim

    # ------------------------------------------------------------------ decision vector
    def decode(self, X: np.ndarray) -> Decoded:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.shape[1] != self.dim:
            raise GppError(f"decision vector: length {X.shape[1]} != {self.dim}")
        P = X.shape[0]
        w = X[:, :self.i_ns].reshape(P, self.n_s_max + self.n_g_max, 4).copy()
        w[:, :, 3] = np.mod(w[:, :, 3], TWO_PI)
        ns = np.clip(np.rint(X[:, self.i_ns]), 0, self.n_s_max).astype(int)
        ng = np.clip(np.rint(X[:, self.i_ns + 1]), 0, self.n_g_max).astype(int)
        return Decoded(w[:, :self.n_s_max], w[:, self.n_s_max:], ns, ng, X[:, self.i_ns + 2:].copy())

    def encode(self, ws: np.ndarray, wg: np.ndarray, wm_xy: np.ndarray) -> np.ndarray:
        """The vector with the given active waypoints (``(n_s, 4)``, ``(n_g, 4)``) and centre."""
        ws = np.asarray(ws, dtype=float).reshape(-1, 4)
        wg = np.asarray(wg, dtype=float).reshape(-1, 4)
        if len(ws) > self.n_s_max or len(wg) > self.n_g_max:
            raise GppError(f"encode: {len(ws)}/{len(wg)} waypoints exceed the maxima "
                           f"{self.n_s_max}/{self.n_g_max}")
        x = 0.5 * (self.bounds.lo + self.bounds.hi)
        W = x[:self.i_ns].reshape(-1, 4)
        W[:len(ws)] = ws
        W[self.n_s_max:self.n_s_max + len(wg)] = wg
        x[:self.i_ns] = W.reshape(-1)
        x[self.i_ns], x[self.i_ns + 1] = len(ws), len(wg)
        x[self.i_ns + 2:] = np.asarray(wm_xy, dtype=float)[:2]
        return x

    def template(self) -> np.ndarray:
        """The human-expert template of 4.4.1 as a decision vector: no intermediate waypoints and
        the polygon centred on the pollution peak (clipped to Omega). Optimizers seed their first
        population with it, so a run never returns worse than the template."""
        return self.encode(np.zeros((0, 4)), np.zeros((0, 4)), self._template_center)

    def starting_points(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``(n, D)`` starting points: the template (row 0) and candidates with uniformly random
        waypoints and counts whose polygon centre lies near the template's (normal, sigma 3 %
        and 15 % of its range, alternating, clipped to Omega): the cost is dominated by c_p, so
        an optimizer seeded there searches the routings around the pollution peak first."""
        X = self.bounds.uniform(rng, max(1, n))
        span = self.bounds.span[-2:]
        sig = np.where(np.arange(len(X)) % 2 == 0, 0.03, 0.15)[:, None]
        X[:, -2:] = self._template_center + rng.normal(0.0, 1.0, (len(X), 2)) * sig * span
        X = self.bounds.clip(X)
        X[0] = self.template()
        return X

    def routing_blocks(self) -> list[np.ndarray]:
        """Indices of the decision vector's routing blocks for `gcs.gpp.optim.pso_pockets`:
        the outbound ``W^G, N_G`` first, then the inbound ``W^S, N_S`` (eq. 4.5). With the
        centre and the variant fixed the cost is a sum over legs, so a block searched alone
        with the rest held changes only its own side's legs (the variant can still switch)."""
        ns, ng = self.n_s_max, self.n_g_max
        return [np.r_[np.arange(4 * ns, 4 * (ns + ng)), self.i_ns + 1],
                np.r_[np.arange(4 * ns), self.i_ns]]

    def collision_cost(self, X: np.ndarray) -> np.ndarray:
        """``(P,)`` the obstacle term of each candidate's cost, ``w_o c_o`` (0: no collision)."""
        return self.weights["obstacle"] * self.evaluate(X).obstacle

    def polygon_centres(self, k: int, grid_m: float = 200.0) -> np.ndarray:
        """``(<= k, 2)`` distinct measurement-polygon centres ("pockets"), best first, by the
        part of the cost that depends on the centre alone: ``w_p c_p`` plus ``w_o c_o`` of the
        zigzag's own sampled points (its best variant), on a ``grid_m`` grid over the centre's
        bounds; a centre closer than a lane spacing to a better one is skipped. Each is then
        moved to the best of a ``grid_m / 8`` grid within ``+- grid_m`` around it: the best
        centre often sits against a terrain wall, where the zigzag just clears it and c_p is
        lowest. ``(0, 2)`` without a measurement polygon. In the AlgorithmsComparison cases the
        2400 m polygon clears the Tatras near the pollution peak only in narrow pockets, better
        in COST than the basins PSO finds from random starts (`gcs.gpp.optim.pso_pockets`;
        figures: docs/gpp-design.md).

        Cached per ``(k, grid_m)``; about 0.2 s for a 12 km box at 200 m."""
        key = (k, float(grid_m))
        cached = self._centre_cache.get(key)
        if cached is not None:
            return cached
        if self.polygon is None:
            return np.zeros((0, 2))
        lo, hi = self.bounds.lo[-2:], self.bounds.hi[-2:]
        gx = np.arange(lo[0], hi[0] + 1e-9, grid_m)
        gy = np.arange(lo[1], hi[1] + 1e-9, grid_m)
        centres = np.column_stack([v.ravel() for v in np.meshgrid(gx, gy, indexing="ij")])
        score = self._centre_score(centres)
        keep: list[int] = []
        sep = self.polygon.lane_spacing_m
        for i in np.argsort(score, kind="stable"):
            if len(keep) == k:
                break
            if all(math.hypot(*(centres[i] - centres[j])) >= sep for j in keep):
                keep.append(int(i))
        d = np.arange(-grid_m, grid_m + 1e-9, grid_m / 8.0)
        off = np.column_stack([v.ravel() for v in np.meshgrid(d, d, indexing="ij")])
        off = off[np.argsort(np.hypot(off[:, 0], off[:, 1]), kind="stable")]  # ties: the nearest
        fine = np.clip(centres[keep][:, None, :] + off[None], lo, hi)           # (k, m, 2)
        best = np.argmin(self._centre_score(fine.reshape(-1, 2)).reshape(len(keep), -1), axis=1)
        out = fine[np.arange(len(keep)), best]
        self._centre_cache[key] = out
        return out

    def _centre_score(self, centres: np.ndarray) -> np.ndarray:
        """``w_p c_p + w_o c_o`` of the zigzag's own sampled points (its best variant) for
        polygon centres ``(n, 2)``."""
        n = len(centres)
        coll = np.full(n, np.inf)
        for v in range(len(self._zig)):   # entry and exit are counted by the legs
            coll = np.minimum(coll, self._zigzag_bad(v, centres)[:, 1:-1].sum(axis=1))
        q = np.column_stack([centres, np.full(n, self.polygon.alt_amsl_m)])
        c_p = np.asarray(self.pollution(q), dtype=float).reshape(n)
        sf, w = self.scaling, self.weights
        return w["pollution"] * sf["pollution"] * c_p + w["obstacle"] * sf["obstacle"] * coll

    def _structure(self, d: Decoded) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                              np.ndarray, np.ndarray]:
        """Legs and zigzag choice of decoded candidates:
        (cand (L,), starts, goals, variant (P,), leg part (L,) 0 before / 2 after the zigzag)."""
        P = d.ns.size
        st = np.broadcast_to(self.start, (P, 1, 4))
        gl = np.broadcast_to(self.goal, (P, 1, 4))
        if self.polygon is None:
            nodes = np.concatenate([st, d.ws, d.wg, gl], axis=1)
            act = np.concatenate([np.ones((P, 1), bool),
                                  np.arange(self.n_s_max)[None, :] < d.ns[:, None],
                                  np.arange(self.n_g_max)[None, :] < d.ng[:, None],
                                  np.ones((P, 1), bool)], axis=1)
            c, s, g = _legs(nodes, act)
            return c, s, g, np.zeros(P, int), np.zeros(c.size, int), np.zeros((P, 4))
        # the waypoint before / after the measurement path
        prev = np.where((d.ns > 0)[:, None], d.ws[np.arange(P), np.maximum(d.ns - 1, 0)], self.start)
        nxt = np.where((d.ng > 0)[:, None], d.wg[:, 0], self.goal)
        shift = np.zeros((P, 4))
        shift[:, :2] = d.wm
        ent = self._entry[None, :, :2] + d.wm[:, None, :]          # (P, 4, 2)
        ext = self._exit[None, :, :2] + d.wm[:, None, :]
        dist = (np.linalg.norm(ent - prev[:, None, :2], axis=2)
                + np.linalg.norm(ext - nxt[:, None, :2], axis=2))
        var = np.argmin(dist, axis=1)
        entry = self._entry[var] + shift
        exit_ = self._exit[var] + shift
        ka = np.concatenate([st, d.ws, entry[:, None]], axis=1)
        aa = np.concatenate([np.ones((P, 1), bool), np.arange(self.n_s_max)[None, :] < d.ns[:, None],
                             np.ones((P, 1), bool)], axis=1)
        kb = np.concatenate([exit_[:, None], d.wg, gl], axis=1)
        ab = np.concatenate([np.ones((P, 1), bool), np.arange(self.n_g_max)[None, :] < d.ng[:, None],
                             np.ones((P, 1), bool)], axis=1)
        ca, sa, ga = _legs(ka, aa)
        cb, sb, gb = _legs(kb, ab)
        return (np.concatenate([ca, cb]), np.concatenate([sa, sb]), np.concatenate([ga, gb]),
                var, np.concatenate([np.zeros(ca.size, int), np.full(cb.size, 2)]), shift)

    # ------------------------------------------------------------------ cost
    def _off_edge(self, xyz: np.ndarray) -> np.ndarray:
        x0, x1, y0, y1 = self._edge
        return (xyz[:, 0] < x0) | (xyz[:, 0] > x1) | (xyz[:, 1] < y0) | (xyz[:, 1] > y1)

    def _init_fast_tables(self) -> None:
        """Tables of the fast cost pass (`evaluate`): terrain block maxima and the zigzag's
        wind runs. Pure functions of the maps and the templates, built once."""
        # Terrain (its envelope): the highest node of each block of _BLOCK x _BLOCK cells (one
        # node wider on every side), + 1 m for the float32 rounding of the bilinear coefficients.
        # A point above it + the margin is free without the bilinear test (bilinear <= corner max).
        t = self.terrain_envelope
        e = np.asarray(t.elev_m, dtype=float)
        ny, nx = e.shape
        x0, _, y0, _ = t.bounds_m
        dx, dy = (float(v) for v in t.spacing_m)
        nbx, nby = max(1, -(-(nx - 1) // _BLOCK)), max(1, -(-(ny - 1) // _BLOCK))
        hmax = np.empty((nby, nbx))
        for j in range(nby):
            rows = e[max(0, j * _BLOCK - 1):min(ny, (j + 1) * _BLOCK + 2)]
            for i in range(nbx):
                hmax[j, i] = rows[:, max(0, i * _BLOCK - 1):min(nx, (i + 1) * _BLOCK + 2)].max()
        self._blk = (x0, y0, 1.0 / (_BLOCK * dx), 1.0 / (_BLOCK * dy), nbx, nby,
                     (hmax + 1.0 + self.margin_v_m).reshape(-1))
        # the shortcut needs "not off the edge" => "inside the grid"
        self._fast_terrain = bool(np.all(np.isfinite(e))) and self._edge[0] >= x0 - 1e-9
        # Zigzag: anchors of the wind lookups (every k-th segment) and runs of consecutive
        # segments of one anchor with the same course and flight-path angle (the lanes): their
        # c_w terms and ground speeds are equal, so each run is evaluated once.
        k = max(1, int(round(WIND_SPACING_M / self.step)))
        self._zig: list[dict[str, Any]] = []
        for tv, tmpl in zip(self._tmpl_seg, self._templates):
            n = tv["ds"].size
            j = np.arange(n)
            grp = j // k
            chi, gam = tv["chi"], tv["gam"]
            new = np.r_[True, (grp[1:] != grp[:-1]) | (np.abs(np.diff(chi)) > 1e-10)
                        | (np.abs(np.diff(gam)) > 1e-12)]
            rs = np.flatnonzero(new)
            run_of = np.cumsum(new) - 1
            pwds = _power_w(self.va, tv["mid"][:, 2], tv["dh"] / tv["ds"], tv["dz"] / tv["ds"],
                            self.params) * tv["ds"]
            a_idx = j[j % k == 0]
            self._zig.append({
                "a_mid": tv["mid"][a_idx], "a_t": tv["t"][a_idx], "n_anchor": a_idx.size,
                "r_anchor": grp[rs], "r_mult": np.bincount(run_of).astype(float),
                "r_chi": chi[rs], "r_gam": gam[rs], "r_slope": np.abs(gam[rs]),
                "r_pwds": np.bincount(run_of, weights=pwds), "e_calm": float(pwds.sum()) / self.va,
                "pts": tmpl[:, :3].copy()})

    def _bad_points(self, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        """float (N,): 1 where a point collides with the terrain (+ margin) or is off the edge."""
        x0e, x1e, y0e, y1e = self._edge
        bad = x < x0e
        bad |= x > x1e
        bad |= y < y0e
        bad |= y > y1e
        if self._fast_terrain:
            bx0, by0, ibx, iby, nbx, nby, hfree = self._blk
            bx = np.clip(((x - bx0) * ibx).astype(np.intp), 0, nbx - 1)
            by = np.clip(((y - by0) * iby).astype(np.intp), 0, nby - 1)
            by *= nbx
            by += bx
            need = z <= np.take(hfree, by)
            need &= ~bad
            idx = np.flatnonzero(need)
        else:
            idx = np.flatnonzero(~bad)
        if idx.size:
            q = np.empty((idx.size, 3))
            q[:, 0], q[:, 1], q[:, 2] = x[idx], y[idx], z[idx]
            bad[idx] = ~self.terrain_envelope.is_free(q, self.margin_v_m)
        return bad.astype(float)

    def _zigzag_bad(self, v: int, centres_xy: np.ndarray) -> np.ndarray:
        """float ``(n, m)``: 1 where sample j of zigzag variant ``v``, its template shifted to
        each of the ``n`` polygon centres, collides (terrain, map edge or an NFZ)."""
        tp = self._zig[v]["pts"]
        n = len(centres_xy)
        shift = np.zeros((n, 1, 3))
        shift[:, 0, :2] = centres_xy
        zp = (tp[None] + shift).reshape(-1, 3)
        bad = self._bad_points(np.ascontiguousarray(zp[:, 0]), np.ascontiguousarray(zp[:, 1]),
                               np.ascontiguousarray(zp[:, 2]))
        if self.airspace is not None and len(self.airspace):
            bad += self.airspace.contains(zp, self.margin_h_m, self.margin_v_m)
        return bad.reshape(n, tp.shape[0])

    def _c_w_terms(self, chi: np.ndarray, slope: np.ndarray, chi_from: np.ndarray) -> np.ndarray:
        """The three Gaussian terms of eq. (4.11) (before the wind-speed weighting):
        ``g(+-pi/2) + g(0) (pi/4 - slope) + g(+-pi) (slope - pi/4)`` of the relative angle.

        The terms are even in the relative angle, so with ``u = |rel|``, ``A = 1 / (2 sigma^2)``
        and ``E = exp(A pi u)`` the five Gaussians come from two exponentials:
        ``g(u, +-mu) = N exp(-A u^2) exp(+-2 A mu u) exp(-A mu^2)``, i.e. ``g(+-pi/2) =
        N e0 C1 (E + 1/E)`` and ``g(+-pi) = N e0 C2 (E^2 + 1/E^2)`` (``e0 = exp(-A u^2)``;
        u <= pi keeps E^2 <= e^36, and the result within 1e-14 absolute of the direct form,
        tested)."""
        u = np.mod(chi - chi_from + math.pi, TWO_PI)
        u -= math.pi
        np.abs(u, out=u)
        e0 = u * u
        e0 *= -_A
        np.exp(e0, out=e0)
        e = u * (_A * math.pi)
        np.exp(e, out=e)
        inv = 1.0 / e
        out = e + inv
        out *= _C1                      # the crosswind pair
        e *= e
        inv *= inv
        e += inv
        e *= _C2                        # the tailwind pair
        s = slope - math.pi / 4
        e *= s
        out -= s                        # + the headwind term g(0) (pi/4 - slope)
        out += e
        out *= e0
        out *= _NORM
        return out

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self.evaluate(X).total

    def evaluate(self, X: np.ndarray) -> Criteria:
        """Criteria and weighted cost of every row of ``X (P, D)`` in one vectorised pass.

        The Dubins legs are sampled per candidate; the zigzag is a template shifted per
        candidate, whose constant parts (length, calm-air energy, the runs of equal course) are
        precomputed (`_init_fast_tables`)."""
        from gcs.gpp.kernels import leg_segments   # here: importing gcs.gpp loads no numba

        d = self.decode(X)
        P = d.ns.size
        cand, s, g, var, part, shift = self._structure(d)
        L = cand.size
        pts, off = dubins_airplane_sample(s, g, self.env, self.step, compiled=True)
        x, y, z = (np.ascontiguousarray(pts[:, i]) for i in range(3))
        cnt = np.diff(off)
        pc = np.repeat(cand, cnt)
        # segments inside each leg (consecutive samples of one Dubins path), their geometry,
        # the leg lengths and the wind anchors (every k-th segment of a leg) in one pass
        k = max(1, int(round(WIND_SPACING_M / self.step)))
        nseg = cnt - 1                                  # segments per leg
        na_leg = (nseg + k - 1) // k
        a_off = np.zeros(L + 1, dtype=np.int64)
        np.cumsum(na_leg, out=a_off[1:])
        S, A = int(nseg.sum()), int(a_off[-1])
        dx, dy, dz, dh, ds, midz = (np.empty(S) for _ in range(6))
        inv = np.empty(S, dtype=np.int64)
        leg_len = np.empty(L)
        mid_a, dist_a = np.empty((A, 3)), np.empty(A)
        leg_segments(x, y, z, off, k, a_off, dx, dy, dz, dh, ds, midz, inv, leg_len, mid_a,
                     dist_a)
        leg_of = np.repeat(np.arange(L), nseg)
        sc = cand[leg_of]
        length_m = np.bincount(cand, weights=leg_len, minlength=P)
        # c_o (4.8) on every sampled point over the altitudes of its half segments (`z_span`):
        # terrain (outside the grid is not free) + airspace; the first point of a later leg
        # repeats the last of the previous one: its verdict joins that point's and is skipped
        z_lo, z_hi = z_span(z, off)
        bad = self._bad_points(x, y, z_lo)
        if self.airspace is not None and len(self.airspace):
            q = pts[:, :3].copy()
            q[:, 2] = z_lo
            inside = self.airspace.contains(q, self.margin_h_m, self.margin_v_m)
            moving = np.flatnonzero((z_hi > z_lo) & ~inside)    # level ones: one test
            q[moving, 2] = z_hi[moving]
            inside[moving] |= self.airspace.contains(q[moving], self.margin_h_m, self.margin_v_m)
            bad += inside
        rep = off[1:-1][cand[1:] == cand[:-1]]
        bad[rep - 1] = np.maximum(bad[rep - 1], bad[rep])
        bad[rep] = 0.0
        ncol = np.bincount(pc, weights=bad, minlength=P)
        need_wind = self.wind is not None and (self.weights.get("wind", 0) > 0 or
                                               (self.weights.get("energy", 0) > 0 and self.wind_aware))
        tz = self._zig if self.polygon is not None else None
        gam = np.arctan2(dz, dh)
        pw_ds = _power_w(self.va, midz, dh / np.where(ds > 0, ds, 1.0),
                         dz / np.where(ds > 0, ds, 1.0), self.params) * ds
        c_w = np.zeros(P)
        if need_wind:
            assert self.wind is not None
            # time at the start of each leg (airspeed estimate): legs are candidate-major per part
            lt = leg_len / self.va
            a_tot = np.bincount(cand[part == 0], weights=lt[part == 0], minlength=P)
            zig_t0 = self.t0_s + a_tot
            z_tot = np.zeros(P) if tz is None else np.array([tv["t_total"] for tv in self._tmpl_seg])[var]
            base = np.where(part == 0, self.t0_s, zig_t0[cand] + z_tot[cand])
            csum = np.cumsum(lt)
            key = cand * 3 + part
            first = np.r_[True, key[1:] != key[:-1]]
            grp_start = np.maximum.accumulate(np.where(first, np.arange(L), 0))
            t_leg = base + (csum - lt) - (csum[grp_start] - lt[grp_start])
            # wind looked up at every k-th segment of a leg and held until the next
            t_a = np.repeat(t_leg, na_leg) + dist_a / self.va
            # zigzag anchors of every candidate, looked up in the same call
            z_mid, z_t, z_sel = [], [], []
            if tz is not None:
                for v in range(4):
                    sel = np.flatnonzero(var == v)
                    if not sel.size:
                        continue
                    zv = tz[v]
                    z_mid.append((zv["a_mid"][None] + shift[sel, None, :3]).reshape(-1, 3))
                    z_t.append((zig_t0[sel, None] + zv["a_t"][None]).reshape(-1))
                    z_sel.append((v, sel))
            wv_all = np.asarray(self.wind.wind_enu_mps_at(
                np.concatenate([mid_a] + z_mid), np.concatenate([t_a] + z_t)), dtype=float)
            wa = wv_all[:A]
            wsp_a = np.hypot(wa[:, 0], wa[:, 1])
            from_a = np.arctan2(wa[:, 0], wa[:, 1]) + math.pi
            chi = np.arctan2(dx, dy)
            if self.weights.get("wind", 0) > 0:
                terms = self._c_w_terms(chi, np.abs(gam), from_a[inv])
                c_w = np.bincount(sc, weights=terms * (wsp_a / self.va)[inv], minlength=P)
            if self.wind_aware:
                vg = ground_speed_array(np.full(ds.size, self.va), chi, gam, wa[inv], VG_MIN_MPS)
                energy_wh = np.bincount(sc, weights=pw_ds / vg, minlength=P)
            else:
                energy_wh = np.bincount(sc, weights=pw_ds, minlength=P) / self.va
            pos = A
            for v, sel in z_sel:
                zv = tz[v]          # type: ignore[index]
                na = zv["n_anchor"]
                wz = wv_all[pos:pos + sel.size * na].reshape(sel.size, na, 3)
                pos += sel.size * na
                wr = wz[:, zv["r_anchor"]]                         # (n, runs, 3)
                if self.weights.get("wind", 0) > 0:
                    wsp = np.hypot(wr[..., 0], wr[..., 1])
                    frm = np.arctan2(wr[..., 0], wr[..., 1]) + math.pi
                    terms = self._c_w_terms(zv["r_chi"][None], zv["r_slope"][None], frm)
                    c_w[sel] += (terms * wsp * zv["r_mult"][None]).sum(axis=1) / self.va
                if self.wind_aware:
                    nr = zv["r_chi"].size
                    vg = ground_speed_array(np.full(sel.size * nr, self.va),
                                            np.tile(zv["r_chi"], sel.size),
                                            np.tile(zv["r_gam"], sel.size), wr.reshape(-1, 3),
                                            VG_MIN_MPS).reshape(sel.size, nr)
                    energy_wh[sel] += (zv["r_pwds"][None] / vg).sum(axis=1)
                else:
                    energy_wh[sel] += zv["e_calm"]
        else:
            energy_wh = np.bincount(sc, weights=pw_ds, minlength=P) / self.va
            if tz is not None:
                energy_wh += np.array([tv["e_calm"] for tv in tz])[var]
        energy_wh = energy_wh / 3600.0
        # the zigzag: a template per variant, shifted per candidate
        if tz is not None:
            for v in range(4):
                sel = np.flatnonzero(var == v)
                if not sel.size:
                    continue
                zb = self._zigzag_bad(v, shift[sel, :2])
                ncol[sel] += zb[:, 1:-1].sum(axis=1)   # entry and exit are counted by the legs
                length_m[sel] += self._tmpl_seg[v]["len"]
        # c_p (4.15)
        c_p = np.zeros(P)
        if self.polygon is not None:
            q = np.column_stack([d.wm, np.full(P, self.polygon.alt_amsl_m)])
            c_p = np.asarray(self.pollution(q), dtype=float).reshape(P)
        sf, w = self.scaling, self.weights
        c_o = sf["obstacle"] * ncol
        c_m = sf["length"] * length_m
        c_w = sf["wind"] * c_w
        c_e = sf["energy"] * energy_wh
        c_p = sf["pollution"] * c_p
        total = (w["obstacle"] * c_o + w["length"] * c_m + w["wind"] * c_w + w["energy"] * c_e
                 + w["pollution"] * c_p)
        return Criteria(c_o, c_m, c_w, c_e, c_p, total, ncol.astype(int), length_m, energy_wh)

    # ------------------------------------------------------------------ the plan
    def control_poses(self, x: np.ndarray) -> np.ndarray:
        """The active control poses of one candidate in path order, ``(K, 4)`` (the global
        waypoints: start, W^S, the lane ends of the zigzag, W^G, goal)."""
        d = self.decode(np.asarray(x, dtype=float)[None, :])
        ws, wg = d.ws[0, :d.ns[0]], d.wg[0, :d.ng[0]]
        mid: list[np.ndarray] = []
        if self.polygon is not None:
            cand, s, g, var, part, shift = self._structure(d)
            lanes = self.polygon.lane_poses(int(var[0])) + shift[0]
            mid = [lanes]
        poses = np.concatenate([self.start[None], ws] + mid + [wg, self.goal[None]])
        keep = np.r_[True, np.any(np.abs(np.diff(poses[:, :3], axis=0)) >= 1e-3, axis=1)]
        return poses[keep]

    def path(self, x: np.ndarray, step_m: float) -> np.ndarray:
        """The planned path of one candidate sampled every <= ``step_m`` metres, ``(M, 4)``."""
        return dubins_path_through(self.control_poses(x), self.env, step_m, compiled=True)
