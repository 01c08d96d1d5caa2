"""The daemon's errors: one root, `StratosError`, and the adapter errors beneath it.

Every error the daemon's own code raises on purpose is a `StratosError`, so a service catches
exactly what an adapter may refuse with (plus `OSError` for the disk and `shared.maps.MapError`
for a map's content) and lets anything else, a bug, reach its own last-resort handler:

    StratosError
    +-- ConfigError        the configuration file (onboard.config); also a ValueError
    +-- AdapterError       an adapter could not do what it was asked
        +-- AutopilotError    an autopilot request failed: timeout, rejected, not connected
        +-- LinkClosedError   the ground link was used after close()
        +-- StoreError        a refused store operation: unsafe name, too large, bad digest
        +-- PlannerError      the planner refused a map or its worker failed (from LppError)

The classes keep their earlier built-in bases (`RuntimeError`, `ValueError`) as well, so a
caller written against those still catches them. A leaf module: it imports nothing of onboard;
the mission core and the LPP do not raise these (the core answers with replies; the LPP runs in
its own process with `onboard.lpp.errors.LppError`, which the planner adapter turns into a
`PlannerError`).
"""

from __future__ import annotations


class StratosError(Exception):
    """The root of the errors the onboard daemon raises on purpose; the message says why."""


class ConfigError(StratosError, ValueError):
    """Invalid configuration; the message names the key and the value."""


class AdapterError(StratosError):
    """An adapter could not carry out a request."""


class AutopilotError(AdapterError, RuntimeError):
    """An autopilot request failed (timeout, rejected, not connected); the message says why."""


class ModeTakenError(AutopilotError):
    """A mode change not made: the autopilot is in ``mode``, which it switched to on its own."""

    def __init__(self, message: str, mode: str) -> None:
        super().__init__(message)
        self.mode = mode


class LinkClosedError(AdapterError, RuntimeError):
    """The ground link was used after ``close()``."""


class StoreError(AdapterError, ValueError):
    """A rejected store operation (the message names the field and value)."""


class PlannerError(AdapterError, RuntimeError):
    """The local planner refused a map or its worker failed (the message is the planner's)."""
