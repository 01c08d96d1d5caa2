"""Issue 15 rows 1 and 3 against the real `stratos-onboard run` process over Zenoh on 127.0.0.1.

Row 1: unsigned envelopes holding a 6,000-digit integer, 100,000-deep nesting or a lone surrogate
(on the command and the map key) are each answered with a reason; the daemon keeps running and
a signed command afterwards is verified as usual.
Row 3: a flood (20 unsigned 14 MB envelopes with a valid JSON body, envelopes just under the plan
and map limits claiming the trusted key with bad signatures, and a stream of forged commands)
neither delays signed commands by more than 100 ms (against the slowest of the same commands
just before and just after the flood, so a busy shared machine weighs on both alike) nor stalls
the status loop by 1 s, and the daemon's resident memory stays under 250 MB. No autopilot is
needed (the daemon waits for it).
"""

from __future__ import annotations

import asyncio
import base64
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import pytest

from shared.plan import Command, Signer, generate_private_key, key_id_of
from shared.plan.codec import decode

from daemon_proc import log_events, start_daemon, wait_log, write_config
from zenoh_gcs_client import ZenohGcs

pytestmark = [pytest.mark.timeout(240)]

SIG = base64.b64encode(bytes(64)).decode()
HOME = {"lat_deg": 49.2, "lon_deg": 19.8, "alt_amsl_m": 1000.0, "heading_deg": 270.0}


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return 0.0


class Running:
    def __init__(self, tmp: Path, tcp_port: int, udp_port: int) -> None:
        self.key = generate_private_key()
        self.signer = Signer(self.key, "ts1")
        cfg = write_config(tmp, self.key, tcp_port, udp_port, HOME, telemetry={"rate_hz": 5})
        self.log = tmp / "daemon.log"
        self.proc = start_daemon(cfg, self.log)
        self.endpoint = f"tcp/127.0.0.1:{tcp_port}"

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self) -> None:
        if self.alive():
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except Exception:
                self.proc.kill()


@pytest.fixture
def daemon(tmp_path, tcp_port, udp_port):
    d = Running(tmp_path, tcp_port, udp_port)
    try:
        wait_log(d.log, "ready", 30)
        yield d
    finally:
        d.stop()


async def _request(gcs: ZenohGcs, kind: str, wire: bytes, timeout_s: float = 15.0) -> dict:
    return json.loads(await gcs.request(kind, wire, timeout_s=timeout_s))


async def test_row1_hostile_unsigned_envelopes_answered_daemon_keeps_running(daemon) -> None:
    digits = "7" * 6000
    deep = "[" * 100_000
    cases = {
        "6000-digit integer as v": ('{"v":' + digits + ',"body":"{}","sig":"' + SIG + '"}').encode(),
        "6000-digit integer in the body": ('{"v":1,"body":"{\\"seq\\":' + digits + '}","sig":"' + SIG + '"}').encode(),
        "6000-digit integer, bare": digits.encode(),
        "100,000-deep array, bare": deep.encode(),
        "100,000-deep array in the body": ('{"v":1,"body":"' + deep + '","sig":"' + SIG + '"}').encode(),
        "100,000-deep object": ('{"a":' * 100_000).encode(),
        "lone surrogate in the body": ('{"v":1,"body":"\\ud800","sig":"' + SIG + '"}').encode(),
        "lone surrogate as a key": ('{"\\ud800":1,"v":1,"body":"{}","sig":"' + SIG + '"}').encode(),
        "lone surrogate, raw bytes": b'{"v":1,"body":"\xed\xa0\x80","sig":"x"}',
    }
    gcs = await asyncio.to_thread(ZenohGcs, "ts1", daemon.endpoint)
    try:
        for key in ("cmd", "map"):
            for name, wire in cases.items():
                r = await _request(gcs, key, wire)
                assert r["accepted"] is False and r["reason"], (key, name, r)
                assert daemon.alive(), (key, name)
        r = decode("reply", await gcs.request("cmd", daemon.signer.sign(Command("hold")), timeout_s=15))
        assert "needs an airborne mission" in r.reason, r.reason         # verified, refused by the core
        r = decode("reply", await gcs.request("cmd", daemon.signer.sign(Command("hold")), timeout_s=15))
        assert "needs an airborne mission" in r.reason, r.reason
    finally:
        await gcs.close()
    assert daemon.alive()
    events = log_events(daemon.log)
    assert not [e for e in events if e.get("event") in ("request_failed", "core_error")]
    assert not [e for e in events if e.get("event") == "stopped"]


async def _signed_rtts(gcs: ZenohGcs, signer: Signer, n: int, period_s: float) -> list[float]:
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        r = decode("reply", await gcs.request("cmd", signer.sign(Command("hold")), timeout_s=15))
        out.append(time.perf_counter() - t0)
        assert "needs an airborne mission" in r.reason, r.reason
        await asyncio.sleep(period_s)
    return out


async def test_row3_flood_neither_delays_signed_commands_nor_stalls_status(daemon) -> None:
    gcs = await asyncio.to_thread(ZenohGcs, "ts1", daemon.endpoint)
    gaps: list[float] = []
    try:
        await gcs.next_status(timeout_s=10)
        baseline = await _signed_rtts(gcs, daemon.signer, 25, 0.2)
        stop = asyncio.Event()
        last = [time.monotonic()]
        rss = [rss_mb(daemon.proc.pid)]

        async def watch() -> None:
            while not stop.is_set():
                try:
                    await gcs.next_status(timeout_s=5)
                except TimeoutError:
                    gaps.append(5.0)
                    continue
                now = time.monotonic()
                gaps.append(now - last[0])
                last[0] = now
                rss.append(rss_mb(daemon.proc.pid))
        watcher = asyncio.ensure_future(watch())
        peer = subprocess.Popen([sys.executable, str(Path(__file__).with_name("flood_peer.py")), daemon.endpoint,
                                 key_id_of(daemon.key), "10"], stdout=subprocess.PIPE, text=True)
        await asyncio.sleep(2.0)
        flooded = await _signed_rtts(gcs, daemon.signer, 25, 0.2)
        out, _ = await asyncio.to_thread(peer.communicate, timeout=60)
        stop.set()
        watcher.cancel()
        baseline += await _signed_rtts(gcs, daemon.signer, 25, 0.2)   # before and after: the same background load
        counts = json.loads(out.split("SENT ", 1)[1])
        print(f"load {os.getloadavg()}; baseline RTT median {statistics.median(baseline) * 1e3:.1f} ms max "
              f"{max(baseline) * 1e3:.1f} ms; flooded median {statistics.median(flooded) * 1e3:.1f} ms max "
              f"{max(flooded) * 1e3:.1f} ms; status gap max {max(gaps):.2f} s; RSS {rss[0]:.0f} MB idle, max {max(rss):.0f} MB; "
              f"sent {counts}; shed {daemon_shed(daemon)}")
        assert daemon.alive()
        assert max(flooded) <= max(baseline) + 0.100, (sorted(baseline)[-3:], sorted(flooded)[-3:])
        assert max(gaps) < 0.2 + 1.0, sorted(gaps)[-3:]
        assert max(rss) < 250.0, max(rss)
        assert counts.get("cmd", 0) > 500 and counts.get("plan", 0) >= 20
    finally:
        await gcs.close()


def daemon_shed(d: Running) -> dict:
    evs = [e for e in log_events(d.log) if e.get("event") == "requests_rejected"]
    total: dict = {}
    for e in evs:
        for k, v in e.get("by_code", {}).items():
            total[k] = total.get(k, 0) + v
    return total
