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


# ----------------------------------------------------------------- issue 15: bounded, authenticated first
def _envelope(body: bytes, sig: bytes = bytes(64), kid: str | None = None) -> bytes:
    env = {"v": 1, "body": body.decode("latin-1"), "sig": base64.b64encode(sig).decode()}
    if kid is not None:
        env["kid"] = kid
    return json.dumps(env).encode()


@pytest.mark.parametrize("wire, words", [
    (b'{"v":1,"body":"' + b"7" * 6000 + b'","sig":"' + base64.b64encode(bytes(64)) + b'"}', "bad_signature"),
    (b"[" * 100_000, "envelope: expected a JSON object"),
    (b'{"v":1,"body":"[' + b"[" * 100_000 + b'","sig":"' + base64.b64encode(bytes(64)) + b'"}', "bad_signature"),
    (b'{"v":1,"body":"\\ud800","sig":"' + base64.b64encode(bytes(64)) + b'"}', "envelope.body: not ASCII"),
    (b'{"v":1,"body":"x","sig":"\\ud800"}', "envelope.sig"),
    (b'{"v":1,"v":1,"body":"x","sig":"x"}', "envelope.v: given twice"),
    (b'{"v":' + b"9" * 6000 + b',"body":"x","sig":"x"}', "envelope"),
    (b'{"v":1e999,"body":"x","sig":"x"}', "envelope"),
    (b'{"v":1,"body":"\\x","sig":"x"}', "envelope: not JSON"),
    (b'{"v":1,"body":"x","sig":"x"', "envelope"),
    ("{\"v\":1,\"body\":\"\ud800\",\"sig\":\"x\"}", "envelope"),
    (b'{"v":1,"kid":"k-\xc3\xa9","body":"x","sig":"x"}', "not ASCII"),
])
def test_hostile_unsigned_envelopes_rejected_without_decoding_the_body(setup, wire, words) -> None:
    """Row 1: 6,000-digit numbers, 100,000-deep nesting, lone surrogates: a reason, never an exception."""
    _, _, _, verifier = setup
    v = verifier.verify(wire)
    assert not v.accepted and words in v.reason, v.reason


def test_size_limit_of_the_key_first(setup) -> None:
    _, _, signer, verifier = setup
    wire = signer.sign(Command("rth"))
    v = verifier.verify(wire, max_bytes=len(wire) - 1)
    assert v.code is RejectCode.MALFORMED and f"{len(wire)} bytes, more than the limit" in v.reason
    assert verifier.verify(wire, max_bytes=len(wire)).accepted


def test_unknown_kid_costs_no_cryptography(setup, monkeypatch) -> None:
    _, _, signer, verifier = setup
    calls = []
    monkeypatch.setattr(verifier, "_trusted", {k: _Spy(p, calls) for k, p in verifier._trusted.items()})
    v = verifier.verify(_envelope(b"{}", kid="k-0000000000000000"))
    assert v.code is RejectCode.UNKNOWN_KEY and calls == []
    assert verifier.verify(_envelope(b"{}")).code is RejectCode.BAD_SIGNATURE and len(calls) == 1


class _Spy:
    def __init__(self, pub, calls) -> None:
        self.pub, self.calls = pub, calls

    def verify(self, sig, data) -> None:
        self.calls.append(len(data))
        self.pub.verify(sig, data)


def test_signed_body_bounded_after_authentication(setup) -> None:
    key, clock, signer, verifier = setup
    deep = b"[" * 5000 + b"]" * 5000
    body = b'{"kind":"command","key_id":"' + signer.key_id.encode() + b'","payload":' + deep + \
        b',"seq":1,"t_unix_ns":1,"vehicle_id":"ts1"}'
    v = verifier.verify(_envelope(body, key.sign(body)))
    assert v.code is RejectCode.MALFORMED and "envelope.body: nested deeper" in v.reason
    body = canonical_json({"vehicle_id": "ts1", "key_id": "k-other", "seq": 1, "t_unix_ns": clock.t_ns,
                           "kind": "command", "payload": {"kind": "rth"}})
    v = verifier.verify(_envelope(body, key.sign(body), kid=signer.key_id))
    assert v.code is RejectCode.MALFORMED and "is not the signing key" in v.reason


