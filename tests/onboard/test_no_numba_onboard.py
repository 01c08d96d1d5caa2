"""The onboard processes must not load numba (~60 MB resident each, issue 7's memory budget):
only the ground station's batch queries ask for the compiled kernels. Nor matplotlib, scipy or
cma, which the aircraft's install (`stratos-app[onboard]`) does not even hold (issue 18)."""

from __future__ import annotations

import subprocess
import sys

_PROBE = """
import sys
import numpy as np
import onboard.supervisor, onboard.lpp.worker  # noqa: F401  (what the daemon imports)
import onboard.cli.cmd_run, onboard.cli.cmd_check_config, onboard.adapters.journal  # noqa: F401
import onboard.adapters.endpoints  # noqa: F401
from shared.flight.dubins import dubins_airplane_sample, dubins_path_through
from shared.flight.envelope import TWIN_STRATOS_ENVELOPE as env
from shared.maps import WindMap
rng = np.random.default_rng(0)
s = np.column_stack([rng.uniform(-3e3, 3e3, (200, 2)), rng.uniform(500, 900, 200),
                     rng.uniform(0, 6, 200)])
g = np.column_stack([rng.uniform(-3e3, 3e3, (200, 2)), rng.uniform(500, 900, 200),
                     rng.uniform(0, 6, 200)])
dubins_airplane_sample(s, g, env, 50.0)
dubins_path_through(np.concatenate([s[:5], g[:5]]), env, 100.0)
w = WindMap.synthetic((0, 1e4), (0, 1e4), (0, 8000), (0, 43200), seed=1)
w.wind_enu_mps_at(s[:, :3], 100.0)
print(sorted({m.split(".")[0] for m in sys.modules} & {"numba", "llvmlite", "matplotlib", "scipy", "cma"}))
"""


def test_default_dubins_and_scalar_time_wind_do_not_load_ground_station_packages() -> None:
    out = subprocess.run([sys.executable, "-c", _PROBE], capture_output=True, text=True,
                         timeout=120, check=True)
    assert out.stdout.strip() == "[]", out.stderr
