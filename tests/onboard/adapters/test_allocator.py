"""The daemon's malloc settings take on glibc (a fixed mmap threshold: freed 12 MiB buffers go
back to the system instead of staying in a thread's arena)."""

from __future__ import annotations

import platform
import subprocess
import sys

import pytest


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="glibc's mallopt only")
def test_large_buffers_are_returned_after_tuning() -> None:
    code = r'''
import threading
from onboard.adapters.allocator import tune_allocator
assert tune_allocator()
def rss_kb():
    return int(next(l for l in open("/proc/self/status") if l.startswith("VmRSS")).split()[1])
def churn():
    for _ in range(20):
        b = bytearray(12 << 20)       # a forged plan's size, freed at once
        b[::4096] = b"x" * len(b[::4096])
        del b
base = rss_kb()
ts = [threading.Thread(target=churn) for _ in range(4)]
[t.start() for t in ts]; [t.join() for t in ts]
print(rss_kb() - base)
'''
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert int(out.stdout.strip()) < 8 * 1024, out.stdout         # kB kept (untuned: ~37 MB)
