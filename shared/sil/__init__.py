"""SIL autopilot: a PX4-compatible MAVLink 2 fixed-wing simulator that MAVSDK can fly.

The plant is `shared.flight.sim.FlightSim`. Layers (inner to outer): `protocol` (mission
protocol state machine) and `mission` (modes, mission progress, guidance) are sans-I/O;
`vehicle` wraps the plant; `core.AutopilotCore` composes them around MAVLink messages and time;
`link` is the UDP edge with fault injection; `runner.SilAutopilot` runs it all on a thread;
`cli` is the `stratos-sil` console script and `process.SilProcess` runs that as a subprocess.
"""

from shared.sil.config import FAULT_KINDS, ScheduledFault, SilConfig
from shared.sil.errors import SilError
from shared.sil.link import LinkFaults
from shared.sil.modes import FlightMode

__all__ = ["FAULT_KINDS", "FlightMode", "LinkFaults", "ScheduledFault", "SilAutopilot",
           "SilConfig", "SilError", "SilProcess"]


def __getattr__(name: str) -> object:
    # The runner and the process helper import pymavlink; load them on first use.
    if name == "SilAutopilot":
        from shared.sil.runner import SilAutopilot
        return SilAutopilot
    if name == "SilProcess":
        from shared.sil.process import SilProcess
        return SilProcess
    raise AttributeError(name)
