"""`stratos-sil` as a subprocess: READY line, map bundle (wind + terrain crash), records, SIGTERM."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from sil_testkit import HOME, first, mavsdk_client, waypoint_items

from shared.geo import LocalFrame
from shared.maps.bundle import MapBundle
from shared.maps.terrain import Terrain
from shared.maps.wind import WindMap
from sil.process import SilProcess

FRAME = LocalFrame(*HOME)


def _bundle(path) -> str:
    x = np.arange(-10000.0, 10001.0, 250.0)
    y = np.arange(-10000.0, 10001.0, 250.0)
    elev = (np.where(x[None, :] >= 4000.0, 1600.0, 300.0) * np.ones((y.size, 1))).astype(np.float32)
    terrain = Terrain(x_m=x, y_m=y, elev_m=elev, source="test ridge")
    lat, lon, _ = FRAME.lla_from_map(np.array([[-10000.0, -10000.0, 0.0], [10000.0, 10000.0, 0.0]]))
    bundle = MapBundle(frame=FRAME, box=(float(lat[0]), float(lon[0]), float(lat[1]), float(lon[1])),
                       terrain=terrain, wind=WindMap.constant([0.0, 6.0, 0.0]))
    return str(bundle.save(path))


async def test_cli_map_wind_crash_records_and_sigterm(tmp_path, udp_port):
    bundle = _bundle(tmp_path / "ridge.bundle")
    events, log = tmp_path / "events.jsonl", tmp_path / "traj.csv"
    args = ["--connect", f"udpout:127.0.0.1:{udp_port}", "--home", ",".join(map(str, HOME)),
            "--start", f"{HOME[0]},{HOME[1]},900,90", "--map", bundle, "--speed", "50",
            "--events", str(events), "--log", str(log), "--log-rate", "0.5",
            "--fault", "freeze@5", "--fault", "unfreeze@10"]    # (GPS loss would deny the start: PX4)
    with SilProcess(args) as sil:
        assert sil.ready["link"] == f"udpout:127.0.0.1:{udp_port}" and sil.ready["sysid"] == 1
        async with mavsdk_client(udp_port) as c:
            # wind from the bundle: 6 m/s towards north -> ground speed differs from airspeed
            fw = await first(c.tel.subscribe_fixedwing_metrics())
            vel = await first(c.tel.subscribe_velocity_ned())
            assert abs(fw.airspeed_m_s - 22.0) < 0.5
            assert abs(np.hypot(vel.north_m_s, vel.east_m_s) - 22.0) > 1.0
            pts = FRAME.lla_from_map(np.array([[3000.0, 0.0, 1000.0], [9000.0, 0.0, 1000.0]]))
            await c.mr.upload_mission(waypoint_items(list(zip(*(a.tolist() for a in pts)))))
            await c.mr.start_mission()
            crash = await first(c.tel.subscribe_status_text(), timeout_s=30.0,
                                pred=lambda t: "CRASH" in t.text)
            assert "terrain" in crash.text
        sil.control("status")
        status = json.loads(sil.wait_for_line("STATUS ", 5.0)[len("STATUS "):])
        assert status["crashed"] is True
    assert sil.returncode == 0
    assert any(line.startswith("STOPPED ") for line in sil.lines())
    recs = [json.loads(line) for line in events.read_text().splitlines()]
    kinds = [r["event"] for r in recs]
    for k in ("started", "mission_uploaded", "mode_changed", "mission_started", "item_reached",
              "crash", "fault", "stopped"):
        assert k in kinds, k
    assert all({"t_sim_s", "t_wall_s", "event"} <= r.keys() for r in recs)
    up = next(r for r in recs if r["event"] == "mission_uploaded")
    assert up["count"] == 2
    rows = list(csv.DictReader(log.open()))
    assert len(rows) > 10 and rows[0].keys() >= {"t_s", "lat_deg", "lon_deg", "alt_amsl_m",
                                                 "airspeed_mps", "groundspeed_mps", "mode"}
    assert {r["mode"] for r in rows} >= {"AUTO.LOITER", "AUTO.MISSION"}


def test_cli_bad_arguments_exit_2():
    r = subprocess.run([sys.executable, "-m", "sil", "--connect", "udpout:127.0.0.1:1",
                        "--home", "49.7,19.2,400", "--start", "49.7,19.2,900,90",
                        "--speed", "-3"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "speed" in r.stderr
    r = subprocess.run([sys.executable, "-m", "sil", "--connect", "tcp:1:2",
                        "--home", "49.7,19.2,400", "--start", "49.7,19.2,900,90"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "udpout:HOST:PORT" in r.stderr


@pytest.mark.parametrize("ext", ["npz"])
def test_listen_mode_and_npz_log(tmp_path, udp_port, ext):
    """--listen udpin: the SIL binds and replies to whoever talks to it; NPZ written at exit."""
    import socket
    import time

    from shared.sil.mavlink import mavlink2 as M, new_codec
    log = tmp_path / f"traj.{ext}"
    args = ["--listen", f"udpin:127.0.0.1:{udp_port}", "--home", ",".join(map(str, HOME)),
            "--start", f"{HOME[0]},{HOME[1]},900,0", "--speed", "20", "--log", str(log)]
    with SilProcess(args) as sil:
        assert sil.ready["local"] == f"127.0.0.1:{udp_port}"
        codec = new_codec(255, 190)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.settimeout(2.0)
            hb = M.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
            s.sendto(hb.pack(codec), ("127.0.0.1", udp_port))
            data, _ = s.recvfrom(65535)
            assert codec.parse_buffer(data)
        time.sleep(1.0)
    assert sil.returncode == 0
    arr = np.load(log)
    assert arr["t_s"].size > 5 and set(arr["mode"].tolist()) == {"AUTO.LOITER"}


def test_cli_param_errors_exit_2():
    base = [sys.executable, "-m", "sil", "--connect", "udpout:127.0.0.1:1", "--home",
            "49.7,19.2,400", "--start", "49.7,19.2,900,90"]
    r = subprocess.run(base + ["--param", "NAV_NO_SUCH=1"], capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 2 and "NAV_NO_SUCH" in r.stderr and "NAV_DLL_ACT" in r.stderr
    r = subprocess.run(base + ["--param", "NAV_DLL_ACT=1.5"], capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 2 and "int32" in r.stderr


async def _mission_seen(port: int) -> tuple[int, int]:
    """(items, current) the restarted autopilot reports (MAVSDK: download + progress)."""
    async with mavsdk_client(port) as c:
        items = await c.mr.download_mission()
        if not items:
            return 0, -1
        progress = await first(c.mr.subscribe_mission_progress(), timeout_s=10.0)
        return len(items), progress.current


@pytest.mark.parametrize("keep", [True, False])
async def test_restart_mid_mission_keeps_or_loses_the_mission(tmp_path, udp_port, keep):
    """`SilProcess.restart`: kill -9 and start again where the aircraft was. With its dataman
    the autopilot comes back with the mission and the current item (PX4's dataman), in Hold,
    at the pose it had; without it, with no mission."""
    dataman = tmp_path / "dataman.json"
    args = ["--connect", f"udpout:127.0.0.1:{udp_port}", "--home", ",".join(map(str, HOME)),
            "--start", f"{HOME[0]},{HOME[1]},900,90", "--speed", "50", "--dataman", str(dataman),
            "--param", "NAV_LOITER_RAD=600"]
    with SilProcess(args) as sil:
        async with mavsdk_client(udp_port) as c:
            pts = FRAME.lla_from_map(np.array([[3000.0 * (i + 1), 0.0, 900.0] for i in range(4)]))
            await c.mr.upload_mission(waypoint_items(list(zip(*(a.tolist() for a in pts)))))
            await c.mr.start_mission()
            await first(c.mr.subscribe_mission_progress(), timeout_s=30.0,
                        pred=lambda p: p.current >= 2)
        before = sil.status()
        pid = sil.pid
        sil.restart(keep_mission=keep)
        assert sil.pid != pid and sil.restarts == 1
        after = sil.status()
        assert after["mode"] == "AUTO.LOITER" and after["t_sim_s"] < before["t_sim_s"]
        assert abs(after["lat_deg"] - before["lat_deg"]) < 1e-3
        assert abs(after["alt_amsl_m"] - before["alt_amsl_m"]) < 20.0
        n, current = await _mission_seen(udp_port)
    if keep:
        assert n == 4 and current >= 2
    else:
        assert n == 0
    assert sil.returncode == 0
