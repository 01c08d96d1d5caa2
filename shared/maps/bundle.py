"""`MapBundle`: one versioned, checksummed file with the map origin, box, margins and all layers.

File format, version 1 (a ZIP archive, members stored with DEFLATE, fixed timestamps so the same
content gives the same bytes; **no pickle anywhere**):

``manifest.json``
    ``{"format": "stratos-map-bundle", "version": 1, "sha256": "<64 hex>", "payload": [names],
    "terrain_source": "...", "synthetic_terrain": bool, "wind_t0_utc": "...Z" | null}``; the last
    three repeat, for a reader without numpy, what the checksummed payload says.
``meta.json`` (payload)
    ``{"frame": {"lat0_deg", "lon0_deg", "alt0_m"}, "box_deg": [S, W, N, E], "spacing_m",
    "margin_h_m", "margin_v_m", "layers": {"<layer>": {"class": "<ClassName>",
    "arrays": [array names]}}}``, and when set ``"wind_t0_utc"`` (the UTC instant of the wind
    layer's ``t_s = 0``, ``YYYY-MM-DDTHH:MM:SSZ``: a forecast's mission time is seconds from it)
    and ``"provenance"`` (what each layer was made from: files with their SHA-256, CRS, bounds,
    valid times, the synthetic seeds and ``synthetic_terrain``). Layers: ``terrain`` (required,
    class `Terrain`), ``airspace`` (`Airspace`), ``wind`` (`WindMap`), ``pollution``
    (`PollutionModel` or `PollutionGrid`).
``layers/<layer>/<array>.npy`` (payload)
    Each array of the layer's ``to_npz_arrays()`` in ``.npy`` format (``allow_pickle=False``;
    strings are numpy unicode arrays). Terrain elevations are float32, axes float64.

The checksum is SHA-256 over the payload members in sorted name order, each contributing
``name (UTF-8) + b"\\0" + len(data) as 8 bytes big-endian + data``. It covers the metadata, so
the origin and margins cannot change without changing the checksum. ``bundle_id`` is its first 16
hex digits. ``load`` rejects an unknown format or version, a member set different from the
manifest, or a checksum mismatch, with `MapError` naming the file and the offending value.

Reading is bounded (`BundleLimits`; a bundle may come from the network): the file size, the
member count, names (only ``manifest.json``, ``meta.json`` and ``layers/<known layer>/<name>.npy``;
no ``..``, no absolute or odd names), the uncompressed size of each member and of all of them
(read with a hard cap, so a member lying about its size inflates no further) are checked
before anything is decompressed; the JSON members go through the bounded JSON reader; every
``.npy`` header is checked (plain dtype, element count) before its array is allocated; then the
terrain grid: at most ``max_terrain_nodes`` nodes, spacing within ``[min_spacing_m,
max_spacing_m]``, and its corners inside the bundle's box (to within `GRID_SLACK_M`).

``save`` is atomic: it writes a temporary file in the target folder, fsyncs it, renames it over
the target and fsyncs the folder, so a failed or interrupted write never damages the previous
file. ``load`` builds a new object; nothing already loaded is touched when it fails.

Threading: a `MapBundle` is immutable; the layers are immutable too.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import io
import json
import math
import re
import zipfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shared.bounded import (NPY_HEAD_BYTES, BoundedInputError, JsonLimits, NpyLimits, check_npy_header, load_json,
                            load_npy)
from shared.geo import LocalFrame
from shared.files import atomic_write
from shared.maps.errors import MapError
from shared.maps.terrain import Box, Terrain, validate_box

__all__ = ["BUNDLE_FORMAT", "BUNDLE_VERSION", "BundleLimits", "LAYER_CLASSES", "MapBundle"]

BUNDLE_FORMAT = "stratos-map-bundle"
BUNDLE_VERSION = 1
_MANIFEST = "manifest.json"
_META = "meta.json"
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)

#: Layer class name -> module. The class must provide ``to_npz_arrays`` / ``from_npz_arrays``.
LAYER_CLASSES: dict[str, str] = {
    "Terrain": "shared.maps.terrain",
    "Airspace": "shared.maps.airspace",
    "WindMap": "shared.maps.wind",
    "PollutionModel": "shared.maps.measurement",
    "PollutionGrid": "shared.maps.measurement",
}
_LAYER_NAMES = ("terrain", "airspace", "wind", "pollution")
_MEMBER = re.compile(r"^layers/(terrain|airspace|wind|pollution)/[A-Za-z0-9_]{1,64}\.npy$")


@dataclass(frozen=True)
class BundleLimits:
    """What a bundle file may hold before it is refused (defaults fit any map the GCS builds)."""

    max_file_bytes: int = 256 * 1024 * 1024
    max_members: int = 256
    max_member_bytes: int = 256 * 1024 * 1024
    max_total_bytes: int = 512 * 1024 * 1024
    max_array_elements: int = 64 * 1024 * 1024
    max_terrain_nodes: int = 16 * 1024 * 1024
    min_spacing_m: float = 1.0
    max_spacing_m: float = 10_000.0


GRID_SLACK_M = 1000.0
_JSON_MEMBER_LIMITS = JsonLimits(max_bytes=16 * 1024 * 1024, max_depth=16, max_nodes=1_000_000)


#: what a corrupt zip member can raise while it is inflated (CRC, deflate stream, encryption, truncation)
_ZIP_ERRORS = (zipfile.BadZipFile, zlib.error, OSError, ValueError, EOFError, NotImplementedError, RuntimeError)


def _open_read(zf: zipfile.ZipFile, info: zipfile.ZipInfo, n: int, source: str) -> bytes:
    """At most ``n`` inflated bytes of a member; any failure of a corrupt member is a `MapError`."""
    try:
        with zf.open(info) as f:
            return f.read(n)
    except _ZIP_ERRORS as exc:
        raise MapError(f"{source}: corrupt member {info.filename!r}: {type(exc).__name__}: {exc}") from None


def _read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, cap: int, source: str) -> bytes:
    """The member's bytes, never more than ``cap`` (its declared size is not trusted)."""
    data = _open_read(zf, info, cap + 1, source)
    if len(data) > cap or len(data) != info.file_size:
        raise MapError(f"{source}: member {info.filename!r} inflates beyond its declared "
                       f"{info.file_size} bytes (limit {cap})")
    return data


