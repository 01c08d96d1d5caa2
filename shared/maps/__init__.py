"""Environment maps (dissertation ch. 3): terrain, airspace, wind, measurement, obstacle map,
and the `MapBundle` file that carries them from the ground station to the vehicle.

All positions are map-frame metres (x east, y north from the origin, z AMSL; see
docs/interfaces.md). Bad input raises `MapError` (a ValueError) naming the field and the value.
"""

from shared.maps.errors import MapError
from shared.maps.terrain import Terrain, fill_voids, read_hgt, srtm_tile_name
from shared.maps.airspace import Airspace, NoFlyZone
from shared.maps.wind import WindMap, meteorological_from_wind_enu, wind_enu_from_meteorological
from shared.maps.measurement import (MeasurementMap, PollutionGrid, PollutionModel,
                                     pollution_from_npz_arrays)
from shared.maps.obstacle import Collision, CollisionCounts, ObstacleMap
from shared.maps.bundle import MapBundle

__all__ = [
    "Airspace", "Collision", "CollisionCounts", "MapBundle", "MapError",
    "MeasurementMap", "NoFlyZone", "ObstacleMap", "PollutionGrid",
    "PollutionModel", "Terrain", "WindMap", "fill_voids", "meteorological_from_wind_enu",
    "pollution_from_npz_arrays", "read_hgt", "srtm_tile_name", "wind_enu_from_meteorological",
]
