"""Issue 15 rows 7 and 9 in the core (sans-I/O, fake clock): adopting the autopilot's truth when
the state is lost, and ensuring the mission on every (re)connection and restart of the autopilot."""

from __future__ import annotations

from dataclasses import replace

from shared.plan import Command, GeoPoint
from shared.planning import PlannerStatus
from onboard.core import (ActionDone, CommandReceived, DownloadMission, EnsureMission, HoldPosition, LinkChanged,
                          LinkState, MapUpdated, Mission, MissionCore, MissionKind, MissionState, NaiveRtl, PlanKind,
                          PlannerResult, PlanReceived, RequestPlanning, Telemetry, Tick, UploadMission)
from onboard.core.mission.autopilot_params import ParamPolicy
from onboard.core.mission.model import ReadParams
from onboard.core.recovery import AutopilotTruth, Resume, adopt_autopilot_truth, resume_after_reconnect

from core_fixtures import DLON, HOME, LON0, BoxChecker, make_plan, vehicle
from test_mission import path_to

S = MissionState
PTS = tuple(GeoPoint(49.7 + i * 1e-3, 19.2, 1200.0) for i in range(20))


def of(step, cls):
    return [a for a in step.actions if isinstance(a, cls)]


# ------------------------------------------------------------------------------ pure decisions
def test_airborne_in_mission_is_never_idle() -> None:
    """Row 7: state.json garbage while the aircraft flies AUTO.MISSION -> MISSION at its item."""
    a = adopt_autopilot_truth(AutopilotTruth("MISSION", armed=True, in_air=True, mission_current_seq=7,
                                             mission_items=PTS))
    assert (a.state, a.current_seq, a.mission.points) == (S.MISSION, 7, PTS)
    assert "airborne in AUTO.MISSION at item 7" in a.reason


def test_other_autopilot_states() -> None:
    assert adopt_autopilot_truth(AutopilotTruth("RETURN_TO_LAUNCH", True, True, 3, PTS)).state is S.NAIVE_RTL
    assert adopt_autopilot_truth(AutopilotTruth("HOLD", True, True, 3, PTS)).state is S.HOLD
    foreign = adopt_autopilot_truth(AutopilotTruth("MISSION", True, True, 3, ()))       # nothing we can fly again
    assert foreign.state is S.HOLD and "not a list of waypoints" in foreign.reason
    assert adopt_autopilot_truth(AutopilotTruth("MANUAL", True, True, -1, ())).state is S.HOLD
    assert adopt_autopilot_truth(AutopilotTruth("HOLD", False, False, -1, PTS)).state is S.IDLE
    assert adopt_autopilot_truth(AutopilotTruth("MISSION", True, False, 0, PTS)).state is S.MISSION  # taking off
    a = adopt_autopilot_truth(AutopilotTruth("MISSION", True, True, 999, PTS))
    assert a.current_seq == len(PTS) - 1


def test_resume_after_reconnect_decides_start_and_item() -> None:
    m = Mission(MissionKind.PLAN, PTS, "p-1")
    here = replace(vehicle(), pose=vehicle().pose.__class__(PTS[15].lat_deg, 19.2, 1200.0, 0.0, 22.0))
    assert resume_after_reconnect(S.MISSION, m, 12, None) == Resume(m, 12, True)
    assert resume_after_reconnect(S.RTH, m, 12, here.pose).current_seq > 12          # the first item still ahead
    assert resume_after_reconnect(S.HOLD, m, 12, here.pose) == Resume(m, 12, False)   # kept, not started
    assert resume_after_reconnect(S.NAIVE_RTL, m, 12, None) == Resume(m, 12, False)
    assert resume_after_reconnect(S.IDLE, None, -1, None) is None
    assert resume_after_reconnect(S.MISSION, m, 99, None).current_seq == len(PTS) - 1


# --------------------------------------------------------------------- row 7 in the mission core
def lost_core(cfg, clock) -> MissionCore:
    c = MissionCore.lost(cfg, clock(), "corrupt")
    c.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker()))
    assert c.state is S.IDLE and "asking the autopilot" in c.reason
    return c


