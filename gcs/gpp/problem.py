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

* c_o, eqs. (4.6)-(4.8): ``s_fo`` x number of sampled points below terrain + vertical margin or
  outside the map (or within ``edge_buffer_m`` of its edge: the follower must not be blown out
  of the map), plus the number inside an NFZ grown by the margins (not normalised, 4.4.2).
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
from shared.flight.model import ground_speed_array

TWO_PI = 2.0 * math.pi
_SIG = math.pi / 6.0                    # sigma of the wind Gaussians (4.4.2, "chosen empirically")
_NORM = 1.0 / (_SIG * math.sqrt(2.0 * math.pi))
VG_MIN_MPS = 1.0
WIND_SPACING_M = 500.0          # choice: wind lookups along the path every ~500 m


class WindSource(Protocol):
    def wind_enu_mps_at(self, points: np.ndarray, t_s: float) -> np.ndarray: ...


def _gauss(x: np.ndarray, mu: float) -> np.ndarray:
    return _NORM * np.exp(-0.5 * ((x - mu) / _SIG) ** 2)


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
        self.env = env
        self.va = float(airspeed_mps)
        self.start = np.asarray(start, dtype=float).reshape(4)
        self.goal = np.asarray(goal, dtype=float).reshape(4)
        self.weights, self.scaling = dict(weights), dict(scaling)
        self.measuring = polygon is not None and self.weights.get("pollution", 0.0) > 0.0
        self.polygon = polygon if self.measuring else None
        self.n_s_max, self.n_g_max = int(n_s_max), int(n_g_max)
        self.margin_h_m, self.margin_v_m = float(margin_h_m), float(margin_v_m)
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
                                                           self.step))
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

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self.evaluate(X).total

    def evaluate(self, X: np.ndarray) -> Criteria:
        """Criteria and weighted cost of every row of ``X (P, D)`` in one vectorised pass."""
        d = self.decode(X)
        P = d.ns.size
        cand, s, g, var, part, shift = self._structure(d)
        pts, off = dubins_airplane_sample(s, g, self.env, self.step)
        cnt = np.diff(off)
        pc = np.repeat(cand, cnt)
        xyz = pts[:, :3]
        # segments inside each leg (consecutive samples of one Dubins path)
        dxyz = np.diff(xyz, axis=0)
        inleg = np.ones(max(pts.shape[0] - 1, 0), dtype=bool)
        inleg[off[1:-1] - 1] = False
        si = np.flatnonzero(inleg)
        dx = dxyz[si]
        dh = np.hypot(dx[:, 0], dx[:, 1])
        ds = np.hypot(dh, dx[:, 2])
        sc = pc[si]
        leg_of = np.repeat(np.arange(cand.size), cnt)[si]
        leg_len = np.bincount(leg_of, weights=ds, minlength=cand.size)
        length_m = np.bincount(cand, weights=leg_len, minlength=P)
        # c_o (4.8) on every sampled point: terrain (outside the grid is not free) + airspace;
        # the first point of a later leg repeats the last of the previous one and is skipped
        uniq = np.ones(pts.shape[0], dtype=bool)
        rep = off[1:-1][cand[1:] == cand[:-1]]
        uniq[rep] = False
        bad = (~self.terrain.is_free(xyz, self.margin_v_m) | self._off_edge(xyz)).astype(float)
        if self.airspace is not None and len(self.airspace):
            bad += self.airspace.contains(xyz, self.margin_h_m, self.margin_v_m)
        ncol = np.bincount(pc, weights=bad * uniq, minlength=P)
        # time at the start of each leg (airspeed estimate): legs are candidate-major per part
        t_leg = np.zeros(cand.size)
        zig_t0 = np.zeros(P)
        need_wind = self.wind is not None and (self.weights.get("wind", 0) > 0 or
                                               (self.weights.get("energy", 0) > 0 and self.wind_aware))
        tz = None
        if self.polygon is not None:
            tz = [self._tmpl_seg[v] for v in range(4)]
        if need_wind:
            lt = leg_len / self.va
            a_tot = np.bincount(cand[part == 0], weights=lt[part == 0], minlength=P)
            zig_t0 = self.t0_s + a_tot
            z_tot = np.zeros(P) if tz is None else np.array([tz[v]["t_total"] for v in range(4)])[var]
            base = np.where(part == 0, self.t0_s, zig_t0[cand] + z_tot[cand])
            csum = np.cumsum(lt)
            key = cand * 3 + part
            first = np.r_[True, key[1:] != key[:-1]]
            grp_start = np.maximum.accumulate(np.where(first, np.arange(cand.size), 0))
            t_leg = base + (csum - lt) - (csum[grp_start] - lt[grp_start])
        # per-segment arrays of the Dubins legs
        chi = np.arctan2(dx[:, 0], dx[:, 1])
        gam = np.arctan2(dx[:, 2], dh)
        mid = xyz[si] + 0.5 * dx
        seg_parts = {"sc": [sc], "ds": [ds], "dh": [dh], "dz": [dx[:, 2]], "chi": [chi],
                     "gam": [gam], "mid": [mid], "p": [None]}
        t_seg = None
        if need_wind:
            cum_in_leg = np.cumsum(ds)
            leg_first = np.r_[0, np.flatnonzero(leg_of[1:] != leg_of[:-1]) + 1]
            starts_rep = np.repeat(leg_first, np.diff(np.r_[leg_first, leg_of.size]))
            t_seg = t_leg[leg_of] + (cum_in_leg - ds - (cum_in_leg[starts_rep] - ds[starts_rep])) / self.va
            seg_parts["t"] = [t_seg]
            seg_parts["first"] = [starts_rep]
        # the zigzag: a template per variant, shifted per candidate
        if tz is not None:
            for v in range(4):
                sel = np.flatnonzero(var == v)
                if not sel.size:
                    continue
                tv = tz[v]
                n = tv["ds"].size
                zp = (self._templates[v][None, :, :3] + shift[sel, None, :3]).reshape(-1, 3)
                zc = np.repeat(sel, self._templates[v].shape[0])
                zbad = (~self.terrain.is_free(zp, self.margin_v_m) | self._off_edge(zp)).astype(float)
                if self.airspace is not None and len(self.airspace):
                    zbad += self.airspace.contains(zp, self.margin_h_m, self.margin_v_m)
                m_ = self._templates[v].shape[0]
                zbad[::m_] = 0.0                   # entry and exit poses are counted by the legs
                zbad[m_ - 1::m_] = 0.0
                ncol += np.bincount(zc, weights=zbad, minlength=P)
                length_m[sel] += tv["len"]
                rep_c = np.repeat(sel, n)
                seg_parts["sc"].append(rep_c)
                for key_ in ("ds", "dh", "dz", "chi", "gam"):
                    seg_parts[key_].append(np.tile(tv[key_], sel.size))
                seg_parts["mid"].append((tv["mid"][None] + shift[sel, None, :3]).reshape(-1, 3))
                if need_wind:
                    seg_parts["t"].append((zig_t0[sel, None] + tv["t"][None]).reshape(-1))
                    fst = (np.arange(sel.size) * n)[:, None] + tv["anchor"][None]
                    seg_parts["first"].append(fst.reshape(-1))
        SC = np.concatenate(seg_parts["sc"])
        DS = np.concatenate(seg_parts["ds"])
        DH = np.concatenate(seg_parts["dh"])
        DZ = np.concatenate(seg_parts["dz"])
        CHI = np.concatenate(seg_parts["chi"])
        GAM = np.concatenate(seg_parts["gam"])
        MID = np.concatenate(seg_parts["mid"])
        if need_wind:
            assert self.wind is not None
            k = max(1, int(round(WIND_SPACING_M / self.step)))
            T = np.concatenate(seg_parts["t"])
            # anchors every k-th segment, never across a leg / template boundary
            offs = np.cumsum([0] + [a.size for a in seg_parts["sc"][:-1]])
            firsts = np.concatenate([f + o for f, o in zip(seg_parts["first"], offs)])
            j = np.arange(SC.size)
            anchor = j - (j - firsts) % k
            ua, inv = np.unique(anchor, return_inverse=True)
            wv = np.asarray(self.wind.wind_enu_mps_at(MID[ua], T[ua]), dtype=float)[inv]
        else:
            wv = np.zeros((SC.size, 3))
        # c_w (4.11)
        c_w = np.zeros(P)
        if self.weights.get("wind", 0) > 0:
            wsp = np.hypot(wv[:, 0], wv[:, 1])
            chi_from = np.arctan2(wv[:, 0], wv[:, 1]) + math.pi
            rel = np.mod(CHI - chi_from + math.pi, TWO_PI) - math.pi
            slope = np.arctan2(np.abs(DZ), DH)
            cross = _gauss(rel, math.pi / 2) + _gauss(rel, -math.pi / 2)
            head = _gauss(rel, 0.0) * (math.pi / 4 - slope)
            tail = (_gauss(rel, -math.pi) + _gauss(rel, math.pi)) * (slope - math.pi / 4)
            c_w = np.bincount(SC, weights=(cross + head + tail) * (wsp / self.va), minlength=P)
        # c_e (4.13), wind-aware variant of 5.7.1
        pw = power_required_w(self.va, MID[:, 2], GAM, self.params)
        if self.wind_aware and self.wind is not None:
            vg = ground_speed_array(np.full(SC.size, self.va), CHI, GAM, wv, VG_MIN_MPS)
        else:
            vg = np.full(SC.size, self.va)
        energy_wh = np.bincount(SC, weights=pw * DS / vg, minlength=P) / 3600.0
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
        return dubins_path_through(self.control_poses(x), self.env, step_m)
