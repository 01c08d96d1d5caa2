"""Configuration of one SIL autopilot run (a frozen dataclass, validated on construction)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from shared.config_reader import Field, FieldReader
from shared.sil.errors import SilError
from shared.sil.faults import LinkFaults

#: Fault kinds accepted by `SilAutopilot.apply_fault`, `--fault KIND[=VALUE]@T` and the stdin
#: control channel of the CLI.
FAULT_KINDS = ("cut", "restore", "loss", "burst", "latency", "freeze", "unfreeze", "gps-loss",
               "gps-restore", "drop-final-ack", "datalink-loss", "datalink-restore",
               "geofence-breach", "geofence-clear", "battery-drain", "drop-item-reached",
               "item-reached-restore")


def parse_address(text: str) -> tuple[str, str, int]:
    """'udpout:HOST:PORT' / 'udpin://HOST:PORT' -> (mode, host, port)."""
    if not isinstance(text, str):
        raise SilError(f"link address must be a string like udpout:127.0.0.1:14540, got {text!r}")
    mode, sep, rest = text.partition(":")
    rest = rest[2:] if rest.startswith("//") else rest
    host, sep2, port_s = rest.rpartition(":")
    if mode not in ("udpout", "udpin") or not sep or not sep2 or not host:
        raise SilError(f"link address must be udpout:HOST:PORT or udpin:HOST:PORT, got {text!r}")
    try:
        port = int(port_s)
    except ValueError:
        raise SilError(f"link address port must be an integer, got {port_s!r} in {text!r}") \
            from None
    if not 0 <= port <= 65535 or (mode == "udpout" and port == 0):
        raise SilError(f"link address port out of range, got {port} in {text!r}")
    return mode, host, port


@dataclass(frozen=True)
class ScheduledFault:
    """Apply fault `kind` (with `value`) when simulation time reaches `t_sim_s`."""

    t_sim_s: float
    kind: str
    value: float | None = None

    def __post_init__(self) -> None:
        check_fault(self.kind, self.value)
        if not (math.isfinite(self.t_sim_s) and self.t_sim_s >= 0.0):
            raise SilError(f"ScheduledFault.t_sim_s must be >= 0, got {self.t_sim_s!r}")

    @classmethod
    def parse(cls, text: str) -> ScheduledFault:
        """'cut@1800', 'loss=0.3@10', 'latency=0.2@0' (value after '=', sim time after '@')."""
        spec, sep, t = text.partition("@")
        if not sep:
            raise SilError(f"fault must be KIND[=VALUE]@T_SIM_S, got {text!r}")
        kind, _, value = spec.partition("=")
        try:
            t_s = float(t)
            v = float(value) if value else None
        except ValueError:
            raise SilError(f"fault must be KIND[=VALUE]@T_SIM_S with numbers, got {text!r}") \
                from None
        return cls(t_s, kind.strip(), v)


def check_fault(kind: str, value: float | None) -> None:
    if kind not in FAULT_KINDS:
        raise SilError(f"fault kind must be one of {FAULT_KINDS}, got {kind!r}")
    if kind in ("loss", "burst", "latency") and value is None:
        raise SilError(f"fault {kind!r} needs a value (e.g. {kind}=0.2), got none")
    if kind == "loss" and value is not None:
        LinkFaults(loss=value)
    if kind == "burst" and value is not None and not (value >= 0 and float(value).is_integer()):
        raise SilError(f"fault 'burst' value is a packet count >= 0, got {value!r}")
    if kind == "latency" and value is not None:
        LinkFaults(latency_s=value)
    if kind == "battery-drain" and not (value is not None and math.isfinite(value) and value > 0):
        raise SilError(f"fault 'battery-drain' needs a factor > 0 (1: normal), got {value!r}")


_R = FieldReader(SilError, top="SilConfig")

#: The numeric fields of `SilConfig`: kind, range and unit (`shared.config_reader.Field`).
SIL_FIELDS: dict[str, Field] = {
    "home_lat_deg": Field("number", lo=-90, hi=90, unit="deg"),
    "home_lon_deg": Field("number", lo=-180, hi=180, unit="deg"),
    "home_alt_amsl_m": Field("number", lo=-500, hi=30000, unit="m"),
    "start_lat_deg": Field("number", lo=-90, hi=90, unit="deg"),
    "start_lon_deg": Field("number", lo=-180, hi=180, unit="deg"),
    "start_alt_amsl_m": Field("number", lo=-500, hi=30000, unit="m"),
    "start_heading_deg": Field("number", lo=-360, hi=360, unit="deg"),
    "speed": Field("number", lo=0.01, hi=1000),
    "telemetry_rate_hz": Field("number", lo=0.01, hi=1000, unit="Hz"),
    "max_wall_rate_hz": Field("number", lo=0, hi=10000, unit="Hz"),
    "heartbeat_hz": Field("number", lo=0.5, hi=50, unit="Hz"),
    "log_rate_hz": Field("number", lo=0.001, hi=100, unit="Hz"),
    "battery_capacity_wh": Field("number", lo=1e-3, hi=1e6, unit="Wh"),
    "dt_s": Field("number", lo=1e-3, hi=1.0, unit="s"),
    "sysid": Field("integer", lo=1, hi=255),
    "compid": Field("integer", lo=1, hi=255),
    "max_items": Field("integer", lo=1, hi=65535),
    "seed": Field("integer"),
}


@dataclass(frozen=True)
class SilConfig:
    """Everything one SIL run needs.

    link: ``udpout:HOST:PORT`` or ``udpin:HOST:PORT`` (link 0: the companion computer, PX4
      SITL's API / offboard link).
    gcs_link: a second link for a ground station (PX4 SITL's GCS link), same syntax, or None.
    forwarding: PX4's MAVLink forwarding between the links (``mavlink start -f``, on for both of
      PX4 SITL's links): what one link sends that is not only for the autopilot reaches the
      other (`shared.sil.routing`), e.g. the daemon's STATUSTEXT reaches the ground station.
    home_*: the home / launch position (RTL target), altitude AMSL m.
    start_*: the initial airborne pose (altitude AMSL m, heading deg clockwise from north).
    speed: simulation / wall time factor in [1, 100] (larger values are accepted up to 1000, but
      the achieved factor is bounded by the CPU; see the bench).
    telemetry_rate_hz: rate of the fast streams in simulation time; max_wall_rate_hz caps each
      stream in wall time (0: no cap).
    map_path: a `shared.maps.bundle.MapBundle` file (frame, terrain, wind); alternatively pass
      `terrain` / `wind` / `frame` objects directly from Python.
    events_path / log_path: JSON-lines events; trajectory (.csv or .npz) at log_rate_hz (sim).
    faults: initial link faults; scheduled_faults: faults applied at simulation times.
    params: PX4 parameter overrides ((NAME, value), ...) on top of the airframe file
      (`shared.sil.params`), as `--param NAME=VALUE`.
    dataman_path: PX4's dataman file (mission, fence, rally, current item): read at start when it
      exists, written when they change, so a restarted SIL keeps its mission.
    park_until_mission: the plant stays at the start pose (telemetry flowing, simulation time
      running) until a mission is first started, so a scenario's flight begins exactly at the
      start pose and heading (instead of wherever the start loiter has taken the aircraft).
    """

    link: str
    home_lat_deg: float
    home_lon_deg: float
    home_alt_amsl_m: float
    start_lat_deg: float
    start_lon_deg: float
    start_alt_amsl_m: float
    start_heading_deg: float = 0.0
    speed: float = 1.0
    telemetry_rate_hz: float = 10.0
    max_wall_rate_hz: float = 50.0
    heartbeat_hz: float = 1.0
    sysid: int = 1
    compid: int = 1
    map_path: str | Path | None = None
    terrain: Any = None
    wind: Any = None
    frame: Any = None
    faults: LinkFaults = field(default_factory=LinkFaults)
    seed: int = 0
    scheduled_faults: tuple[ScheduledFault, ...] = ()
    events_path: str | Path | None = None
    log_path: str | Path | None = None
    log_rate_hz: float = 1.0
    battery_capacity_wh: float = 600.0
    max_items: int = 1000
    dt_s: float = 0.05
    park_until_mission: bool = False
    params: tuple[tuple[str, float], ...] = ()
    dataman_path: str | Path | None = None
    gcs_link: str | None = None
    forwarding: bool = True

    def __post_init__(self) -> None:
        parse_address(self.link)
        if self.gcs_link is not None:
            parse_address(self.gcs_link)
        values = {name: getattr(self, name) for name in SIL_FIELDS}
        for name, spec in SIL_FIELDS.items():
            _R.field(values, name, "SilConfig", spec)
        if not isinstance(self.faults, LinkFaults):
            raise SilError(f"SilConfig.faults must be a LinkFaults, got {self.faults!r}")
        from shared.sil.params import param_def
        for entry in self.params:
            if not (isinstance(entry, tuple) and len(entry) == 2):
                raise SilError(f"SilConfig.params entries must be (NAME, value), got {entry!r}")
            param_def(entry[0])
            _R.check_number(entry[1], f"SilConfig.params[{entry[0]}]")
        if self.map_path is not None and not Path(self.map_path).exists():
            raise SilError(f"SilConfig.map_path does not exist: {str(self.map_path)!r}")
        if self.log_path is not None and Path(self.log_path).suffix.lower() not in (".csv",
                                                                                    ".npz"):
            raise SilError(f"SilConfig.log_path must end in .csv or .npz, got "
                           f"{str(self.log_path)!r}")
