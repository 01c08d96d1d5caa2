"""Wind bench of the Local Path Planner (issue 21 items 1-2): plans that hold in real wind.

    .venv/bin/python bench/wind.py [--quick] [--json] [--budget S] [--seed N] [--speeds 5,10,15]
        [--every K] [--scenario NAME] [--pairs I,J]

Per wind case (still air; uniform 5, 10, 15 m/s from 8 directions; the real GFS forecast
``wind/gfs.t12z.pgrbf120.2p5deg.grib2`` of the data folder, valid 2011-01-15T12:00Z, imported by
`gcs.importers.grib` onto each scenario's map): every Tatra pair (`shared/scenarios/tatra_pairs.yaml`)
and every AdaptiveLPP1 leg (`adaptive_lpp1_leg.yaml`) is planned by `LocalPathPlanner` (default
configuration, the scenario's budget) on a `PlanningWorld` carrying that wind, and every EXACT
path is flown by the SIL's plant (`shared.sil.vehicle.Vehicle`: `shared.flight.sim.FlightSim`,
eq. 5.9 with the wind of eq. 3.9 sampled every second, terrain contact) with the SIL
navigator's waypoint logic (an L1 line from the previous waypoint, direct to the waypoint when
far, the next leg within max(NAV_ACC_RAD, L1) = 100 m or past the waypoint's normal plane,
`shared.flight.guidance`), from the start pose at mission time 0, in-process (no MAVLink).

Figures per case: queries, EXACT, NCOL on the flown track (the obstacle map with its margins,
every 0.25 s of flight), the largest horizontal deviation of the flown track from the planned
ground track (the waypoint polyline), worst CT, the median of LEN / still-air LEN over the
queries EXACT in both, flight time. Targets (issue 21): NCOL flown 0 and max deviation below
half the horizontal margin for every flown path, worst CT <= the budget. ``--quick``: 10 and
15 m/s from 2 directions, every other pair, and the GFS case; ``--speeds`` (m/s, comma separated,
all 8 directions each), ``--every K`` (every K-th pair), ``--scenario`` (one of the two) and
``--pairs`` (pair indices) select a part of the full set. The load average is printed; CT is
wall time on a possibly shared machine. Needs the SRTM tiles and the GRIB file
(``STRATOS_DATA_DIR``); the GFS case is skipped (and said) without the GRIB file.
"""

from __future__ import annotations

import _no_shadow  # noqa: F401  (first: bench/onboard.py must not shadow the onboard package)

import argparse
import json
import math
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from onboard.lpp.config import PlannerConfig
from onboard.lpp.planner import LocalPathPlanner
from onboard.lpp.problem import LocalProblem
from onboard.lpp.world import PlanningWorld
from shared import scenarios
from shared.flight.guidance import leg_passed
from shared.maps import WindMap, wind_enu_from_meteorological
from shared.planning import PlannerStatus
from shared.sil.mission import LineGuidance
from shared.sil.vehicle import Vehicle

SCENARIOS = ("tatra_pairs", "adaptive_lpp1_leg")
SPEEDS_MPS = (5.0, 10.0, 15.0)
FROM_DEG = (0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)
NAV_ACC_RAD_M = 10.0          # shared.sil.params default; the L1 distance (100 m) is larger
CHUNK_S = 0.25                # the SIL vehicle's guidance chunk


@dataclass(frozen=True)
class Flown:
    """One flown path: its track (every chunk), NCOL on it, the largest horizontal deviation from
    the planned polyline, the flight time, and whether the last waypoint was reached."""

    track_m: np.ndarray
    ncol: int
    max_dev_m: float
    ft_s: float
    reached: bool
    crashed: bool


def _load_average() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split(" ")[:3])
    except OSError:
        return "unknown"


def polyline_distance_m(points_xy: np.ndarray, poly_xy: np.ndarray) -> np.ndarray:
    """Horizontal distance of every point (N, 2) to the polyline (M >= 2, 2), vectorised."""
    a, b = poly_xy[:-1], poly_xy[1:]
    ab = b - a
    L2 = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
    out = np.empty(len(points_xy))
    for s in range(0, len(points_xy), 512):
        p = points_xy[s:s + 512, None, :]
        t = np.clip(np.sum((p - a) * ab, axis=2) / L2, 0.0, 1.0)
        d = p - (a + t[..., None] * ab)
        out[s:s + 512] = np.sqrt(np.min(np.sum(d * d, axis=2), axis=1))
    return out


