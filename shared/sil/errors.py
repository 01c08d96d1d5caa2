"""The root error of `shared.sil`."""


class SilError(ValueError):
    """Bad input to the SIL autopilot (config, CLI argument, fault setting).

    The message names the field and the value.
    """
