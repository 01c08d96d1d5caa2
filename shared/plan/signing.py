"""Ed25519-signed envelopes with replay protection.

Wire format (UTF-8 JSON)::

    {"v": 1, "body": "<canonical JSON text>", "sig": "<base64 of 64 signature bytes>"}

``body`` is the canonical JSON (sorted keys, no spaces, ASCII) of
``{"vehicle_id", "key_id", "seq", "t_unix_ns", "kind", "payload"}`` and the signature covers its
exact bytes, so the receiver never re-serialises before verifying (no float formatting pitfalls).

Replay protection: per ``key_id`` the verifier keeps the highest accepted ``seq`` and accepts only a
larger one; the sender's clock must be within ``window_s`` of the receiver's. A sender should start
its counter at the current Unix time in microseconds (`Signer` does) so a restarted GCS never
reuses a sequence number. The verifier's table can be exported/imported to persist it.

Threading: `Signer` and `Verifier` are not thread safe; use each from one thread/task.
"""

from __future__ import annotations

import base64
import binascii
import enum
import hashlib
import json
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey

from shared.plan import _check as c
from shared.plan.errors import PlanError
from shared.plan.schemas import MESSAGE_TYPES, canonical_json

ENVELOPE_VERSION = 1
MAX_ENVELOPE_BYTES = 16 * 1024 * 1024


# ------------------------------------------------------------------------------------------ keys
def generate_private_key() -> Ed25519PrivateKey:
    return Ed25519PrivateKey.generate()


def public_key_raw(key: Ed25519PublicKey | Ed25519PrivateKey) -> bytes:
    pub = key.public_key() if isinstance(key, Ed25519PrivateKey) else key
    return pub.public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)


def key_id_of(key: Ed25519PublicKey | Ed25519PrivateKey) -> str:
    """Default key id: ``k-`` + the first 16 hex digits of the SHA-256 of the raw public key."""
    return "k-" + hashlib.sha256(public_key_raw(key)).hexdigest()[:16]


def save_private_key(key: Ed25519PrivateKey, path: str | Path, fmt: str = "pem") -> None:
    """Write a private key as PKCS#8 PEM (``fmt="pem"``) or 32 raw bytes (``"raw"``), mode 0600."""
    if fmt == "pem":
        data = key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                 serialization.NoEncryption())
    elif fmt == "raw":
        data = key.private_bytes(serialization.Encoding.Raw, serialization.PrivateFormat.Raw,
                                 serialization.NoEncryption())
    else:
        raise PlanError(f"fmt: {fmt!r} is not one of pem, raw")
    p = Path(path)
    p.touch(mode=0o600, exist_ok=True)
    p.chmod(0o600)
    p.write_bytes(data)


def save_public_key(key: Ed25519PublicKey | Ed25519PrivateKey, path: str | Path, fmt: str = "pem") -> None:
    pub = key.public_key() if isinstance(key, Ed25519PrivateKey) else key
    if fmt == "pem":
        data = pub.public_bytes(serialization.Encoding.PEM, serialization.PublicFormat.SubjectPublicKeyInfo)
    elif fmt == "raw":
        data = public_key_raw(pub)
    else:
        raise PlanError(f"fmt: {fmt!r} is not one of pem, raw")
    Path(path).write_bytes(data)


def load_private_key(path: str | Path) -> Ed25519PrivateKey:
    """Read a private key file: 32 raw bytes, 64 hex digits, or PEM (PKCS#8, unencrypted)."""
    data = Path(path).read_bytes()
    try:
        if data.lstrip().startswith(b"-----BEGIN"):
            key = serialization.load_pem_private_key(data, password=None)
            if not isinstance(key, Ed25519PrivateKey):
                raise PlanError(f"{path}: not an Ed25519 private key ({type(key).__name__})")
            return key
        return Ed25519PrivateKey.from_private_bytes(_raw32(data, str(path)))
    except (ValueError, TypeError) as exc:
        if isinstance(exc, PlanError):
            raise
        raise PlanError(f"{path}: not a valid Ed25519 private key ({exc})") from None


