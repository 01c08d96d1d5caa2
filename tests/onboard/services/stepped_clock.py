"""Run ``stratos-onboard`` with an injected wall clock that can be stepped from outside:
``python stepped_clock.py OFFSET_FILE run --config FILE``. ``OFFSET_FILE`` holds the offset in
seconds (``3600``, ``-3600``, ``0``); it is read again when its modification time changes
(checked at most every 0.2 s). ``time.time`` / ``time.time_ns`` are replaced before the daemon
is imported, so everything the daemon decides with the wall clock (the signature window, the
status's ``t_unix_ns``) sees the step, while the monotonic clock runs on, as on a computer
whose clock NTP or an operator stepped. (libfaketime 0.9.10 cannot step only the wall clock:
with FAKETIME_DONT_FAKE_MONOTONIC Python's sleeps fail with EINVAL.)"""

from __future__ import annotations

import os
import sys
import time

_real_ns = time.time_ns
_path = sys.argv[1]
_state = {"checked": 0.0, "mtime": None, "offset_ns": 0}


def _offset_ns() -> int:
    now = time.monotonic()
    if now - _state["checked"] >= 0.2:
        _state["checked"] = now
        try:
            mtime = os.stat(_path).st_mtime_ns
            if mtime != _state["mtime"]:
                _state["mtime"] = mtime
                _state["offset_ns"] = int(float(open(_path).read().strip() or 0) * 1e9)
        except (OSError, ValueError):
            pass
    return _state["offset_ns"]


def time_ns() -> int:
    return _real_ns() + _offset_ns()


time.time_ns = time_ns
time.time = lambda: time_ns() / 1e9

if __name__ == "__main__":
    from onboard.cli import main
    sys.exit(main(sys.argv[2:]))
