"""The mission core against what the autopilot does on its own (sans-I/O, fake clock): stand-down
and take-over, the parameter check at connect, faults (GPS loss, frozen telemetry, energy reserve)
and the operator notices they produce."""

from __future__ import annotations

from dataclasses import replace

import pytest

from shared.plan import Command, Waypoint
from shared.planning import PlannerStatus
from onboard.core import (ActionDone, CommandReceived, HoldPosition, LinkChanged, LinkState, MapUpdated, MissionCore,
                          PlanKind, PlannerResult, PlanReceived, RequestPlanning, StartMission, Telemetry, Tick,
                          UploadMission)
from onboard.core.mission.autopilot_params import ParamPolicy, check
from onboard.core.mission.config import CoreConfig
from onboard.core.mission.faults import FaultPolicy, path_energy_wh
from onboard.core.mission.model import AutopilotParams, MissionState as S, Notify, ReadParams, SetParams
from onboard.core.mission.notices import Notices

from core_fixtures import DLON, HOME, LAT, LON0, BoxChecker, make_plan, vehicle
from test_mission import flying, of, path_to

GOOD = {"NAV_LOITER_RAD": 500.0, "NAV_ACC_RAD": 50.0, "FW_AIRSPD_TRIM": 22.0, "NAV_DLL_ACT": 0.0,
        "COM_DLL_EXCEPT": 0.0, "COM_DL_LOSS_T": 10.0, "GF_ACTION": 2.0, "RTL_RETURN_ALT": 150.0}


def texts(step) -> list[str]:
    return [a.text for a in of(step, Notify)]


def make(clock, **cfg) -> MissionCore:
    c = MissionCore(CoreConfig(home=HOME, retry_s=5.0, hold_min_alt_amsl_m=1200.0, **cfg), clock())
    c.step(clock(), MapUpdated("m1", "aa" * 32, BoxChecker()))
    return c


def test_a_mode_change_not_asked_for_stands_down_and_mission_mode_takes_over(core, clock) -> None:
    flying(core, clock)
    st = core.step(clock(1), Telemetry(vehicle(seq=6, mode="RETURN_TO_LAUNCH")))
    assert core.state is S.STOOD_DOWN and "RETURN_TO_LAUNCH" in core.reason and "resume" in core.reason
    assert "TS: stand-down: autopilot return to launch" in texts(st)
    assert not [a for a in st.actions if not isinstance(a, (Notify,)) and type(a).__name__ != "Persist"]
    # the ground link lost meanwhile: the autopilot owns the flight, no return home is planned
    assert not of(core.step(clock(), LinkChanged(LinkState.LOST)), RequestPlanning)
    # the operator switches the autopilot back to Mission: the daemon flies again, and since
    # the ground link is lost it plans the return home at once
    st = core.step(clock(1), Telemetry(vehicle(seq=6, mode="MISSION")))
    (req,) = of(st, RequestPlanning)
    assert req.kind is PlanKind.RTH and core.state is S.RTH_PLANNING


def test_own_mode_changes_do_not_stand_down(core, clock) -> None:
    flying(core, clock)
    st = core.step(clock(), CommandReceived(Command("hold")))
    (hold,) = of(st, HoldPosition)
    assert hold.expect_mode == "MISSION"                 # what the core saw when it decided
    core.step(clock(1), Telemetry(vehicle(seq=6, mode="HOLD")))
    assert core.state is S.HOLD
    st = core.step(clock(), CommandReceived(Command("resume")))
    (start,) = of(st, StartMission)
    assert (start.seq, start.expect_mode) == (6, "HOLD")  # the item to fly, set explicitly
    core.step(clock(1), Telemetry(vehicle(seq=6, mode="MISSION")))
    assert core.state is S.MISSION


def test_resume_after_a_stand_down_takes_over_whatever_the_mode(core, clock) -> None:
    flying(core, clock)
    core.step(clock(1), Telemetry(vehicle(seq=7, mode="HOLD")))       # geofence Hold
    assert core.state is S.STOOD_DOWN
    st = core.step(clock(), CommandReceived(Command("resume")))
    (start,) = of(st, StartMission)
    assert st.reply.accepted and start.expect_mode is None and start.seq == 7 and core.state is S.MISSION


