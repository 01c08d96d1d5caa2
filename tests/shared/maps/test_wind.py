"""Wind map: 4D linear interpolation (eq. 3.9), clamping (ground extension, eq. 3.1), conventions,
synthetic generator, file format and bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator

from shared.maps.errors import MapError
from shared.maps.wind import WindMap, meteorological_from_wind_enu, wind_enu_from_meteorological


def _random_map(seed: int, nonuniform: bool = False) -> WindMap:
    rng = np.random.default_rng(seed)
    x = np.linspace(-5000, 5000, 5)
    y = np.linspace(0, 8000, 4)
    z = np.array([0.0, 500, 1500, 4000, 9000]) if nonuniform else np.linspace(0, 8000, 5)
    t = np.array([0.0, 3600, 10800]) if nonuniform else np.linspace(0, 7200, 3)
    return WindMap(x, y, z, t, rng.normal(0, 5, (5, 4, 5, 3, 3)), source="test")


def _reference(w: WindMap, p: np.ndarray, t: np.ndarray) -> np.ndarray:
    lo = [w.x_m[0], w.y_m[0], w.z_m[0], w.t_s[0]]
    hi = [w.x_m[-1], w.y_m[-1], w.z_m[-1], w.t_s[-1]]
    q = np.clip(np.column_stack([p, np.broadcast_to(t, len(p))]), lo, hi)
    return np.column_stack([RegularGridInterpolator((w.x_m, w.y_m, w.z_m, w.t_s),
                                                    w.wind_enu_mps[..., c])(q) for c in range(3)])


@pytest.mark.parametrize("nonuniform", [False, True])
def test_4d_linear_matches_scipy_with_clamping(nonuniform: bool) -> None:
    w = _random_map(1, nonuniform)
    rng = np.random.default_rng(2)
    n = 5000
    p = np.column_stack([rng.uniform(-7000, 7000, n), rng.uniform(-1000, 9000, n),
                         rng.uniform(-500, 10000, n)])
    t = rng.uniform(-600, 12000, n)
    assert np.allclose(w.wind_enu_mps_at(p, t), _reference(w, p, t), atol=1e-12)
    for ts in (-10.0, 0.0, 1234.5, 7200.0, 99999.0):
        assert np.allclose(w.wind_enu_mps_at(p, ts), _reference(w, p, np.full(n, ts)),
                           atol=1e-12)


def test_nodes_are_reproduced_exactly_and_midpoints_are_means() -> None:
    w = _random_map(3)
    i, j, k, l = 2, 1, 3, 1
    node = np.array([[w.x_m[i], w.y_m[j], w.z_m[k]]])
    assert np.allclose(w.wind_enu_mps_at(node, w.t_s[l])[0], w.wind_enu_mps[i, j, k, l])
    mid_t = 0.5 * (w.t_s[0] + w.t_s[1])
    expect = 0.5 * (w.wind_enu_mps[i, j, k, 0] + w.wind_enu_mps[i, j, k, 1])
    assert np.allclose(w.wind_enu_mps_at(node, mid_t)[0], expect)
    mid_z = np.array([[w.x_m[i], w.y_m[j], 0.5 * (w.z_m[k] + w.z_m[k + 1])]])
    expect = 0.5 * (w.wind_enu_mps[i, j, k, 0] + w.wind_enu_mps[i, j, k + 1, 0])
    assert np.allclose(w.wind_enu_mps_at(mid_z, w.t_s[0])[0], expect)


def test_below_lowest_level_uses_it_ground_extension() -> None:
    w = _random_map(4)
    p = np.array([[0.0, 4000.0, w.z_m[0]], [0.0, 4000.0, w.z_m[0] - 3000.0]])
    got = w.wind_enu_mps_at(p, 100.0)
    assert np.array_equal(got[0], got[1])


def test_nan_coordinates_give_nan_and_others_are_unaffected() -> None:
    w = _random_map(5)
    p = np.array([[0.0, 100.0, 200.0], [np.nan, 0.0, 0.0], [0.0, 100.0, 200.0]])
    got = w.wind_enu_mps_at(p, 60.0)
    assert np.isnan(got[1]).all() and np.array_equal(got[0], got[2])
    got_t = w.wind_enu_mps_at(p, np.array([np.nan, 0.0, 60.0]))
    assert np.isnan(got_t[0]).all() and np.allclose(got_t[2], got[2], rtol=0, atol=1e-12)


def test_per_point_times_with_scattered_nans_infinities_and_strided_inputs() -> None:
    """The compiled per-point-time kernel: NaNs anywhere give NaN rows only, +-inf clamps to the
    axis ends like any far value, and strided (non-contiguous) inputs are read correctly."""
    w = _random_map(6, nonuniform=True)
    rng = np.random.default_rng(7)
    n = 10_017
    p = rng.uniform([-6000, -500, -200], [6000, 8500, 9500], (n, 3))
    t = rng.uniform(-100, 11000, n)
    bad = rng.choice(n, 40, replace=False)
    p[bad[:20], rng.integers(0, 3, 20)] = np.nan
    t[bad[20:]] = np.nan
    big = rng.choice(np.setdiff1d(np.arange(n), bad), 30, replace=False)
    p[big[:10], rng.integers(0, 3, 10)] = np.inf
    p[big[10:20], rng.integers(0, 3, 10)] = -np.inf
    t[big[20:]] = np.inf
    got = w.wind_enu_mps_at(p, t)
    ok = np.ones(n, bool)
    ok[bad] = False
    assert np.isnan(got[~ok]).all()
    far = np.clip(np.nan_to_num(p[ok], posinf=1e9, neginf=-1e9), -1e9, 1e9)
    expect = _reference(w, far, np.nan_to_num(t[ok], posinf=1e9))
    assert np.allclose(got[ok], expect, rtol=0, atol=1e-12)
    wide = np.zeros((n, 6))
    wide[:, ::2] = p
    tt = np.repeat(t, 2)
    got_strided = w.wind_enu_mps_at(wide[:, ::2], tt[::2])
    assert np.array_equal(np.isnan(got_strided), np.isnan(got))
    assert np.array_equal(got_strided[ok], got[ok])


def test_per_point_times_on_single_node_axes() -> None:
    v = np.zeros((1, 1, 2, 2, 3))
    v[0, 0, 1, :, 0] = 10.0
    v[0, 0, :, 1, 1] += 2.0
    w = WindMap(np.array([0.0]), np.array([0.0]), np.array([0.0, 1000.0]), np.array([0.0, 100.0]),
                v)
    p = np.array([[123.0, -5.0, 250.0], [0.0, 0.0, 2000.0], [9.0, 9.0, -50.0]])
    got = w.wind_enu_mps_at(p, np.array([50.0, 500.0, -1.0]))
    assert np.allclose(got, [[2.5, 1.0, 0.0], [10.0, 2.0, 0.0], [0.0, 0.0, 0.0]], rtol=0,
                       atol=1e-12)
    c = WindMap.constant([3.0, -4.0])
    got_c = c.wind_enu_mps_at(p, np.array([0.0, 1e6, -1e6]))
    assert np.array_equal(got_c, np.tile([3.0, -4.0, 0.0], (3, 1)))


def test_constant_map_everywhere_and_always() -> None:
    w = WindMap.constant([3.0, -4.0])
    p = np.random.default_rng(0).uniform(-1e5, 1e5, (100, 3))
    got = w.wind_enu_mps_at(p, np.linspace(-1e4, 1e5, 100))
    assert np.array_equal(got, np.tile([3.0, -4.0, 0.0], (100, 1)))
    with pytest.raises(MapError, match="2 or 3 components"):
        WindMap.constant([1.0])


def test_single_node_axes_mix_with_regular_ones() -> None:
    v = np.zeros((1, 1, 2, 2, 3))
    v[0, 0, 1, :, 0] = 10.0       # east wind 10 m/s at 1000 m, calm at 0 m
    v[0, 0, :, 1, 1] += 2.0       # plus 2 m/s north at t = 100 s
    w = WindMap(np.array([0.0]), np.array([0.0]), np.array([0.0, 1000.0]), np.array([0.0, 100.0]),
                v)
    got = w.wind_enu_mps_at(np.array([[123.0, -5.0, 250.0]]), 50.0)[0]
    assert np.allclose(got, [2.5, 1.0, 0.0])


def test_meteorological_conversion() -> None:
    v = wind_enu_from_meteorological([10.0, 5.0, 2.0], [270.0, 0.0, 45.0])
    assert np.allclose(v, [[10, 0, 0], [0, -5, 0], [-np.sqrt(2), -np.sqrt(2), 0]])
    speed, from_deg = meteorological_from_wind_enu(v)
    assert np.allclose(speed, [10, 5, 2]) and np.allclose(from_deg, [270, 0, 45])


def test_synthetic_is_seeded_smooth_sheared_and_veering() -> None:
    a = WindMap.synthetic((0, 20000), (0, 15000), seed=11)
    b = WindMap.synthetic((0, 20000), (0, 15000), seed=11)
    c = WindMap.synthetic((0, 20000), (0, 15000), seed=12)
    assert a == b and not np.array_equal(a.wind_enu_mps, c.wind_enu_mps)
    assert a.t_s[-1] == 43200.0 and a.shape == (9, 9, 9, 13)
    assert np.all(a.wind_enu_mps[..., 2] == 0.0)
    col = a.wind_enu_mps[4, 4, :, 0]                     # one column at t0
    speed, from_deg = meteorological_from_wind_enu(col)
    assert np.all(np.diff(speed) > 0)                    # power-law shear
    veer = np.diff(np.unwrap(np.radians(from_deg)))
    assert np.all(veer > 0)                              # clockwise with height
    # Smooth in space and time: neighbouring nodes differ by well under the magnitude.
    assert np.max(np.abs(np.diff(a.wind_enu_mps, axis=0))) < 0.5 * np.max(np.abs(a.wind_enu_mps))
    assert np.max(np.abs(np.diff(a.wind_enu_mps, axis=3))) < 0.5 * np.max(np.abs(a.wind_enu_mps))


def test_save_load_and_npz_arrays_round_trip_exactly(tmp_path: Path) -> None:
    w = WindMap.synthetic((-3000, 3000), (0, 5000), seed=2)
    f = tmp_path / "wind.npz"
    w.save(f)
    u = WindMap.load(f)
    assert u == w and u.source == "synthetic:seed=2"
    assert WindMap.from_npz_arrays(w.to_npz_arrays()) == w
    with np.load(f, allow_pickle=False) as z:
        assert str(z["format"]) == "stratos-wind" and int(z["version"]) == 1


def test_load_rejects_foreign_or_broken_files(tmp_path: Path) -> None:
    f = tmp_path / "other.npz"
    np.savez(f, format=np.array("something-else"), version=np.array(1))
    with pytest.raises(MapError, match=r"other\.npz.*format must be 'stratos-wind'"):
        WindMap.load(f)
    arrays = WindMap.constant([1, 2, 0]).to_npz_arrays()
    del arrays["t_s"]
    np.savez(f, format=np.array("stratos-wind"), version=np.array(1), **arrays)
    with pytest.raises(MapError, match=r"other\.npz.*missing 't_s'"):
        WindMap.load(f)
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(MapError, match=r"junk\.npz.*cannot read"):
        WindMap.load(tmp_path / "junk.npz")


def test_bad_axes_shape_and_values() -> None:
    ok = np.zeros((2, 2, 3, 2, 3))
    ax2, z3 = np.array([0.0, 1.0]), np.array([0.0, 100.0, 200.0])
    with pytest.raises(MapError, match=r"z_m must be strictly increasing: z_m\[2\] = 100.0"):
        WindMap(ax2, ax2, np.array([0.0, 100.0, 100.0]), ax2, ok)
    with pytest.raises(MapError, match=r"t_s must be strictly increasing: t_s\[1\] = -5.0"):
        WindMap(ax2, ax2, z3, np.array([0.0, -5.0]), ok)
    with pytest.raises(MapError, match=r"x_m\[1\] = nan"):
        WindMap(np.array([0.0, np.nan]), ax2, z3, ax2, ok)
    with pytest.raises(MapError, match=r"expected|\(2, 2, 3, 2, 3\), got \(2, 2, 2, 2, 3\)"):
        WindMap(ax2, ax2, z3, ax2, np.zeros((2, 2, 2, 2, 3)))
    bad = ok.copy()
    bad[1, 0, 2, 1, 0] = np.nan
    with pytest.raises(MapError, match=r"1 non-finite values, first at index \(1, 0, 2, 1, 0\)"):
        WindMap(ax2, ax2, z3, ax2, bad)
    w = WindMap(ax2, ax2, z3, ax2, ok)
    with pytest.raises(MapError, match=r"shape \(N, 3\)"):
        w.wind_enu_mps_at(np.zeros((3, 2)), 0.0)
    with pytest.raises(MapError, match=r"t_s must be a scalar or have shape \(3,\)"):
        w.wind_enu_mps_at(np.zeros((3, 3)), np.zeros(2))


def test_large_grid_fallback_without_corner_stack_gives_the_same_values(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import shared.maps.wind as wind_mod
    fast = _random_map(8, nonuniform=True)
    rng = np.random.default_rng(9)
    p = rng.uniform([-6000, -500, -200], [6000, 8500, 9500], (3000, 3))
    t = rng.uniform(-100, 11000, 3000)
    expect_t, expect_s = fast.wind_enu_mps_at(p, t), fast.wind_enu_mps_at(p, 1800.0)
    monkeypatch.setattr(wind_mod, "_STACK_MAX_BYTES", 0)
    slow = _random_map(8, nonuniform=True)   # fresh cache, stack refused
    assert np.allclose(slow.wind_enu_mps_at(p, t), expect_t, atol=1e-12)
    assert np.allclose(slow.wind_enu_mps_at(p, 1800.0), expect_s, atol=1e-12)
    assert slow._cache["stack"] is None and slow._cache["pairs"] is None
