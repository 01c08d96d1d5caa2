"""The root error of `onboard.lpp`."""

from __future__ import annotations


class LppError(ValueError):
    """Misuse of the local planner: bad input, unknown planner, closed worker.

    The message names the field and the value. Expected planning outcomes (no path, timeout,
    start inside terrain) are *not* errors: they are `shared.planning.PlannerStatus` values of the result.
    """
