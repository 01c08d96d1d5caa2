"""Message schemas exchanged between the GCS and the onboard daemon.

Every message is a frozen dataclass with ``to_dict()`` (JSON-ready, units in the field names) and
``from_dict(d)`` (strict: wrong types, out-of-range values, missing or unknown fields raise
`PlanError` naming the field and the value). Positions are WGS84 degrees with altitudes AMSL in
metres; headings are degrees clockwise from true north.

Choices written down here:

- ``Plan`` is also the GCS plan file (built by ``gcs/gpp/plan_document.py``, written and read by
  `shared.plan.codec`). The file may carry the map either flat (``map_bundle_id``,
  ``map_checksum``) or nested (``map: {bundle_id, checksum}``); both decode to the same plan. Unknown top-level keys of a plan file are kept in ``extras`` (so a
  newer GCS can add provenance fields) but unknown keys inside waypoints are rejected.
- ``plan_id`` may be absent from the file: it is then derived from the content (``p-`` and 16 hex
  digits of the SHA-256 of the canonical JSON without ``plan_id``), so the same file always names
  the same plan and a different plan never gets the same id.
- Headings are accepted in [-360, 360] and stored wrapped to [0, 360).
- ``launch_utc`` (optional): the planned launch, ``YYYY-MM-DDTHH:MM:SSZ``; mission time 0 of the
  plan. With a forecast map, wind time = mission time + (launch_utc - the bundle's
  ``wind_t0_utc``). Absent in plans made before it existed (then only part of the content id
  when present).
"""

from __future__ import annotations

import base64
import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

from shared.plan import _check as c
from shared.plan.errors import PlanError

ALT_MIN_M = -500.0
ALT_MAX_M = 30_000.0
MAX_MISSION_ITEMS = 65_535
"""A MAVLink mission holds at most 65,535 items (``MISSION_COUNT.count`` is a uint16); a plan's
``local_path`` never has more points (the vehicle may report a smaller capacity:
`onboard.core.checker.mission_capacity_problem`)."""
MAX_GLOBAL_WAYPOINTS = 10_000


def canonical_json(obj: Any) -> bytes:
    """Deterministic JSON bytes: sorted keys, no spaces, ASCII only (used for ids and signing)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=False).encode("ascii")


def _heading(v: float, field_name: str) -> float:
    if not -360.0 <= v <= 360.0:
        raise PlanError(f"{field_name}: {v!r} is outside [-360, 360] degrees")
    h = v % 360.0
    return 0.0 if h >= 360.0 else h


# --------------------------------------------------------------------------------------- points
@dataclass(frozen=True)
class GeoPoint:
    """A local-path point: WGS84 latitude/longitude in degrees and altitude AMSL in metres."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float

    FIELDS: ClassVar[frozenset[str]] = frozenset({"lat_deg", "lon_deg", "alt_amsl_m"})

    def __post_init__(self) -> None:
        c.check_num(self.lat_deg, "lat_deg", lo=-90.0, hi=90.0)
        c.check_num(self.lon_deg, "lon_deg", lo=-180.0, hi=180.0)
        c.check_num(self.alt_amsl_m, "alt_amsl_m", lo=ALT_MIN_M, hi=ALT_MAX_M)

    @classmethod
    def from_dict(cls, d: Any, path: str = "point") -> GeoPoint:
        d = c.obj(d, path)
        c.no_unknown(d, cls.FIELDS, path)
        return cls(c.num(d, "lat_deg", path, lo=-90.0, hi=90.0),
                   c.num(d, "lon_deg", path, lo=-180.0, hi=180.0),
                   c.num(d, "alt_amsl_m", path, lo=ALT_MIN_M, hi=ALT_MAX_M))

    def to_dict(self) -> dict[str, Any]:
        return {"lat_deg": self.lat_deg, "lon_deg": self.lon_deg, "alt_amsl_m": self.alt_amsl_m}