def test_failsafe_during_own_rth_planning_the_late_path_is_never_flown(core, clock) -> None:
    flying(core, clock)
    (req,) = of(core.step(clock(), LinkChanged(LinkState.LOST)), RequestPlanning)
    core.step(clock(1), Telemetry(vehicle(seq=6, mode="HOLD")))        # PX4's datalink failsafe: Hold
    assert core.state is S.STOOD_DOWN and not core.planning
    st = core.step(clock(2), PlannerResult(req.request_id, PlannerStatus.EXACT, path_to(HOME, LON0)))
    assert not of(st, UploadMission) and core.state is S.STOOD_DOWN   # stale: planning was cancelled


def test_mode_taken_during_the_upload_stands_down_without_retry(core, clock) -> None:
    flying(core, clock)
    (req,) = of(core.step(clock(), LinkChanged(LinkState.LOST)), RequestPlanning)
    (up,) = of(core.step(clock(2), PlannerResult(req.request_id, PlannerStatus.EXACT, path_to(HOME, LON0))), UploadMission)
    assert up.expect_mode == "MISSION" and core.state is S.RTH
    st = core.step(clock(), ActionDone(up.action_id, False, "mode taken", autopilot_mode="RETURN_TO_LAUNCH"))
    assert core.state is S.STOOD_DOWN
    assert not of(core.step(clock(10), Tick()), UploadMission)          # abandoned, never retried
    assert "TS: stand-down: autopilot return to launch" in texts(st)


def test_reconnecting_to_an_autopilot_in_a_failsafe_mode_stands_down(core, clock) -> None:
    flying(core, clock)
    core.step(clock(1), Telemetry(vehicle(seq=6, connected=False)))
    core.step(clock(1), Telemetry(vehicle(seq=6, mode="LAND")))        # PX4 descended meanwhile
    assert core.state is S.STOOD_DOWN


def test_parameters_checked_at_connect_set_or_refused(clock) -> None:
    c = make(clock, params=ParamPolicy(on_mismatch="refuse"))
    (read,) = of(c.step(clock(), Telemetry(vehicle(seq=-1, total=0, mode="HOLD"))), ReadParams)
    assert "NAV_LOITER_RAD" in read.names and "GF_ACTION" in read.names
    assert "not checked yet" in c.step(clock(), CommandReceived(Command("start"))).reply.reason
    st = c.step(clock(), AutopilotParams(tuple({**GOOD, "NAV_LOITER_RAD": 80.0}.items())))
    assert "TS: no fly: NAV_LOITER_RAD 80" in texts(st) and "NAV_LOITER_RAD 80" in c.reason
    r = c.step(clock(), PlanReceived(make_plan())).reply
    assert not r.accepted and "plan: autopilot parameters do not fit the plans: NAV_LOITER_RAD 80" in r.reason
    s = make(clock, params=ParamPolicy(on_mismatch="set"))
    s.step(clock(), Telemetry(vehicle(seq=-1, total=0, mode="HOLD")))
    (sp,) = of(s.step(clock(), AutopilotParams(tuple({**GOOD, "NAV_DLL_ACT": 2.0}.items()))), SetParams)
    assert sp.values == (("COM_DLL_EXCEPT", 3.0),)        # PX4's own link-loss RTL exempt in Mission / Hold
    s.step(clock(), AutopilotParams((("COM_DLL_EXCEPT", 3.0),)))
    assert s.params.problem is None and s.step(clock(), PlanReceived(make_plan())).reply.accepted


def test_parameter_requirements() -> None:
    p = ParamPolicy()
    assert check(GOOD, p) == []
    bad = {m.name: m for m in check({**GOOD, "NAV_ACC_RAD": 80.0, "FW_AIRSPD_TRIM": 15.0, "RTL_RETURN_ALT": 60.0,
                                     "NAV_LOITER_RAD": -100.0}, p)}
    assert set(bad) == {"NAV_ACC_RAD", "FW_AIRSPD_TRIM", "RTL_RETURN_ALT", "NAV_LOITER_RAD"}
    assert bad["NAV_LOITER_RAD"].wanted == -500.0 and bad["NAV_ACC_RAD"].wanted == 50.0
    assert [m.name for m in check({k: v for k, v in GOOD.items() if k != "RTL_RETURN_ALT"}, p)] == ["RTL_RETURN_ALT"]
    assert check({**GOOD, "NAV_DLL_ACT": 2.0, "COM_DLL_EXCEPT": 3.0}, p) == []
    with pytest.raises(ValueError, match="autopilot.on_param_mismatch"):
        ParamPolicy(on_mismatch="maybe")


