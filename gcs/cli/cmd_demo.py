"""``stratos-gcs demo``: the end-to-end demonstration behind ``make demo``.

    stratos-gcs demo [--srtm-dir DIR] --out DIR [--speed X] [--link-loss-s S] [--seed N]
                     [--gcs-link udpout:HOST:PORT]

Everything runs on this machine, on loopback, as separate processes (no hardware, no network, no
data beyond the package):

1. Map: the Żywiec scenario of the GPP (`gcs/scenarios/zywiec.yaml`, Tab. 5.24: the thesis's box
   and origin, the city NFZ, a 12 h synthetic wind, margins 200 m / 100 m); terrain from the SRTM
   tiles in ``--srtm-dir`` or the scenario's deterministic synthetic terrain. Saved as
   ``OUT/zywiec.stmap``; ``OUT/zywiec_map.png`` shows it (hillshade, NFZ, wind).
2. Plan: the GPP (ACO_R) plans APPLowEmissionZywiec and validates it in the model-in-the-loop
   simulation; a plan that fails is re-planned with the next seed. ``OUT/zywiec.plan.json``.
3. Vehicle: a throwaway ground-station key pair and a daemon config trusting it
   (``OUT/run/keys``, ``OUT/run/onboard.yaml``); ``stratos-sil`` at x``--speed`` (default 50),
   ``stratos-onboard run`` and ``stratos-gcs link`` (the GCS liveliness token) are started.
4. ``stratos-gcs map push`` and ``stratos-gcs upload --start``; the mission flies.
5. At ``--link-loss-s`` (default 1800 s, 5.7.2) of flight the link holder is SIGSTOPped (a silent
   loss: its socket stays open, only the Zenoh lease reveals it); the daemon declares the link
   LOST after its grace time, plans the terrain/NFZ-safe return home with its LPP and flies it.
6. Summary table (FT, LEN, SMOO, EEE, NCOL, CT of GPP and LPP, link-loss reaction time) and
   ``OUT/zywiec_tracks.png`` (planned vs flown tracks over the terrain, altitude profile).

Progress on stderr: the three phases (plan, flight, analysis), the flight with a bar over the
plan's expected flight time on a terminal. The GPP COST is printed: the same seed on the same
terrain gives the same plan, first run after an install or not (the plan depends on no clock).
The last lines list every file written. ``--json`` prints ``{"success", "end_state", "gpp":
{"cost", "plan_id", ...}, "metrics": {...}, "files": {...}}`` on stdout.

With ``--gcs-link`` the SIL also talks to a ground station there (QGroundControl, or MAVSDK on
``udpin://0.0.0.0:PORT``), as PX4 SITL does: it sees the aircraft and, forwarded by the
autopilot, the daemon's STATUSTEXT (``TS: ...``: every decision an operator should see).

Logs of every process, the SIL's events and trajectory, and the daemon's state are in
``OUT/run``. Needs the three machines' packages (``pip install 'stratos-app[all]'``). Exit 0 on
success, 1 if the mission failed a criterion, 2 for bad input.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import shutil
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from shared.cli import CliError, add_json
from shared.cli.progress import Progress
from shared.cli.values import number, seed

DEFAULT_SPEED = 50.0
#: What the demo runs besides the ground station: the daemon (extra [onboard]) and the SIL ([sil]).
NEEDS = {"mavsdk": "onboard", "ompl": "onboard", "zenoh": "onboard", "pymavlink": "sil",
         "matplotlib": "gcs", "numba": "gcs"}


def _check_installed() -> None:
    missing = sorted({f"{m} ([{extra}])" for m, extra in NEEDS.items() if importlib.util.find_spec(m) is None})
    if missing:
        raise CliError(f"the demo runs all three machines here and needs {', '.join(missing)}: "
                       "pip install 'stratos-app[all]'", "stratos-app[all]")


def _run(args: argparse.Namespace) -> int:
    _check_installed()
    from gcs.adapters.plots import plot_map_png
    from gcs.mission_runner.analysis import analyse
    from gcs.mission_runner.procs import exit_on_sigterm
    from gcs.mission_runner.report import plot_tracks_png, summary_table
    from gcs.mission_runner.run import MissionRunner, TimedAction
    from gcs.mission_runner.scenarios import prepare_gpp
    from shared.maps import MapBundle
    from shared.plan import load_plan_file

    if args.srtm_dir is not None and not Path(args.srtm_dir).is_dir():
        raise CliError(f"--srtm-dir {args.srtm_dir} is not a folder", "--srtm-dir")
    exit_on_sigterm()   # `kill` of the demo stops the SIL, daemon and link processes too
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    run_dir = out / "run"
    if run_dir.exists():
        shutil.rmtree(run_dir)            # a fresh daemon cache and fresh logs for every demo
    t0 = time.monotonic()
    files: dict[str, str] = {}
    with Progress(phases=3) as progress:
        def say(line: str) -> None:
            progress.line(f"[{time.monotonic() - t0:6.1f} s] {line}")

        progress.phase("map + GPP plan of APPLowEmissionZywiec ("
                       + (f"SRTM tiles in {args.srtm_dir})" if args.srtm_dir else "synthetic terrain)"))
        try:
            prep = prepare_gpp("zywiec_linkloss", out / "plan", srtm_dir=args.srtm_dir,
                               seed=args.seed, speed=args.speed, progress=say)
        except RuntimeError as exc:
            raise CliError(str(exc)) from None
        # Friendly names for the operator's files.
        bundle_path = shutil.copyfile(prep.spec.bundle_path, out / "zywiec.stmap")
        plan_path = shutil.copyfile(prep.spec.plan_path, out / "zywiec.plan.json")
        bundle = MapBundle.load(bundle_path)
        png_map = plot_map_png(bundle, out / "zywiec_map.png", title=f"Żywiec map {bundle.bundle_id}")
        plan = load_plan_file(plan_path)
        gpp = {**prep.gpp, "cost": float(plan.extras["gpp"]["cost"]), "plan_id": plan.plan_id}
        files.update(map=str(bundle_path), map_png=str(png_map), plan=str(plan_path))
        from gcs.cli.cmd_map import format_summary
        if not args.json:
            print(format_summary(bundle.summary()), flush=True)
        say(f"GPP COST {gpp['cost']:.6f} (plan {plan.plan_id}, {gpp['algorithm']} seed {gpp['seed']})")
        actions = tuple(replace(a, t_s=args.link_loss_s) if a.kind == "link_loss" else a
                        for a in prep.spec.actions) or (TimedAction(args.link_loss_s, "link_loss"),)
        spec = replace(prep.spec, bundle_path=Path(bundle_path), plan_path=Path(plan_path), actions=actions,
                       sil_args=("--gcs-link", args.gcs_link) if args.gcs_link else ())
        prep = replace(prep, spec=spec, bundles={bundle.bundle_id: Path(bundle_path)})

        progress.phase("SIL autopilot + onboard daemon + ground link; map push, upload --start, "
                       f"flight with link loss at {args.link_loss_s:.0f} s", total=round(gpp["ft_s"]),
                       unit="s of flight (the plan's FT)")
        rec = MissionRunner(progress=say, on_flight_s=progress.update).run(spec, run_dir)
        progress.end(f"ended in {rec.end_state or '?'}")
        progress.phase(f"analysing the records in {run_dir}")
        metrics = analyse(prep, rec)
        png = plot_tracks_png(prep, rec, metrics, out / "zywiec_tracks.png",
                              title="APPLowEmissionZywiec, link lost at "
                                    f"{args.link_loss_s:.0f} s")
        summary_path = out / "summary.json"
        summary_path.write_text(json.dumps({**metrics.to_dict(), "gpp_cost": gpp["cost"],
                                            "gpp_plan_id": plan.plan_id}, indent=1, default=str))
        files.update(tracks_png=str(png), summary=str(summary_path), logs=str(run_dir))
    if args.json:
        print(json.dumps({"success": metrics.success, "end_state": rec.end_state, "error": rec.error or None,
                          "gpp": gpp, "metrics": metrics.to_dict(), "files": files,
                          "wall_s": round(time.monotonic() - t0, 1)}, default=str))
        return 0 if metrics.success else 1
    print()
    print(summary_table(metrics))
    print(f"GPP COST {gpp['cost']:.6f}  plan {plan.plan_id}")
    print()
    if not rec.ok:
        print(f"run error: {rec.error}")
    print("wrote:")
    for kind, path in files.items():
        print(f"  {kind:<10} {path}")
    print(f"demo done in {time.monotonic() - t0:.1f} s: {'SUCCESS' if metrics.success else 'FAILED'}")
    return 0 if metrics.success else 1


def _gcs_link(text: str) -> str:
    """``udpout:HOST:PORT`` / ``udpin:HOST:PORT`` as the SIL takes it (`shared.sil.config.parse_address`)."""
    from shared.sil.config import parse_address
    from shared.sil.errors import SilError
    try:
        parse_address(text)
    except SilError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def register(subparsers: Any) -> None:
    """Add ``demo``."""
    p = subparsers.add_parser("demo", help="fly the Żywiec mission end to end with link loss (SIL)",
                              description=__doc__,
                              epilog="examples:\n  stratos-gcs demo --out demo-out\n"
                                     "  stratos-gcs demo --srtm-dir ../shared/data/srtm --out demo-out --speed 80")
    p.add_argument("--srtm-dir", type=Path, metavar="DIR",
                   help="folder of SRTM .hgt tiles (default: synthetic terrain)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    p.add_argument("--speed", type=number(lo=1.0, hi=100.0), default=DEFAULT_SPEED, metavar="X",
                   help=f"SIL simulation speed factor, 1-100 (default {DEFAULT_SPEED:g})")
    p.add_argument("--link-loss-s", type=number(lo=0.0, lo_open=True, hi=1e6), default=1800.0,
                   metavar="S", help="flight time at which the ground link goes silent (default 1800 s, 5.7.2)")
    p.add_argument("--seed", type=seed(), default=None, metavar="N", help="GPP seed (default: the scenario's)")
    p.add_argument("--gcs-link", type=_gcs_link, default=None, metavar="udpout:HOST:PORT",
                   help="a ground station link of the SIL (QGroundControl: udpout:127.0.0.1:14550)")
    add_json(p, "the outcome, the GPP COST, the metrics and the files")
    p.set_defaults(func=_run)
