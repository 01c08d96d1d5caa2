"""The decoders the daemon exposes and the ground station's file readers, as fuzz targets.

Each `Target` has valid seed inputs and ``run(data)`` that feeds one input to the real decoder
and raises `Crash` when the decoder fails in a way its contract forbids: any exception other
than the documented error (`PlanError`, `MapError`, `BoundedInputError`, `GppError`), or, for
the verifier and the store, any exception at all (they never raise on bad content). Used by the
Hypothesis tests (`tests/shared/test_fuzz_decoders.py`) and by ``bench/fuzz.py``; `mutate` is the
deterministic byte mutator both use on the seeds.
"""

from __future__ import annotations

import atexit
import base64
import io
import json
import random
import shutil
import tempfile
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shared.bounded import BoundedInputError, JsonLimits, load_json, load_npy, load_yaml
from shared.geo import LocalFrame
from shared.maps import MapBundle, Terrain
from shared.maps.airspace import Airspace
from shared.maps.bundle import _checksum
from shared.maps.errors import MapError
from shared.plan import (Command, Heartbeat, MapChunk, MapTransferBegin, PlanError, Signer, Verdict, Verifier,
                         Waypoint, generate_private_key)
from shared.plan.codec import decode
from shared.plan.schemas import canonical_json


class Crash(AssertionError):
    """A decoder broke its contract on this input."""


@dataclass
class Target:
    name: str
    seeds: list[bytes]
    call: Callable[[bytes], Any]
    allowed: tuple[type[BaseException], ...] = ()
    slowest_s: float = 0.0
    slowest_input: bytes = b""
    runs: int = field(default=0)

    def run(self, data: bytes) -> None:
        t0 = time.perf_counter()
        try:
            self.call(data)
        except self.allowed:
            pass
        except Exception as exc:                     # the contract is broken: report the input
            raise Crash(f"{self.name}: {type(exc).__name__}: {exc!s:.300} on input {data[:200]!r}") from exc
        finally:
            dt = time.perf_counter() - t0
            self.runs += 1
            if dt > self.slowest_s:
                self.slowest_s, self.slowest_input = dt, data[:200]


# ------------------------------------------------------------------------------------- mutation
TOKENS = [b"[" * 2000, b"{\"a\":" * 500, b"7" * 6000, b"1e999", b"-1e999", b"NaN", b"Infinity", b"\\ud800",
          b"\\udc00\\ud800", b"\xed\xa0\x80", b"\x00", b"\xff\xfe", b'"a":1,"a":2', b"null", b"true", b"[]", b"{}",
          b"\"\"", b"-0", b"1e-400", b"9" * 40, b"&a [*a, *a]", b"*a", b"!!python/object:os.system", b"../../x",
          b"\n---\n", b"\t", b"\\u0000", b"18446744073709551616", b"-9223372036854775809", b"0x10", b".inf"]


def mutate(seed: bytes, rng: random.Random, others: list[bytes] | None = None) -> bytes:
    """One to four random edits of ``seed``: flips, inserts (random bytes or hostile tokens),
    deletions, duplications, truncation, splicing with another seed."""
    b = bytearray(seed)
    for _ in range(rng.randint(1, 4)):
        op = rng.random()
        n = len(b)
        if op < 0.2 and n:
            i = rng.randrange(n)
            b[i] = rng.randrange(256)
        elif op < 0.45:
            tok = rng.choice(TOKENS) if rng.random() < 0.7 else bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
            i = rng.randint(0, n)
            b[i:i] = tok
        elif op < 0.6 and n:
            i = rng.randrange(n)
            del b[i:i + rng.randint(1, 64)]
        elif op < 0.7 and n:
            i = rng.randrange(n)
            j = min(n, i + rng.randint(1, 256))
            b[i:i] = b[i:j] * rng.randint(1, 50)
        elif op < 0.8 and n:
            del b[rng.randint(0, n):]
        elif op < 0.9 and others:
            o = rng.choice(others)
            if o:
                i, j = rng.randint(0, n), rng.randint(0, len(o))
                b = b[:i] + bytearray(o[j:])
        elif n:
            i = rng.randrange(n)
            b[i] = rng.choice(b"[]{}\":,0123456789-+eE.\\ ntfa")
    return bytes(b)


