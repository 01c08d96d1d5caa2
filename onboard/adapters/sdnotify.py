"""systemd notification protocol over ``$NOTIFY_SOCKET`` (own implementation, no libsystemd).

Datagrams ``READY=1``, ``STATUS=...``, ``WATCHDOG=1``, ``STOPPING=1`` to an AF_UNIX datagram socket;
a path starting with ``@`` is in the abstract namespace (leading NUL byte). Without
``$NOTIFY_SOCKET`` (not run by systemd) every call is a cheap no-op. ``watchdog_interval_s`` is half
of ``$WATCHDOG_USEC`` when ``$WATCHDOG_PID`` is absent or ours, else None.

Sending never blocks (MSG_DONTWAIT) and never raises: a full or vanished socket is logged once.
"""

from __future__ import annotations

import logging
import os
import socket
from collections.abc import Mapping

log = logging.getLogger(__name__)


class SdNotifier:
    def __init__(self, environ: Mapping[str, str] | None = None) -> None:
        env = os.environ if environ is None else environ
        addr = env.get("NOTIFY_SOCKET", "")
        self._addr: str | bytes | None = None
        if addr:
            self._addr = ("\0" + addr[1:]) if addr.startswith("@") else addr
        self._sock: socket.socket | None = None
        self._warned = False
        self.watchdog_interval_s: float | None = None
        usec = env.get("WATCHDOG_USEC", "")
        pid = env.get("WATCHDOG_PID", "")
        if usec.isdigit() and int(usec) > 0 and (not pid or pid == str(os.getpid())):
            self.watchdog_interval_s = int(usec) / 2e6

    @property
    def enabled(self) -> bool:
        return self._addr is not None

    def notify(self, *fields: str) -> bool:
        """Send ``KEY=VALUE`` lines in one datagram; True when sent."""
        if self._addr is None:
            return False
        msg = "\n".join(fields).encode("utf-8")
        try:
            if self._sock is None:
                self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM | socket.SOCK_CLOEXEC)
            self._sock.sendto(msg, socket.MSG_DONTWAIT, self._addr)
            return True
        except OSError as exc:
            if not self._warned:
                log.warning("sd_notify to %r failed: %s", self._addr, exc,
                            extra={"event": "sd_notify_failed", "error": str(exc)})
                self._warned = True
            return False

    def ready(self, status: str = "") -> bool:
        return self.notify("READY=1", *([f"STATUS={status}"] if status else []))

    def status(self, text: str) -> bool:
        return self.notify(f"STATUS={text}")

    def watchdog(self) -> bool:
        return self.notify("WATCHDOG=1")

    def stopping(self, status: str = "") -> bool:
        return self.notify("STOPPING=1", *([f"STATUS={status}"] if status else []))

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None
