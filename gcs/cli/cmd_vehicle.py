"""Commands that talk to a vehicle over the Zenoh ground link: `link`, `upload`, `command`.

Every request is signed with the ground-station key and waits for the vehicle's accept/reject;
the exit code is 0 on accept, 1 on reject, 2 on bad input, 3 when the vehicle is unreachable or
does not answer within ``--timeout``. ``--json`` prints the vehicle's reply
(``{"what", "accepted", "reason", ...}``) or ``{"error": {...}}``.
(`map push` lives with the other map commands and uses `open_uplink` below.)
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from shared.cli import CliError, VehicleUnreachableError, add_json
from shared.cli.values import number

if TYPE_CHECKING:
    from gcs.adapters.uplink import ZenohUplink
    from shared.plan import Reply, Status

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7501"
DEFAULT_KEY = Path.home() / ".config" / "stratos" / "gcs_key.pem"
MAX_TIMEOUT_S = 3600.0


def add_vehicle_args(p: argparse.ArgumentParser, *, needs_key: bool = True,
                     prints: str = "the vehicle's reply") -> None:
    """The options every vehicle command shares (``prints``: what ``--json`` prints)."""
    p.add_argument("--vehicle", required=True, metavar="ID", help="vehicle id (as in its config)")
    p.add_argument("--connect", action="append", metavar="ENDPOINT",
                   help=f"Zenoh endpoint of the vehicle (repeatable; default $STRATOS_VEHICLE_ENDPOINT "
                        f"or {DEFAULT_ENDPOINT})")
    if needs_key:
        p.add_argument("--key", type=Path, metavar="FILE",
                       help=f"ground-station signing key (default $STRATOS_GCS_KEY or {DEFAULT_KEY})")
    p.add_argument("--timeout", type=number(lo=0.0, lo_open=True, hi=MAX_TIMEOUT_S), default=5.0,
                   metavar="S", help="reply timeout (default 5 s)")
    add_json(p, prints)


@contextlib.contextmanager
def unreachable() -> Iterator[None]:
    """`UplinkError` (no reply in time, a dead session, garbage) -> exit 3 with its message."""
    from gcs.adapters.uplink import UplinkError
    try:
        yield
    except UplinkError as exc:
        raise VehicleUnreachableError(str(exc), "--connect") from None


def open_uplink(args: argparse.Namespace, *, needs_key: bool = True) -> ZenohUplink:
    """A connected, signing uplink to ``args.vehicle`` (bad key: exit 2; no peer: exit 3)."""
    from gcs.adapters.uplink import UplinkConfig, ZenohUplink
    from shared.plan import PlanError, Signer, load_private_key
    endpoints = tuple(args.connect or [os.environ.get("STRATOS_VEHICLE_ENDPOINT", DEFAULT_ENDPOINT)])
    signer = None
    if needs_key:
        key_path = args.key or Path(os.environ.get("STRATOS_GCS_KEY", DEFAULT_KEY))
        if not Path(key_path).is_file():
            raise CliError(f"--key: signing key {key_path} not found (create one with "
                           "`stratos-gcs keys generate --out DIR`)", "--key")
        try:
            signer = Signer(load_private_key(key_path), args.vehicle)
        except PlanError as exc:
            raise CliError(f"--key: {exc}", "--key") from None
    try:
        uplink = ZenohUplink(UplinkConfig(args.vehicle, endpoints, timeout_s=args.timeout), signer)
    except Exception as exc:  # zenoh raises its own error type for bad endpoints
        raise CliError(f"--connect: cannot open a Zenoh session to {', '.join(endpoints)} ({exc})",
                       "--connect") from None
    if not uplink.wait_connected(min(args.timeout, 3.0)):
        uplink.close()
        raise VehicleUnreachableError(
            f"vehicle {args.vehicle!r} unreachable at {', '.join(endpoints)}: no Zenoh peer answered "
            "(is stratos-onboard running and listening there?)", "--connect")
    return uplink


def report(reply: Reply, what: str, as_json: bool, *then: tuple[str, Reply]) -> int:
    """Print the vehicle's answer (and those of the requests ``then`` sent after it, keyed by
    their names in the one JSON document); exit code 0 when all were accepted, 1 otherwise."""
    replies = ((what, reply), *then)
    if as_json:
        print(json.dumps({"what": what, **reply.to_dict(), **{w: r.to_dict() for w, r in then}}))
    else:
        for w, r in replies:
            print(f"{w}: {'accepted' if r.accepted else 'REJECTED'} by the vehicle: {r.reason}")
    return 0 if all(r.accepted for _, r in replies) else 1


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    up = sub.add_parser("upload", help="sign and send a plan to the vehicle",
                        description="Send a plan file; the vehicle checks it against its own map before "
                                    "accepting.",
                        epilog="example:\n  stratos-gcs upload zywiec.plan.json --vehicle ts1 --start")
    up.add_argument("plan", type=Path, metavar="PLAN.json")
    up.add_argument("--start", action="store_true", help="start the mission once accepted")
    up.add_argument("--map", type=Path, metavar="BUNDLE",
                    help="check first that the plan was made on this map and that its launch "
                         "time lies within the map's forecast")
    add_vehicle_args(up)
    up.set_defaults(func=_upload)

    cmd = sub.add_parser("command", help="send rth | resume | hold | start | replan | goto LAT,LON,ALT,HDG",
                         description="Send an operator command; prints the vehicle's accept/reject reason.",
                         epilog="examples:\n  stratos-gcs command rth --vehicle ts1\n"
                                "  stratos-gcs command goto 49.70,19.20,1200,90 --vehicle ts1")
    cmd.add_argument("kind", choices=["rth", "resume", "hold", "start", "replan", "goto", "set_goal"])
    cmd.add_argument("target", nargs="?", metavar="LAT,LON,ALT,HDG", help="for goto and set_goal")
    add_vehicle_args(cmd)
    cmd.set_defaults(func=_command)

    link = sub.add_parser("link", help="hold the ground link and show the vehicle's live status",
                          description="Hold the ground link (signed heartbeats) and print the vehicle's "
                                      "status. Stopping it (Ctrl-C) is how an operator loses the link on "
                                      "purpose: the vehicle flies home after its grace time.",
                          epilog="example:\n  stratos-gcs link --vehicle ts1 --connect tcp/127.0.0.1:7501")
    # the key signs the heartbeats that hold the link
    add_vehicle_args(link, prints="each status of the vehicle (one JSON object a line)")
    link.add_argument("--duration", type=number(lo=0.0, lo_open=True, hi=1e7), metavar="S",
                      help="stop after S seconds (default: until Ctrl-C)")
    link.set_defaults(func=_link)


def _upload(args: argparse.Namespace) -> int:
    from shared.plan import Command, PlanError, load_plan_file
    try:
        plan = load_plan_file(args.plan)
    except (PlanError, OSError) as exc:
        raise CliError(f"plan file {args.plan}: {exc}", "PLAN.json") from None
    if args.map is not None:
        check_plan_against_map(plan, args.map)
    with open_uplink(args) as uplink, unreachable():
        reply = uplink.send_plan(plan)
        then = [("start", uplink.send_command(Command("start")))] if reply.accepted and args.start else []
    return report(reply, f"plan {plan.plan_id}", args.json, *then)


def check_plan_against_map(plan: object, bundle_path: Path) -> None:
    """Refuse a plan made on another map, or whose launch the map's forecast does not cover."""
    from shared.maps import MapBundle, MapError
    from shared.utc import parse_utc
    try:
        bundle = MapBundle.load(bundle_path)
    except (MapError, OSError) as exc:
        raise CliError(f"--map {bundle_path}: {exc}", "--map") from None
    if plan.map_bundle_id != bundle.bundle_id:  # type: ignore[attr-defined]
        raise CliError(f"--map {bundle_path}: plan {plan.plan_id} was made on map "  # type: ignore[attr-defined]
                       f"{plan.map_bundle_id}, not {bundle.bundle_id}", "--map")  # type: ignore[attr-defined]
    launch = getattr(plan, "launch_utc", None)
    if launch is not None:
        try:
            bundle.mission_time_offset_s(parse_utc(launch, "launch_utc"))
        except ValueError as exc:
            raise CliError(f"plan {plan.plan_id}: {exc}", "launch_utc") from None  # type: ignore[attr-defined]


def _command(args: argparse.Namespace) -> int:
    from shared.plan import Command, PlanError
    text = args.kind if args.target is None else f"{args.kind} {args.target}"
    try:
        command = Command.parse(text)
    except PlanError as exc:
        raise CliError(str(exc), "LAT,LON,ALT,HDG") from None
    with open_uplink(args) as uplink, unreachable():
        return report(uplink.send_command(command), args.kind, args.json)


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

    def show(s: Any) -> None:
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
