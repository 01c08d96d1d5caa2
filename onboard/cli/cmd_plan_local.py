"""``stratos-onboard plan-local``: one local planning query on a map bundle (in-process).

    stratos-onboard plan-local --map BUNDLE --from E,N,U,HDG_DEG --to E,N,U,HDG_DEG
        [--frame enu|lla] [--planner NAME] [--budget S] [--seed N] [--json]

``--frame enu`` (default): E, N metres relative to the bundle origin, U metres AMSL, heading in
degrees clockwise from true north. ``--frame lla``: LAT_DEG,LON_DEG,ALT_AMSL_M,HDG_DEG.
``--json`` prints ``{"status", "reason", "ct_s", "len_m", "smoo", "ntree", "nrrt", "npts", "ncol",
"planner", "seed", "waypoints": [{"lat_deg", "lon_deg", "alt_amsl_m"}, ...],
"waypoints_map_m": [[x, y, z], ...]}``. Exit code 0 for EXACT, 1 for any other status, 2 for bad
input (the message names the option). Negative values need no ``=``: ``--from -3000,0,2700,90``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from shared.cli import CliError, LazyChoices, add_json
from shared.cli.values import ALT_AMSL, HDG, LAT, LON, coords, number, seed

MAX_BUDGET_S = 600.0               # as the daemon's planner.budget_s
MAP_EXTENT_M = 1e7                 # E, N: any map frame on Earth is within 10,000 km of its origin
_POSE = {"enu": coords((("E", -MAP_EXTENT_M, MAP_EXTENT_M), ("N", -MAP_EXTENT_M, MAP_EXTENT_M),
                        ("U", ALT_AMSL[1], ALT_AMSL[2]), HDG)),
         "lla": coords((LAT, LON, ALT_AMSL, HDG))}


def _pose(text: str, flag: str, frame_kind: str, frame: Any) -> Any:
    import numpy as np
    try:
        a, b, c, hdg = _POSE[frame_kind](text)
    except argparse.ArgumentTypeError as exc:
        raise CliError(f"{flag}: {exc}", flag) from None
    x, y, z = frame.map_from_lla(a, b, c)[0] if frame_kind == "lla" else (a, b, c)
    return np.array([x, y, z, math.radians(hdg)])


def _planners() -> tuple[str, ...]:
    from onboard.lpp.config import PlannerName
    return tuple(n.value for n in PlannerName)


def _run(args: argparse.Namespace) -> int:
    import numpy as np

    from onboard.lpp.config import PlannerConfig, PlannerName
    from onboard.lpp.planner import plan_local
    from onboard.lpp.problem import LocalProblem
    from shared.planning import PlannerStatus
    from onboard.lpp.world import PlanningWorld

    path = Path(args.map)
    if not path.is_file():
        raise CliError(f"--map {path}: no such file", "--map")
    cfg = PlannerConfig(planner=PlannerName.parse(args.planner or PlannerConfig().planner.value),
                        seed=args.seed)
    world = PlanningWorld.load(path)
    world.prepare(cfg.grid_cell_m, cfg.grid_extra_margin_m)   # map preparation, outside the budget
    start = _pose(args.from_, "--from", args.frame, world.frame)
    goal = _pose(args.to, "--to", args.frame, world.frame)
    res = plan_local(LocalProblem(start, goal, args.budget), cfg, world=world)
    m = res.metrics
    lat, lon, alt = (world.frame.lla_from_map(res.waypoints[:, :3]) if res.ok
                     else (np.zeros(0), np.zeros(0), np.zeros(0)))
    if args.json:
        doc = {
            "status": res.status.value, "reason": res.reason, "planner": res.planner,
            "seed": res.seed, "ct_s": m.ct_s, "len_m": m.len_m, "smoo": m.smoo,
            "ntree": m.ntree, "nrrt": m.nrrt, "npts": m.npts, "ncol": m.ncol, "ft_s": m.ft_s,
            "first_solution_s": m.first_solution_s, "goal_distance_m": res.goal_distance_m,
            "waypoints": [{"lat_deg": float(a), "lon_deg": float(o), "alt_amsl_m": float(h)}
                          for a, o, h in zip(lat, lon, alt)],
            "waypoints_map_m": res.waypoints[:, :3].round(3).tolist(),
        }
        doc = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
               for k, v in doc.items()}                        # strict JSON: NaN -> null
        print(json.dumps(doc, allow_nan=False))
    else:
        print(f"{res.status.value}  planner={res.planner} CT={m.ct_s:.3f} s  "
              + (f"LEN={m.len_m:.0f} m SMOO={m.smoo:.3f} NTREE={m.ntree} NRRT={m.nrrt} "
                 f"NPTS={m.npts} NCOL={m.ncol}" if res.ok else res.reason))
        for a, o, h in zip(lat, lon, alt):
            print(f"  {a:.6f} {o:.6f} {h:.1f}")
    return 0 if res.status is PlannerStatus.EXACT else 1


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "plan-local", help="plan a local path (RRT* family, Dubins airplane) on a map bundle",
        description=__doc__,
        epilog="example:\n  stratos-onboard plan-local --map tatra.stmap --from 12000,2500,2100,180 "
               "--to 770,3300,1900,45 --budget 1 --json")
    p.add_argument("--map", required=True, metavar="BUNDLE", help="map bundle file")
    p.add_argument("--from", dest="from_", required=True, metavar="E,N,U,HDG_DEG",
                   help="start pose (see --frame)")
    p.add_argument("--to", required=True, metavar="E,N,U,HDG_DEG", help="goal pose (see --frame)")
    p.add_argument("--frame", choices=("enu", "lla"), default="enu",
                   help="enu: metres from the bundle origin, U AMSL; lla: LAT,LON,ALT_AMSL,HDG")
    p.add_argument("--planner", choices=LazyChoices(_planners), metavar="NAME",
                   help="one of %(choices)s (default: the LPP's default)")
    p.add_argument("--budget", type=number(lo=0.0, lo_open=True, hi=MAX_BUDGET_S), default=1.0,
                   metavar="S", help=f"time budget, s (0-{MAX_BUDGET_S:g}, default 1)")
    p.add_argument("--seed", type=seed(), default=1, help="OMPL RNG seed (first query of a process)")
    add_json(p, "the status, metrics and waypoints")
    p.set_defaults(func=_run)
