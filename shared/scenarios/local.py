"""The LPP experiment scenarios (section 5.6): the 10-random-pairs experiment (5.6.1, Tab. 5.12) on
the real Western Tatras terrain with abstract no-fly zones, and AdaptiveLPP1/2/3 (5.6.5,
Tabs. 5.18, 5.20, 5.22) with the placements adapted to the available SRTM tile (SPEC.md).
Package data of `shared.scenarios`, read by the LPP tests and bench (onboard) and by the
end-to-end runner (gcs).

A scenario file (``<name>.yaml``) holds the map frame, box (S, W, N, E deg), terrain spacing,
margins, no-fly zones in map metres and the poses ``(x_m, y_m, z_amsl_m, heading_rad)``.
`build_bundle` turns it into a `shared.maps.MapBundle` from the SRTM tiles of ``srtm_dir``
(``shared.paths.srtm_dir()``; the tile itself is not part of the project).

`generate_pairs` is how the pairs of ``tatra_pairs.yaml`` were drawn (Tab. 5.12's procedure):
coordinates uniform per axis in the box, headings uniform, altitudes uniform between the terrain
+ margin + ``clearance_m`` and the highest point of the map (5.6.1: "limited to stay below the
highest point of the map ... to encourage LPP to generate paths around or over terrain"), then
paired so that each pair is as close as possible to ``d_m`` apart (the thesis's optimisation of
eq. in 5.6, here a greedy choice among ``pool`` uniform goal candidates).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.config_reader import FieldReader, load_config_yaml
from shared.scenarios.errors import ScenarioError

FloatArray = NDArray[np.float64]
_PACKAGE = "shared.scenarios"


@dataclass(frozen=True)
class Scenario:
    """One scenario file, parsed. ``pairs``: (start, goal) poses; ``events``: scenario stages."""

    name: str
    description: str
    lat0_deg: float
    lon0_deg: float
    alt0_m: float
    box_deg: tuple[float, float, float, float]
    spacing_m: float
    margin_h_m: float
    margin_v_m: float
    nfz: tuple[dict[str, Any], ...]
    pairs: tuple[tuple[FloatArray, FloatArray], ...]
    events: tuple[dict[str, Any], ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)

    def frame(self) -> Any:
        from shared.geo import LocalFrame

        return LocalFrame(self.lat0_deg, self.lon0_deg, self.alt0_m)

    def airspace(self, include_events: bool = False) -> Any:
        from shared.maps.airspace import Airspace, NoFlyZone

        zones = [NoFlyZone(z["id"], z.get("name", z["id"]), np.asarray(z["polygon_m"], float),
                           float(z["floor_m"]), float(z["ceiling_m"])) for z in self.nfz]
        if include_events:
            for ev in self.events:
                if "nfz" in ev:
                    z = ev["nfz"]
                    zones.append(NoFlyZone(z["id"], z.get("name", z["id"]),
                                           np.asarray(z["polygon_m"], float),
                                           float(z["floor_m"]), float(z["ceiling_m"])))
        return Airspace(tuple(zones))

    def build_bundle(self, srtm_dir: str | Path | None = None, include_events: bool = False) -> Any:
        """The MapBundle of this scenario from the real SRTM tiles (``shared.paths.srtm_dir()``)."""
        from shared.maps.bundle import MapBundle
        from shared.maps.terrain import Terrain
        from shared.paths import srtm_dir as default_srtm

        frame = self.frame()
        terrain = Terrain.from_srtm(srtm_dir if srtm_dir is not None else default_srtm(), frame,
                                    self.box_deg, self.spacing_m)
        return MapBundle(frame=frame, box=self.box_deg, terrain=terrain,
                         airspace=self.airspace(include_events), margin_h_m=self.margin_h_m,
                         margin_v_m=self.margin_v_m)


def _pose(v: Any, where: str) -> FloatArray:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.shape != (4,) or not np.all(np.isfinite(a)):
        raise ScenarioError(f"{where}: expected 4 finite numbers (x_m, y_m, z_amsl_m, heading_rad), got {v!r}")
    return a


def _heading(v: Any) -> float:
    """Headings may be written as numbers or as expressions of pi ("pi/4", "-3*pi/4")."""
    if isinstance(v, str):
        expr = v.replace("pi", repr(math.pi))
        if not set(expr) <= set("0123456789.+-*/() e"):
            raise ScenarioError(f"heading: cannot parse {v!r}")
        return float(eval(expr, {"__builtins__": {}}))  # noqa: S307 - digits and operators only
    return float(v)


_R = FieldReader(ScenarioError, top="scenario")
#: The keys `parse` reads; any other top-level key is kept in `Scenario.extra` for its user.
_KNOWN = frozenset({"name", "description", "frame", "box_deg", "spacing_m", "margin_h_m", "margin_v_m", "nfz",
                    "pairs", "events"})


def _pose_of(v: Any, where: str) -> FloatArray:
    """``[x_m, y_m, z_amsl_m, heading]`` with the heading a number or an expression of pi."""
    if not isinstance(v, list) or len(v) != 4:
        raise ScenarioError(f"{where}: expected 4 finite numbers (x_m, y_m, z_amsl_m, heading_rad), got {v!r:.80}")
    try:
        return _pose(list(v[:3]) + [_heading(v[3])], where)
    except (TypeError, ValueError):
        raise ScenarioError(f"{where}: expected 4 finite numbers (x_m, y_m, z_amsl_m, heading_rad), "
                            f"got {v!r:.80}") from None


def _zone(z: Any, where: str) -> dict[str, Any]:
    d = _R.section(z, where, {"name"}, required={"id", "polygon_m", "floor_m", "ceiling_m"})
    _R.string(d, "id", where)
    _R.number(d, "floor_m", where, unit="m")
    _R.number(d, "ceiling_m", where, unit="m")
    _R.array(d, "polygon_m", where, min_len=3)
    return dict(d)


def parse(doc: Any, source: str = "<scenario>") -> Scenario:
    """A scenario document (module docstring); errors name ``source`` and the dotted field."""
    try:
        d = _R.mapping(doc, "")
        fr = _R.section(_R.get(d, "frame", ""), "frame", {"alt0_m"}, required={"lat0_deg", "lon0_deg"})
        box = _R.array(d, "box_deg", "", min_len=4, max_len=4)
        pairs = []
        for i, p in enumerate(_R.array(d, "pairs", "", default=[])):
            p = _R.section(p, f"pairs[{i}]", required={"start", "goal"})
            pairs.append((_pose_of(p["start"], f"pairs[{i}].start"), _pose_of(p["goal"], f"pairs[{i}].goal")))
        events = []
        for i, ev in enumerate(_R.array(d, "events", "", default=[])):
            ev = dict(_R.mapping(ev, f"events[{i}]"))
            if "goal" in ev:
                ev["goal"] = _pose_of(ev["goal"], f"events[{i}].goal")
            if "nfz" in ev:
                ev["nfz"] = _zone(ev["nfz"], f"events[{i}].nfz")
            events.append(ev)
        return Scenario(
            name=_R.string(d, "name", ""), description=_R.string(d, "description", "", default="", empty=True),
            lat0_deg=_R.number(fr, "lat0_deg", "frame", lo=-90, hi=90, unit="deg"),
            lon0_deg=_R.number(fr, "lon0_deg", "frame", lo=-180, hi=180, unit="deg"),
            alt0_m=_R.number(fr, "alt0_m", "frame", default=0.0, unit="m"),
            box_deg=tuple(_R.check_number(v, f"box_deg[{k}]", unit="deg")  # type: ignore[arg-type]
                          for k, v in enumerate(box)),
            spacing_m=_R.number(d, "spacing_m", "", default=90.0, gt=0, unit="m"),
            margin_h_m=_R.number(d, "margin_h_m", "", default=100.0, lo=0, unit="m"),
            margin_v_m=_R.number(d, "margin_v_m", "", default=100.0, lo=0, unit="m"),
            nfz=tuple(_zone(z, f"nfz[{i}]") for i, z in enumerate(_R.array(d, "nfz", "", default=[]))),
            pairs=tuple(pairs), events=tuple(events),
            extra={k: v for k, v in d.items() if k not in _KNOWN},
        )
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None


def names() -> list[str]:
    return sorted(p.name[:-5] for p in resources.files(_PACKAGE).iterdir()
                  if p.name.endswith(".yaml"))


def load(name: str) -> Scenario:
    """A packaged scenario by name (see `names()`)."""
    f = resources.files(_PACKAGE) / f"{name}.yaml"
    if not f.is_file():
        raise ScenarioError(f"scenario: unknown name {name!r} (known: {', '.join(names())})")
    with resources.as_file(f) as path:       # bounded; a key given twice is refused
        return parse(load_config_yaml(path, ScenarioError, what=f"{name}.yaml"), f"{name}.yaml")


def generate_pairs(world: Any, n: int, d_m: float, seed: int, clearance_m: float = 150.0,
                   pool: int = 400) -> list[tuple[FloatArray, FloatArray]]:
    """Draw ``n`` start/goal pairs about ``d_m`` apart in ``world`` (a `PlanningWorld`); see the
    module docstring. Deterministic for a seed."""
    rng = np.random.default_rng(seed)
    x_lo, x_hi, y_lo, y_hi = world.bounds_m
    edge = 1500.0                                   # room to turn inside the box
    top = float(np.max(world.terrain.elev_m))

    def draw(k: int) -> FloatArray:
        out = []
        while len(out) < k:
            x = rng.uniform(x_lo + edge, x_hi - edge)
            y = rng.uniform(y_lo + edge, y_hi - edge)
            ground = float(world.terrain.elevation_m(np.array([x]), np.array([y]))[0])
            lo = ground + world.margin_v_m + clearance_m
            if lo >= top:
                continue
            z = rng.uniform(lo, top)
            p = np.array([x, y, z, rng.uniform(-math.pi, math.pi)])
            if world.blocked_reason(p) is None:
                out.append(p)
        return np.asarray(out)

    starts = draw(n)
    cand = draw(pool)
    pairs = []
    for s in starts:
        d = np.linalg.norm(cand[:, :3] - s[:3], axis=1)
        k = int(np.argmin(np.abs(d - d_m)))
        pairs.append((s, cand[k].copy()))
        cand = np.delete(cand, k, axis=0)
    return pairs


def disc_floor_m(terrain: Any, x_m: Any, y_m: Any, margin_h_m: float, margin_v_m: float) -> Any:
    """The terrain + margins floor at points (x, y) (scalars or (N,) arrays): the highest
    elevation within ``margin_h_m`` (the centre and two rings of 16 points) plus ``margin_v_m``
    (NaN outside the terrain)."""
    x, y = np.atleast_1d(np.asarray(x_m, dtype=float)), np.atleast_1d(np.asarray(y_m, dtype=float))
    ang = np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False)
    r = np.concatenate([[0.0], np.full(16, 0.5 * margin_h_m), np.full(16, margin_h_m)])
    a = np.concatenate([[0.0], ang, ang + math.pi / 16])
    e = terrain.elevation_m((x[:, None] + r * np.sin(a)).ravel(), (y[:, None] + r * np.cos(a)).ravel())
    out = np.max(np.asarray(e, dtype=float).reshape(x.size, a.size), axis=1) + margin_v_m
    return float(out[0]) if np.ndim(x_m) == 0 else out


def has_loiter_room(terrain: Any, pose: FloatArray, r_m: float, margin_h_m: float,
                    margin_v_m: float) -> bool:
    """True when a circle of radius ``r_m`` tangent to ``pose`` (on its right or its left) lies
    above terrain + margins at the pose's altitude: the aircraft can hold (loiter) there."""
    x, y, z, chi = (float(v) for v in pose[:4])
    ang = np.linspace(0.0, 2.0 * math.pi, 36, endpoint=False)
    for side in (1, -1):
        cx, cy = x + side * r_m * math.cos(chi), y - side * r_m * math.sin(chi)
        f = disc_floor_m(terrain, cx + r_m * np.sin(ang), cy + r_m * np.cos(ang), margin_h_m,
                         margin_v_m)
        if np.all(np.isfinite(f)) and float(np.max(f)) < z:
            return True
    return False