def test_sequence_far_ahead_refused_not_adopted(setup) -> None:
    """Row 12: seq 2^62 is refused, and every later command is still accepted."""
    key, clock, signer, verifier = setup
    body = {"vehicle_id": "ts1", "key_id": signer.key_id, "seq": 2**62, "t_unix_ns": clock.t_ns,
            "kind": "command", "payload": {"kind": "hold"}}
    v = verifier.verify(_resign(key, body))
    assert v.code is RejectCode.SEQ_OUT_OF_RANGE and "refused, not adopted" in v.reason
    assert verifier.last_seq == {}
    assert verifier.verify(signer.sign(Command("hold"))).accepted
    explicit = Signer(key, "ts1", clock_ns=clock, first_seq=1)      # counters far below the clock: fine
    fresh = Verifier({signer.key_id: key.public_key()}, "ts1", clock_ns=clock)
    assert fresh.verify(explicit.sign(Command("hold"))).accepted


def test_no_trusted_time_sequence_still_protects() -> None:
    """Issue 18.5: a receiver with no trusted time accepts fresh commands and refuses replays."""
    key = generate_private_key()
    gcs = Signer(key, "ts1")                                        # the GCS clock is right
    v = Verifier({key_id_of(key): key.public_key()}, "ts1", clock_ns=lambda: None)
    wire = gcs.sign(Command("hold"))
    assert v.verify(wire).accepted
    assert v.verify(wire).code is RejectCode.REPLAYED_SEQ
    assert v.verify(gcs.sign(Command("rth"))).accepted


def test_lost_replay_table_refuses_until_a_fresh_window() -> None:
    """Row 8 (verifier half): after a lost table no captured request is ever accepted."""
    key = generate_private_key()
    clock = Clock()
    gcs = Signer(key, "ts1", clock_ns=clock)
    captured = gcs.sign(Command("hold"))
    clock.t_ns += 5 * 10**9
    no_time = Verifier({gcs.key_id: key.public_key()}, "ts1", window_s=30, clock_ns=lambda: None, table_lost=True)
    v = no_time.verify(gcs.sign(Command("rth")))
    assert v.code is RejectCode.REPLAY_TABLE_LOST and "no trusted time" in v.reason
    v = Verifier({gcs.key_id: key.public_key()}, "ts1", window_s=30, clock_ns=clock, table_lost=True)
    assert v.verify(captured).code is RejectCode.REPLAY_TABLE_LOST
    assert v.floor_unix_ns == clock.t_ns + 30 * 10**9
    clock.t_ns += 25 * 10**9
    during = gcs.sign(Command("rth"))
    assert v.verify(during).code is RejectCode.REPLAY_TABLE_LOST
    clock.t_ns += 6 * 10**9
    assert v.verify(captured).code is RejectCode.STALE_TIMESTAMP
    assert v.verify(during).code is RejectCode.REPLAY_TABLE_LOST          # signed inside the lock-out
    assert v.verify(gcs.sign(Command("resume"))).accepted and not v.table_lost


def test_heartbeats_have_their_own_sequence_space(setup) -> None:
    from shared.plan import Heartbeat
    key, clock, signer, verifier = setup
    cmd = signer.sign(Command("hold"))
    hb = signer.sign(Heartbeat(250))                                 # signed after, delivered first
    assert verifier.verify(hb, expect_kinds=("heartbeat",)).accepted
    assert verifier.verify(cmd).accepted
    assert verifier.verify(hb).code is RejectCode.REPLAYED_SEQ
    assert set(verifier.last_seq) == {signer.key_id, f"{signer.key_id}/heartbeat"}
