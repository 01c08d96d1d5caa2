"""The end-to-end analysis counts honestly: the RTH reaction is LOST -> the return mission
running on the autopilot, a run that never flew is a failure, and the bounds are the thesis's."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.mission_runner.analysis import not_flown, return_running, sim_time_at
from gcs.mission_runner.report import aggregate


def _ev(t_wall: float, t_sim: float, event: str, **kw: object) -> dict[str, object]:
    return {"t_wall_s": t_wall, "t_sim_s": t_sim, "event": event, **kw}


def test_return_running_is_the_upload_in_mission_mode() -> None:
    ev = [_ev(0.0, 0.0, "started", mode="AUTO.LOITER"), _ev(1.0, 50.0, "mode_changed", mode="AUTO.MISSION"),
          _ev(1.0, 50.0, "mission_started", seq=0, count=9),
          _ev(9.0, 450.0, "mission_uploaded", mission_type="mission", count=3)]
    assert return_running(ev, 8.0)["t_wall_s"] == 9.0
    assert return_running(ev, 9.5) is None                 # nothing uploaded after LOST


def test_return_running_waits_for_the_start_outside_mission_mode() -> None:
    ev = [_ev(0.0, 0.0, "started", mode="AUTO.LOITER"),
          _ev(5.0, 250.0, "mission_uploaded", mission_type="fence", count=1),     # not a mission
          _ev(6.0, 300.0, "mission_uploaded", mission_type="mission", count=3),
          _ev(6.4, 320.0, "mode_changed", mode="AUTO.MISSION"), _ev(6.4, 320.0, "mission_started", seq=0)]
    r = return_running(ev, 4.0)
    assert r["event"] == "mission_started" and r["t_wall_s"] == 6.4


def test_sim_time_at_interpolates_between_events() -> None:
    ev = [_ev(10.0, 100.0, "a"), _ev(12.0, 300.0, "b")]
    assert sim_time_at(ev, 11.0) == pytest.approx(200.0)
    assert sim_time_at(ev, 13.0) is None


def test_a_run_that_never_flew_is_a_counted_failure() -> None:
    m = not_flown("zywiec", 3, "GPP plan of X (seed 3) failed its MIL validation", {"ncol": 2})
    assert not m.success and m.end_state == "NOT_FLOWN" and m.gpp["ncol"] == 2
    assert math.isnan(m.ft_s)
    agg = aggregate([m, not_flown("zywiec", 4, "preparation failed: x")])
    assert agg["runs"] == 2 and agg["successes"] == 0 and agg["success_rate"] == 0.0
    assert agg["not_flown"] == 2 and agg["rth_reaction_p95_s"] is None


def test_no_hidden_gpp_retries_and_the_thesis_bounds() -> None:
    import gcs.mission_runner.scenarios as sc
    assert not hasattr(sc, "GPP_ATTEMPTS")                 # first attempt only (issue 20.1)
    assert sc.ZYWIEC_FT_MAX_S == 2964.0                    # Tab. 5.24
    assert sc.KONGSVEGEN_FULL_S_M == 3.0                   # 5.7.3, complete case
    from shared.flight.metrics import ft_bound_s
    assert np.isclose(ft_bound_s(np.zeros(3), np.array([22.0 * 100.0, 0.0, 0.0]), 3.0), 300.0)
