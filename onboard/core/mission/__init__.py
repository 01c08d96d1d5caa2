"""The mission core (sans-I/O), shaped like PX4's navigator: `MissionCore` and its units.

==================  ==========================================================================
module              concern
==================  ==========================================================================
``core``            `MissionCore`: shared state, event dispatch, the primitives the units use
``model``           the values in and out: events, actions, missions, vehicle state, `Step`
``config``          `CoreConfig`, the decision parameters
``transitions``     `StateMachine` and the transition tables (who reacts to what)
``goals``           goal tracking, progress along the mission, the first mission item, map checks
``policy``          the planning policy: start pose, result judgement, the escalation table
``ledger``          the autopilot action ledger: deferred / in-flight actions and their retries
``snapshot``        what survives a restart, and how a restored core carries on
``reconnect``       the autopilot's (re)connections and restarts; adopting its truth when the state is lost
``commands``        plans and operator commands: acceptance rules and what the core does
``status``          `MissionStatus`, the frozen status published after every step
``geometry``        small-distance WGS84 geometry (look-ahead, cross-track, first item ahead)
==================  ==========================================================================
"""

from onboard.core.mission.config import CoreConfig
from onboard.core.mission.core import MissionCore
from onboard.core.mission.status import MissionStatus

__all__ = ["CoreConfig", "MissionCore", "MissionStatus"]
