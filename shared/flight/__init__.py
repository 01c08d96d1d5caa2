"""Flight models of Twin Stratos: envelope, Dubins airplane paths, the kinematic guidance model
of eq. (5.9) with the L1 follower, energy and path metrics. Pure, no I/O."""

from shared.flight.energy import WindField, eee_wh, isa_density_kg_m3, power_required_w
from shared.flight.envelope import TWIN_STRATOS_ENVELOPE, Envelope
from shared.flight.errors import FlightError
from shared.flight.guidance import PolylineTracker
from shared.flight.model import AircraftState
from shared.flight.params import TWIN_STRATOS, AircraftParams
from shared.flight.sim import FlightSim, Trajectory, simulate

__all__ = [
    "TWIN_STRATOS", "TWIN_STRATOS_ENVELOPE", "AircraftParams", "AircraftState", "Envelope",
    "FlightError", "FlightSim", "PolylineTracker", "Trajectory", "WindField", "eee_wh",
    "isa_density_kg_m3", "power_required_w", "simulate",
]
