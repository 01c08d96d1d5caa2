"""The root error of `shared.geo`."""


class GeoError(ValueError):
    """A bad geodetic input (e.g. an origin latitude outside [-90, 90]); names the field and value."""
