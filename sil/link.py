"""The network edge of the SIL: one UDP socket with fault injection (loss, bursts, latency, cut).

`UdpLink` owns the non-blocking socket and the delay queues; `shared.sil.faults.FaultInjector`
decides, per packet and direction, whether it is dropped (seeded, so a run is reproducible for a
given packet sequence).

Addresses: ``udpout:HOST:PORT`` (send to a listening ground station; replies come back to our
ephemeral port) or ``udpin:HOST:PORT`` (bind and reply to the last sender). ``udpout://`` and
``udpin://`` spellings are accepted too.

Threading: `UdpLink` is owned by one thread (the SIL loop). `LinkFaults` settings are replaced
atomically (`FaultInjector.set(...)` swaps one immutable object), so other threads may change
them at any time. Times are wall-clock seconds (`time.monotonic()`).
"""

from __future__ import annotations

import heapq
import itertools
import socket

from shared.sil.config import parse_address
from shared.sil.errors import SilError
from shared.sil.faults import FaultInjector

_MAX_DATAGRAM = 65535


class UdpLink:
    """A non-blocking UDP endpoint that applies a `FaultInjector` both ways.

    Blocking: never; `recv` returns what is ready. Resource handling: `close()` is idempotent;
    using a closed link raises SilError.
    """

    def __init__(self, address: str, injector: FaultInjector) -> None:
        self.mode, host, port = parse_address(address)
        self.injector = injector
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)
        try:
            if self.mode == "udpin":
                self._sock.bind((host, port))
                self.remote: tuple[str, int] | None = None
            else:
                self._sock.bind(("0.0.0.0" if host not in ("127.0.0.1", "localhost")
                                 else "127.0.0.1", 0))
                self.remote = (socket.gethostbyname(host), port)
        except OSError as exc:
            self._sock.close()
            raise SilError(f"cannot open link {address!r}: {exc}") from None
        self._sock.setblocking(False)
        self._tx_delay: list[tuple[float, int, bytes]] = []
        self._rx_delay: list[tuple[float, int, bytes, tuple[str, int]]] = []
        self._counter = itertools.count()
        self._closed = False
        self.bytes_tx = 0
        self.bytes_rx = 0

    @property
    def local_address(self) -> tuple[str, int]:
        self._check()
        host, port = self._sock.getsockname()[:2]
        return str(host), int(port)

    def fileno(self) -> int:
        self._check()
        return self._sock.fileno()

    def send(self, data: bytes, now_s: float) -> None:
        """Queue or send one datagram (dropped silently by faults or if no peer is known yet)."""
        self._check()
        if not self.injector.admit("tx"):
            return
        latency = self.injector.faults.latency_s
        if latency > 0.0:
            heapq.heappush(self._tx_delay, (now_s + latency, next(self._counter), data))
        else:
            self._sendto(data)

    def recv(self, now_s: float) -> list[bytes]:
        """Datagrams that arrived (after faults) and whose added latency has elapsed."""
        self._check()
        out: list[bytes] = []
        latency = self.injector.faults.latency_s
        while True:
            try:
                data, addr = self._sock.recvfrom(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                break
            except ConnectionRefusedError:  # ICMP port unreachable from an earlier send
                continue
            self.bytes_rx += len(data)
            if not self.injector.admit("rx"):
                continue
            if latency > 0.0:
                heapq.heappush(self._rx_delay, (now_s + latency, next(self._counter), data, addr))
            else:
                self._learn(addr)
                out.append(data)
        while self._rx_delay and self._rx_delay[0][0] <= now_s:
            _, _, data, addr = heapq.heappop(self._rx_delay)
            self._learn(addr)
            out.append(data)
        return out

    def flush(self, now_s: float) -> None:
        """Send delayed datagrams that are due."""
        self._check()
        while self._tx_delay and self._tx_delay[0][0] <= now_s:
            self._sendto(heapq.heappop(self._tx_delay)[2])

    def next_due_s(self) -> float | None:
        """Wall time of the next delayed datagram (either direction), or None."""
        dues = [q[0][0] for q in (self._tx_delay, self._rx_delay) if q]
        return min(dues) if dues else None

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._sock.close()

    def _learn(self, addr: tuple[str, int]) -> None:
        if self.mode == "udpin":
            self.remote = (addr[0], addr[1])

    def _sendto(self, data: bytes) -> None:
        if self.remote is None:
            return
        try:
            self._sock.sendto(data, self.remote)
            self.bytes_tx += len(data)
        except (BlockingIOError, ConnectionRefusedError, InterruptedError):
            pass  # UDP: a full buffer or an absent listener is a lost packet

    def _check(self) -> None:
        if self._closed:
            raise SilError("UdpLink is closed")