@dataclass(frozen=True)
class Waypoint:
    """A global waypoint / goal pose: position plus heading (degrees clockwise from north)."""

    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    heading_deg: float

    FIELDS: ClassVar[frozenset[str]] = frozenset({"lat_deg", "lon_deg", "alt_amsl_m", "heading_deg"})

    def __post_init__(self) -> None:
        GeoPoint(self.lat_deg, self.lon_deg, self.alt_amsl_m)
        c.check_num(self.heading_deg, "heading_deg", lo=0.0, hi=360.0)

    @classmethod
    def from_dict(cls, d: Any, path: str = "waypoint") -> Waypoint:
        d = c.obj(d, path)
        c.no_unknown(d, cls.FIELDS, path)
        p = GeoPoint.from_dict({k: v for k, v in d.items() if k != "heading_deg"}, path)
        h = _heading(c.num(d, "heading_deg", path), c.name(path, "heading_deg"))
        return cls(p.lat_deg, p.lon_deg, p.alt_amsl_m, h)

    def to_dict(self) -> dict[str, Any]:
        return {"lat_deg": self.lat_deg, "lon_deg": self.lon_deg, "alt_amsl_m": self.alt_amsl_m,
                "heading_deg": self.heading_deg}

    @property
    def point(self) -> GeoPoint:
        return GeoPoint(self.lat_deg, self.lon_deg, self.alt_amsl_m)

    @classmethod
    def parse(cls, text: str, path: str = "waypoint") -> Waypoint:
        """``"LAT,LON,ALT,HDG"`` (degrees, metres AMSL, degrees) as typed on a command line."""
        parts = text.split(",")
        if len(parts) != 4:
            raise PlanError(f"{path}: expected LAT,LON,ALT,HDG, got {text!r}")
        try:
            lat, lon, alt, hdg = (float(p) for p in parts)
        except ValueError:
            raise PlanError(f"{path}: expected four numbers LAT,LON,ALT,HDG, got {text!r}") from None
        return cls.from_dict({"lat_deg": lat, "lon_deg": lon, "alt_amsl_m": alt, "heading_deg": hdg}, path)


# ----------------------------------------------------------------------------------------- plan
_PLAN_FIELDS = frozenset({"plan_id", "version", "scenario_id", "map_bundle_id", "map_checksum", "map",
                          "global_waypoints", "local_path", "criteria", "mil_metrics", "launch_utc"})


@dataclass(frozen=True)
class Plan:
    """A mission plan approved at the GCS (also the GCS plan file).

    ``global_waypoints`` are the GPP's control poses; ``local_path`` the densely sampled points the
    autopilot flies (the MISSION_ITEM_INT list). ``criteria`` and ``mil_metrics`` are the GPP's
    cost terms and the model-in-the-loop validation figures (kept for the record).
    """

    plan_id: str
    version: int
    scenario_id: str
    map_bundle_id: str
    map_checksum: str
    global_waypoints: tuple[Waypoint, ...]
    local_path: tuple[GeoPoint, ...]
    criteria: Mapping[str, float | int | bool | str] = field(default_factory=dict)
    mil_metrics: Mapping[str, float | int | bool | str] = field(default_factory=dict)
    extras: Mapping[str, Any] = field(default_factory=dict)
    launch_utc: str | None = None

    KIND: ClassVar[str] = "plan"

    @classmethod
    def from_dict(cls, d: Any, path: str = "") -> Plan:
        d = c.obj(d, path or "plan")
        version = c.integer(d, "version", path, lo=1)
        scenario_id = c.string(d, "scenario_id", path, max_len=256)
        if "map" in d:
            if "map_bundle_id" in d or "map_checksum" in d:
                raise PlanError(f"{c.name(path, 'map')}: give either map{{bundle_id, checksum}} or "
                                "map_bundle_id/map_checksum, not both")
            m = c.obj(d["map"], c.name(path, "map"))
            mp = c.name(path, "map")
            c.no_unknown(m, {"bundle_id", "checksum"}, mp)
            bundle_id = c.string(m, "bundle_id", mp, ident=True)
            checksum = c.hexdigest(m, "checksum", mp)
        else:
            bundle_id = c.string(d, "map_bundle_id", path, ident=True)
            checksum = c.hexdigest(d, "map_checksum", path)
        gw_path = c.name(path, "global_waypoints")
        gws = tuple(Waypoint.from_dict(w, c.name(gw_path, i))
                    for i, w in enumerate(c.array(d, "global_waypoints", path, min_len=1,
                                                    max_len=MAX_GLOBAL_WAYPOINTS)))
        lp_path = c.name(path, "local_path")
        lps = tuple(GeoPoint.from_dict(p, c.name(lp_path, i))
                    for i, p in enumerate(c.array(d, "local_path", path, min_len=2, max_len=MAX_MISSION_ITEMS)))
        criteria = c.metrics(d, "criteria", path)
        mil = c.metrics(d, "mil_metrics", path)
        extras = {k: v for k, v in d.items() if k not in _PLAN_FIELDS}
        try:
            canonical_json(extras)
        except (TypeError, ValueError) as exc:
            raise PlanError(f"{path or 'plan'}: extra fields are not plain JSON ({exc})") from None
        launch = None
        if d.get("launch_utc") is not None:
            from shared.utc import format_utc, parse_utc
            try:
                launch = format_utc(parse_utc(d["launch_utc"], c.name(path, "launch_utc")))
            except ValueError as exc:
                raise PlanError(str(exc)) from None
        plan = cls("", version, scenario_id, bundle_id, checksum, gws, lps, criteria, mil, extras,
                   launch)
        if "plan_id" in d:
            plan_id = c.string(d, "plan_id", path, ident=True)
        else:
            plan_id = plan.content_id()
        return cls(plan_id, version, scenario_id, bundle_id, checksum, gws, lps, criteria, mil, extras,
                   launch)

    def _body(self) -> dict[str, Any]:
        out: dict[str, Any] = dict(self.extras)
        out.update({
            "version": self.version, "scenario_id": self.scenario_id,
            "map_bundle_id": self.map_bundle_id, "map_checksum": self.map_checksum,
            "global_waypoints": [w.to_dict() for w in self.global_waypoints],
            "local_path": [p.to_dict() for p in self.local_path],
            "criteria": dict(self.criteria), "mil_metrics": dict(self.mil_metrics),
        })
        if self.launch_utc is not None:
            out["launch_utc"] = self.launch_utc
        return out

    def content_id(self) -> str:
        """``p-`` + 16 hex digits of the SHA-256 of the canonical plan without ``plan_id``."""
        return "p-" + hashlib.sha256(canonical_json(self._body())).hexdigest()[:16]

    def to_dict(self) -> dict[str, Any]:
        out = self._body()
        out["plan_id"] = self.plan_id
        return out

    @property
    def fingerprint(self) -> str:
        """SHA-256 hex of the canonical plan including its id: equal iff the plans are equal."""
        return hashlib.sha256(canonical_json(self.to_dict())).hexdigest()


