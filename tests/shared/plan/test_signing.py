"""Signed envelopes: accept, and each reject reason (unknown key, bad signature, replay, ...)."""

from __future__ import annotations

import base64
import json

import pytest

from shared.plan import (Command, PlanError, RejectCode, Signer, Verifier, generate_private_key, key_id_of,
                         load_private_key, load_public_key, save_private_key, save_public_key)
from shared.plan.schemas import canonical_json


class Clock:
    def __init__(self, t_ns: int = 1_800_000_000 * 10**9) -> None:
        self.t_ns = t_ns

    def __call__(self) -> int:
        return self.t_ns


@pytest.fixture
def setup():
    key = generate_private_key()
    clock = Clock()
    signer = Signer(key, "ts1", clock_ns=clock)
    verifier = Verifier({signer.key_id: key.public_key()}, "ts1", window_s=30, clock_ns=clock)
    return key, clock, signer, verifier


def test_accept_then_replay(setup) -> None:
    _, _, signer, verifier = setup
    wire = signer.sign(Command("rth"))
    v = verifier.verify(wire)
    assert v.accepted and v.message.payload == Command("rth") and v.message.kind == "command"
    again = verifier.verify(wire)
    assert not again.accepted and again.code is RejectCode.REPLAYED_SEQ and "body.seq" in again.reason
    assert verifier.verify(signer.sign(Command("hold"))).accepted


def test_out_of_order_older_seq_rejected(setup) -> None:
    _, _, signer, verifier = setup
    first, second = signer.sign(Command("hold")), signer.sign(Command("resume"))
    assert verifier.verify(second).accepted
    assert verifier.verify(first).code is RejectCode.REPLAYED_SEQ


def test_unknown_key(setup) -> None:
    _, clock, _, verifier = setup
    other = Signer(generate_private_key(), "ts1", clock_ns=clock)
    v = verifier.verify(other.sign(Command("rth")))
    assert v.code is RejectCode.UNKNOWN_KEY and other.key_id in v.reason


def test_bad_signature_and_tampered_body(setup) -> None:
    key, clock, signer, verifier = setup
    env = json.loads(signer.sign(Command("rth")))
    body = json.loads(env["body"])
    body["payload"] = {"kind": "hold"}
    env["body"] = canonical_json(body).decode()
    v = verifier.verify(json.dumps(env))
    assert v.code is RejectCode.BAD_SIGNATURE
    # A signature by another key under a trusted key id.
    forger = Signer(generate_private_key(), "ts1", key_id=signer.key_id, clock_ns=clock)
    assert verifier.verify(forger.sign(Command("rth"))).code is RejectCode.BAD_SIGNATURE
    # Nothing was committed: the genuine next message is still accepted.
    assert verifier.verify(signer.sign(Command("rth"))).accepted


@pytest.mark.parametrize("offset_s, ok", [(-29, True), (29, True), (-31, False), (31, False)])
def test_time_window(setup, offset_s, ok) -> None:
    key, clock, signer, verifier = setup
    skewed = Signer(key, "ts1", clock_ns=lambda: clock.t_ns + offset_s * 10**9)
    v = verifier.verify(skewed.sign(Command("hold")))
    assert v.accepted is ok
    if not ok:
        assert v.code is RejectCode.STALE_TIMESTAMP and "body.t_unix_ns" in v.reason


def test_wrong_vehicle_and_kind(setup) -> None:
    key, clock, _, verifier = setup
    other = Signer(key, "ts2", clock_ns=clock)
    assert verifier.verify(other.sign(Command("hold"))).code is RejectCode.WRONG_VEHICLE
    s = Signer(key, "ts1", clock_ns=clock)
    v = verifier.verify(s.sign(Command("hold")), expect_kinds=("plan",))
    assert v.code is RejectCode.WRONG_KIND


def _resign(key, body: dict) -> bytes:
    b = canonical_json(body)
    return json.dumps({"v": 1, "body": b.decode(), "sig": base64.b64encode(key.sign(b)).decode()}).encode()


@pytest.mark.parametrize("wire, field", [
    (b"not json", "envelope"),
    (b"[]", "envelope"),
    (b'{"v":2,"body":"{}","sig":""}', "envelope.v"),
    (b'{"v":1,"body":"{}","sig":"@@"}', "envelope.sig"),
    (b'{"v":1,"body":"{}","sig":"AAAA"}', "envelope.sig"),
    (b'{"v":1,"body":"{}","sig":"' + base64.b64encode(bytes(64)) + b'","x":1}', "envelope.x"),
])
def test_malformed_envelope(setup, wire, field) -> None:
    _, _, _, verifier = setup
    v = verifier.verify(wire)
    assert v.code is RejectCode.MALFORMED and field in v.reason, v.reason


def test_malformed_signed_body_names_field(setup) -> None:
    key, clock, signer, verifier = setup
    base = {"vehicle_id": "ts1", "key_id": signer.key_id, "seq": 5, "t_unix_ns": clock.t_ns, "kind": "command",
            "payload": {"kind": "goto", "target": {"lat_deg": 100, "lon_deg": 1, "alt_amsl_m": 1, "heading_deg": 1}}}
    v = verifier.verify(_resign(key, base))
    assert v.code is RejectCode.MALFORMED and "payload.target.lat_deg" in v.reason
    v = verifier.verify(_resign(key, {**base, "seq": -1}))
    assert v.code is RejectCode.MALFORMED and "body.seq" in v.reason
    v = verifier.verify(_resign(key, {**base, "kind": "teleport"}))
    assert v.code is RejectCode.MALFORMED and "body.kind" in v.reason
    # The malformed payload did not consume seq 5.
    assert verifier.verify(_resign(key, {**base, "payload": {"kind": "rth"}})).accepted
    assert verifier.last_seq == {signer.key_id: 5}


def test_replay_table_persists(setup) -> None:
    key, clock, signer, verifier = setup
    wire = signer.sign(Command("rth"))
    assert verifier.verify(wire).accepted
    restarted = Verifier({signer.key_id: key.public_key()}, "ts1", clock_ns=clock, last_seq=verifier.last_seq)
    assert restarted.verify(wire).code is RejectCode.REPLAYED_SEQ


@pytest.mark.parametrize("fmt", ["pem", "raw"])
def test_key_files(tmp_path, fmt) -> None:
    key = generate_private_key()
    save_private_key(key, tmp_path / "k", fmt)
    save_public_key(key, tmp_path / "k.pub", fmt)
    assert (tmp_path / "k").stat().st_mode & 0o777 == 0o600
    k2, p2 = load_private_key(tmp_path / "k"), load_public_key(tmp_path / "k.pub")
    assert key_id_of(k2) == key_id_of(key) == key_id_of(p2)
    (tmp_path / "hex").write_text(k2.public_key().public_bytes_raw().hex() + "\n")
    assert key_id_of(load_public_key(tmp_path / "hex")) == key_id_of(key)


def test_bad_key_files(tmp_path) -> None:
    (tmp_path / "short").write_bytes(b"abc")
    with pytest.raises(PlanError, match="short"):
        load_public_key(tmp_path / "short")
    (tmp_path / "bad.pem").write_bytes(b"-----BEGIN PUBLIC KEY-----\nAAAA\n-----END PUBLIC KEY-----\n")
    with pytest.raises(PlanError, match="bad.pem"):
        load_public_key(tmp_path / "bad.pem")
