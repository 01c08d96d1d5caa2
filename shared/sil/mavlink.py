"""The one place that imports pymavlink: the MAVLink 2 `common` dialect with MAVLink 2 forced.

`MAVLINK20=1` must be set before pymavlink picks a wire version, otherwise the extension fields
(`mission_type`, COMMAND_ACK targets) are silently dropped.
"""

from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"

from pymavlink.dialects.v20 import common as mavlink2  # noqa: E402

MAVLinkMessage = mavlink2.MAVLink_message

__all__ = ["MAVLinkMessage", "mavlink2", "new_codec"]


def new_codec(sysid: int = 1, compid: int = 1) -> mavlink2.MAVLink:
    """A MAVLink 2 encoder/parser for one link (own sequence numbers; not thread safe)."""
    codec = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    codec.robust_parsing = True
    return codec