# ---------------------------------------------------------------------------------- map transfer
MAX_MAP_SIZE = 512 * 1024 * 1024
MAX_CHUNK_SIZE = 4 * 1024 * 1024
MAX_CHUNKS = 65_536
"""A transfer has at most this many chunks (so the list of missing ones stays small)."""


@dataclass(frozen=True)
class MapTransferBegin:
    """Announce (or resume) the upload of a map bundle file of ``total_size`` bytes.

    The receiver replies with the chunk indices it still misses, so a second ``begin`` with the same
    ``transfer_id`` and ``sha256`` resumes an interrupted transfer.
    """

    transfer_id: str
    bundle_id: str
    total_size: int
    sha256: str
    chunk_size: int

    KIND: ClassVar[str] = "map_begin"
    FIELDS: ClassVar[frozenset[str]] = frozenset({"transfer_id", "bundle_id", "total_size", "sha256", "chunk_size"})

    @property
    def n_chunks(self) -> int:
        return max(1, math.ceil(self.total_size / self.chunk_size))

    @classmethod
    def from_dict(cls, d: Any, path: str = "") -> MapTransferBegin:
        d = c.obj(d, path or "map_begin")
        c.no_unknown(d, cls.FIELDS, path)
        out = cls(c.string(d, "transfer_id", path, ident=True), c.string(d, "bundle_id", path, ident=True),
                  c.integer(d, "total_size", path, lo=1, hi=MAX_MAP_SIZE),
                  c.hexdigest(d, "sha256", path, length=64),
                  c.integer(d, "chunk_size", path, lo=1, hi=MAX_CHUNK_SIZE))
        if out.n_chunks > MAX_CHUNKS:
            raise PlanError(f"{c.name(path, 'chunk_size')}: {out.chunk_size} bytes makes {out.n_chunks} chunks of "
                            f"{out.total_size} bytes, more than {MAX_CHUNKS}")
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"transfer_id": self.transfer_id, "bundle_id": self.bundle_id, "total_size": self.total_size,
                "sha256": self.sha256, "chunk_size": self.chunk_size}


