from onboard.core import LinkEvent, LinkMonitor, LinkState

S = 10**9


def test_token_loss_grace_and_restore() -> None:
    m = LinkMonitor(0, lease_s=1.0, grace_s=5.0)
    assert m.step(0).state is LinkState.SUSPECT
    st = m.step(1 * S, LinkEvent.TOKEN_UP)
    assert st.state is LinkState.UP and st.changed
    assert m.step(2 * S, LinkEvent.TOKEN_DOWN).state is LinkState.SUSPECT
    assert m.step(6 * S).state is LinkState.SUSPECT
    st = m.step(7 * S)
    assert st.state is LinkState.LOST and st.changed and st.since_ns == 7 * S
    assert not m.step(8 * S).changed
    assert m.step(9 * S, LinkEvent.TOKEN_UP).state is LinkState.UP


def test_never_seen_gcs_is_lost_after_grace() -> None:
    m = LinkMonitor(0, lease_s=1.0, grace_s=3.0)
    assert m.step(2 * S).state is LinkState.SUSPECT
    assert m.step(3 * S).state is LinkState.LOST


def test_a_restarted_daemon_gives_the_gcs_its_replay_margin_first() -> None:
    """Restored heartbeat sequences are raised by a margin (heartbeats inside it are refused):
    a restarted daemon waits that long more before it calls a silent link lost; once the link
    was up, the normal grace applies."""
    m = LinkMonitor(0, lease_s=1.0, grace_s=1.0, startup_s=2.0)
    assert m.step(int(2.9 * S)).state is LinkState.SUSPECT
    assert m.step(3 * S).state is LinkState.LOST
    m = LinkMonitor(0, lease_s=1.0, grace_s=1.0, startup_s=2.0)
    assert m.step(int(1.5 * S), LinkEvent.MESSAGE).state is LinkState.UP
    assert m.step(int(3.4 * S)).state is LinkState.SUSPECT
    assert m.step(int(3.5 * S)).state is LinkState.LOST


def test_messages_keep_link_up_for_the_lease() -> None:
    m = LinkMonitor(0, lease_s=2.0, grace_s=1.0)
    assert m.step(0, LinkEvent.MESSAGE).state is LinkState.UP
    assert m.step(int(1.9 * S)).state is LinkState.UP
    # Lease expired at 2 s; grace runs from then (checked late, at 2.5 s and 3 s).
    assert m.step(int(2.5 * S)).state is LinkState.SUSPECT
    assert m.step(3 * S).state is LinkState.LOST


def test_flapping_within_grace_never_loses() -> None:
    m = LinkMonitor(0, lease_s=1.0, grace_s=2.0)
    t = 0
    for _ in range(10):
        m.step(t, LinkEvent.TOKEN_UP)
        t += S
        assert m.step(t, LinkEvent.TOKEN_DOWN).state is LinkState.SUSPECT
        t += S
        assert m.step(t).state is LinkState.SUSPECT


def test_bad_parameters() -> None:
    import pytest
    with pytest.raises(ValueError, match="lease_s"):
        LinkMonitor(0, lease_s=0, grace_s=1)
    with pytest.raises(ValueError, match="grace_s"):
        LinkMonitor(0, lease_s=1, grace_s=-1)


# ---------------------------------------------------------------- issue 15.2: authenticated presence
from onboard.core.link import Presence  # noqa: E402


def test_signed_heartbeats_only_token_ignored() -> None:
    """Row 2 (core): a keyless peer's token keeps nothing alive and ends nothing."""
    m = LinkMonitor(0, lease_s=1.0, grace_s=2.0, presence=Presence.SIGNED_HEARTBEATS)
    assert m.step(0, LinkEvent.TOKEN_UP).state is LinkState.SUSPECT
    assert m.step(1 * S, LinkEvent.MESSAGE).state is LinkState.UP
    assert m.step(int(1.5 * S), LinkEvent.TOKEN_DOWN).state is LinkState.UP      # a forged DELETE: nothing
    assert m.step(int(2.5 * S), LinkEvent.TOKEN_UP).state is LinkState.SUSPECT  # heartbeats stopped at 1 s
    assert m.step(4 * S).state is LinkState.LOST                                # 2 s + 2 s grace
    assert m.ignored_token_events == 3


def test_leaving_heartbeat_starts_the_grace_at_once() -> None:
    m = LinkMonitor(0, lease_s=5.0, grace_s=2.0, presence=Presence.SIGNED_HEARTBEATS)
    m.step(0, LinkEvent.MESSAGE)
    assert m.step(1 * S, LinkEvent.LEAVING).state is LinkState.SUSPECT
    assert m.step(int(2.9 * S)).state is LinkState.SUSPECT
    assert m.step(3 * S).state is LinkState.LOST
    assert m.step(4 * S, LinkEvent.MESSAGE).state is LinkState.UP