def test_gps_loss_pauses_planning_until_the_fix_is_back(core, clock) -> None:
    flying(core, clock)
    st = core.step(clock(1), Telemetry(replace(vehicle(seq=6), gps_ok=False)))
    assert "TS: GPS lost: planning paused" in texts(st) and core.status.reason.startswith("GPS lost")
    st = core.step(clock(), LinkChanged(LinkState.LOST))
    assert not of(st, RequestPlanning) and "fresh position" in core.reason
    core.step(clock(1), Telemetry(vehicle(seq=7)))                      # fix back
    (req,) = of(core.step(clock(6), Tick()), RequestPlanning)           # the deferred RTH, from the fresh pose
    assert req.kind is PlanKind.RTH


def test_frozen_telemetry_detected_and_a_running_plan_is_not_uploaded(core, clock) -> None:
    core.cfg = replace(core.cfg, faults=FaultPolicy(frozen_after_s=3.0))
    core.faults.policy = core.cfg.faults
    flying(core, clock)
    core.step(clock(), Telemetry(replace(vehicle(seq=6), autopilot_time_ms=1000)))
    (req,) = of(core.step(clock(), CommandReceived(Command("replan"))), RequestPlanning)
    st = core.step(clock(3.5), Tick())
    assert core.faults.frozen and "TS: telemetry frozen: planning paused" in texts(st)
    st = core.step(clock(), PlannerResult(req.request_id, PlannerStatus.EXACT, path_to(Waypoint(LAT, LON0 + 20 * DLON, 2000, 90), LON0)))
    assert not of(st, UploadMission)
    core.step(clock(1), Telemetry(replace(vehicle(seq=7), autopilot_time_ms=2000)))
    assert not core.faults.frozen


def test_energy_reserve_returns_early_and_refuses_far_plans(clock) -> None:
    c = make(clock, faults=FaultPolicy(capacity_wh=100.0, reserve_wh=10.0))
    c.step(clock(), Telemetry(replace(vehicle(seq=-1, total=0), battery_frac=1.0)))
    far = make_plan(n=2000)                                             # ~200 km
    r = c.step(clock(), PlanReceived(far)).reply
    assert not r.accepted and r.reason.startswith("plan.local_path: needs") and "battery has 100 Wh" in r.reason
    flying(c, clock)
    need = 1.3 * path_energy_wh([vehicle(seq=5).pose, HOME])
    st = c.step(clock(1), Telemetry(replace(vehicle(seq=5), battery_frac=(need + 5.0) / 100.0)))
    st = c.step(clock(2), Tick())
    (req,) = of(st, RequestPlanning)
    assert req.kind is PlanKind.RTH and c.state is S.RTH_PLANNING and "returning home early" in c.reason
    assert any(t.startswith("TS: energy low") for t in texts(st))


def test_notices_are_rate_limited() -> None:
    n = Notices(repeat_s=30.0, burst=3, window_s=6.0)
    t = 10**12
    assert n.say(t, "INFO", "a").text == "TS: a"
    assert n.say(t, "INFO", "a") is None                               # the same text again
    assert n.say(t, "INFO", "b") and n.say(t, "INFO", "c")
    assert n.say(t, "INFO", "d") is None and n.suppressed == 1          # the burst is spent
    assert n.say(t, "CRITICAL", "e") is not None                        # urgent ones always go
    assert n.say(t + 2 * 10**9, "INFO", "f") is not None                # a token back after 2 s
    assert len(n.say(t, "ALERT", "x" * 80).text) == 50
    assert n.say(t, "CRITICAL", "e") is not None                        # back to "e" after "x~": news again