@dataclass(frozen=True)
class MapChunk:
    """One chunk of a map transfer: ``index`` (0-based), byte ``offset`` = index * chunk_size, bytes."""

    transfer_id: str
    index: int
    offset: int
    data: bytes

    KIND: ClassVar[str] = "map_chunk"
    FIELDS: ClassVar[frozenset[str]] = frozenset({"transfer_id", "index", "offset", "data_b64"})

    @classmethod
    def from_dict(cls, d: Any, path: str = "") -> MapChunk:
        d = c.obj(d, path or "map_chunk")
        c.no_unknown(d, cls.FIELDS, path)
        tid = c.string(d, "transfer_id", path, ident=True)
        index = c.integer(d, "index", path, lo=0)
        offset = c.integer(d, "offset", path, lo=0, hi=MAX_MAP_SIZE)
        raw = c.string(d, "data_b64", path, max_len=MAX_CHUNK_SIZE * 2)
        try:
            data = base64.b64decode(raw, validate=True)
        except (ValueError, TypeError):
            raise PlanError(f"{c.name(path, 'data_b64')}: not valid base64") from None
        if not data:
            raise PlanError(f"{c.name(path, 'data_b64')}: empty chunk")
        return cls(tid, index, offset, data)

    def to_dict(self) -> dict[str, Any]:
        return {"transfer_id": self.transfer_id, "index": self.index, "offset": self.offset,
                "data_b64": base64.b64encode(self.data).decode("ascii")}


# -------------------------------------------------------------------------------------- commands
COMMAND_KINDS = ("start", "rth", "resume", "hold", "goto", "replan", "set_goal")
_TARGET_KINDS = ("goto", "set_goal")


@dataclass(frozen=True)
class Command:
    """An operator command. ``target`` is required for ``goto`` and ``set_goal`` and forbidden else.

    ``start`` starts an accepted plan; ``rth`` plans a safe return home; ``resume`` continues the
    mission after hold/RTH/goto; ``hold`` loiters; ``goto`` plans to and loiters at a pose;
    ``replan`` re-plans to the next global waypoint now; ``set_goal`` replaces the next goal.
    """

    kind: str
    target: Waypoint | None = None

    KIND: ClassVar[str] = "command"

    def __post_init__(self) -> None:
        if self.kind not in COMMAND_KINDS:
            raise PlanError(f"command.kind: {self.kind!r} is not one of {', '.join(COMMAND_KINDS)}")
        if (self.target is not None) != (self.kind in _TARGET_KINDS):
            need = "needs" if self.kind in _TARGET_KINDS else "takes no"
            raise PlanError(f"command.target: {self.kind} {need} a target, got {self.target!r}")

    @classmethod
    def from_dict(cls, d: Any, path: str = "") -> Command:
        d = c.obj(d, path or "command")
        c.no_unknown(d, {"kind", "target"}, path)
        kind = c.string(d, "kind", path, choices=COMMAND_KINDS)
        target = None
        if d.get("target") is not None:
            target = Waypoint.from_dict(d["target"], c.name(path, "target"))
        return cls(kind, target)

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"kind": self.kind}
        if self.target is not None:
            out["target"] = self.target.to_dict()
        return out

    @classmethod
    def parse(cls, text: str) -> Command:
        """``rth`` | ``resume`` | ``hold`` | ``start`` | ``replan`` | ``goto LAT,LON,ALT,HDG`` | ``set_goal ...``."""
        parts = text.split()
        if not parts:
            raise PlanError("command: empty")
        kind = parts[0]
        if kind in _TARGET_KINDS:
            if len(parts) != 2:
                raise PlanError(f"command: {kind} needs LAT,LON,ALT,HDG, got {text!r}")
            return cls(kind, Waypoint.parse(parts[1], "command.target"))
        if len(parts) != 1:
            raise PlanError(f"command: {kind} takes no argument, got {text!r}")
        if kind not in COMMAND_KINDS:
            raise PlanError(f"command.kind: {kind!r} is not one of {', '.join(COMMAND_KINDS)}")
        return cls(kind)


