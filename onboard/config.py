"""The daemon's configuration: one YAML file -> frozen dataclasses, validated once at start.

Unknown keys, missing required keys and invalid values raise `ConfigError` naming the dotted key
and the value (the CLI prints it and exits 2). Relative paths are resolved against the folder of
the YAML file; a path starting with ``${CREDENTIALS_DIRECTORY}`` is in systemd's credentials folder
(the unit's ``LoadCredential=``). Examples: ``deploy/onboard.sil.yaml`` (SIL),
``deploy/onboard.example.yaml`` (aircraft).

```yaml
vehicle_id: ts1
mavlink: {url: "udpin://0.0.0.0:14540", connect_timeout_s: 10}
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

import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from onboard.core.mission.autopilot_params import POLICIES, ParamPolicy
from onboard.core.mission.faults import ACTIONS, ENERGY_ACTIONS, FaultPolicy
from shared.plan import MAX_MISSION_ITEMS, PlanError, Waypoint, key_id_of, load_public_key, public_key_raw
from shared.plan.keys import MAX_REQUEST_BYTES


class ConfigError(ValueError):
    """Invalid configuration; the message names the key and the value."""


@dataclass(frozen=True)
class MavlinkConfig:
    url: str
    connect_timeout_s: float = 10.0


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


class _Reader:
    def __init__(self, base: Path) -> None:
        self.base = base

    def section(self, d: Any, path: str, allowed: set[str], required: set[str] = set()) -> Mapping[str, Any]:
        if not isinstance(d, Mapping):
            raise ConfigError(f"{path or 'config'}: expected a mapping, got {d!r:.60}")
        for k in d:
            if k not in allowed:
                raise ConfigError(f"{_j(path, k)}: unknown key (allowed: {', '.join(sorted(allowed))})")
        for k in sorted(required):
            if k not in d:
                raise ConfigError(f"{_j(path, k)}: required key missing")
        return d

    def num(self, d: Mapping[str, Any], k: str, path: str, default: Any = None, *, lo: float | None = None,
            gt: float | None = None, hi: float | None = None) -> float:
        v = d.get(k, default)
        name = _j(path, k)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"{name}: expected a finite number, got {v!r}")
        if lo is not None and v < lo:
            raise ConfigError(f"{name}: must be >= {lo}, got {v!r}")
        if gt is not None and not v > gt:
            raise ConfigError(f"{name}: must be > {gt}, got {v!r}")
        if hi is not None and v > hi:
            raise ConfigError(f"{name}: must be <= {hi}, got {v!r}")
        return float(v)

    def int_(self, d: Mapping[str, Any], k: str, path: str, default: Any = None, *, lo: int = 0) -> int:
        v = d.get(k, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise ConfigError(f"{_j(path, k)}: expected an integer >= {lo}, got {v!r}")
        return v

    def str_(self, d: Mapping[str, Any], k: str, path: str, default: Any = None) -> str:
        v = d.get(k, default)
        if not isinstance(v, str) or not v:
            raise ConfigError(f"{_j(path, k)}: expected a non-empty string, got {v!r}")
        return v

    def strs(self, d: Mapping[str, Any], k: str, path: str, default: Any = ()) -> tuple[str, ...]:
        v = d.get(k, default)
        if isinstance(v, str):
            v = [v]
        if not isinstance(v, (list, tuple)) or not all(isinstance(x, str) and x for x in v):
            raise ConfigError(f"{_j(path, k)}: expected a list of strings, got {v!r}")
        return tuple(v)

    def path(self, d: Mapping[str, Any], k: str, path: str, must_exist: bool = True) -> Path:
        text = self.str_(d, k, path)
        if text.startswith(CREDENTIALS):               # systemd's LoadCredential= copies
            cred = os.environ.get("CREDENTIALS_DIRECTORY", "")
            if not cred:
                raise ConfigError(f"{_j(path, k)}: {text!r} needs $CREDENTIALS_DIRECTORY (set by "
                                  "systemd for a unit with LoadCredential=; set it by hand to check "
                                  "the file elsewhere)")
            text = cred + text[len(CREDENTIALS):]
        p = Path(text).expanduser()
        if not p.is_absolute():
            p = self.base / p
        if must_exist and not p.exists():
            raise ConfigError(f"{_j(path, k)}: file {str(p)!r} does not exist")
        return p


def _j(path: str, k: str | int) -> str:
    return f"{path}[{k}]" if isinstance(k, int) else (f"{path}.{k}" if path else str(k))


def parse_config(data: Any, base_dir: Path, source: Path | None = None) -> OnboardConfig:
    r = _Reader(base_dir)
    top = r.section(data, "", {"vehicle_id", "mavlink", "zenoh", "link", "security", "cache_dir", "home", "planner",
                               "telemetry", "map_bundle", "log", "limits", "test_config", "autopilot", "faults"},
                    {"vehicle_id", "mavlink", "zenoh", "security", "cache_dir", "home"})
    vid = r.str_(top, "vehicle_id", "")
    try:
        from shared.plan.keys import plan_key
        plan_key(vid)
    except PlanError:
        raise ConfigError(f"vehicle_id: {vid!r} is not an identifier (A-Z a-z 0-9 _ . : -)") from None

    m = r.section(top["mavlink"], "mavlink", {"url", "connect_timeout_s"}, {"url"})
    url = r.str_(m, "url", "mavlink")
    if not url.startswith(("udpin://", "udpout://", "tcpin://", "tcpout://", "serial://", "udp://", "tcp://")):
        raise ConfigError(f"mavlink.url: {url!r} is not a MAVSDK connection url (udpin://, udpout://, tcp..., serial://)")
    mav = MavlinkConfig(url, r.num(m, "connect_timeout_s", "mavlink", 10.0, gt=0))

    z = r.section(top["zenoh"], "zenoh", {"listen", "connect", "lease_ms", "tls"}, {"listen"})
    listen = r.strs(z, "listen", "zenoh")
    connect = r.strs(z, "connect", "zenoh", ())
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
        mtls = t.get("mtls", False)
        if not isinstance(mtls, bool):
            raise ConfigError(f"zenoh.tls.mtls: expected true/false, got {mtls!r}")
        tls = TlsConfig(r.path(t, "root_ca", "zenoh.tls"), r.path(t, "certificate", "zenoh.tls"),
                        r.path(t, "private_key", "zenoh.tls"), mtls)
    zen = ZenohConfig(listen, connect, r.int_(z, "lease_ms", "zenoh", 1000, lo=100), tls)

    test_config = top.get("test_config", False)
    if not isinstance(test_config, bool):
        raise ConfigError(f"test_config: expected true/false, got {test_config!r}")
    link = r.section(top.get("link", {}), "link", {"grace_s", "presence", "heartbeat_timeout_s"})
    grace_s = r.num(link, "grace_s", "link", 10.0, lo=0)
    presence = r.str_(link, "presence", "link", "signed_heartbeats")
    if presence not in ("signed_heartbeats", "liveliness"):
        raise ConfigError(f"link.presence: {presence!r} is not one of signed_heartbeats, liveliness")
    if presence == "liveliness" and not test_config and not (tls is not None and tls.mtls):
        raise ConfigError("link.presence: liveliness lets any peer on the network keep the link up; use "
                          "signed_heartbeats (or zenoh.tls with mtls: true, or mark a test config with "
                          "test_config: true)")
    hb_timeout = r.num(link, "heartbeat_timeout_s", "link", 1.5, gt=0, hi=60)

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
        kid = r.str_(k, "key_id", kp, key_id_of(pub))
        if any(t.key_id == kid for t in keys):
            raise ConfigError(f"{kp}.key_id: {kid!r} is used twice")
        keys.append(TrustedKey(kid, p, public_key_raw(pub)))
    trusted_time = r.str_(s, "trusted_time", "security", "auto")
    if trusted_time not in ("auto", "system", "autopilot", "none"):
        raise ConfigError(f"security.trusted_time: {trusted_time!r} is not one of auto, system, autopilot, none")
    sec = SecurityConfig(tuple(keys), r.num(s, "replay_window_s", "security", 30.0, gt=0), trusted_time)
    limits = _limits(r, top.get("limits", {}))

    cache_dir = r.path(top, "cache_dir", "", must_exist=False)

    h = r.section(top["home"], "home", {"lat_deg", "lon_deg", "alt_amsl_m", "heading_deg"},
                  {"lat_deg", "lon_deg", "alt_amsl_m", "heading_deg"})
    try:
        home = Waypoint.from_dict(dict(h), "home")
    except PlanError as exc:
        raise ConfigError(str(exc)) from None

    pl = r.section(top.get("planner", {}), "planner",
                   {"name", "budget_s", "lookahead_s", "max_attempts", "retry_s", "goal_tolerance_m", "deviation_m",
                    "replan_period_s", "hold_min_alt_amsl_m", "lpp"})
    lpp = pl.get("lpp", {}) or {}
    if not isinstance(lpp, Mapping):
        raise ConfigError(f"planner.lpp: expected a mapping of LPP parameters, got {lpp!r}")
    planner = PlannerConfig(
        r.str_(pl, "name", "planner") if "name" in pl else None, r.num(pl, "budget_s", "planner", 10.0, gt=0, hi=600),
        r.num(pl, "lookahead_s", "planner", 5.0, gt=0, hi=120), r.int_(pl, "max_attempts", "planner", 3, lo=1),
        r.num(pl, "retry_s", "planner", 5.0, gt=0), r.num(pl, "goal_tolerance_m", "planner", 50.0, gt=0),
        r.num(pl, "deviation_m", "planner", 0.0, lo=0), r.num(pl, "replan_period_s", "planner", 0.0, lo=0),
        r.num(pl, "hold_min_alt_amsl_m", "planner", 0.0, lo=-500), dict(lpp))
    try:
        planner.lpp_config()
    except ValueError as exc:      # LppError names the parameter
        where = "planner.name" if "planner:" in str(exc) else "planner.lpp"
        raise ConfigError(f"{where}: {exc}") from None

    tel = r.section(top.get("telemetry", {}), "telemetry", {"rate_hz"})
    rate = r.num(tel, "rate_hz", "telemetry", 2.0, gt=0, hi=50)

    bundle = r.path(top, "map_bundle", "") if top.get("map_bundle") is not None else None

    lg = r.section(top.get("log", {}), "log", {"level"})
    level = r.str_(lg, "level", "log", "INFO").upper()
    if level not in _LEVELS:
        raise ConfigError(f"log.level: {lg.get('level')!r} is not one of {', '.join(_LEVELS)}")

    spacing = float(planner.lpp_config().waypoint_spacing_m)
    return OnboardConfig(vid, mav, zen, grace_s, sec, cache_dir, home, planner, rate, bundle, level, source,
                         presence, hb_timeout, limits, test_config, _autopilot(r, top.get("autopilot", {}), spacing),
                         _faults(r, top.get("faults", {})))


def _choice(r: _Reader, d: Mapping[str, Any], k: str, path: str, default: str, allowed: tuple[str, ...]) -> str:
    v = r.str_(d, k, path, default)
    if v not in allowed:
        raise ConfigError(f"{_j(path, k)}: {v!r} is not one of {', '.join(allowed)}")
    return v


def _autopilot(r: _Reader, d: Any, spacing_m: float) -> ParamPolicy:
    a = r.section(d, "autopilot", {"on_param_mismatch", "loiter_radius_m", "rtl_return_alt_m", "params"})
    extra = r.section(a.get("params", {}) or {}, "autopilot.params", set(a.get("params", {}) or {}))
    for k in extra:
        if not (isinstance(k, str) and re.fullmatch(r"[A-Z][A-Z0-9_]{0,15}", k)):
            raise ConfigError(f"autopilot.params: {k!r} is not a PX4 parameter name (A-Z 0-9 _, at most 16)")
    values = tuple((str(k), r.num(extra, k, "autopilot.params")) for k in sorted(extra))
    try:
        return ParamPolicy(on_mismatch=_choice(r, a, "on_param_mismatch", "autopilot", "refuse", POLICIES),
                           loiter_radius_m=r.num(a, "loiter_radius_m", "autopilot", 500.0, gt=0),
                           rtl_return_alt_m=r.num(a, "rtl_return_alt_m", "autopilot", 150.0, gt=0),
                           waypoint_spacing_m=spacing_m, extra=values)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def _faults(r: _Reader, d: Any) -> FaultPolicy:
    f = r.section(d, "faults", {"gps_loss", "frozen_telemetry", "energy"})
    fr = r.section(f.get("frozen_telemetry", {}) or {}, "faults.frozen_telemetry", {"after_s", "action"})
    en = r.section(f.get("energy", {}) or {}, "faults.energy",
                   {"capacity_wh", "reserve_wh", "detour_factor", "action"})
    try:
        return FaultPolicy(gps_loss=_choice(r, f, "gps_loss", "faults", "wait", ACTIONS),
                           frozen=_choice(r, fr, "action", "faults.frozen_telemetry", "wait", ACTIONS),
                           frozen_after_s=r.num(fr, "after_s", "faults.frozen_telemetry", 3.0, lo=0),
                           capacity_wh=r.num(en, "capacity_wh", "faults.energy", 0.0, lo=0),
                           reserve_wh=r.num(en, "reserve_wh", "faults.energy", 30.0, lo=0),
                           detour_factor=r.num(en, "detour_factor", "faults.energy", 1.3, lo=1.0, hi=10.0),
                           energy=_choice(r, en, "action", "faults.energy", "rth", ENERGY_ACTIONS))
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def _limits(r: _Reader, d: Any) -> LimitsConfig:
    lm = r.section(d, "limits", {"max_request_bytes", "max_mission_items", "max_map_bytes", "max_transfer_bytes",
                                 "transfer_timeout_s", "max_terrain_nodes"})
    req = dict(MAX_REQUEST_BYTES)
    given = r.section(lm.get("max_request_bytes", {}), "limits.max_request_bytes", set(MAX_REQUEST_BYTES))
    for k in given:
        req[k] = r.int_(given, k, "limits.max_request_bytes", lo=64)
    d0 = LimitsConfig()
    return LimitsConfig(req, r.int_(lm, "max_mission_items", "limits", d0.max_mission_items, lo=2),
                        r.int_(lm, "max_map_bytes", "limits", d0.max_map_bytes, lo=1024),
                        r.int_(lm, "max_transfer_bytes", "limits", d0.max_transfer_bytes, lo=1024),
                        r.num(lm, "transfer_timeout_s", "limits", d0.transfer_timeout_s, gt=0),
                        r.int_(lm, "max_terrain_nodes", "limits", d0.max_terrain_nodes, lo=4))


def load_config(path: str | Path) -> OnboardConfig:
    """Read and validate a YAML config file (errors name the file and the key)."""
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text())
    except OSError as exc:
        raise ConfigError(f"{p}: cannot read ({exc.strerror})") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{p}: not valid YAML ({exc})") from None
    try:
        return parse_config(data, p.resolve().parent, p)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None
