"""Row 14 of issue 15: SRTM void filling is bounded and a tile with too few valid samples is refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shared.maps.errors import MapError
from shared.maps.terrain import MAX_FILL_SWEEPS, fill_voids, read_hgt

pytestmark = pytest.mark.timeout(120)        # a hang guard (these took 113 s and 184 s before)
VOID = -32768


def _tile(path: Path, a: np.ndarray) -> Path:
    a[::-1].astype(">i2").tofile(path)        # files are north-up
    return path


def test_tile_with_rows_0_to_899_void_refused(tmp_path: Path) -> None:
    a = np.full((1201, 1201), 500, np.int16)
    a[:900] = VOID
    with pytest.raises(MapError, match=r"N49E019.hgt: only 361501 of 1442401 samples are valid \(25.1%\)"):
        read_hgt(_tile(tmp_path / "N49E019.hgt", a))


def test_tile_with_one_valid_sample_refused_not_flattened(tmp_path: Path) -> None:
    a = np.full((1201, 1201), VOID, np.int16)
    a[600, 600] = 500
    with pytest.raises(MapError, match="only 1 of 1442401 samples are valid"):
        read_hgt(_tile(tmp_path / "N49E019.hgt", a))


def test_void_too_far_from_data_refused() -> None:
    a = np.full((3601, 3601), 500, np.int16)
    a[:900] = VOID                            # 75 % valid, but 900 samples deep
    with pytest.raises(MapError, match=f"voids lie more than {MAX_FILL_SWEEPS} samples from valid data"):
        fill_voids(a, where="N49E019.hgt")


def _jacobi(a: np.ndarray) -> np.ndarray:
    """The plain definition: every sweep fills each void with >= 1 valid neighbour by their mean."""
    out = a.astype(np.float64)
    valid = a != VOID
    while not valid.all():
        new_out, new_valid = out.copy(), valid.copy()
        for i, j in zip(*np.nonzero(~valid)):
            nb = [(i + di, j + dj) for di in (-1, 0, 1) for dj in (-1, 0, 1) if (di, dj) != (0, 0)
                  and 0 <= i + di < a.shape[0] and 0 <= j + dj < a.shape[1] and valid[i + di, j + dj]]
            if nb:
                new_out[i, j] = np.mean([out[p] for p in nb])
                new_valid[i, j] = True
        out, valid = new_out, new_valid
    return out.astype(np.float32)


def test_fill_equals_the_sweep_definition() -> None:
    rng = np.random.default_rng(3)
    a = rng.integers(0, 2000, (40, 50)).astype(np.int16)
    a[rng.random(a.shape) < 0.3] = VOID
    a[5:15, 20:32] = VOID
    out, n = fill_voids(a)
    assert n == int(np.count_nonzero(a == VOID))
    np.testing.assert_allclose(out, _jacobi(a), rtol=0, atol=1e-3)