# ------------------------------------------------------------------------------------- heartbeat
@dataclass(frozen=True)
class Heartbeat:
    """The ground station's presence beacon, signed and sent every ``interval_ms`` (key ``gcs/heartbeat``).

    The vehicle counts the link as up only while verified heartbeats (or other verified requests)
    keep arriving; ``leaving`` marks the last one of a session ended on purpose, so the vehicle
    starts its grace time at once instead of after the heartbeat timeout.
    """

    interval_ms: int
    leaving: bool = False

    KIND: ClassVar[str] = "heartbeat"

    def __post_init__(self) -> None:
        c.check_num(self.interval_ms, "heartbeat.interval_ms", lo=10, hi=60_000)

    @classmethod
    def from_dict(cls, d: Any, path: str = "") -> Heartbeat:
        d = c.obj(d, path or "heartbeat")
        c.no_unknown(d, {"interval_ms", "leaving"}, path)
        return cls(c.integer(d, "interval_ms", path, lo=10, hi=60_000), c.boolean(d, "leaving", path, default=False))

    def to_dict(self) -> dict[str, Any]:
        return {"interval_ms": self.interval_ms, "leaving": self.leaving}


# ---------------------------------------------------------------------------------------- status
@dataclass(frozen=True)
class Pose:
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    heading_deg: float
    groundspeed_mps: float = 0.0
    climb_rate_mps: float = 0.0

    FIELDS: ClassVar[frozenset[str]] = frozenset({"lat_deg", "lon_deg", "alt_amsl_m", "heading_deg",
                                                  "groundspeed_mps", "climb_rate_mps"})

    @classmethod
    def from_dict(cls, d: Any, path: str = "pose") -> Pose:
        d = c.obj(d, path)
        c.no_unknown(d, cls.FIELDS, path)
        return cls(c.num(d, "lat_deg", path, lo=-90, hi=90), c.num(d, "lon_deg", path, lo=-180, hi=180),
                   c.num(d, "alt_amsl_m", path, lo=ALT_MIN_M, hi=ALT_MAX_M),
                   _heading(c.num(d, "heading_deg", path), c.name(path, "heading_deg")),
                   c.num(d, "groundspeed_mps", path, lo=0.0, default=0.0),
                   c.num(d, "climb_rate_mps", path, default=0.0))

    def to_dict(self) -> dict[str, Any]:
        return {"lat_deg": self.lat_deg, "lon_deg": self.lon_deg, "alt_amsl_m": self.alt_amsl_m,
                "heading_deg": self.heading_deg, "groundspeed_mps": self.groundspeed_mps,
                "climb_rate_mps": self.climb_rate_mps}


@dataclass(frozen=True)
class Status:
    """The daemon's periodic status (published at 1-10 Hz)."""

    vehicle_id: str
    t_unix_ns: int
    state: str
    reason: str
    pose: Pose | None
    flight_mode: str
    armed: bool
    mission_current_seq: int
    mission_total: int
    plan_id: str
    plan_version: int
    map_bundle_id: str
    autopilot_connected: bool
    gcs_link: str
    mission_id: str = ""                 # the mission the vehicle flies (its `MissionReport`)
    mission_kind: str = ""               # PLAN | REPLAN | RTH | GOTO ("" without a mission)
    time_source: str = "system"          # where the daemon's UTC comes from (`onboard.core.clock.TimeSource`)

    KIND: ClassVar[str] = "status"
    FIELDS: ClassVar[frozenset[str]] = frozenset({
        "vehicle_id", "t_unix_ns", "state", "reason", "pose", "flight_mode", "armed",
        "mission_current_seq", "mission_total", "plan_id", "plan_version", "map_bundle_id",
        "autopilot_connected", "gcs_link", "mission_id", "mission_kind", "time_source"})

    @classmethod
    def from_dict(cls, d: Any, path: str = "") -> Status:
        d = c.obj(d, path or "status")
        c.no_unknown(d, cls.FIELDS, path)
        pose = None if d.get("pose") is None else Pose.from_dict(d["pose"], c.name(path, "pose"))
        return cls(c.string(d, "vehicle_id", path, ident=True), c.integer(d, "t_unix_ns", path, lo=0),
                   c.string(d, "state", path, max_len=64), c.string(d, "reason", path),
                   pose, c.string(d, "flight_mode", path, max_len=64), c.boolean(d, "armed", path),
                   c.integer(d, "mission_current_seq", path, lo=-1), c.integer(d, "mission_total", path, lo=0),
                   c.string(d, "plan_id", path, max_len=128), c.integer(d, "plan_version", path, lo=0),
                   c.string(d, "map_bundle_id", path, max_len=128),
                   c.boolean(d, "autopilot_connected", path), c.string(d, "gcs_link", path, max_len=32),
                   c.string(d, "mission_id", path, max_len=128, default=""),
                   c.string(d, "mission_kind", path, max_len=32, default=""),
                   c.string(d, "time_source", path, max_len=32, default="system"))

    def to_dict(self) -> dict[str, Any]:
        return {"vehicle_id": self.vehicle_id, "t_unix_ns": self.t_unix_ns, "state": self.state,
                "reason": self.reason, "pose": None if self.pose is None else self.pose.to_dict(),
                "flight_mode": self.flight_mode, "armed": self.armed,
                "mission_current_seq": self.mission_current_seq, "mission_total": self.mission_total,
                "plan_id": self.plan_id, "plan_version": self.plan_version,
                "map_bundle_id": self.map_bundle_id, "autopilot_connected": self.autopilot_connected,
                "gcs_link": self.gcs_link, "mission_id": self.mission_id, "mission_kind": self.mission_kind,
                "time_source": self.time_source}


