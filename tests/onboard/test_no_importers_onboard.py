"""The onboard processes never load the ground station's file readers: the import graph of the
daemon and its LPP worker, and their use of a bundle with ground-referenced zones, wind time and
provenance, must not pull in rasterio, pyproj, xarray, eccodes, cfgrib, aerofiles or shapely."""

from __future__ import annotations

import subprocess
import sys

_HEAVY = ("rasterio", "pyproj", "xarray", "eccodes", "gribapi", "cfgrib", "aerofiles", "shapely",
          "gcs")

_PROBE = """
import sys
import numpy as np
import onboard.supervisor, onboard.lpp.worker, onboard.cli  # noqa: F401  (what the daemon imports)
from shared.geo import LocalFrame
from shared.maps import Airspace, MapBundle, Terrain, WindMap
from shared.maps.airspace import VerticalLimit, zone_with_limits
fr = LocalFrame(49.685, 19.19, 347.0)
t = Terrain.synthetic(fr, (49.65, 19.13, 49.82, 19.28), 300.0, seed=2)
z = zone_with_limits("uas", "uas", np.array([[0, 0], [2000, 0], [0, 2000.0]]),
                     VerticalLimit(0.0, "agl"), VerticalLimit(120.0, "agl"), t)
b = MapBundle(fr, (49.65, 19.13, 49.82, 19.28), t, Airspace((z,)), WindMap.constant([3, 1]),
              wind_t0_utc="2011-01-15T12:00Z", provenance={"terrain": {"files": []}})
b2 = MapBundle.from_bytes(b.to_bytes())
b2.obstacle_map().is_free(np.array([[100.0, 100.0, 900.0]]))
z.limits_amsl_m([100.0], [100.0], b2.terrain)
print(",".join(m for m in HEAVY if m in sys.modules or any(k.startswith(m + ".") for k in sys.modules)))
"""


def test_onboard_never_imports_the_ground_station_importers() -> None:
    probe = f"HEAVY = {_HEAVY!r}\n" + _PROBE
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         timeout=120, check=True)
    assert out.stdout.strip() == "", f"onboard loaded: {out.stdout.strip()} {out.stderr}"
