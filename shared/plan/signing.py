"""Ed25519-signed envelopes with replay protection.

Wire format (UTF-8 JSON, ASCII in practice)::

    {"v": 1, "kid": "<key id>", "sig": "<base64 of 64 signature bytes>", "body": "<canonical JSON text>"}

``body`` is the canonical JSON (sorted keys, no spaces, ASCII) of
``{"vehicle_id", "key_id", "seq", "t_unix_ns", "kind", "payload"}`` and the signature covers its
exact bytes, so the receiver never re-serialises before verifying (no float formatting pitfalls).
``kid`` (optional, unsigned) names the key so the receiver tries only that one; without it every
trusted key is tried (at most `MAX_TRUSTED_KEYS`).

Verification order (`Verifier.verify`): nothing is parsed before it is bounded and nothing of
the body is decoded before it is authenticated.

1. the size limit of the key the envelope came on (``max_bytes``, before anything else);
2. the outer object only, by a strict reader of its four fields (strings through the C JSON
   string scanner; no nesting, no numbers but ``v``, no unknown or repeated field): the cost is
   linear in the size and independent of what the body holds;
3. the key (``kid`` unknown: refused without any cryptography) and the signature over the raw
   body bytes;
4. only then the body, through the bounded JSON reader (`shared.bounded.load_json`), and the
   fields: vehicle, kind, time window, sequence, payload schema.

Replay protection, per ``key_id`` and per domain (heartbeats have their own sequence space, so a
heartbeat signed after a command but delivered before it never makes the command a "replay"):

- ``seq`` must be above the last accepted one, and at most ``window_s`` ahead of the message's
  own signed timestamp in microseconds (a `Signer` counts from Unix time in microseconds): a
  sequence of 2^62 is refused, never adopted, so it cannot lock the vehicle out;
- the sender's clock must be within ``window_s`` of the receiver's *trusted* UTC; when the
  receiver has no trusted time (``clock_ns`` returns None: an unsynchronised companion computer
  without GPS time) only the sequence protects, which is why the table is persisted;
- a receiver whose persisted table was lost (``table_lost=True``) refuses everything until it
  has trusted time and then every request signed before one full window after that moment: any
  captured request is then stale, so none is ever accepted twice.

Threading: a `Signer` is not thread safe (use it from one thread). ``Verifier.verify`` may run
on several threads at once (the daemon verifies plans in a worker thread while commands are
verified on the event loop): the expensive work runs unlocked, the sequence check and commit
under a lock, so a sequence number is never accepted twice.
"""
from __future__ import annotations

import base64
import binascii
import enum
import hashlib
import json
import re
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from json.decoder import scanstring
from pathlib import Path
from typing import Any

from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey

from shared.bounded import BoundedInputError, JsonLimits, load_json
from shared.plan import _check as c
from shared.plan.errors import PlanError
from shared.plan.schemas import MESSAGE_TYPES, canonical_json

ENVELOPE_VERSION = 1
MAX_ENVELOPE_BYTES = 16 * 1024 * 1024
MAX_TRUSTED_KEYS = 8
HEARTBEAT_DOMAIN = "heartbeat"
_BODY_LIMITS = JsonLimits(max_bytes=MAX_ENVELOPE_BYTES, max_depth=16, max_nodes=1_000_000,
                          max_string_chars=MAX_ENVELOPE_BYTES, max_number_chars=40)
_ENVELOPE_FIELDS = ("v", "kid", "sig", "body")
_WS = re.compile(r"[ \t\n\r]*")
_SMALL_INT = re.compile(r"-?[0-9]{1,6}")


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
        return json.dumps({"v": ENVELOPE_VERSION, "kid": self.key_id, "sig": base64.b64encode(sig).decode("ascii"),
                           "body": body.decode("ascii")}, separators=(",", ":")).encode()


class RejectCode(enum.Enum):
    MALFORMED = "malformed"
    UNKNOWN_KEY = "unknown_key"
    BAD_SIGNATURE = "bad_signature"
    WRONG_VEHICLE = "wrong_vehicle"
    STALE_TIMESTAMP = "stale_timestamp"
    REPLAYED_SEQ = "replayed_seq"
    SEQ_OUT_OF_RANGE = "seq_out_of_range"
    REPLAY_TABLE_LOST = "replay_table_lost"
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


