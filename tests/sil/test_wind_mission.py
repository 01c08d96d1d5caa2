"""APPLowEmissionZywiec with the ground link lost at 1800 s, in the real GFS forecast (issue 21.3):
the map carries the data folder's GRIB2 wind (valid 2011-01-15T12:00Z = mission time 0, 8-17 m/s
at 400-2000 m AMSL over Zywiec); the GPP plans with its wind-safe radius, the SIL flies in that
wind, the daemon's LPP plans the return home with the wind-safe radius of its region and a
ground track checked in the same wind."""

from __future__ import annotations

import pytest

from e2e_helpers import explain
from gcs.mission_runner.scenarios import GFS_FILE
from shared.paths import shared_data_dir

pytestmark = [pytest.mark.slow, pytest.mark.timeout(480)]


@pytest.mark.srtm
def test_zywiec_gfs_wind_link_loss_rth(fly, srtm_tile_dir) -> None:
    if not (shared_data_dir() / GFS_FILE).is_file():
        pytest.skip(f"GFS GRIB2 file not found at {shared_data_dir() / GFS_FILE} (STRATOS_DATA_DIR)")
    # seed 1: its first GPP plan failed the MIL check in this wind (NCOL 12) until the GPP tested
    # the chords between its samples (`gcs.gpp.problem.z_span`); first plans of seeds 1-30 pass
    prep, rec, m = fly("zywiec_gfs_linkloss", seed=1, srtm_dir=srtm_tile_dir)
    assert m.success, explain(m, rec)
    assert m.end_state == "HOME"
    assert [x["kind"] for x in rec.missions][-1] == "RTH"
    assert m.ncol_planned == 0 and m.ncol_flown == 0
    assert m.rth_detect_s is not None and m.rth_detect_s < 5.0
    assert m.rth_reaction_s is not None and m.rth_reaction_s < 10.0
    assert len(m.lpp_ct_s) >= 1 and max(m.lpp_ct_s) <= 1.0
