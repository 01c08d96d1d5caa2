"""Issue 15 rows 2, 4, 5, 6, 8, 10, 11, 12 and issue 18.5 against the daemon (Supervisor with the
loopback link, fake autopilot and planner, the real store, verifier, intake and services)."""

from __future__ import annotations

import base64
import hashlib
import io
import json
import os
import resource
import time
import zipfile

import numpy as np
import pytest

from shared.maps import MapBundle, Terrain
from shared.maps.bundle import _checksum
from shared.geo import LocalFrame
from shared.plan import Command, MapTransferBegin, Pose, Signer, generate_private_key, key_id_of
from shared.plan.codec import decode
from shared.plan.schemas import canonical_json

from daemon_harness import Daemon, make_gcs, until, write_config
from onboard_fixtures import CRUISE_M, east_plan, flat_bundle, lla
from test_daemon_services import fly_plan

YEAR_NS = 365 * 86_400 * 10**9


@pytest.fixture
def setup(tmp_path):
    key = generate_private_key()
    bundle = flat_bundle()
    bpath = bundle.save(tmp_path / "free.bundle")
    start = lla(-6000, 0, CRUISE_M)
    pose = Pose(start.lat_deg, start.lon_deg, CRUISE_M, 90.0, 22.0)
    return tmp_path, key, bundle, bpath, pose


def signed(key, body: dict) -> bytes:
    """An envelope correctly signed by ``key`` around any body (the GCS would never build some of these)."""
    b = canonical_json(body)
    return json.dumps({"v": 1, "body": b.decode(), "sig": base64.b64encode(key.sign(b)).decode()}).encode()


def body(key, payload: dict, kind: str = "command", seq: int | None = None, t_ns: int | None = None) -> dict:
    t = time.time_ns() if t_ns is None else t_ns
    return {"vehicle_id": "ts1", "key_id": key_id_of(key), "seq": t // 1000 if seq is None else seq,
            "t_unix_ns": t, "kind": kind, "payload": payload}


async def reply(gcs, kind: str, wire: bytes) -> dict:
    return json.loads(await gcs.side.request(kind, wire, timeout_s=20))


# ---------------------------------------------------------------------------------------- row 2
async def test_keyless_token_cannot_hold_the_link_and_silence_returns_home(setup) -> None:
    """Row 2: a keyless peer declares the GCS liveliness token, the real GCS goes silent: LOST, RTH."""
    tmp, key, bundle, bpath, pose = setup
    async with Daemon(write_config(tmp, key), pose) as d:
        gcs = make_gcs(d, key)
        gcs.hold_link()
        await fly_plan(d, gcs, bundle, bpath)
        await until(lambda: d.sup.monitor.state.value == "up", what="link up on heartbeats")
        await gcs.side.set_alive(True)                  # anyone can declare the token ...
        await gcs.release_link(leaving=False)           # ... while the real GCS goes silent (radio loss)
        await until(lambda: d.sup.core.state.value in ("RTH_PLANNING", "RTH"), timeout_s=8, what="RTH")
        await until(lambda: d.status()["gcs_link"] == "lost", timeout_s=3, what="status shows lost")
        assert d.sup.monitor.ignored_token_events >= 1


async def test_keyless_token_cannot_make_the_link_look_lost(setup) -> None:
    tmp, key, bundle, bpath, pose = setup
    async with Daemon(write_config(tmp, key), pose) as d:
        gcs = make_gcs(d, key)
        gcs.hold_link()
        await fly_plan(d, gcs, bundle, bpath)
        await until(lambda: d.sup.monitor.state.value == "up", what="link up")
        states = set()
        for _ in range(15):                            # 3 s of forged token flapping (> heartbeat timeout + grace)
            await gcs.side.set_alive(True)
            await gcs.side.set_alive(False)
            await until(lambda: True)
            states.add(d.sup.monitor.state.value)
            import asyncio
            await asyncio.sleep(0.2)
        assert states == {"up"} and d.sup.core.state.value == "MISSION"
        await gcs.release_link()                       # a signed goodbye: grace starts at once
        await until(lambda: d.sup.core.state.value in ("RTH_PLANNING", "RTH"), timeout_s=4, what="RTH")


