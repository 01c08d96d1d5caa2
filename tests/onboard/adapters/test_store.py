"""FileMapStore: atomic state, corrupt files, resumable chunked transfers with SHA-256 check."""

from __future__ import annotations

import hashlib
import os

import pytest

from shared.plan import MapChunk, MapTransferBegin
from onboard.adapters.store import FileMapStore, StoreError


def chunks(data: bytes, size: int, tid: str = "t1"):
    return [MapChunk(tid, i, i * size, data[i * size:(i + 1) * size]) for i in range((len(data) + size - 1) // size)]


def test_state_roundtrip_and_corrupt(tmp_path) -> None:
    s = FileMapStore(tmp_path)
    assert s.load_state() is None
    s.save_state({"state": "MISSION", "current_seq": 4})
    assert FileMapStore(tmp_path).load_state() == {"state": "MISSION", "current_seq": 4}
    (tmp_path / "state.json").write_bytes(b'{"format": "stratos-onb')     # torn by hand
    assert s.load_state() is None and (tmp_path / "state.json.corrupt").exists()
    s.save_replay({"k-1": 5})
    assert s.load_replay().last_seq == {"k-1": 5}
    assert not list(tmp_path.glob(".*.tmp"))


def test_transfer_out_of_order_resume_and_install(tmp_path) -> None:
    data = os.urandom(300_000)
    b = MapTransferBegin("t1", "bundle1", len(data), hashlib.sha256(data).hexdigest(), 64 * 1024)
    s = FileMapStore(tmp_path)
    tp = s.begin_transfer(b)
    assert tp.missing() == [0, 1, 2, 3, 4]
    cs = chunks(data, 64 * 1024)
    s.write_chunk(cs[3])
    s.write_chunk(cs[0])
    s.write_chunk(cs[0])                                    # idempotent
    # "Crash": a new store resumes from disk.
    s2 = FileMapStore(tmp_path)
    tp = s2.begin_transfer(b)
    assert tp.missing() == [1, 2, 4]
    for i in tp.missing():
        tp = s2.write_chunk(cs[i])
    assert tp.complete and tp.received_bytes == len(data)
    part = s2.finish_transfer("t1")
    assert part.read_bytes() == data
    p = s2.install_bundle_file("bundle1", part)
    s2.set_current_bundle("bundle1", b.sha256)
    assert FileMapStore(tmp_path).current_bundle() == (p, "bundle1", b.sha256)


def test_bad_chunks_rejected(tmp_path) -> None:
    data = os.urandom(1000)
    b = MapTransferBegin("t1", "bundle1", len(data), hashlib.sha256(data).hexdigest(), 400)
    s = FileMapStore(tmp_path)
    with pytest.raises(StoreError, match="transfer_id"):
        s.write_chunk(MapChunk("t1", 0, 0, data[:400]))
    s.begin_transfer(b)
    for bad, field in [(MapChunk("t2", 0, 0, data[:400]), "transfer_id"),
                       (MapChunk("t1", 3, 1200, b"x"), "index"),
                       (MapChunk("t1", 1, 0, data[:400]), "offset"),
                       (MapChunk("t1", 2, 800, data[800:] + b"x"), "data_b64")]:
        with pytest.raises(StoreError, match=field):
            s.write_chunk(bad)
    assert s.begin_transfer(b).missing() == [0, 1, 2]


def test_sha_mismatch_discards(tmp_path) -> None:
    data = os.urandom(1000)
    b = MapTransferBegin("t1", "bundle1", len(data), "00" * 32, 1000)
    s = FileMapStore(tmp_path)
    s.begin_transfer(b)
    s.write_chunk(MapChunk("t1", 0, 0, data))
    with pytest.raises(StoreError, match="sha256"):
        s.finish_transfer("t1")
    assert not list((tmp_path / "transfers").iterdir())


def test_changed_announcement_restarts(tmp_path) -> None:
    data = os.urandom(1000)
    b = MapTransferBegin("t1", "bundle1", len(data), hashlib.sha256(data).hexdigest(), 500)
    s = FileMapStore(tmp_path)
    s.begin_transfer(b)
    s.write_chunk(MapChunk("t1", 0, 0, data[:500]))
    b2 = MapTransferBegin("t1", "bundle1", len(data), hashlib.sha256(data).hexdigest(), 250)
    assert s.begin_transfer(b2).missing() == [0, 1, 2, 3]
    with pytest.raises(StoreError, match="bundle_id"):
        s.bundle_path("../x")


# ------------------------------------------------------------------ issue 15: corruption and limits
from onboard.adapters.store import LoadStatus  # noqa: E402
from onboard.core.transfer import TransferLimits  # noqa: E402

HOSTILE = [b"[" * 100_000, b'{"format": "stratos-onboard-state", "version": 1, "snapshot": {"current_seq": 1e999}}',
           b'{"current_seq": ' + b"9" * 6000 + b"}", os.urandom(4096), b"", b'{"a": "\\ud800"}',
           b'{"format": "stratos-onboard-state", "version": 1, "snapshot": [1, 2]}']


@pytest.mark.parametrize("content", HOSTILE)
def test_state_and_replay_readers_never_raise(tmp_path, content: bytes) -> None:
    """Rows 6 and 8: nesting 100,000 deep, 1e999, garbage: reported corrupt, moved aside, no exception."""
    FileMapStore(tmp_path).save_state({"state": "IDLE"})
    for name in ("state.json", "replay.json", "replay.mirror.json", "maps/current.json"):
        (tmp_path / name).write_bytes(content)
    s = FileMapStore(tmp_path)
    assert s.load_state_status() == (LoadStatus.CORRUPT, None)
    r = s.load_replay()
    assert r.status is LoadStatus.CORRUPT and r.last_seq == {}
    assert s.current_bundle() is None
    assert (tmp_path / "state.json.corrupt").read_bytes() == content


def test_checksum_detects_a_hand_edit(tmp_path) -> None:
    s = FileMapStore(tmp_path)
    s.save_state({"state": "MISSION", "current_seq": 4})
    p = tmp_path / "state.json"
    p.write_text(p.read_text().replace('"current_seq":4', '"current_seq":40'))
    assert s.load_state_status() == (LoadStatus.CORRUPT, None)


def test_previous_version_files_still_read(tmp_path) -> None:
    import json
    (tmp_path / "state.json").write_text(json.dumps({"format": "stratos-onboard-state", "version": 1,
                                                     "snapshot": {"state": "HOLD"}}))
    (tmp_path / "replay.json").write_text(json.dumps({"k-1": 7}))
    s = FileMapStore(tmp_path)
    assert s.load_state() == {"state": "HOLD"}
    assert s.load_replay().last_seq == {"k-1": 7}


def test_replay_mirror_and_loss(tmp_path) -> None:
    s = FileMapStore(tmp_path)
    assert s.load_replay().status is LoadStatus.MISSING            # first boot: nothing to lose
    s.save_replay({"k-1": 5, "k-1/heartbeat": 9}, floor_unix_ns=123)
    (tmp_path / "replay.json").write_bytes(b"garbage")
    r = s.load_replay()                                           # the mirror holds it
    assert (r.status, r.last_seq, r.floor_unix_ns) == (LoadStatus.OK, {"k-1": 5, "k-1/heartbeat": 9}, 123)
    (tmp_path / "replay.mirror.json").write_bytes(b"garbage")
    assert s.load_replay().status is LoadStatus.CORRUPT
    for p in tmp_path.glob("replay*"):
        p.unlink()
    assert FileMapStore(tmp_path).load_replay().status is LoadStatus.CORRUPT     # deleted from a used folder


class Clock:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


def test_transfer_limits_one_per_key_size_cap_and_expiry(tmp_path) -> None:
    """Row 5: never-completed 512 MiB announcements neither pile up nor stay."""
    clock = Clock()
    lim = TransferLimits(max_bundle_bytes=8 << 20, max_total_bytes=12 << 20, timeout_s=60)
    s = FileMapStore(tmp_path, limits=lim, clock_s=clock)
    with pytest.raises(StoreError, match="total_size: 536870912 bytes is above the onboard limit"):
        s.begin_transfer(MapTransferBegin("big", "b1", 512 << 20, "00" * 32, 4 << 20), owner="k-1")
    for i in range(20):
        s.begin_transfer(MapTransferBegin(f"t{i}", "b1", 6 << 20, f"{i:02x}" * 32, 1 << 20), owner="k-1")
    assert list(s.transfers()) == ["t19"]
    assert sorted(p.name for p in (tmp_path / "transfers").iterdir()) == ["t19.json", "t19.part"]
    s.begin_transfer(MapTransferBegin("o1", "b1", 6 << 20, "ab" * 32, 1 << 20), owner="k-2")
    with pytest.raises(StoreError, match="with 12582912 bytes of other transfers in flight"):
        s.begin_transfer(MapTransferBegin("o2", "b1", 1 << 20, "cd" * 32, 1 << 20), owner="k-3")
    clock.t += 61
    assert sorted(s.expire_transfers()) == ["o1", "t19"]
    assert not list((tmp_path / "transfers").iterdir())


def test_stale_partial_files_cleaned_at_start(tmp_path) -> None:
    data = os.urandom(5000)
    b = MapTransferBegin("t1", "bundle1", len(data), hashlib.sha256(data).hexdigest(), 1000)
    s = FileMapStore(tmp_path)
    s.begin_transfer(b, owner="k-1")
    s.write_chunk(chunks(data, 1000)[0])
    (tmp_path / "transfers" / "orphan.part").write_bytes(b"x")
    (tmp_path / "transfers" / "junk.json").write_bytes(b"[" * 10_000)
    s2 = FileMapStore(tmp_path)                                   # fresh: t1 resumes, the rest goes
    assert sorted(p.name for p in (tmp_path / "transfers").iterdir()) == ["t1.json", "t1.part"]
    assert s2.begin_transfer(b, owner="k-1").missing() == [1, 2, 3, 4]
    old = (tmp_path / "transfers" / "t1.json").stat().st_mtime - 3600
    os.utime(tmp_path / "transfers" / "t1.json", (old, old))
    FileMapStore(tmp_path, limits=TransferLimits(timeout_s=600))
    assert not list((tmp_path / "transfers").iterdir())
