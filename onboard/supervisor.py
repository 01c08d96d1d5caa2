"""The onboard daemon: one `asyncio.TaskGroup` owns every service.

```
 GCS --Zenoh--> GroundService --verify--> MissionService (MissionCore + LinkMonitor, sans-I/O)
                  | map chunks -> FileMapStore -> MapService -> planner map + ObstacleChecker
 MissionService --actions--> AutopilotService -> MavsdkAutopilot (MAVSDK) -> SIL / PX4
                          --> PlannerService  -> LppPlanner (OMPL worker process)
                          --> PersistService  -> FileMapStore (state.json, atomic)
                --MissionStatus (published after every step)--> TelemetryService
 TelemetryService -> Status + MissionReport on Zenoh, systemd STATUS=;  watchdog -> WATCHDOG=1
```

The layers and the path of an event through them: docs/architecture.md.

Start-up: the persisted snapshot (plan, mission, progress, map) is restored first, the link and the
services start, READY=1 is sent as soon as they run (the autopilot may still be absent: the status
says "waiting for the autopilot"); the LPP worker and the map load in the background (planning
requests made meanwhile wait for them). On every
autopilot connection, reconnection or restart the core's mission is *ensured* (kept when the
autopilot already has it), never replaced by another one. A corrupt, unusable or lost snapshot
never stops the start (it is logged and moved aside): the core then adopts what the autopilot
flies (`onboard.core.recovery`); a lost replay table makes the verifier refuse every request
until a full window of trusted time has passed (`shared.plan.signing`).

Trust: the ground link's presence comes from signed heartbeats (`onboard.core.link.Presence`),
the verifier's time window from `onboard.adapters.system_clock.TrustedClock` (synchronised
system clock, else the autopilot's GPS time, else none: sequence numbers only), and the
resource limits of requests, map transfers, bundles and missions from the config's ``limits``.

Shutdown (``stop`` event, SIGTERM in the CLI): STOPPING=1, cancel the task group, flush the state,
close link/planner/autopilot concurrently, bounded by ``shutdown_timeout_s`` (< 5 s).
Error handling: an unexpected exception in a service ends the task group and `run` raises it
(systemd restarts the unit: Restart=on-failure); the state on disk stays consistent.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PublicKey

from shared.maps.bundle import BundleLimits
from shared.plan import Verifier
from onboard.adapters.autopilot import Autopilot
from onboard.adapters.ground import GroundLink
from onboard.adapters.planner import Planner
from onboard.adapters.sdnotify import SdNotifier
from onboard.adapters.store import FileMapStore, LoadStatus
from onboard.adapters.system_clock import TrustedClock, system_synced
from onboard.config import OnboardConfig
from onboard.core import AIRBORNE, CoreConfig, LinkMonitor, MissionCore
from onboard.core.checker import map_coverage_problem
from onboard.core.clock import ClockPolicy
from onboard.core.intake import IntakeLimits
from onboard.core.link import Presence
from onboard.core.transfer import TransferLimits
from onboard.services.autopilot import AutopilotService
from onboard.services.ground import GroundService
from onboard.services.maps import MapService
from onboard.services.mission import MissionService
from onboard.services.persist import HEARTBEAT_PERSIST_S, PersistService, restore_heartbeat_margin
from onboard.services.planner import PlannerService
from onboard.services.telemetry import TelemetryService

log = logging.getLogger(__name__)


class _Stop(Exception):
    """Raised inside the task group to end it on request."""


def core_config(cfg: OnboardConfig) -> CoreConfig:
    p = cfg.planner
    return CoreConfig(home=cfg.home, lookahead_s=p.lookahead_s, planner_budget_s=p.budget_s,
                      max_plan_attempts=p.max_attempts, retry_s=p.retry_s, goal_tolerance_m=p.goal_tolerance_m,
                      deviation_m=p.deviation_m, replan_period_s=p.replan_period_s,
                      hold_min_alt_amsl_m=p.hold_min_alt_amsl_m, standby_rth=p.standby_rth,
                      params=cfg.autopilot, faults=cfg.faults, max_mission_items=cfg.limits.max_mission_items)


@dataclass
class Adapters:
    autopilot: Autopilot
    link: GroundLink
    planner: Planner
    notifier: SdNotifier


def real_adapters(cfg: OnboardConfig) -> Adapters:
    from onboard.adapters.mavsdk_autopilot import MavsdkAutopilot
    from onboard.adapters.planner import LppPlanner
    from onboard.adapters.zenoh_link import ZenohGroundLink
    return Adapters(MavsdkAutopilot(cfg.mavlink.url, cfg.mavlink.connect_timeout_s, cfg.mavlink.stream_rate_hz),
                    ZenohGroundLink(cfg.vehicle_id, cfg.zenoh, IntakeLimits(max_bytes=cfg.limits.max_request_bytes)),
                    LppPlanner(config=cfg.planner.lpp_config()), SdNotifier())


class Supervisor:
    def __init__(self, cfg: OnboardConfig, adapters: Adapters, *, clock_ns: Callable[[], int] = time.monotonic_ns,
                 shutdown_timeout_s: float = 4.0, unix_clock_ns: Callable[[], int] = time.time_ns,
                 clock_synced: Callable[[], bool | None] = system_synced) -> None:
        self.cfg = cfg
        self.ad = adapters
        self._clock = clock_ns
        self.shutdown_timeout_s = shutdown_timeout_s
        lim = cfg.limits
        self.store = FileMapStore(cfg.cache_dir, TransferLimits(max_bundle_bytes=lim.max_map_bytes,
                                                                max_total_bytes=max(lim.max_transfer_bytes,
                                                                                    lim.max_map_bytes),
                                                                timeout_s=lim.transfer_timeout_s))
        now = clock_ns()
        ccfg = core_config(cfg)
        self.core = self._restore_core(ccfg, now)
        presence = Presence(cfg.presence)
        lease_s = cfg.heartbeat_timeout_s if presence is Presence.SIGNED_HEARTBEATS else \
            max(cfg.zenoh.lease_ms / 1000.0, 1.0)
        replay = self.store.load_replay()
        margin_s = HEARTBEAT_PERSIST_S if any(k.endswith("/heartbeat") for k in replay.last_seq) else 0.0
        self.monitor = LinkMonitor(now, lease_s=lease_s, grace_s=cfg.grace_s, presence=presence, startup_s=margin_s)
        self.trusted_clock = TrustedClock(ClockPolicy(cfg.security.trusted_time), adapters.autopilot,
                                          unix_ns=unix_clock_ns, mono_ns=clock_ns, synced=clock_synced)
        adapters.planner.use_clock(self.trusted_clock.now_ns)   # mission time -> the wind's time axis
        trusted = {k.key_id: Ed25519PublicKey.from_public_bytes(k.raw) for k in cfg.security.trusted_keys}
        lost = replay.status is LoadStatus.CORRUPT
        if lost:
            log.error("replay table lost: every request is refused until %.0f s of trusted time have passed",
                      cfg.security.replay_window_s, extra={"event": "replay_table_lost"})
        self.verifier = Verifier(trusted, cfg.vehicle_id, cfg.security.replay_window_s,
                                 clock_ns=self.trusted_clock.now_ns, last_seq=restore_heartbeat_margin(replay.last_seq),
                                 table_lost=lost, floor_unix_ns=replay.floor_unix_ns)
        self.persist = PersistService(self.store)
        if not self.core.adopter.wanted:                  # from now on a missing state file was lost
            self.persist.save_state(self.core.snapshot())
        self.ap_service = AutopilotService(adapters.autopilot, self._post)
        self.planner_service = PlannerService(adapters.planner, self._post)
        self.mission = MissionService(self.core, self.monitor, on_autopilot=self.ap_service.submit,
                                      on_planning=self.planner_service.submit,
                                      on_cancel_planning=self.planner_service.cancel,
                                      on_persist=self.persist.save_state, clock_ns=clock_ns)
        self.maps = MapService(self.store, adapters.planner, self._post,
                               limits=BundleLimits(max_file_bytes=lim.max_map_bytes,
                                                   max_terrain_nodes=lim.max_terrain_nodes),
                               guard=self._map_guard)
        self.ground = GroundService(adapters.link, self.verifier, self.store, self.maps,
                                    post_link=self.mission.post, ask=self.mission.ask,
                                    save_replay=self.persist.save_replay, mission_capacity=self._mission_capacity,
                                    durable=self.persist.flush,
                                    housekeeping_s=min(10.0, lim.transfer_timeout_s / 2))
        self.telemetry = TelemetryService(cfg.vehicle_id, self.mission, adapters.link, adapters.notifier,
                                          cfg.telemetry_rate_hz,
                                          time_source=lambda: self.trusted_clock.current_source().value)
        self.ready = asyncio.Event()
        self.map_ready = asyncio.Event()

    def _restore_core(self, ccfg: CoreConfig, now: int) -> MissionCore:
        """The persisted core; without a usable one (corrupt, unusable, or missing from a folder used
        before: the state is written at every start) a core that adopts the autopilot's truth
        (`MissionCore.lost`); a fresh folder starts idle."""
        status, snap = self.store.load_state_status()
        why = {LoadStatus.CORRUPT: "corrupt", LoadStatus.MISSING: "missing"}.get(status, "")
        if snap is not None:
            try:
                return MissionCore.restore(ccfg, now, snap)
            except Exception as exc:          # any content: never a crash loop under systemd
                log.error("persisted state unusable (%s: %s)", type(exc).__name__, exc,
                          extra={"event": "restore_failed", "error": str(exc)})
                why = f"unusable ({type(exc).__name__})"
        if status is LoadStatus.MISSING and self.store.fresh:
            return MissionCore(ccfg, now)
        return MissionCore.lost(ccfg, now, why)

    def _map_guard(self, bundle: Any) -> str | None:
        """A map uploaded in flight must contain the aircraft and home (`map_coverage_problem`); read
        from the status the core published, never the core itself (another task owns it)."""
        s = self.mission.status
        return map_coverage_problem(bundle, s.vehicle.pose, self.cfg.home, s.vehicle.in_air or s.state in AIRBORNE)

    def _mission_capacity(self) -> int | None:
        reported = getattr(self.ad.autopilot, "mission_capacity", None)
        caps = [c for c in (self.cfg.limits.max_mission_items, reported) if isinstance(c, int)]
        return min(caps) if caps else None

    def _post(self, event: Any) -> None:
        self.mission.post(event)

    async def _startup_planner_and_map(self) -> None:
        try:
            await self.maps.start_planner()
            await self.maps.load_initial(self.cfg.map_bundle)
        finally:
            self.map_ready.set()

    async def _plan_after_startup(self) -> None:
        """Run the planning requests once the start-up map load is over: a restored core asked
        to plan before it (a replan command, a lost link) waits for the map, instead of failing
        at once with "no map loaded" and holding (seen by bench/faults.py kill_in_states)."""
        await self.map_ready.wait()
        await self.planner_service.run()

    async def _watchdog(self) -> None:
        n = self.ad.notifier
        interval = n.watchdog_interval_s
        if interval is None:
            return
        while True:
            n.watchdog()
            await asyncio.sleep(interval)

    async def _stop_when(self, stop: asyncio.Event) -> None:
        await stop.wait()
        raise _Stop()

    async def run(self, stop: asyncio.Event) -> None:
        log.info("onboard daemon starting for %s", self.cfg.vehicle_id,
                 extra={"event": "starting", "vehicle_id": self.cfg.vehicle_id, "state": self.mission.status.state.value,
                        "cache_dir": str(self.cfg.cache_dir)})
        try:
            await self.ad.link.open()
            async with asyncio.TaskGroup() as tg:
                tg.create_task(self.mission.run(), name="mission")
                tg.create_task(self.ad.autopilot.run(), name="autopilot")
                tg.create_task(self.ap_service.run_actions(), name="autopilot-actions")
                tg.create_task(self.ap_service.run_telemetry(), name="autopilot-telemetry")
                tg.create_task(self.ap_service.run_notices(), name="autopilot-notices")
                tg.create_task(self._plan_after_startup(), name="planner")
                tg.create_task(self.ground.run(), name="ground")
                tg.create_task(self.telemetry.run(), name="telemetry")
                tg.create_task(self.persist.run(), name="persist")
                tg.create_task(self._watchdog(), name="watchdog")
                tg.create_task(self._startup_planner_and_map(), name="startup")
                tg.create_task(self._stop_when(stop), name="stop")
                await asyncio.sleep(0)
                self.ad.notifier.ready(f"{self.mission.status.state.value}, services running, waiting for the autopilot")
                self.ready.set()
                log.info("onboard daemon ready", extra={"event": "ready", "state": self.mission.status.state.value})
        except* _Stop:
            pass
        finally:
            await self._shutdown()

    async def _shutdown(self) -> None:
        t0 = time.monotonic()
        self.ad.notifier.stopping("shutting down")
        try:
            async with asyncio.timeout(self.shutdown_timeout_s):
                await self.persist.flush()
                results = await asyncio.gather(self.ad.link.close(), self.ad.planner.close(),
                                               self.ad.autopilot.close(), return_exceptions=True)
                for r in results:
                    if isinstance(r, BaseException):
                        log.warning("close failed: %s", r, extra={"event": "close_failed", "error": repr(r)})
        except TimeoutError:
            log.error("shutdown exceeded %.1f s", self.shutdown_timeout_s, extra={"event": "shutdown_timeout"})
        self.ad.notifier.close()
        log.info("onboard daemon stopped in %.2f s", time.monotonic() - t0,
                 extra={"event": "stopped", "shutdown_s": time.monotonic() - t0})

