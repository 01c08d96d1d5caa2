"""Fixtures of the LPP tests; the world itself is built in lpp_testkit.py."""

from __future__ import annotations

from pathlib import Path

import pytest

from lpp_testkit import make_bundle
from onboard.lpp.config import PlannerConfig
from onboard.lpp.world import PlanningWorld
from shared.maps import MapBundle


@pytest.fixture(scope="session")
def bundle() -> MapBundle:
    return make_bundle()


@pytest.fixture(scope="session")
def world(bundle: MapBundle) -> PlanningWorld:
    w = PlanningWorld.from_bundle(bundle)
    w.prepare(PlannerConfig().grid_cell_m, PlannerConfig().grid_extra_margin_m)
    return w


@pytest.fixture(scope="session")
def bundle_path(tmp_path_factory: pytest.TempPathFactory, bundle: MapBundle) -> Path:
    p = tmp_path_factory.mktemp("lpp") / "test.stratosmap"
    bundle.save(p)
    return p


@pytest.fixture(scope="session")
def blocked_bundle_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("lpp") / "blocked.stratosmap"
    make_bundle(with_block_on_goal=True).save(p)
    return p
