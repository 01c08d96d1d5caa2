"""The root error of `shared.maps`."""


class MapError(ValueError):
    """Bad map input or a malformed map file. The message names the file/feature/field and value."""