def test_lost_state_adopts_the_mission_flown_and_returns_home_on_link_loss(cfg, clock) -> None:
    c = lost_core(cfg, clock)
    st = c.step(clock(), Telemetry(vehicle(seq=7, total=50)))
    (dl,) = of(st, DownloadMission)
    assert not of(st, EnsureMission) and not of(st, UploadMission)
    pts = make_plan().local_path
    st = c.step(clock(), ActionDone(dl.action_id, True, downloaded=pts))
    assert (c.state, c.current_seq, c.mission.points) == (S.MISSION, 7, pts)
    assert st.transitions[0].cause == "adopted" and st.actions             # persisted
    assert not of(st, UploadMission)                                      # the autopilot's mission is kept
    c.step(clock(1), Telemetry(vehicle(seq=9, total=50)))
    assert c.current_seq == 9                                             # progress is followed
    st = c.step(clock(), LinkChanged(LinkState.LOST))
    assert c.state is S.RTH_PLANNING and of(st, RequestPlanning)[0].kind is PlanKind.RTH


def test_adoption_waits_for_a_flight_mode_and_a_position(cfg, clock) -> None:
    """MAVSDK's first connected report can come before the HEARTBEAT's mode: the download (and
    the decision) waits for it, else "UNKNOWN" would be adopted as the truth (a HOLD)."""
    c = lost_core(cfg, clock)
    assert not of(c.step(clock(), Telemetry(replace(vehicle(seq=3), flight_mode="UNKNOWN"))), DownloadMission)
    assert not of(c.step(clock(), Telemetry(replace(vehicle(seq=3), pose=None))), DownloadMission)
    (dl,) = of(c.step(clock(), Telemetry(vehicle(seq=3))), DownloadMission)
    assert not of(c.step(clock(), Telemetry(vehicle(seq=4))), DownloadMission)      # one at a time
    c.step(clock(), ActionDone(dl.action_id, True, downloaded=make_plan().local_path))
    assert c.state is S.MISSION


def test_adoption_with_the_link_already_lost_returns_home_at_once(cfg, clock) -> None:
    c = lost_core(cfg, clock)
    c.step(clock(), LinkChanged(LinkState.LOST))                          # IDLE: nothing to do yet
    (dl,) = of(c.step(clock(), Telemetry(vehicle(seq=3))), DownloadMission)
    st = c.step(clock(), ActionDone(dl.action_id, True, downloaded=make_plan().local_path))
    assert c.state is S.RTH_PLANNING and of(st, RequestPlanning)


def test_failed_download_is_asked_again(cfg, clock) -> None:
    c = lost_core(cfg, clock)
    (dl,) = of(c.step(clock(), Telemetry(vehicle(seq=3))), DownloadMission)
    c.step(clock(), ActionDone(dl.action_id, False, "TIMEOUT"))
    assert not of(c.step(clock(1), Tick()), DownloadMission)
    (again,) = of(c.step(clock(1.5), Tick()), DownloadMission)
    c.step(clock(), ActionDone(again.action_id, True, downloaded=make_plan().local_path))
    assert c.state is S.MISSION


def test_adopted_on_the_ground_watches_for_a_take_off(cfg, clock) -> None:
    c = lost_core(cfg, clock)
    ground = replace(vehicle(seq=-1, total=0, mode="HOLD"), in_air=False, armed=False)
    (dl,) = of(c.step(clock(), Telemetry(ground)), DownloadMission)
    c.step(clock(), ActionDone(dl.action_id, True, downloaded=()))
    assert c.state is S.IDLE and "on the ground" in c.reason
    assert not of(c.step(clock(), Telemetry(ground)), DownloadMission)    # nothing changed
    flying = replace(ground, in_air=True, armed=True)                     # the telemetry was late, or it took off
    (dl,) = of(c.step(clock(), Telemetry(flying)), DownloadMission)
    c.step(clock(), ActionDone(dl.action_id, True, downloaded=()))
    assert c.state is S.HOLD and not c.adopter.wanted


def test_a_plan_received_while_adopting_wins(cfg, clock) -> None:
    c = lost_core(cfg, clock)
    (dl,) = of(c.step(clock(), Telemetry(vehicle(seq=3))), DownloadMission)
    plan = make_plan()
    assert c.step(clock(), PlanReceived(plan)).reply.accepted
    c.step(clock(), ActionDone(dl.action_id, True, downloaded=PTS))
    assert c.plan == plan and c.mission.points == plan.local_path and not c.adopter.wanted


def test_a_restored_core_does_not_adopt(core, cfg, clock) -> None:
    assert not of(core.step(clock(), Telemetry(vehicle(seq=3))), DownloadMission)


