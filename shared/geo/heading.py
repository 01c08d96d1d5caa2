"""Heading / course helpers. One convention everywhere (docs/interfaces.md):

``heading_rad`` (and the book's ``chi``) is measured **clockwise from true north**: 0 = north,
pi/2 = east. The unit direction in the map frame (x east, y north) is ``(sin(chi), cos(chi))``.
OMPL's yaw (counter-clockwise from +x) is ``pi/2 - chi``; convert only inside ``onboard/lpp``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

TWO_PI = 2.0 * np.pi


def wrap_pi(angle_rad: ArrayLike) -> FloatArray:
    """Angle(s) wrapped to ``[-pi, pi)`` [rad]."""
    a = np.asarray(angle_rad, dtype=np.float64)
    return np.mod(a + np.pi, TWO_PI) - np.pi


def wrap_2pi(angle_rad: ArrayLike) -> FloatArray:
    """Angle(s) wrapped to ``[0, 2 pi)`` [rad]."""
    a = np.mod(np.asarray(angle_rad, dtype=np.float64), TWO_PI)
    # np.mod can round a tiny negative input up to exactly 2 pi; fold it back to 0.
    return np.where(a >= TWO_PI, 0.0, a)


def heading_deg_to_rad(heading_deg: ArrayLike) -> FloatArray:
    """Compass heading [deg, clockwise from north] -> heading_rad in ``[0, 2 pi)``."""
    return wrap_2pi(np.radians(np.asarray(heading_deg, dtype=np.float64)))


def heading_rad_to_deg(heading_rad: ArrayLike) -> FloatArray:
    """heading_rad -> compass heading [deg] in ``[0, 360)``."""
    return np.degrees(wrap_2pi(heading_rad))


def direction_from_heading(heading_rad: ArrayLike) -> FloatArray:
    """Unit map-frame direction ``(..., 2)`` = (east, north) = ``(sin(chi), cos(chi))``."""
    chi = np.asarray(heading_rad, dtype=np.float64)
    return np.stack([np.sin(chi), np.cos(chi)], axis=-1)


def heading_from_direction(east: ArrayLike, north: ArrayLike) -> FloatArray:
    """heading_rad in ``[0, 2 pi)`` of the map-frame vector (east, north); 0 for a zero vector."""
    return wrap_2pi(np.arctan2(np.asarray(east, dtype=np.float64), np.asarray(north, dtype=np.float64)))


def heading_between(p_from_m: ArrayLike, p_to_m: ArrayLike) -> FloatArray:
    """heading_rad of the horizontal course from map-frame point(s) ``p_from_m`` to ``p_to_m``."""
    a = np.asarray(p_from_m, dtype=np.float64)
    b = np.asarray(p_to_m, dtype=np.float64)
    d = b[..., :2] - a[..., :2]
    return heading_from_direction(d[..., 0], d[..., 1])


def ompl_yaw_from_heading(heading_rad: ArrayLike) -> FloatArray:
    """OMPL yaw (counter-clockwise from +x/east) in ``[-pi, pi)`` of a heading_rad: ``pi/2 - chi``."""
    return wrap_pi(np.pi / 2.0 - np.asarray(heading_rad, dtype=np.float64))


def heading_from_ompl_yaw(yaw_rad: ArrayLike) -> FloatArray:
    """heading_rad in ``[0, 2 pi)`` of an OMPL yaw: ``chi = pi/2 - yaw``."""
    return wrap_2pi(np.pi / 2.0 - np.asarray(yaw_rad, dtype=np.float64))
