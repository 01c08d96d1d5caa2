"""Fixtures of the SIL tests; plain helpers live in sil_testkit.py."""

from __future__ import annotations

from typing import Any

import pytest

from sil.runner import SilAutopilot
from sil_testkit import RawGcs, sil_config


@pytest.fixture
def make_sil() -> Any:
    """make_sil(port, **config overrides) -> a started SilAutopilot, closed after the test."""
    started: list[SilAutopilot] = []

    def make(port: int, **overrides: Any) -> SilAutopilot:
        sil = SilAutopilot(sil_config(port, **overrides)).start()
        started.append(sil)
        return sil

    yield make
    for sil in started:
        sil.close()
        assert sil.error is None, sil.error


@pytest.fixture
def raw_gcs(udp_port: int) -> Any:
    gcs = RawGcs(udp_port)
    yield gcs
    gcs.close()
