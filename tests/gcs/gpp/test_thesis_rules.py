"""The thesis's rules as code (gcs/gpp/thesis_rules.py): Tab. 5.7, the FT limits, EEE ~ FT."""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest

from gcs.gpp.errors import GppError
from gcs.gpp.optim import make_optimizer
from gcs.gpp.scenario import load_scenario
from gcs.gpp.thesis_rules import (TAB_5_7, THESIS_FT_BOUND_S, THESIS_SETTINGS, apply_rules,
                                  lpp_bound_check, planned_metrics, thesis_eee_wh)
from shared.flight import TWIN_STRATOS
from shared.flight.metrics import ft_bound_eq511_s

# Tab. 5.7 as printed (parameter name -> value), keyed by our settings' field names
PRINTED = {
    "igwo": {"max_iterations": 100, "search_agents": 100, "max_stall": 15, "function_tolerance": 1},
    "aco_r": {"max_iterations": 300, "archive_size": 50, "sample_size": 300,
              "intensification": 0.001, "deviation_ratio": 0.85, "max_stall": 15,
              "function_tolerance": 1},
    "pso": {"max_iterations": 150, "swarm_size": 400, "social_weight": 1.49, "self_weight": 1.49,
            "max_stall": 25, "min_neighbors_fraction": 0.5, "function_tolerance": 1},
    "ga": {"max_iterations": 3700, "population_size": 1500, "crossover_fraction": 0.8,
           "crossover_ratio": 1.2, "max_stall": 20, "function_tolerance": 1},
}


@pytest.mark.parametrize("algo", sorted(PRINTED))
def test_optimizers_run_tab_5_7_exactly(algo: str) -> None:
    assert TAB_5_7[algo] == PRINTED[algo]
    st = make_optimizer(algo, THESIS_SETTINGS[algo]).settings
    for key, value in PRINTED[algo].items():
        assert getattr(st, key) == value, (algo, key)


def test_thesis_pso_is_one_swarm_its_iterations_not_a_budget_end_it() -> None:
    st = make_optimizer("pso", THESIS_SETTINGS["pso"]).settings
    assert st.swarms == 1
    assert st.max_evaluations >= (st.max_iterations + 1) * st.swarm_size
    ours = make_optimizer("pso").settings      # ours differs: the comparison must say so
    assert (ours.swarm_size, ours.max_stall, ours.swarms) == (300, 15, 3)


def test_apply_rules_thesis_no_deadline_aco_r_and_the_table_bound() -> None:
    sc = load_scenario("zywiec")
    assert apply_rules(sc, "ours") is sc
    th = apply_rules(sc, "thesis")
    assert th.optimizer.algorithm == "aco_r"          # Tab. 5.24
    assert th.optimizer.timeout_s is None and th.optimizer.max_cfe is None
    assert th.success.ft_max_s == 2964.0              # Tab. 5.24
    assert set(th.optimizer.settings) == set(PRINTED)
    kong = apply_rules(load_scenario("kongsvegen"), "thesis")
    assert kong.success.ft_max_s == 21125.0           # Tab. 5.27, simplified case
    ac = apply_rules(load_scenario("algorithms_comparison:3"), "thesis", algorithm="ga")
    assert ac.optimizer.algorithm == "ga" and ac.success.ft_max_s is None   # eq. (5.11)
    with pytest.raises(GppError, match="--algo: 'pso_pockets'"):
        apply_rules(sc, "thesis", algorithm="pso_pockets")
    with pytest.raises(GppError, match="--rules: 'mine'"):
        apply_rules(sc, "mine")


def test_lpp_limits_follow_from_5_6_5_on_the_thesis_poses() -> None:
    got = lpp_bound_check()
    for k in ("adaptive_lpp1", "adaptive_lpp2", "adaptive_lpp3"):
        assert round(got[k]) == THESIS_FT_BOUND_S[k].seconds, k


def test_eq_5_11_climbs_at_2_deg_descends_at_15_deg() -> None:
    # 10 km level, then a 100 m climb over 0 m horizontal, then a 100 m descent
    w = np.array([[0, 0, 500], [10000, 0, 500], [10000, 0, 600], [10000, 0, 500.0]])
    want = 2.5 / 22.0 * (10000 + 100 / math.sin(math.pi / 90) + 100 / math.sin(math.pi / 12))
    assert ft_bound_eq511_s(w, 2.5, TWIN_STRATOS) == pytest.approx(want, rel=1e-12)


def test_thesis_eee_is_proportional_to_ft_as_in_tab_5_25() -> None:
    # Tab. 5.25 rows: (FT s, EEE Wh): 15, 24, Ref
    for ft, eee in ((2135.013, 61.633), (3236.482, 93.491), (2488.966, 71.857)):
        assert thesis_eee_wh(ft, "APPLowEmissionZywiec") == pytest.approx(eee, rel=2e-3)
    assert thesis_eee_wh(16512.259, "APPBlackCarbonKongsvegen") == pytest.approx(481.414, rel=5e-3)
    with pytest.raises(KeyError, match="AlgorithmsComparisonGPP"):
        thesis_eee_wh(100.0, "AlgorithmsComparisonGPP")


def test_planned_metrics_zero_wind_on_the_planned_path() -> None:
    p = np.column_stack([np.linspace(0, 22000, 221), np.zeros(221), np.full(221, 500.0)])
    m = planned_metrics(p)
    assert m["len_m"] == pytest.approx(22000.0) and m["smoo"] == pytest.approx(1.0)
    assert m["npts"] == 221
    assert m["eee_wh"] == pytest.approx(1000 / 3600 * 103.6, rel=0.02)   # ~103.6 W for 1000 s
