"""Can the daemon have its endpoints? Probes for the Zenoh listen endpoints and the MAVLink link.

`listen_problem` binds a throw-away socket to a Zenoh listen endpoint (``tcp/HOST:PORT``,
``tls/...``; ``udp/`` and ``quic/`` on UDP) and says why it cannot be had: already in use (another
daemon?), not an address of this machine, or a privileged port. `mavlink_problem` does the same
for a MAVSDK ``udpin://`` url and checks that a ``serial://`` device exists and is readable and
writable. A None answer means "looks fine": the real bind can still lose a race, which
`bind_error_key` then names from Zenoh's error message. Used by ``stratos-onboard run`` (before
opening the session) and ``check-config``. Blocking, fast (no packet is sent).
"""

from __future__ import annotations

import errno
import os
import socket
import stat
from collections.abc import Sequence

_TCP = ("tcp/", "tls/")
_UDP = ("udp/", "quic/")


def _host_port(rest: str) -> tuple[str, int] | None:
    """``HOST:PORT`` or ``[V6]:PORT`` (Zenoh's ``#option`` suffixes dropped); None if not one."""
    rest = rest.split("#", 1)[0].split("?", 1)[0]
    host, sep, port = rest.rpartition(":")
    if not sep or not port.isdigit():
        return None
    return host.strip("[]"), int(port)


def _bind_problem(host: str, port: int, kind: int) -> str | None:
    try:
        infos = socket.getaddrinfo(host or None, port, type=kind, flags=socket.AI_PASSIVE)
    except socket.gaierror as exc:
        return f"cannot resolve {host!r} ({exc.strerror})"
    family, _, _, _, addr = infos[0]
    with socket.socket(family, kind) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(addr)
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                return f"port {port} is already in use on {host} (another stratos-onboard running?)"
            if exc.errno == errno.EADDRNOTAVAIL:
                return f"{host} is not an address of this machine"
            if exc.errno == errno.EACCES:
                return f"port {port} needs privileges (use a port >= 1024)"
            return f"cannot bind {host}:{port} ({exc.strerror})"
    return None


def listen_problem(endpoint: str) -> str | None:
    """Why the Zenoh ``endpoint`` cannot be listened on now, or None."""
    proto = next((p for p in _TCP + _UDP if endpoint.startswith(p)), None)
    if proto is None:
        return None                              # unixsock-stream/..., checked by Zenoh itself
    hp = _host_port(endpoint[len(proto):])
    if hp is None:
        return f"{endpoint!r} is not PROTO/HOST:PORT"
    return _bind_problem(hp[0], hp[1], socket.SOCK_STREAM if proto in _TCP else socket.SOCK_DGRAM)


def listen_problems(endpoints: Sequence[str], key: str = "zenoh.listen") -> list[str]:
    """``"zenoh.listen[i]: <endpoint>: <problem>"`` for every endpoint that cannot be had."""
    out = []
    for i, ep in enumerate(endpoints):
        p = listen_problem(ep)
        if p is not None:
            out.append(f"{key}[{i}]: {ep}: {p}")
    return out


def mavlink_problem(url: str) -> str | None:
    """Why the MAVSDK connection ``url`` cannot be opened now (``udpin://`` bind, ``serial://``
    device), or None (outgoing urls are not probed)."""
    if url.startswith("udpin://"):
        hp = _host_port(url[len("udpin://"):])
        return None if hp is None else _bind_problem(hp[0], hp[1], socket.SOCK_DGRAM)
    if url.startswith("serial://"):
        dev = url[len("serial://"):].rsplit(":", 1)[0]
        try:
            st = os.stat(dev)
        except OSError:
            return f"serial device {dev} does not exist"
        if not stat.S_ISCHR(st.st_mode):
            return f"{dev} is not a character device"
        if not os.access(dev, os.R_OK | os.W_OK):
            return (f"no read/write access to {dev} (the service needs the group of the device, "
                    "e.g. dialout, and DeviceAllow= for it)")
    return None


def bind_error_key(exc: BaseException, endpoints: Sequence[str], key: str = "zenoh.listen") -> str | None:
    """The config key (``zenoh.listen[i]``) of a Zenoh "Address already in use" error, or None
    when ``exc`` is not one."""
    text = str(exc)
    if "Address already in use" not in text and "os error 98" not in text:
        return None
    for i, ep in enumerate(endpoints):
        hp = _host_port(ep.split("/", 1)[-1])
        if hp is not None and f":{hp[1]}" in text:
            return f"{key}[{i}]"
    return key
