"""Detours for steep goals: lose (or gain) the height along the way instead of in helices.

The problem it solves (AdaptiveLPP1 after the goal change, issue 8): a goal 425 m below the
start but only 4.5 km away. At the -2 deg descent limit (``gamma_min``) any path is at least
``l_req = |dz| / tan|gamma_min|`` = 12.2 km long; a path of exactly that length descends at the
limit all the way, and any route of that horizontal length is optimal. The trees and the lifted
goals (`onboard.lpp.goal_lift`) lose the height in helix turns of 2.95 km each near the goal, so
their lengths come in steps of a turn; within the 0.95 s budget they returned 15.6-18.1 km in 4
of 20 seeds (FT over the 1024 s bound of Tab. 5.18), 12.2-13.4 km otherwise.

The constructor: ``[start, V, goal]`` chains whose via pose ``V`` lies on the ellipse with foci
start and goal and is placed (three secant steps per direction on the ellipse's size) so that the
Dubins car length of the chain is ``l_req (1 + LENGTH_SLACK)``; its heading is the ellipse's
tangent (the mean of the chord directions in and out, the reflection property) and its altitude
splits the height change in proportion to the two legs' lengths, so both legs stay just inside
the climb / descent limit (the "low altitude" Dubins airplane case: no helices, no loops). The
chains whose sampled path is clear on the conservative floor grid are returned, spread over the
ellipse (different routes round the terrain); the planner smooths and verifies them exactly like any other
candidate (a chain is never trusted).

Pure numpy, ~2-5 ms for the 32 directions. Not thread safe (stateless functions, but the floor
grid is shared read-only).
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
#: chains are sized to this fraction above l_req, so both legs stay in the low-altitude case
LENGTH_SLACK = 0.01
#: a goal counts as steep when l_req exceeds the direct Dubins car length by this factor
STEEP_FACTOR = 1.05


def required_length_m(start: FloatArray, goal: FloatArray, env: Envelope) -> float:
    """The shortest horizontal length that changes the altitude within the limits (m)."""
    dz = float(goal[2] - start[2])
    tan_lim = env.tan_gamma_max if dz >= 0.0 else env.tan_gamma_min_abs
    return abs(dz) / tan_lim


def _chi(dx: FloatArray, dy: FloatArray) -> FloatArray:
    return np.mod(np.arctan2(dx, dy), 2.0 * math.pi)      # clockwise from north


def detour_chains(start: FloatArray, goal: FloatArray, env: Envelope, grid: FloorGrid,
                  n_dir: int = 32, max_chains: int = 4) -> list[FloatArray]:
    """Up to ``max_chains`` grid-clear ``[start, V, goal]`` vertex chains (each ``(3, 4)``) of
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
