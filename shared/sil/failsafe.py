"""PX4's datalink-loss and geofence failsafes, driven by its parameters (sans-I/O).

Follows the commander's failsafe framework (src/modules/commander/failsafe/failsafe.cpp,
framework.cpp) and the navigator's geofence check (src/modules/navigator/navigator_main.cpp,
`geofence_breach_check`, every 200 ms):

- Datalink loss: no HEARTBEAT of type MAV_TYPE_GCS for COM_DL_LOSS_T seconds after one was seen
  (commander `dataLinkCheck`; PX4 refuses to arm without a GCS when NAV_DLL_ACT is set, and this
  SIL starts in the air, so the clock starts at the first GCS heartbeat). The action is
  NAV_DLL_ACT (`fromNavDllOrRclActParam`): 0 none, 1 Hold, 2 RTL, 3 Land, 5 terminate, 6 disarm.
  Modes in COM_DLL_EXCEPT (bit 0 Mission, bit 1 Hold) are exempt. Heartbeat silence is measured
  in wall time (the GCS sends at wall rates); everything else in simulation time.
- Position loss (GPS lost for COM_POS_FS_DELAY s: the estimator's global position becomes
  invalid): a mode that needs a global position (Mission, Hold, RTL, Takeoff) cannot run, and
  the mode fallback (`Failsafe::checkModeFallback` -> RTL, which cannot run either, -> Land ->
  Descend in the framework's action fallback) is Descend, at once (user takeover allowed, no
  COM_FAIL_ACT_T hold: Hold needs a position too). It clears when the GPS returns
  (ClearCondition::WhenConditionClears) and the vehicle goes back to the mode it was in.
- Geofence breach (`geofence.Geofence.breach`, GF_MAX_HOR_DIST, GF_MAX_VER_DIST): the action
  is GF_ACTION (`fromGfActParam`): 0 none, 1 warning only, 2 Hold, 3 RTL, 4 terminate, 5 Land.
- A Hold, RTL or Land action is preceded by COM_FAIL_ACT_T seconds in Hold (the framework's
  action delay); terminate and disarm act at once.
- Clearing: a datalink Hold ends when GCS heartbeats return, and the vehicle goes back to the
  mode it was in (ClearCondition::WhenConditionClears); RTL and Land stay until a mode change or
  disarm (OnModeChangeOrDisarm), as do geofence actions. A mode change by a user (any accepted
  mode command) ends a Hold, RTL or Land failsafe (user takeover); terminate never clears. A
  condition fires once: it must clear before it can fire again.

Outputs are `FailsafeOutput`s the owner carries out (mode changes, termination, STATUSTEXT,
records). Not thread safe; one owner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

import numpy as np

from shared.sil.geofence import Geofence
from shared.sil.mavlink import mavlink2 as M
from shared.sil.modes import FlightMode
from shared.sil.params import ParamStore

GEOFENCE_CHECK_INTERVAL_S = 0.2      # GEOFENCE_CHECK_INTERVAL_US, navigator_main.cpp


class Action(IntEnum):
    NONE = 0
    WARN = 1
    HOLD = 2
    RTL = 3
    LAND = 4
    DESCEND = 5
    TERMINATE = 6
    DISARM = 7


_DLL_ACTIONS = {0: Action.NONE, 1: Action.HOLD, 2: Action.RTL, 3: Action.LAND,
                5: Action.TERMINATE, 6: Action.DISARM}
_GF_ACTIONS = {0: Action.NONE, 1: Action.WARN, 2: Action.HOLD, 3: Action.RTL,
               4: Action.TERMINATE, 5: Action.LAND}
_MODE = {Action.HOLD: FlightMode.LOITER, Action.RTL: FlightMode.RTL, Action.LAND: FlightMode.LAND,
         Action.DESCEND: FlightMode.DESCEND}
_REASON_TEXT = {"datalink": "no connection to ground station", "geofence": "geofence breached",
                "position": "no global position"}
#: the modes that need a global position (commander's mode_req_global_position for a fixed wing)
NEEDS_POSITION = frozenset({FlightMode.MISSION, FlightMode.LOITER, FlightMode.RTL, FlightMode.TAKEOFF})


@dataclass(frozen=True)
class FailsafeOutput:
    """kind: "mode" (`mode`), "terminate", "text" (`severity`, `text`), "record" (`fields`)."""

    kind: str
    mode: FlightMode | None = None
    severity: int = M.MAV_SEVERITY_INFO
    text: str = ""
    fields: dict[str, Any] = field(default_factory=dict)


@dataclass
class _Active:
    reason: str
    action: Action
    act_at_s: float
    mode_before: FlightMode
    applied: bool = False


class FailsafeMonitor:
    """Failsafe conditions and the active failsafe (see the module docstring)."""

    def __init__(self, params: ParamStore) -> None:
        self.params = params
        self.fence = Geofence()
        self._last_gcs_wall_s: float | None = None
        self._dl_deaf = False           # fault injection: GCS heartbeats are not heard
        self._dl_latched = False
        self._forced_breach = False
        self._gf_latched = False
        self._next_fence_check_s = 0.0
        self._gps_lost_at_s: float | None = None
        self._pos_latched = False
        self.active: _Active | None = None

    # -- inputs --------------------------------------------------------------------------------
    def gcs_heartbeat(self, wall_s: float) -> None:
        if not self._dl_deaf:
            self._last_gcs_wall_s = wall_s

    def set_datalink_deaf(self, deaf: bool, wall_s: float) -> None:
        """Fault injection: stop (or resume) hearing GCS heartbeats, as a lost radio link does.
        With no GCS seen yet, the loss counts from now."""
        self._dl_deaf = deaf
        if deaf and self._last_gcs_wall_s is None:
            self._last_gcs_wall_s = wall_s
        if not deaf and self._last_gcs_wall_s is not None:
            self._last_gcs_wall_s = wall_s

    def set_forced_breach(self, breach: bool) -> None:
        """Fault injection: the geofence reports a breach wherever the aircraft is."""
        self._forced_breach = breach

    def set_gps_lost(self, lost: bool, t_s: float) -> None:
        """The GPS fix was lost (or is back) at simulation time ``t_s``."""
        self._gps_lost_at_s = t_s if lost else None

    @property
    def position_valid(self) -> bool:
        """False once the global position counts as invalid (GPS lost for COM_POS_FS_DELAY)."""
        return not self._pos_latched

    @property
    def datalink_lost(self) -> bool:
        return self._dl_latched

    def user_mode_change(self) -> list[FailsafeOutput]:
        """A mode command was accepted: user takeover ends a Hold / RTL / Land failsafe."""
        a = self.active
        if a is None or a.action in (Action.TERMINATE, Action.DISARM):
            return []
        self.active = None
        return [FailsafeOutput("record", fields={"event": "failsafe_cleared", "reason": a.reason,
                                                 "by": "user"})]

    def allows_mode_change(self) -> bool:
        return self.active is None or self.active.action not in (Action.TERMINATE, Action.DISARM)

    # -- step ----------------------------------------------------------------------------------
    def step(self, t_s: float, wall_s: float, mode: FlightMode, pos_m: np.ndarray,
             home_m: np.ndarray) -> list[FailsafeOutput]:
        out: list[FailsafeOutput] = []
        out += self._datalink(t_s, wall_s, mode)
        out += self._position(t_s, mode)
        if t_s >= self._next_fence_check_s:
            self._next_fence_check_s = t_s + GEOFENCE_CHECK_INTERVAL_S
            out += self._geofence(t_s, mode, pos_m, home_m)
        a = self.active
        if a is not None and not a.applied and t_s >= a.act_at_s:
            a.applied = True
            out += self._act(a.action)
        return out

    def _datalink(self, t_s: float, wall_s: float, mode: FlightMode) -> list[FailsafeOutput]:
        last = self._last_gcs_wall_s
        lost = last is not None and wall_s - last > max(self.params["COM_DL_LOSS_T"], 0.0)
        if lost and not self._dl_latched:
            self._dl_latched = True
            out = [FailsafeOutput("record", fields={"event": "datalink_lost"}),
                   FailsafeOutput("text", severity=M.MAV_SEVERITY_CRITICAL,
                                  text="Connection to ground station lost")]
            exempt = self.params.int("COM_DLL_EXCEPT")
            if not ((mode is FlightMode.MISSION and exempt & 1)
                    or (mode is FlightMode.LOITER and exempt & 2)):
                out += self._trigger("datalink", _DLL_ACTIONS.get(self.params.int("NAV_DLL_ACT"),
                                                                  Action.NONE), t_s, mode)
            return out
        if not lost and self._dl_latched:
            self._dl_latched = False
            out = [FailsafeOutput("record", fields={"event": "datalink_regained"}),
                   FailsafeOutput("text", severity=M.MAV_SEVERITY_INFO,
                                  text="Data link regained")]
            a = self.active
            if a is not None and a.reason == "datalink" and a.action is Action.HOLD:
                out += self._cleared_by_condition(a)
            return out
        return []

    def _position(self, t_s: float, mode: FlightMode) -> list[FailsafeOutput]:
        lost_at = self._gps_lost_at_s
        invalid = lost_at is not None and t_s - lost_at >= max(self.params["COM_POS_FS_DELAY"], 0.0)
        if invalid and not self._pos_latched:
            self._pos_latched = True
            out = [FailsafeOutput("record", fields={"event": "position_invalid"})]
            if mode in NEEDS_POSITION:
                out += self._trigger("position", Action.DESCEND, t_s, mode, hold_first=False)
            return out
        if not invalid and self._pos_latched:
            self._pos_latched = False
            out = [FailsafeOutput("record", fields={"event": "position_valid"})]
            a = self.active
            if a is not None and a.reason == "position":
                out += self._cleared_by_condition(a)
            return out
        return []

    def _cleared_by_condition(self, a: _Active) -> list[FailsafeOutput]:
        """ClearCondition::WhenConditionClears: back to the mode the vehicle was in."""
        self.active = None
        return [FailsafeOutput("record", fields={"event": "failsafe_cleared", "reason": a.reason,
                                                 "by": "condition"}),
                FailsafeOutput("mode", mode=a.mode_before)]

    def _geofence(self, t_s: float, mode: FlightMode, pos_m: np.ndarray,
                  home_m: np.ndarray) -> list[FailsafeOutput]:
        p = self.params
        what = "fence" if self._forced_breach else self.fence.breach(
            pos_m, home_m, p["GF_MAX_HOR_DIST"], p["GF_MAX_VER_DIST"])
        if what is not None and not self._gf_latched:
            self._gf_latched = True
            out = [FailsafeOutput("record", fields={"event": "geofence_breach", "what": what}),
                   FailsafeOutput("text", severity=M.MAV_SEVERITY_CRITICAL,
                                  text=f"Geofence breached: {what}")]
            return out + self._trigger("geofence", _GF_ACTIONS.get(p.int("GF_ACTION"),
                                                                   Action.NONE), t_s, mode)
        if what is None and self._gf_latched:
            self._gf_latched = False
            return [FailsafeOutput("record", fields={"event": "geofence_clear"})]
        return []

    def _trigger(self, reason: str, action: Action, t_s: float, mode: FlightMode,
                 hold_first: bool = True) -> list[FailsafeOutput]:
        if action is Action.NONE:
            return []
        if action is Action.WARN:
            return [FailsafeOutput("record", fields={"event": "failsafe", "reason": reason,
                                                     "action": action.name.lower()})]
        a = self.active
        if a is not None and a.action >= action:
            return []
        delay = self.params["COM_FAIL_ACT_T"]
        delayed = (hold_first and action in (Action.RTL, Action.LAND) and math.isfinite(delay)
                   and delay > 0.0)
        before = a.mode_before if a is not None else mode
        self.active = _Active(reason, action, t_s + (delay if delayed else 0.0), before)
        out = [FailsafeOutput("record", fields={"event": "failsafe", "reason": reason,
                                                "action": action.name.lower()}),
               FailsafeOutput("text", severity=M.MAV_SEVERITY_CRITICAL,
                              text=f"Failsafe: {_REASON_TEXT[reason]}, {action.name}")]
        if delayed:
            out.append(FailsafeOutput("mode", mode=FlightMode.LOITER))
        return out

    @staticmethod
    def _act(action: Action) -> list[FailsafeOutput]:
        if action in (Action.TERMINATE, Action.DISARM):
            return [FailsafeOutput("terminate")]
        return [FailsafeOutput("mode", mode=_MODE[action])]