def fly(waypoints: np.ndarray, start: np.ndarray, wind: WindMap | None,
        world: PlanningWorld) -> Flown:
    """Fly ``waypoints`` (N, >= 3) from the pose ``start`` in ``wind`` as the SIL autopilot flies
    an uploaded mission (module docstring); stops at the last waypoint or after 3 x the planned
    flight time + 600 s."""
    v = Vehicle(start[:3], float(start[3]), wind=wind, terrain=world.terrain, chunk_s=CHUNK_S)
    accept = max(NAV_ACC_RAD_M, v.params.l1_m)
    w = np.asarray(waypoints, dtype=float)[:, :3]
    length = float(np.sum(np.hypot(*np.diff(w[:, :2], axis=0).T)))
    t_max = 3.0 * length / v.params.va_cmd_mps + 600.0
    frm, i = np.asarray(start[:3], dtype=float), 1
    track = [v.pos_m]
    t_start = v.t_s
    while i < len(w) and v.t_s - t_start < t_max:
        p = v.pos_m
        if leg_passed(p[0], p[1], frm[0], frm[1], w[i, 0], w[i, 1], accept):
            frm, i = w[i], i + 1
            continue
        if not v.fly(LineGuidance(frm, w[i]), CHUNK_S):
            track.append(v.pos_m)
            break
        track.append(v.pos_m)
    tr = np.asarray(track)
    ncol = int(world.obstacle_map.count_collisions(tr))
    dev = float(np.max(polyline_distance_m(tr[:, :2], w[:, :2])))
    return Flown(tr, ncol, dev, v.t_s - t_start, i >= len(w), v.crashed)


def gfs_wind_of(bundle: Any) -> WindMap | None:
    """The GFS forecast on the scenario's map (`gcs.mission_runner.scenarios.gfs_wind`, as the
    GFS-wind end-to-end scenario), None without the GRIB file."""
    from gcs.mission_runner.scenarios import GFS_FILE, gfs_wind
    from shared.paths import shared_data_dir

    return gfs_wind(bundle) if (shared_data_dir() / GFS_FILE).is_file() else None


def cases(quick: bool, speeds: tuple[float, ...] = SPEEDS_MPS) -> list[tuple[str, float, float]]:
    """(name, speed m/s, from deg) of the uniform cases; still air first."""
    speeds = (10.0, 15.0) if quick else speeds
    dirs = (270.0, 45.0) if quick else FROM_DEG
    return [("still", 0.0, 0.0)] + [(f"{s:.0f} m/s from {d:03.0f}", s, d)
                                    for s in speeds for d in dirs]


