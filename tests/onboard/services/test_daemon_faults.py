"""The fault-matrix invariants that hold in seconds (issue 15.7; the whole matrix: bench/faults.py),
with the real processes (`FaultRig`: stratos-sil, stratos-onboard run, the ground side):

- a full disk and a read-only state folder (the cache on a tmpfs of the daemon's own, in a user
  + mount namespace): the daemon flies on, decides (HOLD) without being able to write, refuses a
  map with a reason naming the field, and writes the state once the disk is back (nothing lost);
- ``state.json``, ``replay.json`` and its mirror corrupted mid-mission: the daemon adopts the
  mission flown, refuses every request for a replay window (a lost link then returns home), and
  accepts fresh ones afterwards while a captured one stays refused;
- the daemon's wall clock stepped +-1 h (`stepped_clock.py`): every request is refused as stale
  with a clear reason (so the link is lost and the aircraft returns home), the status keeps
  coming, and after the step back requests are accepted again and replays still refused.
"""

from __future__ import annotations

import os
import time

import pytest

from shared.plan import Command, Signer, load_private_key

from fault_rig import FaultRig, flat_plan, flat_spec, namespaces_work, stepped_clock, tmpfs_cache, wait_until
from onboard_fixtures import CRUISE_M, east_plan, flat_bundle, lla

pytestmark = [pytest.mark.timeout(180)]


@pytest.mark.skipif(not namespaces_work(), reason="needs unshare/nsenter with user + mount namespaces (a tmpfs "
                                                   "of the daemon's own: a real full or read-only file system)")
@pytest.mark.parametrize("kind", ["full", "read_only"])
def test_full_disk_or_read_only_state_dir_loses_nothing(tmp_path, kind) -> None:
    with FaultRig(tmp_path / "run", flat_spec(tmp_path), wrap=tmpfs_cache((tmp_path / "run" / "cache").resolve())) as rig:
        cache = rig.cache_dir
        rig.fly(flat_plan(rig.spec))
        rig.in_daemon_ns(f'dd if=/dev/zero of="{cache}/filler" bs=64k; sync' if kind == "full" else f'mount -o remount,ro "{cache}"')
        assert rig.command("hold").accepted
        rig.wait(lambda s: s.state == "HOLD", 20, "HOLD decided without a disk")
        other = flat_bundle(ground_m=450.0)
        r = rig.uplink.push_map(other.save(tmp_path / "other.bundle"), bundle_id=other.bundle_id)
        assert not r.accepted and r.reason.startswith("map_begin"), r.reason
        assert "free" in r.reason if kind == "full" else "cannot be written (Read-only file system)" in r.reason
        time.sleep(2.5)                                            # a retry of the persist service
        assert rig.durable_state() == "MISSION" and rig.daemon_events("persist_failed")
        assert rig.status().state == "HOLD" and rig.daemon.alive()
        rig.in_daemon_ns(f'rm -f "{cache}/filler"' if kind == "full" else f'mount -o remount,rw "{cache}"')
        wait_until(lambda: rig.durable_state() == "HOLD", 10, "the HOLD written once the disk is back")
        assert rig.uplink.push_map(tmp_path / "other.bundle", bundle_id=other.bundle_id).accepted
        assert not rig.sil_events("crash")


def test_corrupt_state_and_replay_files_adopted_locked_out_then_fresh_requests(tmp_path) -> None:
    with FaultRig(tmp_path / "run", flat_spec(tmp_path), extra={"security": {"replay_window_s": 8}}) as rig:
        rig.fly(flat_plan(rig.spec))
        rig.wait(lambda s: s.mission_current_seq >= 5, 60, "progress")
        captured = Signer(load_private_key(rig.key), rig.spec.vehicle_id).sign(Command("start"))
        assert rig.send_raw("cmd", captured).startswith("command.kind: start needs state READY")
        rig.kill_daemon()
        for name in ("state.json", "replay.json", "replay.mirror.json"):
            (rig.cache_dir / name).write_bytes(os.urandom(2000))
        rig.start_daemon()
        assert rig.command("hold").reason.startswith("replay_table_lost")   # locked out, heartbeats too ...
        wait_until(lambda: rig.daemon_events("adopted", current=True), 30, "the adoption")
        assert rig.daemon_events("adopted", current=True)[0]["state"] == "MISSION"
        rig.wait(lambda s: s.state in ("RTH_PLANNING", "RTH"), 20, "... so the link is lost: return home")
        wait_until(lambda: rig.command("start").reason.startswith("command.kind"), 20, "fresh requests accepted")
        assert rig.send_raw("cmd", captured).startswith(("replayed_seq", "stale_timestamp"))
        assert not rig.sil_events("crash")


def test_clock_step_refuses_stale_requests_keeps_flying_and_recovers(tmp_path) -> None:
    offset = tmp_path / "clock_offset"
    offset.write_text("0")
    with FaultRig(tmp_path / "run", flat_spec(tmp_path), wrap=stepped_clock(offset)) as rig:
        rig.fly(flat_plan(rig.spec))
        captured = Signer(load_private_key(rig.key), rig.spec.vehicle_id).sign(Command("start"))
        assert rig.send_raw("cmd", captured).startswith("command.kind")
        for step in ("3600", "-3600"):
            offset.write_text(step)
            time.sleep(0.5)
            r = rig.command("start")
            assert r.reason.startswith("stale_timestamp") and "outside" in r.reason, r.reason
        t = rig.status().t_unix_ns
        rig.wait(lambda s: s.t_unix_ns > t, 5, "statuses still published")
        rig.wait(lambda s: s.state in ("RTH_PLANNING", "RTH"), 20, "the link lost: return home")
        offset.write_text("0")
        wait_until(lambda: rig.command("start").reason.startswith("command.kind"), 10, "requests verified again")
        assert rig.send_raw("cmd", captured).startswith("replayed_seq")
        assert rig.daemon.alive() and not rig.sil_events("crash")


async def test_a_request_is_acknowledged_only_once_it_is_on_disk(tmp_path) -> None:
    """A daemon killed right after it accepted a plan (or a command) restarts with it: the reply
    waits for the state and the replay table to be written (bench/faults.py kill_in_states found
    a plan acknowledged, then lost to a SIGKILL in READY 0.1 s later)."""
    from shared.plan import Pose, generate_private_key
    from daemon_harness import Daemon, make_gcs, write_config
    from onboard.adapters.store import FileMapStore
    key = generate_private_key()
    bundle = flat_bundle()
    bpath = bundle.save(tmp_path / "free.bundle")
    start = lla(-6000, 0, CRUISE_M)
    async with Daemon(write_config(tmp_path, key), Pose(start.lat_deg, start.lon_deg, CRUISE_M, 90.0, 22.0)) as d:
        gcs = make_gcs(d, key)
        assert (await gcs.push_map(bpath)).accepted
        plan = east_plan(bundle)
        assert (await gcs.plan(plan)).accepted
        store = FileMapStore(tmp_path / "cache")          # what a restart would read, now
        assert store.load_state()["state"] == "READY" and store.load_state()["plan"]["plan_id"] == plan.plan_id
        assert (await gcs.cmd("start")).accepted
        assert store.load_state()["state"] == "MISSION"