# ---------------------------------------------------------------------------------------- seeds
KEY = generate_private_key()
SIGNER = Signer(KEY, "ts1", first_seq=1)
CLOCK_NS = 1_800_000_000 * 10**9
VERIFIER_KEYS = {SIGNER.key_id: KEY.public_key()}


def _plan_dict(n: int = 4) -> dict[str, Any]:
    pts = [{"lat_deg": 49.2 + i * 1e-3, "lon_deg": 19.8, "alt_amsl_m": 1000.0 + i} for i in range(n)]
    return {"version": 1, "scenario_id": "fuzz", "map": {"bundle_id": "b0123456789abcdef", "checksum": "ab" * 32},
            "global_waypoints": [{**pts[0], "heading_deg": 90.0}, {**pts[-1], "heading_deg": 90.0}],
            "local_path": pts, "criteria": {"COST": 1.5}, "mil_metrics": {}}


def _payloads() -> list[Any]:
    return [Command("rth"), Command("goto", Waypoint(49.7, 19.2, 1200.0, 90.0)), Heartbeat(250),
            MapTransferBegin("t-1", "b-1", 1000, "ab" * 32, 400), MapChunk("t-1", 0, 0, b"\x00\x01" * 20),
            decode("plan", json.dumps(_plan_dict()))]


def envelope_seeds() -> list[bytes]:
    clock = Signer(KEY, "ts1", clock_ns=lambda: CLOCK_NS)
    return [clock.sign(p) for p in _payloads()]


def body_seeds() -> list[bytes]:
    out = []
    for i, p in enumerate(_payloads()):
        out.append(canonical_json({"vehicle_id": "ts1", "key_id": SIGNER.key_id, "seq": 10 + i,
                                   "t_unix_ns": CLOCK_NS, "kind": p.KIND, "payload": p.to_dict()}))
    return out


def _small_bundle() -> MapBundle:
    frame = LocalFrame(49.2, 19.8, 0.0)
    box = (49.18, 19.77, 49.22, 19.83)
    return MapBundle(frame=frame, box=box, terrain=Terrain.synthetic(frame, box, 500.0, seed=1))


BUNDLE = _small_bundle()


def _zip(members: dict[str, bytes]) -> bytes:
    manifest = {"format": "stratos-map-bundle", "version": 1, "sha256": _checksum(members), "payload": sorted(members)}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("manifest.json", json.dumps(manifest))
        for n, d in members.items():
            zf.writestr(n, d)
    return buf.getvalue()


# -------------------------------------------------------------------------------------- targets
def _verify(data: bytes) -> None:
    v = Verifier(VERIFIER_KEYS, "ts1", clock_ns=lambda: CLOCK_NS)
    for kinds in ((), ("command",)):
        verdict = v.verify(data, expect_kinds=kinds, max_bytes=1 << 20)
        if not isinstance(verdict, Verdict):
            raise TypeError(f"verify returned {type(verdict).__name__}")
    if not (v.prefilter(data) is None or isinstance(v.prefilter(data), str)):
        raise TypeError("prefilter returned something else than None or a reason")


def _signed_body(data: bytes) -> None:
    """The body path after authentication: any bytes, correctly signed, must give a verdict."""
    sig = base64.b64encode(KEY.sign(data)).decode()
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError:
        text = data.decode("latin-1")
    wire = json.dumps({"v": 1, "kid": SIGNER.key_id, "sig": sig, "body": text}).encode()
    verdict = Verifier(VERIFIER_KEYS, "ts1", clock_ns=lambda: None).verify(wire, max_bytes=1 << 20)
    if not isinstance(verdict, Verdict):
        raise TypeError("verify returned no verdict")


def _decode(kind: str) -> Callable[[bytes], Any]:
    return lambda data: decode(kind, data)


def _bundle(data: bytes) -> None:
    MapBundle.from_bytes(data, source="fuzz")


