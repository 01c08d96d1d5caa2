"""``stratos-gcs map``: build a map bundle from terrain / airspace / wind sources, inspect one,
export one for GIS tools.

    stratos-gcs map build --box S,W,N,E --origin LAT,LON,ALT_AMSL
                          [--dem FILE.tif|.hgt|.hgt.zip ... | --srtm-dir DIR | --synthetic SEED]
                          [--airspace FILE.geojson|.json|.txt ...] [--airspace-skip-outside]
                          [--wind FILE.npz | --wind-grib FILE.grib2 ... --launch-utc TIME
                           | --synthetic-wind SEED]
                          [--pollution LAT,LON,ALT_AMSL[,RATE]]
                          [--spacing M] [--margin-h M] [--margin-v M] -o BUNDLE
    stratos-gcs map info BUNDLE [--at LAT,LON[,ALT_AMSL]] [--t-s S] [--json]
    stratos-gcs map export BUNDLE [--geojson FILE] [--geotiff FILE] [--json]
    stratos-gcs map push BUNDLE --vehicle ID [--connect ENDPOINT] [--key FILE] [--timeout S] [--json]

Terrain: ``--dem`` GeoTIFFs in any CRS or SRTM tiles (several files mosaic, the first wins where
they overlap: `gcs.importers.dem`), else the SRTM tiles of ``--srtm-dir`` or
``$STRATOS_SRTM_DIR``; synthetic terrain only with ``--synthetic SEED`` (and then every summary,
plot title and the bundle's manifest say so). Without any terrain source ``build`` refuses.
Airspace: OpenAir, ED-269 or GeoJSON files (`gcs.importers.airspace`); every zone must reach into
the map box (the error hints at swapped latitude / longitude). Wind: a `WindMap` ``.npz`` file,
GRIB2 forecasts (``--wind-grib``, one or many files / steps, mission time 0 = ``--launch-utc``,
which the bundle records as ``wind_t0_utc``: `gcs.importers.grib`), or a seeded synthetic field
over the terrain grid, 0-8000 m AMSL and 12 h. ``--origin`` needs its altitude (AMSL).

``info --at`` reports the terrain elevation and which source gave it, and with an altitude also
the wind vector (ENU, blowing towards, at ``--t-s``) and its source, the clearance and whether
the point is free in the obstacle map (terrain + airspace with the bundle's margins).
``export`` writes the airspace, box and origin as GeoJSON and the terrain as a GeoTIFF in
EPSG:4326 (resampled from the map grid), both readable by QGIS (`gcs.adapters.map_export`).
``push`` verifies the bundle locally, then sends it to the vehicle over Zenoh in signed, resumable
chunks (`gcs.adapters.uplink.ZenohUplink.push_map`) with a progress bar on stderr; the vehicle
installs it and re-checks the path ahead. Exit 0 when installed, 1 when the vehicle rejects it,
2 for a bad file, a missing key or an unreachable vehicle.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shared.cli import CliError, add_json
from shared.cli.progress import Progress
from shared.cli.values import ALT_AMSL, LAT, LON, coords, lat_lon_box, number, seed
from shared.utc import format_utc, parse_utc

if TYPE_CHECKING:
    from shared.geo import LocalFrame
    from shared.maps.bundle import MapBundle
    from shared.maps.terrain import Box, Terrain

DEFAULT_SPACING_M = 90.0
WIND_TOP_AMSL_M = 8000.0
WIND_WINDOW_S = 43200.0


_lat_lon_alt = coords((LAT, LON, ALT_AMSL), n_min=2)
_pollution = coords((LAT, LON, ALT_AMSL, ("RATE", 0.0, 1.0)), n_min=3)
MAX_SPACING_M = 10_000.0
MAX_MARGIN_M = 10_000.0


def _origin_arg(text: str) -> list[float]:
    """``--origin LAT,LON,ALT_AMSL``: the altitude is required (the map frame's height reference)."""
    vals = _lat_lon_alt(text)
    if len(vals) != 3:
        raise argparse.ArgumentTypeError(
            f"--origin needs its altitude: LAT,LON,ALT_AMSL (the map frame's height reference, "
            f"e.g. the ground at the origin), got {text!r}")
    return vals


def utc_arg(text: str) -> datetime:
    """``--launch-utc`` as an aware UTC datetime (argparse type)."""
    try:
        return parse_utc(text, "--launch-utc")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


@dataclass(frozen=True)
class MapSources:
    """Where each layer of a new bundle comes from (None / empty = absent)."""

    srtm_dir: Path | None = None
    synthetic_seed: int | None = None
    airspace_geojson: Path | None = None
    wind_file: Path | None = None
    synthetic_wind_seed: int | None = None
    dem_files: tuple[Path, ...] = ()
    airspace_files: tuple[Path, ...] = ()
    wind_gribs: tuple[Path, ...] = ()
    launch_utc: datetime | None = None
    airspace_skip_outside: bool = False
    pollution: tuple[float, ...] | None = None           # lat, lon, alt AMSL[, growth per m]


@dataclass
class BuildReport:
    """What `build_bundle` noticed without refusing: skipped features, conversions."""

    warnings: list[str] = field(default_factory=list)


def _sha256(path: Path) -> str:
    import hashlib
    h = hashlib.sha256()
    with Path(path).open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _terrain(box: Box, frame: LocalFrame, sources: MapSources,
             spacing_m: float) -> tuple[Terrain, dict[str, Any]]:
    from shared.maps.terrain import Terrain, hgt_bounds_deg
    given = [n for n, v in (("--dem", sources.dem_files), ("--srtm-dir", sources.srtm_dir),
                            ("--synthetic", sources.synthetic_seed is not None)) if v]
    if len(given) > 1:
        raise CliError(f"give one terrain source, not {' and '.join(given)}")
    if sources.dem_files:
        from gcs.importers.dem import terrain_from_dems
        terrain, dems = terrain_from_dems(list(sources.dem_files), frame, box, spacing_m)
        return terrain, {"files": [dict(d.describe(), sha256=_sha256(d.path)) for d in dems]}
    srtm = sources.srtm_dir
    if srtm is None and sources.synthetic_seed is None and os.environ.get("STRATOS_SRTM_DIR"):
        srtm = Path(os.environ["STRATOS_SRTM_DIR"])
    if srtm is not None:
        terrain = Terrain.from_srtm(srtm, frame, box, spacing_m)
        tiles = [Path(srtm) / name for name in terrain.source.split(":", 1)[1].split(",")]
        files = []
        for t in tiles:
            f = t if t.is_file() else Path(f"{t}.zip")
            files.append({"file": f.name, "kind": "hgt", "crs": "EPSG:4326",
                          "bounds_deg": list(hgt_bounds_deg(t)), "sha256": _sha256(f)})
        return terrain, {"files": files}
    if sources.synthetic_seed is None:
        raise CliError("no terrain source: give --dem FILE (GeoTIFF / .hgt), --srtm-dir DIR (or "
                       "set STRATOS_SRTM_DIR), or --synthetic SEED for the project's synthetic "
                       "terrain (never real ground)")
    terrain = Terrain.synthetic(frame, box, spacing_m, sources.synthetic_seed)
    return terrain, {"synthetic_seed": int(sources.synthetic_seed)}


def build_bundle(box: Box, frame: LocalFrame, sources: MapSources,
                 spacing_m: float = DEFAULT_SPACING_M, margin_h_m: float = 100.0,
                 margin_v_m: float = 100.0, report: BuildReport | None = None,
                 progress: Progress | None = None) -> MapBundle:
    """Assemble a `MapBundle` from the sources (module docstring); ``report`` collects the
    warnings, each layer is a phase of ``progress``. Raises `CliError` / `MapError` naming the
    option, file, feature and field."""
    from shared.maps.bundle import MapBundle
    from shared.maps.terrain import validate_box
    report = report if report is not None else BuildReport()
    phase = progress.phase if progress is not None else (lambda title: None)
    box = validate_box(box, "--box")
    if sum(x is not None and x != () for x in (sources.wind_file, sources.synthetic_wind_seed,
                                               sources.wind_gribs or None)) > 1:
        raise CliError("give one wind source: --wind, --wind-grib or --synthetic-wind")
    if sources.wind_gribs and sources.launch_utc is None:
        raise CliError("--wind-grib needs --launch-utc (the UTC instant of mission time 0)")
    phase(f"terrain at {spacing_m:g} m")
    terrain, terrain_prov = _terrain(box, frame, sources, spacing_m)
    prov: dict[str, Any] = {"synthetic_terrain": terrain.source.startswith("synthetic"),
                            "terrain": dict(terrain_prov, source=terrain.source)}
    airspace = None
    files = list(sources.airspace_files)
    if sources.airspace_geojson is not None:
        files.insert(0, sources.airspace_geojson)
    if files:
        from gcs.importers.airspace import read_airspace_files
        from shared.maps.airspace import Airspace
        phase(f"airspace from {len(files)} file(s)")
        zones, warns = read_airspace_files(files, frame, terrain, margin_h_m,
                                           sources.airspace_skip_outside)
        report.warnings.extend(warns)
        airspace = Airspace(tuple(zones))
        prov["airspace"] = {"files": [{"file": Path(f).name, "sha256": _sha256(Path(f))}
                                      for f in files], "zones": len(zones)}
    wind = None
    wind_t0 = None
    if sources.wind_gribs:
        from gcs.importers.grib import wind_from_gribs
        assert sources.launch_utc is not None
        phase(f"wind from {len(sources.wind_gribs)} GRIB2 file(s)")
        wind, prov["wind"] = wind_from_gribs(list(sources.wind_gribs), frame, box, terrain.bounds_m,
                                             sources.launch_utc,
                                             ground_min_m=float(terrain.elev_m.min()))
        wind_t0 = format_utc(sources.launch_utc)
    elif sources.wind_file is not None or sources.synthetic_wind_seed is not None:
        from shared.maps.wind import WindMap
        phase("wind from " + (str(sources.wind_file) if sources.wind_file is not None
                              else f"synthetic seed {sources.synthetic_wind_seed}"))
        if sources.wind_file is not None:
            wind = WindMap.load(sources.wind_file)
            prov["wind"] = {"files": [{"file": sources.wind_file.name,
                                       "sha256": _sha256(sources.wind_file)}], "kind": "npz"}
        else:
            x0, x1, y0, y1 = terrain.bounds_m
            ground = float(terrain.elev_m.min())
            wind = WindMap.synthetic((x0, x1), (y0, y1), (0.0, WIND_TOP_AMSL_M),
                                     (0.0, WIND_WINDOW_S), seed=int(sources.synthetic_wind_seed or 0),
                                     ground_amsl_m=ground)
            prov["wind"] = {"synthetic_seed": int(sources.synthetic_wind_seed or 0)}
        if sources.launch_utc is not None:
            wind_t0 = format_utc(sources.launch_utc)
    elif sources.launch_utc is not None:
        wind_t0 = format_utc(sources.launch_utc)
    pollution = None
    if sources.pollution is not None:
        from shared.maps.measurement import TAB_5_6_GROWTH_PER_M, PollutionModel
        lat, lon, alt, *rate = sources.pollution
        pollution = PollutionModel(frame.map_from_lla(lat, lon, alt)[0],
                                   rate[0] if rate else TAB_5_6_GROWTH_PER_M)
    return MapBundle(frame=frame, box=box, terrain=terrain, airspace=airspace, wind=wind,
                     pollution=pollution, spacing_m=spacing_m, margin_h_m=margin_h_m,
                     margin_v_m=margin_v_m, wind_t0_utc=wind_t0, provenance=prov)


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
    if summary.get("synthetic_terrain"):
        lines.append("  WARNING    SYNTHETIC TERRAIN: not real ground, do not fly this map")
    if summary.get("wind_t0_utc"):
        lines.append(f"  time       wind t = 0 s is {summary['wind_t0_utc']}")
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
            zones = ", ".join(f"{z['id']} [{_limits_text(z)}]" for z in info["zones"])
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


def _limits_text(z: dict[str, Any]) -> str:
    lo = f"{z['floor_m']:g}" if z.get("floor_agl_m") is None else f"{z['floor_agl_m']:g} AGL"
    hi = f"{z['ceiling_m']:g}" if z.get("ceiling_agl_m") is None else f"{z['ceiling_agl_m']:g} AGL"
    return f"{lo}..{hi} m"


def _source_at(records: Any, lat_deg: float, lon_deg: float) -> str | None:
    """The first provenance file record whose WGS84 bounds hold the point (the mosaic order)."""
    for r in records or ():
        b = r.get("bounds_deg")
        if b and b[0] <= lat_deg <= b[2] and b[1] <= lon_deg <= b[3]:
            return str(r.get("file"))
    return None


def point_report(bundle: MapBundle, lat_deg: float, lon_deg: float, alt_amsl_m: float | None,
                 t_s: float = 0.0) -> dict[str, Any]:
    """Terrain elevation and its source (and with an altitude: wind and its source, clearance,
    free) at a geodetic point."""
    alt = bundle.frame.alt0_m if alt_amsl_m is None else alt_amsl_m
    pos = bundle.frame.map_from_lla(lat_deg, lon_deg, alt)
    elev = float(bundle.terrain.elevation_m(pos[:, 0], pos[:, 1])[0])
    prov = bundle.provenance or {}
    terrain_prov = prov.get("terrain", {})
    terrain_src = _source_at(terrain_prov.get("files"), lat_deg, lon_deg) or bundle.terrain.source
    if bundle.synthetic_terrain:
        terrain_src = f"SYNTHETIC ({bundle.terrain.source})"
    out: dict[str, Any] = {"lat_deg": lat_deg, "lon_deg": lon_deg,
                           "x_m": float(pos[0, 0]), "y_m": float(pos[0, 1]),
                           "elevation_m": None if math.isnan(elev) else elev,
                           "terrain_source": None if math.isnan(elev) else terrain_src,
                           "synthetic_terrain": bundle.synthetic_terrain}
    if alt_amsl_m is None:
        return out
    out["alt_amsl_m"] = alt
    out["clearance_m"] = None if math.isnan(elev) else alt - elev
    if bundle.wind is not None:
        out["wind_enu_mps"] = [float(v) for v in bundle.wind.wind_enu_mps_at(pos, t_s)[0]]
        out["t_s"] = t_s
        out["wind_source"] = bundle.wind.source
        if bundle.wind_t0_utc is not None:
            from datetime import timedelta
            out["utc"] = format_utc(bundle.wind_t0() + timedelta(seconds=t_s))
    else:
        out["wind_enu_mps"] = None
        out["wind_source"] = None
    out["free"] = bool(bundle.obstacle_map().is_free(pos)[0])
    return out


def _cmd_build(args: argparse.Namespace) -> int:
    from shared.geo import LocalFrame
    lat, lon, alt = args.origin
    frame = LocalFrame(lat, lon, alt)
    sources = MapSources(srtm_dir=args.srtm_dir, synthetic_seed=args.synthetic,
                         wind_file=args.wind, synthetic_wind_seed=args.synthetic_wind,
                         dem_files=tuple(args.dem or ()), airspace_files=tuple(args.airspace or ()),
                         wind_gribs=tuple(args.wind_grib or ()), launch_utc=args.launch_utc,
                         airspace_skip_outside=args.airspace_skip_outside,
                         pollution=None if args.pollution is None else tuple(args.pollution))
    report = BuildReport()
    with Progress() as progress:
        bundle = build_bundle(args.box, frame, sources, args.spacing, args.margin_h, args.margin_v,
                              report, progress=progress)
        for w in report.warnings:
            progress.line(f"warning: {w}")
        progress.phase(f"saving {args.output}")
        path = bundle.save(args.output)
    if args.json:
        print(json.dumps({**bundle.summary(), "warnings": report.warnings,
                          "files": {"bundle": str(path)}}, sort_keys=True))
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
            doc.update({k: point[k] for k in ("elevation_m", "clearance_m", "wind_enu_mps", "free",
                                              "terrain_source", "wind_source")
                        if k in point})
        print(json.dumps(doc, indent=1, sort_keys=True))
        return 0
    print(format_summary(summary))
    if point is not None:
        elev = point["elevation_m"]
        line = (f"at {point['lat_deg']:.6f} N {point['lon_deg']:.6f} E "
                f"(x {point['x_m']:.0f} m, y {point['y_m']:.0f} m): terrain "
                + ("outside the map" if elev is None
                   else f"{elev:.1f} m AMSL from {point['terrain_source']}"))
        if "free" in point:
            wind = point["wind_enu_mps"]
            wtxt = "no wind layer" if wind is None else \
                "wind E {:.2f} N {:.2f} U {:.2f} m/s".format(*wind) + f" ({point['wind_source']})"
            line += (f"; at {point['alt_amsl_m']:.1f} m AMSL: {wtxt}, "
                     f"{'FREE' if point['free'] else 'NOT FREE'}")
        print(line)
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from gcs.adapters.map_export import write_bundle_geojson, write_bundle_geotiff
    from shared.maps.bundle import MapBundle
    if args.geojson is None and args.geotiff is None:
        raise CliError("map export: give --geojson FILE and/or --geotiff FILE", "--geojson")
    bundle = MapBundle.load(args.bundle)
    files: dict[str, str] = {}
    if args.geojson is not None:
        files["geojson"] = str(write_bundle_geojson(bundle, args.geojson))
    if args.geotiff is not None:
        files["geotiff"] = str(write_bundle_geotiff(bundle, args.geotiff))
    if args.json:
        print(json.dumps({"bundle_id": bundle.bundle_id, "files": files}, sort_keys=True))
    else:
        print("wrote:\n" + "\n".join(f"  {kind:<7} {path}" for kind, path in files.items()))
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
    """Add ``map build``, ``map info``, ``map export`` and ``map push``."""
    p = subparsers.add_parser("map", help="build or inspect a map bundle",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="map_command", metavar="SUBCOMMAND")
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])

    b = sub.add_parser("build", help="build a map bundle file", formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="examples:\n  stratos-gcs map build --box 49.65,19.13,49.82,19.28 --origin 49.685,19.19,347 "
                              "--dem ../shared/data/dem/zywiec_srtm3_epsg4326.tif --airspace zones.txt "
                              "--wind-grib gfs.grib2 --launch-utc 2011-01-15T12:00Z -o zywiec.stmap\n"
                              "  stratos-gcs map build --box 46.80,9.80,46.835,9.855 --origin 46.8175,9.8275,1560 "
                              "--dem ../shared/data/dem/davosdorf.tif --spacing 10 -o davos.stmap\n"
                              "  stratos-gcs map build --box 49.65,19.13,49.82,19.28 --origin 49.685,19.19,0 "
                              "--synthetic 35 --synthetic-wind 3 -o synthetic.stmap")
    b.add_argument("--box", type=lat_lon_box, required=True, metavar="S,W,N,E",
                   help="lat/lon box in degrees (S < N, W < E)")
    b.add_argument("--origin", type=_origin_arg, required=True, metavar="LAT,LON,ALT_AMSL",
                   help="map origin (deg, deg, m AMSL; the altitude is required)")
    terr = b.add_mutually_exclusive_group()
    terr.add_argument("--dem", type=Path, action="append", metavar="FILE",
                      help="terrain from a GeoTIFF (any CRS) or SRTM .hgt/.hgt.zip; repeat to "
                           "mosaic (the first file wins where they overlap)")
    terr.add_argument("--srtm-dir", type=Path, metavar="DIR",
                      help="folder of SRTM .hgt/.hgt.zip tiles (default $STRATOS_SRTM_DIR)")
    terr.add_argument("--synthetic", type=seed(), metavar="SEED",
                      help="the project's synthetic terrain of this seed (not real ground)")
    b.add_argument("--airspace", type=Path, action="append", metavar="FILE",
                   help="no-fly zones: OpenAir (.txt/.openair), ED-269 (.json) or GeoJSON "
                        "(.geojson/.json); repeatable")
    b.add_argument("--airspace-skip-outside", action="store_true",
                   help="drop zones outside the box (a national file) instead of refusing them")
    wnd = b.add_mutually_exclusive_group()
    wnd.add_argument("--wind", type=Path, metavar="FILE.npz", help="WindMap .npz file")
    wnd.add_argument("--wind-grib", type=Path, action="append", metavar="FILE.grib2",
                     help="GRIB2 forecast (u, v, gh on pressure levels); repeat for more steps")
    wnd.add_argument("--synthetic-wind", type=seed(), metavar="SEED", help="synthetic wind seed")
    b.add_argument("--launch-utc", type=utc_arg, metavar="TIME",
                   help="UTC instant of mission time 0, e.g. 2011-01-15T12:00Z (required with "
                        "--wind-grib; recorded in the bundle)")
    b.add_argument("--pollution", type=_pollution, metavar="LAT,LON,ALT_AMSL[,RATE]",
                   help="explicit pollution model, eq. (3.14): the peak and the cost growth per "
                        "metre (default 0.005, Tab. 5.6)")
    b.add_argument("--spacing", type=number(lo=1.0, hi=MAX_SPACING_M), default=DEFAULT_SPACING_M,
                   metavar="M", help=f"terrain grid spacing in metres (default {DEFAULT_SPACING_M:g})")
    b.add_argument("--margin-h", type=number(lo=0.0, hi=MAX_MARGIN_M), default=100.0, metavar="M",
                   help="horizontal safety margin (default 100 m)")
    b.add_argument("--margin-v", type=number(lo=0.0, hi=MAX_MARGIN_M), default=100.0, metavar="M",
                   help="vertical safety margin (default 100 m)")
    b.add_argument("-o", "--output", type=Path, required=True, metavar="BUNDLE",
                   help="output bundle file")
    add_json(b, "the bundle's summary, the warnings and the file written")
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

    x = sub.add_parser("export", help="write a bundle as GeoJSON / GeoTIFF for QGIS",
                       formatter_class=argparse.RawDescriptionHelpFormatter,
                       epilog="example:\n  stratos-gcs map export zywiec.stmap --geojson zywiec.geojson "
                              "--geotiff zywiec.tif")
    x.add_argument("bundle", type=Path, metavar="BUNDLE")
    x.add_argument("--geojson", type=Path, metavar="FILE",
                   help="no-fly zones (floor/ceiling/refs), map box and origin as GeoJSON")
    x.add_argument("--geotiff", type=Path, metavar="FILE",
                   help="terrain elevation as a GeoTIFF in EPSG:4326")
    add_json(x, "the files written")
    x.set_defaults(func=_cmd_export)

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


__all__ = ["BuildReport", "MapSources", "build_bundle", "format_summary", "point_report",
           "register", "utc_arg"]
