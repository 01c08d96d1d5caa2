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
    assert s.load_replay() == {"k-1": 5}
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
