"""Which UTC the daemon trusts (issue 18.5): a synchronised clock, else GPS time, else none."""

from __future__ import annotations

import pytest

from onboard.core.clock import ClockPolicy, TimeSource, UtcClock

NOW = 1_800_000_000 * 10**9           # 2027
S = 10**9


def test_synchronised_system_clock_is_used() -> None:
    c = UtcClock()
    assert c.now(NOW, True, 0) == (NOW, TimeSource.SYSTEM)


def test_unsynchronised_or_1970_clock_without_gps_is_no_time() -> None:
    c = UtcClock()
    assert c.now(NOW, False, 0) == (None, TimeSource.NONE)
    assert c.now(86_400 * S, True, 0) == (None, TimeSource.NONE)       # synced, but 1970: not plausible
    assert c.now(NOW, None, 0) == (None, TimeSource.NONE)              # sync state unknown


def test_gps_time_used_when_the_clock_is_not_trusted_or_disagrees() -> None:
    c = UtcClock(ClockPolicy(max_disagreement_s=5.0, gps_max_age_s=30.0))
    c.observe_gps(0, 0)                                                  # no fix: ignored
    assert c.now(3 * 365 * 86_400 * S, False, 0)[1] is TimeSource.NONE
    c.observe_gps(NOW, 10 * S)
    assert c.now(86_400 * S, False, 12 * S) == (NOW + 2 * S, TimeSource.AUTOPILOT_GPS)   # aged on mono
    assert c.now(NOW + 2 * S + 3 * S, True, 12 * S) == (NOW + 5 * S, TimeSource.SYSTEM)  # within 5 s
    years_off = NOW - 4 * 365 * 86_400 * S
    assert c.now(years_off, True, 12 * S) == (NOW + 2 * S, TimeSource.AUTOPILOT_GPS)     # synced but wrong
    assert c.now(years_off, False, 41 * S) == (None, TimeSource.NONE)                    # sample too old


@pytest.mark.parametrize("mode, expect", [("system", (123, TimeSource.SYSTEM)), ("none", (None, TimeSource.NONE)),
                                          ("autopilot", (NOW, TimeSource.AUTOPILOT_GPS))])
def test_forced_modes(mode, expect) -> None:
    c = UtcClock(ClockPolicy(mode=mode))
    c.observe_gps(NOW, 0)
    assert c.now(123, False, 0) == expect
    assert c.source is expect[1]


def test_bad_policy() -> None:
    with pytest.raises(ValueError, match="mode"):
        ClockPolicy(mode="ntp")


def test_trusted_clock_adapter_reports_its_source_without_traffic() -> None:
    from onboard.adapters.system_clock import TrustedClock

    class Ap:
        utc_sample = None
    ap = Ap()
    tc = TrustedClock(ClockPolicy(), ap, unix_ns=lambda: NOW, mono_ns=lambda: 5 * S, synced=lambda: False)
    assert tc.current_source() is TimeSource.NONE and tc.now_ns() is None
    ap.utc_sample = (NOW + 7 * S, 5 * S)
    assert tc.current_source() is TimeSource.AUTOPILOT_GPS and tc.now_ns() == NOW + 7 * S
    synced = TrustedClock(ClockPolicy(), Ap(), unix_ns=lambda: NOW, mono_ns=lambda: 0, synced=lambda: True)
    assert synced.current_source() is TimeSource.SYSTEM
