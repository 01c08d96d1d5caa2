"""Benchmark of shared.maps: collision / wind queries for 10^6 random points.

    .venv/bin/python bench/maps.py [--json] [--repeat N] [--n N]

* ``terrain_free_1e6_s``: `Terrain.is_free` (bilinear, eq. 3.8) on the synthetic Żywiec map at
  30 m spacing (630 x 359 nodes), margin 100 m. Target <= 0.06 s.
* ``airspace50_free_1e6_s``: `Airspace.contains` over 50 prisms (regular 6-12-gons, radius
  0.3-2 km, scattered over the map) with margins 200 m / 100 m. Target <= 0.25 s.
* ``wind4d_1e6_s``: `WindMap.wind_enu_mps_at` on a synthetic 9x9x9x13 forecast, each point with
  its own time (4D linear, eq. 3.9). Target <= 0.2 s.
* ``obstacle_free_1e6_s``: `ObstacleMap.is_free` = terrain + the 50 prisms with the margins.
* ``terrain_envelope_1000x1000_s`` (and ``..._10m_r500_s``): the horizontal terrain margin,
  `shared.maps.dilation.disc_max_filter` of a 1000 x 1000 float32 elevation grid over the
  margin disc, once per map: 30 m spacing and a 200 m margin (Żywiec's on a 30 m DEM), and the
  heaviest case we plan for, 10 m spacing and 500 m (Kongsvegen's margin on a 10 m DEM).
  Target <= 0.5 s each.

Points are seeded uniform over the map (x, y), 0-3000 m AMSL and 0-12 h. Times are wall-clock
best of ``--repeat`` runs (the machine is shared; the best run is the least disturbed one).

Measured 2026-12-13 on the idle 2-core machine: terrain 0.021-0.030 s, airspace 0.060-0.078 s,
obstacle 0.060-0.098 s. Wind: 0.056-0.064 s with the compiled kernel (shared.maps.wind_kernel);
the numpy formulation before it swung 0.175-0.239 s with the shared host (~30 array passes per
4096-point chunk; the 2.4 MB pair table itself was never the bound).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable

import numpy as np

from shared.geo import LocalFrame
from shared.maps import Airspace, Terrain, WindMap

TARGETS_S = {"terrain_free_1e6_s": 0.06, "airspace50_free_1e6_s": 0.25, "wind4d_1e6_s": 0.2,
             "terrain_envelope_1000x1000_s": 0.5, "terrain_envelope_1000x1000_10m_r500_s": 0.5}
ZYWIEC = LocalFrame(49.685, 19.19, 0.0)
ZYWIEC_BOX = (49.65, 19.13, 49.82, 19.28)


def _best_of(fn: Callable[[], object], repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _prisms(rng: np.random.Generator, bounds: tuple[float, float, float, float],
            n: int) -> Airspace:
    x0, x1, y0, y1 = bounds
    polys, floors, ceils = [], [], []
    for _ in range(n):
        k = int(rng.integers(6, 13))
        r = rng.uniform(300.0, 2000.0)
        c = np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])
        a = np.sort(rng.uniform(0.0, 2.0 * math.pi, k))
        rr = r * rng.uniform(0.7, 1.0, k)
        polys.append(c + np.stack([rr * np.cos(a), rr * np.sin(a)], axis=1))
        floor = rng.uniform(0.0, 1000.0)
        floors.append(floor)
        ceils.append(floor + rng.uniform(300.0, 2000.0))
    return Airspace.from_polygons(polys, floors, ceils)


def run(n: int, repeat: int) -> dict[str, float | None]:
    rng = np.random.default_rng(2022)
    terrain = Terrain.synthetic(ZYWIEC, ZYWIEC_BOX, 30.0, seed=1)
    x0, x1, y0, y1 = terrain.bounds_m
    pts = np.stack([rng.uniform(x0, x1, n), rng.uniform(y0, y1, n), rng.uniform(0.0, 3000.0, n)],
                   axis=1)
    t_s = rng.uniform(0.0, 43200.0, n)
    airspace = _prisms(rng, terrain.bounds_m, 50)
    wind = WindMap.synthetic((x0, x1), (y0, y1), (0.0, 8000.0), (0.0, 43200.0), seed=1,
                             ground_amsl_m=float(terrain.elev_m.min()))
    # Warm-ups build lazy caches (airspace cell grid, wind corner stack) outside the timing.
    airspace.contains(pts[:1000], 200.0, 100.0)
    wind.wind_enu_mps_at(pts[:1000], t_s[:1000])
    out: dict[str, float | None] = {
        "terrain_free_1e6_s": _best_of(lambda: terrain.is_free(pts, 100.0), repeat),
        "airspace50_free_1e6_s": _best_of(lambda: ~airspace.contains(pts, 200.0, 100.0), repeat),
        "wind4d_1e6_s": _best_of(lambda: wind.wind_enu_mps_at(pts, t_s), repeat),
        "obstacle_free_1e6_s": None,
    }
    try:
        from shared.maps.obstacle import ObstacleMap
    except ImportError:
        return out
    obstacle = ObstacleMap(terrain, airspace, margin_h_m=200.0, margin_v_m=100.0)
    obstacle.is_free(pts[:1000])
    out["obstacle_free_1e6_s"] = _best_of(lambda: obstacle.is_free(pts), repeat)
    if n != 1_000_000:
        out = {k: (None if v is None else v * 1e6 / n) for k, v in out.items()}
    from shared.maps.dilation import disc_max_filter
    elev = rng.normal(1000.0, 300.0, (1000, 1000)).astype(np.float32)
    out["terrain_envelope_1000x1000_s"] = _best_of(
        lambda: disc_max_filter(elev, 30.0, 30.0, 200.0), repeat)
    out["terrain_envelope_1000x1000_10m_r500_s"] = _best_of(
        lambda: disc_max_filter(elev, 10.0, 10.0, 500.0), repeat)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print a JSON object")
    ap.add_argument("--repeat", type=int, default=5, help="best of N runs (default 5)")
    ap.add_argument("--n", type=int, default=1_000_000, help="points (results scaled to 1e6)")
    args = ap.parse_args()
    res = run(args.n, args.repeat)
    if args.json:
        print(json.dumps(res, indent=1))
        return 0
    print(f"{'shared.maps query (10^6 points)':<40}{'seconds':>10}{'target':>10}  ok")
    for key, val in res.items():
        target = TARGETS_S.get(key)
        shown = "n/a" if val is None else f"{val:.4f}"
        tgt = "-" if target is None else f"{target:.2f}"
        ok = "" if val is None or target is None else ("yes" if val <= target else "NO")
        print(f"{key:<40}{shown:>10}{tgt:>10}  {ok}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