def load_public_key(path: str | Path) -> Ed25519PublicKey:
    """Read a public key file: 32 raw bytes, 64 hex digits, or PEM (SubjectPublicKeyInfo)."""
    data = Path(path).read_bytes()
    try:
        if data.lstrip().startswith(b"-----BEGIN"):
            key = serialization.load_pem_public_key(data)
            if not isinstance(key, Ed25519PublicKey):
                raise PlanError(f"{path}: not an Ed25519 public key ({type(key).__name__})")
            return key
        return Ed25519PublicKey.from_public_bytes(_raw32(data, str(path)))
    except (ValueError, TypeError) as exc:
        if isinstance(exc, PlanError):
            raise
        raise PlanError(f"{path}: not a valid Ed25519 public key ({exc})") from None


def _raw32(data: bytes, where: str) -> bytes:
    if len(data) == 32:
        return data
    text = data.strip()
    if len(text) == 64:
        try:
            return binascii.unhexlify(text)
        except binascii.Error:
            pass
    raise PlanError(f"{where}: expected 32 raw bytes, 64 hex digits or PEM, got {len(data)} bytes")


# -------------------------------------------------------------------------------------- envelope
@dataclass(frozen=True)
class SignedMessage:
    """A verified (or about to be signed) message; ``payload`` is the decoded schema object."""

    vehicle_id: str
    key_id: str
    seq: int
    t_unix_ns: int
    kind: str
    payload: Any


def _encode_payload(payload: Any) -> tuple[str, dict[str, Any]]:
    kind = getattr(type(payload), "KIND", None)
    if kind not in MESSAGE_TYPES:
        raise PlanError(f"payload: {type(payload).__name__} is not a message type")
    return kind, payload.to_dict()