# -------------------------------------------------------------------- row 9 in the mission core
def flying(core, clock):
    """The plan uploaded and started, both confirmed by the autopilot, at item 12."""
    for ev in (PlanReceived(make_plan()), CommandReceived(Command("start"))):
        for a in core.step(clock(), ev).actions:
            if hasattr(a, "action_id"):
                core.step(clock(), ActionDone(a.action_id, True))
    core.step(clock(1), Telemetry(vehicle(seq=12)))
    assert core.state is S.MISSION and core.current_seq == 12


def test_autopilot_restart_without_disconnection_ensures_the_mission_at_its_item(core, clock) -> None:
    """Row 9: the autopilot rebooted faster than MAVSDK's 3 s timeout (the connection never dropped);
    it lost its mission (or kept it and loiters): the mission is ensured and started at item 12."""
    flying(core, clock)
    back = replace(vehicle(seq=-1, total=0, mode="HOLD", lon=LON0 + 11.6 * DLON), autopilot_restarts=1)
    st = core.step(clock(), Telemetry(back))
    (ens,) = of(st, EnsureMission)
    assert ens.mission is core.mission and ens.current_seq == 12 and ens.start
    assert core.state is S.MISSION
    assert not of(core.step(clock(), Telemetry(back)), EnsureMission)     # once per restart


def test_reconnection_ensures_the_mission_every_time(core, clock) -> None:
    flying(core, clock)
    for _ in range(2):
        core.step(clock(), Telemetry(vehicle(seq=12, connected=False)))
        (ens,) = of(core.step(clock(), Telemetry(vehicle(seq=12))), EnsureMission)
        assert ens.start and ens.current_seq == 12


def test_restart_in_flight_upload_is_sent_again_not_ensured(core, clock) -> None:
    """An upload in flight when the autopilot rebooted is deferred and sent again: it is newer."""
    flying(core, clock)
    st = core.step(clock(), LinkChanged(LinkState.LOST))
    req = of(st, RequestPlanning)[0]
    path = path_to(HOME, req.start.lon_deg)
    (up,) = of(core.step(clock(), PlannerResult(req.request_id, PlannerStatus.EXACT, path)), UploadMission)
    st = core.step(clock(), Telemetry(replace(vehicle(seq=12), autopilot_restarts=1)))
    assert not of(st, EnsureMission)
    (again,) = of(st, UploadMission)
    assert again.mission == up.mission


def test_restart_recommands_naive_rtl_and_hold(core, cfg, clock) -> None:
    flying(core, clock)
    core.step(clock(), CommandReceived(Command("hold")))
    st = core.step(clock(), Telemetry(replace(vehicle(seq=12, mode="HOLD"), autopilot_restarts=1)))
    assert of(st, HoldPosition) and of(st, EnsureMission)[0].start is False
    rtl = MissionCore.restore(cfg, clock(), {**core.snapshot(), "state": "NAIVE_RTL"})
    rtl.step(clock(), Telemetry(vehicle(seq=12, mode="RETURN_TO_LAUNCH")))
    st = rtl.step(clock(), Telemetry(replace(vehicle(seq=12, mode="HOLD"), autopilot_restarts=1)))
    assert of(st, NaiveRtl) and rtl.state is S.NAIVE_RTL


# ------------------------------------------- one telemetry path: reconnect + mode watch + parameters
def test_restart_reads_the_parameters_again_and_its_boot_mode_is_no_stand_down(cfg, clock) -> None:
    """A reboot is a reconnection for every concern: the autopilot's parameters are read again
    (it may have come back with others), and its boot mode (HOLD) is not a decision of its own."""
    c = MissionCore(replace(cfg, params=ParamPolicy(on_mismatch="warn")), clock())
    c.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker()))
    assert of(c.step(clock(), Telemetry(vehicle(seq=-1, total=0))), ReadParams)
    flying(c, clock)
    st = c.step(clock(), Telemetry(replace(vehicle(seq=12, mode="HOLD"), autopilot_restarts=1)))
    assert of(st, ReadParams) and of(st, EnsureMission)[0].start and c.state is S.MISSION


def test_restart_into_a_mode_the_daemon_never_sets_stands_down(core, clock) -> None:
    """The autopilot came back from a reboot in its own RTL (a failsafe): hands off, the mission
    is kept on board but not started over the autopilot's decision."""
    flying(core, clock)
    st = core.step(clock(), Telemetry(replace(vehicle(seq=12, mode="RETURN_TO_LAUNCH"), autopilot_restarts=1)))
    assert core.state is S.STOOD_DOWN
    assert not [a for a in of(st, EnsureMission) if a.start] and not of(st, UploadMission)


