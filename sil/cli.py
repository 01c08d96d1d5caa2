"""`stratos-sil`: run the SIL autopilot as a process.

    stratos-sil (--connect udpout:HOST:PORT | --listen udpin:HOST:PORT)
                --home LAT,LON,ALT_AMSL --start LAT,LON,ALT_AMSL,HEADING_DEG
                [--map BUNDLE] [--speed X] [--rate HZ] [--packet-loss P] [--burst-prob P
                --burst-len N] [--latency-ms MS] [--seed N] [--fault KIND[=V]@T_SIM_S ...]
                [--param NAME=VALUE ...] [--dataman FILE] [--events FILE]
                [--log FILE.csv|FILE.npz]

Once the socket is bound it prints one line to stdout and flushes it::

    READY {"local": "127.0.0.1:40123", "link": "udpout:127.0.0.1:14540", "sysid": 1, ...}

Control channel: lines on stdin apply faults at once (``cut``, ``restore``, ``loss 0.2``,
``burst 20``, ``latency 0.3``, ``freeze``, ``unfreeze``, ``gps-loss``, ``gps-restore``,
``drop-final-ack``, ``datalink-loss``, ``datalink-restore``, ``geofence-breach``,
``geofence-clear``, ``battery-drain 20``, ``drop-item-reached``, ``item-reached-restore``) and ``status`` prints ``STATUS {json}``; ``quit`` stops. SIGTERM / SIGINT stop cleanly with exit
code 0 after printing ``STOPPED {json}``. Bad arguments: a message naming the option, exit 2.
"""

from __future__ import annotations

import argparse
import json
import math
import select
import signal
import sys
import threading
from typing import Any

from shared.sil.config import FAULT_KINDS, ScheduledFault, SilConfig
from shared.sil.errors import SilError
from shared.sil.faults import LinkFaults
from shared.sil.params import NAMES, parse_assignment


def _floats(text: str, n: int, option: str) -> list[float]:
    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise SilError(f"{option} must be {n} comma-separated numbers, got {text!r}") from None
    if len(values) != n:
        raise SilError(f"{option} must be {n} comma-separated numbers, got {text!r}")
    return values


def build_parser() -> argparse.ArgumentParser:
    from shared.cli import ValuesParser, version
    p = ValuesParser(prog="stratos-sil", description=(       # --home -33.9,151.2,10 is a value
        "PX4-compatible MAVLink 2 fixed-wing SIL autopilot (Twin Stratos, shared.flight plant)."))
    p.add_argument("--version", action="version", version=f"stratos-sil {version()}")
    link = p.add_mutually_exclusive_group(required=True)
    link.add_argument("--connect", metavar="udpout:HOST:PORT",
                      help="send to a listening ground station / MAVSDK (udpin://)")
    link.add_argument("--listen", metavar="udpin:HOST:PORT", help="bind and reply to the sender")
    p.add_argument("--gcs-link", metavar="udpout:HOST:PORT",
                   help="a second MAVLink link for a ground station (PX4 SITL's GCS link, e.g. "
                        "QGroundControl on udpin://0.0.0.0:14550); the two links forward to each "
                        "other as PX4's do")
    p.add_argument("--no-forwarding", action="store_true",
                   help="do not forward messages between the links (PX4 without -f)")
    p.add_argument("--home", required=True, metavar="LAT,LON,ALT_AMSL")
    p.add_argument("--start", required=True, metavar="LAT,LON,ALT_AMSL,HEADING_DEG",
                   help="initial airborne pose (armed, AUTO.LOITER)")
    p.add_argument("--map", metavar="BUNDLE", help="map bundle (terrain for crashes, wind)")
    p.add_argument("--speed", type=float, default=1.0, help="simulation speed factor (1-100)")
    p.add_argument("--rate", type=float, default=10.0,
                   help="fast telemetry rate, Hz of simulation time (default 10)")
    p.add_argument("--max-wall-rate", type=float, default=50.0,
                   help="cap per stream in Hz of wall time (0: none; default 50)")
    p.add_argument("--packet-loss", type=float, default=0.0, metavar="P",
                   help="random loss probability, both ways")
    p.add_argument("--burst-prob", type=float, default=0.0, metavar="P",
                   help="probability per packet that a loss burst starts")
    p.add_argument("--burst-len", type=int, default=0, metavar="N", help="packets per burst")
    p.add_argument("--latency-ms", type=float, default=0.0, help="added one-way latency")
    p.add_argument("--seed", type=int, default=0, help="seed of the loss RNG")
    p.add_argument("--fault", action="append", default=[], metavar="KIND[=VALUE]@T_SIM_S",
                   help=f"scheduled fault, kinds {', '.join(FAULT_KINDS)}; repeatable")
    p.add_argument("--events", metavar="FILE", help="JSON-lines event record")
    p.add_argument("--log", metavar="FILE", help="trajectory log, .csv or .npz")
    p.add_argument("--log-rate", type=float, default=1.0, help="trajectory rows per sim second")
    p.add_argument("--battery-wh", type=float, default=600.0, help="battery capacity (Wh)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help=f"PX4 parameter at start (e.g. NAV_DLL_ACT=2); repeatable; one of "
                        f"{', '.join(NAMES)}")
    p.add_argument("--dataman", metavar="FILE",
                   help="PX4 dataman file: missions kept across a restart (read at start if it "
                        "exists, written on change)")
    p.add_argument("--park", action="store_true",
                   help="hold the aircraft still at --start until a mission is started (the flight "
                        "then begins exactly at the start pose)")
    p.add_argument("--sysid", type=int, default=1)
    return p


