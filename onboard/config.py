"""The daemon's configuration: one YAML file -> frozen dataclasses, validated once at start.

Unknown keys, missing required keys and invalid values raise `ConfigError` naming the dotted key
and the value (the CLI prints it and exits 2). Relative paths are resolved against the folder of
the YAML file; a path starting with ``${CREDENTIALS_DIRECTORY}`` is in systemd's credentials folder
(the unit's ``LoadCredential=``). Examples: ``deploy/onboard.sil.yaml`` (SIL),
``deploy/onboard.example.yaml`` (aircraft).

```yaml
vehicle_id: ts1
mavlink: {url: "udpin://0.0.0.0:14540", connect_timeout_s: 10,
          stream_rate_hz: 4}          # position rate asked of the autopilot on this link (0: leave as is)
zenoh:
  listen: ["tcp/127.0.0.1:7501"]      # the GCS connects here
  connect: []                          # optional endpoints to dial
  lease_ms: 1000                       # Zenoh transport lease: silent-loss detection in about 1 s
  tls: {root_ca: ca.pem, certificate: uav.pem, private_key: uav.key, mtls: true}   # optional
link: {grace_s: 10,                    # LOST after this long without the GCS
       presence: signed_heartbeats,    # or liveliness: test configs / mTLS only (onboard.core.link)
       heartbeat_timeout_s: 1.5}       # SUSPECT this long after the last verified heartbeat
security:
  trusted_keys: [{path: gcs.pub}, {path: backup.pub, key_id: backup}]
  replay_window_s: 30
  trusted_time: auto                   # auto | system | autopilot | none (onboard.core.clock)
limits:                                # optional; defaults in onboard.core.intake / transfer
  max_request_bytes: {cmd: 8192, heartbeat: 1024, plan: 12582912, map: 5596504}
  max_mission_items: 65535             # or what the autopilot holds, if less
  max_map_bytes: 134217728             # one map bundle (transfer and file)
  max_transfer_bytes: 268435456        # all map transfers in flight
  transfer_timeout_s: 600              # an idle transfer is deleted
  max_terrain_nodes: 4194304
test_config: false                     # true: a test/SIL config (liveliness presence allowed)
cache_dir: /var/lib/stratos-onboard
home: {lat_deg: 49.685, lon_deg: 19.19, alt_amsl_m: 900, heading_deg: 270}
planner: {name: rrtstar, budget_s: 10, lookahead_s: 5, max_attempts: 3, retry_s: 5,
          lpp: {goal_bias: 0.3}}      # name/lpp: onboard.lpp PlannerConfig (omit: the LPP defaults)
telemetry: {rate_hz: 2}
autopilot:                             # checked at every connection (onboard.core.mission.autopilot_params)
  on_param_mismatch: refuse            # refuse | set | warn | off
  loiter_radius_m: 500                 # NAV_LOITER_RAD when setting it (>= the turn radius)
  rtl_return_alt_m: 150                # RTL_RETURN_ALT at least (PX4's straight-line RTL)
  params: {COM_DL_LOSS_T: 10}          # site rules: exact values
faults:                                # onboard.core.mission.faults
  gps_loss: wait                       # wait | hold
  frozen_telemetry: {after_s: 3, action: wait}    # after_s 0: off
  energy: {capacity_wh: 600, reserve_wh: 30, detour_factor: 1.3, action: rth}     # capacity 0: off
map_bundle: maps/zywiec.bundle         # optional fallback when the cache has none
log: {level: INFO}
```
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from onboard.core.mission.autopilot_params import POLICIES, ParamPolicy
from onboard.core.mission.faults import ACTIONS, ENERGY_ACTIONS, FaultPolicy
from shared.config_reader import Field, FieldReader, dotted, load_config_yaml
from shared.plan import MAX_MISSION_ITEMS, PlanError, Waypoint, key_id_of, load_public_key, public_key_raw
from shared.plan.keys import MAX_REQUEST_BYTES

from onboard.errors import ConfigError


@dataclass(frozen=True)
class MavlinkConfig:
    url: str
    connect_timeout_s: float = 10.0
    stream_rate_hz: float = 4.0


@dataclass(frozen=True)
class TlsConfig:
    root_ca: Path
    certificate: Path
    private_key: Path
    mtls: bool = False


@dataclass(frozen=True)
class ZenohConfig:
    listen: tuple[str, ...]
    connect: tuple[str, ...] = ()
    lease_ms: int = 1000
    tls: TlsConfig | None = None


@dataclass(frozen=True)
class TrustedKey:
    key_id: str
    path: Path
    raw: bytes = field(repr=False)


@dataclass(frozen=True)
class SecurityConfig:
    trusted_keys: tuple[TrustedKey, ...]
    replay_window_s: float = 30.0
    trusted_time: str = "auto"


@dataclass(frozen=True)
class LimitsConfig:
    """Resource limits of everything the ground link can send (issue 15)."""

    max_request_bytes: Mapping[str, int] = field(default_factory=lambda: dict(MAX_REQUEST_BYTES))
    max_mission_items: int = MAX_MISSION_ITEMS
    max_map_bytes: int = 128 * 1024 * 1024
    max_transfer_bytes: int = 256 * 1024 * 1024
    transfer_timeout_s: float = 600.0
    max_terrain_nodes: int = 4 * 1024 * 1024


@dataclass(frozen=True)
class PlannerConfig:
    name: str | None = None            # LPP planner (onboard.lpp.config.PlannerName); None: the LPP default
    budget_s: float = 10.0
    lookahead_s: float = 5.0           # plans start where the aircraft will be then (pose_by_follower)
    max_attempts: int = 3
    retry_s: float = 5.0
    goal_tolerance_m: float = 50.0
    deviation_m: float = 0.0
    replan_period_s: float = 0.0
    hold_min_alt_amsl_m: float = 0.0
    lpp: Mapping[str, Any] = field(default_factory=dict)   # extra onboard.lpp PlannerConfig parameters
    standby_rth: bool = True           # keep a verified return home ready (onboard/core/mission/standby.py)

    def lpp_config(self) -> Any:
        """The `onboard.lpp.config.PlannerConfig` of these settings (validated there)."""
        from onboard.lpp.config import PlannerConfig as LppPlannerConfig, PlannerName
        d = dict(self.lpp)
        if self.name is not None:
            d["planner"] = PlannerName.parse(self.name)
        return LppPlannerConfig.from_mapping(d)


@dataclass(frozen=True)
class OnboardConfig:
    vehicle_id: str
    mavlink: MavlinkConfig
    zenoh: ZenohConfig
    grace_s: float
    security: SecurityConfig
    cache_dir: Path
    home: Waypoint
    planner: PlannerConfig
    telemetry_rate_hz: float
    map_bundle: Path | None
    log_level: str
    source: Path | None = None
    presence: str = "signed_heartbeats"
    heartbeat_timeout_s: float = 1.5
    limits: LimitsConfig = field(default_factory=LimitsConfig)
    test_config: bool = False
    autopilot: ParamPolicy = field(default_factory=lambda: ParamPolicy(on_mismatch="refuse"))
    faults: FaultPolicy = field(default_factory=FaultPolicy)


_LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR")
#: A path starting with this is in the folder of systemd's credentials (``LoadCredential=``).
CREDENTIALS = "${CREDENTIALS_DIRECTORY}"


#: The numeric fields: kind, default, range and unit (`shared.config_reader.Field`).
PLANNER_FIELDS = {
    "budget_s": Field("number", 10.0, gt=0, hi=600, unit="s"),
    "lookahead_s": Field("number", 5.0, gt=0, hi=120, unit="s"),
    "max_attempts": Field("integer", 3, lo=1),
    "retry_s": Field("number", 5.0, gt=0, unit="s"),
    "goal_tolerance_m": Field("number", 50.0, gt=0, unit="m"),
    "deviation_m": Field("number", 0.0, lo=0, unit="m"),
    "replan_period_s": Field("number", 0.0, lo=0, unit="s"),
    "hold_min_alt_amsl_m": Field("number", 0.0, lo=-500, unit="m"),
}
_L = LimitsConfig()
LIMITS_FIELDS = {
    "max_mission_items": Field("integer", _L.max_mission_items, lo=2),
    "max_map_bytes": Field("integer", _L.max_map_bytes, lo=1024, unit="bytes"),
    "max_transfer_bytes": Field("integer", _L.max_transfer_bytes, lo=1024, unit="bytes"),
    "transfer_timeout_s": Field("number", _L.transfer_timeout_s, gt=0, unit="s"),
    "max_terrain_nodes": Field("integer", _L.max_terrain_nodes, lo=4),
}
LINK_FIELDS = {
    "grace_s": Field("number", 10.0, lo=0, unit="s"),
    "presence": Field("string", "signed_heartbeats", choices=("signed_heartbeats", "liveliness")),
    "heartbeat_timeout_s": Field("number", 1.5, gt=0, hi=60, unit="s"),
}


class _Reader(FieldReader):
    """The shared field reader raising `ConfigError`, plus paths relative to the config file."""

    def __init__(self, base: Path) -> None:
        super().__init__(ConfigError)
        self.base = base

    def path(self, d: Mapping[str, Any], k: str, path: str, must_exist: bool = True) -> Path:
        text = self.string(d, k, path)
        if text.startswith(CREDENTIALS):               # systemd's LoadCredential= copies
            cred = os.environ.get("CREDENTIALS_DIRECTORY", "")
            if not cred:
                raise ConfigError(f"{dotted(path, k)}: {text!r} needs $CREDENTIALS_DIRECTORY (set by "
                                  "systemd for a unit with LoadCredential=; set it by hand to check "
                                  "the file elsewhere)")
            text = cred + text[len(CREDENTIALS):]
        p = Path(text).expanduser()
        if not p.is_absolute():
            p = self.base / p
        if must_exist and not p.exists():
            raise ConfigError(f"{dotted(path, k)}: file {str(p)!r} does not exist")
        return p


def parse_config(data: Any, base_dir: Path, source: Path | None = None) -> OnboardConfig:
    r = _Reader(base_dir)
    top = r.section(data, "", {"vehicle_id", "mavlink", "zenoh", "link", "security", "cache_dir", "home", "planner",
                               "telemetry", "map_bundle", "log", "limits", "test_config", "autopilot", "faults"},
                    {"vehicle_id", "mavlink", "zenoh", "security", "cache_dir", "home"})
    vid = r.string(top, "vehicle_id", "")
    try:
        from shared.plan.keys import plan_key
        plan_key(vid)
    except PlanError:
        raise ConfigError(f"vehicle_id: {vid!r} is not an identifier (A-Z a-z 0-9 _ . : -)") from None

    m = r.section(top["mavlink"], "mavlink", {"url", "connect_timeout_s", "stream_rate_hz"}, {"url"})
    url = r.string(m, "url", "mavlink")
    if not url.startswith(("udpin://", "udpout://", "tcpin://", "tcpout://", "serial://", "udp://", "tcp://")):
        raise ConfigError(f"mavlink.url: {url!r} is not a MAVSDK connection url (udpin://, udpout://, tcp..., serial://)")
    mav = MavlinkConfig(url, r.number(m, "connect_timeout_s", "mavlink", default=10.0, gt=0, unit="s"),
                        r.number(m, "stream_rate_hz", "mavlink", default=4.0, lo=0, hi=50, unit="Hz"))

    z = r.section(top["zenoh"], "zenoh", {"listen", "connect", "lease_ms", "tls"}, {"listen"})
    listen = r.strings(z, "listen", "zenoh")
    connect = r.strings(z, "connect", "zenoh", default=())
    for i, ep in enumerate(listen + connect):
        if not ep.startswith(("tcp/", "tls/", "udp/", "quic/", "unixsock-stream/")):
            where = f"zenoh.listen[{i}]" if i < len(listen) else f"zenoh.connect[{i - len(listen)}]"
            raise ConfigError(f"{where}: {ep!r} is not a Zenoh endpoint (tcp/HOST:PORT, tls/..., ...)")
    if not listen and not connect:
        raise ConfigError("zenoh.listen: at least one endpoint needed")
    tls = None
    if "tls" in z and z["tls"] is not None:
        t = r.section(z["tls"], "zenoh.tls", {"root_ca", "certificate", "private_key", "mtls"},
                      {"root_ca", "certificate", "private_key"})
        mtls = r.boolean(t, "mtls", "zenoh.tls", default=False)
        tls = TlsConfig(r.path(t, "root_ca", "zenoh.tls"), r.path(t, "certificate", "zenoh.tls"),
                        r.path(t, "private_key", "zenoh.tls"), mtls)
    zen = ZenohConfig(listen, connect, r.integer(z, "lease_ms", "zenoh", default=1000, lo=100, unit="ms"), tls)

    test_config = r.boolean(top, "test_config", "", default=False)
    link = r.fields(top.get("link", {}), "link", LINK_FIELDS)
    grace_s, presence, hb_timeout = link["grace_s"], link["presence"], link["heartbeat_timeout_s"]
    if presence == "liveliness" and not test_config and not (tls is not None and tls.mtls):
        raise ConfigError("link.presence: liveliness lets any peer on the network keep the link up; use "
                          "signed_heartbeats (or zenoh.tls with mtls: true, or mark a test config with "
                          "test_config: true)")

    s = r.section(top["security"], "security", {"trusted_keys", "replay_window_s", "trusted_time"},
                  {"trusted_keys"})
    keys_raw = s["trusted_keys"]
    if not isinstance(keys_raw, list) or not keys_raw:
        raise ConfigError(f"security.trusted_keys: expected a non-empty list, got {keys_raw!r}")
    keys: list[TrustedKey] = []
    for i, k in enumerate(keys_raw):
        kp = f"security.trusted_keys[{i}]"
        if isinstance(k, str):
            k = {"path": k}
        k = r.section(k, kp, {"path", "key_id"}, {"path"})
        p = r.path(k, "path", kp)
        try:
            pub = load_public_key(p)
        except PlanError as exc:
            raise ConfigError(f"{kp}.path: {exc}") from None
        kid = r.string(k, "key_id", kp, default=key_id_of(pub))
        if any(t.key_id == kid for t in keys):
            raise ConfigError(f"{kp}.key_id: {kid!r} is used twice")
        keys.append(TrustedKey(kid, p, public_key_raw(pub)))
    trusted_time = r.string(s, "trusted_time", "security", default="auto",
                            choices=("auto", "system", "autopilot", "none"))
    sec = SecurityConfig(tuple(keys), r.number(s, "replay_window_s", "security", default=30.0, gt=0, unit="s"),
                         trusted_time)
    limits = _limits(r, top.get("limits", {}))

    cache_dir = r.path(top, "cache_dir", "", must_exist=False)

    h = r.section(top["home"], "home", {"lat_deg", "lon_deg", "alt_amsl_m", "heading_deg"},
                  {"lat_deg", "lon_deg", "alt_amsl_m", "heading_deg"})
    try:
        home = Waypoint.from_dict(dict(h), "home")
    except PlanError as exc:
        raise ConfigError(str(exc)) from None

    pl = r.section(top.get("planner", {}), "planner", set(PLANNER_FIELDS) | {"name", "lpp", "standby_rth"})
    num = {k: r.field(pl, k, "planner", f) for k, f in PLANNER_FIELDS.items()}
    lpp = pl.get("lpp", {}) or {}
    if not isinstance(lpp, Mapping):
        raise ConfigError(f"planner.lpp: expected a mapping of LPP parameters, got {lpp!r}")
    planner = PlannerConfig(r.string(pl, "name", "planner") if "name" in pl else None, lpp=dict(lpp),
                            standby_rth=r.boolean(pl, "standby_rth", "planner", default=True), **num)
    try:
        planner.lpp_config()
    except ValueError as exc:      # LppError names the parameter
        where = "planner.name" if "planner:" in str(exc) else "planner.lpp"
        raise ConfigError(f"{where}: {exc}") from None

    rate = r.fields(top.get("telemetry", {}), "telemetry",
                    {"rate_hz": Field("number", 2.0, gt=0, hi=50, unit="Hz")})["rate_hz"]

    bundle = r.path(top, "map_bundle", "") if top.get("map_bundle") is not None else None

    lg = r.section(top.get("log", {}), "log", {"level"})
    level = r.string(lg, "level", "log", default="INFO").upper()
    if level not in _LEVELS:
        raise ConfigError(f"log.level: {lg.get('level')!r} is not one of {', '.join(_LEVELS)}")

    spacing = float(planner.lpp_config().waypoint_spacing_m)
    faults = _faults(r, top.get("faults", {}))
    clock_hz = min(mav.stream_rate_hz, 2.0)         # the autopilot clock's rate (ATTITUDE) when asked
    if clock_hz > 0 and 0 < faults.frozen_after_s < 3.0 / clock_hz:
        raise ConfigError(f"faults.frozen_telemetry.after_s: {faults.frozen_after_s:g} s is under three periods of "
                          f"the autopilot clock the daemon asks for ({clock_hz:g} Hz, mavlink.stream_rate_hz): "
                          f"at least {3.0 / clock_hz:g} s, or 0 (off)")
    return OnboardConfig(vid, mav, zen, grace_s, sec, cache_dir, home, planner, rate, bundle, level, source,
                         presence, hb_timeout, limits, test_config, _autopilot(r, top.get("autopilot", {}), spacing),
                         faults)


def _autopilot(r: _Reader, d: Any, spacing_m: float) -> ParamPolicy:
    a = r.section(d, "autopilot", {"on_param_mismatch", "loiter_radius_m", "rtl_return_alt_m", "params"})
    extra = r.section(a.get("params", {}) or {}, "autopilot.params", set(a.get("params", {}) or {}))
    for k in extra:
        if not (isinstance(k, str) and re.fullmatch(r"[A-Z][A-Z0-9_]{0,15}", k)):
            raise ConfigError(f"autopilot.params: {k!r} is not a PX4 parameter name (A-Z 0-9 _, at most 16)")
    values = tuple((str(k), r.number(extra, k, "autopilot.params")) for k in sorted(extra))
    try:
        return ParamPolicy(on_mismatch=r.string(a, "on_param_mismatch", "autopilot", default="refuse", choices=POLICIES),
                           loiter_radius_m=r.number(a, "loiter_radius_m", "autopilot", default=500.0, gt=0, unit="m"),
                           rtl_return_alt_m=r.number(a, "rtl_return_alt_m", "autopilot", default=150.0, gt=0, unit="m"),
                           waypoint_spacing_m=spacing_m, extra=values)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def _faults(r: _Reader, d: Any) -> FaultPolicy:
    f = r.section(d, "faults", {"gps_loss", "frozen_telemetry", "energy"})
    fr = r.section(f.get("frozen_telemetry", {}) or {}, "faults.frozen_telemetry", {"after_s", "action"})
    en = r.section(f.get("energy", {}) or {}, "faults.energy",
                   {"capacity_wh", "reserve_wh", "detour_factor", "action"})
    try:
        return FaultPolicy(gps_loss=r.string(f, "gps_loss", "faults", default="wait", choices=ACTIONS),
                           frozen=r.string(fr, "action", "faults.frozen_telemetry", default="wait", choices=ACTIONS),
                           frozen_after_s=r.number(fr, "after_s", "faults.frozen_telemetry", default=3.0, lo=0, unit="s"),
                           capacity_wh=r.number(en, "capacity_wh", "faults.energy", default=0.0, lo=0, unit="Wh"),
                           reserve_wh=r.number(en, "reserve_wh", "faults.energy", default=30.0, lo=0, unit="Wh"),
                           detour_factor=r.number(en, "detour_factor", "faults.energy", default=1.3, lo=1.0, hi=10.0),
                           energy=r.string(en, "action", "faults.energy", default="rth", choices=ENERGY_ACTIONS))
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def _limits(r: _Reader, d: Any) -> LimitsConfig:
    lm = r.fields(d, "limits", LIMITS_FIELDS, extra=frozenset({"max_request_bytes"}))
    req = dict(MAX_REQUEST_BYTES)
    given = r.section(d.get("max_request_bytes", {}), "limits.max_request_bytes", set(MAX_REQUEST_BYTES))
    for k in given:
        req[k] = r.integer(given, k, "limits.max_request_bytes", lo=64, unit="bytes")
    return LimitsConfig(req, **lm)


def load_config(path: str | Path) -> OnboardConfig:
    """Read and validate a YAML config file (errors name the file and the key)."""
    p = Path(path)
    data = load_config_yaml(p, ConfigError)      # bounded; a key given twice is refused
    try:
        return parse_config(data, p.resolve().parent, p)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None
