"""`MissionCore`: the mission state machine of the onboard daemon (sans-I/O).

``MissionCore.step(now_ns, event) -> Step`` is the whole interface: events in (plan received, map
updated, link changed, telemetry, command, planner result, action done, tick), actions out (upload
/ start / set current item / hold / naive RTL for the autopilot, planning requests for the LPP,
snapshots to persist) plus, for requests, the reply to the GCS; after every step ``status`` holds
the frozen `MissionStatus` the core publishes. Time is injected (monotonic ns); nothing here
blocks, sleeps or touches the network, so every behaviour is tested with a fake clock.

Shaped like PX4's navigator: `MissionCore` owns the shared state, dispatches each event and
offers the primitives (``go``, ``send``, ``upload``, ``plan_to``, ``rth``, ...) that the units of
each concern use, as PX4's modes use the navigator: the state machine and its tables
(`transitions`), goal tracking, progress and the first mission item (`goals`), the planning policy
and its escalation table (`policy`), the autopilot action ledger (`ledger`), snapshots
(`snapshot`), the autopilot's (re)connections and a lost state (`reconnect`), plans and commands
from the ground (`commands`). Behaviours:

- A plan is accepted when `commands.plan_refusal` finds nothing; it is uploaded at once (READY)
  and started on ``start``; a new plan while airborne replaces the mission at once; the same plan
  again is acknowledged without a new upload.
- A map update that blocks the path ahead re-plans from the pose ``lookahead_s`` ahead to the next
  free global waypoint beyond the blocked item; the mission keeps flying meanwhile and the result
  is swapped in without a gap (the new path + the rest of the plan after that waypoint).
- GCS link LOST (after the monitor's grace time) while airborne: plan a terrain/NFZ-safe return to
  the configured home / landing approach pose, upload it and fly it.
- A failed plan holds and retries, then escalates (`policy.ESCALATION`: REPLAN/GOTO -> RTH -> the
  autopilot's naive RTL).
- Commands ``set_goal`` / ``replan`` / ``goto`` / ``rth`` / ``hold`` / ``resume`` / ``start``;
  optional periodic re-planning every ``replan_period_s`` (AdaptiveLPP2) and re-planning after a
  deviation of more than ``deviation_m`` from the path.
- A mission flown at once starts at the first item still ahead of the aircraft
  (`goals.first_item`), chosen when it is uploaded and checked again when the autopilot confirms
  the upload (the aircraft may have passed items during the transfer); adapters only set it.
- Autopilot disconnected: the state is kept and autopilot actions wait in the ledger. Every
  (re)connection or restart of the autopilot ensures the core's mission at the right item and
  reads its parameters again; a core started without a usable state adopts the autopilot's truth
  (`reconnect`, the one telemetry path: it also feeds `autopilot_events` and `faults`).
- A mode change the daemon did not ask for stands it down (`autopilot_events`); its parameters
  are checked at every connection (`autopilot_params`); GPS loss, frozen telemetry and the energy
  reserve have their own behaviour (`faults`); requests pass `gates` first; every transition and
  decision an operator should see is a rate-limited STATUSTEXT notice (`notices`).
"""

from __future__ import annotations

import itertools
import logging
from typing import Any

from shared.plan import Plan, Reply, Waypoint
from onboard.core.link import LinkState
import onboard.core.mission.geometry as geo
from onboard.core.mission import (autopilot_events, autopilot_params, faults, gates, goals, ledger, notices, policy,
                                  reconnect, snapshot, standby)
from onboard.core.mission.config import CoreConfig
from onboard.core.mission.goals import GoalTracker
from onboard.core.mission.ledger import ActionLedger
from onboard.core.mission.model import (Action, ActionDone, AutopilotAction, AutopilotParams, CancelPlanning,
                                        CommandReceived, Event, HoldPosition, LinkChanged, MapRejected, MapUpdated,
                                        Mission, MissionState, PathChecker, Persist, PlanKind, PlannerResult,
                                        PlanReceived, Step, Telemetry, Tick, UploadMission, VehicleState)
from onboard.core.mission.policy import PlanningPolicy, Request
from onboard.core.mission.snapshot import Snapshot
from onboard.core.mission.status import MissionStatus, status_of
from onboard.core.mission.transitions import RTH_ON_LINK_LOSS, StateMachine

log = logging.getLogger(__name__)

S = MissionState


