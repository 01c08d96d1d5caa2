"""Model-in-the-loop validation of a plan (4.4, 4.6): fly it with `shared.flight.simulate`.

The dense local path is flown by the eq. (5.9) plant of the aircraft profile ``params`` (the
scenario's, `gcs.gpp.scenario.Kinematics.params`; its climb and descent clamps, airspeed and roll
limit) with the L1 follower in the map's wind from ``t0_s``. Metrics of the simulated track (5.2): FT, LEN, SMOO, EEE and NCOL. Choices: SMOO is
computed on every 500th simulated sample (as the thesis does in 5.7.2, "due to low simulation
time step"); EEE is the simulated electrical energy (the integral of the plant's power); NCOL
counts simulated samples inside the obstacle map (terrain + NFZs with the bundle's margins, and
outside the map box). The FT bound is the scenario's explicit ``ft_max_s`` if given, else eq.
(5.11) over the global waypoints with the safety factor s_m and the same profile. A plan passes when NCOL = 0, FT is
within its bound and the simulated aircraft reached the last waypoint.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from shared.flight import TWIN_STRATOS, AircraftParams, simulate
from shared.flight.metrics import ft_bound_eq511_s, len_m, smoo
from shared.maps import MapBundle

SMOO_EVERY = 500


@dataclass(frozen=True)
class MilReport:
    ft_s: float
    ft_bound_s: float
    len_m: float
    smoo: float
    eee_wh: float
    ncol: int
    reached_goal: bool

    @property
    def passed(self) -> bool:
        return self.ncol == 0 and self.ft_s <= self.ft_bound_s and self.reached_goal

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["passed"] = self.passed
        return d


def count_collisions(bundle: MapBundle, pos_m: np.ndarray) -> int:
    return int(bundle.obstacle_map().count_collisions(pos_m))


def validate(local_path_m: np.ndarray, global_waypoints_m: np.ndarray, bundle: MapBundle, *,
             s_m: float = 2.5, ft_max_s: float | None = None, t0_s: float = 0.0,
             params: AircraftParams = TWIN_STRATOS,
             progress: Callable[[int, int], None] | None = None) -> MilReport:
    """Simulate ``local_path_m (N, 3)`` and measure it; blocking (seconds for an hour of flight).
    ``progress(waypoint_index, n_waypoints)`` as in `shared.flight.simulate`."""
    traj = simulate(np.asarray(local_path_m, dtype=float)[:, :3], wind=bundle.wind, t0_s=t0_s,
                    params=params, progress=progress)
    pos = traj.pos_m
    thin = pos[::SMOO_EVERY]
    if len(thin) < 3 or not np.allclose(thin[-1], pos[-1]):
        thin = np.vstack([thin, pos[-1:]])
    bound = ft_max_s if ft_max_s is not None else ft_bound_eq511_s(
        np.asarray(global_waypoints_m, dtype=float)[:, :3], s_m, params)
    return MilReport(ft_s=traj.ft_s, ft_bound_s=float(bound), len_m=len_m(pos),
                     smoo=smoo(thin) if len(thin) >= 3 else 1.0, eee_wh=traj.energy_wh,
                     ncol=count_collisions(bundle, pos), reached_goal=bool(traj.reached_goal))
