"""`SilAutopilot`: the SIL autopilot running in a background thread on a UDP link.

The autopilot is the pure `shared.sil.core.AutopilotCore`; this module gives it a socket, a
clock, the map file, the dataman file and a thread. Usage from tests and other packages::

    cfg = SilConfig(link=f"udpout:127.0.0.1:{port}", home_lat_deg=49.7, home_lon_deg=19.2,
                    home_alt_amsl_m=400, start_lat_deg=49.7, start_lon_deg=19.2,
                    start_alt_amsl_m=900, start_heading_deg=90, speed=50)
    with SilAutopilot(cfg) as sil:           # or: sil = SilAutopilot(cfg).start(); sil.close()
        ...                                   # fly it with MAVSDK
        sil.apply_fault("cut"); sil.apply_fault("restore")
        sil.wait_for_event("item_reached", timeout_s=30)

Threading: one loop thread owns the `AutopilotCore`, the socket and the record files. Each loop
iteration publishes its records and state (and stores the dataman) before it sends that iteration's
messages, so a client that got an answer finds the records behind it in `events()` (and the
state it led to in `mode`, `crashed`, `snapshot`). Public
methods may be called from any thread: mutations (faults, telemetry freeze, GPS loss) are queued
to the loop and applied within one loop iteration; queries read values the loop publishes
atomically. Blocking: `start()` returns once the socket is bound (a few ms); `close()` joins
the thread (at most one loop iteration, <= 50 ms); `wait_for_event` blocks up to its timeout
(use `await asyncio.to_thread(...)` from async code, or `await sil.wait_for_event_async(...)`).

Pacing: simulation time advances at `speed` x wall time in guidance steps of
clamp(speed x 10 ms, dt_s, 0.25 s); if the CPU cannot keep up, the simulation runs flat out and
`realtime_factor` reports what was achieved. HEARTBEAT is sent at `heartbeat_hz` of *wall* time
so a MAVSDK client (3 s disconnect rule) stays connected at any speed, and at once on a mode or
arming change.

Resource handling: `close()` is idempotent; it stops the thread, closes the socket and writes
the logs (NPZ trajectories are written only then). A crash stops the plant, not the thread.
"""

from __future__ import annotations

import asyncio
import logging
import queue
import select
import threading
import time
from collections.abc import Callable
from typing import Any

from shared.sil.config import ScheduledFault, SilConfig, check_fault
from shared.sil.core import AutopilotCore, Environment
from shared.sil.errors import SilError
from shared.sil.faults import FaultInjector, LinkFaults
from shared.sil.mavlink import MAVLinkMessage, mavlink2, new_codec
from shared.sil.routing import Router
from shared.sil.telemetry import Snapshot
from sil.environment import load_environment
from sil.link import UdpLink
from sil.records import EventLog, TrajectoryLog
from sil.storage import load_dataman, store_dataman

log = logging.getLogger(__name__)

_MAX_SLEEP_S = 0.05
_STEP_BUDGET_S = 0.02
#: while a mission transfer runs: one answer per loop iteration, so a simulation running behind
#: its speed factor (CPU-bound at x50-x100) must not add 20 ms to every item's round trip
#: (PX4 answers mission requests from its MAVLink thread, independently of the simulation)
_TRANSFER_STEP_BUDGET_S = 0.002


