"""The daemon's log: one JSON object per line on stderr, with journald priorities under systemd.

Every record is ``{"t", "level", "logger", "msg", ...}`` plus its ``extra=`` fields (exceptions as
``"exc"``, escaped: one record is always one line). Under systemd, stderr is a journald stream
and ``$JOURNAL_STREAM`` holds its ``DEVICE:INODE``; journald reads a leading ``<N>`` as the line's
syslog priority (``SyslogLevelPrefix=``, on by default; sd-daemon(3)), so each line then starts
with the priority of its level (`PRIORITY`) and ``journalctl -p warning`` shows the warnings and
errors only. The prefix is written only when stderr *is* that stream (a redirected stderr of a
process started by the daemon's own supervisor, or a test, gets plain JSON lines).
"""

from __future__ import annotations

import json
import logging
import os
import sys
from collections.abc import Mapping
from typing import Any, TextIO

#: syslog priorities (sd-daemon(3): <2> critical, <3> error, <4> warning, <6> info, <7> debug).
PRIORITY = {logging.CRITICAL: 2, logging.ERROR: 3, logging.WARNING: 4, logging.INFO: 6,
            logging.DEBUG: 7}

_STD = set(vars(logging.LogRecord("", 0, "", 0, "", (), None))) | {"message", "asctime", "taskName"}


def priority_of(levelno: int) -> int:
    """The syslog priority of a logging level (a level between two takes the lower one's)."""
    for lv in (logging.CRITICAL, logging.ERROR, logging.WARNING, logging.INFO):
        if levelno >= lv:
            return PRIORITY[lv]
    return PRIORITY[logging.DEBUG]


class JsonLogFormatter(logging.Formatter):
    """One JSON object per line: t, level, logger, msg and every ``extra=`` field; with
    ``journal`` the line starts with ``<N>``, the record's syslog priority."""

    def __init__(self, journal: bool = False) -> None:
        super().__init__()
        self.journal = journal

    def format(self, record: logging.LogRecord) -> str:
        out: dict[str, Any] = {"t": round(record.created, 3), "level": record.levelname, "logger": record.name,
                               "msg": record.getMessage()}
        for k, v in record.__dict__.items():
            if k not in _STD and not k.startswith("_"):
                out[k] = v
        if record.exc_info:
            out["exc"] = self.formatException(record.exc_info)
        line = json.dumps(out, default=str)
        return f"<{priority_of(record.levelno)}>{line}" if self.journal else line


def stderr_is_journal(environ: Mapping[str, str] | None = None, stream: TextIO | None = None) -> bool:
    """True when ``stream`` (stderr) is the journald stream named by ``$JOURNAL_STREAM``."""
    env = os.environ if environ is None else environ
    value = env.get("JOURNAL_STREAM", "")
    dev, _, ino = value.partition(":")
    if not (dev.isdigit() and ino.isdigit()):
        return False
    try:
        st = os.fstat((stream or sys.stderr).fileno())
    except (OSError, ValueError, AttributeError):
        return False
    return st.st_dev == int(dev) and st.st_ino == int(ino)


def setup_logging(level: str, environ: Mapping[str, str] | None = None) -> None:
    """The root logger at ``level`` writing JSON lines to stderr (with priorities for journald)."""
    handler = logging.StreamHandler()
    handler.setFormatter(JsonLogFormatter(journal=stderr_is_journal(environ)))
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(level)
