"""`stratos-sil`: the SIL autopilot as a program (UDP link, loop thread, subprocess, CLI).

The autopilot itself is the pure core `shared.sil` (messages and time in, messages out); this
package runs it against the world: `link.UdpLink` (socket + seeded link faults),
`runner.SilAutopilot` (the loop thread: pacing, heartbeat, records, fault hooks),
`process.SilProcess` (`stratos-sil` as a subprocess, with kill / restart), `cli` (the console
script), `records` (event and trajectory files), `storage` (PX4's dataman: missions kept across
a restart), `environment` (the map bundle read from disk).
"""

from shared.sil import FAULT_KINDS, FlightMode, LinkFaults, ScheduledFault, SilConfig, SilError

__all__ = ["FAULT_KINDS", "FlightMode", "LinkFaults", "ScheduledFault", "SilAutopilot",
           "SilConfig", "SilError", "SilProcess"]


def __getattr__(name: str) -> object:
    # The runner and the process helper start threads and processes; load them on first use.
    if name == "SilAutopilot":
        from sil.runner import SilAutopilot
        return SilAutopilot
    if name == "SilProcess":
        from sil.process import SilProcess
        return SilProcess
    raise AttributeError(name)