def _bundle_members(data: bytes) -> None:
    """Structure-aware: ``data`` replaces one payload member, the zip and checksum are made right."""
    members = dict(BUNDLE._payload())
    names = sorted(members)
    name = names[data[0] % len(names)] if data else names[0]
    members[name] = data[1:]
    MapBundle.from_bytes(_zip(members), source="fuzz")


class _StoreTarget:
    def __init__(self) -> None:
        from onboard.adapters.store import FileMapStore
        self._dir = tempfile.mkdtemp(prefix="stratos-fuzz-", dir="/dev/shm" if Path("/dev/shm").is_dir() else None)
        atexit.register(shutil.rmtree, self._dir, True)
        self.store = FileMapStore(self._dir)

    def __call__(self, data: bytes) -> None:
        root = Path(self._dir)
        for name in ("state.json", "replay.json", "replay.mirror.json", "maps/current.json"):
            (root / name).write_bytes(data)
        self.store.load_state_status()
        self.store.load_replay()
        self.store.current_bundle()


def _scenario(data: bytes) -> None:
    from gcs.gpp.scenario import parse_scenario
    parse_scenario(load_yaml(data, what="fuzz.yaml"), source="fuzz.yaml", base_dir="/nonexistent")


def _geojson(data: bytes) -> None:
    Airspace.from_geojson_dict(load_json(data, JsonLimits(non_finite=True), "fuzz.geojson"),
                               LocalFrame(49.2, 19.8, 0.0), source="fuzz.geojson")


def _npy_seed() -> list[bytes]:
    out = []
    for a in (np.arange(12, dtype=np.float32).reshape(3, 4), np.array(["ab", "c"]), np.zeros((2, 2, 2), bool)):
        buf = io.BytesIO()
        np.save(buf, a)
        out.append(buf.getvalue())
    return out


def _scenario_seeds() -> list[bytes]:
    from gcs.gpp.scenario import shipped_scenarios
    return [p.read_bytes() for p in shipped_scenarios().values()]


def _geojson_seeds() -> list[bytes]:
    return [(Path(__file__).resolve().parents[1] / "shared" / "maps" / "data" / "zywiec_airspace.geojson").read_bytes()]


def targets() -> dict[str, Target]:
    """Every target, fresh (their counters at zero)."""
    from gcs.gpp.errors import GppError
    docs = [json.dumps(_plan_dict()).encode(), b'{"a": [1, 2.5, "x", null, true], "b": {"c": -1e-3}}']
    return {t.name: t for t in [
        Target("envelope", envelope_seeds(), _verify),
        Target("signed_body", body_seeds(), _signed_body),
        Target("plan", docs[:1] + body_seeds()[-1:], _decode("plan"), (PlanError,)),
        Target("command", [json.dumps(p.to_dict()).encode() for p in _payloads()[:2]], _decode("command"),
               (PlanError,)),
        Target("map_chunk", [json.dumps(p.to_dict()).encode() for p in _payloads()[3:5]], _decode("map_chunk"),
               (PlanError,)),
        Target("map_begin", [json.dumps(_payloads()[3].to_dict()).encode()], _decode("map_begin"), (PlanError,)),
        Target("bundle", [BUNDLE.to_bytes()], _bundle, (MapError,)),
        Target("bundle_members", [b"\x00" + v for v in sorted(BUNDLE._payload().values(), key=len)[:3]],
               _bundle_members, (MapError,)),
        Target("state_files", [json.dumps({"format": "stratos-onboard-state", "version": 1,
                                           "snapshot": {"state": "IDLE"}}).encode(), b'{"k-1": 5}'],
               _StoreTarget()),
        Target("json", docs, lambda d: load_json(d), (BoundedInputError,)),
        Target("npy", _npy_seed(), lambda d: load_npy(d), (BoundedInputError,)),
        Target("scenario_yaml", _scenario_seeds(), _scenario, (BoundedInputError, GppError)),
        Target("geojson", _geojson_seeds(), _geojson, (BoundedInputError, MapError)),
    ]}
