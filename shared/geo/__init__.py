"""Geodesy: WGS84 <-> ECEF <-> local ENU / NED / map frame, and heading helpers.

See `shared.geo.frame` for the frames and `shared.geo.heading` for the one heading convention
(clockwise from true north).
"""

from shared.geo.errors import GeoError
from shared.geo.frame import LocalFrame
from shared.geo.heading import (direction_from_heading, heading_between, heading_deg_to_rad,
                                heading_from_direction, heading_from_ompl_yaw, heading_rad_to_deg,
                                ompl_yaw_from_heading, wrap_2pi, wrap_pi)
from shared.geo.wgs84 import A_M, B_M, E2, ecef_from_lla, lla_from_ecef

__all__ = [
    "A_M", "B_M", "E2", "GeoError", "LocalFrame", "direction_from_heading", "ecef_from_lla",
    "heading_between", "heading_deg_to_rad", "heading_from_direction", "heading_from_ompl_yaw",
    "heading_rad_to_deg", "lla_from_ecef", "ompl_yaw_from_heading", "wrap_2pi", "wrap_pi",
]
