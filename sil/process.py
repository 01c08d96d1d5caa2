"""`SilProcess`: run `stratos-sil` as a subprocess (how daemon tests use the SIL).

    with SilProcess(["--connect", f"udpout:127.0.0.1:{port}", "--home", "49.7,19.2,400",
                     "--start", "49.7,19.2,900,90", "--speed", "20"]) as sil:
        sil.ready["local"]            # the READY line's JSON
        sil.control("cut")            # stdin control channel (faults, "status")
        sil.status()                  # the STATUS line's JSON (pose, mode, link counters)
        sil.restart(keep_mission=True)  # kill -9 mid-flight and start again where it was
    sil.returncode                    # 0 after a clean SIGTERM stop

Restart (an autopilot reboot in flight): `restart()` asks for the pose, SIGKILLs the process
and starts it again with the same arguments, airborne at that pose and heading (in Hold, boot
time 0 again), without `--park` and the scheduled `--fault`s. With `keep_mission=True` the
`--dataman` file is kept, so the mission, fence, rally lists and the current item survive, as
PX4's dataman keeps them on its SD card; with False the file is deleted first (a vehicle whose
storage was lost). A restart needs `--dataman` in the arguments.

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
        self.restarts = 0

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

    def status(self, timeout_s: float = 5.0) -> dict[str, Any]:
        """Ask for and return a fresh STATUS (t_sim_s, mode, lat/lon/alt, heading, link)."""
        with self._cv:
            seen = len(self._lines)
        self.control("status")
        deadline = time.monotonic() + timeout_s
        with self._cv:
            while True:
                for line in self._lines[seen:]:
                    if line.startswith("STATUS "):
                        status: dict[str, Any] = json.loads(line[len("STATUS "):])
                        return status
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"no STATUS line from stratos-sil in {timeout_s} s")
                self._cv.wait(min(left, 0.1))

    def kill(self) -> int:
        """SIGKILL (a crash, not a clean stop); returns the exit code."""
        p = self._proc
        if p is None:
            raise SilError("SilProcess not started")
        if p.poll() is None:
            p.kill()
            p.wait()
        if self._reader is not None:
            self._reader.join(timeout=2.0)
        self.returncode = p.returncode
        return p.returncode

    def restart(self, *, keep_mission: bool = True) -> SilProcess:
        """Kill the running SIL and start it again where the aircraft was (module docstring)."""
        dataman = _option(self.args, "--dataman")
        if dataman is None:
            raise SilError("SilProcess.restart needs --dataman FILE in the arguments")
        s = self.status()
        self.kill()
        if not keep_mission and os.path.exists(dataman):
            os.remove(dataman)
        pose = f"{s['lat_deg']},{s['lon_deg']},{s['alt_amsl_m']},{s['heading_deg']}"
        self.args = _restart_args(self.args, pose)
        with self._cv:
            self._lines = []
        self.restarts += 1
        return self.start()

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


def _option(args: Sequence[str], name: str) -> str | None:
    for i, a in enumerate(args):
        if a == name and i + 1 < len(args):
            return args[i + 1]
        if a.startswith(name + "="):
            return a.split("=", 1)[1]
    return None


def _restart_args(args: Sequence[str], pose: str) -> list[str]:
    """`args` with --start at `pose`, without --park and --fault (sim time restarts at 0)."""
    out: list[str] = []
    skip = False
    for i, a in enumerate(args):
        if skip:
            skip = False
            continue
        if a in ("--start", "--fault"):
            skip = True
            if a == "--start":
                out += ["--start", pose]
            continue
        if a == "--park" or a.startswith(("--start=", "--fault=")):
            if a.startswith("--start="):
                out += ["--start", pose]
            continue
        out.append(a)
    return out