@dataclass(frozen=True)
class MissionReport:
    """The mission the vehicle flies (what it uploaded to its autopilot), published when it changes.

    ``mission_id`` is the one in `Status`; ``map_bundle_id`` the map that was active onboard when
    the mission was made; ``kind`` PLAN (the GCS plan), REPLAN (a local re-plan + the rest of the
    plan), RTH or GOTO.
    """

    vehicle_id: str
    t_unix_ns: int
    mission_id: str
    kind: str
    plan_id: str
    map_bundle_id: str
    points: tuple[GeoPoint, ...]

    KIND: ClassVar[str] = "mission"
    FIELDS: ClassVar[frozenset[str]] = frozenset({"vehicle_id", "t_unix_ns", "mission_id", "kind", "plan_id",
                                                  "map_bundle_id", "points"})

    @classmethod
    def from_dict(cls, d: Any, path: str = "") -> MissionReport:
        d = c.obj(d, path or "mission")
        c.no_unknown(d, cls.FIELDS, path)
        pts_path = c.name(path, "points")
        pts = c.array(d, "points", path, min_len=1, max_len=MAX_MISSION_ITEMS)
        return cls(c.string(d, "vehicle_id", path, ident=True), c.integer(d, "t_unix_ns", path, lo=0),
                   c.string(d, "mission_id", path, max_len=128), c.string(d, "kind", path, max_len=32),
                   c.string(d, "plan_id", path, max_len=128), c.string(d, "map_bundle_id", path, max_len=128),
                   tuple(GeoPoint.from_dict(p, c.name(pts_path, i)) for i, p in enumerate(pts)))

    def to_dict(self) -> dict[str, Any]:
        return {"vehicle_id": self.vehicle_id, "t_unix_ns": self.t_unix_ns, "mission_id": self.mission_id,
                "kind": self.kind, "plan_id": self.plan_id, "map_bundle_id": self.map_bundle_id,
                "points": [p.to_dict() for p in self.points]}


# ----------------------------------------------------------------------------------------- reply
@dataclass(frozen=True)
class Reply:
    """The onboard answer to every upload/command: accepted or rejected with a reason."""

    accepted: bool
    reason: str = ""
    detail: Mapping[str, Any] = field(default_factory=dict)

    KIND: ClassVar[str] = "reply"

    @classmethod
    def from_dict(cls, d: Any, path: str = "") -> Reply:
        d = c.obj(d, path or "reply")
        c.no_unknown(d, {"accepted", "reason", "detail"}, path)
        detail = c.get(d, "detail", path, {})
        c.obj(detail, c.name(path, "detail"))
        return cls(c.boolean(d, "accepted", path), c.string(d, "reason", path, default=""), dict(detail))

    def to_dict(self) -> dict[str, Any]:
        return {"accepted": self.accepted, "reason": self.reason, "detail": dict(self.detail)}

    @classmethod
    def ok(cls, reason: str = "accepted", **detail: Any) -> Reply:
        return cls(True, reason, detail)

    @classmethod
    def reject(cls, reason: str, **detail: Any) -> Reply:
        return cls(False, reason, detail)


MESSAGE_TYPES: dict[str, Any] = {t.KIND: t for t in (Plan, MapTransferBegin, MapChunk, Command, Heartbeat, Status,
                                                    MissionReport, Reply)}