class MissionCore:
    """The decision logic. Not thread safe: one owner calls ``step`` (other tasks read ``status``).

    The methods below ``step`` / ``snapshot`` / ``restore`` are the primitives the units of this
    package call while a step runs; nothing outside `onboard.core.mission` calls them.
    """

    def __init__(self, config: CoreConfig, now_ns: int) -> None:
        self.cfg = config
        self.machine = StateMachine()
        self.tracker = GoalTracker()
        self.policy = PlanningPolicy(config)
        self.ledger = ActionLedger(stamp=lambda a: autopilot_events.stamp(self, a))
        self.modes = autopilot_events.ModeWatch()
        self.faults = faults.FaultState(config.faults)
        self.params = autopilot_params.ParamState()
        self.notices = notices.Notices()
        self.standby = standby.StandbyReturn()       # the return home kept ready (`standby`)
        self.plan: Plan | None = None
        self.mission: Mission | None = None          # what the autopilot has (or will get)
        self.current_seq = -1                        # the mission item being flown to
        self.map_bundle_id = self.map_checksum = self.mission_map_id = ""   # the last: `mission`'s map
        self.checker: PathChecker | None = None
        self.link = LinkState.SUSPECT
        self.vehicle = VehicleState()
        self.last_replan_ns = now_ns
        self.adopter = reconnect.Adopter()           # adopt the autopilot's truth (state lost)
        self.now_ns = now_ns
        self._ids = itertools.count(1)
        self._out: list[Action] = []
        self._dirty = False
        self.status: MissionStatus = status_of(self)

    @property
    def state(self) -> MissionState:
        return self.machine.state

    @property
    def reason(self) -> str:
        return self.machine.reason

    @property
    def planning(self) -> bool:
        return self.policy.running is not None

    def step(self, now_ns: int, event: Event) -> Step:
        """Decide on ``event`` at ``now_ns``: the actions, the reply (for plans and commands) and
        the transitions it made; ``status`` is then the core's new published status."""
        self.now_ns, self._out, self._dirty = now_ns, [], False
        reply: Reply | None = None
        match event:
            case PlanReceived():
                reply = gates.on_request(self, event.plan)
            case CommandReceived():
                reply = gates.on_request(self, event.command)
            case MapUpdated():
                goals.on_map(self, event)
            case Telemetry():
                self._on_telemetry(event.vehicle)
            case LinkChanged():
                self._on_link(event.state)
            case PlannerResult():
                standby.on_result(self, event) or policy.on_result(self, event)
            case ActionDone():
                ledger.on_done(self, event)
                reconnect.on_done(self, event)
            case Tick():
                self._on_tick()
            case AutopilotParams():
                autopilot_params.on_params(self, event)
            case MapRejected():
                self.notify("WARNING", f"map rejected: {event.reason}")
            case _:
                raise TypeError(f"event: {type(event).__name__} is not a mission event")
        transitions = self.machine.take()
        for tr in transitions:
            self.notify(*notices.transition_notice(tr))
        if self._dirty:
            self._out.append(Persist(self.snapshot()))
        self.status = status_of(self)
        return Step(tuple(self._out), reply, transitions)

    def snapshot(self) -> dict[str, Any]:
        """JSON-ready state to persist (`snapshot.Snapshot`)."""
        return Snapshot(self.state, self.reason, self.plan, self.mission, tuple(self.tracker.goals),
                        self.current_seq, self.map_bundle_id, self.map_checksum).to_dict()

    @classmethod
    def restore(cls, config: CoreConfig, now_ns: int, snap: dict[str, Any]) -> MissionCore:
        """A core resuming a persisted snapshot (after a crash or restart): `snapshot.resume`."""
        core = cls(config, now_ns)
        snapshot.resume(core, Snapshot.from_dict(snap))
        core.status = status_of(core)
        return core

    @classmethod
    def lost(cls, config: CoreConfig, now_ns: int, why: str) -> MissionCore:
        """A core without a usable state: it adopts the autopilot's truth (`reconnect.lost`)."""
        return reconnect.lost(cls(config, now_ns), why)

    # ------------------------------------------------------------- primitives for the units
    def new_id(self) -> int:
        return next(self._ids)

    def touch(self) -> None:
        """The persisted part changed: this step ends with a `Persist`."""
        self._dirty = True

    def emit(self, *actions: Action) -> None:
        self._out.extend(actions)

    def notify(self, severity: str, text: str) -> None:
        """Tell the operator (STATUSTEXT), within the rate limit (`notices.Notices`)."""
        n = self.notices.say(self.now_ns, severity, text)
        if n is not None:
            self._out.append(n)

    def go(self, new: MissionState, cause: str, reason: str) -> None:
        """Enter (or stay in) ``new`` with ``reason`` (`transitions.StateMachine.go`); persisted."""
        self._dirty = True
        self.machine.go(self.now_ns, new, cause, reason, plan_id=self.plan.plan_id if self.plan else None,
                        current_seq=self.current_seq)

    def send(self, action: AutopilotAction) -> None:
        """An autopilot action, now or when the autopilot is back (`ledger.ActionLedger`)."""
        self._out += self.ledger.send(action, self.vehicle.connected)

    def upload(self, mission: Mission, start: bool, first_part: int = 0) -> None:
        """Give ``mission`` to the autopilot; flown at once from the first item still ahead (its
        ``first_part`` first), else it waits (in Mission mode PX4 would fly it at once: hold first)."""
        if not start and self.vehicle.in_air and self.vehicle.flight_mode == "MISSION":
            self.hold()
        self.mission, self.mission_map_id = mission, self.map_bundle_id
        self.current_seq = goals.first_item(self.vehicle.pose, mission.points) if start else 0
        self.tracker.remap(mission.points)
        self.send(UploadMission(self.new_id(), mission, start, self.current_seq, first_part=first_part))
        if start:
            self.ledger.forget("mode")

    def hold(self) -> None:
        """Loiter here at a safe altitude (`geometry.hold_alt_m`)."""
        self.send(HoldPosition(self.new_id(), geo.hold_alt_m(self.vehicle.pose, self.cfg.hold_min_alt_amsl_m,
                                                                self.checker)))

    def plan_to(self, req: Request, cause: str) -> None:
        """Ask the planner for a path from the pose ahead to ``req.goal`` (`policy.plan_to`)."""
        policy.plan_to(self, req, cause)

    def cancel_planning(self) -> None:
        """Cancel the running request and forget any pending retry."""
        rid = self.policy.cancel()
        if rid is not None:
            self._out.append(CancelPlanning(rid))

    def rth(self, cause: str) -> None:
        """Plan the terrain / NFZ-safe return to the configured home pose."""
        self.plan_to(Request(PlanKind.RTH, self.cfg.home, None, 0), cause)

    def next_goal(self, beyond_seq: int | None = None, after: int | None = None) -> tuple[Waypoint, int] | None:
        """The next free goal beyond item ``beyond_seq`` (default: the one being flown to counts)."""
        return self.tracker.next(self.current_seq - 1 if beyond_seq is None else beyond_seq, self.checker, after)

    def replan_next(self, cause: str, beyond_seq: int | None = None, after: int | None = None) -> bool:
        """Re-plan to the next free goal; False (nothing asked) when none is left."""
        nxt = self.next_goal(beyond_seq, after)
        if nxt is not None:
            self.plan_to(Request(PlanKind.REPLAN, nxt[0], nxt[1], 0), cause)
        return nxt is not None

    # ------------------------------------------------------------ the core's own handlers
    def _on_telemetry(self, v: VehicleState) -> None:
        reconnect.on_vehicle(self, v)
        if v.connected and self.mission is not None:
            goals.on_progress(self, v, self.mission)

    def _on_link(self, state: LinkState) -> None:
        old, self.link = self.link, state
        if state is old:
            return
        if state is LinkState.LOST and self.state in RTH_ON_LINK_LOSS:
            standby.fly(self, "link_lost") or self.rth("link_lost")
        elif state is LinkState.LOST:
            log.info("gcs link lost in %s: no action", self.state.value,
                     extra={"event": "link_lost_ignored", "state": self.state.value})
        elif state is LinkState.UP:
            log.info("gcs link up", extra={"event": "link_up", "state": self.state.value})

    def _on_tick(self) -> None:
        faults.on_tick(self)
        self._out += self.ledger.due(self.now_ns, self.vehicle.connected, self.new_id)
        reconnect.on_tick(self)
        retry = self.policy.due(self.now_ns)
        if retry is not None:
            self.plan_to(retry, "retry")
        elif (self.cfg.replan_period_s > 0 and self.state is S.MISSION and not self.planning
                and self.now_ns - self.last_replan_ns >= int(self.cfg.replan_period_s * 1e9)):
            self.last_replan_ns = self.now_ns
            self.replan_next("periodic")
        standby.maybe_plan(self)

