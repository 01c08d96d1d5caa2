"""The root error of `shared.scenarios`."""

from __future__ import annotations


class ScenarioError(ValueError):
    """A scenario that cannot be loaded: unknown name or malformed file (the message names the
    file, the field and the value)."""
