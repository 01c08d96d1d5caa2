"""MapBundle: exact round trip, checksum and version checks, atomic save."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from shared.geo import LocalFrame
from shared.maps.airspace import Airspace
from shared.maps.bundle import BUNDLE_VERSION, MapBundle
from shared.maps.errors import MapError
from shared.maps.terrain import Terrain

FRAME = LocalFrame(49.685, 19.19, 0.0)
BOX = (49.65, 19.13, 49.82, 19.28)
GEOJSON = Path(__file__).resolve().parents[3] / "shared" / "maps" / "data" / "zywiec_airspace.geojson"


@pytest.fixture(scope="module")
def bundle() -> MapBundle:
    terrain = Terrain.synthetic(FRAME, BOX, 400.0, seed=1)
    airspace = Airspace.from_geojson(GEOJSON, FRAME)
    return MapBundle(frame=FRAME, box=BOX, terrain=terrain, airspace=airspace,
                     margin_h_m=200.0, margin_v_m=100.0)


def _rewrite(path: Path, edit: dict[str, bytes]) -> None:
    """Rewrite a bundle zip replacing some members' bytes (a tampered file)."""
    with zipfile.ZipFile(path) as zf:
        members = {n: zf.read(n) for n in zf.namelist()}
    members.update(edit)
    with zipfile.ZipFile(path, "w") as zf:
        for n, d in members.items():
            zf.writestr(n, d)


def test_round_trip_is_exact(bundle: MapBundle, tmp_path: Path) -> None:
    path = bundle.save(tmp_path / "map.stmap")
    back = MapBundle.load(path)
    assert back.checksum == bundle.checksum and back.bundle_id == bundle.checksum[:16]
    assert back.frame == bundle.frame and back.box == bundle.box
    assert back.margins_m == (200.0, 100.0) and back.spacing_m == 400.0
    assert np.array_equal(back.terrain.elev_m, bundle.terrain.elev_m)
    assert back.terrain.elev_m.dtype == np.float32
    assert np.array_equal(back.terrain.x_m, bundle.terrain.x_m)
    assert back.airspace == bundle.airspace
    assert back.wind is None and back.pollution is None
    # Same content, same bytes: the format is deterministic.
    assert back.to_bytes() == bundle.to_bytes()


def test_checksum_depends_on_content_and_metadata(bundle: MapBundle) -> None:
    assert len(bundle.checksum) == 64 and len(bundle.bundle_id) == 16
    assert bundle.replace(margin_h_m=150.0).checksum != bundle.checksum
    assert bundle.replace(airspace=None).checksum != bundle.checksum


def test_bad_checksum_rejected_naming_file_and_values(bundle: MapBundle, tmp_path: Path) -> None:
    path = bundle.save(tmp_path / "map.stmap")
    with zipfile.ZipFile(path) as zf:
        meta = json.loads(zf.read("meta.json"))
    meta["margin_h_m"] = 1.0                       # tamper without updating the manifest
    _rewrite(path, {"meta.json": json.dumps(meta).encode()})
    with pytest.raises(MapError) as err:
        MapBundle.load(path)
    msg = str(err.value)
    assert "map.stmap" in msg and "checksum" in msg and bundle.checksum in msg


def test_unknown_version_and_format_rejected(bundle: MapBundle, tmp_path: Path) -> None:
    path = bundle.save(tmp_path / "v.stmap")
    with zipfile.ZipFile(path) as zf:
        manifest = json.loads(zf.read("manifest.json"))
    manifest["version"] = BUNDLE_VERSION + 6
    _rewrite(path, {"manifest.json": json.dumps(manifest).encode()})
    with pytest.raises(MapError, match=r"v\.stmap.*version 7"):
        MapBundle.load(path)
    manifest["version"], manifest["format"] = BUNDLE_VERSION, "something-else"
    _rewrite(path, {"manifest.json": json.dumps(manifest).encode()})
    with pytest.raises(MapError, match="something-else"):
        MapBundle.load(path)


def test_not_a_bundle(tmp_path: Path) -> None:
    p = tmp_path / "junk.stmap"
    p.write_bytes(b"hello")
    with pytest.raises(MapError, match="junk.stmap"):
        MapBundle.load(p)
    with pytest.raises(MapError, match="missing.stmap"):
        MapBundle.load(tmp_path / "missing.stmap")
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("other.txt", "x")
    with pytest.raises(MapError, match="manifest"):
        MapBundle.from_bytes(buf.getvalue(), source="mem")


