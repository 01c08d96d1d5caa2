"""The SIL autopilot's pure core: a PX4-compatible fixed-wing autopilot as messages and time in,
messages out (no sockets, threads, files or clocks).

Layers (inner to outer): `items` / `protocol` (PX4's mission protocol), `params` (parameter
protocol and the PX4 parameter subset), `mission` (the navigator: modes, mission progress,
guidance), `failsafe` (datalink-loss and geofence failsafes), `vehicle` (the
`shared.flight.sim.FlightSim` plant, battery, terrain contact), `telemetry` (snapshot ->
MAVLink messages, stream schedule), `core.AutopilotCore` (composes them). The I/O part that runs
it (UDP link, loop thread, subprocess, CLI, record files) is the top-level package `sil`.
"""

from shared.sil.config import FAULT_KINDS, ScheduledFault, SilConfig
from shared.sil.errors import SilError
from shared.sil.faults import LinkFaults
from shared.sil.modes import FlightMode

__all__ = ["FAULT_KINDS", "FlightMode", "LinkFaults", "ScheduledFault", "SilConfig", "SilError"]


def __getattr__(name: str) -> object:
    if name in ("SilAutopilot", "SilProcess"):
        raise AttributeError(f"shared.sil.{name} moved to the I/O package: "
                             f"`from sil import {name}` (see shared/sil/README.md)")
    raise AttributeError(name)