class SilAutopilot:
    """The SIL autopilot on a background thread (see the module docstring)."""

    def __init__(self, config: SilConfig, env: Environment | None = None) -> None:
        if not isinstance(config, SilConfig):
            raise SilError(f"config must be a SilConfig, got {config!r}")
        self.config = config
        self._env = env
        self._core: AutopilotCore | None = None
        self._link: UdpLink | None = None
        self._gcs_link: UdpLink | None = None       # link 1, a ground station (--gcs-link)
        self._injector = FaultInjector(config.faults, seed=config.seed)
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._commands: queue.SimpleQueue[Callable[[AutopilotCore], None]] = queue.SimpleQueue()
        self._events: list[dict[str, Any]] = []
        self._events_cv = threading.Condition()
        self._event_log: EventLog | None = None
        self._traj: TrajectoryLog | None = None
        self._closed = False
        self._error: BaseException | None = None
        self._pub: dict[str, Any] = {}
        self._wall_start = 0.0

    # -- lifecycle -----------------------------------------------------------------------------
    def start(self) -> SilAutopilot:
        """Build the core, bind the socket and start the loop thread. Returns self."""
        if self._closed:
            raise SilError("SilAutopilot is closed")
        if self._thread is not None:
            raise SilError("SilAutopilot already started")
        env = self._env or load_environment(self.config)
        self._core = AutopilotCore(self.config, env, dataman=load_dataman(self.config.dataman_path),
                                   utc_start_s=time.time())
        try:
            self._link = UdpLink(self.config.link, self._injector)
            if self.config.gcs_link is not None:
                self._gcs_link = UdpLink(self.config.gcs_link, FaultInjector(LinkFaults(), seed=self.config.seed))
            self._event_log = EventLog(self.config.events_path)
            if self.config.log_path is not None:
                self._traj = TrajectoryLog(self.config.log_path)
        except BaseException:
            self._release()
            raise
        self._publish(self._core, time.monotonic())
        self._flush_records(self._core)
        self._thread = threading.Thread(target=self._run, name="stratos-sil", daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        """Stop the loop, close the socket, write the logs. Idempotent."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        if self._core is not None:
            self._core.record("stopped", t_wall_run_s=round(time.monotonic() - self._wall_start, 3))
            self._flush_records(self._core)
        self._release()

    def _release(self) -> None:
        for res in (self._link, self._gcs_link, self._event_log, self._traj):
            if res is not None:
                res.close()

    def __enter__(self) -> SilAutopilot:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    async def __aenter__(self) -> SilAutopilot:
        return self.start()

    async def __aexit__(self, *exc: object) -> None:
        await asyncio.to_thread(self.close)

    # -- queries (any thread) ------------------------------------------------------------------
    @property
    def local_address(self) -> tuple[str, int]:
        """(host, port) of the SIL's UDP socket."""
        if self._link is None:
            raise SilError("SilAutopilot not started")
        local: tuple[str, int] = self._pub.get("local") or self._link.local_address
        return local

    @property
    def gcs_local_address(self) -> tuple[str, int] | None:
        """(host, port) of the ground-station link's socket (link 1), None without one."""
        return self._gcs_link.local_address if self._gcs_link is not None else None

    @property
    def error(self) -> BaseException | None:
        """The exception that ended the loop thread, if any."""
        return self._error

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    @property
    def t_sim_s(self) -> float:
        return float(self._pub.get("t_sim_s", 0.0))

    @property
    def mode(self) -> str:
        return str(self._pub.get("mode", ""))

    @property
    def crashed(self) -> bool:
        return bool(self._pub.get("crashed", False))

    @property
    def snapshot(self) -> Snapshot | None:
        """The true vehicle state (not affected by frozen telemetry / GPS loss)."""
        return self._pub.get("snapshot")

    @property
    def realtime_factor(self) -> float:
        """Simulation seconds per wall second since start."""
        wall = time.monotonic() - self._wall_start
        return self.t_sim_s / wall if wall > 0 else 0.0

    @property
    def link_stats(self) -> dict[str, Any]:
        inj = self._injector
        return {"dropped": dict(inj.dropped), "passed": dict(inj.passed)}

    def events(self, kind: str | None = None) -> list[dict[str, Any]]:
        """Copies of the event records so far (optionally one kind)."""
        with self._events_cv:
            return [dict(e) for e in self._events if kind is None or e["event"] == kind]

    def wait_for_event(self, kind: str, timeout_s: float,
                       predicate: Callable[[dict[str, Any]], bool] | None = None,
                       ) -> dict[str, Any]:
        """Block until an event `kind` (matching `predicate`) exists; raises TimeoutError."""
        deadline = time.monotonic() + timeout_s
        with self._events_cv:
            while True:
                for e in self._events:
                    if e["event"] == kind and (predicate is None or predicate(e)):
                        return dict(e)
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no {kind!r} event within {timeout_s} s")
                self._events_cv.wait(min(left, 0.1))

    async def wait_for_event_async(self, kind: str, timeout_s: float,
                                   predicate: Callable[[dict[str, Any]], bool] | None = None,
                                   ) -> dict[str, Any]:
        return await asyncio.to_thread(self.wait_for_event, kind, timeout_s, predicate)

    # -- faults (any thread) -------------------------------------------------------------------
    def apply_fault(self, kind: str, value: float | None = None) -> None:
        """Apply a fault now: cut / restore (silent total link loss both ways), loss=P,
        burst=N (drop the next N packets), latency=S (one-way, s), freeze / unfreeze (telemetry
        repeats stale values), gps-loss / gps-restore (fix_type 0, position not updated),
        drop-final-ack (the final MISSION_ACK of the next upload is lost), datalink-loss /
        datalink-restore (GCS heartbeats stop being heard: PX4's datalink-loss failsafe fires
        after COM_DL_LOSS_T), geofence-breach / geofence-clear (the geofence reports a breach
        wherever the aircraft is: GF_ACTION), battery-drain=X (the battery drains X times
        faster from now: a failing pack; 1 restores), drop-item-reached / item-reached-restore
        (no MISSION_ITEM_REACHED is sent, its repeats neither: completion is then known from
        MISSION_CURRENT alone)."""
        check_fault(kind, value)
        self._commands.put(lambda core: self._do_fault(core, kind, value))

    def set_link_faults(self, **settings: Any) -> None:
        """Change `LinkFaults` settings (loss, burst_prob, burst_len, latency_s, cut) now."""
        LinkFaults(**{**self._injector.faults.__dict__, **settings})   # validate here
        self._commands.put(lambda core: self._set_link(core, settings))

    def _set_link(self, core: AutopilotCore, settings: dict[str, Any]) -> None:
        self._injector.set(**settings)
        core.record("link_faults", **settings)

    def _do_fault(self, core: AutopilotCore, kind: str, value: float | None) -> None:
        inj = self._injector
        if kind == "cut":
            inj.set(cut=True)
        elif kind == "restore":
            inj.set(cut=False)
        elif kind == "loss":
            inj.set(loss=float(value))  # type: ignore[arg-type]
        elif kind == "latency":
            inj.set(latency_s=float(value))  # type: ignore[arg-type]
        elif kind == "burst":
            inj.start_burst(int(value))  # type: ignore[arg-type]
        elif kind in ("freeze", "unfreeze"):
            core.set_frozen(kind == "freeze")
        elif kind in ("gps-loss", "gps-restore"):
            core.set_gps_lost(kind == "gps-loss")
        elif kind == "drop-final-ack":
            core.protocol.drop_next_final_ack()
        elif kind in ("datalink-loss", "datalink-restore"):
            core.failsafe.set_datalink_deaf(kind == "datalink-loss", time.monotonic())
        elif kind in ("geofence-breach", "geofence-clear"):
            core.failsafe.set_forced_breach(kind == "geofence-breach")
        elif kind in ("drop-item-reached", "item-reached-restore"):
            core.set_drop_item_reached(kind == "drop-item-reached")
        elif kind == "battery-drain":
            core.vehicle.battery.drain_factor = float(value)  # type: ignore[arg-type]
        core.record("fault", kind=kind, value=value)

    # -- the loop ------------------------------------------------------------------------------
    def _run(self) -> None:
        core, link = self._core, self._link
        assert core is not None and link is not None
        links = [link] + ([self._gcs_link] if self._gcs_link is not None else [])
        try:
            self._loop(core, links)
        except BaseException as exc:  # noqa: BLE001 - reported via .error and the log
            self._error = exc
            log.exception("SIL loop failed")
            core.record("error", message=repr(exc))
            self._flush_records(core)

    def _loop(self, core: AutopilotCore, links: list[UdpLink]) -> None:
        cfg = self.config
        codec = new_codec(cfg.sysid, cfg.compid)
        router = Router(len(links), cfg.sysid, cfg.compid, (cfg.forwarding,) * len(links),
                        forward_heartbeats=core.params.int("MAV_HB_FORW_EN") != 0)
        speed = cfg.speed
        dt = cfg.dt_s
        chunk = min(max(round(speed * 0.01 / dt), 1) * dt, max(dt, 0.25))
        faults = sorted(cfg.scheduled_faults, key=lambda f: f.t_sim_s)
        hb_period = 1.0 / cfg.heartbeat_hz
        log_period = 1.0 / cfg.log_rate_hz
        wall0 = time.monotonic()
        self._wall_start = wall0
        sim0 = core.t_s
        next_hb = wall0
        next_log = core.t_s
        while not self._stop.is_set():
            now = time.monotonic()
            while True:
                try:
                    self._commands.get_nowait()(core)
                except queue.Empty:
                    break
            for i, link in enumerate(links):
                for data in link.recv(now):
                    self._receive(core, codec, router, links, i, data, now)
            core.poll(now)
            target = sim0 + (now - wall0) * speed
            budget_end = now + (_STEP_BUDGET_S if core.protocol.state == "idle" else _TRANSFER_STEP_BUDGET_S)
            while core.t_s + chunk <= target + 1e-9:
                core.advance(chunk)
                while faults and faults[0].t_sim_s <= core.t_s:
                    f = faults.pop(0)
                    self._do_fault(core, f.kind, f.value)
                if self._traj is not None and core.t_s >= next_log - 1e-9:
                    self._log_row(core)
                    next_log += log_period
                if time.monotonic() > budget_end:
                    break
            now = time.monotonic()
            out = core.take_outbox()
            if core.heartbeat_due:
                core.heartbeat_due = False
                out.append(core.heartbeat())
            if now >= next_hb:
                out.append(core.heartbeat())
                next_hb += hb_period
                if next_hb <= now:
                    next_hb = now + hb_period
            # records, the dataman and the published state first: whoever receives an answer
            # finds what led to it
            self._flush_records(core)
            if core.dataman_dirty and cfg.dataman_path is not None:
                store_dataman(cfg.dataman_path, core.dataman_state())
            self._publish(core, now)
            for msg in out:
                data = _encode(codec, msg)
                for i in router.links_for(msg):
                    links[i].send(data, now)
            for i, link in enumerate(links):            # each link at its own stream rates
                for msg in core.telemetry(now, i):
                    link.send(_encode(codec, msg), now)
            for link in links:
                link.flush(now)
            # sleep until the next thing to do (or a packet arrives)
            wake = min(next_hb, wall0 + (core.t_s + chunk - sim0) / speed)
            for t in (core.protocol.next_deadline_s(), *(ln.next_due_s() for ln in links)):
                if t is not None:
                    wake = min(wake, t)
            timeout = min(max(wake - time.monotonic(), 0.0), _MAX_SLEEP_S)
            if timeout > 0:
                select.select([ln.fileno() for ln in links], [], [], timeout)

    @staticmethod
    def _receive(core: AutopilotCore, codec: Any, router: Router, links: list[UdpLink], i: int,
                 data: bytes, now: float) -> None:
        """One datagram from link ``i``: each message is handled and forwarded as PX4 does
        (`shared.sil.routing`)."""
        try:
            msgs = codec.parse_buffer(data) or []
        except mavlink2.MAVError:
            return
        for msg in msgs:
            if msg.get_type() == "BAD_DATA":
                continue
            router.heard(i, msg)
            core.handle(msg, now, i)
            for j in router.forward_to(i, msg):
                links[j].send(bytes(msg.get_msgbuf()), now)

    def _log_row(self, core: AutopilotCore) -> None:
        assert self._traj is not None
        s = core.snapshot
        self._traj.append(s.t_s, s.lat_deg, s.lon_deg, s.alt_amsl_m, s.airspeed_mps,
                          s.groundspeed_mps, core.nav.mode.value)

    def _publish(self, core: AutopilotCore, now: float) -> None:
        assert self._link is not None
        local = self._pub.get("local") or self._link.local_address
        self._pub = {"t_sim_s": core.t_s, "mode": core.nav.mode.value, "crashed": core.crashed,
                     "snapshot": core.snapshot, "local": local}

    def _flush_records(self, core: AutopilotCore) -> None:
        recs = core.take_records()
        if not recs:
            return
        t_wall = time.time()
        with self._events_cv:
            for r in recs:
                r = {"t_sim_s": r.pop("t_sim_s"), "t_wall_s": round(t_wall, 3), **r}
                self._events.append(r)
                if self._event_log is not None:
                    self._event_log.write(r)
            self._events_cv.notify_all()


def _encode(codec: Any, msg: MAVLinkMessage) -> bytes:
    data: bytes = msg.pack(codec)
    codec.seq = (codec.seq + 1) % 256
    return data


def scheduled(text: str) -> ScheduledFault:
    """Parse 'KIND[=VALUE]@T_SIM_S' (the CLI's --fault)."""
    return ScheduledFault.parse(text)


__all__ = ["SilAutopilot", "scheduled"]
