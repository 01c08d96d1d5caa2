"""PNG plots of a map bundle: hillshaded terrain, no-fly-zone outlines, wind arrows, paths.

Uses matplotlib's object API with the Agg canvas (no pyplot, no display, no global state), so it
is safe to call from a CLI, a test or a worker thread. Axes are the map frame in kilometres
(x east, y north from the map origin); the origin is marked with a cross (as in Fig. 3.3).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LightSource, ListedColormap, Normalize
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from shared.maps.bundle import MapBundle

__all__ = ["plot_map_png"]

_ARROWS_PER_SIDE = 14          # wind arrows along the longer side of the map


def plot_map_png(bundle: MapBundle, path: str | Path, *, title: str | None = None,
                 wind_alt_amsl_m: float | None = None, t_s: float = 0.0,
                 paths_m: Sequence[ArrayLike] = (), path_labels: Sequence[str] = (),
                 dpi: int = 120) -> Path:
    """Write a PNG of the bundle's layers to ``path``; returns the path.

    Terrain: elevation colours with a hillshade (sun from the north-west). Airspace: each zone's
    polygon (red) labelled with its id and ceiling. Wind: arrows of the wind blowing *towards*
    at ``wind_alt_amsl_m`` (default: 300 m above the highest terrain) and time ``t_s``.
    ``paths_m``: optional map-frame polylines (N, 2+) drawn on top (e.g. a planned path).
    """
    t = bundle.terrain
    x0, x1, y0, y1 = t.bounds_m
    extent_km = (x0 / 1e3, x1 / 1e3, y0 / 1e3, y1 / 1e3)
    aspect = (y1 - y0) / (x1 - x0)
    fig = Figure(figsize=(8.0, float(np.clip(6.4 * aspect + 1.0, 4.0, 12.0))), dpi=dpi,
                 layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)

    z = t.elev_m.astype(np.float64)
    dx, dy = t.spacing_m
    ls = LightSource(azdeg=315.0, altdeg=45.0)
    # The land part of matplotlib's "terrain" map (its first quarter is sea blue).
    cmap = ListedColormap(colormaps["terrain"](np.linspace(0.25, 1.0, 256)), name="land")
    zmin, zmax = float(z.min()), float(z.max())
    norm = Normalize(vmin=zmin, vmax=max(zmax, zmin + 1.0))
    rgb = ls.shade(z, cmap=cmap, norm=norm, blend_mode="soft", vert_exag=1.0, dx=dx, dy=dy)
    ax.imshow(rgb, origin="lower", extent=extent_km, interpolation="bilinear")
    sm = ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=ax, shrink=0.8, label="terrain elevation [m AMSL]")
    levels = np.arange(np.ceil(zmin / 100.0) * 100.0, zmax, 100.0)
    if levels.size:
        ax.contour(t.x_m / 1e3, t.y_m / 1e3, z, levels=levels, colors="k", linewidths=0.3,
                   alpha=0.35)

    if bundle.airspace is not None:
        for zone in bundle.airspace.zones:
            poly = np.vstack([zone.polygon_m, zone.polygon_m[:1]]) / 1e3
            ax.fill(poly[:, 0], poly[:, 1], facecolor=(1.0, 0.0, 0.0, 0.15), edgecolor="red",
                    linewidth=1.6)
            top = (float(zone.polygon_m[:, 0].mean()) / 1e3, float(zone.polygon_m[:, 1].max()) / 1e3)
            ax.annotate(f"{zone.id}\n{zone.limit_text()}", top, color="darkred",
                        fontsize=7, ha="center", va="bottom")

    wind_note = ""
    if bundle.wind is not None:
        alt = zmax + 300.0 if wind_alt_amsl_m is None else float(wind_alt_amsl_m)
        step = max(x1 - x0, y1 - y0) / _ARROWS_PER_SIDE
        gx, gy = np.meshgrid(np.arange(x0 + step / 2, x1, step), np.arange(y0 + step / 2, y1, step))
        pts = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, alt)], axis=1)
        w = bundle.wind.wind_enu_mps_at(pts, t_s)
        speed = np.hypot(w[:, 0], w[:, 1])
        q = ax.quiver(pts[:, 0] / 1e3, pts[:, 1] / 1e3, w[:, 0], w[:, 1], speed, cmap="cool",
                      width=0.004, scale_units="inches", scale=max(float(speed.max()), 1e-3) * 2.5)
        ax.quiverkey(q, 0.9, 1.015, float(np.round(speed.max(), 1)) or 1.0,
                     f"{speed.max():.1f} m/s", labelpos="W", coordinates="axes",
                     fontproperties={"size": 7})
        wind_note = f", wind at {alt:.0f} m AMSL, t = {t_s:g} s"

    for k, line in enumerate(paths_m):
        p = np.asarray(line, dtype=np.float64)
        label = path_labels[k] if k < len(path_labels) else None
        ax.plot(p[:, 0] / 1e3, p[:, 1] / 1e3, linewidth=1.5, label=label)
    if path_labels:
        ax.legend(loc="lower right", fontsize=7)

    ax.plot([0.0], [0.0], marker="x", color="k", markersize=8)
    ax.set_xlim(extent_km[0], extent_km[1])
    ax.set_ylim(extent_km[2], extent_km[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x east [km]")
    ax.set_ylabel("y north [km]")
    from gcs.adapters.plan_plot import plot_title
    ax.set_title(plot_title(bundle, (title or f"map {bundle.bundle_id}")) + wind_note, fontsize=9,
                 loc="left")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format="png")
    return out
