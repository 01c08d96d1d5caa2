"""The root error of `gcs.gpp`."""


class GppError(ValueError):
    """Bad GPP input (scenario, settings, decision vector). The message names the key and value."""
