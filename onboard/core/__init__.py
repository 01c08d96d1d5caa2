"""Synchronous decisions of the daemon (no I/O, no asyncio): link monitor, plan checker, mission core."""

from onboard.core.link import LinkEvent, LinkMonitor, LinkState, LinkStatus
from onboard.core.mission import CoreConfig, MissionCore, MissionStatus
from onboard.core.mission.model import (AIRBORNE, Action, ActionDone, AutopilotAction, CancelPlanning,
                                        CommandReceived, DownloadMission, EnsureMission, Event, HoldPosition,
                                        LinkChanged, MapUpdated, Mission, MissionKind, MissionState, NaiveRtl,
                                        PathChecker, Persist, PlanKind, PlannerResult, PlanReceived, RequestPlanning,
                                        SetCurrentItem, StartMission, Step, Telemetry, Tick, Transition,
                                        UploadMission, VehicleState)

__all__ = ["AIRBORNE", "Action", "ActionDone", "AutopilotAction", "CancelPlanning", "CommandReceived", "CoreConfig",
           "DownloadMission", "EnsureMission", "Event", "HoldPosition", "LinkChanged", "LinkEvent", "LinkMonitor",
           "LinkState", "LinkStatus", "MapUpdated", "Mission", "MissionCore", "MissionKind", "MissionState",
           "MissionStatus", "NaiveRtl", "PathChecker", "Persist", "PlanKind", "PlannerResult", "PlanReceived",
           "RequestPlanning", "SetCurrentItem", "StartMission", "Step", "Telemetry", "Tick", "Transition",
           "UploadMission", "VehicleState"]