# ------------------------------------------------------------------------------------ rows 4, 5
def _inflating_bundle() -> bytes:
    """A few hundred KB that inflate to a 256 MiB terrain grid (8192 x 8192 float32)."""
    frame = LocalFrame(49.2, 19.8, 0.0)
    box = (49.1, 19.6, 49.3, 20.0)
    small = MapBundle(frame=frame, box=box, terrain=Terrain.synthetic(frame, box, 2000.0, seed=1))
    members = dict(small._payload())
    buf = io.BytesIO()
    np.save(buf, np.zeros((8192, 8192), np.float32))
    members["layers/terrain/elev_m.npy"] = buf.getvalue()
    manifest = {"format": "stratos-map-bundle", "version": 1, "sha256": _checksum(members), "payload": sorted(members)}
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("manifest.json", json.dumps(manifest))
        for n, v in members.items():
            zf.writestr(n, v)
    return out.getvalue()


async def _push_bytes(gcs, data: bytes, bundle_id: str, chunk: int = 1 << 20) -> dict:
    from shared.plan import MapChunk
    sha = hashlib.sha256(data).hexdigest()
    begin = MapTransferBegin(f"t-{sha[:16]}", bundle_id, len(data), sha, chunk)
    r = (await gcs.send("map", begin)).to_dict()
    for i in r["detail"].get("missing", []):
        r = (await gcs.send("map", MapChunk(begin.transfer_id, i, i * chunk, data[i * chunk:(i + 1) * chunk]))).to_dict()
        if not r["accepted"]:
            break
    return r


async def test_inflating_map_refused_without_memory(setup) -> None:
    """Row 4: a signed ~300 KB map inflating to 256 MiB is refused; the process does not grow."""
    tmp, key, bundle, bpath, pose = setup
    data = _inflating_bundle()
    assert len(data) < 1_000_000
    async with Daemon(write_config(tmp, key), pose) as d:
        gcs = make_gcs(d, key)
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        r = await _push_bytes(gcs, data, "inflating")
        assert not r["accepted"] and "unusable" in r["reason"] and "elev_m" in r["reason"], r["reason"]
        assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0 < 150_000      # kB
        assert d.sup.core.map_bundle_id == "" and not list((tmp / "cache" / "transfers").iterdir())
        # the operator sees it too: a STATUSTEXT through the autopilot (issue 16.7)
        await until(lambda: any(t.startswith("TS: map rejected: ") for _, t in d.autopilot.texts), 5, "the notice")


async def test_never_completed_transfers_do_not_pile_up(setup) -> None:
    """Row 5: 20 signed map_begin of 512 MiB are refused; 20 smaller ones keep one .part; idle ones expire."""
    tmp, key, bundle, bpath, pose = setup
    cfg = write_config(tmp, key, extra={"limits": {"transfer_timeout_s": 1.0}})
    async with Daemon(cfg, pose) as d:
        gcs = make_gcs(d, key)
        for i in range(20):
            r = await gcs.send("map", MapTransferBegin(f"big{i}", "b1", 512 << 20, f"{i:02x}" * 32, 4 << 20))
            assert not r.accepted and "above the onboard limit of 134217728 bytes" in r.reason
        for i in range(20):
            r = await gcs.send("map", MapTransferBegin(f"mid{i}", "b1", 100 << 20, f"{i:02x}" * 32, 4 << 20))
            assert r.accepted, r.reason
        parts = list((tmp / "cache" / "transfers").glob("*.part"))
        assert [p.name for p in parts] == ["mid19.part"]
        await until(lambda: not list((tmp / "cache" / "transfers").iterdir()), timeout_s=5, what="expiry")


# ------------------------------------------------------------------------------------ rows 6, 8
@pytest.mark.parametrize("content", [b"[" * 100_000, b'{"format": "stratos-onboard-state", "version": 1, '
                                                     b'"snapshot": {"state": "MISSION", "current_seq": 1e999}}',
                                     os.urandom(2000)])