def test_a_boot_mode_seen_before_the_restart_is_no_stand_down(core, clock) -> None:
    """The rebooted autopilot's HOLD came a moment before the boot time that shows the restart:
    the stand-down it caused is undone and the mission is ensured at its item; a stand-down long
    before a restart stays."""
    flying(core, clock)
    core.step(clock(), Telemetry(vehicle(seq=12, mode="HOLD")))
    assert core.state is S.STOOD_DOWN
    st = core.step(clock(1), Telemetry(replace(vehicle(seq=-1, total=0, mode="HOLD"), autopilot_restarts=1)))
    (ens,) = of(st, EnsureMission)
    assert core.state is S.MISSION and ens.start and ens.current_seq == 12 and core.modes.expected == "MISSION"
    core.step(clock(), ActionDone(ens.action_id, True))
    core.step(clock(1), Telemetry(replace(vehicle(seq=12), autopilot_restarts=1)))
    core.step(clock(1), Telemetry(replace(vehicle(seq=12, mode="HOLD"), autopilot_restarts=1)))
    assert core.state is S.STOOD_DOWN                          # a later HOLD is the operator's again
    core.step(clock(10), Telemetry(replace(vehicle(seq=12, mode="HOLD"), autopilot_restarts=2)))
    assert core.state is S.STOOD_DOWN                          # and stays so after a restart 10 s on


def test_adopted_mode_is_expected_and_a_later_foreign_one_stands_down(cfg, clock) -> None:
    c = lost_core(cfg, clock)
    (dl,) = of(c.step(clock(), Telemetry(vehicle(seq=7))), DownloadMission)
    c.step(clock(), ActionDone(dl.action_id, True, downloaded=make_plan().local_path))
    assert c.state is S.MISSION and c.modes.expected == "MISSION"
    c.step(clock(1), Telemetry(vehicle(seq=8, mode="RETURN_TO_LAUNCH")))     # PX4's failsafe
    assert c.state is S.STOOD_DOWN


# ------------------------------------------------------------------- row 11 for core-built missions
def test_core_built_missions_above_the_capacity_are_never_uploaded(cfg, clock) -> None:
    """A re-planned mission (path + rest of the 50-point plan) above ``max_mission_items``
    escalates to the return home at once; a return path above it to the autopilot's RTL."""
    c = MissionCore(replace(cfg, max_mission_items=60), clock())
    c.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker()))
    c.step(clock(), Telemetry(vehicle(seq=-1, total=0)))
    flying(c, clock)
    req = of(c.step(clock(), CommandReceived(Command("replan"))), RequestPlanning)[0]
    goal = req.goal
    long_path = tuple(GeoPoint(goal.lat_deg, req.start.lon_deg + (goal.lon_deg - req.start.lon_deg) * k / 39,
                               goal.alt_amsl_m) for k in range(40))          # + the rest: above 60
    st = c.step(clock(), PlannerResult(req.request_id, PlannerStatus.EXACT, long_path))
    assert not of(st, UploadMission) and c.state is S.RTH_PLANNING
    rth = of(st, RequestPlanning)[0]
    assert rth.kind is PlanKind.RTH
    st = c.step(clock(), PlannerResult(rth.request_id, PlannerStatus.EXACT, path_to(HOME, rth.start.lon_deg, n=61)))
    assert not of(st, UploadMission) and of(st, NaiveRtl) and c.state is S.NAIVE_RTL
    assert "RTH mission: 61 points, more than the 60 mission items this autopilot can hold" in c.reason


def test_a_restart_while_replanning_replans_at_the_first_position(core, cfg, clock) -> None:
    """A daemon killed in REPLANNING resumes MISSION and re-plans as soon as the restarted core has
    a position (not retry_s later: a link loss in that gap would replace the acknowledged replan)."""
    flying(core, clock)
    core.step(clock(), CommandReceived(Command("replan")))
    assert core.state is S.REPLANNING
    c = MissionCore.restore(cfg, clock(), core.snapshot())
    assert c.state is S.MISSION
    assert not of(c.step(clock(0.1), Tick()), RequestPlanning)              # no position yet
    c.step(clock(0.2), Telemetry(vehicle(seq=5)))
    st = c.step(clock(0.3), Tick())                                          # well before retry_s
    (req,) = of(st, RequestPlanning)
    assert req.kind is PlanKind.REPLAN