class Signer:
    """Signs payloads for one vehicle with one key. ``seq`` starts at Unix time in microseconds."""

    def __init__(self, key: Ed25519PrivateKey, vehicle_id: str, key_id: str | None = None,
                 clock_ns: Callable[[], int] = time.time_ns, first_seq: int | None = None) -> None:
        self._key = key
        self.vehicle_id = vehicle_id
        self.key_id = key_id or key_id_of(key)
        self._clock_ns = clock_ns
        self._seq = (clock_ns() // 1000) if first_seq is None else first_seq - 1
        self._clock_seq = first_seq is None

    def sign(self, payload: Any) -> bytes:
        """The wire bytes of a signed envelope carrying ``payload`` (a schema object)."""
        kind, body_payload = _encode_payload(payload)
        # Clock-based seq: never behind the clock, so several GCS processes signing with the same
        # key (a link holder, a CLI upload, a script) stay above each other's last accepted seq.
        self._seq = max(self._seq + 1, self._clock_ns() // 1000) if self._clock_seq else self._seq + 1
        body = canonical_json({"vehicle_id": self.vehicle_id, "key_id": self.key_id, "seq": self._seq,
                               "t_unix_ns": int(self._clock_ns()), "kind": kind, "payload": body_payload})
        sig = self._key.sign(body)
        return json.dumps({"v": ENVELOPE_VERSION, "body": body.decode("ascii"),
                           "sig": base64.b64encode(sig).decode("ascii")}, separators=(",", ":")).encode()


class RejectCode(enum.Enum):
    MALFORMED = "malformed"
    UNKNOWN_KEY = "unknown_key"
    BAD_SIGNATURE = "bad_signature"
    WRONG_VEHICLE = "wrong_vehicle"
    STALE_TIMESTAMP = "stale_timestamp"
    REPLAYED_SEQ = "replayed_seq"
    WRONG_KIND = "wrong_kind"


@dataclass(frozen=True)
class Verdict:
    """``accepted`` with the message, or a ``code`` and a ``reason`` naming the problem."""

    accepted: bool
    message: SignedMessage | None = None
    code: RejectCode | None = None
    reason: str = ""


def _reject(code: RejectCode, reason: str) -> Verdict:
    return Verdict(False, None, code, f"{code.value}: {reason}")


class Verifier:
    """Verifies envelopes addressed to ``vehicle_id`` from trusted keys (``key_id -> public key``).

    ``verify`` commits the sequence number only when the whole message is accepted (signature,
    vehicle, time window, sequence and payload schema); a rejected message changes nothing.
    """

    def __init__(self, trusted: Mapping[str, Ed25519PublicKey], vehicle_id: str, window_s: float = 30.0,
                 clock_ns: Callable[[], int] = time.time_ns,
                 last_seq: Mapping[str, int] | None = None) -> None:
        if window_s <= 0:
            raise PlanError(f"window_s: must be > 0, got {window_s!r}")
        self._trusted = dict(trusted)
        self.vehicle_id = vehicle_id
        self._window_ns = int(window_s * 1e9)
        self._clock_ns = clock_ns
        self._last_seq: dict[str, int] = dict(last_seq or {})

    @property
    def last_seq(self) -> dict[str, int]:
        """A copy of the replay table (persist it to survive restarts)."""
        return dict(self._last_seq)

    def verify(self, wire: bytes | str, expect_kinds: tuple[str, ...] = ()) -> Verdict:
        if isinstance(wire, str):
            wire = wire.encode("utf-8")
        if len(wire) > MAX_ENVELOPE_BYTES:
            return _reject(RejectCode.MALFORMED, f"envelope: {len(wire)} bytes exceeds {MAX_ENVELOPE_BYTES}")
        try:
            env = json.loads(wire)
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            return _reject(RejectCode.MALFORMED, f"envelope: not JSON ({exc})")
        try:
            env = c.obj(env, "envelope")
            c.no_unknown(env, {"v", "body", "sig"}, "envelope")
            c.integer(env, "v", "envelope", lo=ENVELOPE_VERSION, hi=ENVELOPE_VERSION)
            body_text = c.string(env, "body", "envelope", max_len=MAX_ENVELOPE_BYTES)
            sig_text = c.string(env, "sig", "envelope", max_len=200)
            try:
                sig = base64.b64decode(sig_text, validate=True)
            except (ValueError, binascii.Error):
                raise PlanError("envelope.sig: not valid base64") from None
            if len(sig) != 64:
                raise PlanError(f"envelope.sig: expected 64 bytes, got {len(sig)}")
            body_bytes = body_text.encode("utf-8")
            try:
                body = c.obj(json.loads(body_bytes), "body")
            except json.JSONDecodeError as exc:
                raise PlanError(f"envelope.body: not JSON ({exc})") from None
            c.no_unknown(body, {"vehicle_id", "key_id", "seq", "t_unix_ns", "kind", "payload"}, "body")
            key_id = c.string(body, "key_id", "body", max_len=128)
        except PlanError as exc:
            return _reject(RejectCode.MALFORMED, str(exc))
        pub = self._trusted.get(key_id)
        if pub is None:
            return _reject(RejectCode.UNKNOWN_KEY, f"body.key_id: {key_id!r} is not a trusted key")
        try:
            pub.verify(sig, body_bytes)
        except InvalidSignature:
            return _reject(RejectCode.BAD_SIGNATURE, f"envelope.sig: does not verify with key {key_id!r}")
        try:
            vehicle_id = c.string(body, "vehicle_id", "body", max_len=128)
            seq = c.integer(body, "seq", "body", lo=0)
            t_ns = c.integer(body, "t_unix_ns", "body", lo=0)
            kind = c.string(body, "kind", "body", choices=tuple(MESSAGE_TYPES))
        except PlanError as exc:
            return _reject(RejectCode.MALFORMED, str(exc))
        if vehicle_id != self.vehicle_id:
            return _reject(RejectCode.WRONG_VEHICLE,
                           f"body.vehicle_id: {vehicle_id!r} is not this vehicle ({self.vehicle_id!r})")
        if expect_kinds and kind not in expect_kinds:
            return _reject(RejectCode.WRONG_KIND, f"body.kind: {kind!r} is not one of {', '.join(expect_kinds)}")
        now = int(self._clock_ns())
        skew_s = (t_ns - now) / 1e9
        if abs(t_ns - now) > self._window_ns:
            return _reject(RejectCode.STALE_TIMESTAMP,
                           f"body.t_unix_ns: {t_ns} is {skew_s:+.1f} s from now, outside ±{self._window_ns / 1e9:g} s")
        last = self._last_seq.get(key_id)
        if last is not None and seq <= last:
            return _reject(RejectCode.REPLAYED_SEQ, f"body.seq: {seq} is not above the last accepted {last}")
        try:
            payload = MESSAGE_TYPES[kind].from_dict(c.get(body, "payload", "body"), "payload")
        except PlanError as exc:
            return _reject(RejectCode.MALFORMED, str(exc))
        self._last_seq[key_id] = seq
        return Verdict(True, SignedMessage(vehicle_id, key_id, seq, t_ns, kind, payload))