def generate_climb_pairs(world: Any, n: int, d_m: float, dz_m: tuple[float, float], seed: int,
                         clearance_m: float = 150.0, ridge_m: float = 50.0, r_hold_m: float = 470.0,
                         max_draws: int = 100_000) -> list[tuple[FloatArray, FloatArray]]:
    """Draw ``n`` pairs whose goal lies ``dz_m[0]..dz_m[1]`` above the start, ``d_m`` away
    horizontally, behind a ridge: terrain + vertical margin somewhere on the straight segment
    between them is at least ``ridge_m`` above the goal. The start is uniform in the box (1.5 km
    from its edges) at ``clearance_m`` to ``clearance_m + 250 m`` above terrain + margins, the
    direction and the climb uniform, headings uniform; every pose is at least ``clearance_m``
    above the terrain within the horizontal margin + the vertical margin (`disc_floor_m`), has
    room to hold (a loiter circle of radius ``r_hold_m`` tangent to it is clear,
    `has_loiter_room`: a flying aircraft is never where it could not hold), is free in ``world``
    (``bounds_m``, ``terrain``, ``margin_h_m``, ``margin_v_m``, ``blocked_reason``: an
    `onboard.lpp.PlanningWorld`) and below the highest point of the map. Deterministic for a
    seed; raises `ScenarioError` if ``max_draws`` draws do not give ``n`` pairs."""
    rng = np.random.default_rng(seed)
    x_lo, x_hi, y_lo, y_hi = world.bounds_m
    edge = 1500.0
    top = float(np.max(world.terrain.elev_m))
    mh, mv = float(world.margin_h_m), float(world.margin_v_m)
    pairs: list[tuple[FloatArray, FloatArray]] = []
    for _ in range(max_draws):
        if len(pairs) == n:
            return pairs
        sx, sy = rng.uniform(x_lo + edge, x_hi - edge), rng.uniform(y_lo + edge, y_hi - edge)
        bearing, climb = rng.uniform(0.0, 2.0 * math.pi), rng.uniform(*dz_m)
        heads = rng.uniform(-math.pi, math.pi, 2)
        lift = rng.uniform(clearance_m, clearance_m + 250.0)
        gx, gy = sx + d_m * math.sin(bearing), sy + d_m * math.cos(bearing)
        if not (x_lo + edge < gx < x_hi - edge and y_lo + edge < gy < y_hi - edge):
            continue
        s = np.array([sx, sy, disc_floor_m(world.terrain, sx, sy, mh, mv) + lift, heads[0]])
        g = np.array([gx, gy, s[2] + climb, heads[1]])
        if not (g[2] <= top and g[2] >= disc_floor_m(world.terrain, gx, gy, mh, mv) + clearance_m):
            continue
        t = np.linspace(0.02, 0.98, 200)
        line = np.asarray(world.terrain.elevation_m(sx + t * (gx - sx), sy + t * (gy - sy)))
        if float(np.max(line)) + mv < g[2] + ridge_m:
            continue
        if (world.blocked_reason(s) is None and world.blocked_reason(g) is None
                and all(has_loiter_room(world.terrain, p, r_hold_m, mh, mv) for p in (s, g))):
            pairs.append((s, g))
    raise ScenarioError(f"generate_climb_pairs: {max_draws} draws gave {len(pairs)} of {n} pairs")
