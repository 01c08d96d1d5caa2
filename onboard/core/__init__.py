"""Synchronous decisions of the daemon (no I/O, no asyncio): link monitor and mission state machine."""

from onboard.core.link import LinkEvent, LinkMonitor, LinkState, LinkStatus
from onboard.core.mission import CoreConfig, MissionCore
from onboard.core.model import (AIRBORNE, Action, ActionDone, CancelPlanning, CommandReceived, EnsureMission,
                                HoldPosition, LinkChanged, MapUpdated, Mission, MissionKind, MissionState, NaiveRtl,
                                PathChecker, Persist, PlanKind, PlannerResult, PlanReceived, RequestPlanning,
                                StartMission, Step, Telemetry, Tick, Transition, UploadMission, VehicleState)

__all__ = ["AIRBORNE", "Action", "ActionDone", "CancelPlanning", "CommandReceived", "CoreConfig", "EnsureMission",
           "HoldPosition", "LinkChanged", "LinkEvent", "LinkMonitor", "LinkState", "LinkStatus", "MapUpdated",
           "Mission", "MissionCore", "MissionKind", "MissionState", "NaiveRtl", "PathChecker", "Persist", "PlanKind",
           "PlannerResult", "PlanReceived", "RequestPlanning", "StartMission", "Step", "Telemetry", "Tick",
           "Transition", "UploadMission", "VehicleState"]
