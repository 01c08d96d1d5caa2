"""Kongsvegen at the thesis's scale (gcs/scenarios/kongsvegen_thesis.yaml, Tabs. 5.27 / 5.28): the
measurement area, a ~260 km plan from a small budget, and its climbs on the Twin Stratos envelope."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gcs.gpp.build import build_map
from gcs.gpp.pipeline import plan_scenario
from gcs.gpp.scenario import load_scenario
from gcs.gpp.thesis_rules import THESIS_FT_BOUND_S
from gcs.mission_runner.scenarios import ALL, GPP_SCENARIOS, GPP_SPEED
from shared.flight import TWIN_STRATOS
from shared.flight.metrics import ft_bound_eq511_s, len_m


@pytest.fixture(scope="module")
def plan():
    sc = load_scenario("kongsvegen_thesis")
    return sc, plan_scenario(sc, seed=1, max_cfe=300, run_mil=False)


def test_same_mission_as_the_small_one_but_the_measurement_area() -> None:
    small, big = load_scenario("kongsvegen"), load_scenario("kongsvegen_thesis")
    assert big.id == small.id == "APPBlackCarbonKongsvegen"
    for part in ("map", "start", "goal", "pollution", "margins", "criteria", "success", "kinematics"):
        assert getattr(big, part) == getattr(small, part), part
    assert (small.measurement.radius_m, small.measurement.lane_spacing_m) == (6000.0, 2500.0)  # unchanged
    assert (big.measurement.radius_m, big.measurement.lane_spacing_m) == (7500.0, 1250.0)
    assert big.optimizer.local_path_step_m == 300.0 and small.optimizer.local_path_step_m == 100.0


def test_measurement_area_fits_tab_5_27_box(plan) -> None:
    sc, run = plan
    xmin, xmax, ymin, ymax = run.built.bundle.terrain.bounds_m
    # Tab. 5.27's box, ~29.8 x 20.6 km; the 7.5 km disc and its outside turns inside it
    assert 29_000.0 < xmax - xmin < 30_500.0 and 20_000.0 < ymax - ymin < 21_200.0
    centre = np.asarray(run.result.x[-2:])
    reach = sc.measurement.radius_m + sc.measurement.lane_spacing_m
    assert xmin < centre[0] - reach and centre[0] + reach < xmax
    assert ymin < centre[1] - reach and centre[1] + reach < ymax


def test_plan_is_at_the_thesis_scale(plan) -> None:
    sc, run = plan
    path = np.asarray(run.result.local_path)[:, :3]
    assert 250_000.0 <= len_m(path) <= 300_000.0                  # Tab. 5.28: 246-302 km
    bound = ft_bound_eq511_s(np.asarray(run.result.control_poses)[:, :3], 2.5)
    assert abs(bound / THESIS_FT_BOUND_S["kongsvegen_thesis"].seconds - 1.0) < 0.05   # 21125 s
    assert len(path) <= 1000                                      # the SIL's mission store


def test_climbs_on_the_corrected_envelope_helically(plan) -> None:
    _, run = plan
    p = np.asarray(run.result.local_path)[:, :3]
    d = np.diff(p, axis=0)
    gamma = np.arctan2(d[:, 2], np.hypot(d[:, 0], d[:, 1]))
    assert gamma.max() <= TWIN_STRATOS.climb_max_rad + 1e-3        # 2 deg
    assert -gamma.min() <= TWIN_STRATOS.descent_max_rad + 1e-3     # 15 deg
    # the 500 m climb to the goal (5000 -> 5500 m) does not fit its leg at 2 deg: flown turning
    up = np.flatnonzero(d[:, 2] > 0.05)
    runs = np.split(up, np.flatnonzero(np.diff(up) > 1) + 1)        # contiguous climbing stretches
    longest = max(runs, key=lambda r: float(d[r, 2].sum()))
    assert float(d[longest, 2].sum()) > 490.0
    chi = np.unwrap(np.arctan2(d[longest, 0], d[longest, 1]))
    assert math.degrees(float(chi.max() - chi.min())) > 270.0


def test_mission_runner_flies_it() -> None:
    assert "kongsvegen_thesis" in ALL and GPP_SCENARIOS["kongsvegen_thesis"] == "kongsvegen_thesis"
    assert GPP_SPEED["kongsvegen_thesis"] == 100.0
    assert build_map(load_scenario("kongsvegen_thesis")).bundle.synthetic_terrain
