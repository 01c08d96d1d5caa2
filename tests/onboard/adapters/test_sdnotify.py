import os
import socket
import uuid

import pytest

from onboard.adapters.sdnotify import SdNotifier


@pytest.mark.parametrize("abstract", [False, True])
def test_ready_watchdog_stopping(tmp_path, abstract) -> None:
    if abstract:
        name = f"@stratos-test-{uuid.uuid4().hex}"
        bind = "\0" + name[1:]
    else:
        name = bind = str(tmp_path / "notify.sock")
    rx = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    rx.bind(bind)
    rx.settimeout(2)
    try:
        n = SdNotifier({"NOTIFY_SOCKET": name, "WATCHDOG_USEC": "4000000", "WATCHDOG_PID": str(os.getpid())})
        assert n.enabled and n.watchdog_interval_s == 2.0
        assert n.ready("waiting for autopilot")
        assert rx.recv(1024) == b"READY=1\nSTATUS=waiting for autopilot"
        assert n.watchdog()
        assert rx.recv(1024) == b"WATCHDOG=1"
        assert n.stopping()
        assert rx.recv(1024) == b"STOPPING=1"
        n.close()
        n.close()
    finally:
        rx.close()


def test_disabled_and_other_pid(tmp_path) -> None:
    n = SdNotifier({})
    assert not n.enabled and not n.ready() and n.watchdog_interval_s is None
    n = SdNotifier({"NOTIFY_SOCKET": str(tmp_path / "x"), "WATCHDOG_USEC": "1000000", "WATCHDOG_PID": "1"})
    assert n.watchdog_interval_s is None
    assert not n.ready()          # socket absent: logged, not raised