async def test_daemon_starts_on_hostile_state_files(setup, content: bytes) -> None:
    """Row 6: state.json / replay.json nested 100,000 deep, 1e999 or garbage: the daemon starts
    (and, row 7, adopts what the autopilot flies: airborne in Hold, so HOLD, never IDLE)."""
    tmp, key, bundle, bpath, pose = setup
    cache = tmp / "cache"
    cache.mkdir()
    for name in ("state.json", "replay.json", "replay.mirror.json"):
        (cache / name).write_bytes(content)
    async with Daemon(write_config(tmp, key), pose) as d:
        await until(lambda: d.link.statuses and d.status()["state"] != "IDLE", what="the adopted state")
        assert d.status()["state"] == "HOLD" and d.status()["reason"].startswith("adopted: airborne in HOLD")
        r = await make_gcs(d, key).cmd("hold")
        assert r.reason.startswith("replay_table_lost"), r.reason         # table lost: locked out, not crashed
    assert (cache / "state.json.corrupt").read_bytes() == content


async def _captured_hold(tmp, key, cfg, pose) -> bytes:
    async with Daemon(cfg, pose) as d:
        gcs = make_gcs(d, key)
        wire = gcs.signer.sign(Command("hold"))
        r = await reply(gcs, "cmd", wire)
        assert "needs an airborne mission" in r["reason"], r            # verified, then refused by the core
    return wire


async def test_lost_replay_table_never_accepts_a_captured_command(setup) -> None:
    """Row 8: replay.json corrupted, then a captured hold re-sent: refused (mirror, else lock-out)."""
    tmp, key, bundle, bpath, pose = setup
    cfg = write_config(tmp, key, extra={"security": {"trusted_time": "system", "replay_window_s": 2}})
    wire = await _captured_hold(tmp, key, cfg, pose)
    cache = tmp / "cache"
    (cache / "replay.json").write_bytes(b"\x00garbage")
    async with Daemon(cfg, pose) as d:                                  # the mirror still holds the table
        assert (await reply(make_gcs(d, key), "cmd", wire))["reason"].startswith("replayed_seq")
    for name in ("replay.json", "replay.mirror.json"):
        (cache / name).write_bytes(b'{"k": ' + b"[" * 50_000)
    async with Daemon(cfg, pose) as d:
        gcs = make_gcs(d, key)
        assert (await reply(gcs, "cmd", wire))["reason"].startswith("replay_table_lost")
        fresh = await reply(gcs, "cmd", gcs.signer.sign(Command("hold")))
        assert fresh["reason"].startswith("replay_table_lost")          # signed inside the lock-out
        import asyncio
        await asyncio.sleep(2.2)
        assert not (await reply(gcs, "cmd", wire))["reason"].startswith("needs")   # still refused
        after = await reply(gcs, "cmd", gcs.signer.sign(Command("hold")))
        assert "needs an airborne mission" in after["reason"], after  # a full window later: verified


async def test_lost_replay_table_without_trusted_time_refuses_everything(setup) -> None:
    tmp, key, bundle, bpath, pose = setup
    cfg = write_config(tmp, key, extra={"security": {"trusted_time": "none"}})
    wire = await _captured_hold(tmp, key, cfg, pose)
    for name in ("replay.json", "replay.mirror.json"):
        (tmp / "cache" / name).unlink()
    async with Daemon(cfg, pose) as d:
        gcs = make_gcs(d, key)
        for w in (wire, gcs.signer.sign(Command("hold"))):
            r = await reply(gcs, "cmd", w)
            assert r["reason"].startswith("replay_table_lost") and "no trusted time" in r["reason"], r


# ----------------------------------------------------------------------------------- row 10, 11
async def test_map_of_another_place_refused_mid_mission(setup) -> None:
    """Row 10: a valid signed map of the Sahara pushed mid-mission is refused; the old one stays."""
    tmp, key, bundle, bpath, pose = setup
    f = LocalFrame(23.0, 5.0, 0.0)
    sahara = MapBundle(frame=f, box=(22.9, 4.9, 23.1, 5.1), terrain=Terrain.synthetic(f, (22.9, 4.9, 23.1, 5.1), 1000.0))
    spath = sahara.save(tmp / "sahara.bundle")
    async with Daemon(write_config(tmp, key), pose) as d:
        gcs = make_gcs(d, key)
        await fly_plan(d, gcs, bundle, bpath)
        r = await gcs.push_map(spath)
        assert not r.accepted and "does not contain" in r.reason and "refused in flight" in r.reason, r.reason
        assert d.sup.core.map_bundle_id == bundle.bundle_id and d.sup.core.state.value == "MISSION"
        assert not (tmp / "cache" / "maps" / f"{sahara.bundle_id}.bundle").exists()


