"""The map a SIL run flies over: frame, terrain and wind, read from a map bundle file."""

from __future__ import annotations

from shared.sil.config import SilConfig
from shared.sil.core import Environment
from shared.sil.errors import SilError


def load_environment(config: SilConfig) -> Environment:
    """Frame / terrain / wind: from `config.map_path` (a MapBundle) overridden by the objects in
    the config; without a bundle the frame is a `LocalFrame` at home."""
    frame, terrain, wind = None, None, None
    if config.map_path is not None:
        from shared.maps.bundle import MapBundle
        try:
            bundle = MapBundle.load(config.map_path)
        except ValueError as exc:
            raise SilError(f"map bundle {str(config.map_path)!r} cannot be loaded: {exc}") \
                from exc
        frame, terrain, wind = bundle.frame, bundle.terrain, bundle.wind
    frame = config.frame if config.frame is not None else frame
    terrain = config.terrain if config.terrain is not None else terrain
    wind = config.wind if config.wind is not None else wind
    if frame is None:
        from shared.geo import LocalFrame
        frame = LocalFrame(config.home_lat_deg, config.home_lon_deg, config.home_alt_amsl_m)
    return Environment(frame, terrain, wind)