def _check_members(zf: zipfile.ZipFile, limits: BundleLimits, source: str) -> dict[str, zipfile.ZipInfo]:
    infos = zf.infolist()
    if len(infos) > limits.max_members:
        raise MapError(f"{source}: {len(infos)} members, more than {limits.max_members}")
    out: dict[str, zipfile.ZipInfo] = {}
    total = 0
    for info in infos:
        name = info.filename
        if name not in (_MANIFEST, _META) and not _MEMBER.match(name):
            raise MapError(f"{source}: member name {name[:120]!r} is not manifest.json, meta.json or "
                           "layers/<terrain|airspace|wind|pollution>/<name>.npy")
        if name in out:
            raise MapError(f"{source}: member {name!r} is stored twice")
        if info.file_size > limits.max_member_bytes:
            raise MapError(f"{source}: member {name!r} declares {info.file_size} bytes, more than "
                           f"{limits.max_member_bytes}")
        total += info.file_size
        out[name] = info
    if total > limits.max_total_bytes:
        raise MapError(f"{source}: members declare {total} bytes uncompressed, more than {limits.max_total_bytes}")
    return out


def _check_headers(zf: zipfile.ZipFile, infos: Mapping[str, zipfile.ZipInfo], limits: BundleLimits,
                   source: str) -> None:
    """Every ``.npy`` header (and the terrain's node count) from the member's first bytes only."""
    npy = NpyLimits(max_elements=limits.max_array_elements, max_bytes=limits.max_member_bytes)
    for name, info in infos.items():
        if not name.endswith(".npy"):
            continue
        head = _open_read(zf, info, NPY_HEAD_BYTES, source)
        try:
            h = check_npy_header(head, npy, f"{source}: {name}", data_len=info.file_size)
        except BoundedInputError as exc:
            raise MapError(str(exc)) from None
        if name == "layers/terrain/elev_m.npy" and h.n_elements > limits.max_terrain_nodes:
            raise MapError(f"{source}: layer terrain: {h.n_elements} terrain nodes {h.shape}, more than the "
                           f"limit of {limits.max_terrain_nodes}")


