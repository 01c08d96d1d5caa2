"""``stratos-gcs demo``: the end-to-end demonstration behind ``make demo``.

    stratos-gcs demo [--srtm-dir DIR] --out DIR

Current steps (later issues append mission planning and simulation to this list):

1. Build the Żywiec map bundle: the dissertation's own box 49.65-49.82 N, 19.13-19.28 E, origin
   49.685 N, 19.19 E (SPEC "Scenarios"); terrain from the SRTM tiles in ``--srtm-dir`` or the
   embedded synthetic world; the shipped illustrative NFZ above the city (0-1200 m AMSL); a
   synthetic wind (seed 1); margins 200 m horizontal / 100 m vertical as in the thesis's Żywiec
   scenario. The synthetic seed is 35, not the CLI default 1: of seeds 1-59 it is one whose ground
   resembles the real place (a valley at 349 m under the origin like the Sola valley at 347 m,
   hills to about 1370 m; the real box reaches 933 m), so the city NFZ stands above the ground rather
   than buried in a synthetic mountain (seed 1 puts 1330 m of rock under the city).
2. Save it to ``OUT/zywiec.stmap``, reload and verify it, print its summary and a point query.
3. Plot ``OUT/zywiec_map.png`` (hillshade, NFZ outline, wind arrows).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from gcs.adapters.plots import plot_map_png
from gcs.cli.cmd_map import MapSources, build_bundle, format_summary, point_report
from shared.cli import CliError
from shared.geo import LocalFrame
from shared.maps.bundle import MapBundle
from shared.maps.data import data_path

ZYWIEC_BOX = (49.65, 19.13, 49.82, 19.28)
ZYWIEC_ORIGIN = LocalFrame(49.685, 19.19, 0.0)
ZYWIEC_MARGIN_H_M = 200.0
ZYWIEC_MARGIN_V_M = 100.0
DEMO_SPACING_M = 60.0
DEMO_TERRAIN_SEED = 35
DEMO_WIND_SEED = 1


def _run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    if args.srtm_dir is not None and not Path(args.srtm_dir).is_dir():
        raise CliError(f"--srtm-dir {args.srtm_dir} is not a folder")
    sources = MapSources(srtm_dir=args.srtm_dir,
                         synthetic_seed=None if args.srtm_dir is not None else DEMO_TERRAIN_SEED,
                         airspace_geojson=data_path("zywiec_airspace.geojson"),
                         synthetic_wind_seed=DEMO_WIND_SEED)
    print("[1/3] building the Żywiec map bundle "
          f"({'SRTM tiles in ' + str(args.srtm_dir) if args.srtm_dir else f'synthetic terrain, seed {DEMO_TERRAIN_SEED}'})")
    bundle = build_bundle(ZYWIEC_BOX, ZYWIEC_ORIGIN, sources, DEMO_SPACING_M,
                          ZYWIEC_MARGIN_H_M, ZYWIEC_MARGIN_V_M)
    path = bundle.save(out / "zywiec.stmap")
    loaded = MapBundle.load(path)
    if loaded.checksum != bundle.checksum:
        raise CliError(f"{path}: reloaded checksum {loaded.checksum} != {bundle.checksum}")
    print(f"[2/3] saved and verified {path}")
    print(format_summary(loaded.summary()))
    for alt_m in (800.0, 1500.0):          # inside the city NFZ (0-1200 m + 100 m), above it
        probe: dict[str, Any] = point_report(loaded, 49.685, 19.19, alt_m)
        wind = probe["wind_enu_mps"]
        print(f"  probe      Żywiec centre at {alt_m:.0f} m AMSL: terrain {probe['elevation_m']:.0f} m, "
              f"wind E {wind[0]:.1f} N {wind[1]:.1f} m/s, "
              f"{'free' if probe['free'] else 'NOT free (terrain or NFZ + margins)'}")
    png = plot_map_png(loaded, out / "zywiec_map.png",
                       title=f"Żywiec map {loaded.bundle_id}")
    print(f"[3/3] wrote {png}")
    print(f"demo done in {time.perf_counter() - t0:.1f} s; outputs in {out}")
    return 0


def register(subparsers: Any) -> None:
    """Add ``demo``."""
    p = subparsers.add_parser("demo", help="run the end-to-end demonstration (Żywiec)",
                              description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--srtm-dir", type=Path, metavar="DIR",
                   help="folder of SRTM .hgt tiles (default: synthetic terrain)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="output folder")
    p.set_defaults(func=_run)