def _envelope_fields(text: str) -> dict[str, str | int]:
    """The fields of the outer envelope object, read strictly (at most the four known fields)."""
    pos = _WS.match(text, 0).end()  # type: ignore[union-attr]
    if text[pos:pos + 1] != "{":
        raise PlanError("envelope: expected a JSON object {\"v\", \"body\", \"sig\"}")
    pos = _WS.match(text, pos + 1).end()  # type: ignore[union-attr]
    out: dict[str, str | int] = {}
    if text[pos:pos + 1] == "}":
        pos += 1
    else:
        while True:
            if text[pos:pos + 1] != '"':
                raise PlanError(f"envelope: expected a field name at character {pos}")
            key, pos = scanstring(text, pos + 1, True)
            if key not in _ENVELOPE_FIELDS:
                raise PlanError(f"envelope.{key[:40]}: unknown field (allowed: body, kid, sig, v)")
            if key in out:
                raise PlanError(f"envelope.{key}: given twice")
            pos = _WS.match(text, pos).end()  # type: ignore[union-attr]
            if text[pos:pos + 1] != ":":
                raise PlanError(f"envelope.{key}: expected ':' at character {pos}")
            pos = _WS.match(text, pos + 1).end()  # type: ignore[union-attr]
            if text[pos:pos + 1] == '"':
                out[key], pos = scanstring(text, pos + 1, True)
            else:
                m = _SMALL_INT.match(text, pos)
                if m is None:
                    raise PlanError(f"envelope.{key}: expected a string or a small integer at character {pos}")
                out[key], pos = int(m.group()), m.end()
            pos = _WS.match(text, pos).end()  # type: ignore[union-attr]
            ch = text[pos:pos + 1]
            if ch == ",":
                pos = _WS.match(text, pos + 1).end()  # type: ignore[union-attr]
                continue
            if ch == "}":
                pos += 1
                break
            raise PlanError(f"envelope: expected ',' or '}}' at character {pos}")
    if _WS.match(text, pos).end() != len(text):  # type: ignore[union-attr]
        raise PlanError(f"envelope: data after the object at character {pos}")
    return out


def _field(fields: Mapping[str, str | int], key: str, typ: type, max_len: int) -> Any:
    v = fields.get(key)
    if v is None:
        raise PlanError(f"envelope.{key}: required field missing")
    if not isinstance(v, typ) or isinstance(v, bool):
        raise PlanError(f"envelope.{key}: expected a {'string' if typ is str else 'number'}, got {v!r:.40}")
    if isinstance(v, str) and len(v) > max_len:
        raise PlanError(f"envelope.{key}: longer than {max_len} characters")
    return v


