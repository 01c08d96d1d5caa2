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
``status``           UAV->GCS    put: JSON `Status` at the telemetry rate and on each state change
``mission``          UAV->GCS    put: JSON `MissionReport` when the mission changes, and every 5 s
``gcs/alive``        GCS         liveliness token of the ground station (link monitor)
``onboard/alive``    UAV         liveliness token of the daemon
===================  ==========  ==========================================================
"""

from __future__ import annotations

from shared.plan import _check as c

PREFIX = "stratos"
DEFAULT_CHUNK_SIZE = 1024 * 1024
"""Map chunks of 1 MiB: measured about 1 ms each on loopback; small enough for a slow radio."""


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


def gcs_alive_key(vehicle_id: str) -> str:
    return f"{PREFIX}/{_vid(vehicle_id)}/gcs/alive"


def onboard_alive_key(vehicle_id: str) -> str:
    return f"{PREFIX}/{_vid(vehicle_id)}/onboard/alive"
