"""Zenoh key expressions and payload formats between the GCS and one vehicle (no zenoh import).

Every request is a signed envelope (`shared.plan.signing`) sent as the payload of a Zenoh ``get``
on the vehicle's queryable; every reply is the UTF-8 JSON of a `Reply`
(``{"accepted": bool, "reason": str, "detail": {...}}``), sent with ``reply`` (never ``reply_err``).

===================  ==========  ==========================================================
key                  direction   payload
===================  ==========  ==========================================================
``plan``             GCS->UAV    get: envelope(kind "plan"); reply detail: plan_id, version
``map``              GCS->UAV    get: envelope("map_begin" | "map_chunk"); reply detail:
                                 ``missing`` chunk indices (begin), ``received``/``complete``
``cmd``              GCS->UAV    get: envelope(kind "command")
``gcs/heartbeat``    GCS->UAV    put: envelope(kind "heartbeat") every ``interval_ms``: the
                                 authenticated presence of the ground station (link monitor)
``status``           UAV->GCS    put: JSON `Status` at the telemetry rate and on each state change
``mission``          UAV->GCS    put: JSON `MissionReport` when the mission changes, and every 5 s
``gcs/alive``        GCS         liveliness token of the ground station (presence only in
                                 test configs: anyone on the network can declare it)
``onboard/alive``    UAV         liveliness token of the daemon
===================  ==========  ==========================================================

`MAX_REQUEST_BYTES` is the default hard size limit per key, checked on the receiving side before
anything else is done with a payload: commands and heartbeats are a few hundred bytes, a plan of
65,535 points about 8 MB as an envelope, a map chunk of `MAX_CHUNK_SIZE` bytes 5.6 MB in base64.
"""

from __future__ import annotations

from shared.plan import _check as c
from shared.plan.schemas import MAX_CHUNK_SIZE

PREFIX = "stratos"
DEFAULT_CHUNK_SIZE = 1024 * 1024
"""Map chunks of 1 MiB: measured about 1 ms each on loopback; small enough for a slow radio."""

_ENVELOPE_OVERHEAD = 4096
MAX_REQUEST_BYTES: dict[str, int] = {
    "cmd": 8 * 1024,
    "heartbeat": 1024,
    "plan": 12 * 1024 * 1024,
    "map": 4 * ((MAX_CHUNK_SIZE + 2) // 3) + _ENVELOPE_OVERHEAD,
}


def _vid(vehicle_id: str) -> str:
    c.string({"vehicle_id": vehicle_id}, "vehicle_id", "", ident=True)
    return vehicle_id


def plan_key(vehicle_id: str) -> str:
    return f"{PREFIX}/{_vid(vehicle_id)}/plan"


def map_key(vehicle_id: str) -> str:
    return f"{PREFIX}/{_vid(vehicle_id)}/map"


def command_key(vehicle_id: str) -> str:
    return f"{PREFIX}/{_vid(vehicle_id)}/cmd"


def status_key(vehicle_id: str) -> str:
    return f"{PREFIX}/{_vid(vehicle_id)}/status"


def mission_key(vehicle_id: str) -> str:
    return f"{PREFIX}/{_vid(vehicle_id)}/mission"


def heartbeat_key(vehicle_id: str) -> str:
    return f"{PREFIX}/{_vid(vehicle_id)}/gcs/heartbeat"


def gcs_alive_key(vehicle_id: str) -> str:
    return f"{PREFIX}/{_vid(vehicle_id)}/gcs/alive"


def onboard_alive_key(vehicle_id: str) -> str:
    return f"{PREFIX}/{_vid(vehicle_id)}/onboard/alive"
