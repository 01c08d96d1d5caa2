"""The root error of `shared.flight`."""


class FlightError(ValueError):
    """Bad input to a flight model, path or metric. The message names the field and the value."""
