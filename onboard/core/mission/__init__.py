"""The mission core (sans-I/O), shaped like PX4's navigator: `MissionCore` and its units.

====================  ==========================================================================
module                concern
====================  ==========================================================================
``core``              `MissionCore`: shared state, event dispatch, the primitives the units use
``model``             the values in and out: events, actions, `Step` (re-exports ``values``)
``values``            mission state, plan / mission kinds, `PathChecker`, `Mission`, `VehicleState`
``autopilot_events``  mode changes the daemon did not ask for: stand-down and taking over again
``autopilot_params``  the autopilot parameters checked at every connection (set / refuse / warn)
``faults``            GPS loss, frozen telemetry, the energy reserve of the return home
``gates``             refusals before the mission logic (parameters, energy), take-over by command
``notices``           operator notices (STATUSTEXT): severity per event, rate limit
``config``            `CoreConfig`, the decision parameters
``transitions``       `StateMachine` and the transition tables (who reacts to what)
``goals``             goal tracking, progress along the mission, the first mission item, map checks
``policy``            the planning policy: start pose, result judgement, the escalation table
``ledger``            the autopilot action ledger: deferred / in-flight actions and their retries
``snapshot``          what survives a restart, and how a restored core carries on
``reconnect``         autopilot (re)connections and restarts; adopting its truth on a lost state
``commands``          plans and operator commands: acceptance rules and what the core does
``status``            `MissionStatus`, the frozen status published after every step
``geometry``          small-distance WGS84 geometry (look-ahead, cross-track, first item ahead)
====================  ==========================================================================
"""

from onboard.core.mission.config import CoreConfig
from onboard.core.mission.core import MissionCore
from onboard.core.mission.status import MissionStatus

__all__ = ["CoreConfig", "MissionCore", "MissionStatus"]
