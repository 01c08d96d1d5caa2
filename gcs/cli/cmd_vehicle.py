"""Commands that talk to a vehicle over the Zenoh ground link: `link`, `upload`, `command`.

Every request is signed with the ground-station key and waits for the vehicle's accept/reject;
the exit code is 0 on accept, 1 on reject, 2 on bad input, timeout or an unreachable vehicle.
(`map push` lives with the other map commands and uses `push_map` below.)
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

from gcs.adapters.uplink import UplinkConfig, UplinkError, ZenohUplink
from shared.cli import CliError
from shared.plan import Command, PlanError, Reply, Signer, Status, load_plan_file, load_private_key

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7501"
DEFAULT_KEY = Path.home() / ".config" / "stratos" / "gcs_key.pem"


def add_vehicle_args(p: argparse.ArgumentParser, *, needs_key: bool = True) -> None:
    """The options every vehicle command shares."""
    p.add_argument("--vehicle", required=True, metavar="ID", help="vehicle id (as in its config)")
    p.add_argument("--connect", action="append", metavar="ENDPOINT",
                   help=f"Zenoh endpoint of the vehicle (repeatable; default $STRATOS_VEHICLE_ENDPOINT "
                        f"or {DEFAULT_ENDPOINT})")
    if needs_key:
        p.add_argument("--key", type=Path, metavar="FILE",
                       help=f"ground-station signing key (default $STRATOS_GCS_KEY or {DEFAULT_KEY})")
    p.add_argument("--timeout", type=float, default=5.0, metavar="S", help="reply timeout (default 5 s)")
    p.add_argument("--json", action="store_true", help="print the reply as JSON")


def open_uplink(args: argparse.Namespace, *, needs_key: bool = True) -> ZenohUplink:
    endpoints = tuple(args.connect or [os.environ.get("STRATOS_VEHICLE_ENDPOINT", DEFAULT_ENDPOINT)])
    if args.timeout <= 0:
        raise CliError(f"--timeout: must be > 0, got {args.timeout!r}")
    signer = None
    if needs_key:
        key_path = args.key or Path(os.environ.get("STRATOS_GCS_KEY", DEFAULT_KEY))
        if not Path(key_path).is_file():
            raise CliError(f"--key: signing key {key_path} not found (create one with "
                           "`stratos-gcs keys generate --out DIR`)")
        try:
            signer = Signer(load_private_key(key_path), args.vehicle)
        except PlanError as exc:
            raise CliError(f"--key: {exc}") from None
    try:
        uplink = ZenohUplink(UplinkConfig(args.vehicle, endpoints, timeout_s=args.timeout), signer)
    except Exception as exc:  # zenoh raises its own error type for bad endpoints
        raise CliError(f"--connect: cannot open a Zenoh session to {', '.join(endpoints)} ({exc})") from None
    if not uplink.wait_connected(min(args.timeout, 3.0)):
        uplink.close()
        raise CliError(f"vehicle {args.vehicle!r} unreachable at {', '.join(endpoints)}: no Zenoh peer "
                       "answered (is stratos-onboard running and listening there?)")
    return uplink


def report(reply: Reply, what: str, as_json: bool) -> int:
    """Print the vehicle's answer; exit code 0 on accept, 1 on reject."""
    if as_json:
        print(json.dumps({"what": what, **reply.to_dict()}))
    else:
        word = "accepted" if reply.accepted else "REJECTED"
        print(f"{what}: {word} by the vehicle: {reply.reason}")
    return 0 if reply.accepted else 1


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    fmt = argparse.RawDescriptionHelpFormatter
    up = sub.add_parser("upload", help="sign and send a plan to the vehicle", formatter_class=fmt,
                        description="Send a plan file; the vehicle checks it against its own map before "
                                    "accepting.",
                        epilog="example:\n  stratos-gcs upload zywiec.plan.json --vehicle ts1 --start")
    up.add_argument("plan", type=Path, metavar="PLAN.json")
    up.add_argument("--start", action="store_true", help="start the mission once accepted")
    add_vehicle_args(up)
    up.set_defaults(func=_upload)

    cmd = sub.add_parser("command", help="send rth | resume | hold | start | replan | goto LAT,LON,ALT,HDG",
                         formatter_class=fmt,
                         description="Send an operator command; prints the vehicle's accept/reject reason.",
                         epilog="examples:\n  stratos-gcs command rth --vehicle ts1\n"
                                "  stratos-gcs command goto 49.70,19.20,1200,90 --vehicle ts1")
    cmd.add_argument("kind", choices=["rth", "resume", "hold", "start", "replan", "goto", "set_goal"])
    cmd.add_argument("target", nargs="?", metavar="LAT,LON,ALT,HDG", help="for goto and set_goal")
    add_vehicle_args(cmd)
    cmd.set_defaults(func=_command)

    link = sub.add_parser("link", help="hold the ground link and show the vehicle's live status",
                          formatter_class=fmt,
                          description="Hold the ground link (signed heartbeats) and print the vehicle's "
                                      "status. Stopping it (Ctrl-C) is how an operator loses the link on "
                                      "purpose: the vehicle flies home after its grace time.",
                          epilog="example:\n  stratos-gcs link --vehicle ts1 --connect tcp/127.0.0.1:7501")
    add_vehicle_args(link)                    # the key signs the heartbeats that hold the link
    link.add_argument("--duration", type=float, metavar="S", help="stop after S seconds (default: until Ctrl-C)")
    link.set_defaults(func=_link)


def _upload(args: argparse.Namespace) -> int:
    try:
        plan = load_plan_file(args.plan)
    except (PlanError, OSError) as exc:
        raise CliError(f"plan file {args.plan}: {exc}") from None
    with open_uplink(args) as uplink:
        try:
            rc = report(uplink.send_plan(plan), f"plan {plan.plan_id}", args.json)
            if rc == 0 and args.start:
                rc = report(uplink.send_command(Command("start")), "start", args.json)
        except UplinkError as exc:
            raise CliError(str(exc)) from None
    return rc


def _command(args: argparse.Namespace) -> int:
    text = args.kind if args.target is None else f"{args.kind} {args.target}"
    try:
        command = Command.parse(text)
    except PlanError as exc:
        raise CliError(str(exc)) from None
    with open_uplink(args) as uplink:
        try:
            return report(uplink.send_command(command), args.kind, args.json)
        except UplinkError as exc:
            raise CliError(str(exc)) from None


def _status_line(s: Status) -> str:
    pos = "no position" if s.pose is None else (
        f"{s.pose.lat_deg:.5f},{s.pose.lon_deg:.5f} alt {s.pose.alt_amsl_m:7.1f} m hdg {s.pose.heading_deg:5.1f}")
    ap = "" if s.autopilot_connected else " AUTOPILOT LOST"
    return (f"{s.state:<10} {s.flight_mode:<13} {pos}  wp {s.mission_current_seq}/{s.mission_total}  "
            f"map {s.map_bundle_id or '-'} plan {s.plan_id or '-'}{ap}  {s.reason}")


def _link(args: argparse.Namespace) -> int:
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())

    def show(s: Status) -> None:
        print(json.dumps(s.to_dict()) if args.json else _status_line(s), flush=True)

    with open_uplink(args) as uplink:
        uplink.hold_link()
        uplink.on_status(show)
        print(f"holding the ground link to {args.vehicle} (Ctrl-C to release)", file=sys.stderr, flush=True)
        deadline = None if args.duration is None else time.monotonic() + args.duration
        while not stop.is_set():
            if deadline is not None and time.monotonic() >= deadline:
                break
            stop.wait(0.2)
    return 0
