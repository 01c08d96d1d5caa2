"""Property tests (Hypothesis, derandomized: the same examples every run) of every decoder the daemon
exposes and of the ground station's file readers (issue 15.6): mutated valid inputs, raw bytes and
random JSON documents never make a decoder break its contract (`fuzz_targets.Crash`).

Bounded for CI (a few seconds per target); ``bench/fuzz.py`` runs the same targets >= 10^5 times each.
"""

from __future__ import annotations

import json
import logging

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzz_targets import mutate, targets

TARGETS = targets()
SETTINGS = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))
JSON_TARGETS = ("signed_body", "plan", "command", "map_chunk", "map_begin", "state_files", "json", "geojson",
                "envelope")

json_values = st.recursive(
    st.none() | st.booleans() | st.integers(-2**70, 2**70) | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=30),
    lambda kids: st.lists(kids, max_size=6) | st.dictionaries(st.text(max_size=12), kids, max_size=6),
    max_leaves=40)


@pytest.fixture(autouse=True)
def _quiet():
    logging.disable(logging.CRITICAL)          # the store logs every corrupt file it moves aside
    yield
    logging.disable(logging.NOTSET)


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_mutated_seeds(name: str) -> None:
    t = TARGETS[name]

    @SETTINGS
    @given(st.data())
    def check(data) -> None:
        seed = data.draw(st.sampled_from(t.seeds))
        t.run(mutate(seed, data.draw(st.randoms(use_true_random=False)), t.seeds))
    for s in t.seeds:
        t.run(s)
    check()


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_raw_bytes(name: str) -> None:
    t = TARGETS[name]

    @SETTINGS
    @given(st.binary(max_size=2048))
    def check(data: bytes) -> None:
        t.run(data)
    check()


@pytest.mark.parametrize("name", JSON_TARGETS)
def test_random_json_documents(name: str) -> None:
    t = TARGETS[name]

    @SETTINGS
    @given(json_values)
    def check(value) -> None:
        t.run(json.dumps(value).encode())
    check()
