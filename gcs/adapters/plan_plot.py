"""PNG of a plan: top view over the terrain with NFZs, wind and the measurement area, and the
altitude profile with the terrain below it (matplotlib, Agg backend, no display needed)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def plot_title(bundle: Any, title: str) -> str:
    """``title`` with the terrain source, and a SYNTHETIC TERRAIN warning when it is synthetic
    (every plot of a synthetic map says so)."""
    t = bundle.terrain
    head = "SYNTHETIC TERRAIN (not real ground) - " if bundle.synthetic_terrain else ""
    when = f", wind t=0 {bundle.wind_t0_utc}" if getattr(bundle, "wind_t0_utc", None) else ""
    return f"{head}{title}\nterrain {t.source}{when}".strip()


def plot_plan(path: str | Path, bundle: Any, local_path_m: np.ndarray, control_poses_m: np.ndarray,
              polygon: Any = None, center_xy: np.ndarray | None = None, title: str = "",
              track_m: np.ndarray | None = None) -> Path:
    """Write the figure to ``path`` and return it. ``track_m`` (optional) is a simulated track."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = bundle.terrain
    lp = np.asarray(local_path_m, dtype=float)
    cp = np.asarray(control_poses_m, dtype=float)
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(9, 11), gridspec_kw={"height_ratios": [3, 1]})
    km = 1e-3
    ext = [t.x_m[0] * km, t.x_m[-1] * km, t.y_m[0] * km, t.y_m[-1] * km]
    im = ax.imshow(t.elev_m, origin="lower", extent=ext, cmap="terrain", alpha=0.85)
    fig.colorbar(im, ax=ax, label="terrain [m AMSL]", shrink=0.8)
    if bundle.airspace is not None:
        for z in bundle.airspace.zones:
            p = np.vstack([z.polygon_m, z.polygon_m[:1]]) * km
            ax.fill(p[:, 0], p[:, 1], color="red", alpha=0.3)
            ax.plot(p[:, 0], p[:, 1], color="red", lw=1)
            ax.text(p[:, 0].mean(), p[:, 1].mean(), f"{z.id}\n{z.limit_text()}",
                    color="darkred", fontsize=7, ha="center")
    if bundle.wind is not None:
        gx, gy = np.meshgrid(np.linspace(t.x_m[0], t.x_m[-1], 9)[1:-1],
                             np.linspace(t.y_m[0], t.y_m[-1], 9)[1:-1])
        z = float(np.median(lp[:, 2]))
        q = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])
        w = bundle.wind.wind_enu_mps_at(q, 0.0)
        qv = ax.quiver(q[:, 0] * km, q[:, 1] * km, w[:, 0], w[:, 1], color="navy", alpha=0.7)
        ax.quiverkey(qv, 0.98, -0.06, 5.0, f"wind 5 m/s at {z:.0f} m", labelpos="W",
                     fontproperties={"size": 7})
    if polygon is not None and center_xy is not None:
        v = polygon.vertices(center_xy)
        v = np.vstack([v, v[:1]]) * km
        ax.fill(v[:, 0], v[:, 1], color="cyan", alpha=0.2)
        ax.plot(v[:, 0], v[:, 1], color="teal", lw=1, ls="--", label="measurement polygon")
    if bundle.pollution is not None and hasattr(bundle.pollution, "center_m"):
        c = bundle.pollution.center_m
        ax.plot(c[0] * km, c[1] * km, "o", color="blue", ms=9, label="pollution peak")
    ax.plot(lp[:, 0] * km, lp[:, 1] * km, color="k", lw=1.2, label="planned path")
    if track_m is not None:
        ax.plot(track_m[:, 0] * km, track_m[:, 1] * km, color="orange", lw=0.8, label="simulated")
    ax.plot(cp[1:-1, 0] * km, cp[1:-1, 1] * km, "o", color="gold", ms=4, mec="k", label="control waypoints")
    ax.plot(cp[0, 0] * km, cp[0, 1] * km, "^", color="red", ms=10, label="start")
    ax.plot(cp[-1, 0] * km, cp[-1, 1] * km, "v", color="green", ms=10, label="goal")
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(plot_title(bundle, title), fontsize=9)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(lp[:, :2], axis=0), axis=1))] * km
    ground = t.elevation_m(lp[:, 0], lp[:, 1])
    bx.fill_between(s, np.nan_to_num(ground, nan=float(t.elev_m.min())), float(t.elev_m.min()) - 50,
                    color="sienna", alpha=0.6, label="terrain below")
    bx.plot(s, lp[:, 2], color="k", label="planned altitude")
    bx.plot(s, ground + bundle.margin_v_m, color="sienna", ls=":", lw=0.8, label="terrain + margin")
    bx.set_xlabel("distance along the path [km]")
    bx.set_ylabel("altitude [m AMSL]")
    bx.legend(fontsize=7)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
