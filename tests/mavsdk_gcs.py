"""A MAVSDK ground station (QGroundControl's role) for tests: connects to a SIL's second link
(``--gcs-link udpout:127.0.0.1:PORT``), records every STATUSTEXT it receives and can act as the
operator (a mode switch)."""

from __future__ import annotations

import asyncio
import contextlib
import threading
from collections.abc import Callable
from typing import Any


class GcsListener:
    """A MAVSDK ground station (QGroundControl's role) on the SIL's second link, in a thread of its
    own: ``texts`` holds every STATUSTEXT it received, as (severity name, text); ``call`` runs a
    coroutine with its MAVSDK system there (an operator's mode switch)."""

    def __init__(self, port: int, autopilot_timeout_s: float = 20.0, wait: bool = True) -> None:
        self.port = port
        self.autopilot_timeout_s = autopilot_timeout_s
        self.wait = wait                    # __enter__ waits for the autopilot (else it may come later)
        self.texts: list[tuple[str, str]] = []
        self._stop = threading.Event()
        self._ready = threading.Event()
        self.error: BaseException | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._system: Any = None
        self._thread = threading.Thread(target=self._main, name="gcs-listener", daemon=True)

    def __enter__(self) -> GcsListener:
        self._thread.start()
        if self.wait and (not self._ready.wait(self.autopilot_timeout_s + 10) or self.error is not None):
            raise AssertionError(f"the ground station found no autopilot on udp {self.port}: {self.error!r}")
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(10)

    def _main(self) -> None:
        try:
            asyncio.run(self._listen())
        except BaseException as exc:      # reported by __enter__ / the test
            self.error = exc
            self._ready.set()

    async def _listen(self) -> None:
        from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
        from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
        async with Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION)) as m:
            await m.add_any_connection(f"udpin://127.0.0.1:{self.port}")
            system = await m.first_autopilot(timeout_s=self.autopilot_timeout_s)
            if system is None:
                raise RuntimeError("no autopilot")
            tel = TelemetryAsync(system)
            gen = tel.subscribe_status_text()
            self._loop, self._system = asyncio.get_running_loop(), system

            async def collect() -> None:
                async for t in gen:
                    self.texts.append((t.type.name, str(t.text)))
            task = asyncio.ensure_future(collect())
            self._ready.set()
            while not self._stop.is_set():
                await asyncio.sleep(0.1)
            task.cancel()
            with contextlib.suppress(BaseException):
                await task
            tel.destroy()

    def call(self, fn: Callable[[Any], Any], timeout_s: float = 20.0) -> Any:
        """``await fn(system)`` in the ground station's loop; its result."""
        assert self._loop is not None, "the ground station is not connected"
        return asyncio.run_coroutine_threadsafe(fn(self._system), self._loop).result(timeout_s)

    def daemon_texts(self) -> list[str]:
        return [t for _, t in self.texts if t.startswith("TS: ")]
