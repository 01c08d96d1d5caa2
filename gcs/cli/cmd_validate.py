"""``stratos-gcs validate PLAN.json``: model-in-the-loop validation of a plan file.

Rebuilds the plan's map from its scenario (the plan records the scenario source and case), checks
the map checksum against the plan's, flies the local path with `shared.flight.simulate` in the
map's wind and prints FT, LEN, SMOO, EEE and NCOL. Exit 1 when NCOL > 0, FT exceeds its bound or
the goal was not reached; 2 for a bad file or a map that does not match.
"""

from __future__ import annotations

import argparse
import json

from shared.cli import CliError


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("validate", help="fly a plan file in the simulator (MIL) and check it", formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="example:\n  stratos-gcs validate zywiec.plan.json --json")
    p.add_argument("plan", help="plan file (JSON) written by `stratos-gcs plan`")
    p.add_argument("--srtm-dir", help="folder with SRTM .hgt tiles (else $STRATOS_SRTM_DIR)")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from gcs.adapters.plan_file import local_path_to_map, read_plan, waypoints_to_poses
    from gcs.cli.cmd_plan import srtm_dir_from
    from gcs.gpp.build import build_map
    from gcs.gpp.scenario import load_scenario
    from gcs.gpp.pipeline import mil_validate_path
    plan = read_plan(args.plan)
    meta = plan.extras.get("scenario")
    if not isinstance(meta, dict) or not isinstance(meta.get("source"), str):
        raise CliError(f"{args.plan}: scenario.source is missing; cannot rebuild the map")
    case = meta.get("case")
    sc = load_scenario(meta["source"], case if isinstance(case, int) else None)
    built = build_map(sc, srtm_dir_from(args))
    b = built.bundle
    if b.checksum != plan.map_checksum:
        raise CliError(f"{args.plan}: map_checksum {plan.map_checksum[:16]}... does not match the "
                       f"rebuilt map {b.checksum[:16]}... (terrain {built.terrain_source}; the "
                       f"plan used {meta.get('terrain_source')!r}: give the same --srtm-dir)")
    rep = mil_validate_path(sc, b, local_path_to_map(plan, b.frame),
                            waypoints_to_poses(plan, b.frame))
    if args.json:
        print(json.dumps(rep.to_dict()))
    else:
        print(f"{plan.plan_id} ({plan.scenario_id}): FT {rep.ft_s:.1f} s (bound "
              f"{rep.ft_bound_s:.1f} s), LEN {rep.len_m:.0f} m, SMOO {rep.smoo:.3f}, "
              f"EEE {rep.eee_wh:.2f} Wh, NCOL {rep.ncol}, goal {'reached' if rep.reached_goal else 'NOT reached'}: "
              f"{'passed' if rep.passed else 'FAILED'}")
    return 0 if rep.passed else 1
