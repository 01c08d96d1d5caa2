"""AdaptiveLPP1/2/3 (5.6.5, Tabs. 5.18-5.23) flown end to end on the real SRTM terrain.

The lead-in plan is uploaded with ``stratos-gcs upload --start``; at 0 s the GCS sends
``set_goal`` and the daemon's LPP plans to the goal; then LPP1 changes the goal at 300 s, LPP2
re-plans every 900 s (``replan``), LPP3 pushes a map with a storm-cell NFZ at 150 s. Success
criteria of the thesis: FT within the bound, NCOL = 0 on the planned and flown tracks, LPP CT
<= 4.55 s; and our own CT <= 1.0 s. One seed each in CI (bench/e2e.py runs 30).
"""

from __future__ import annotations

import pytest

from e2e_helpers import explain
from gcs.mission_runner.analysis import daemon_log

pytestmark = [pytest.mark.srtm, pytest.mark.slow, pytest.mark.timeout(420)]


def _check(m, rec, n_lpp_min: int) -> None:
    assert m.success, explain(m, rec)
    assert m.end_state == "COMPLETE"
    assert m.ncol_planned == 0 and m.ncol_flown == 0
    assert m.ft_s <= m.ft_bound_s
    assert len(m.lpp_ct_s) >= n_lpp_min, m.lpp_ct_s
    assert max(m.lpp_ct_s) <= 1.0
    assert any(s.has_path for s in m.lpp_statuses)


def test_adaptive_lpp1_goal_change(fly, srtm_tile_dir) -> None:
    prep, rec, m = fly("adaptive_lpp1", srtm_dir=srtm_tile_dir)
    _check(m, rec, 2)
    assert m.ft_bound_s == 1024.0                                  # Tab. 5.18
    kinds = [a["kind"] for a in rec.actions_done]
    assert kinds == ["set_goal", "set_goal"]
    assert abs(rec.actions_done[1]["t_s"] - 300.0) < 20.0          # the goal changed at ~300 s
    # the flight ends at the second goal: the last flown point is within the goal tolerance + L1
    from gcs.mission_runner.analysis import flown_track_m
    import numpy as np
    end = flown_track_m(prep, rec)
    d = np.linalg.norm(end[:, :2] - prep.goal_m[:2], axis=1).min()
    assert d < 150.0, d


def test_adaptive_lpp2_cyclic_replan(fly, srtm_tile_dir) -> None:
    prep, rec, m = fly("adaptive_lpp2", srtm_dir=srtm_tile_dir)
    _check(m, rec, 2)
    assert m.ft_bound_s == 5185.0                                  # Tab. 5.20
    replans = [a for a in rec.actions_done if a["kind"] == "replan"]
    assert replans and all(a["accepted"] for a in replans)


def test_adaptive_lpp3_nfz_appears(fly, srtm_tile_dir) -> None:
    prep, rec, m = fly("adaptive_lpp3", srtm_dir=srtm_tile_dir)
    _check(m, rec, 1)
    assert m.ft_bound_s == 1535.0                                  # Tab. 5.22
    pushes = [a for a in rec.actions_done if a["kind"] == "push_map"]
    assert len(pushes) == 1 and pushes[0]["accepted"]
    # the daemon checked the path ahead on the new map: re-planned around the storm cell when it
    # was blocked, kept it when the first LPP path already passed clear of the cell
    log = daemon_log(rec.paths()["daemon_log"])
    verdicts = [r["event"] for r in log if r.get("event") in ("path_free", "path_blocked")]
    assert verdicts, "the daemon never checked the path ahead against the pushed map"
    if verdicts[-1] == "path_blocked":
        assert len(m.lpp_ct_s) >= 2
        assert any(x["map_bundle_id"] == pushes[0]["bundle_id"] for x in rec.missions[1:])
    # flown NCOL is counted on the map with the storm cell after the push (analysis)