async def test_plan_larger_than_a_mission_refused(setup) -> None:
    """Row 11: 70,000 points (a MAVLink mission holds 65,535) and more than the vehicle reports: refused."""
    tmp, key, bundle, bpath, pose = setup
    async with Daemon(write_config(tmp, key), pose) as d:
        gcs = make_gcs(d, key)
        r = await gcs.push_map(bpath)
        assert r.accepted
        plan = east_plan(bundle).to_dict()
        plan["local_path"] = plan["local_path"][:1] * 70_000
        r = await reply(gcs, "plan", signed(key, body(key, plan, kind="plan")))
        assert not r["accepted"] and "local_path: at most 65535 items, got 70000" in r["reason"], r["reason"][:200]
        d.autopilot.mission_capacity = 100
        r = await gcs.plan(east_plan(bundle))              # 121 points
        assert not r.accepted and "121 points, more than the 100 mission items this autopilot" in r.reason
        assert not any(c[0] == "upload_mission" for c in d.autopilot.calls)


# ---------------------------------------------------------------------------------------- row 12
async def test_sequence_2_62_refused_and_later_commands_accepted(setup) -> None:
    tmp, key, bundle, bpath, pose = setup
    async with Daemon(write_config(tmp, key), pose) as d:
        gcs = make_gcs(d, key)
        r = await reply(gcs, "cmd", signed(key, body(key, {"kind": "hold"}, seq=2**62)))
        assert r["reason"].startswith("seq_out_of_range"), r
        for _ in range(3):
            r = (await gcs.cmd("hold")).to_dict()
            assert "needs an airborne mission" in r["reason"], r
    assert json.loads((tmp / "cache" / "replay.json").read_text())["replay"]["last_seq"][key_id_of(key)] < 2**62


# ------------------------------------------------------------------------------------- issue 18.5
async def test_clock_years_off_accepts_fresh_refuses_replay(setup) -> None:
    """A companion computer whose clock is years off (no NTP): fresh signed commands pass, replays do not."""
    tmp, key, bundle, bpath, pose = setup
    cfg = write_config(tmp, key)                                       # trusted_time: auto
    wrong = {"unix_clock_ns": lambda: time.time_ns() - 3 * YEAR_NS, "clock_synced": lambda: False}
    async with Daemon(cfg, pose, **wrong) as d:
        gcs = make_gcs(d, key)
        wire = gcs.signer.sign(Command("hold"))
        assert "needs an airborne mission" in (await reply(gcs, "cmd", wire))["reason"]
        assert (await reply(gcs, "cmd", wire))["reason"].startswith("replayed_seq")
        await until(lambda: d.link.statuses and d.status()["time_source"] == "none", what="status says no time")
        assert "time none" in d.sup.telemetry.status_line(decode("status", d.link.statuses[-1]))
    async with Daemon(cfg, pose, **wrong) as d:                         # restart, still no trusted time
        assert (await reply(make_gcs(d, key), "cmd", wire))["reason"].startswith("replayed_seq")


async def test_gps_time_from_the_autopilot_is_used_when_the_clock_is_wrong(setup) -> None:
    tmp, key, bundle, bpath, pose = setup
    cfg = write_config(tmp, key)
    wrong = {"unix_clock_ns": lambda: time.time_ns() - 3 * YEAR_NS, "clock_synced": lambda: True}
    async with Daemon(cfg, pose, **wrong) as d:
        d.autopilot.utc_sample = (time.time_ns(), time.monotonic_ns())   # SYSTEM_TIME from the GPS
        gcs = make_gcs(d, key)
        assert "needs an airborne mission" in (await gcs.cmd("hold")).reason
        skewed = Signer(key, "ts1", clock_ns=lambda: time.time_ns() - 3600 * 10**9)
        r = await reply(gcs, "cmd", skewed.sign(Command("hold")))
        assert r["reason"].startswith("stale_timestamp"), r              # the window applies again
        await until(lambda: d.status().get("time_source") == "autopilot_gps", what="status says GPS")
