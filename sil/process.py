"""`SilProcess`: run `stratos-sil` as a subprocess (how daemon tests use the SIL).

    with SilProcess(["--connect", f"udpout:127.0.0.1:{port}", "--home", "49.7,19.2,400",
                     "--start", "49.7,19.2,900,90", "--speed", "20"]) as sil:
        sil.ready["local"]            # the READY line's JSON
        sil.control("cut")            # stdin control channel (faults, "status")
    sil.returncode                    # 0 after a clean SIGTERM stop

Blocking: `start()` waits (up to `ready_timeout_s`) for the READY line; `stop()` sends SIGTERM
and waits up to `stop_timeout_s`, then kills. stdout lines after READY are collected by a reader
thread (`lines()`), stderr goes to a file-like or is inherited. Idempotent `stop()`.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from typing import IO, Any

from shared.sil.errors import SilError


class SilProcess:
    """A `python -m sil ARGS` child process (see the module docstring)."""

    def __init__(self, args: Sequence[str], *, ready_timeout_s: float = 15.0,
                 stop_timeout_s: float = 10.0, stderr: IO[Any] | int | None = None,
                 env: dict[str, str] | None = None) -> None:
        self.args = [str(a) for a in args]
        self.ready_timeout_s = ready_timeout_s
        self.stop_timeout_s = stop_timeout_s
        self._stderr = stderr
        self._env = env
        self._proc: subprocess.Popen[str] | None = None
        self._lines: list[str] = []
        self._cv = threading.Condition()
        self._reader: threading.Thread | None = None
        self.ready: dict[str, Any] = {}
        self.returncode: int | None = None

    @property
    def pid(self) -> int:
        if self._proc is None:
            raise SilError("SilProcess not started")
        return self._proc.pid

    def start(self) -> SilProcess:
        env = dict(os.environ if self._env is None else self._env)
        env.setdefault("PYTHONUNBUFFERED", "1")
        self._proc = subprocess.Popen([sys.executable, "-m", "sil", *self.args],
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                      stderr=self._stderr, text=True, env=env, bufsize=1)
        self._reader = threading.Thread(target=self._read, name="sil-stdout", daemon=True)
        self._reader.start()
        try:
            line = self.wait_for_line("READY ", self.ready_timeout_s)
        except (TimeoutError, SilError):
            self.stop()
            raise
        self.ready = json.loads(line[len("READY "):])
        return self

    def _read(self) -> None:
        assert self._proc is not None and self._proc.stdout is not None
        for line in self._proc.stdout:
            with self._cv:
                self._lines.append(line.rstrip("\n"))
                self._cv.notify_all()
        with self._cv:
            self._cv.notify_all()

    def lines(self) -> list[str]:
        with self._cv:
            return list(self._lines)

    def wait_for_line(self, prefix: str, timeout_s: float) -> str:
        """The first stdout line starting with `prefix`; TimeoutError / SilError if it exited."""
        deadline = time.monotonic() + timeout_s
        with self._cv:
            while True:
                for line in self._lines:
                    if line.startswith(prefix):
                        return line
                if self._proc is not None and self._proc.poll() is not None and \
                        (self._reader is None or not self._reader.is_alive()):
                    raise SilError(f"stratos-sil exited with {self._proc.returncode} before "
                                   f"printing {prefix!r}; stdout: {self._lines[-5:]!r}")
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no {prefix!r} line from stratos-sil in {timeout_s} s")
                self._cv.wait(min(left, 0.1))

    def control(self, line: str) -> None:
        """Send one control line (e.g. 'cut', 'loss 0.2', 'gps-loss', 'status')."""
        if self._proc is None or self._proc.stdin is None or self._proc.poll() is not None:
            raise SilError("SilProcess is not running")
        self._proc.stdin.write(line.strip() + "\n")
        self._proc.stdin.flush()

    def stop(self) -> int:
        """SIGTERM, wait, kill on timeout. Returns the exit code. Idempotent."""
        p = self._proc
        if p is None:
            raise SilError("SilProcess not started")
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(self.stop_timeout_s)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        if self._reader is not None:
            self._reader.join(timeout=2.0)
        if p.stdin is not None and not p.stdin.closed:
            try:
                p.stdin.close()
            except BrokenPipeError:
                pass
        self.returncode = p.returncode
        return p.returncode

    def __enter__(self) -> SilProcess:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
