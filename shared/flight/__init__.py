"""Flight models of Twin Stratos: envelope, Dubins airplane paths, the kinematic guidance model
of eq. (5.9) with the L1 follower, energy and path metrics. Pure, no I/O."""

from shared.flight.dubins import (DubinsAirplanePath, dubins_airplane_lengths,
                                  dubins_airplane_path, dubins_airplane_sample,
                                  dubins_path_through)
from shared.flight.energy import WindField, eee_wh, isa_density_kg_m3, power_required_w
from shared.flight.envelope import Envelope
from shared.flight.errors import FlightError
from shared.flight.guidance import PolylineTracker
from shared.flight.metrics import (eee_path_wh, ft_bound_eq511_s, ft_bound_s, ft_s, len_m, ncol,
                                   npts, smoo)
from shared.flight.model import AircraftState
from shared.flight.params import TWIN_STRATOS, TWIN_STRATOS_ENVELOPE, AircraftParams
from shared.flight.sim import FlightSim, Trajectory, simulate

__all__ = [
    "TWIN_STRATOS", "TWIN_STRATOS_ENVELOPE", "AircraftParams", "AircraftState",
    "DubinsAirplanePath", "Envelope", "FlightError", "FlightSim", "PolylineTracker", "Trajectory",
    "WindField", "dubins_airplane_lengths", "dubins_airplane_path", "dubins_airplane_sample",
    "dubins_path_through", "eee_path_wh", "eee_wh", "ft_bound_eq511_s", "ft_bound_s", "ft_s",
    "isa_density_kg_m3", "len_m", "ncol", "npts", "power_required_w", "simulate", "smoo",
]
