"""The autopilot parameters the daemon's plans depend on, checked at every connection (issue 16.3).

At each connection the core reads `NAMES` (`ReadParams`) and checks them against the plans it
makes (`check`):

==================  ================================================================================
parameter           requirement (``ParamPolicy`` fields)
==================  ================================================================================
NAV_LOITER_RAD      abs >= the turn radius the planner assumes (``turn_radius_m``, R_min of Tab. 5.1
                    at v_a: the autopilot's loiters and end-of-mission orbit must be flyable)
NAV_ACC_RAD         <= half the planner's waypoint spacing (``waypoint_spacing_m``): a larger one
                    accepts the next waypoints at once and cuts the checked path's corners
FW_AIRSPD_TRIM      within ``airspeed_tol_mps`` of the airspeed the plans assume (``airspeed_mps``)
NAV_DLL_ACT +       PX4's own datalink-loss action must not fight the daemon's return home: off
COM_DLL_EXCEPT      (NAV_DLL_ACT 0), or Mission and Hold exempt (COM_DLL_EXCEPT bits 0 and 1), the
                    modes the daemon flies in; PX4 then acts only when the daemon does not fly
RTL_RETURN_ALT      >= ``rtl_return_alt_m``: PX4's straight-line RTL (the daemon's last resort and
                    PX4's failsafes) flies at least this high above home
``extra``           NAME = value exactly (site rules)
==================  ================================================================================

COM_DL_LOSS_T and GF_ACTION are read and logged (they decide what the daemon meets: a
stand-down). The policy (``on_mismatch``): ``set`` the wanted values once per connection and
read them back (still wrong: refuse); ``refuse`` to fly: plans and ``start`` / ``goto`` /
``set_goal`` are refused, the status and a CRITICAL notice name the parameter; with ``set`` or
``refuse`` those commands also wait for the first check (a plan may be uploaded before, not
flown); ``warn`` only tells; ``off`` (the core's default; the daemon's config defaults to
``refuse``) reads nothing. An autopilot that does not report a required parameter counts as a
mismatch.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from shared.flight.params import TWIN_STRATOS
from onboard.core.mission.model import AutopilotParams, ReadParams, SetParams

if TYPE_CHECKING:
    from onboard.core.mission.core import MissionCore

log = logging.getLogger(__name__)

POLICIES = ("refuse", "set", "warn", "off")
NAMES = ("NAV_LOITER_RAD", "NAV_ACC_RAD", "FW_AIRSPD_TRIM", "NAV_DLL_ACT", "COM_DLL_EXCEPT", "COM_DL_LOSS_T",
         "GF_ACTION", "RTL_RETURN_ALT")
DLL_EXEMPT = 0b11                    # COM_DLL_EXCEPT bit 0 Mission, bit 1 Hold (commander_params.yaml)


@dataclass(frozen=True)
class ParamPolicy:
    """The requirements and what to do on a mismatch. Invalid values raise `ValueError` naming the field."""

    on_mismatch: str = "off"
    turn_radius_m: float = TWIN_STRATOS.r_min_m
    loiter_radius_m: float = 500.0
    waypoint_spacing_m: float = 100.0
    airspeed_mps: float = TWIN_STRATOS.va_cmd_mps
    airspeed_tol_mps: float = 0.5
    rtl_return_alt_m: float = 150.0
    extra: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        if self.on_mismatch not in POLICIES:
            raise ValueError(f"autopilot.on_param_mismatch: {self.on_mismatch!r} is not one of {', '.join(POLICIES)}")
        for name in ("turn_radius_m", "loiter_radius_m", "waypoint_spacing_m", "airspeed_mps", "airspeed_tol_mps",
                     "rtl_return_alt_m"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"autopilot.{name}: must be a positive number, got {v!r}")
        if self.loiter_radius_m < self.turn_radius_m:
            raise ValueError(f"autopilot.loiter_radius_m: {self.loiter_radius_m:g} is below the turn radius "
                             f"{self.turn_radius_m:.0f} m")


@dataclass(frozen=True)
class Mismatch:
    """One parameter that does not fit the plans: its value, the value to set and why."""

    name: str
    value: float | None
    wanted: float
    why: str

    def __str__(self) -> str:
        have = "not reported" if self.value is None else f"{self.value:g}"
        return f"{self.name} {have}: {self.why} (wanted {self.wanted:g})"


def check(values: dict[str, float], p: ParamPolicy) -> list[Mismatch]:
    """The mismatches of ``values`` against the requirements (empty: compatible)."""
    out: list[Mismatch] = []

    def need(name: str, ok: bool, wanted: float, why: str) -> None:
        v = values.get(name)
        if v is None or not ok:
            out.append(Mismatch(name, v, wanted, why))

    r = values.get("NAV_LOITER_RAD", 0.0)
    need("NAV_LOITER_RAD", abs(r) >= p.turn_radius_m, math.copysign(p.loiter_radius_m, r or 1.0),
         f"loiter radius below the {p.turn_radius_m:.0f} m turn radius of the plans")
    need("NAV_ACC_RAD", values.get("NAV_ACC_RAD", math.inf) <= p.waypoint_spacing_m / 2, p.waypoint_spacing_m / 2,
         f"acceptance radius above half the {p.waypoint_spacing_m:g} m waypoint spacing")
    need("FW_AIRSPD_TRIM", abs(values.get("FW_AIRSPD_TRIM", math.inf) - p.airspeed_mps) <= p.airspeed_tol_mps,
         p.airspeed_mps, f"trim airspeed is not the {p.airspeed_mps:g} m/s the plans assume")
    dll, exc = values.get("NAV_DLL_ACT"), values.get("COM_DLL_EXCEPT")
    if dll is None:
        out.append(Mismatch("NAV_DLL_ACT", None, 0, "PX4's datalink-loss action unknown"))
    elif int(dll) != 0:
        need("COM_DLL_EXCEPT", exc is not None and int(exc) & DLL_EXEMPT == DLL_EXEMPT,
             float(int(exc or 0) | DLL_EXEMPT),
             f"NAV_DLL_ACT {int(dll)} would fight the daemon's return home in Mission / Hold")
    need("RTL_RETURN_ALT", values.get("RTL_RETURN_ALT", -math.inf) >= p.rtl_return_alt_m, p.rtl_return_alt_m,
         f"PX4's RTL would fly below {p.rtl_return_alt_m:g} m above home")
    for name, wanted in p.extra:
        v = values.get(name)
        need(name, v is not None and abs(v - wanted) < 1e-6, wanted, "site requirement")
    return out


class ParamState:
    """The last check and whether the wanted values were set on this connection."""

    def __init__(self) -> None:
        self.problem: str | None = None      # None: compatible (or not checked yet)
        self.set_tried = False
        self.checked = False
        self.values: dict[str, float] = {}   # as last read on this connection


def names(p: ParamPolicy) -> tuple[str, ...]:
    return NAMES + tuple(n for n, _ in p.extra if n not in NAMES)


# -------------------------------------------------------------------------------------- reactions
def on_connected(core: MissionCore) -> None:
    """The autopilot (re)connected: read the parameters again."""
    p = core.cfg.params
    core.params.set_tried, core.params.values = False, {}
    if p.on_mismatch != "off":
        core.send(ReadParams(core.new_id(), names(p)))


def on_params(core: MissionCore, ev: AutopilotParams) -> None:
    """Parameter values arrived: check them and set, refuse or warn (``on_mismatch``)."""
    p, st = core.cfg.params, core.params
    st.values.update(ev.values)
    for name in ev.missing:
        st.values.pop(name, None)
    values = dict(st.values)
    bad = check(values, p)
    st.checked = True
    log.info("autopilot parameters %s", "compatible" if not bad else "do not fit the plans",
             extra={"event": "autopilot_params", "values": values, "missing": list(ev.missing),
                    "mismatches": [str(m) for m in bad]})
    if not bad:
        if st.problem is not None:
            core.notify("NOTICE", "autopilot params OK")
            core.go(core.state, "params", "autopilot parameters now fit the plans")
        st.problem = None
        return
    first = bad[0]
    if p.on_mismatch == "set" and not st.set_tried:
        st.set_tried = True
        core.notify("WARNING", f"setting {first.name} {first.wanted:g}")
        core.send(SetParams(core.new_id(), tuple((m.name, m.wanted) for m in bad)))
        return
    text = "; ".join(str(m) for m in bad)
    if p.on_mismatch == "warn":
        core.notify("WARNING", f"param {first.name} {_short(first.value)}")
        return
    st.problem = f"autopilot parameters do not fit the plans: {text}"
    core.notify("CRITICAL", f"no fly: {first.name} {_short(first.value)}")
    core.go(core.state, "params", f"refusing to fly: {st.problem}")


def refusal(core: MissionCore, fly: bool) -> str | None:
    """Why the daemon refuses a plan (``fly`` False) or to fly (True) now, None if it may."""
    st = core.params
    if st.problem is None and fly and not st.checked and core.cfg.params.on_mismatch in ("refuse", "set"):
        return "autopilot parameters not checked yet (they are read when the autopilot connects)"
    return st.problem


def _short(v: float | None) -> str:
    return "missing" if v is None else f"{v:g}"
