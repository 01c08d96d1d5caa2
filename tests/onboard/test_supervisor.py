"""The real daemon process against the SIL autopilot and a Zenoh GCS: map + plan + start,
SIGKILL + restart resumes the same mission within 5 s (no re-upload), SIGTERM stops within 5 s."""

from __future__ import annotations

import asyncio
import hashlib
import json
import signal
import time

import pytest

from shared.plan import Command, MapChunk, MapTransferBegin, Signer, generate_private_key
from shared.plan.codec import decode

import sys  # noqa: E402
from pathlib import Path as _Path  # noqa: E402

sys.path.insert(0, str(_Path(__file__).resolve().parent / "services"))
from daemon_proc import start_daemon, wait_log, write_config, log_events
from onboard_fixtures import CRUISE_M, east_plan, flat_bundle, lla
from zenoh_gcs_client import ZenohGcs


async def send(gcs: ZenohGcs, signer: Signer, kind: str, payload):
    return decode("reply", await gcs.request(kind, signer.sign(payload), timeout_s=10))


async def push_map(gcs, signer, path, bundle_id, chunk=4096):
    data = path.read_bytes()
    sha = hashlib.sha256(data).hexdigest()
    b = MapTransferBegin(f"t-{sha[:16]}", bundle_id, len(data), sha, chunk)
    r = await send(gcs, signer, "map", b)
    for i in r.detail.get("missing", []):
        r = await send(gcs, signer, "map", MapChunk(b.transfer_id, i, i * chunk, data[i * chunk:(i + 1) * chunk]))
    return r


async def status_until(gcs, pred, timeout_s: float):
    end = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < end:
        try:
            s = json.loads(await gcs.next_status(timeout_s=max(0.1, end - time.monotonic())))
        except TimeoutError:
            break
        last = s
        if pred(s):
            return s
    raise AssertionError(f"status condition not met within {timeout_s} s; last status: {last}")


@pytest.mark.timeout(90)
async def test_kill_restart_resumes_and_sigterm(tmp_path, tcp_port, udp_port) -> None:
    from shared.sil.config import SilConfig
    from sil.runner import SilAutopilot
    key = generate_private_key()
    signer = Signer(key, "ts1")
    bundle = flat_bundle()
    bpath = bundle.save(tmp_path / "map.bundle")
    start, home = lla(-6000, 0, CRUISE_M), lla(-8000, 0, CRUISE_M)
    # trusted_time system: the SIL's GPS time runs at its speed-up, not real UTC (deploy/onboard.sil.yaml)
    cfg = write_config(tmp_path, key, tcp_port, udp_port, {**home.to_dict(), "heading_deg": 270.0},
                       security={"trusted_keys": [{"path": "gcs.pub"}], "trusted_time": "system"})
    sil = SilAutopilot(SilConfig(link=f"udpout:127.0.0.1:{udp_port}", home_lat_deg=home.lat_deg,
                                 home_lon_deg=home.lon_deg, home_alt_amsl_m=500.0, start_lat_deg=start.lat_deg,
                                 start_lon_deg=start.lon_deg, start_alt_amsl_m=CRUISE_M, start_heading_deg=90.0,
                                 speed=10, heartbeat_hz=5)).start()
    log = tmp_path / "daemon.log"
    p = start_daemon(cfg, log)
    gcs = await asyncio.to_thread(ZenohGcs, "ts1", f"tcp/127.0.0.1:{tcp_port}")
    try:
        t_start = time.monotonic()
        await asyncio.to_thread(wait_log, log, "ready", 15)
        print(f"ready after {time.monotonic() - t_start:.1f} s")
        r = await push_map(gcs, signer, bpath, bundle.bundle_id)
        assert r.accepted and r.detail["complete"], r
        plan = east_plan(bundle, x0=-5000.0)          # first item 1 km ahead of the SIL start
        r = await send(gcs, signer, "plan", plan)
        assert r.accepted, r.reason
        r = await send(gcs, signer, "cmd", Command("start"))
        assert r.accepted, r.reason
        s = await status_until(gcs, lambda s: s["state"] == "MISSION" and s["mission_current_seq"] >= 2, 30)
        print(f"progress seen after {time.monotonic() - t_start:.1f} s")
        uploads = len(sil.events("mission_uploaded"))
        assert uploads == 1
        # Crash: SIGKILL, restart, resumed within 5 s with the same plan and no new upload.
        p.send_signal(signal.SIGKILL)
        p.wait(5)
        n_log = len(log_events(log))
        t0 = time.monotonic()
        p = start_daemon(cfg, log)
        ensured = await asyncio.to_thread(wait_log, log, "mission_kept", 10, n_log)
        resume_s = time.monotonic() - t0
        s = await status_until(gcs, lambda s: s["state"] == "MISSION" and s["autopilot_connected"], 5)
        assert s["plan_id"] == plan.plan_id
        assert resume_s < 5.0, f"mission resumed {resume_s:.2f} s after the restart"
        assert len(sil.events("mission_uploaded")) == uploads, "the mission was uploaded again"
        assert ensured["n_items"] == len(plan.local_path)
        s2 = await status_until(gcs, lambda x: x["mission_current_seq"] > s["mission_current_seq"], 10)
        assert s2["state"] == "MISSION"
        print(f"resumed after restart in {resume_s:.2f} s at item {s['mission_current_seq']}")
        # Clean stop.
        t1 = time.monotonic()
        p.send_signal(signal.SIGTERM)
        assert await asyncio.to_thread(p.wait, 5) == 0
        stop_s = time.monotonic() - t1
        assert stop_s < 5.0
        print(f"SIGTERM -> exit in {stop_s:.2f} s")
    finally:
        if p.poll() is None:
            p.kill()
        await gcs.close()
        await asyncio.to_thread(sil.close)
