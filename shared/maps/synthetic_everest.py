"""SYNTHETIC TERRAIN shaped like the thesis's Everest box (Tab. 5.6, Fig. 3.3): not real ground.

The thesis ran its optimizer comparison (5.5.2, Tabs. 5.10 / 5.11) and its LPP grading (5.6.2)
on the SRTM elevation of Mt. Everest and its surroundings (tile N27E086), which this project does
not have. This module stands in for it with a deterministic function of position built from what
is public about the place: the summits of the massif (Everest, Lhotse, Lhotse Shar, Nuptse,
Changtse, Pumori, Lingtren, Khumbutse) at their published coordinates and heights, joined by
their ridges through their published saddles (South Col, North Col, Lho La, ...), rising from
glacier valley floors at ``FLOOR_M`` (the Khumbu, Rongbuk and Kangshung glaciers lie at about
4900-5400 m). It has the massif's scale and layout, not its real faces: use it only where the
thesis's Everest box is wanted and say so (the bundle's terrain source is ``synthetic:everest``,
so `MapBundle.synthetic_terrain` is true and every map view carries the SYNTHETIC TERRAIN
warning).

Each feature is a ridge polyline ``A -> S -> B`` (a summit is a ridge of one point) with the
height ``h(t)`` linear between its crest points; at horizontal distance ``d`` from the crest
(nearest point ``t``) the feature stands at

    z_k(x, y) = FLOOR_M + (h(t) - FLOOR_M) exp(-d / FLANK_M)

and the ground is ``z = max(FLOOR_M, max_k z_k)``: every summit is exactly its height and the
highest point of the map is Everest's 8848 m. The flanks fall with slope
``(h - FLOOR_M) / FLANK_M`` at the crest (about 50 deg below Everest's summit) and about 25 deg
3 km away, the steepness of the massif's faces over a few kilometres.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["FLOOR_M", "FLANK_M", "PEAKS", "RIDGES", "TAB_5_6_BOX", "TAB_5_6_ORIGIN",
           "everest_elevation_m"]

FLOOR_M = 5000.0           # glacier valley floors (Gorak Shep 5164 m, Rongbuk 4980 m)
FLANK_M = 3000.0           # e-folding distance of a flank's height above the floor

#: The thesis's map of 5.5.2 (Tab. 5.6): (south, west, north, east) degrees, and its local
#: origin at the south-west corner, 0 m AMSL.
TAB_5_6_BOX = (27.93, 86.79, 28.05, 87.02)
TAB_5_6_ORIGIN = (27.93, 86.79, 0.0)

#: Summits: name -> (lat deg, lon deg, height m AMSL), published values (rounded).
PEAKS: dict[str, tuple[float, float, float]] = {
    "Everest": (27.98806, 86.92528, 8848.0),
    "Lhotse": (27.96167, 86.93333, 8516.0),
    "Lhotse Shar": (27.95528, 86.94694, 8383.0),
    "Nuptse": (27.96722, 86.88639, 7861.0),
    "Changtse": (28.02472, 86.91417, 7543.0),
    "Pumori": (28.01472, 86.82806, 7161.0),
    "Lingtren": (27.99667, 86.84833, 6749.0),
    "Khumbutse": (28.00528, 86.86306, 6636.0),
}

#: Ridges between summits through their saddle: (summit A, summit B, saddle height m,
#: saddle position as a fraction of A -> B).
RIDGES: tuple[tuple[str, str, float, float], ...] = (
    ("Everest", "Lhotse", 7906.0, 0.55),        # South Col
    ("Lhotse", "Lhotse Shar", 8200.0, 0.5),
    ("Lhotse", "Nuptse", 7550.0, 0.5),          # the Lhotse-Nuptse wall
    ("Everest", "Changtse", 7020.0, 0.6),       # North Col
    ("Everest", "Khumbutse", 6026.0, 0.7),      # West Ridge down to the Lho La
    ("Khumbutse", "Lingtren", 6300.0, 0.5),
    ("Lingtren", "Pumori", 6200.0, 0.5),
)


def _crest_polylines(frame: object) -> list[NDArray[np.float64]]:
    """Every feature as an ``(n, 3)`` crest polyline in ``frame``'s map coordinates."""
    def at(name: str) -> NDArray[np.float64]:
        lat, lon, h = PEAKS[name]
        xy = frame.map_from_lla(np.array([lat]), np.array([lon]), np.array([0.0]))[0, :2]  # type: ignore[attr-defined]
        return np.array([xy[0], xy[1], h])

    lines = [at(n)[None] for n in PEAKS]
    for a, b, saddle_m, f in RIDGES:
        pa, pb = at(a), at(b)
        s = pa + f * (pb - pa)
        s[2] = saddle_m
        lines.append(np.stack([pa, s, pb]))
    return lines


def everest_elevation_m(frame: object, x_m: NDArray[np.float64],
                        y_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """Elevation AMSL [m], shape ``(len(y_m), len(x_m))``, of the synthetic Everest massif
    (module doc) on the grid of ``frame``'s map-frame axes ``x_m`` (east), ``y_m`` (north)."""
    x = np.asarray(x_m, dtype=np.float64)[None, :]
    y = np.asarray(y_m, dtype=np.float64)[:, None]
    z = np.full((y.shape[0], x.shape[1]), FLOOR_M)
    for line in _crest_polylines(frame):
        if len(line) == 1:
            d = np.hypot(x - line[0, 0], y - line[0, 1])
            zk = FLOOR_M + (line[0, 2] - FLOOR_M) * np.exp(-d / FLANK_M)
            np.maximum(z, zk, out=z)
            continue
        for p, q in zip(line[:-1], line[1:]):
            u = q[:2] - p[:2]
            t = np.clip(((x - p[0]) * u[0] + (y - p[1]) * u[1]) / float(u @ u), 0.0, 1.0)
            d = np.hypot(x - (p[0] + t * u[0]), y - (p[1] + t * u[1]))
            h = p[2] + t * (q[2] - p[2])
            np.maximum(z, FLOOR_M + (h - FLOOR_M) * np.exp(-d / FLANK_M), out=z)
    return z
