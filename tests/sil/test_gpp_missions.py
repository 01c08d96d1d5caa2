"""APPLowEmissionZywiec (5.7.2) and the Kongsvegen-like mission (5.7.3) flown end to end: the GPP
plan uploaded and flown on the SIL; with the ground link silenced at 1800 s the daemon plans and
flies the return home by itself."""

from __future__ import annotations

import pytest

from e2e_helpers import explain

pytestmark = [pytest.mark.slow, pytest.mark.timeout(420)]


@pytest.mark.srtm
def test_zywiec_static(fly, srtm_tile_dir) -> None:
    prep, rec, m = fly("zywiec", srtm_dir=srtm_tile_dir)
    assert m.success, explain(m, rec)
    assert m.end_state == "COMPLETE" and m.ncol_planned == 0 and m.ncol_flown == 0
    assert m.ft_s <= m.ft_bound_s and m.ft_bound_s == 2964.0     # Tab. 5.24
    assert [x["kind"] for x in rec.missions] == ["PLAN"]     # nothing changed: never re-planned
    assert max(m.lpp_ct_s, default=0.0) <= 1.0   # the LPP only planned standby returns
    assert m.gpp["ncol"] == 0


@pytest.mark.srtm
def test_zywiec_link_loss_rth(fly, srtm_tile_dir) -> None:
    prep, rec, m = fly("zywiec_linkloss", srtm_dir=srtm_tile_dir)
    assert m.success, explain(m, rec)
    assert m.end_state == "HOME"
    assert [x["kind"] for x in rec.missions][-1] == "RTH"
    assert m.rth_detect_s is not None and m.rth_detect_s < 5.0
    assert m.rth_reaction_s is not None and m.rth_reaction_s < 10.0
    assert len(m.lpp_ct_s) >= 1 and max(m.lpp_ct_s) <= 1.0
    # the return home ready before the loss was flown at once (no planning after LOST)
    assert any(st == "RTH" and "standby" in why for _, st, why in rec.states), rec.states


def test_kongsvegen_replan_then_link_loss(fly) -> None:
    """5.7.3 complete case on the synthetic Svalbard terrain: GPP plan, the GCS holds the aircraft
    after the first measurement and re-plans with the GPP (second site), the new plan is flown at
    once, the link is lost after the second measurement and the daemon flies home."""
    prep, rec, m = fly("kongsvegen")
    assert m.success, explain(m, rec)
    assert m.end_state == "HOME"
    kinds = [a["kind"] for a in rec.actions_done]
    assert kinds == ["gpp_replan", "link_loss"], kinds
    assert [x["kind"] for x in rec.missions] == ["PLAN", "PLAN", "RTH"]
    assert rec.missions[1]["t_s"] >= rec.actions_done[0]["t_s"]
    assert m.extra["replan_gpp_ct_s"] > 0 and m.extra["replan_hold_s"] > 0
    assert m.ncol_planned == 0 and m.ncol_flown == 0
    assert m.rth_reaction_s is not None and m.rth_reaction_s < 10.0
