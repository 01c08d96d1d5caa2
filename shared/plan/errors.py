"""The root error of `shared.plan`."""


class PlanError(ValueError):
    """A malformed plan, command, map transfer, status or envelope.

    The message names the field (dotted path, e.g. ``global_waypoints[3].lat_deg``) and the value.
    """