class Verifier:
    """Verifies envelopes addressed to ``vehicle_id`` from trusted keys (``key_id -> public key``).

    ``verify`` commits the sequence number only when the whole message is accepted (signature,
    vehicle, time window, sequence and payload schema); a rejected message changes nothing. It
    never raises: every failure is a `Verdict` with a code and a reason.
    ``clock_ns`` returns trusted UTC in ns, or None when no trusted time is known.
    """

    def __init__(self, trusted: Mapping[str, Ed25519PublicKey], vehicle_id: str, window_s: float = 30.0,
                 clock_ns: Callable[[], int | None] = time.time_ns,
                 last_seq: Mapping[str, int] | None = None, *, table_lost: bool = False,
                 floor_unix_ns: int | None = None) -> None:
        if window_s <= 0:
            raise PlanError(f"window_s: must be > 0, got {window_s!r}")
        if len(trusted) > MAX_TRUSTED_KEYS:
            raise PlanError(f"trusted: at most {MAX_TRUSTED_KEYS} keys, got {len(trusted)}")
        self._trusted = dict(trusted)
        self.vehicle_id = vehicle_id
        self._window_ns = int(window_s * 1e9)
        self._clock_ns = clock_ns
        self._last_seq: dict[str, int] = dict(last_seq or {})
        self._table_lost = table_lost
        self._floor_ns = floor_unix_ns
        self._lock = threading.Lock()

    @property
    def last_seq(self) -> dict[str, int]:
        """A copy of the replay table (persist it to survive restarts)."""
        with self._lock:
            return dict(self._last_seq)

    @property
    def floor_unix_ns(self) -> int | None:
        """Requests signed at or before this time are refused (set after a lost replay table)."""
        return self._floor_ns

    @property
    def table_lost(self) -> bool:
        """True while the replay table is known lost and no request has been accepted since."""
        return self._table_lost

    def _trusted_now(self) -> int | None:
        now = self._clock_ns()
        with self._lock:
            if now is not None and self._table_lost and self._floor_ns is None:
                self._floor_ns = int(now) + self._window_ns      # the lock-out starts at the first trusted time
        return None if now is None else int(now)

    def prefilter(self, wire: bytes) -> str | None:
        """The rejection reason of an envelope that is malformed outside or names an unknown key,
        from the outer object alone (no cryptography, microseconds for a command); None when it
        deserves a full `verify`. Never raises. For the transport threads, before queueing."""
        try:
            if not wire.isascii():
                return _reject(RejectCode.MALFORMED, "envelope: not ASCII JSON").reason
            fields = _envelope_fields(wire.decode("ascii"))
            if fields.get("v") != ENVELOPE_VERSION:
                return _reject(RejectCode.MALFORMED, f"envelope.v: {fields.get('v')!r:.20} is not version "
                                                     f"{ENVELOPE_VERSION}").reason
            kid = fields.get("kid")
            if kid is not None and (not isinstance(kid, str) or kid not in self._trusted):
                return _reject(RejectCode.UNKNOWN_KEY, f"envelope.kid: {kid!r:.80} is not a trusted key").reason
            if not isinstance(fields.get("body"), str) or not isinstance(fields.get("sig"), str):
                return _reject(RejectCode.MALFORMED, "envelope: body and sig must be strings").reason
            return None
        except PlanError as exc:
            return _reject(RejectCode.MALFORMED, str(exc)).reason
        except Exception as exc:
            return _reject(RejectCode.MALFORMED, f"envelope: not JSON ({type(exc).__name__})").reason

    def verify(self, wire: bytes | str, expect_kinds: tuple[str, ...] = (),
               max_bytes: int = MAX_ENVELOPE_BYTES) -> Verdict:
        """Check ``wire`` (at most ``max_bytes``, the limit of the key it came on); never raises."""
        try:
            return self._verify(wire, expect_kinds, min(int(max_bytes), MAX_ENVELOPE_BYTES))
        except Exception as exc:   # a bug here must reject the message, not end the daemon
            return _reject(RejectCode.MALFORMED, f"envelope: unreadable ({type(exc).__name__}: {str(exc)[:200]})")

    def _verify(self, wire: Any, expect_kinds: tuple[str, ...], max_bytes: int) -> Verdict:
        if isinstance(wire, str):
            if len(wire) > max_bytes:
                return _reject(RejectCode.MALFORMED, f"envelope: {len(wire)} characters, more than the "
                                                     f"limit of {max_bytes}")
            wire = wire.encode("utf-8", "surrogatepass")
        if not isinstance(wire, (bytes, bytearray, memoryview)):
            return _reject(RejectCode.MALFORMED, f"envelope: expected bytes, got {type(wire).__name__}")
        if len(wire) > max_bytes:
            return _reject(RejectCode.MALFORMED, f"envelope: {len(wire)} bytes, more than the limit of {max_bytes}")
        raw = bytes(wire)
        if not raw.isascii():
            return _reject(RejectCode.MALFORMED, "envelope: not ASCII JSON (bodies and signatures are ASCII)")
        try:
            fields = _envelope_fields(raw.decode("ascii"))
            v = _field(fields, "v", int, 0)
            if v != ENVELOPE_VERSION:
                raise PlanError(f"envelope.v: {v!r} is not version {ENVELOPE_VERSION}")
            body_text = _field(fields, "body", str, max_bytes)
            sig_text = _field(fields, "sig", str, 200)
            try:
                sig = base64.b64decode(sig_text, validate=True)
            except (ValueError, binascii.Error):
                raise PlanError("envelope.sig: not valid base64") from None
            if len(sig) != 64:
                raise PlanError(f"envelope.sig: expected 64 bytes, got {len(sig)}")
            if not body_text.isascii():
                raise PlanError("envelope.body: not ASCII (a signed body is canonical ASCII JSON)")
            kid = fields.get("kid")
            if kid is not None:
                kid = c.string(fields, "kid", "envelope", ident=True)
        except (PlanError, ValueError) as exc:     # ValueError: scanstring on a bad escape
            return _reject(RejectCode.MALFORMED, str(exc) if isinstance(exc, PlanError)
                           else f"envelope: not JSON ({exc})")
        body_bytes = body_text.encode("ascii")
        del body_text, fields                      # a 12 MB plan must not be held three times over
        if kid is not None:
            pub = self._trusted.get(kid)
            if pub is None:
                return _reject(RejectCode.UNKNOWN_KEY, f"envelope.kid: {kid!r} is not a trusted key")
            candidates = [(kid, pub)]
        else:
            candidates = list(self._trusted.items())
        signer_kid = None
        for k, pub in candidates:
            try:
                pub.verify(sig, body_bytes)
            except InvalidSignature:
                continue
            signer_kid = k
            break
        if signer_kid is None:
            which = f"key {kid!r}" if kid is not None else "any trusted key"
            return _reject(RejectCode.BAD_SIGNATURE, f"envelope.sig: does not verify with {which}")
        # Authenticated: only now is the body decoded (still bounded).
        try:
            body = c.obj(load_json(body_bytes, _BODY_LIMITS, "envelope.body"), "body")
            c.no_unknown(body, {"vehicle_id", "key_id", "seq", "t_unix_ns", "kind", "payload"}, "body")
            key_id = c.string(body, "key_id", "body", max_len=128)
            if key_id != signer_kid:
                raise PlanError(f"body.key_id: {key_id!r} is not the signing key {signer_kid!r}")
            vehicle_id = c.string(body, "vehicle_id", "body", max_len=128)
            seq = c.integer(body, "seq", "body", lo=0)
            t_ns = c.integer(body, "t_unix_ns", "body", lo=0)
            kind = c.string(body, "kind", "body", choices=tuple(MESSAGE_TYPES))
        except (PlanError, BoundedInputError) as exc:
            return _reject(RejectCode.MALFORMED, str(exc))
        if vehicle_id != self.vehicle_id:
            return _reject(RejectCode.WRONG_VEHICLE,
                           f"body.vehicle_id: {vehicle_id!r} is not this vehicle ({self.vehicle_id!r})")
        if expect_kinds and kind not in expect_kinds:
            return _reject(RejectCode.WRONG_KIND, f"body.kind: {kind!r} is not one of {', '.join(expect_kinds)}")
        now = self._trusted_now()
        window_s = self._window_ns / 1e9
        if now is not None and abs(t_ns - now) > self._window_ns:
            return _reject(RejectCode.STALE_TIMESTAMP,
                           f"body.t_unix_ns: {t_ns} is {(t_ns - now) / 1e9:+.1f} s from now, outside ±{window_s:g} s")
        if self._table_lost and now is None:
            return _reject(RejectCode.REPLAY_TABLE_LOST,
                           "the replay table was lost and no trusted time is known: every request is refused "
                           "until the time is (GPS time from the autopilot or a synchronised clock)")
        if self._floor_ns is not None and t_ns <= self._floor_ns:
            left = "" if now is None else f" ({max(0.0, (self._floor_ns - now) / 1e9):.0f} s from now)"
            return _reject(RejectCode.REPLAY_TABLE_LOST,
                           f"body.t_unix_ns: {t_ns} is not after {self._floor_ns}{left}: the replay table was lost, "
                           "only requests signed a full window after that are accepted")
        if seq > t_ns // 1000 + self._window_ns // 1000:
            return _reject(RejectCode.SEQ_OUT_OF_RANGE,
                           f"body.seq: {seq} is more than {window_s:g} s ahead of its own timestamp "
                           f"({t_ns // 1000} us): refused, not adopted")
        slot = key_id if kind != "heartbeat" else f"{key_id}/{HEARTBEAT_DOMAIN}"
        last = self._last_seq.get(slot)
        if last is not None and seq <= last:
            return _reject(RejectCode.REPLAYED_SEQ, f"body.seq: {seq} is not above the last accepted {last}")
        try:
            payload = MESSAGE_TYPES[kind].from_dict(c.get(body, "payload", "body"), "payload")
        except PlanError as exc:
            return _reject(RejectCode.MALFORMED, str(exc))
        with self._lock:        # check again and commit: another thread may have accepted meanwhile
            last = self._last_seq.get(slot)
            if last is not None and seq <= last:
                return _reject(RejectCode.REPLAYED_SEQ, f"body.seq: {seq} is not above the last accepted {last}")
            self._last_seq[slot] = seq
            self._table_lost = False
        return Verdict(True, SignedMessage(vehicle_id, key_id, seq, t_ns, kind, payload))
