"""The onboard plan checker keeps the horizontal terrain margin (issue 14 item 6): it goes
through the bundle's `ObstacleMap`, whose terrain test uses the terrain envelope."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "services"))
from onboard_fixtures import CRUISE_M, FRAME, LAT0, LON0, east_plan  # noqa: E402

from onboard.core.checker import ObstacleChecker  # noqa: E402
from shared.flight import TWIN_STRATOS_ENVELOPE  # noqa: E402
from shared.maps import Airspace, MapBundle, Terrain  # noqa: E402


def _cliff_bundle(face_y_m: float) -> MapBundle:
    """Ground at 500 m; for y >= face_y_m a plateau at 950 m, 50 m below the plan's 1000 m
    cruise. Margins 200 m horizontal, 100 m vertical."""
    x = np.arange(-10_000.0, 10_001.0, 50.0)
    elev = np.where(x[:, None] >= face_y_m, 950.0, 500.0) * np.ones((1, len(x)))
    terrain = Terrain(x, x.copy(), elev.astype(np.float32), source="test-cliff")
    return MapBundle(frame=FRAME, box=(LAT0 - 0.085, LON0 - 0.13, LAT0 + 0.085, LON0 + 0.13),
                     terrain=terrain, airspace=Airspace(()), margin_h_m=200.0, margin_v_m=100.0)


def test_a_plan_150_m_beside_a_cliff_is_rejected_250_m_accepted() -> None:
    assert CRUISE_M == 1000.0
    near = _cliff_bundle(150.0)             # the eastbound plan flies along y = 0
    c = ObstacleChecker.from_bundle(near, TWIN_STRATOS_ENVELOPE)
    reason = c.check_plan(east_plan(near))
    assert reason is not None and "not free" in reason
    assert c.first_collision(list(east_plan(near).local_path)) is not None
    far = _cliff_bundle(250.0)
    assert ObstacleChecker.from_bundle(far, TWIN_STRATOS_ENVELOPE).check_plan(east_plan(far)) is None