def run(quick: bool, budget: float | None, seed: int, log: Any,
        speeds: tuple[float, ...] = SPEEDS_MPS, every: int = 1,
        names: tuple[str, ...] = SCENARIOS, only: tuple[int, ...] | None = None) -> dict[str, Any]:
    cfg = PlannerConfig().replace(seed=seed)
    rows: list[dict[str, Any]] = []
    still_len: dict[tuple[str, int], float] = {}
    for name in names:
        sc = scenarios.load(name)
        bundle = sc.build_bundle()
        b = float(budget if budget is not None else sc.extra.get("budget_s", 1.0))
        pairs = list(enumerate(sc.pairs))
        pairs = pairs[::2 if quick else every]
        if only is not None:
            pairs = [(i, p) for i, p in pairs if i in only]
        winds: list[tuple[str, WindMap | None]] = [
            (c, None if s == 0.0 else WindMap.constant(wind_enu_from_meteorological(s, d)[0]))
            for c, s, d in cases(quick, speeds)]
        g = gfs_wind_of(bundle)
        if g is None:
            log(f"{name}: no GFS GRIB file in the data folder: GFS case skipped")
        else:
            winds.append(("GFS 2011-01-15T12Z", g))
        for case, wind in winds:
            world = PlanningWorld.from_bundle(bundle.replace(wind=wind))
            world.prepare(cfg.grid_cell_m, cfg.grid_extra_margin_m)
            planner = LocalPathPlanner(world, cfg)
            for i, (s, goal) in pairs:
                t = time.monotonic()
                r = planner.solve(LocalProblem(s, goal, b))
                wall = time.monotonic() - t
                row: dict[str, Any] = {
                    "scenario": name, "pair": i, "case": case, "status": r.status.value,
                    "ct_s": wall, "budget_s": b, "len_m": r.metrics.len_m,
                    "r_min_m": planner.env.r_min_m,
                    "margin_h_m": world.margin_h_m, "reason": r.reason}
                if r.status is PlannerStatus.EXACT:
                    f = fly(r.waypoints, s, wind, world)
                    row.update(ncol_flown=f.ncol, max_dev_m=f.max_dev_m, ft_s=f.ft_s,
                               reached=f.reached, crashed=f.crashed)
                    if case == "still":
                        still_len[(name, i)] = r.metrics.len_m
                    ref = still_len.get((name, i))
                    row["len_ratio"] = r.metrics.len_m / ref if ref else math.nan
                rows.append(row)
            done = [x for x in rows if x["scenario"] == name and x["case"] == case]
            log(f"  {name} / {case}: R {planner.env.r_min_m:.0f} m, "
                f"{sum(x['status'] == 'EXACT' for x in done)}/{len(done)} EXACT, "
                f"NCOL flown {sum(x.get('ncol_flown', 0) for x in done)}, max dev "
                f"{max([x.get('max_dev_m', 0.0) for x in done]):.1f} m, CT max "
                f"{max(x['ct_s'] for x in done):.3f} s")
    return summarise(rows)


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    by_case: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        by_case.setdefault(r["case"], []).append(r)
    table = []
    for case, rs in by_case.items():
        flown = [r for r in rs if "ncol_flown" in r]
        ratios = [r["len_ratio"] for r in flown if math.isfinite(r.get("len_ratio", math.nan))]
        half = min(r["margin_h_m"] for r in rs) / 2.0
        table.append({
            "case": case, "paths": len(rs), "exact": len(flown),
            "ncol_flown": sum(r["ncol_flown"] for r in flown),
            "max_dev_m": max([r["max_dev_m"] for r in flown], default=math.nan),
            "half_margin_m": half,
            "unreached": sum(not r["reached"] for r in flown),
            "ct_max_s": max(r["ct_s"] for r in rs),
            "len_ratio_median": statistics.median(ratios) if ratios else math.nan,
            "len_ratio_max": max(ratios, default=math.nan),
            "r_min_m": max(r["r_min_m"] for r in rs),
            "not_exact": [f"{r['scenario']}#{r['pair']}: {r['status']} {r['reason'][:160]}"
                          for r in rs if r["status"] != "EXACT"]})
    flown = [r for r in rows if "ncol_flown" in r]
    met = {"ncol_flown_0": all(r["ncol_flown"] == 0 for r in flown),
           "max_dev_below_half_margin": all(r["max_dev_m"] < r["margin_h_m"] / 2.0 for r in flown),
           "worst_ct_within_budget": all(r["ct_s"] <= r["budget_s"] for r in rows)}
    slow = sorted(rows, key=lambda r: -r["ct_s"])[:5]
    return {"table": table, "runs": rows, "targets_met": met,
            "worst_ct_s": max((r["ct_s"] for r in rows), default=math.nan),
            "slowest": [f"{r['scenario']}#{r['pair']} {r['case']}: {r['ct_s']:.3f} s" for r in slow]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer cases and pairs (about 3 min)")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    ap.add_argument("--budget", type=float, default=None,
                    help="seconds per query (default: each scenario's budget_s, else 1.0)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--speeds", default=",".join(f"{v:g}" for v in SPEEDS_MPS),
                    help="uniform wind speeds (m/s), each from 8 directions")
    ap.add_argument("--every", type=int, default=1, help="every K-th pair of each scenario")
    ap.add_argument("--scenario", choices=SCENARIOS, default=None, help="only this scenario")
    ap.add_argument("--pairs", default=None, help="only these pair indices (comma separated)")
    args = ap.parse_args(argv)
    try:
        speeds = tuple(float(v) for v in args.speeds.split(",") if v.strip())
    except ValueError:
        ap.error(f"--speeds: comma-separated numbers of m/s, got {args.speeds!r}")
    try:
        only = None if args.pairs is None else tuple(int(v) for v in args.pairs.split(","))
    except ValueError:
        ap.error(f"--pairs: comma-separated pair indices, got {args.pairs!r}")
    names = SCENARIOS if args.scenario is None else (args.scenario,)
    if not speeds or not all(math.isfinite(v) and v > 0 for v in speeds) or args.every < 1:
        ap.error(f"--speeds must be positive m/s and --every >= 1, got {args.speeds!r}, "
                 f"{args.every!r}")
    if args.budget is not None and not args.budget > 0:
        ap.error(f"--budget must be > 0, got {args.budget!r}")

    def log(msg: str) -> None:
        print(msg, file=sys.stderr, flush=True)

    load0 = _load_average()
    out = run(args.quick, args.budget, args.seed, log, speeds, args.every, names, only)
    out["load_average"] = f"{load0} -> {_load_average()}"
    out["quick"], out["speeds_mps"], out["every"] = args.quick, speeds, args.every
    if args.json:
        print(json.dumps(out, indent=1, default=str))
        return 0
    hdr = (f"{'case':>20} {'R m':>6} {'paths':>5} {'EXACT':>5} {'NCOLfl':>6} {'maxdev m':>8} "
           f"{'unreach':>7} {'CTmax s':>7} {'LEN/still med':>13} {'max':>6}")
    print(hdr)
    for t in out["table"]:
        print(f"{t['case']:>20} {t['r_min_m']:>6.0f} {t['paths']:>5} {t['exact']:>5} "
              f"{t['ncol_flown']:>6} {t['max_dev_m']:>8.1f} {t['unreached']:>7} "
              f"{t['ct_max_s']:>7.3f} {t['len_ratio_median']:>13.3f} {t['len_ratio_max']:>6.3f}")
    print(f"\nload average {out['load_average']} (CT is wall time on a shared machine)")
    for t in out["table"]:
        for s in t["not_exact"]:
            print(f"  not EXACT, {t['case']}: {s}")
    print(f"slowest: {out['slowest']}")
    print(f"targets (NCOL flown 0, max deviation < half the horizontal margin, worst CT <= "
          f"budget): {out['targets_met']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