def _check_grid(terrain: Terrain, box: tuple[float, ...], frame: LocalFrame, limits: BundleLimits,
                source: str) -> None:
    """Terrain spacing within the limits and its four corners inside the box (``GRID_SLACK_M`` or two
    spacings of slack: a grid a little larger than its box is harmless, outside the box is not free)."""
    dx, dy = terrain.spacing_m
    for name, d in (("dx", dx), ("dy", dy)):
        if not limits.min_spacing_m <= d <= limits.max_spacing_m:
            raise MapError(f"{source}: terrain spacing {name} {d!r} m is outside "
                           f"[{limits.min_spacing_m}, {limits.max_spacing_m}] m")
    x0, x1, y0, y1 = terrain.bounds_m
    lat, lon, _ = frame.lla_from_map(np.array([[x0, y0, 0.0], [x0, y1, 0.0], [x1, y0, 0.0], [x1, y1, 0.0]]))
    s, w, n, e = box
    slack_lat = math.degrees(max(2.0 * max(dx, dy), GRID_SLACK_M) / 6_356_752.0)
    slack_lon = slack_lat / max(math.cos(math.radians(max(abs(s), abs(n)))), 1e-6)
    if np.min(lat) < s - slack_lat or np.max(lat) > n + slack_lat or np.min(lon) < w - slack_lon or \
            np.max(lon) > e + slack_lon:
        raise MapError(f"{source}: the terrain grid (lat {np.min(lat):.5f}..{np.max(lat):.5f}, lon "
                       f"{np.min(lon):.5f}..{np.max(lon):.5f}) is not inside the box {list(box)}")


def _layer_class(class_name: str, where: str) -> Any:
    module = LAYER_CLASSES.get(class_name)
    if module is None:
        raise MapError(f"{where}: unknown layer class {class_name!r} "
                       f"(known: {sorted(LAYER_CLASSES)})")
    return getattr(importlib.import_module(module), class_name)


def _npy_bytes(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.asarray(a), allow_pickle=False)
    return buf.getvalue()


def _checksum(payload: Mapping[str, bytes]) -> str:
    h = hashlib.sha256()
    for name in sorted(payload):
        data = payload[name]
        h.update(name.encode("utf-8"))
        h.update(b"\0")
        h.update(len(data).to_bytes(8, "big"))
        h.update(data)
    return h.hexdigest()


def _positive(value: float, name: str) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0.0:
        raise MapError(f"MapBundle {name} must be a finite number >= 0 metres, got {value!r}")
    return v


