"""Adopting the autopilot's truth (issue 15 rows 7 and 9, the pure decisions the core will call)."""

from __future__ import annotations

from shared.plan import GeoPoint
from onboard.core import CoreConfig, MissionCore, MissionKind, MissionState, Mission
from onboard.core.recovery import (AutopilotTruth, Resume, adopt_autopilot_truth, adoption_snapshot,
                                   resume_after_reconnect)

S = MissionState
PTS = tuple(GeoPoint(49.7 + i * 1e-3, 19.2, 1200.0) for i in range(20))


def test_airborne_in_mission_is_never_idle() -> None:
    """Row 7: state.json garbage while the aircraft flies AUTO.MISSION -> MISSION at its item."""
    a = adopt_autopilot_truth(AutopilotTruth("MISSION", armed=True, in_air=True, mission_current_seq=7,
                                             mission_items=PTS))
    assert (a.state, a.current_seq, a.mission.points) == (S.MISSION, 7, PTS)
    assert "airborne in AUTO.MISSION at item 7" in a.reason


def test_other_autopilot_states() -> None:
    assert adopt_autopilot_truth(AutopilotTruth("RETURN_TO_LAUNCH", True, True, 3, PTS)).state is S.NAIVE_RTL
    assert adopt_autopilot_truth(AutopilotTruth("HOLD", True, True, 3, PTS)).state is S.HOLD
    assert adopt_autopilot_truth(AutopilotTruth("MISSION", True, True, 3, ())).state is S.HOLD  # nothing to fly
    assert adopt_autopilot_truth(AutopilotTruth("MANUAL", True, True, -1, ())).state is S.HOLD
    assert adopt_autopilot_truth(AutopilotTruth("HOLD", False, False, -1, PTS)).state is S.IDLE
    assert adopt_autopilot_truth(AutopilotTruth("MISSION", True, False, 0, PTS)).state is S.MISSION  # taking off
    a = adopt_autopilot_truth(AutopilotTruth("MISSION", True, True, 999, PTS))
    assert a.current_seq == len(PTS) - 1


def test_adoption_restores_a_core_that_returns_home_on_link_loss() -> None:
    from shared.plan import Waypoint
    cfg = CoreConfig(home=Waypoint(49.69, 19.19, 1100.0, 270.0))
    a = adopt_autopilot_truth(AutopilotTruth("MISSION", True, True, 5, PTS))
    core = MissionCore.restore(cfg, 0, adoption_snapshot(a))
    assert core.state is S.MISSION and core.current_seq == 5 and core.mission.points == PTS
    from shared.plan import Pose
    from onboard.core import LinkChanged, LinkState, Telemetry, VehicleState
    v = VehicleState(connected=True, pose=Pose(49.705, 19.2, 1200.0, 0.0, 22.0), flight_mode="MISSION", armed=True,
                     in_air=True, mission_current_seq=5, mission_total=len(PTS))
    ensure = core.step(1, Telemetry(v)).actions
    assert [type(x).__name__ for x in ensure] == ["EnsureMission"]           # keeps the autopilot's mission
    step = core.step(2, LinkChanged(LinkState.LOST))
    assert core.state is S.RTH_PLANNING
    assert any(type(x).__name__ == "RequestPlanning" for x in step.actions)


def test_autopilot_restarted_mid_mission_gets_it_back_at_the_right_item() -> None:
    """Row 9: the autopilot forgot its mission (restarted, loitering at item 0 of nothing)."""
    m = Mission(MissionKind.PLAN, PTS, "p-1")
    r = resume_after_reconnect(S.MISSION, m, 12, AutopilotTruth("HOLD", True, True, -1, ()))
    assert r == Resume(m, 12, True)
    # It kept our mission and flew on to 14 while apart: continue at 14, nothing to re-upload.
    assert resume_after_reconnect(S.MISSION, m, 12, AutopilotTruth("MISSION", True, True, 14, PTS)) is None
    # It kept the mission but paused: restart at the later of the two items.
    assert resume_after_reconnect(S.RTH, m, 12, AutopilotTruth("HOLD", True, True, 14, PTS)) == Resume(m, 14, True)
    # Loitering states keep the mission without starting it; IDLE has nothing to resume.
    assert resume_after_reconnect(S.HOLD, m, 12, AutopilotTruth("HOLD", True, True, -1, ())) == Resume(m, 12, False)
    assert resume_after_reconnect(S.IDLE, None, -1, AutopilotTruth("HOLD", True, True, -1, ())) is None