def test_extra_member_rejected(bundle: MapBundle, tmp_path: Path) -> None:
    path = bundle.save(tmp_path / "x.stmap")
    _rewrite(path, {"layers/terrain/evil.npy": b"\x93NUMPY"})
    with pytest.raises(MapError, match="do not match"):
        MapBundle.load(path)


def test_failed_save_keeps_the_previous_file(bundle: MapBundle, tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    path = bundle.save(tmp_path / "keep.stmap")
    before = path.read_bytes()
    changed = bundle.replace(margin_h_m=300.0)

    def boom(src: str, dst: str) -> None:
        raise OSError("disk full (simulated)")

    monkeypatch.setattr("shared.files.os.replace", boom)
    with pytest.raises(OSError, match="simulated"):
        changed.save(path)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.stmap"]   # no temp left behind
    assert MapBundle.load(path).margins_m == (200.0, 100.0)


def test_layer_that_fails_to_serialise_writes_nothing(bundle: MapBundle, tmp_path: Path) -> None:
    class Broken:
        def to_npz_arrays(self) -> dict[str, np.ndarray]:
            raise MapError("broken layer")

    with pytest.raises(MapError, match="Broken"):
        bundle.replace(wind=Broken())
    path = tmp_path / "none.stmap"
    object.__setattr__(bad := bundle.replace(), "wind", Broken())
    with pytest.raises(MapError, match="broken layer"):
        bad.save(path)
    assert not path.exists() and list(tmp_path.iterdir()) == []


def test_bad_fields_rejected() -> None:
    terrain = Terrain.synthetic(FRAME, BOX, 1000.0, seed=1)
    with pytest.raises(MapError, match="margin_h_m"):
        MapBundle(frame=FRAME, box=BOX, terrain=terrain, margin_h_m=-1.0)
    with pytest.raises(MapError, match="box"):
        MapBundle(frame=FRAME, box=(1.0, 2.0), terrain=terrain)  # type: ignore[arg-type]


def test_summary(bundle: MapBundle) -> None:
    s = bundle.summary()
    json.dumps(s)
    assert s["bundle_id"] == bundle.bundle_id and s["version"] == BUNDLE_VERSION
    assert s["layers"]["terrain"]["shape_ny_nx"] == list(bundle.terrain.shape)
    assert s["layers"]["airspace"]["zones"][0]["id"] == "EP-ZYWIEC-CITY"


def test_wind_and_pollution_layers_round_trip(bundle: MapBundle, tmp_path: Path) -> None:
    wind_mod = pytest.importorskip("shared.maps.wind")
    wind = wind_mod.WindMap.constant(np.array([3.0, -2.0, 0.0]))
    b = bundle.replace(wind=wind)
    back = MapBundle.load(b.save(tmp_path / "w.stmap"))
    for name, arr in wind.to_npz_arrays().items():
        assert np.array_equal(back.wind.to_npz_arrays()[name], arr)
    pts = np.array([[0.0, 0.0, 1000.0]])
    assert np.allclose(back.wind.wind_enu_mps_at(pts, 0.0), [[3.0, -2.0, 0.0]])


def test_obstacle_map_uses_the_margins(bundle: MapBundle) -> None:
    pytest.importorskip("shared.maps.obstacle")
    om = bundle.obstacle_map()
    x0, x1, y0, y1 = bundle.terrain.bounds_m
    high = float(bundle.terrain.elev_m.max()) + 500.0
    # Above the NFZ ceiling (1200 m) by less than the vertical margin: not free; far above: free.
    pts = np.array([[0.0, 0.0, 1250.0], [0.0, 0.0, max(high, 1400.0)], [x1 + 1e3, 0.0, high]])
    assert om.is_free(pts).tolist() == [False, True, False]


def test_pollution_layers_round_trip(bundle: MapBundle, tmp_path: Path) -> None:
    meas = pytest.importorskip("shared.maps.measurement")
    model = meas.PollutionModel(np.array([100.0, 200.0, 800.0]))
    grid = meas.PollutionGrid.from_model(model, np.linspace(-2e3, 2e3, 5), np.linspace(-2e3, 2e3, 4),
                                         np.linspace(0.0, 2e3, 3))
    pts = np.array([[0.0, 0.0, 900.0], [500.0, -300.0, 1200.0]])
    for layer in (model, grid):
        back = MapBundle.load(bundle.replace(pollution=layer).save(tmp_path / "p.stmap"))
        assert type(back.pollution) is type(layer)
        assert np.array_equal(back.pollution.pollution(pts), layer.pollution(pts))
