"""End-to-end benchmark: the dissertation's compound scenarios flown with the real processes.

    .venv/bin/python bench/e2e.py [--seeds N] [--scenario NAME ...] [--speed X] [--json]
                                  [--out DIR] [--srtm-dir DIR]

For every scenario and seed: plan (GPP scenarios: the GPP with that seed; LPP scenarios: the
onboard LPP worker seeded by the run), fly it on `stratos-sil` with `stratos-onboard run` and the
GCS processes (`gcs.mission_runner`), analyse the records. Prints the per-run tables of Tabs. 5.19
(AdaptiveLPP1), 5.21 (AdaptiveLPP2), 5.23 (AdaptiveLPP3), 5.25/5.26 (APPLowEmissionZywiec static /
link loss), 5.28 (``kongsvegen_thesis``: Kongsvegen static at the thesis's scale, ~260 km) and 5.29
(Kongsvegen with a global re-plan and link loss), then per scenario
``{"success_rate", "ft_max_s", "ncol_total", "lpp_ct_max_s", "rth_reaction_p95_s"}`` (with
``--json`` only that JSON object on stdout; tables on stderr). Target: 30/30 in every scenario:
``--seeds 30`` (about 5.5 h for all eight). The default is 3 seeds (~35 min) so that ``make bench``,
which runs every benchmark, stays practical.

Runs are sequential (each one already uses both cores: SIL, daemon, LPP worker). Default
scenarios: all eight; the LPP ones and Żywiec need the SRTM tile (``--srtm-dir``,
``$STRATOS_SRTM_DIR`` or ../shared/data/srtm) and are skipped with a note when it is absent.
Wall time per run: ~45-60 s (LPP, x30), ~60-75 s (Żywiec, x50), ~3 min (Kongsvegen, x100; the
thesis-scale one also ~3 min at x100).

Counting (issue 20.1): every run counts once, on its first GPP plan. A plan that fails its MIL
validation is never sent: the run is a failure, reported as "not flown" (no re-plan with another
seed); the same for Kongsvegen's global re-plan and for a preparation that fails. Bounds: the
LPP scenarios' FT limits of Tabs. 5.18 / 5.20 / 5.22; Żywiec Tab. 5.24's 2964 s (static and link
loss; eq. (5.11) over our own waypoints, ~4610 s, is the MIL check's); Kongsvegen the flight until
the re-plan + eq. (5.11) of the new plan at s_m 3.0 (5.7.3). The RTH reaction is LOST -> the
return mission running on the autopilot (`gcs.mission_runner.analysis`), the detection (silence
-> LOST) is reported next to it. The figures measured before the envelope was turned the right
way round (and with GPP retries) are gone; the lead's 30-seed run on an idle machine replaces them.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import _no_shadow  # noqa: F401,E402  (first: bench/onboard.py must not shadow the package)

from gcs.mission_runner.analysis import RunMetrics, analyse, not_flown  # noqa: E402
from gcs.mission_runner.procs import exit_on_sigterm  # noqa: E402
from gcs.mission_runner.report import aggregate, per_run_table, plot_tracks_png  # noqa: E402
from gcs.mission_runner.run import MissionRunner  # noqa: E402
from gcs.mission_runner.scenarios import ALL, LPP_SCENARIOS, FirstPlanFailed, prepare  # noqa: E402
from shared.paths import srtm_dir as default_srtm_dir  # noqa: E402

NEEDS_SRTM = set(LPP_SCENARIOS) | {"zywiec", "zywiec_linkloss", "zywiec_gfs_linkloss"}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=3,
                    help="runs per scenario (seeds 1..N; default 3; the thesis tables use 30)")
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--scenario", action="append", choices=ALL, help="repeatable (default: all)")
    ap.add_argument("--speed", type=float, help="SIL speed factor (default: per scenario, x30-x100)")
    ap.add_argument("--srtm-dir", type=Path, help="SRTM tiles (default $STRATOS_SRTM_DIR / ../shared/data)")
    ap.add_argument("--out", type=Path, help="keep every run folder and PNG here (default: temporary)")
    ap.add_argument("--json", action="store_true", help="only the aggregate JSON on stdout")
    args = ap.parse_args(argv)
    exit_on_sigterm()   # a `kill` of the bench stops the current run's processes too
    if args.seeds < 1:
        ap.error("--seeds must be >= 1")
    log = sys.stderr if args.json else sys.stdout
    srtm = args.srtm_dir or default_srtm_dir()
    have_srtm = (Path(srtm) / "N49E019.hgt").is_file()
    out = args.out or Path(tempfile.mkdtemp(prefix="stratos-e2e-"))
    keep = args.out is not None
    names = args.scenario or list(ALL)
    results: dict[str, dict[str, object]] = {}
    t_all = time.monotonic()
    try:
        for name in names:
            if name in NEEDS_SRTM and not have_srtm:
                print(f"note: {name} skipped: SRTM tile N49E019.hgt not found in {srtm}", file=log)
                continue
            runs: list[RunMetrics] = []
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                d = out / name / f"seed{seed:02d}"
                t0 = time.monotonic()
                try:
                    prep = prepare(name, d / "prep", srtm_dir=srtm if have_srtm else None, seed=seed,
                                   speed=args.speed)
                except FirstPlanFailed as exc:     # first attempt only: the run is a failure
                    runs.append(not_flown(name, seed, str(exc), exc.gpp))
                    print(f"{name} seed {seed}: FAILED (not flown): {exc}", file=log, flush=True)
                    continue
                except (RuntimeError, ValueError) as exc:
                    runs.append(not_flown(name, seed, f"preparation failed: {exc}"))
                    print(f"{name} seed {seed}: FAILED: preparation failed: {exc}", file=log, flush=True)
                    continue
                rec = MissionRunner().run(prep.spec, d / "run")
                m = analyse(prep, rec)
                runs.append(m)
                if keep:
                    plot_tracks_png(prep, rec, m, d / "tracks.png")
                    (d / "metrics.json").write_text(json.dumps(m.to_dict(), indent=1, default=str))
                print(f"{name} seed {seed}: {'ok' if m.success else 'FAILED ' + '; '.join(m.failures)[:200]} "
                      f"(FT {m.ft_s:.0f} s, CT LPP max {m.lpp_ct_max_s:.2f} s, {time.monotonic() - t0:.0f} s wall)",
                      file=log, flush=True)
            if runs:
                print(per_run_table(name, runs), file=log, flush=True)
                print(file=log)
                results[name] = aggregate(runs)
    finally:
        if not keep:
            shutil.rmtree(out, ignore_errors=True)
    print(f"e2e bench: {time.monotonic() - t_all:.0f} s wall", file=log)
    if args.json:
        print(json.dumps(results, indent=1))
    else:
        for name, agg in results.items():
            print(f"{name}: {json.dumps(agg)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
