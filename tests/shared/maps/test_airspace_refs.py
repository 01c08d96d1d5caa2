"""Ground-referenced zone limits (AGL / GND): exact against the terrain, conservative without it,
stored in the bundle, and old bundles reading as AMSL."""

from __future__ import annotations

import numpy as np
import pytest

from shared.geo import LocalFrame
from shared.maps import Airspace, MapBundle, MapError, NoFlyZone, ObstacleMap, Terrain
from shared.maps.airspace import VerticalLimit, zone_with_limits

FRAME = LocalFrame(49.685, 19.19, 0.0)


def _ramp_terrain() -> Terrain:
    """Ground rising 1 m per 10 m eastwards: 300 m at x = -5 km, 1300 m at x = +5 km."""
    x = np.arange(-5000.0, 5001.0, 100.0)
    y = np.arange(-5000.0, 5001.0, 100.0)
    elev = np.tile(800.0 + 0.1 * x, (len(y), 1))
    return Terrain(x, y, elev, source="ramp")


SQUARE = np.array([[-2000.0, -1000.0], [2000.0, -1000.0], [2000.0, 1000.0], [-2000.0, 1000.0]])


def test_agl_ceiling_follows_the_terrain_and_the_envelope_is_conservative() -> None:
    t = _ramp_terrain()
    z = zone_with_limits("uas", "UAS zone", SQUARE, VerticalLimit(0.0, "agl"),
                         VerticalLimit(120.0, "agl"), t, reach_m=0.0)
    assert (z.floor_ref, z.ceiling_ref) == ("agl", "agl")
    # Envelope: lowest floor and highest ceiling over the footprint (ground 600..1000 m) grown
    # by the extra 1000 m reach and one cell diagonal (141 m: the nodes at x = -3100, +3100 m).
    assert z.floor_m == pytest.approx(490.0)
    assert z.ceiling_m == pytest.approx(1110.0 + 120.0)
    west, east = [-1500.0, 0.0], [1500.0, 0.0]        # ground 650 m and 950 m
    pts = np.array([west + [650.0 + 100.0], east + [950.0 + 100.0],    # 100 m AGL: inside
                    west + [650.0 + 150.0], east + [950.0 + 150.0],    # 150 m AGL: above
                    east + [650.0 + 100.0]])                            # under ground in the east
    a = Airspace((z,))
    exact = a.contains(pts, terrain=t)
    assert exact.tolist() == [True, True, False, False, False]
    # Without the terrain: the AMSL envelope, which never misses a point of the zone.
    env = a.contains(pts)
    assert env[exact].all() and env.tolist() == [True, True, True, True, True]
    # The obstacle map passes its terrain (margins 0 so the numbers above hold).
    om = ObstacleMap(t, a, margin_h_m=0.0, margin_v_m=0.0)
    assert (~om.is_free(pts[:4])).tolist() == [True, True, False, False]
    # Vertical margin widens the terrain-relative band.
    assert a.contains(pts[2:3], margin_v_m=60.0, terrain=t)[0]
    # The same answer as the unaccelerated per-zone test and the point-wise limits helper.
    assert z.contains(pts, terrain=t).tolist() == exact.tolist()
    floor, ceiling = z.limits_amsl_m(pts[:, 0], pts[:, 1], t)
    assert np.allclose(ceiling, [770.0, 1070.0, 770.0, 1070.0, 1070.0])
    assert np.allclose(floor, [650.0, 950.0, 650.0, 950.0, 950.0])


def test_mixed_references_amsl_floor_agl_ceiling() -> None:
    t = _ramp_terrain()
    z = zone_with_limits("mix", "mix", SQUARE, VerticalLimit(700.0, "amsl"),
                         VerticalLimit(300.0, "agl"), t)
    pts = np.array([[-1500.0, 0.0, 720.0],     # ground 650: ceiling 950, floor 700 -> inside
                    [-1500.0, 0.0, 690.0],     # below the AMSL floor
                    [1500.0, 0.0, 1200.0],     # ground 950: ceiling 1250 -> inside
                    [1500.0, 0.0, 1260.0]])    # above
    assert Airspace((z,)).contains(pts, terrain=t).tolist() == [True, False, True, False]
    assert z.floor_ref == "amsl" and z.ceiling_ref == "agl" and z.floor_m == 700.0


def test_agl_limits_need_terrain_and_a_sane_band() -> None:
    with pytest.raises(MapError, match="'z1'.*needs the terrain"):
        zone_with_limits("z1", "z", SQUARE, VerticalLimit(0.0, "agl"), VerticalLimit(100.0, "agl"))
    with pytest.raises(MapError, match="'z2'.*floor.*below"):
        zone_with_limits("z2", "z", SQUARE, VerticalLimit(200.0, "agl"),
                         VerticalLimit(100.0, "agl"), _ramp_terrain())
    with pytest.raises(MapError, match="'z3'.*anywhere"):      # AMSL floor above AGL ceiling
        zone_with_limits("z3", "z", SQUARE, VerticalLimit(5000.0, "amsl"),
                         VerticalLimit(100.0, "agl"), _ramp_terrain())
    with pytest.raises(MapError, match="ref"):
        VerticalLimit(0.0, "msl")


def test_bundle_round_trip_keeps_refs_and_old_bundles_read_as_amsl() -> None:
    t = _ramp_terrain()
    agl = zone_with_limits("uas", "UAS", SQUARE, VerticalLimit(0.0, "agl"),
                           VerticalLimit(120.0, "agl"), t)
    amsl = NoFlyZone("ctr", "CTR", SQUARE + 2500.0, 0.0, 1500.0)
    b = MapBundle(FRAME, (49.64, 19.12, 49.73, 19.26), t, Airspace((agl, amsl)))
    back = MapBundle.from_bytes(b.to_bytes())
    assert back.airspace == b.airspace and back.checksum == b.checksum
    assert [z.floor_ref for z in back.airspace.zones] == ["agl", "amsl"]
    # A bundle without ground references writes no reference arrays (its bytes are those of
    # a bundle from before references existed), and reads back as AMSL.
    old = MapBundle(FRAME, (49.64, 19.12, 49.73, 19.26), t, Airspace((amsl,)))
    arrays = old.airspace.to_npz_arrays()
    assert "zone_floor_agl_m" not in arrays
    assert Airspace.from_npz_arrays(arrays).zones[0].ceiling_ref == "amsl"
    # The summary names the references.
    zones = back.summary()["layers"]["airspace"]["zones"]
    assert zones[0]["ceiling_ref"] == "agl" and zones[0]["ceiling_agl_m"] == 120.0
