"""``stratos-gcs map build/info`` and ``stratos-gcs demo`` on small boxes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs.cli import main
from shared.maps.bundle import MapBundle

BOX = "49.67,19.17,49.71,19.22"
ORIGIN = "49.685,19.19,0"
GEOJSON = Path(__file__).resolve().parents[2] / "shared" / "maps" / "data" / "zywiec_airspace.geojson"


def _build(tmp_path: Path, *extra: str) -> Path:
    out = tmp_path / "m.stmap"
    rc = main(["map", "build", "--box", BOX, "--origin", ORIGIN, "--spacing", "200",
               "-o", str(out), *extra])
    assert rc == 0
    return out


def test_no_terrain_source_is_refused_and_synthetic_says_so(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("STRATOS_SRTM_DIR", raising=False)
    out = tmp_path / "none.stmap"
    assert main(["map", "build", "--box", BOX, "--origin", ORIGIN, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "no terrain source" in err and "--synthetic SEED" in err and not out.exists()
    out = _build(tmp_path, "--synthetic", "1")
    text = capsys.readouterr().out
    assert "synthetic:seed=1" in text and "SYNTHETIC TERRAIN" in text and "wrote" in text
    b = MapBundle.load(out)
    assert b.terrain.source == "synthetic:seed=1" and b.airspace is None and b.wind is None
    assert b.margins_m == (100.0, 100.0) and b.spacing_m == 200.0
    assert b.bundle_id in text and b.synthetic_terrain
    import zipfile
    manifest = json.loads(zipfile.ZipFile(out).read("manifest.json"))
    assert manifest["synthetic_terrain"] is True and b.provenance["synthetic_terrain"] is True
    assert main(["map", "info", str(out), "--at", "49.69,19.20", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["synthetic_terrain"] is True and doc["terrain_source"].startswith("SYNTHETIC")


def test_origin_needs_its_altitude(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["map", "build", "--box", BOX, "--origin", "49.685,19.19", "--synthetic", "1",
                 "-o", str(tmp_path / "o.stmap")]) == 2
    assert "--origin needs its altitude" in capsys.readouterr().err
    assert not (tmp_path / "o.stmap").exists()


@pytest.mark.srtm
def test_build_honours_stratos_srtm_dir(srtm_tile_dir: Path, tmp_path: Path,
                                        monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("STRATOS_SRTM_DIR", str(srtm_tile_dir))
    b = MapBundle.load(_build(tmp_path))
    assert b.terrain.source == "srtm:N49E019.hgt" and not b.synthetic_terrain
    assert b.provenance["terrain"]["files"][0]["sha256"].startswith("6e91ed59")


def test_build_all_layers_and_info_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = _build(tmp_path, "--synthetic", "4", "--airspace", str(GEOJSON), "--synthetic-wind", "2",
                 "--margin-h", "200")
    capsys.readouterr()
    assert main(["map", "info", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["version"] == 1 and len(doc["checksum"]) == 64
    assert set(doc["layers"]) == {"terrain", "airspace", "wind"}
    assert doc["margin_h_m"] == 200.0 and doc["layers"]["terrain"]["source"] == "synthetic:seed=4"
    # Elevation only when no altitude is given.
    assert main(["map", "info", str(out), "--at", "49.69,19.20", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    b = MapBundle.load(out)
    pos = b.frame.map_from_lla(49.69, 19.20, 0.0)
    assert doc["elevation_m"] == pytest.approx(float(b.terrain.elevation_m(pos[:, 0], pos[:, 1])[0]))
    assert "free" not in doc and "wind_enu_mps" not in doc


def test_info_at_point_with_altitude(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("shared.maps.obstacle")
    out = _build(tmp_path, "--synthetic", "1", "--airspace", str(GEOJSON), "--synthetic-wind", "2")
    b = MapBundle.load(out)
    capsys.readouterr()
    # Above the city NFZ (ceiling 1200 m) but within the 100 m vertical margin: not free.
    assert main(["map", "info", str(out), "--at", "49.685,19.19,1250", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["free"] is False and len(doc["wind_enu_mps"]) == 3
    expected = b.wind.wind_enu_mps_at(b.frame.map_from_lla(49.685, 19.19, 1250.0), 0.0)[0]
    assert np.allclose(doc["wind_enu_mps"], expected)
    high = float(b.terrain.elev_m.max()) + 500.0
    assert main(["map", "info", str(out), "--at", f"49.685,19.19,{high}", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["free"] is True
    assert main(["map", "info", str(out), "--at", f"49.685,19.19,{high}"]) == 0
    assert "FREE" in capsys.readouterr().out


def test_bad_inputs_exit_2_with_message(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.stmap"
    bad.write_bytes(b"not a bundle")
    assert main(["map", "info", str(bad)]) == 2
    assert "bad.stmap" in capsys.readouterr().err
    # A box with north < south names the box.
    assert main(["map", "build", "--box", "49.8,19.1,49.7,19.2", "--origin", ORIGIN,
                 "--synthetic", "1", "-o", str(tmp_path / "x.stmap")]) == 2
    assert "box" in capsys.readouterr().err
    assert not (tmp_path / "x.stmap").exists()
    # A missing SRTM tile names the tile.
    empty = tmp_path / "srtm"
    empty.mkdir()
    assert main(["map", "build", "--box", BOX, "--origin", ORIGIN, "--srtm-dir", str(empty),
                 "-o", str(tmp_path / "y.stmap")]) == 2
    assert "N49E019.hgt" in capsys.readouterr().err
    # A usage error is exit 2 naming the option, never argparse's SystemExit.
    assert main(["map", "build", "--box", "1,2,3", "--origin", ORIGIN, "-o", "z"]) == 2
    assert "--box" in capsys.readouterr().err


@pytest.mark.srtm
def test_build_from_real_srtm(srtm_tile_dir: Path, tmp_path: Path,
                              capsys: pytest.CaptureFixture[str]) -> None:
    out = _build(tmp_path, "--srtm-dir", str(srtm_tile_dir))
    assert "27 voids filled" in capsys.readouterr().out
    assert main(["map", "info", str(out), "--at", "49.685,19.19", "--json"]) == 0
    assert abs(json.loads(capsys.readouterr().out)["elevation_m"] - 347.0) < 25.0


def test_entry_point_subprocess(tmp_path: Path) -> None:
    """The installed entry point builds and describes a bundle (the full ``demo`` flies a mission
    with the SIL and the daemon: tests/sil/test_demo.py)."""
    exe = Path(sys.executable).parent / "stratos-gcs"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "gcs.cli"]
    out = tmp_path / "m.stmap"
    res = subprocess.run([*cmd, "map", "build", "--box", BOX, "--origin", ORIGIN, "--synthetic", "3",
                          "-o", str(out)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    b = MapBundle.load(out)
    assert b.bundle_id in res.stdout


def test_build_with_wind_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from shared.maps.wind import WindMap
    wind_path = tmp_path / "wind.npz"
    WindMap.constant(np.array([4.0, 1.0, 0.0])).save(wind_path)
    out = _build(tmp_path, "--synthetic", "1", "--wind", str(wind_path))
    b = MapBundle.load(out)
    assert np.allclose(b.wind.wind_enu_mps_at(np.array([[0.0, 0.0, 900.0]]), 0.0), [[4.0, 1.0, 0.0]])
    assert main(["map", "build", "--box", BOX, "--origin", ORIGIN, "--wind", str(wind_path),
                 "--synthetic-wind", "1", "-o", str(tmp_path / "w.stmap")]) == 2
    assert "not allowed with" in capsys.readouterr().err