def config_from_args(args: argparse.Namespace) -> SilConfig:
    home = _floats(args.home, 3, "--home")
    start = _floats(args.start, 4, "--start")
    link = args.connect if args.connect is not None else args.listen
    return SilConfig(
        link=link, home_lat_deg=home[0], home_lon_deg=home[1], home_alt_amsl_m=home[2],
        start_lat_deg=start[0], start_lon_deg=start[1], start_alt_amsl_m=start[2],
        start_heading_deg=start[3], speed=args.speed, telemetry_rate_hz=args.rate,
        max_wall_rate_hz=args.max_wall_rate, map_path=args.map,
        faults=LinkFaults(loss=args.packet_loss, burst_prob=args.burst_prob,
                          burst_len=args.burst_len, latency_s=args.latency_ms / 1000.0),
        seed=args.seed, scheduled_faults=tuple(ScheduledFault.parse(f) for f in args.fault),
        events_path=args.events, log_path=args.log, log_rate_hz=args.log_rate,
        battery_capacity_wh=args.battery_wh, sysid=args.sysid, park_until_mission=args.park,
        params=tuple(parse_assignment(a) for a in args.param), dataman_path=args.dataman,
        gcs_link=args.gcs_link, forwarding=not args.no_forwarding)


def _status(sil: Any) -> dict[str, Any]:
    s = sil.snapshot
    return {"t_sim_s": round(sil.t_sim_s, 3), "mode": sil.mode, "crashed": sil.crashed,
            "realtime_factor": round(sil.realtime_factor, 2),
            "lat_deg": s.lat_deg if s else None, "lon_deg": s.lon_deg if s else None,
            "alt_amsl_m": round(s.alt_amsl_m, 2) if s else None,
            "heading_deg": round(math.degrees(s.course_rad) % 360.0, 2) if s else None,
            "link": sil.link_stats,
            "error": repr(sil.error) if sil.error else None}


def _control(sil: Any, line: str) -> bool:
    """Apply one stdin control line; False to stop."""
    words = line.replace("=", " ").split()
    if not words:
        return True
    if words[0] in ("quit", "exit", "stop"):
        return False
    if words[0] == "status":
        print("STATUS " + json.dumps(_status(sil)), flush=True)
        return True
    try:
        value = float(words[1]) if len(words) > 1 else None
        sil.apply_fault(words[0], value)
    except (SilError, ValueError) as exc:
        print(f"ERROR {exc}", file=sys.stderr, flush=True)
    return True


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        config = config_from_args(args)
        from sil.runner import SilAutopilot
        sil = SilAutopilot(config).start()
    except SilError as exc:
        parser.exit(2, f"stratos-sil: error: {exc}\n")
    stop = threading.Event()

    def on_signal(signum: int, _frame: Any) -> None:
        stop.set()

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    host, port = sil.local_address
    gcs = sil.gcs_local_address
    print("READY " + json.dumps({"local": f"{host}:{port}", "link": config.link,
                                 "gcs_local": f"{gcs[0]}:{gcs[1]}" if gcs else None,
                                 "gcs_link": config.gcs_link,
                                 "sysid": config.sysid, "compid": config.compid,
                                 "speed": config.speed}), flush=True)
    stdin_open = sys.stdin is not None and not sys.stdin.closed
    try:
        while not stop.is_set():
            if sil.error is not None:
                print(f"ERROR SIL loop failed: {sil.error!r}", file=sys.stderr, flush=True)
                break
            if stdin_open:
                try:
                    ready, _, _ = select.select([sys.stdin], [], [], 0.2)
                except (OSError, ValueError):
                    stdin_open = False
                    continue
                if ready:
                    line = sys.stdin.readline()
                    if not line:
                        stdin_open = False      # EOF: no more control input, keep running
                    elif not _control(sil, line):
                        break
            else:
                stop.wait(0.2)
    finally:
        status = _status(sil)
        sil.close()
        print("STOPPED " + json.dumps(status), flush=True)
    return 1 if sil.error is not None else 0


if __name__ == "__main__":
    sys.exit(main())