@dataclass(frozen=True, eq=False)
class MapBundle:
    """Everything the planners need about the world, in one immutable object.

    ``frame``: the map origin; ``box``: (S, W, N, E) degrees; ``terrain``: required; ``airspace``,
    ``wind``, ``pollution``: optional layers; ``spacing_m``: terrain grid spacing (defaults to
    the terrain's dx); ``margin_h_m`` / ``margin_v_m``: horizontal / vertical safety margins of
    the obstacle map (defaults 100 m / 100 m, Tab. 5.5); ``wind_t0_utc``: the UTC instant of the
    wind's ``t_s = 0`` (None for synthetic or constant wind); ``provenance``: plain-JSON record
    of the sources (module docstring).
    """

    frame: LocalFrame
    box: Box
    terrain: Terrain
    airspace: Any = None
    wind: Any = None
    pollution: Any = None
    spacing_m: float | None = None
    margin_h_m: float = 100.0
    margin_v_m: float = 100.0
    wind_t0_utc: str | None = None
    provenance: Mapping[str, Any] | None = None
    _payload_cache: dict[str, bytes] = field(init=False, repr=False, default_factory=dict)
    _derived: dict[str, Any] = field(init=False, repr=False, default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.frame, LocalFrame):
            raise MapError(f"MapBundle frame must be a LocalFrame, got {type(self.frame).__name__}")
        if not isinstance(self.terrain, Terrain):
            raise MapError(f"MapBundle terrain must be a Terrain, got {type(self.terrain).__name__}")
        object.__setattr__(self, "box", validate_box(self.box, "MapBundle box"))
        sp = self.terrain.spacing_m[0] if self.spacing_m is None else self.spacing_m
        object.__setattr__(self, "spacing_m", _positive(sp, "spacing_m"))
        object.__setattr__(self, "margin_h_m", _positive(self.margin_h_m, "margin_h_m"))
        object.__setattr__(self, "margin_v_m", _positive(self.margin_v_m, "margin_v_m"))
        if self.wind_t0_utc is not None:
            from shared.utc import format_utc, parse_utc
            try:
                t0 = format_utc(parse_utc(self.wind_t0_utc, "MapBundle wind_t0_utc"))
            except ValueError as exc:
                raise MapError(str(exc)) from None
            object.__setattr__(self, "wind_t0_utc", t0)
        if self.provenance is not None:
            try:
                prov = json.loads(json.dumps(dict(self.provenance), allow_nan=False))
            except (TypeError, ValueError) as exc:
                raise MapError(f"MapBundle provenance must be plain JSON: {exc}") from None
            object.__setattr__(self, "provenance", prov)
        for name in ("airspace", "wind", "pollution"):
            layer = getattr(self, name)
            if layer is not None and type(layer).__name__ not in LAYER_CLASSES:
                raise MapError(f"MapBundle {name} layer of class {type(layer).__name__!r} cannot be "
                               f"stored (known: {sorted(LAYER_CLASSES)})")

    # --- identity -----------------------------------------------------------------------------
    @property
    def margins_m(self) -> tuple[float, float]:
        """(horizontal, vertical) safety margins [m]."""
        return float(self.margin_h_m), float(self.margin_v_m)

    @property
    def synthetic_terrain(self) -> bool:
        """True when the terrain is the project's synthetic terrain, not a real elevation model."""
        return self.terrain.source.startswith("synthetic")

    def wind_t0(self) -> Any:
        """`wind_t0_utc` as an aware datetime, or None."""
        if self.wind_t0_utc is None:
            return None
        from shared.utc import parse_utc
        return parse_utc(self.wind_t0_utc, "wind_t0_utc")

    def wind_valid_utc(self) -> Any:
        """``(start, end)`` aware datetimes the wind layer describes, or None (no UTC time base):
        a forecast's recorded coverage (its valid times widened by the importer's tolerance), else
        ``wind_t0_utc`` plus the wind's time axis."""
        t0 = self.wind_t0()
        if t0 is None or self.wind is None:
            return None
        from datetime import timedelta
        from shared.utc import parse_utc
        cov = ((self.provenance or {}).get("wind") or {}).get("coverage_utc")
        if isinstance(cov, list) and len(cov) == 2:
            return parse_utc(cov[0], "coverage_utc"), parse_utc(cov[1], "coverage_utc")
        t = self.wind.t_s
        return t0 + timedelta(seconds=float(t[0])), t0 + timedelta(seconds=float(t[-1]))

    def mission_time_offset_s(self, launch_utc: Any) -> float:
        """Wind time [s] at mission time 0 for a launch at ``launch_utc`` (aware datetime):
        ``launch - wind_t0_utc`` (0 without a UTC time base). Raises `MapError` when the launch
        lies outside `wind_valid_utc` (a plan and a map whose times do not overlap)."""
        from shared.utc import format_utc
        window = self.wind_valid_utc()
        if window is None:
            return 0.0
        start, end = window
        if not start <= launch_utc <= end:
            raise MapError(f"launch {format_utc(launch_utc)} is outside the wind of map "
                           f"{self.bundle_id} ({format_utc(start)} .. {format_utc(end)}): plan "
                           "with a map built for the launch time (map build --launch-utc)")
        return float((launch_utc - self.wind_t0()).total_seconds())

    def wind_time_s(self, utc_unix_s: float | None) -> float:
        """Wind-axis time [s] of the UTC instant ``utc_unix_s`` (the onboard clock mapped onto
        eq. (3.9)'s time axis): ``utc - wind_t0_utc`` held within the wind's time axis. 0.0 (the
        wind's first time) without a UTC time base, without wind or without a trusted UTC."""
        t0 = self.wind_t0()
        if t0 is None or self.wind is None or utc_unix_s is None or not math.isfinite(utc_unix_s):
            return 0.0
        t = self.wind.t_s
        return float(min(max(utc_unix_s - t0.timestamp(), float(t[0])), float(t[-1])))

    def layers(self) -> dict[str, Any]:
        """The present layers by name (terrain first)."""
        return {n: getattr(self, n) for n in _LAYER_NAMES if getattr(self, n) is not None}

    def replace(self, **changes: Any) -> MapBundle:
        """A copy with some fields changed (e.g. a new airspace after a map update)."""
        return dataclasses.replace(self, **changes)

    def _payload(self) -> dict[str, bytes]:
        if not self._payload_cache:
            payload: dict[str, bytes] = {}
            layers_meta: dict[str, Any] = {}
            for name, layer in self.layers().items():
                arrays = layer.to_npz_arrays()
                for key, arr in arrays.items():
                    if "/" in key or not key:
                        raise MapError(f"layer {name} array name {key!r} is not a plain name")
                    a = np.asarray(arr)
                    if a.dtype.hasobject:
                        raise MapError(f"layer {name} array {key!r} has dtype object (no pickle)")
                    payload[f"layers/{name}/{key}.npy"] = _npy_bytes(a)
                layers_meta[name] = {"class": type(layer).__name__, "arrays": sorted(arrays)}
            meta = {"frame": {"lat0_deg": self.frame.lat0_deg, "lon0_deg": self.frame.lon0_deg,
                              "alt0_m": self.frame.alt0_m},
                    "box_deg": list(self.box), "spacing_m": self.spacing_m,
                    "margin_h_m": self.margin_h_m, "margin_v_m": self.margin_v_m,
                    "layers": layers_meta}
            if self.wind_t0_utc is not None:
                meta["wind_t0_utc"] = self.wind_t0_utc
            if self.provenance is not None:
                meta["provenance"] = self.provenance
            payload[_META] = json.dumps(meta, sort_keys=True, indent=1).encode("utf-8")
            self._payload_cache.update(payload)
        return self._payload_cache

    @property
    def checksum(self) -> str:
        """SHA-256 (64 hex) of the payload, as stored in the file's manifest."""
        return _checksum(self._payload())

    @property
    def bundle_id(self) -> str:
        """The first 16 hex digits of the checksum: a short content id."""
        return self.checksum[:16]

    # --- bytes and files ----------------------------------------------------------------------
    def to_bytes(self) -> bytes:
        """The whole bundle file as bytes (deterministic for the same content)."""
        payload = self._payload()
        manifest = {"format": BUNDLE_FORMAT, "version": BUNDLE_VERSION,
                    "sha256": _checksum(payload), "payload": sorted(payload),
                    "terrain_source": self.terrain.source,
                    "synthetic_terrain": self.synthetic_terrain,
                    "wind_t0_utc": self.wind_t0_utc}
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as zf:
            for name, data in [(_MANIFEST, json.dumps(manifest, indent=1).encode("utf-8"))] + \
                    sorted(payload.items()):
                info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                zf.writestr(info, data)
        return buf.getvalue()

    def save(self, path: str | Path) -> Path:
        """Write the bundle atomically to ``path`` (temp file + fsync + rename); returns the path."""
        data = self.to_bytes()                     # every layer serialised before touching disk
        return atomic_write(path, data)

    @classmethod
    def load(cls, path: str | Path, limits: BundleLimits | None = None) -> MapBundle:
        """Read and verify a bundle file; `MapError` names the file and the offending value."""
        p = Path(path)
        lim = limits or BundleLimits()
        try:
            with open(p, "rb") as f:
                data = f.read(lim.max_file_bytes + 1)
        except OSError as exc:
            raise MapError(f"{p}: cannot read map bundle: {exc}") from exc
        if len(data) > lim.max_file_bytes:
            raise MapError(f"{p}: map bundle larger than the limit of {lim.max_file_bytes} bytes")
        return cls.from_bytes(data, source=str(p), limits=lim)

    @classmethod
    def from_bytes(cls, data: bytes, source: str = "<bytes>", limits: BundleLimits | None = None) -> MapBundle:
        """Parse and verify bundle bytes within ``limits``; errors name ``source``."""
        lim = limits or BundleLimits()
        if len(data) > lim.max_file_bytes:
            raise MapError(f"{source}: map bundle of {len(data)} bytes, more than the limit of {lim.max_file_bytes}")
        try:
            zf = zipfile.ZipFile(io.BytesIO(data))
        except _ZIP_ERRORS as exc:
            raise MapError(f"{source}: not a map bundle (not a zip archive: {exc})") from exc
        with zf:
            infos = _check_members(zf, lim, source)
            names = set(infos)
            if _MANIFEST not in names:
                raise MapError(f"{source}: not a map bundle (no {_MANIFEST})")
            try:
                manifest = load_json(_read_member(zf, infos[_MANIFEST], _JSON_MEMBER_LIMITS.max_bytes, source),
                                     _JSON_MEMBER_LIMITS, f"{source}: {_MANIFEST}")
                fmt, version = manifest.get("format"), manifest.get("version")
                listed, stored_sum = manifest.get("payload"), manifest.get("sha256")
            except BoundedInputError as exc:
                raise MapError(str(exc)) from None
            except (ValueError, AttributeError, zipfile.BadZipFile, OSError, EOFError) as exc:
                raise MapError(f"{source}: unreadable {_MANIFEST}: {exc}") from exc
            if fmt != BUNDLE_FORMAT:
                raise MapError(f"{source}: format {fmt!r} is not {BUNDLE_FORMAT!r}")
            if version != BUNDLE_VERSION:
                raise MapError(f"{source}: unknown map bundle version {version!r} "
                               f"(this software reads version {BUNDLE_VERSION})")
            if not isinstance(listed, list) or not all(isinstance(n, str) for n in listed) or \
                    set(listed) != names - {_MANIFEST}:
                raise MapError(f"{source}: members {sorted(names - {_MANIFEST})} do not match the "
                               f"manifest payload {listed!r}")
            try:
                _check_headers(zf, {n: infos[n] for n in listed}, lim, source)
                payload = {n: _read_member(zf, infos[n], lim.max_member_bytes, source) for n in listed}
            except _ZIP_ERRORS as exc:  # CRC errors
                raise MapError(f"{source}: corrupt member: {exc}") from exc
        actual = _checksum(payload)
        if actual != stored_sum:
            raise MapError(f"{source}: checksum mismatch: manifest sha256 {stored_sum!r}, "
                           f"content sha256 {actual!r}")
        bundle = cls._from_payload(payload, source, lim)
        bundle._payload_cache.update(payload)
        return bundle

    @classmethod
    def _from_payload(cls, payload: Mapping[str, bytes], source: str,
                      limits: BundleLimits | None = None) -> MapBundle:
        lim = limits or BundleLimits()
        if _META not in payload:
            raise MapError(f"{source}: malformed bundle: no {_META}")
        try:
            meta = load_json(payload[_META], _JSON_MEMBER_LIMITS, f"{source}: {_META}")
            fr = meta["frame"]
            frame = LocalFrame(float(fr["lat0_deg"]), float(fr["lon0_deg"]), float(fr["alt0_m"]))
            layers_meta = meta["layers"]
            box = tuple(float(v) for v in meta["box_deg"])
            spacing, mh, mv = meta["spacing_m"], meta["margin_h_m"], meta["margin_v_m"]
        except BoundedInputError as exc:
            raise MapError(str(exc)) from None
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise MapError(f"{source}: malformed {_META}: {exc!r}") from exc
        if not isinstance(layers_meta, dict):
            raise MapError(f"{source}: malformed {_META}: layers is not an object")
        if "terrain" not in layers_meta:
            raise MapError(f"{source}: bundle has no terrain layer (layers {sorted(layers_meta)})")
        layers: dict[str, Any] = {}
        npy = NpyLimits(max_elements=lim.max_array_elements, max_bytes=lim.max_member_bytes)
        for name, info in layers_meta.items():
            if name not in _LAYER_NAMES:
                raise MapError(f"{source}: unknown layer {name!r:.80} (known: {list(_LAYER_NAMES)})")
            where = f"{source} layer {name}"
            if not isinstance(info, dict) or not isinstance(info.get("arrays", []), list):
                raise MapError(f"{where}: malformed layer entry in {_META}")
            klass = _layer_class(str(info.get("class")), where)
            arrays: dict[str, np.ndarray] = {}
            for key in info.get("arrays", []):
                member = f"layers/{name}/{key}.npy"
                if member not in payload:
                    raise MapError(f"{where}: missing array member {member!r:.120}")
                try:
                    arrays[key] = load_npy(payload[member], npy, f"{where}: array {key!r}")
                except BoundedInputError as exc:
                    raise MapError(str(exc)) from None
            if name == "terrain" and "elev_m" in arrays and arrays["elev_m"].size > lim.max_terrain_nodes:
                raise MapError(f"{where}: {arrays['elev_m'].size} terrain nodes, more than the limit of "
                               f"{lim.max_terrain_nodes}")
            try:
                layers[name] = klass.from_npz_arrays(arrays)
            except MapError as exc:
                raise MapError(f"{where}: {exc}") from exc
            except (ValueError, TypeError, KeyError, IndexError) as exc:     # malformed arrays of a layer
                raise MapError(f"{where}: malformed arrays ({type(exc).__name__}: {exc})") from exc
        extra: dict[str, Any] = {}
        for key, kind in (("wind_t0_utc", str), ("provenance", dict)):
            if meta.get(key) is not None:
                if not isinstance(meta[key], kind):
                    raise MapError(f"{source}: malformed {_META}: {key} is not a {kind.__name__}")
                extra[key] = meta[key]
        bundle = cls(frame=frame, box=box, spacing_m=spacing, margin_h_m=mh,  # type: ignore[arg-type]
                     margin_v_m=mv, **layers, **extra)
        _check_grid(bundle.terrain, bundle.box, bundle.frame, lim, source)
        return bundle

    # --- derived ------------------------------------------------------------------------------
    def obstacle_map(self) -> Any:
        """The obstacle map (terrain + airspace with this bundle's margins; outside the terrain
        grid, which lies inside the box, = not free). Built once per bundle and shared (immutable)."""
        om = self._derived.get("obstacle_map")
        if om is None:
            from shared.maps.obstacle import ObstacleMap
            om = ObstacleMap(self.terrain, self.airspace, margin_h_m=self.margin_h_m,
                             margin_v_m=self.margin_v_m)
            self._derived["obstacle_map"] = om
        return om

    def summary(self) -> dict[str, Any]:
        """A JSON-ready description: ids, origin, box, margins and per-layer sizes."""
        t = self.terrain
        out: dict[str, Any] = {
            "format": BUNDLE_FORMAT, "version": BUNDLE_VERSION,
            "bundle_id": self.bundle_id, "checksum": self.checksum,
            "origin": {"lat0_deg": self.frame.lat0_deg, "lon0_deg": self.frame.lon0_deg,
                       "alt0_m": self.frame.alt0_m},
            "box_deg": list(self.box), "spacing_m": self.spacing_m,
            "margin_h_m": self.margin_h_m, "margin_v_m": self.margin_v_m,
            "size_bytes": sum(len(v) for v in self._payload().values()),
            "synthetic_terrain": self.synthetic_terrain,
            "wind_t0_utc": self.wind_t0_utc,
            "provenance": self.provenance,
            "layers": {},
        }
        out["layers"]["terrain"] = {
            "class": "Terrain", "source": t.source, "shape_ny_nx": list(t.shape),
            "spacing_m": list(t.spacing_m), "bounds_m": list(t.bounds_m),
            "elev_min_m": float(t.elev_m.min()), "elev_max_m": float(t.elev_m.max()),
            "voids_filled": t.voids_filled,
        }
        for name in ("airspace", "wind", "pollution"):
            layer = getattr(self, name)
            if layer is None:
                continue
            info: dict[str, Any] = {"class": type(layer).__name__}
            arrays = layer.to_npz_arrays()
            info["arrays"] = {k: list(np.shape(v)) for k, v in sorted(arrays.items())}
            shape = getattr(layer, "shape", None)
            if isinstance(shape, tuple):
                info["shape"] = [int(v) for v in shape]
            source = getattr(layer, "source", None)
            if isinstance(source, str):
                info["source"] = source
            for axis in ("z_m", "t_s"):
                values = getattr(layer, axis, None)
                if isinstance(values, np.ndarray) and values.size:
                    info[f"{axis}_range"] = [float(values.min()), float(values.max())]
            zones = getattr(layer, "zones", None)
            if zones is not None:
                info["zones"] = [z.summary() for z in zones]
            out["layers"][name] = info
        return out
