"""Bundles from the network are read within limits (issue 15 rows 4 and 13): clear errors, fast, small."""

from __future__ import annotations

import hashlib
import io
import json
import resource
import zipfile

import numpy as np
import pytest

from shared.geo import LocalFrame
from shared.maps.bundle import BundleLimits, MapBundle, _checksum
from shared.maps.errors import MapError
from shared.maps.terrain import Terrain

FRAME = LocalFrame(49.685, 19.19, 0.0)
BOX = (49.65, 19.13, 49.82, 19.28)

pytestmark = pytest.mark.timeout(60)      # a hang guard; speed is measured in bench/fuzz.py


def _small() -> MapBundle:
    return MapBundle(frame=FRAME, box=BOX, terrain=Terrain.synthetic(FRAME, BOX, 500.0, seed=1))


def _zip(members: dict[str, bytes], manifest: dict | None = None, raw_manifest: bytes | None = None) -> bytes:
    """A bundle zip with these payload members and a correct manifest (unless one is given)."""
    if raw_manifest is None:
        manifest = manifest or {"format": "stratos-map-bundle", "version": 1, "sha256": _checksum(members),
                                "payload": sorted(members)}
        raw_manifest = json.dumps(manifest).encode()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("manifest.json", raw_manifest)
        for n, d in members.items():
            zf.writestr(n, d)
    return buf.getvalue()


def _payload(b: MapBundle) -> dict[str, bytes]:
    return dict(b._payload())


def _refused(data: bytes, words: str, limits: BundleLimits | None = None) -> None:
    with pytest.raises(MapError) as e:
        MapBundle.from_bytes(data, source="hostile.stmap", limits=limits)
    assert words in str(e.value) and "hostile.stmap" in str(e.value), str(e.value)


def test_inflating_terrain_refused_before_allocation() -> None:
    """Row 4: a ~300 KB bundle of a 256 MiB terrain grid is refused without growing the process."""
    n = 8192
    members = _payload(_small())
    x = np.arange(n, dtype=np.float64) * 30.0 - 120_000.0
    buf = io.BytesIO()
    np.save(buf, np.zeros((n, n), np.float32))
    members["layers/terrain/elev_m.npy"] = buf.getvalue()
    for k, v in (("x_m", x), ("y_m", x)):
        b = io.BytesIO()
        np.save(b, v)
        members[f"layers/terrain/{k}.npy"] = b.getvalue()
    data = _zip(members)
    assert len(data) < 1_000_000
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    _refused(data, "67108864 terrain nodes (8192, 8192), more than the limit of 4194304",
             BundleLimits(max_terrain_nodes=4 * 1024 * 1024, max_member_bytes=1 << 30))
    _refused(data, "declare", BundleLimits(max_total_bytes=64 * 1024 * 1024))
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0 < 400_000     # kB: one copy at most


def test_npy_header_claiming_1e12_elements() -> None:
    """Row 13: a header claiming 10^12 elements is refused from the header alone."""
    members = _payload(_small())
    npy = members["layers/terrain/elev_m.npy"]
    shape = f"{np.load(io.BytesIO(npy)).shape}".encode()
    members["layers/terrain/elev_m.npy"] = npy.replace(shape, b"(1000000, 1000000)".ljust(len(shape)))
    _refused(_zip(members), "holds 1000000000000 elements")


@pytest.mark.parametrize("name", ["../../x", "/etc/passwd", "layers/terrain/../../../x.npy", "layers\\terrain\\a.npy",
                                  "layers/unknown/a.npy", "layers/terrain/a b.npy"])
def test_member_names_refused(name: str) -> None:
    """Row 13: traversal and unknown member names are refused by name."""
    members = _payload(_small())
    members[name] = b"x"
    _refused(_zip(members), "member name")


def test_deep_or_hostile_json_members() -> None:
    members = _payload(_small())
    _refused(_zip(members, raw_manifest=b"[" * 100_000), "nested deeper")
    _refused(_zip(members, raw_manifest=b'{"format": 1, "format": 2}'), "given twice")
    m2 = dict(members, **{"meta.json": b'{"frame": ' + b"[" * 100_000 + b"}"})
    _refused(_zip(m2), "meta.json: nested deeper")
    _refused(_zip(members, manifest={"format": "stratos-map-bundle", "version": 1, "sha256": "x",
                                     "payload": [{}]}), "do not match the manifest")


def test_member_lying_about_its_size() -> None:
    members = _payload(_small())
    data = bytearray(_zip(members))
    # Shrink the declared size of one member in the central directory: it now "inflates" beyond it.
    with zipfile.ZipFile(io.BytesIO(bytes(data))) as zf:
        info = zf.getinfo("meta.json")
    off = data.rfind(b"meta.json") - 46 + 24                    # central header: uncompressed size field
    data[off:off + 4] = (info.file_size - 10).to_bytes(4, "little")
    with pytest.raises(MapError):
        MapBundle.from_bytes(bytes(data), source="hostile.stmap")


def test_grid_outside_the_box_and_bad_spacing() -> None:
    far = Terrain.synthetic(LocalFrame(20.0, 5.0, 0.0), (19.9, 4.9, 20.1, 5.1), 500.0, seed=1)
    members = _payload(MapBundle(frame=FRAME, box=BOX, terrain=Terrain(far.x_m + 1e6, far.y_m, far.elev_m)))
    _refused(_zip(members), "is not inside the box")
    _refused(_small().to_bytes(), "terrain spacing dx 500.0 m is outside [1000.0", BundleLimits(min_spacing_m=1000.0))


def test_file_size_and_member_count() -> None:
    data = _small().to_bytes()
    _refused(data, "more than the limit of 1000", BundleLimits(max_file_bytes=1000))
    _refused(data, "members, more than 2", BundleLimits(max_members=2))
    assert MapBundle.from_bytes(data).checksum == _small().checksum
    assert hashlib.sha256(data).hexdigest()
