"""``stratos-gcs map``: build a map bundle from terrain / airspace / wind sources, inspect one.

    stratos-gcs map build --box S,W,N,E --origin LAT,LON,ALT [--srtm-dir DIR | --synthetic SEED]
                          [--airspace FILE.geojson] [--wind FILE.npz | --synthetic-wind SEED]
                          [--spacing M] [--margin-h M] [--margin-v M] -o BUNDLE
    stratos-gcs map info BUNDLE [--at LAT,LON[,ALT_AMSL]] [--t-s S] [--json]
    stratos-gcs map push BUNDLE --vehicle ID [--connect ENDPOINT] [--key FILE] [--timeout S] [--json]

Without ``--srtm-dir`` or ``--synthetic`` the terrain is the synthetic world of seed 1 (the
embedded default). ``--wind`` reads a `WindMap` ``.npz`` file (`shared.maps.wind`);
``--synthetic-wind`` makes a seeded forecast-like field over the terrain grid, 0-8000 m AMSL and
12 h. ``info --at`` reports the terrain elevation, and with an altitude also the wind vector (ENU,
blowing towards, at ``--t-s``), the clearance and whether the point is free in the obstacle map
(terrain + airspace with the bundle's margins).
``push`` verifies the bundle locally, then sends it to the vehicle over Zenoh in signed, resumable
chunks (`gcs.adapters.uplink.ZenohUplink.push_map`) with a progress bar on stderr; the vehicle
installs it and re-checks the path ahead. Exit 0 when installed, 1 when the vehicle rejects it,
2 for a bad file or a missing key, 3 for an unreachable vehicle or no reply in time.

``build`` shows its phases (terrain, airspace, wind, saving) on stderr and lists the file it
wrote; ``build --json`` prints the bundle's summary (as ``info --json``) with ``"files"``.
Negative coordinates need no ``=``: ``--box -60.5,-70,-59.5,-68``.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shared.cli import CliError, add_json
from shared.cli.progress import Progress
from shared.cli.values import ALT_AMSL, LAT, LON, coords, lat_lon_box, number, seed

if TYPE_CHECKING:
    from shared.geo import LocalFrame
    from shared.maps.bundle import MapBundle
    from shared.maps.terrain import Box

DEFAULT_SPACING_M = 90.0
WIND_TOP_AMSL_M = 8000.0
WIND_WINDOW_S = 43200.0


_lat_lon_alt = coords((LAT, LON, ALT_AMSL), n_min=2)
MAX_SPACING_M = 10_000.0
MAX_MARGIN_M = 10_000.0


@dataclass(frozen=True)
class MapSources:
    """Where each layer of a new bundle comes from (None = absent / default)."""

    srtm_dir: Path | None = None
    synthetic_seed: int | None = None
    airspace_geojson: Path | None = None
    wind_file: Path | None = None
    synthetic_wind_seed: int | None = None


def build_bundle(box: Box, frame: LocalFrame, sources: MapSources,
                 spacing_m: float = DEFAULT_SPACING_M, margin_h_m: float = 100.0,
                 margin_v_m: float = 100.0, progress: Progress | None = None) -> MapBundle:
    """Assemble a `MapBundle` from the sources (synthetic terrain seed 1 when none is given);
    each layer is a phase of ``progress``."""
    from shared.maps.bundle import MapBundle
    from shared.maps.terrain import Terrain, validate_box
    phase = progress.phase if progress is not None else (lambda title: None)
    box = validate_box(box, "--box")
    if sources.srtm_dir is not None and sources.synthetic_seed is not None:
        raise CliError("give either --srtm-dir or --synthetic, not both")
    if sources.wind_file is not None and sources.synthetic_wind_seed is not None:
        raise CliError("give either --wind or --synthetic-wind, not both")
    phase(f"terrain at {spacing_m:g} m from "
          + (f"SRTM tiles in {sources.srtm_dir}" if sources.srtm_dir is not None else "synthetic seed "
             f"{1 if sources.synthetic_seed is None else sources.synthetic_seed}"))
    if sources.srtm_dir is not None:
        terrain = Terrain.from_srtm(sources.srtm_dir, frame, box, spacing_m)
    else:
        seed = 1 if sources.synthetic_seed is None else sources.synthetic_seed
        terrain = Terrain.synthetic(frame, box, spacing_m, seed)
    airspace = None
    if sources.airspace_geojson is not None:
        from shared.maps.airspace import Airspace
        phase(f"airspace from {sources.airspace_geojson}")
        airspace = Airspace.from_geojson(sources.airspace_geojson, frame)
    wind = None
    if sources.wind_file is not None or sources.synthetic_wind_seed is not None:
        from shared.maps.wind import WindMap
        phase("wind from " + (str(sources.wind_file) if sources.wind_file is not None
                              else f"synthetic seed {sources.synthetic_wind_seed}"))
        if sources.wind_file is not None:
            wind = WindMap.load(sources.wind_file)
        else:
            x0, x1, y0, y1 = terrain.bounds_m
            ground = float(terrain.elev_m.min())
            wind = WindMap.synthetic((x0, x1), (y0, y1), (0.0, WIND_TOP_AMSL_M),
                                     (0.0, WIND_WINDOW_S), seed=int(sources.synthetic_wind_seed or 0),
                                     ground_amsl_m=ground)
    return MapBundle(frame=frame, box=box, terrain=terrain, airspace=airspace, wind=wind,
                     spacing_m=spacing_m, margin_h_m=margin_h_m, margin_v_m=margin_v_m)


def format_summary(summary: dict[str, Any]) -> str:
    """Human-readable lines for a `MapBundle.summary()` dict."""
    o = summary["origin"]
    s, w, n, e = summary["box_deg"]
    lines = [f"map bundle {summary['bundle_id']}  ({summary['format']} v{summary['version']}, "
             f"{summary['size_bytes'] / 1e6:.2f} MB payload)",
             f"  checksum   sha256:{summary['checksum']}",
             f"  origin     {o['lat0_deg']:.6f} N, {o['lon0_deg']:.6f} E, {o['alt0_m']:.1f} m",
             f"  box        S {s} W {w} N {n} E {e} (deg)",
             f"  margins    horizontal {summary['margin_h_m']:g} m, vertical {summary['margin_v_m']:g} m"]
    t = summary["layers"]["terrain"]
    x0, x1, y0, y1 = t["bounds_m"]
    lines.append(f"  terrain    {t['shape_ny_nx'][1]} x {t['shape_ny_nx'][0]} nodes at "
                 f"{t['spacing_m'][0]:g} m, x {x0:.0f}..{x1:.0f} m, y {y0:.0f}..{y1:.0f} m, "
                 f"elevation {t['elev_min_m']:.0f}..{t['elev_max_m']:.0f} m ({t['source']}, "
                 f"{t['voids_filled']} voids filled)")
    for name in ("airspace", "wind", "pollution"):
        info = summary["layers"].get(name)
        if info is None:
            lines.append(f"  {name:<10} -")
            continue
        if "zones" in info:
            zones = ", ".join(f"{z['id']} [{z['floor_m']:g}..{z['ceiling_m']:g} m]"
                              for z in info["zones"])
            lines.append(f"  {name:<10} {len(info['zones'])} zone(s): {zones or '-'}")
        elif name == "wind" and "shape" in info:
            nx, ny, nz, nt = info["shape"]
            z0, z1 = info.get("z_m_range", [0.0, 0.0])
            t0, t1 = info.get("t_s_range", [0.0, 0.0])
            lines.append(f"  {name:<10} {info['class']} {nx}x{ny}x{nz}x{nt} nodes (x, y, z, t), "
                         f"z {z0:.0f}..{z1:.0f} m AMSL, t {t0:.0f}..{t1:.0f} s "
                         f"({info.get('source', '?')})")
        else:
            sizes = ", ".join(f"{k} {'x'.join(map(str, v)) or 'scalar'}"
                              for k, v in info["arrays"].items() if v)
            lines.append(f"  {name:<10} {info['class']}: {sizes or 'scalars'}"
                         + (f" ({info['source']})" if "source" in info else ""))
    return "\n".join(lines)


def point_report(bundle: MapBundle, lat_deg: float, lon_deg: float, alt_amsl_m: float | None,
                 t_s: float = 0.0) -> dict[str, Any]:
    """Terrain elevation (and with an altitude: wind, clearance, free) at a geodetic point."""
    alt = 0.0 if alt_amsl_m is None else alt_amsl_m
    pos = bundle.frame.map_from_lla(lat_deg, lon_deg, alt)
    elev = float(bundle.terrain.elevation_m(pos[:, 0], pos[:, 1])[0])
    out: dict[str, Any] = {"lat_deg": lat_deg, "lon_deg": lon_deg,
                           "x_m": float(pos[0, 0]), "y_m": float(pos[0, 1]),
                           "elevation_m": None if math.isnan(elev) else elev}
    if alt_amsl_m is None:
        return out
    out["alt_amsl_m"] = alt
    out["clearance_m"] = None if math.isnan(elev) else alt - elev
    if bundle.wind is not None:
        out["wind_enu_mps"] = [float(v) for v in bundle.wind.wind_enu_mps_at(pos, t_s)[0]]
        out["t_s"] = t_s
    else:
        out["wind_enu_mps"] = None
    out["free"] = bool(bundle.obstacle_map().is_free(pos)[0])
    return out


def _cmd_build(args: argparse.Namespace) -> int:
    from shared.geo import LocalFrame
    origin = args.origin
    frame = LocalFrame(origin[0], origin[1], origin[2] if len(origin) > 2 else 0.0)
    sources = MapSources(srtm_dir=args.srtm_dir, synthetic_seed=args.synthetic,
                         airspace_geojson=args.airspace, wind_file=args.wind,
                         synthetic_wind_seed=args.synthetic_wind)
    with Progress() as progress:
        bundle = build_bundle(args.box, frame, sources, args.spacing, args.margin_h, args.margin_v,
                              progress=progress)
        progress.phase(f"saving {args.output}")
        path = bundle.save(args.output)
    if args.json:
        print(json.dumps({**bundle.summary(), "files": {"bundle": str(path)}}, sort_keys=True))
        return 0
    print(format_summary(bundle.summary()))
    print(f"wrote:\n  bundle {path}")
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    from shared.maps.bundle import MapBundle
    bundle = MapBundle.load(args.bundle)
    summary = bundle.summary()
    point = None
    if args.at is not None:
        alt = args.at[2] if len(args.at) > 2 else None
        point = point_report(bundle, args.at[0], args.at[1], alt, args.t_s)
    if args.json:
        doc = dict(summary)
        if point is not None:
            doc["point"] = point
            doc.update({k: point[k] for k in ("elevation_m", "clearance_m", "wind_enu_mps", "free")
                        if k in point})
        print(json.dumps(doc, indent=1, sort_keys=True))
        return 0
    print(format_summary(summary))
    if point is not None:
        elev = point["elevation_m"]
        line = (f"at {point['lat_deg']:.6f} N {point['lon_deg']:.6f} E "
                f"(x {point['x_m']:.0f} m, y {point['y_m']:.0f} m): terrain "
                + ("outside the map" if elev is None else f"{elev:.1f} m AMSL"))
        if "free" in point:
            wind = point["wind_enu_mps"]
            wtxt = "no wind layer" if wind is None else \
                "wind E {:.2f} N {:.2f} U {:.2f} m/s".format(*wind)
            line += (f"; at {point['alt_amsl_m']:.1f} m AMSL: {wtxt}, "
                     f"{'FREE' if point['free'] else 'NOT FREE'}")
        print(line)
    return 0


def _cmd_push(args: argparse.Namespace) -> int:
    from gcs.cli.cmd_vehicle import open_uplink, report, unreachable
    from shared.maps import MapBundle, MapError
    try:
        bundle = MapBundle.load(args.bundle)       # never send a file the vehicle would reject
    except (MapError, OSError) as exc:
        raise CliError(f"map bundle {args.bundle}: {exc}", "BUNDLE") from None
    with open_uplink(args) as uplink, unreachable(), Progress() as progress:
        progress.phase(f"pushing map {bundle.bundle_id} to {args.vehicle}",
                       total=round(Path(args.bundle).stat().st_size / 1e6, 2), unit="MB")
        reply = uplink.push_map(args.bundle, bundle_id=bundle.bundle_id,
                                progress=lambda sent, total: progress.update(sent / 1e6, total / 1e6))
    return report(reply, f"map {bundle.bundle_id}", args.json)


def register(subparsers: Any) -> None:
    """Add ``map build``, ``map info`` and ``map push``."""
    p = subparsers.add_parser("map", help="build or inspect a map bundle",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="map_command", metavar="SUBCOMMAND")
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])

    b = sub.add_parser("build", help="build a map bundle file", formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="examples:\n  stratos-gcs map build --box 49.65,19.13,49.82,19.28 --origin 49.685,19.19,0 "
                              "--synthetic 35 --synthetic-wind 3 -o zywiec.stmap\n"
                              "  stratos-gcs map build --box 49.65,19.13,49.82,19.28 --origin 49.685,19.19,0 "
                              "--srtm-dir ../shared/data/srtm --airspace zones.geojson --spacing 60 -o zywiec.stmap")
    b.add_argument("--box", type=lat_lon_box, required=True, metavar="S,W,N,E",
                   help="lat/lon box in degrees (S < N, W < E)")
    b.add_argument("--origin", type=_lat_lon_alt, required=True, metavar="LAT,LON,ALT",
                   help="map origin (deg, deg, m AMSL)")
    terr = b.add_mutually_exclusive_group()
    terr.add_argument("--srtm-dir", type=Path, metavar="DIR", help="folder of SRTM .hgt tiles")
    terr.add_argument("--synthetic", type=seed(), metavar="SEED",
                      help="synthetic terrain seed (default 1 when no --srtm-dir)")
    b.add_argument("--airspace", type=Path, metavar="FILE.geojson", help="no-fly zones")
    wnd = b.add_mutually_exclusive_group()
    wnd.add_argument("--wind", type=Path, metavar="FILE.npz", help="WindMap .npz file")
    wnd.add_argument("--synthetic-wind", type=seed(), metavar="SEED", help="synthetic wind seed")
    b.add_argument("--spacing", type=number(lo=1.0, hi=MAX_SPACING_M), default=DEFAULT_SPACING_M,
                   metavar="M", help=f"terrain grid spacing in metres (default {DEFAULT_SPACING_M:g})")
    b.add_argument("--margin-h", type=number(lo=0.0, hi=MAX_MARGIN_M), default=100.0, metavar="M",
                   help="horizontal safety margin (default 100 m)")
    b.add_argument("--margin-v", type=number(lo=0.0, hi=MAX_MARGIN_M), default=100.0, metavar="M",
                   help="vertical safety margin (default 100 m)")
    b.add_argument("-o", "--output", type=Path, required=True, metavar="BUNDLE",
                   help="output bundle file")
    add_json(b, "the bundle's summary and the file written")
    b.set_defaults(func=_cmd_build)

    i = sub.add_parser("info", help="describe a bundle, optionally query a point", formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="example:\n  stratos-gcs map info zywiec.stmap --at 49.685,19.19,1500 --json")
    i.add_argument("bundle", type=Path, metavar="BUNDLE")
    i.add_argument("--at", type=_lat_lon_alt, metavar="LAT,LON[,ALT_AMSL]",
                   help="report terrain elevation (and with ALT: wind and free) at this point")
    i.add_argument("--t-s", type=number(lo=-1e9, hi=1e9), default=0.0, metavar="S",
                   help="mission time of the wind query (default 0)")
    add_json(i, "the bundle's summary (and the point)")
    i.set_defaults(func=_cmd_info)

    from gcs.cli.cmd_vehicle import add_vehicle_args
    u = sub.add_parser("push", help="send a map bundle to the vehicle (resumable, signed)",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       description="Send a map bundle to the vehicle in signed 1 MiB chunks; an "
                                   "interrupted push resumes where the vehicle stopped.",
                       epilog="example:\n  stratos-gcs map push zywiec.stmap --vehicle ts1 "
                              "--connect tcp/127.0.0.1:7501")
    u.add_argument("bundle", type=Path, metavar="BUNDLE")
    add_vehicle_args(u)
    u.set_defaults(func=_cmd_push)


__all__ = ["MapSources", "build_bundle", "format_summary", "point_report", "register"]
