"""``stratos-gcs validate PLAN.json``: model-in-the-loop validation of a plan file.

Rebuilds the plan's map from its scenario (the plan records the scenario source and case), checks
the map checksum against the plan's, flies the local path with `shared.flight.simulate` in the
map's wind and prints FT, LEN, SMOO, EEE and NCOL. Progress on stderr: the map, then the flight
with a bar over the plan's waypoints. ``--json`` prints ``{"ft_s", "ft_bound_s", "len_m", "smoo",
"eee_wh", "ncol", "reached_goal", "passed"}``. Exit 1 when NCOL > 0, FT exceeds its bound or the
goal was not reached; 2 for a bad file or a map that does not match.
"""

from __future__ import annotations

import argparse
import json

from shared.cli import CliError, add_json
from shared.cli.progress import Progress


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("validate", help="fly a plan file in the simulator (MIL) and check it",
                       description=__doc__, epilog="example:\n  stratos-gcs validate zywiec.plan.json --json")
    p.add_argument("plan", help="plan file (JSON) written by `stratos-gcs plan`")
    p.add_argument("--srtm-dir", help="folder with SRTM .hgt tiles (else $STRATOS_SRTM_DIR)")
    add_json(p, "the metrics")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gcs.gpp.plan_document import local_path_to_map, waypoints_to_poses
    from shared.plan import load_plan_file
    from gcs.cli.cmd_plan import srtm_dir_from
    from gcs.gpp.build import build_map
    from gcs.gpp.scenario import load_scenario
    from gcs.gpp.pipeline import mil_validate_path
    plan = load_plan_file(args.plan)
    meta = plan.extras.get("scenario")
    if not isinstance(meta, dict) or not isinstance(meta.get("source"), str):
        raise CliError(f"{args.plan}: scenario.source is missing; cannot rebuild the map", "scenario.source")
    case = meta.get("case")
    sc = load_scenario(meta["source"], case if isinstance(case, int) else None)
    with Progress(phases=2) as progress:
        progress.phase(f"map: {sc.full_id}")
        built = build_map(sc, srtm_dir_from(args))
        b = built.bundle
        if b.checksum != plan.map_checksum:
            raise CliError(f"{args.plan}: map_checksum {plan.map_checksum[:16]}... does not match the "
                           f"rebuilt map {b.checksum[:16]}... (terrain {built.terrain_source}; the "
                           f"plan used {meta.get('terrain_source')!r}: give the same --srtm-dir)",
                           "map_checksum")
        path_m = local_path_to_map(plan, b.frame)
        progress.phase("MIL validation", total=len(path_m), unit="waypoints")
        rep = mil_validate_path(sc, b, path_m, waypoints_to_poses(plan, b.frame),
                                progress=lambda i, _n: progress.update(i))
        progress.update(len(path_m))
    if args.json:
        print(json.dumps(rep.to_dict()))
    else:
        print(f"{plan.plan_id} ({plan.scenario_id}): FT {rep.ft_s:.1f} s (bound "
              f"{rep.ft_bound_s:.1f} s), LEN {rep.len_m:.0f} m, SMOO {rep.smoo:.3f}, "
              f"EEE {rep.eee_wh:.2f} Wh, NCOL {rep.ncol}, goal {'reached' if rep.reached_goal else 'NOT reached'}: "
              f"{'passed' if rep.passed else 'FAILED'}")
    return 0 if rep.passed else 1
